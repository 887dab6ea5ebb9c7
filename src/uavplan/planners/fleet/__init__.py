"""Planning a fleet of UAVs in one airspace (docs/model.md, "Fleets"): prioritized planning
(the default, fast, neither complete nor optimal) or conflict-based search (the joint optimum
of small fleets, proved with an exact single-UAV planner), each vehicle planned by one
single-UAV planner and the fleet scored by the one evaluator."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Literal

from uavplan.errors import ParameterError
from uavplan.planners.base import CancelToken, Planner, check_run_arguments, run_seed
from uavplan.planners.fleet.conflicts import Constraint, conflict_based_search
from uavplan.planners.fleet.prioritized import prioritized_planning
from uavplan.planners.fleet.result import FleetResult, VehicleRun, vehicle_seed, vehicle_threat
from uavplan.world.core import World

__all__ = ["FLEET_METHODS", "Constraint", "FleetResult", "VehicleRun", "conflict_based_search",
           "plan_fleet", "prioritized_planning", "vehicle_seed", "vehicle_threat"]

#: How a fleet can be planned: ``prioritized`` (one vehicle after another, re-ordered on
#: failure) and ``cbs`` (conflict-based search from the prioritized plan).
FLEET_METHODS = ("prioritized", "cbs")


def plan_fleet(world: World, planner: Planner, *,
               method: Literal["prioritized", "cbs"] = "prioritized", seed: int | None = None,
               time_limit: float | None = None, order: Sequence[str] | None = None,
               max_orderings: int | None = None, max_nodes: int | None = None,
               cancel: CancelToken | None = None,
               progress: Callable[[int, int], None] | None = None) -> FleetResult:
    """Plan every vehicle of ``world``'s fleet with ``planner`` by ``method``.

    ``time_limit`` is the whole fleet's budget and ``cancel`` stops the run (both methods);
    ``order`` and ``max_orderings`` steer prioritized planning
    (:func:`prioritized_planning`), ``max_nodes`` caps the conflict-based search
    (:func:`conflict_based_search`) and is refused for the other; ``progress(done, total)``
    is told as the plan advances. Without a ``seed`` one is drawn and recorded
    (:func:`~uavplan.planners.base.run_seed`); each vehicle's is drawn from it.
    """
    check_run_arguments(seed, time_limit)
    seed = run_seed(seed, planner.specs)
    time_limit = None if time_limit is None else float(time_limit)  # a numpy float too
    if method == "prioritized":
        if max_nodes is not None:
            raise ParameterError(f"planner {planner.name}", "max_nodes", "only for "
                                 "method 'cbs' (conflict-based search)", max_nodes)
        return prioritized_planning(world, planner, seed=seed, time_limit=time_limit,
                                    order=order, max_orderings=max_orderings, cancel=cancel,
                                    progress=progress)
    if method == "cbs":
        if order is not None or max_orderings is not None:
            raise ParameterError(f"planner {planner.name}", "order", "only for method "
                                 "'prioritized': conflict-based search plans in no order",
                                 list(order or ()) or max_orderings)
        return conflict_based_search(world, planner, seed=seed, time_limit=time_limit,
                                     max_nodes=max_nodes, cancel=cancel, progress=progress)
    raise ParameterError(f"planner {planner.name}", "method",
                         f"must be one of {', '.join(FLEET_METHODS)}", method)
