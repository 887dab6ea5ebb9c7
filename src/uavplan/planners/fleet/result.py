"""What planning a fleet returns, whichever method planned it: one :class:`VehicleRun` per
vehicle and the fleet's metrics from the one evaluator (docs/model.md, "Fleets")."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from uavplan.errors import ParameterError
from uavplan.evaluation.evaluate import Metrics
from uavplan.evaluation.fleet import FleetMetrics, evaluate_fleet
from uavplan.planners.base import Planner
from uavplan.result import Path, Result, Status
from uavplan.world.core import World
from uavplan.world.threats import flight_threat

if TYPE_CHECKING:
    from uavplan.model.fleet import Fleet
    from uavplan.model.scenario import MobileThreat

__all__ = ["FleetResult", "VehicleRun", "fleet_of", "scored_fleet", "vehicle_seed",
           "vehicle_threat"]


@dataclass(frozen=True)
class VehicleRun:
    """One vehicle's part of a fleet plan: its planner result (None when the plan stopped
    before reaching it) and its path's metrics in its own problem, among the scenario's
    threats (None without a path)."""

    name: str
    result: Result | None
    metrics: Metrics | None

    def to_dict(self, reason: str) -> dict[str, Any]:
        """A fleet result's entry: name, status, path, metrics (and the message)."""
        if self.result is None:
            return {"name": self.name, "status": Status.NOT_FOUND.value,
                    "message": f"not planned: {reason}", "path": None, "metrics": None}
        return {"name": self.name, "status": self.result.status.value,
                "message": self.result.message,
                "path": None if self.result.path is None else self.result.path.to_dict(),
                "metrics": None if self.metrics is None else self.metrics.to_dict()}


@dataclass(frozen=True)
class FleetResult:
    """A fleet's plan: one :class:`VehicleRun` per vehicle in fleet order, the priority
    order of the last prioritized attempt, how many orders were tried, the fleet's metrics,
    and the method's own measures (``extras``: the conflict-based search's nodes and bound).

    ``status`` is ``success`` only when every vehicle succeeded and the evaluator found the
    paths feasible and every pair separated; otherwise it is the status of the vehicle that
    failed (``not_found`` when a vehicle found no path around the others in every order
    tried), and the message says which vehicle and why.
    """

    planner: str
    status: Status
    scenario: str
    seed: int | None
    message: str
    vehicles: tuple[VehicleRun, ...]
    order: tuple[str, ...]
    orderings: int
    metrics: FleetMetrics
    plan_time_s: float
    params: dict[str, Any] = field(default_factory=dict)
    method: str = "prioritized"
    extras: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.status is Status.SUCCESS and not self.metrics.feasible:
            raise ValueError("a fleet result with status success must be feasible")

    @property
    def ok(self) -> bool:
        """True when every vehicle has a path and the fleet is conflict-free."""
        return self.status is Status.SUCCESS

    def to_dict(self) -> dict[str, Any]:
        """The ``--json`` object of a fleet plan (docs/model.md, "Fleets"): the single-UAV
        fields that apply, ``fleet`` with one entry per vehicle, and ``fleet_metrics``."""
        return {
            "planner": self.planner, "status": self.status.value, "message": self.message,
            "seed": self.seed, "scenario": self.scenario, "params": self.params,
            "fleet": [run.to_dict(self.message) for run in self.vehicles],
            "fleet_metrics": self.metrics.to_dict(),
            "stats": {"plan_time_s": self.plan_time_s, "method": self.method,
                      "order": list(self.order), "orderings": self.orderings,
                      **self.extras}}


def fleet_of(world: World) -> Fleet:
    """The fleet of ``world``'s scenario, refused in one line when it has none."""
    if world.scenario.fleet is None:
        raise ParameterError(world.scenario.name, "fleet", "missing: plan_fleet plans a "
                             "scenario's fleet; plan one UAV with Planner.plan")
    return world.scenario.fleet


def vehicle_threat(world: World, index: int, path: Path) -> MobileThreat:
    """Fleet vehicle ``index`` flying ``path`` (map coordinates) as a mobile threat for the
    others (:func:`~uavplan.world.threats.flight_threat`): a hard core of the separation plus
    its radius (the other vehicle's radius is added as for every core), costing nothing."""
    radius = world.scenario.vehicle(index).uav.radius
    return flight_threat(path.waypoints, path.times, fleet_of(world).separation + radius)


def vehicle_seed(seed: int | None, index: int) -> int | None:
    """Vehicle ``index``'s seed, drawn from the fleet's (None stays None): each vehicle's run
    is reproducible and independent of the others'."""
    if seed is None:
        return None
    return int(np.random.SeedSequence([seed, index]).generate_state(1, np.uint64)[0] >> 1)


def scored_fleet(world: World, planner: Planner, seed: int | None, runs: dict[int, Result],
                 status: Status, message: str, **details: Any) -> FleetResult:
    """The fleet result of ``runs`` (by vehicle index), scored by the evaluator: every path a
    run kept that the evaluator could score, a failed run's partial path too (as ``evaluate``
    scores the written result; one whose times it refused has no metrics and stays out); a
    ``success`` the evaluator finds infeasible becomes ``infeasible``, naming the pairs too
    close. ``details`` are the remaining :class:`FleetResult` fields (order, orderings,
    plan_time_s, method, extras)."""
    fleet = world.scenario.fleet
    assert fleet is not None
    paths: list[Path | None] = [runs[i].path if i in runs and runs[i].metrics is not None
                                else None for i in range(len(fleet.uavs))]
    own, metrics = evaluate_fleet(world, paths)
    if status is Status.SUCCESS and not metrics.feasible:
        status = Status.INFEASIBLE
        message = ("the evaluator found the fleet infeasible: "
                   + ", ".join(f"{c.first}-{c.second} {c.clearance:.6g}"
                               for c in metrics.conflicts))
    return FleetResult(
        planner=planner.name, status=status, scenario=world.scenario.name, seed=seed,
        message=message,
        vehicles=tuple(VehicleRun(uav.name, runs.get(i), own[i])
                       for i, uav in enumerate(fleet.uavs)),
        metrics=metrics, params=planner.params.model_dump(mode="json"), **details)
