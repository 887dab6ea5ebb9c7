"""Conflict-based search of a fleet (docs/model.md, "Fleets"; Sharon, Stern, Felner &
Sturtevant 2015, in continuous time as CCBS, Andreychenko et al. 2019).

Each vehicle is first planned alone. Where two vehicles' paths come closer than the
separation, the search branches in two: in one child the first vehicle, in the other the
second, may not reach with its body into a ball of diameter just under ``separation`` at the
instant they are nearest. The ball sits on the segment between the two centres, so that both
bodies reach into it now; two bodies that both reach into it are closer than the separation,
so any conflict-free plan keeps one of them out of it and lies in one child or the other. The
constrained vehicle is planned again around every ball of its node (each one a mobile threat
with a hard core, in the airspace for that one instant), and the search takes nodes by a
lower bound on their subtree's cost (ICBS: bypass, cardinal conflicts first, the conflicts'
least rises added over vehicle-disjoint pairs).

With a single-UAV planner that minimises the vehicle's cost (``optimal``, whose runs report
whether they are ``exact``) no child costs less than its parent, so the first conflict-free
node taken off the open list is the joint optimum of the fleet on the planner's lattice,
within its horizon: the search proves it (``optimal``), exactly when every run was exact
(``time_model: step``) and to the planner's time buckets otherwise (``exact`` false). The
cheapest prioritized plan found first is an upper bound: nodes whose bound reaches it are
never expanded, and an open list that empties or rises to it proves that plan optimal;
repairs of the nodes taken lower it. Stopped early (time limit, node budget, memory cap,
Ctrl-C), the search returns the cheapest conflict-free plan it knows with the lower bound it
reached.
"""
from __future__ import annotations

import heapq
import itertools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from uavplan.errors import ParameterError
from uavplan.evaluation.fleet import SEPARATION_TOLERANCE, closest_approaches, closest_instant
from uavplan.model.scenario import MobileThreat
from uavplan.planners.base import CancelToken, Planner, check_run_arguments, is_cancelled
from uavplan.planners.fleet.prioritized import FleetClock, prioritized_on
from uavplan.planners.fleet.result import (
    FleetResult,
    fleet_of,
    scored_fleet,
    vehicle_seed,
    vehicle_threat,
)
from uavplan.planners.lattice_search import CORE_MARGIN
from uavplan.result import Path, Result, Status
from uavplan.world.core import World

__all__ = ["Constraint", "Split", "conflict_based_search"]

#: Nodes expanded before the search gives up, unless told otherwise.
DEFAULT_MAX_NODES = 2_000
#: The single-UAV statuses that stop the search, and the termination each gives it.
_STOPS = {Status.TIMEOUT: "time_limit", Status.CANCELLED: "cancelled",
          Status.MEMORY_LIMIT: "memory_limit"}
#: Fleets of at most this many vehicles start from the cheapest of every priority order.
ALL_ORDERS_UP_TO = 4
#: A child costing this little more than the incumbent (relative) cannot improve on it.
_COST_SLACK = 1e-9


@dataclass(frozen=True)
class Constraint:
    """Vehicle ``vehicle`` may not have its body within ``radius`` of ``centre`` (map
    coordinates, [x, y] or [x, y, z] as the vehicles' paths) at the instant ``time``."""

    vehicle: int
    time: float
    centre: tuple[float, ...]
    radius: float

    def threat(self) -> MobileThreat:
        """The ball as a mobile threat: a hard core of ``radius`` (the vehicle's radius is
        added as for every core), costing nothing, in the airspace at ``time`` alone."""
        return MobileThreat.model_construct(
            center=self.centre, velocity=(0.0,) * len(self.centre), radius=self.radius,
            core_radius=self.radius, weight=0.0, active=(self.time, self.time))


#: The two constraints that split one conflict, on its first and on its second vehicle.
Split = tuple[Constraint, Constraint]


@dataclass(order=True)
class _Node:
    """A node of the constraint tree: its constraints, every vehicle's run under them, the
    splits of its conflicts (earliest first) and, once tried, the two children of each.
    ``bound`` is a lower bound on the cost of every conflict-free plan in its subtree (its
    cost, raised by what its conflicts must add); nodes are taken by the least bound, then
    the fewest conflicts."""

    bound: float
    conflicts: int
    tie: int
    cost: float = field(compare=False)
    constraints: tuple[Constraint, ...] = field(compare=False)
    runs: tuple[Result, ...] = field(compare=False)
    splits: tuple[Split, ...] = field(compare=False)
    children: tuple[tuple[_Node | None, _Node | None], ...] | None = field(
        default=None, compare=False)


@dataclass
class _Search:
    """The search's counters and its stop: why it ended and the bound it reached."""

    clock: FleetClock
    max_nodes: int
    cancel: CancelToken | None
    #: Each vehicle's radius, in fleet order.
    radii: tuple[float, ...]
    expanded: int = 0
    generated: int = 0
    replans: int = 0
    duplicates: int = 0
    #: The constraint sets of the nodes generated, by their paths.
    seen: dict[tuple[tuple[bytes, bytes], ...], list[frozenset[Constraint]]] = field(
        default_factory=dict)
    #: The cheapest conflict-free plan known (its cost, and its runs unless it is the
    #: prioritized plan) and how many repairs improved it.
    upper: float = math.inf
    repaired: _Node | None = None
    repairs: int = 0
    #: Each vehicle's plan around each set of its constraints (None: no path).
    plans: dict[tuple[int, frozenset[Constraint]], Result | None] = field(default_factory=dict)
    optimizing: bool = True
    exact: bool = True
    stopped: str | None = None

    def must_stop(self) -> bool:
        """Whether the budget, the node cap or a cancel ends the search now (and why)."""
        if self.stopped is None:
            if is_cancelled(self.cancel):
                self.stopped = "cancelled"
            elif self.clock.out_of_time():
                self.stopped = "time_limit"
            elif self.expanded >= self.max_nodes:
                self.stopped = "node_limit"
        return self.stopped is not None


def conflict_based_search(world: World, planner: Planner, *, seed: int | None = None,
                          time_limit: float | None = None, max_nodes: int | None = None,
                          cancel: CancelToken | None = None,
                          progress: Callable[[int, int], None] | None = None) -> FleetResult:
    """Plan every vehicle of ``world``'s fleet with ``planner`` by conflict-based search
    (module docstring), starting from the prioritized plan as an upper bound.

    ``time_limit`` is the whole fleet's budget (the prioritized plan's included);
    ``max_nodes`` caps the constraint-tree nodes expanded (default 2,000); ``cancel`` stops
    it between replans and inside one; ``progress(expanded, max_nodes)`` is told after each
    node. ``stats`` gain ``nodes`` (expanded), ``generated``, ``replans``, ``bound`` (a lower
    bound on the fleet's least total cost, which is the plan's when it is proved),
    ``optimal`` (proved), ``incumbent_cost`` (the prioritized plan's), ``duplicates``
    (children dropped as a repeat of a node with fewer constraints), ``repairs`` (nodes
    turned into a cheaper conflict-free plan) and ``termination``.
    """
    fleet = fleet_of(world)
    check_run_arguments(seed, time_limit)
    cap = DEFAULT_MAX_NODES if max_nodes is None else max_nodes
    if isinstance(cap, bool) or not isinstance(cap, int) or cap < 1:
        raise ParameterError(f"planner {planner.name}", "max_nodes",
                             "must be a positive integer", max_nodes)
    clock = FleetClock.starting(time_limit)
    search = _Search(clock, cap, cancel,
                     tuple(world.scenario.vehicle(i).uav.radius for i in range(len(fleet.uavs))))
    incumbent, orderings = _incumbent(world, planner, seed, search)
    search.upper = incumbent.metrics.total_cost if incumbent.ok else math.inf
    first_upper = search.upper
    root = None if search.stopped is not None else _root(world, planner, seed, search)
    found: _Node | None = None
    bound = math.inf
    if root is not None:
        found, bound = _best_first(world, planner, seed, root, search, progress)
    complete = root is not None and search.stopped is None and search.optimizing
    optimal = complete and (found is not None or search.upper < math.inf)
    extras = {"nodes": search.expanded, "generated": search.generated,
              "replans": search.replans, "duplicates": search.duplicates,
              "repairs": search.repairs,
              "incumbent_cost": None if math.isinf(first_upper) else first_upper,
              "optimal": optimal, "exact": optimal and search.exact,
              "bound": None if math.isinf(bound) else bound,
              "termination": search.stopped or "complete"}
    elapsed = clock.elapsed()
    if found is None and search.repaired is not None:
        found = search.repaired
    if found is None:
        status, message = incumbent.status, incumbent.message
        if complete and not incumbent.ok:
            status = Status.UNREACHABLE
            message = (f"no conflict-free plan exists on the lattice within the planner's "
                       f"horizon: conflict-based search ran out of nodes after "
                       f"{search.expanded} ({incumbent.message})")
        return replace(incumbent, status=status, message=message, method="cbs",
                       orderings=orderings, plan_time_s=elapsed, extras=extras)
    return scored_fleet(world, planner, seed, dict(enumerate(found.runs)), Status.SUCCESS, "",
                        order=tuple(fleet.names), orderings=orderings,
                        plan_time_s=elapsed, method="cbs", extras=extras)


def _incumbent(world: World, planner: Planner, seed: int | None, search: _Search
               ) -> tuple[FleetResult, int]:
    """The search's first upper bound and how many priority orders it tried: the cheapest
    prioritized plan over every order when there are at most :data:`ALL_ORDERS_UP_TO`
    vehicles (the fleet's order first), else the prioritized plan with its re-ordering. An
    order whose first vehicle fails alone ends the trial with that plan: no order can help.
    An order cut short (time limit, cancel, memory) stops it, and says why unless an earlier
    order found a plan."""
    names = fleet_of(world).names
    orders = (itertools.permutations(names) if len(names) <= ALL_ORDERS_UP_TO else [None])
    best: FleetResult | None = None
    tried = 0
    for order in orders:
        plan = prioritized_on(world, planner, search.clock, seed=seed, order=order,
                              max_orderings=None if order is None else 1, cancel=search.cancel)
        tried += plan.orderings
        stopped = plan.status in _STOPS
        failed_alone = not plan.ok and not stopped and plan.status is not Status.NOT_FOUND
        if best is None or failed_alone or (stopped and not best.ok) or (plan.ok and (
                not best.ok or plan.metrics.total_cost < best.metrics.total_cost)):
            best = plan
        if failed_alone:
            break
        if stopped:
            search.stopped = _STOPS[plan.status]
        if search.must_stop():
            break
    assert best is not None
    return best, tried


def _root(world: World, planner: Planner, seed: int | None, search: _Search
          ) -> _Node | None:
    """Every vehicle planned alone; None when one cannot fly even alone (the prioritized
    plan says why)."""
    runs = []
    for index in range(len(fleet_of(world).uavs)):
        result = _replan(world, planner, seed, index, (), search)
        if result is None:
            return None
        runs.append(result)
    _repeats(runs, (), search)
    return _node(world, (), tuple(runs), 0, search)


def _node(world: World, constraints: tuple[Constraint, ...], runs: tuple[Result, ...],
          tie: int, search: _Search) -> _Node:
    """The node of ``runs`` under ``constraints``, its cost (its first bound) and its
    conflicts found."""
    search.generated += 1
    splits, sure = _splits(world, runs, search.radii)
    search.optimizing = search.optimizing and sure
    cost = _total(runs)
    return _Node(cost, len(splits), tie, cost, constraints, runs, splits)


def _best_first(world: World, planner: Planner, seed: int | None, root: _Node,
                search: _Search, progress: Callable[[int, int], None] | None
                ) -> tuple[_Node | None, float]:
    """The search proper: the cheapest conflict-free node below the search's upper bound (or
    None), and the lower bound on the fleet's least cost when it stopped.

    A node taken off the open list for the first time has both children of each of its
    conflicts planned (:func:`_try_children`); when that raises its bound it goes back on
    the list, and it is split only when it comes off again."""
    open_list = [root]
    ties = itertools.count(1)
    while open_list:
        if open_list[0].bound >= search.upper * (1 - _COST_SLACK) or search.must_stop():
            break
        node = heapq.heappop(open_list)
        if not node.splits:
            return node, node.cost
        if node.children is None:
            first_bound = node.bound
            _repair(world, planner, seed, node, search)
            bypass = (None if search.stopped is not None else
                      _try_children(world, planner, seed, node, ties, search))
            if search.stopped is not None:
                return None, min(search.upper, node.bound)
            if bypass is not None or node.bound > first_bound * (1 + _COST_SLACK):
                heapq.heappush(open_list, bypass or node)
                continue
        search.expanded += 1
        for child in _chosen_children(node):
            child.bound = max(child.bound, node.bound)
            if (child.bound < search.upper * (1 - _COST_SLACK)
                    and not _repeats(child.runs, child.constraints, search)):
                heapq.heappush(open_list, child)
        if progress is not None:
            progress(search.expanded, search.max_nodes)
    return None, min(search.upper, open_list[0].bound) if open_list else search.upper


def _repair(world: World, planner: Planner, seed: int | None, node: _Node,
            search: _Search) -> None:
    """Try to turn ``node`` into a conflict-free plan: a vehicle that takes part in every
    one of its conflicts is planned again around the others' paths (each a mobile threat
    with a hard core of separation + its radius, as in prioritized planning). A plan cheaper
    than the best known lowers the search's upper bound (anytime CBS)."""
    for vehicle in sorted(set.intersection(*({c.vehicle for c in split}
                                             for split in node.splits))):
        others = [vehicle_threat(world, k, run.path) for k, run in enumerate(node.runs)
                  if k != vehicle and run.path is not None]
        if search.clock.out_of_time():
            return
        result = search.clock.plan(planner, world.vehicle_problem(vehicle, others),
                                   seed=vehicle_seed(seed, vehicle), cancel=search.cancel)
        search.replans += 1
        if _stopped_by(result, search):
            return
        if not result.ok or result.path is None:
            continue
        runs = tuple(result if k == vehicle else run for k, run in enumerate(node.runs))
        cost = _total(runs)
        if cost < search.upper * (1 - _COST_SLACK) and not _splits(world, runs, search.radii)[0]:
            search.upper, search.repairs = cost, search.repairs + 1
            search.repaired = _Node(cost, 0, -1, cost, node.constraints, runs, ())


def _try_children(world: World, planner: Planner, seed: int | None, node: _Node,
                  ties: itertools.count[int], search: _Search) -> _Node | None:
    """Plan both children of every conflict of ``node`` and raise its bound by what they
    show (:func:`_conflict_floor`). A child as cheap as ``node`` with fewer conflicts is
    returned instead (bypass, Boyarski et al. 2015): ``node``'s constraints with that
    child's paths, which keep to them, replace ``node`` without branching."""
    tried = []
    for split in node.splits:
        pair = []
        for constraint in split:
            child = _child(world, planner, seed, node, constraint, next(ties), search)
            if search.stopped is not None:
                return None
            if (child is not None and child.cost <= node.cost * (1 + _COST_SLACK)
                    and child.conflicts < node.conflicts):
                return _Node(node.bound, child.conflicts, child.tie, child.cost,
                             node.constraints, child.runs, child.splits)
            pair.append(child)
        tried.append((pair[0], pair[1]))
    node.children = tuple(tried)
    node.bound = max(node.bound, node.cost + _conflict_floor(node))
    return None


def _rise(node: _Node, child: _Node | None) -> float:
    """How much a child's constraint adds to ``node``'s cost (inf when it leaves no path)."""
    return math.inf if child is None else max(child.cost - node.cost, 0.0)


def _conflict_floor(node: _Node) -> float:
    """What ``node``'s conflicts add to the cost of every conflict-free plan below it, at
    least: in each conflict one of its two vehicles keeps out of the ball, so the plan costs
    at least the smaller rise of its two children more; over conflicts of pairs that share
    no vehicle (a greedy matching, largest first) the rises add up (the weighted conflict
    graph heuristic of Felner et al. 2018 and Li et al. 2019, on the conflicts at hand)."""
    assert node.children is not None
    least = sorted(((min(_rise(node, a), _rise(node, b)), split[0].vehicle, split[1].vehicle)
                    for split, (a, b) in zip(node.splits, node.children, strict=True)),
                   reverse=True)
    used: set[int] = set()
    total = 0.0
    for rise, first, second in least:
        if rise > 0.0 and first not in used and second not in used:
            used.update((first, second))
            total += rise
    return total


def _chosen_children(node: _Node) -> list[_Node]:
    """The children of the conflict to split (ICBS): the most cardinal one, whose smaller
    rise is the largest (then the larger rise; the earliest on ties), without the children
    that have no path."""
    assert node.children is not None
    ranked = max(range(len(node.splits)), key=lambda k: (
        min(_rise(node, c) for c in node.children[k]),
        max(_rise(node, c) for c in node.children[k]), -k))
    return [child for child in node.children[ranked] if child is not None]


def _child(world: World, planner: Planner, seed: int | None, node: _Node,
           constraint: Constraint, tie: int, search: _Search) -> _Node | None:
    """``node`` with ``constraint`` added and its vehicle planned again (None when it then
    has no path)."""
    constraints = (*node.constraints, constraint)
    result = _replan(world, planner, seed, constraint.vehicle, constraints, search)
    if result is None:
        return None
    runs = list(node.runs)
    runs[constraint.vehicle] = result
    return _node(world, constraints, tuple(runs), tie, search)


def _repeats(runs: Sequence[Result], constraints: tuple[Constraint, ...], search: _Search) -> bool:
    """Whether a node with these paths and a subset of these constraints was generated
    before: every plan this one's subtree can reach, that node's can too, so it is dropped
    (and counted); otherwise it is remembered."""
    key = tuple((np.asarray(run.path.waypoints).tobytes(), np.asarray(run.path.times).tobytes())
                for run in runs if run.path is not None)
    mine = frozenset(constraints)
    earlier = search.seen.setdefault(key, [])
    if any(other <= mine for other in earlier):
        search.duplicates += 1
        return True
    earlier.append(mine)
    return False


def _replan(world: World, planner: Planner, seed: int | None, index: int,
            constraints: tuple[Constraint, ...], search: _Search) -> Result | None:
    """Vehicle ``index`` planned around its own constraints, once per set of them (nodes
    across the tree share sets); None when it finds no path (a run stopped by its limit,
    its memory cap or a cancel also stops the search)."""
    own = frozenset(c for c in constraints if c.vehicle == index)
    if (index, own) in search.plans:
        return search.plans[index, own]
    if search.stopped is not None:
        return None
    if search.clock.out_of_time():
        search.stopped = "time_limit"
        return None
    problem = world.vehicle_problem(index, [c.threat() for c in sorted(
        own, key=lambda c: (c.time, c.centre))])
    result = search.clock.plan(planner, problem, seed=vehicle_seed(seed, index),
                               cancel=search.cancel)
    search.replans += 1
    if _stopped_by(result, search):
        return None
    found = result if result.ok and result.path is not None else None
    if found is not None:
        exact = result.stats.extras.get("exact")
        search.optimizing = search.optimizing and exact is not None
        search.exact = search.exact and exact is True
    search.plans[index, own] = found
    return found


def _stopped_by(result: Result, search: _Search) -> bool:
    """Whether ``result`` was cut short (its time limit, its memory cap or a cancel, with or
    without a path): then the search stops too, since a cut-short run proves nothing."""
    termination = result.stats.termination
    if result.status in _STOPS or termination in _STOPS.values():
        search.stopped = _STOPS.get(result.status) or termination
        return True
    return False


def _total(runs: Sequence[Result]) -> float:
    """The fleet's total cost: the sum of its vehicles' costs from the evaluator."""
    return math.fsum(run.metrics.total_cost for run in runs if run.metrics is not None)


def _splits(world: World, runs: tuple[Result, ...], radii: tuple[float, ...]
            ) -> tuple[tuple[Split, ...], bool]:
    """The splits of every conflict of ``runs`` (vehicles of ``radii``; a pair closer than
    the separation, read at
    the instant its centres are nearest), earliest first: none when every pair is
    separated; and whether each split's ball holds both bodies for certain (not for a
    conflict within a few core margins of the separation, see :func:`_ball_radius`)."""
    fleet = fleet_of(world)
    paths = []
    for run in runs:
        assert run.path is not None
        paths.append(Path(world.to_local(np.asarray(run.path.waypoints, dtype=float)),
                          run.path.times))
    pairs = itertools.combinations(range(len(paths)), 2)
    found, sure = [], True
    for (i, j), approach in zip(pairs, closest_approaches(fleet.names, paths, radii),
                                strict=True):
        if approach.clearance < fleet.separation - SEPARATION_TOLERANCE:
            instant, first, second = closest_instant(paths[i], paths[j], approach.during)
            found.append((instant, _ball(world, (i, j), (radii[i], radii[j]), instant,
                                         (first, second), paths[i].waypoints.shape[1])))
            sure = sure and approach.clearance < 2 * _ball_radius(fleet.separation)
    return tuple(split for _, split in sorted(found, key=lambda item: item[0])), sure


def _ball_radius(separation: float) -> float:
    """The splitting ball's radius: a little under separation / 2, so that two bodies the
    core check finds both reaching into it (to ``CORE_MARGIN`` each) are closer than the
    separation by more than the evaluator's tolerance, for certain."""
    return (separation - SEPARATION_TOLERANCE) / 2 - 2 * CORE_MARGIN


def _ball(world: World, vehicles: tuple[int, int], radii: tuple[float, float], instant: float,
          centres: tuple[np.ndarray, np.ndarray], dimension: int) -> Split:
    """The two constraints that split a conflict of ``vehicles`` (of ``radii``) at
    ``instant``, with their ``centres`` then (:attr:`World.local` coordinates, x, y, z; the
    ball keeps the ``dimension`` of the paths' waypoints): one ball of radius ρ just under
    separation / 2 (:func:`_ball_radius`), forbidden at that instant to the first vehicle's
    body in one child and to the second's in the other. It sits on the segment between the
    centres, dividing it in the ratio ρ + each radius, so that both bodies reach into it now
    whenever the conflict's clearance is under 2ρ."""
    radius = _ball_radius(fleet_of(world).separation)
    own, other = centres
    centre = own + (other - own) * (radius + radii[0]) / (2 * radius + sum(radii))
    point = tuple(float(v) for v in world.to_map(centre[None, :dimension])[0])
    return (Constraint(vehicles[0], float(instant), point, radius),
            Constraint(vehicles[1], float(instant), point, radius))
