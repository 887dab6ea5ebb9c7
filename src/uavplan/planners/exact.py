"""The exact reference planners (MODEL.md §9).

``astar`` is the shortest path on the lattice (static threats or an occupancy grid; mobile
threats ignored). ``optimal`` is the minimum total cost I (eq. 8) over the time-expanded
lattice with the colony planners' moves, hard constraints, time model and costs: the floor every
stochastic planner is measured against (gap = I / I* − 1).
"""

from __future__ import annotations

import math
import time
from typing import Annotated, ClassVar, Literal

import numpy as np
from pydantic import Field

from uavplan.grid import Lattice, build_lattice, lattice_step_times
from uavplan.planners.base import (
    Callback,
    PlannerParams,
    endpoint_problem,
    finish,
    lattice_path,
    register,
)
from uavplan.planners.exact_kernels import astar_lattice, space_time_astar
from uavplan.result import Result, Status
from uavplan.scenario import Scenario, ScenarioError
from uavplan.threats import P_CORE, ThreatTable

__all__ = ["STATE_BYTES", "AStar", "AStarParams", "Optimal", "OptimalParams"]

#: Bytes per time-expanded state (cost, exact time, parent, closed flag), for the memory guard.
STATE_BYTES = 8 + 8 + 8 + 1
FrameChoice = Literal["scenario", "aligned", "map"]


class AStarParams(PlannerParams):
    """Parameters of ``astar``."""

    frame: FrameChoice = "scenario"


class OptimalParams(PlannerParams):
    """Parameters of ``optimal``."""

    frame: FrameChoice = "scenario"
    max_steps: Annotated[int, Field(ge=0, le=100_000, description="horizon in moves; 0 = "
                                                      "4 × (columns + rows), the colony "
                                                      "planners' step limit")] = 0
    time_resolution: Annotated[float, Field(ge=0, description="time bucket in seconds for "
                                                              "time_model distance; 0 = h / (4 v)"
                                                              )] = 0.0
    max_states: Annotated[int, Field(ge=1, le=400_000_000, description="refuse a larger "
                                                       "state space up front")] = 40_000_000


def _prepare(name: str, params: PlannerParams, scenario: Scenario, seed: int | None
             ) -> Lattice | Result:
    """The lattice on the chosen frame, or the Result that says why planning cannot start."""
    frame = getattr(params, "frame", "scenario")
    lattice = build_lattice(scenario, scenario.grid.frame if frame == "scenario" else frame)
    problem = endpoint_problem(scenario, lattice)
    if problem is not None:
        return finish(name, scenario, seed, params, None, *problem)
    return lattice


@register
class AStar:
    """Shortest lattice path, 8-connected, octile heuristic, compiled with a binary heap.

    Examples
    --------
    >>> from uavplan import bundled_scenario, load_scenario
    >>> result = AStar().plan(load_scenario(bundled_scenario("paper-set2-mixed")))
    >>> result.planner, round(result.metrics.length, 3)
    ('astar', 13.776)
    """

    name: ClassVar[str] = "astar"

    def __init__(self, **params: object) -> None:
        self.params = AStarParams(**params)

    def plan(self, scenario: Scenario, *, seed: int | None = None,
             time_limit: float | None = None, callback: Callback | None = None) -> Result:
        """Find the shortest path; status ``infeasible`` if it crosses a mobile core."""
        started = time.perf_counter()
        lattice = _prepare(self.name, self.params, scenario, seed)
        if isinstance(lattice, Result):
            return lattice
        search = time.perf_counter()
        length, nodes, expanded = astar_lattice(lattice.neighbors, lattice.step_length,
                                                lattice.ncols, lattice.spacing,
                                                lattice.start_node, lattice.goal_node)
        search_s = time.perf_counter() - search
        stats = {"expanded": int(expanded), "search_time_s": search_s, "frame": lattice.frame,
                 "lattice": [lattice.ncols, lattice.nrows], "spacing": lattice.spacing}
        if not math.isfinite(length):
            stats["plan_time_s"] = time.perf_counter() - started
            return finish(self.name, scenario, seed, self.params, None, Status.UNREACHABLE,
                          "no sequence of free grid moves joins the start to the goal",
                          stats=stats)
        path = lattice_path(lattice, nodes, scenario, lattice_step_times(lattice, scenario))
        stats["plan_time_s"] = time.perf_counter() - started
        return finish(self.name, scenario, seed, self.params, path, Status.SUCCESS,
                      "shortest path; mobile threats ignored", stats=stats)


@register
class Optimal:
    """The exact minimum of the total cost I over the time-expanded lattice (MODEL.md §9).

    Exact for ``time_model: step``; for ``distance`` states share a time bucket of
    ``time_resolution`` seconds (see docs/results.md for cost against resolution).

    Examples
    --------
    >>> from uavplan import bundled_scenario, load_scenario
    >>> result = Optimal().plan(load_scenario(bundled_scenario("paper-set2-mobile")))
    >>> result.status.value, result.metrics.total_cost < 14.0
    ('success', True)
    """

    name: ClassVar[str] = "optimal"

    def __init__(self, **params: object) -> None:
        self.params = OptimalParams(**params)

    def _buckets(self, lattice: Lattice, scenario: Scenario, step_dt: np.ndarray
                 ) -> tuple[float, int, int]:
        p = self.params
        horizon = p.max_steps or 4 * (lattice.ncols + lattice.nrows)
        if scenario.time_model == "step":
            bucket = float(step_dt[0])
        else:
            bucket = p.time_resolution or lattice.spacing / (4 * scenario.uav.speed)
            bucket = min(bucket, float(step_dt.min()))
        buckets = math.ceil(horizon * float(step_dt.max()) / bucket) + 1
        states = lattice.size * buckets
        if states > p.max_states:
            raise ScenarioError(
                f"planner {self.name}", "max_states",
                f"the time-expanded lattice would have {states:,} states (about "
                f"{states * STATE_BYTES / 2**30:.1f} GiB); raise max_states, or use a coarser "
                f"grid.resolution, a larger time_resolution or a smaller max_steps", states)
        return bucket, buckets, horizon

    def plan(self, scenario: Scenario, *, seed: int | None = None,
             time_limit: float | None = None, callback: Callback | None = None) -> Result:
        """Search the time-expanded lattice for the minimum total cost."""
        started = time.perf_counter()
        lattice = _prepare(self.name, self.params, scenario, seed)
        if isinstance(lattice, Result):
            return lattice
        step_dt = lattice_step_times(lattice, scenario)
        bucket, buckets, horizon = self._buckets(lattice, scenario, step_dt)
        table = ThreatTable.from_scenario(scenario)
        check_cores = table.count > 0 and bool(
            ((table.params[:, P_CORE] + scenario.uav.radius) > 0).any())
        speed = scenario.uav.speed
        t_origin = scenario.start_time
        t_start = t_origin + float(
            np.linalg.norm(lattice.xy[lattice.start_node] - lattice.start)) / speed
        t_goal = float(np.linalg.norm(lattice.goal - lattice.xy[lattice.goal_node])) / speed
        search = time.perf_counter()
        cost, nodes, expanded = space_time_astar(
            lattice.neighbors, lattice.xy, step_dt, lattice.start_node, lattice.goal_node,
            lattice.start, lattice.goal, t_origin, t_start, t_goal, scenario.costs.fuel_weight,
            check_cores, scenario.uav.radius, *table.arrays(), bucket, buckets)
        stats = {"expanded": int(expanded), "search_time_s": time.perf_counter() - search,
                 "states": lattice.size * buckets, "time_bucket_s": bucket,
                 "horizon_steps": horizon, "frame": lattice.frame,
                 "lattice": [lattice.ncols, lattice.nrows], "spacing": lattice.spacing,
                 "exact": scenario.time_model == "step", "search_cost": cost}
        if not math.isfinite(cost):
            stats["plan_time_s"] = time.perf_counter() - started
            return finish(self.name, scenario, seed, self.params, None, Status.UNREACHABLE,
                          f"no path within {horizon} moves", stats=stats)
        path = lattice_path(lattice, nodes, scenario, step_dt)
        stats["plan_time_s"] = time.perf_counter() - started
        return finish(self.name, scenario, seed, self.params, path, Status.SUCCESS,
                      stats=stats)
