"""The same seed gives the same path and cost on every machine (docs/model.md, "Same answer on
every machine"): costs pinned to the last bit and paths by a digest of their bytes, for every
lattice planner in both frames, 2-D and 3-D, two population planners and a warm-started
closed-loop flight. CI runs this file as is and again under NPY_DISABLE_CPU_FEATURES=X86_V3;
the values were recorded on an AVX2 machine and held unchanged without numpy's AVX2 kernels
and with NUMBA_CPU_NAME=generic."""

from __future__ import annotations

import hashlib

import numpy as np
import pytest

from uavplan import bundled_scenario, load_scenario
from uavplan.experiments.simulate import simulate
from uavplan.model.scenario import scenario_from_dict
from uavplan.planners import get_planner
from uavplan.world.core import Problem, World

pytestmark = pytest.mark.pinned

COLONY = {"ants": 12, "iterations": 15}
POPULATION = {"pop_size": 10, "iterations": 8}

#: (scenario, planner, frame) → (total cost, sha1 of the waypoints' bytes)[:12].
PINNED: dict[tuple[str, str, str | None], tuple[float, str]] = {
    ('paper-set1-mixed', 'aco', 'aligned'): (29.874376938881067, 'eb3b0d266f72'),
    ('paper-set1-mixed', 'aco', 'map'): (22.834864828886182, '28382a2b98a2'),
    ('paper-set1-mixed', 'aco-apf', 'aligned'): (20.60367059244377, 'ec15468ea8c4'),
    ('paper-set1-mixed', 'aco-apf', 'map'): (20.957700270871943, 'd211c85520f7'),
    ('paper-set1-mixed', 'astar', 'aligned'): (29.732981690113306, 'd8149475a0ce'),
    ('paper-set1-mixed', 'astar', 'map'): (23.083840632943286, 'cd63b43d2541'),
    ('paper-set1-mixed', 'optimal', 'aligned'): (18.850110078671253, '1b86ce449a09'),
    ('paper-set1-mixed', 'optimal', 'map'): (19.396003624808998, 'bd2bbbfd05f7'),
    ('paper-set3-mobile', 'aco', 'aligned'): (16.106175064505162, '861674a5191a'),
    ('paper-set3-mobile', 'aco', 'map'): (19.762858367999584, 'b8d40e54861a'),
    ('paper-set3-mobile', 'aco-apf', 'aligned'): (17.58991177693496, '7a51d040fde7'),
    ('paper-set3-mobile', 'aco-apf', 'map'): (20.20646665008864, '401e9433c797'),
    ('paper-set3-mobile', 'astar', 'aligned'): (16.106175064505162, '861674a5191a'),
    ('paper-set3-mobile', 'astar', 'map'): (17.82513628851507, 'f822b3f02146'),
    ('paper-set3-mobile', 'optimal', 'aligned'): (16.088834816200595, '00140b7c8813'),
    ('paper-set3-mobile', 'optimal', 'map'): (17.599133262299386, 'bcdd65931ea0'),
    ('paper-set2-mixed-3d', 'aco', 'aligned'): (21.144337833283224, '1723f842b453'),
    ('paper-set2-mixed-3d', 'aco', 'map'): (21.201325562686737, 'e512585e2356'),
    ('paper-set2-mixed-3d', 'aco-apf', 'aligned'): (19.440659808152272, '62e030cea7b8'),
    ('paper-set2-mixed-3d', 'aco-apf', 'map'): (18.250130490507043, 'eba9c6987add'),
    ('paper-set2-mixed-3d', 'astar', 'aligned'): (17.71603392081813, '6fd0579222aa'),
    ('paper-set2-mixed-3d', 'astar', 'map'): (21.194688924293715, '7d67601ea873'),
    ('paper-set2-mixed-3d', 'optimal', 'aligned'): (16.106636192034546, '9418154d41ba'),
    ('paper-set2-mixed-3d', 'optimal', 'map'): (16.782871982530473, '417648325e65'),
    ('paper-set1-mixed', 'pso', None): (46.875953109166645, 'b5651483cd19'),
    ('paper-set1-mixed', 'cmaes', None): (54.36899712217355, 'df0cd8eba832'),
    ('paper-set2-mixed-3d', 'pso', None): (60.79969532230082, 'efc13a7d7e46'),
}


def _digest(waypoints: np.ndarray) -> str:
    return hashlib.sha1(np.ascontiguousarray(waypoints, dtype=float).tobytes()).hexdigest()[:12]


def _run(name: str, planner: str, frame: str | None) -> tuple[float, str]:
    params = dict(COLONY if planner.startswith("aco") else POPULATION if frame is None else {})
    if frame is not None:
        params["frame"] = frame
    problem = Problem.from_scenario(load_scenario(bundled_scenario(name)))
    result = get_planner(planner, **params).plan(problem, seed=3)
    return result.metrics.total_cost, _digest(result.path.waypoints)


@pytest.mark.parametrize(("name", "planner", "frame"), sorted(PINNED, key=str))
def test_a_seed_gives_the_same_path_and_cost(name: str, planner: str, frame: str | None) -> None:
    assert _run(name, planner, frame) == PINNED[(name, planner, frame)]


#: The warm-started closed-loop flight: (flown cost under the truth, replans, digest).
FLIGHT: tuple[float, int, str] = (17.397073142898492, 2, '710b6d390c92')


def test_a_warm_started_flight_is_the_same_everywhere() -> None:
    belief = load_scenario(bundled_scenario("paper-set1-mixed"))
    truth = scenario_from_dict(belief.model_dump(mode="json") | {"mobile_threats": [
        t | {"velocity": [t["velocity"][0] + 0.15, t["velocity"][1] - 0.1]}
        for t in belief.model_dump(mode="json", exclude_none=True)["mobile_threats"]]})
    flight = simulate(World.from_scenario(belief), World.from_scenario(truth),
                      get_planner("aco-apf", **COLONY), seed=3, sensing_range=6.0,
                      replan_every=1.0, warm_start=True)
    assert flight.status == "arrived"
    assert (flight.metrics.total_cost, flight.replans, _digest(flight.waypoints)) == FLIGHT


def test_the_quick_reproduction_is_the_committed_table(tmp_path) -> None:
    """``uavplan reproduce --quick`` (the README's main job) writes exactly the committed
    Table 1, to the last digit (docs/reproduce/quick/)."""
    from pathlib import Path

    from uavplan.experiments.reproduce import ReproduceConfig, reproduce

    committed = Path(__file__).resolve().parents[1] / "docs" / "reproduce" / "quick"
    reproduce(tmp_path, ReproduceConfig.quick())
    for table in ("table1.csv", "table1.md"):
        assert (tmp_path / table).read_text() == (committed / table).read_text(), table
