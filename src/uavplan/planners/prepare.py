"""Kernels ready before the clock starts: numba compiles (or loads from its cache) each
compiled function on its first call in a process, for the argument types of that call, and a
run must not pay for that inside its time limit.

:func:`prepare_kernels` runs the planner, with its own parameters but a tiny budget, on a
*kernel twin* of the run's scenario: a 6 m × 6 m scenario with the same features (2-D or
3-D, frame, time model, occupancy grid, terrain, kinds of static threat, no-fly polygons and
their holes, mobile threats, trajectories, spheres, cores, growth, a UAV radius, climb
limits, an objective's corner terms), so it calls the same compiled functions with the same
types as the run will — lattice, validity, threat index, search, evaluator. :meth:`Planner.plan
<uavplan.planners.base.Planner.plan>` calls it before it starts the run's
:class:`~uavplan.planners.base.TerminationClock`, and reports the seconds it took as
``stats.compile_time_s`` (0 once this process has prepared that planner for that kind of
scenario). A planner class may add what its tiny run does not reach by overriding
``Planner._prepare_kernels(twin)`` (the optimum's state growth), and shrink its budget with
a ``prepare_budget`` mapping of parameters.

:func:`prepare_planners` prepares every registered planner on every kind of scenario the
bundled ones and the full twins cover: ``uavplan prepare`` runs it once after installing,
which fills numba's on-disk cache, so that a first plan only loads kernels.
"""

from __future__ import annotations

import dataclasses
import functools
import threading
import time
from collections.abc import Iterable
from importlib import resources
from typing import Any, NamedTuple

from uavplan.model.objective import CORNER_KINDS
from uavplan.model.scenario import Scenario, scenario_from_dict
from uavplan.result import Result
from uavplan.world.core import Problem

__all__ = ["KernelVariant", "full_variants", "kernel_twin", "kernel_variant", "prepare_kernels",
           "prepare_variants", "standard_variants", "with_compile_time"]


class KernelVariant(NamedTuple):
    """The features of a scenario that decide which compiled functions a plan calls."""

    is_3d: bool
    frame: str
    time_model: str
    occupancy: bool
    terrain: bool
    columns: bool
    cylinders: bool
    domes: bool
    polygons: bool
    holes: bool
    mobile: bool
    trajectories: bool
    spheres: bool
    cores: bool
    growth: bool
    uav_radius: bool
    climb_limits: bool
    corners: bool


def kernel_variant(scenario: Scenario) -> KernelVariant:
    """The :class:`KernelVariant` of ``scenario``."""
    statics, mobiles = scenario.static_threats, scenario.mobile_threats
    band = scenario.altitude
    return KernelVariant(
        is_3d=scenario.is_3d, frame=scenario.grid.frame, time_model=scenario.time_model,
        occupancy=scenario.occupancy is not None, terrain=scenario.terrain is not None,
        columns=any(not t.is_volume for t in statics),
        cylinders=any(t.is_volume and t.shape != "dome" for t in statics),
        domes=any(t.shape == "dome" for t in statics),
        polygons=bool(scenario.no_fly_zones),
        holes=any(zone.holes for zone in scenario.no_fly_zones),
        mobile=bool(mobiles), trajectories=any(t.trajectory is not None for t in mobiles),
        spheres=any(t.has_z for t in mobiles), cores=any(t.core_radius > 0 for t in mobiles),
        growth=any(t.radius_rate != 0 for t in mobiles), uav_radius=scenario.uav.radius > 0,
        climb_limits=band is not None and min(band.max_climb_angle,
                                              band.max_descent_angle) < 90.0,
        corners=(scenario.objective is not None
                 and scenario.objective.first_corner_term is not None))


def _data_folder() -> Any:
    return resources.files("uavplan") / "data" / "kernels"


def _twin_document(v: KernelVariant) -> dict[str, Any]:
    """The scenario document of the twin of ``v``: start (0.5, 0.5), goal (5.5, 5.5) on a
    6 m map at 1 m, each feature placed off the diagonal so that a path always exists."""
    def at(x: float, y: float, z: float) -> list[float]:
        return [x, y, z] if v.spheres else [x, y]

    statics = [{"center": [1.5, 4.5], "radius": 0.5, "influence": 0.5}] if v.columns else []
    if v.cylinders:
        statics.append({"center": [4.5, 1.5], "radius": 0.5, "z_min": 0.0, "z_max": 1.5})
    if v.domes:
        statics.append({"center": [3.0, 4.8], "radius": 0.5, "z_min": 0.0, "shape": "dome"})
    mobiles = []
    if v.mobile:
        mobiles.append({"center": at(3.0, 1.0, 2.0), "velocity": at(0.0, 0.2, 0.0),
                        "radius": 1.0, "core_radius": 0.2 if v.cores else 0.0,
                        "radius_rate": 0.02 if v.growth else 0.0})
    if v.trajectories:
        mobiles.append({"trajectory": [[0.0, *at(1.0, 3.0, 2.0)], [20.0, *at(5.0, 3.0, 2.0)]],
                        "radius": 0.8})
    zones = []
    if v.polygons:
        zone: dict[str, Any] = {"polygon": [[4.2, 3.0], [5.0, 3.0], [5.0, 3.8], [4.2, 3.8]]}
        if v.holes:
            zone["holes"] = [[[4.4, 3.2], [4.8, 3.2], [4.6, 3.6]]]
        zones.append(zone)
    document: dict[str, Any] = {
        "name": "kernel-twin", "start": [0.5, 0.5], "goal": [5.5, 5.5],
        "uav": {"speed": 1.0, "radius": 0.05 if v.uav_radius else 0.0},
        "grid": {"resolution": 1.0, "frame": v.frame}, "time_model": v.time_model,
        "static_threats": statics, "mobile_threats": mobiles, "no_fly_zones": zones}
    if v.occupancy:
        document["occupancy"] = {"file": "occupancy.npy", "format": "npy"}
    else:
        document["map"] = {"xmin": 0.0, "xmax": 6.0, "ymin": 0.0, "ymax": 6.0}
    if v.is_3d:
        limit = 60.0 if v.climb_limits else 90.0
        document["altitude"] = {"min": 1.0, "max": 3.0, "resolution": 1.0, "climb_weight": 0.5,
                                "max_climb_angle": limit, "max_descent_angle": limit}
    if v.terrain:
        document["terrain"] = {"file": "terrain.npy", "cell_size": 1.0, "clearance": 0.2}
    if v.corners:
        document["objective"] = {"terms": [{"term": "threat"}, {"term": "fuel"},
                                           *({"term": kind, "weight": 0.01}
                                             for kind in CORNER_KINDS)]}
    return document


@functools.cache
def kernel_twin(variant: KernelVariant) -> Problem:
    """The tiny problem whose plans call the compiled functions a plan on a scenario of
    ``variant`` calls (kept: each planner's preparation reuses its lattices)."""
    with resources.as_file(_data_folder()) as folder:
        scenario = scenario_from_dict(_twin_document(variant), "kernel twin", folder)
    return Problem.from_scenario(scenario)


_PREPARED: set[tuple[Any, ...]] = set()
#: The preparations under way, and the lock that lets one thread prepare at a time: a thread
#: that asks while another prepares waits for it before its own clock starts (and then finds
#: its kernels loaded, if they were the same). The tiny run's own plan call re-enters it and
#: finds its key under way.
_LOADING: set[tuple[Any, ...]] = set()
_PREPARING = threading.RLock()


def _key(planner: Any, variant: KernelVariant, budget: dict[str, Any]) -> tuple[Any, ...]:
    """What a preparation is for: the planner class, its parameters (budget aside) and the
    kind of scenario."""
    params = planner.params.model_dump(mode="json", exclude=set(budget))
    return (type(planner), repr(sorted(params.items())), variant)


def prepare_kernels(planner: Any, problem: Problem) -> float:
    """Compile or load every compiled function ``planner`` calls on ``problem``, by its
    ``_prepare_kernels`` on the problem's :func:`kernel_twin`; the seconds it took (0 when
    this process has done so already for this planner, its parameters and this kind of
    scenario; the wait when another thread was preparing kernels meanwhile)."""
    variant = kernel_variant(problem.scenario)
    budget = dict(getattr(planner, "prepare_budget", {}))
    key = _key(planner, variant, budget)
    if key in _PREPARED:
        return 0.0
    started = time.perf_counter()
    with _PREPARING:
        if key in _PREPARED or key in _LOADING:
            return time.perf_counter() - started
        _LOADING.add(key)
        try:
            tiny = type(planner)(**(planner.params.model_dump() | budget))
            tiny._prepare_kernels(kernel_twin(variant))
        finally:
            _LOADING.discard(key)
        _PREPARED.add(key)
    return time.perf_counter() - started


def with_compile_time(result: Result, seconds: float) -> Result:
    """``result`` with ``stats.compile_time_s`` set to ``seconds``."""
    return dataclasses.replace(result, stats=dataclasses.replace(result.stats,
                                                                 compile_time_s=seconds))


def full_variants() -> list[KernelVariant]:
    """Every feature at once, per dimension and frame (and on an occupancy grid in 2-D): the
    kinds of scenario whose preparation compiles every kernel; an objective with corner
    terms only on the aligned frame, the colony's that takes them (its kernels are compiled
    apart for them, :mod:`uavplan.planners.colony.corners`)."""
    full = dict.fromkeys(KernelVariant._fields, True) | {"time_model": "distance",
                                                         "corners": False}
    variants = [KernelVariant(**full | {"is_3d": is_3d, "frame": frame, "occupancy": False,
                                        "terrain": is_3d, "spheres": is_3d,
                                        "cylinders": is_3d, "domes": is_3d,
                                        "climb_limits": is_3d})
                for is_3d in (False, True) for frame in ("aligned", "map")]
    with_corners = [v._replace(corners=True) for v in variants if v.frame == "aligned"]
    return [*variants, variants[1]._replace(occupancy=True), *with_corners]


def standard_variants() -> list[KernelVariant]:
    """The kinds of scenario :func:`~uavplan.planners.base.prepare_planners` prepares for: the
    :func:`full_variants` and those of the bundled scenarios."""
    from uavplan import bundled_scenario, bundled_scenarios
    from uavplan.model.scenario import load_scenario

    bundled = (kernel_variant(load_scenario(bundled_scenario(name)))
               for name in bundled_scenarios())
    return list(dict.fromkeys([*full_variants(), *bundled]))


def prepare_variants(planners: Iterable[Any], variants: Iterable[KernelVariant]) -> float:
    """Prepare each of ``planners`` for each of ``variants`` it can plan (an objective's
    corner terms only for a planner that takes them); the seconds it took."""
    started = time.perf_counter()
    variants = list(variants)
    for planner in planners:
        for variant in variants:
            if planner.specs.takes_corner_terms or not variant.corners:
                prepare_kernels(planner, kernel_twin(variant))
    return time.perf_counter() - started
