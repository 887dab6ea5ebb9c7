"""Kernel loading is never charged to a time limit and is reported: every planner prepares
every compiled function it calls before its clock starts (planners/prepare.py), a run then
loads nothing more, and ``stats.compile_time_s`` says how long the preparation took."""

from __future__ import annotations

import functools
import json
import sys
import time

import numpy as np
import pytest
from numba.core.dispatcher import Dispatcher

from conftest import DATA
from uavplan import Status, bundled_scenario, load_scenario
from uavplan.model.objective import Objective
from uavplan.model.scenario import Scenario, scenario_from_dict
from uavplan.planners import get_planner, planner_names
from uavplan.planners import prepare as preparation
from uavplan.planners.base import Termination, planner_specs, prepare_planners
from uavplan.planners.prepare import kernel_twin, kernel_variant, prepare_kernels
from uavplan.planners.smoothing import smooth_result
from uavplan.world.core import Problem

#: Small budgets: what is checked is which kernels a run calls, not what it finds.
PARAMS = {"aco": {"ants": 4, "iterations": 4}, "aco-apf": {"ants": 4, "iterations": 4},
          "astar": {}, "optimal": {}, "pso": {"pop_size": 4, "iterations": 2},
          # enough generations for the lazy eigendecomposition's kernel to be called
          "cmaes": {"pop_size": 4, "iterations": 30}}
#: Scenarios of every kind: 2-D in both frames, mobile only, 3-D with columns and low volumes,
#: 3-D over terrain, geographic input with no-fly polygons and tracks, an occupancy grid, and
#: objectives with corner terms in 2-D and 3-D (planned only by the planners that take them).
SCENARIOS = ("paper-set1-mixed", "paper-set2-mobile", "paper-set3-mixed-3d",
             "terrain-valley-3d", "airfield", "classic-grid", "paper-set1-mixed+turns",
             "paper-set3-mixed-3d+turns")
#: The corner terms of the ``+turns`` scenarios.
TURNS = {"terms": [{"term": "threat"}, {"term": "fuel"}, {"term": "turn", "weight": 0.05},
                   {"term": "climb_angle_change", "weight": 0.05}]}


def _loaded() -> int:
    """Compiled (or cache-loaded) overloads of every numba function of the package so far."""
    return sum(len(value.overloads) for name, module in list(sys.modules.items())
               if name.startswith("uavplan") for value in vars(module).values()
               if isinstance(value, Dispatcher))


@functools.cache
def _scenario(name: str, tmp: str) -> Scenario:
    if name.endswith("+turns"):
        return _scenario(name.removesuffix("+turns"), tmp).model_copy(update={
            "objective": Objective.model_validate(TURNS)})
    if name == "airfield":
        from pathlib import Path

        return load_scenario(Path(__file__).parents[1] / "examples" / "airfield" /
                             "airfield.yaml")
    if name == "classic-grid":
        grid = np.array(json.loads((DATA / "classic-aco-grid" / "grid.json").read_text()),
                        dtype=np.uint8)
        np.save(f"{tmp}/grid.npy", grid)
        return scenario_from_dict({"name": "classic-grid", "start": [0.5, 0.5],
                                   "goal": [19.5, 19.5], "mobile_threats": [
                                       {"center": [10.0, 3.0], "velocity": [0.0, 0.3],
                                        "radius": 2.0, "core_radius": 0.5}],
                                   "occupancy": {"file": "grid.npy", "format": "npy"}},
                                  base_dir=tmp)
    return load_scenario(bundled_scenario(name))


@pytest.fixture(scope="module")
def scratch(tmp_path_factory) -> str:
    return str(tmp_path_factory.mktemp("grids"))


def test_a_twin_is_a_scenario_of_its_own_kind() -> None:
    for variant in preparation.standard_variants():
        assert kernel_variant(kernel_twin(variant).scenario) == variant


@pytest.mark.parametrize("scenario", SCENARIOS)
@pytest.mark.parametrize("name", sorted(PARAMS))
def test_after_preparing_a_run_loads_no_kernel(name: str, scenario: str, scratch: str) -> None:
    """Prepared for a world, a planner's run on it, its evaluation and the smoothing of its
    path compile and load nothing: every kernel was ready before the clock started."""
    world = Problem.from_scenario(_scenario(scenario, scratch))
    planner = get_planner(name, **PARAMS[name])
    if world.scenario.objective is not None and not planner.specs.takes_corner_terms:
        pytest.skip(f"{name} refuses corner terms")
    prepare_kernels(planner, world)
    before = _loaded()
    result = planner.plan(world, seed=1, time_limit=60)
    assert result.stats.compile_time_s == 0.0
    smooth_result(world, result)
    assert _loaded() == before, f"{name} on {scenario} loaded kernels inside its clock"


@pytest.fixture
def slow_preparation(monkeypatch) -> float:
    """Preparation (of kernels not yet prepared in this process) that takes 1.5 s more, as a
    cold numba cache would."""
    seconds = 1.5
    real = preparation.kernel_twin

    def slow_twin(variant: preparation.KernelVariant) -> Problem:
        time.sleep(seconds)
        return real(variant)

    monkeypatch.setattr(preparation, "_PREPARED", set())
    monkeypatch.setattr(preparation, "kernel_twin", slow_twin)
    return seconds


def test_a_time_limit_is_all_search_however_long_the_kernels_take(slow_preparation) -> None:
    """astar with a 1 s limit on a map whose kernels take longer to load still finds its path
    (it returned timeout when loading counted), and an anytime colony searches for its whole
    limit; both report the wait as compile_time_s."""
    scenario = load_scenario(bundled_scenario("paper-set2-mixed"))
    shortest = get_planner("astar").plan(Problem.from_scenario(scenario), time_limit=1.0)
    assert shortest.status is Status.SUCCESS
    assert shortest.stats.compile_time_s >= slow_preparation
    colony = get_planner("aco", iterations=1_000_000).plan(Problem.from_scenario(scenario),
                                                           seed=1, time_limit=1.0)
    assert colony.status is Status.SUCCESS and colony.stats.termination == "time_limit"
    assert colony.stats.compile_time_s >= slow_preparation
    assert colony.stats.plan_time_s >= 1.0


@pytest.mark.parametrize("name", planner_names())
def test_every_planner_reports_its_compile_time(name: str) -> None:
    scenario = load_scenario(bundled_scenario("paper-set2-mixed"))
    budget = Termination(iterations=2) if planner_specs(name).iterative else None
    result = get_planner(name).plan(Problem.from_scenario(scenario), seed=1, termination=budget)
    assert isinstance(result.stats.compile_time_s, float) and result.stats.compile_time_s >= 0
    again = get_planner(name).plan(Problem.from_scenario(scenario), seed=1, termination=budget)
    assert again.stats.compile_time_s == 0.0  # prepared once per process


def test_prepare_planners_prepares_the_bundled_kinds() -> None:
    prepare_planners(["aco-apf"])
    world = Problem.from_scenario(load_scenario(bundled_scenario("paper-set1-mixed-3d")))
    assert prepare_kernels(get_planner("aco-apf"), world) == 0.0


def test_the_prepare_command_readies_every_planner(capsys) -> None:
    """``uavplan prepare`` (run once by scripts/setup-venv.sh) leaves nothing to load for any
    planner on a bundled scenario."""
    from uavplan.cli.main import main

    with pytest.raises(SystemExit) as done:
        main(["prepare"])
    assert done.value.code == 0 and "kernels ready" in capsys.readouterr().out
    world = Problem.from_scenario(load_scenario(bundled_scenario("terrain-valley-3d")))
    for name in planner_names():
        assert prepare_kernels(get_planner(name), world) == 0.0, name


def test_both_dimensions_hand_the_searches_one_type() -> None:
    """A 2-D and a 3-D lattice give the compiled searches arrays of the same numba types, so
    the colony walk, the space-time search and A* are compiled once, not once per dimension;
    the plane's nodes are all at z 0."""
    from numba import typeof

    flat, stacked = (kernel_twin(v).lattice() for v in preparation.full_variants()[:3:2])
    assert len(flat.node_z) == flat.size and not flat.node_z.any() and stacked.node_z.any()
    for name in ("neighbors", "xy", "node_z", "step_length"):
        assert typeof(getattr(flat, name)) == typeof(getattr(stacked, name)), name
