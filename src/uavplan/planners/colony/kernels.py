"""Compiled kernels of the ant colony: the ants' walks (eqs. 11–13) and the pheromone update
(eqs. 14–15).

Randomness: every ant of every iteration gets its own 64-bit seed drawn from the run's numpy
SeedSequence and walks on a SplitMix64 stream of it, so a result depends on the seed alone and
not on how many threads walk the ants.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba
import numpy as np
from numba import prange

from uavplan.evaluation.evaluate import subpath_threat_cost, subpath_threat_term
from uavplan.jit import njit, step_kernel
from uavplan.planners.colony.corners import CornerWalk, path_corner_cost
from uavplan.planners.lattice_search import CORE_MARGIN
from uavplan.planners.threat_index import INDEX_SLACK, index_cell
from uavplan.world.portable import scalar_power, whole_power
from uavplan.world.potential import field_from_states, threat_states_at
from uavplan.world.threats import (
    P_CORE,
    P_HAS_Z,
    farther_than,
    height_offset,
    norm3,
    origin_segment_closest,
    segment_comes_within,
    threat_position_from,
    threat_radius,
)

__all__ = [
    "ANT_DEAD_END",
    "ANT_STEP_LIMIT",
    "ANT_SUCCESS",
    "HISTORY_FIELDS",
    "MIN_QUALITY",
    "ColonyState",
    "WalkSpec",
    "bound_pheromone",
    "deposit",
    "heuristic_table",
    "iteration_best",
    "move_classes",
    "new_colony_state",
    "offer_best",
    "run_iterations",
    "uniform",
]

ANT_SUCCESS, ANT_DEAD_END, ANT_STEP_LIMIT = 0, 1, 2
#: Smallest path quality (length or cost) a deposit divides by.
MIN_QUALITY = 1e-12
#: Columns of the per-iteration history that :func:`run_iterations` writes.
HISTORY_FIELDS = ("best_cost", "best_length", "mean_length", "success_rate", "dead_end_rate")
BEST_NODES, BEST_KEY, BEST_LENGTH, BEST_COST = range(4)


class WalkSpec(NamedTuple):
    """What the kernels read, fixed for one run: lattice, heuristic, clocks, threats, rules,
    and the fields of the run's :class:`ThreatIndex` (flat: numba's parallel loops take no
    nested tuples). Moves are columns of ``neighbors``, as many as the lattice's move table
    has; moves of one *class* take the same time, ``class_dt[move_class[d]]`` = ``step_dt[d]``
    (:func:`move_classes`). ``static_eta[i, d]`` is η_ij^β of move d from node i with no mobile
    field (:func:`heuristic_table`). ``fuel_len[d]`` is the length move d costs in fuel:
    its length plus ``climb_weight`` times the height it climbs (its length in 2-D).
    ``node_z`` holds each node's altitude (0 on a plane), and ``start`` and ``goal`` are
    [x, y, z] (z 0 on a plane), so the walk never asks which dimension it is on. With
    ``with_extras``, an objective's subpath and waypoint terms add ``move_extra[i, d]`` to move
    d from node i, ``start_extra`` and ``goal_extra`` to the connectors
    (:class:`~uavplan.planners.exact.search.MoveExtras`), in η and in each ant's cost."""

    neighbors: np.ndarray
    xy: np.ndarray
    node_z: np.ndarray
    step_len: np.ndarray
    fuel_len: np.ndarray
    step_dt: np.ndarray
    move_class: np.ndarray
    class_dt: np.ndarray
    node_cost: np.ndarray
    static_eta: np.ndarray
    move_weight: float
    lambda_t: float
    eps: float
    start_node: int
    goal_node: int
    start: np.ndarray
    goal: np.ndarray
    t_origin: float
    t_start: float
    t_goal: float
    max_steps: int
    backtrack: bool
    check_cores: bool
    uav_radius: float
    fuel_weight: float
    climb_weight: float
    optimise_cost: bool
    knot_start: np.ndarray
    knots: np.ndarray
    threat_params: np.ndarray
    alpha: float
    beta: float
    rho: float
    q: float
    elitist: float
    stagnation: int
    tau_ratio: float
    detour_unit: float
    with_extras: bool
    move_extra: np.ndarray
    start_extra: float
    goal_extra: float
    node_bucket: np.ndarray
    index_offsets: np.ndarray
    index_ids: np.ndarray
    index_knots: np.ndarray
    buckets: int
    slice_t0: float
    slice_dt: float
    slices: int
    threat_speed: float
    move_time: float
    move_travel: float


class ColonyState(NamedTuple):
    """What the kernels change: pheromone, random states, per-ant outputs, best-so-far path.

    ``visited[w, k]`` equals the stamp of the walk worker thread w is running when that ant has
    visited node k: the tabu lists clear in O(1) per walk, and a thread's row stays in cache
    from one ant to the next; ``near[a]`` and ``reached[a]`` list the threats whose core or
    influence can touch ant a's next move, ``near_offsets[a, i]`` the vector from the ant's node
    to threat ``near[a, i]`` at the move's start (vertical 0 for a column), ``knot_scan[a, k]``
    the knot from which threat k's knots are scanned for the move (:class:`ThreatIndex`),
    ``threatened[a, i]``
    says whether its move i had any threat within reach (only those moves can carry eq. 9 cost)
    and, when the colony optimises the cost, ``move_threat[a, i]`` holds that move's eq. 9 cost,
    found as it was taken; ``clocks[a, i]`` is the time at the path's node i, the sum of its
    moves' durations in order (a step back reads it, never subtracts); ``best`` holds [node
    count, key (length or cost), length, total cost] of the best path; ``counters`` holds
    [ant-steps so far, iterations since the best improved, iterations walked (for the stamps)].
    """

    tau: np.ndarray
    seeds: np.ndarray
    visited: np.ndarray
    scratch: np.ndarray
    threat_scratch: np.ndarray
    near: np.ndarray
    near_offsets: np.ndarray
    reached: np.ndarray
    knot_scan: np.ndarray
    threatened: np.ndarray
    move_threat: np.ndarray
    clocks: np.ndarray
    paths: np.ndarray
    moves: np.ndarray
    lengths: np.ndarray
    status: np.ndarray
    steps: np.ndarray
    length: np.ndarray
    cost: np.ndarray
    best_nodes: np.ndarray
    best_moves: np.ndarray
    best: np.ndarray
    counters: np.ndarray


def move_classes(step_dt: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(move_class, class_dt) of :class:`WalkSpec`: the moves grouped by duration, so that a
    step places the threats once per class of moves, at the middle of each."""
    class_dt, move_class = np.unique(step_dt, return_inverse=True)
    return move_class.astype(np.int64), class_dt


def new_colony_state(spec: WalkSpec, ants: int, tau0: float, seed: int | None) -> ColonyState:
    """Fresh run state for ``spec``: τ = τ0, one SplitMix64 state per ant from the run's
    SeedSequence."""
    rng = np.random.default_rng(np.random.SeedSequence(seed))
    nodes, moves = spec.neighbors.shape
    max_steps, threats = spec.max_steps, spec.threat_params.shape[0]
    return ColonyState(
        tau=np.full((nodes, moves), tau0),
        seeds=rng.integers(0, 2**64, size=ants, dtype=np.uint64),
        visited=np.zeros((numba.config.NUMBA_NUM_THREADS, nodes), dtype=np.int64),
        scratch=np.zeros((ants, moves)),
        threat_scratch=np.zeros((ants, spec.class_dt.shape[0], threats, 4)),
        near=np.zeros((ants, threats), dtype=np.int64),
        near_offsets=np.zeros((ants, threats, 3)),
        reached=np.zeros((ants, threats), dtype=np.int64),
        knot_scan=np.zeros((ants, threats), dtype=np.int64),
        threatened=np.zeros((ants, max_steps + 1), dtype=np.bool_),
        move_threat=np.zeros((ants, max_steps + 1)),
        clocks=np.zeros((ants, max_steps + 1)),
        paths=np.zeros((ants, max_steps + 1), dtype=np.int64),
        moves=np.zeros((ants, max_steps + 1), dtype=np.int64),
        lengths=np.zeros(ants, dtype=np.int64),
        status=np.zeros(ants, dtype=np.int64),
        steps=np.zeros(ants, dtype=np.int64),
        length=np.zeros(ants),
        cost=np.zeros(ants),
        best_nodes=np.zeros(max_steps + 1, dtype=np.int64),
        best_moves=np.zeros(max_steps + 1, dtype=np.int64),
        best=np.array([0.0, math.inf, math.inf, math.inf]),
        counters=np.zeros(3, dtype=np.int64),
    )


@step_kernel
def uniform(state: np.ndarray) -> float:
    """Next uniform [0, 1) double of a SplitMix64 stream held in ``state[0]`` (uint64)."""
    z = state[0] + np.uint64(0x9E3779B97F4A7C15)
    state[0] = z
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    z = z ^ (z >> np.uint64(31))
    return float(z >> np.uint64(11)) * (1.0 / 9007199254740992.0)


@step_kernel(inline="always")
def _power(x: float, exponent: float) -> float:
    """x ** exponent, by repeated squaring when the exponent is a small whole number, else
    the portable power (:mod:`uavplan.world.portable`; the C library's ``pow`` has FMA and
    non-FMA variants chosen by CPU)."""
    if exponent == math.floor(exponent) and 0.0 <= exponent <= 64.0:
        return whole_power(x, int(exponent))
    return scalar_power(x, exponent)


@step_kernel(inline="always")
def _threat_cell(node: int, clock: float, spec: WalkSpec) -> tuple[int, int]:
    """Bounds in ``spec.index_ids`` of the threats that can matter to a move from ``node``
    starting at ``clock`` (:class:`ThreatIndex`)."""
    return index_cell(spec.node_bucket, spec.index_offsets, spec.buckets, spec.slice_t0,
                      spec.slice_dt, spec.slices, node, clock)


@step_kernel(inline="always")
def _threats_within_reach(cur: int, clock: float, lo: int, hi: int, near: np.ndarray,
                          near_offsets: np.ndarray, reached: np.ndarray, scan: np.ndarray,
                          spec: WalkSpec) -> tuple[int, int]:
    """Sort the threats ``spec.index_ids[lo:hi]`` by what they can do to a move from ``cur``
    starting at ``clock``; return (cores, reached) counts.

    ``near[:cores]`` gets those whose core (plus uav.radius) the move could touch, with their
    offsets from ``cur`` at ``clock`` in ``near_offsets[:cores]``, ``reached[:reached]`` those
    whose influence disk it could enter (R_k at either end of the longest move): a threat
    farther from ``cur`` at ``clock`` than that limit plus ``spec.move_travel`` can do neither,
    so it adds exactly nothing to the move's field or eq. 9 cost and cannot block it. Both lists
    keep the increasing k of the index. ``scan[k]`` gets the knot of each listed threat k from
    which its knots are scanned for this move (:class:`ThreatIndex`).
    """
    params = spec.threat_params
    x, y, z = spec.xy[cur, 0], spec.xy[cur, 1], spec.node_z[cur]
    t_end = clock + spec.move_time
    cores = 0
    count = 0
    for i in range(lo, hi):
        k = spec.index_ids[i]
        scan[k] = spec.index_knots[i]
        dx, dy, pz = threat_position_from(k, clock, scan[k], spec.knot_start, spec.knots, params)
        dx -= x
        dy -= y
        dz = height_offset(k, z, pz, params)
        limit = params[k, P_CORE] + spec.uav_radius
        if (spec.check_cores and limit > 0.0
                and not farther_than(dx, dy, dz, limit + CORE_MARGIN + spec.move_travel)):
            near[cores] = k
            near_offsets[cores, 0], near_offsets[cores, 1] = dx, dy
            near_offsets[cores, 2] = -dz
            cores += 1
        radius = max(threat_radius(k, clock, params), threat_radius(k, t_end, params))
        if radius > 0.0 and not farther_than(dx, dy, dz, radius + spec.move_travel):
            reached[count] = k
            count += 1
    return cores, count


@step_kernel(inline="always")
def _enters_core(cur: int, j: int, t0: float, t1: float, near: np.ndarray,
                 near_offsets: np.ndarray, count: int, spec: WalkSpec) -> bool:
    """Whether the move from node ``cur`` to ``j`` comes within core_radius + uav.radius
    (+ :data:`CORE_MARGIN`) of any threat of ``near[:count]`` (docs/model.md §4: such a move is
    forbidden).

    A threat is first bounded from below: it stays within ``spec.threat_speed`` · (t1 − t0)
    of where it was at ``t0`` (``near_offsets``) while the UAV flies the segment, so one
    farther than that plus the limit from the segment cannot be met; only the others are
    checked exactly (:func:`~uavplan.world.threats.segment_comes_within`). The bound only
    skips moves the exact check clears, so no walk changes."""
    params = spec.threat_params
    xy = spec.xy
    z0, z1 = spec.node_z[cur], spec.node_z[j]
    mx, my, mz = xy[j, 0] - xy[cur, 0], xy[j, 1] - xy[cur, 1], z1 - z0
    travel = spec.threat_speed * (t1 - t0) + INDEX_SLACK
    for i in range(count):
        k = near[i]
        limit = params[k, P_CORE] + spec.uav_radius
        ax, ay, az = near_offsets[i, 0], near_offsets[i, 1], near_offsets[i, 2]
        x, y, z = origin_segment_closest(ax, ay, az, ax - mx, ay - my,
                                         az - mz * params[k, P_HAS_Z])
        if farther_than(x, y, z, limit + CORE_MARGIN + travel):
            continue
        if segment_comes_within(xy[cur, 0], xy[cur, 1], z0, t0, xy[j, 0], xy[j, 1], z1, t1, k,
                                spec.knot_start, spec.knots, params, limit + CORE_MARGIN):
            return True
    return False


@step_kernel(inline="always")
def _move_eta(cur: int, d: int, j: int, field_cost: float, spec: WalkSpec) -> float:
    """η_ij^β of move d from ``cur`` to ``j`` (eq. 12), g_ij = move_weight·d_ij +
    node_cost[j] + ``field_cost``: 1 / (ε + g_ij) (docs/model.md §8), or with ``detour_unit`` u > 0
    the detour form 1 / (1 + max(0, g_ij − node_cost[i]) / u): what the move adds to the cost
    still to go, in units u of one step's cost, which tells good moves from bad ones as
    sharply far from the goal as near it. An objective's extras (``spec.with_extras``) add what
    the move pays for its subpath and the node it arrives at."""
    g = spec.move_weight * spec.fuel_len[d] + spec.node_cost[j] + field_cost
    if spec.with_extras:
        g += spec.move_extra[cur, d]
    if spec.detour_unit > 0.0:
        g = max(0.0, g - spec.node_cost[cur]) / spec.detour_unit
        return _power(1.0 / (1.0 + g), spec.beta)
    return _power(1.0 / (spec.eps + g), spec.beta)


@njit(cache=True)
def heuristic_table(spec: WalkSpec, eta_of_node: np.ndarray) -> np.ndarray:
    """``static_eta`` of :class:`WalkSpec`: η_ij^β of every move with no mobile field, or,
    when η depends on j alone (move_weight = λ_T = 0: the classic η_j = 1/‖j − D‖ of
    docs/model.md §7), ``eta_of_node[j]``; 0 where a move leaves the lattice."""
    table = np.zeros(spec.neighbors.shape)
    dynamic = spec.move_weight > 0.0 or spec.lambda_t > 0.0
    for i in range(table.shape[0]):
        for d in range(table.shape[1]):
            j = spec.neighbors[i, d]
            if j >= 0:
                table[i, d] = _move_eta(i, d, j, 0.0, spec) if dynamic else eta_of_node[j]
    return table


@step_kernel(inline="always")
def _transition_weights(cur: int, clock: float, weights: np.ndarray, threats: np.ndarray,
                        near: np.ndarray, near_offsets: np.ndarray, reached: np.ndarray,
                        scan: np.ndarray, visited: np.ndarray, stamp: int,
                        tau: np.ndarray, spec: WalkSpec) -> tuple[float, int]:
    """Fill ``weights[d] = τ_ij^α η_ij^β`` over the allowed moves (eqs. 11–13); return the sum
    and how many threats' influence can reach the next move (listed in ``reached``).

    η_ij is :func:`_move_eta` of g_ij = move_weight·d_ij + node_cost[j] + λ_T d_ij
    c_mob(mid_ij, t_mid), read from ``spec.static_eta`` wherever the mobile field at the
    move's middle is 0 (the same number, computed once per run).
    Of the threats the :class:`ThreatIndex` lists for this node and clock, only those within
    reach (:func:`_threats_within_reach`) are placed and checked, once per class of moves (the
    moves of one duration) at the middle of its moves, in ``threats`` (classes × n × 4: x, y, z, R).
    """
    xy, step_len, step_dt = spec.xy, spec.step_len, spec.step_dt
    lo, hi = _threat_cell(cur, clock, spec)
    cores = count = 0
    if hi > lo:
        cores, count = _threats_within_reach(cur, clock, lo, hi, near, near_offsets, reached,
                                             scan, spec)
    field = spec.lambda_t > 0.0 and count > 0
    if field:
        for c in range(spec.class_dt.shape[0]):
            threat_states_at(clock + 0.5 * spec.class_dt[c], reached, count, scan,
                             spec.knot_start, spec.knots, spec.threat_params, threats[c])
    total = 0.0
    for d in range(weights.shape[0]):
        weights[d] = 0.0
        j = spec.neighbors[cur, d]
        if j < 0 or visited[j] == stamp:
            continue
        if cores and _enters_core(cur, j, clock, clock + step_dt[d], near, near_offsets, cores,
                                  spec):
            continue
        eta_b = spec.static_eta[cur, d]
        if field:
            fx, fy, fz = field_from_states(0.5 * (xy[cur, 0] + xy[j, 0]),
                                           0.5 * (xy[cur, 1] + xy[j, 1]),
                                           0.5 * (spec.node_z[cur]
                                                  + spec.node_z[j]),
                                           threats[spec.move_class[d]], reached, count,
                                           spec.threat_params)
            if fx != 0.0 or fy != 0.0 or fz != 0.0:
                eta_b = _move_eta(cur, d, j, spec.lambda_t * step_len[d]
                                  * math.sqrt(fx * fx + fy * fy + fz * fz), spec)
        t = tau[cur, d]
        w = _power(t, spec.alpha) * eta_b
        weights[d] = w
        total += w
    return total, count


@step_kernel
def _roulette(weights: np.ndarray, total: float, state: np.ndarray) -> int:
    """Draw a move with probability weights[d] / total (eq. 11)."""
    r = uniform(state) * total
    chosen = -1
    for d in range(weights.shape[0]):
        if weights[d] > 0.0:
            chosen = d
            r -= weights[d]
            if r < 0.0:
                return d
    return chosen


@step_kernel
def _move_threat_cost(node: int, j: int, t0: float, t1: float, ids: np.ndarray, lo: int,
                      hi: int, scan: np.ndarray, spec: WalkSpec) -> float:
    """I_T(i) of eq. 9 for the lattice move from ``node`` to ``j``, summed over the threats
    ``ids[lo:hi]`` (in increasing k: those the :class:`ThreatIndex` lists for the move, or those
    :func:`_threats_within_reach` kept from them) that are within reach at its start (R_k plus
    the move plus the fastest threat's travel during it): the same value as the evaluator's
    ``subpath_threat_cost``, since every threat left out adds exactly 0. Threat k's knots are
    scanned from ``scan[k]``."""
    x0, y0, z0 = spec.xy[node, 0], spec.xy[node, 1], spec.node_z[node]
    x1, y1, z1 = spec.xy[j, 0], spec.xy[j, 1], spec.node_z[j]
    length = norm3(x1 - x0, y1 - y0, z1 - z0)
    travel = length + spec.threat_speed * (t1 - t0) + INDEX_SLACK
    params = spec.threat_params
    total = 0.0
    for i in range(lo, hi):
        k = ids[i]
        px, py, pz = threat_position_from(k, t0, scan[k], spec.knot_start, spec.knots, params)
        reach = max(threat_radius(k, t0, params), threat_radius(k, t1, params)) + travel
        if not farther_than(px - x0, py - y0, height_offset(k, z0, pz, params), reach):
            total += subpath_threat_term(k, x0, y0, z0, t0, x1, y1, z1, t1, scan[k],
                                         spec.knot_start, spec.knots, params)
    return length * total


@step_kernel
def _fill_move_threats(path: np.ndarray, moves: np.ndarray, threatened: np.ndarray,
                       move_threat: np.ndarray, n: int, spec: WalkSpec) -> None:
    """``move_threat[i]``: the eq. 9 cost of each move of S → path[0..n-1] that ``threatened``
    marks, from the threats the :class:`ThreatIndex` lists for it: for a path no ant has
    scored as it walked (the best path of a colony that ranks by length, a path offered by the
    local search)."""
    clock = spec.t_start
    for i in range(n - 1):
        d = moves[i]
        if threatened[i]:
            lo, hi = _threat_cell(path[i], clock, spec)
            move_threat[i] = _move_threat_cost(path[i], path[i + 1], clock,
                                               clock + spec.step_dt[d], spec.index_ids, lo, hi,
                                               spec.knot_start, spec)
        clock += spec.step_dt[d]


@step_kernel
def _path_cost(moves: np.ndarray, threatened: np.ndarray, move_threat: np.ndarray,
               path: np.ndarray, n: int, spec: WalkSpec, corners: CornerWalk | None
               ) -> tuple[float, float]:
    """(length, total cost I of eq. 8) of S → path[0..n-1] → D with the ant's clock, the UAV
    leaving S at ``t_origin``; only the moves ``threatened`` marks can carry eq. 9 cost
    (``move_threat``), the others add exactly 0. The fuel term counts each metre climbed
    ``climb_weight`` times on top of the length (``fuel_len``); an objective's subpath and
    waypoint terms add their extras (:func:`_path_extra`), its corner terms their charges
    (:func:`~uavplan.planners.colony.corners.path_corner_cost`)."""
    xy, step_dt, step_len = spec.xy, spec.step_dt, spec.step_len
    t_start, t_goal, t_origin = spec.t_start, spec.t_goal, spec.t_origin
    knot_start, knots, params = spec.knot_start, spec.knots, spec.threat_params
    length = 0.0
    fuel_length = 0.0
    threat = 0.0
    sx, sy, sz = spec.start[0], spec.start[1], spec.start[2]
    first, last = path[0], path[n - 1]
    x0, y0, z0 = xy[first, 0], xy[first, 1], spec.node_z[first]
    if t_start > t_origin:
        step = norm3(x0 - sx, y0 - sy, z0 - sz)
        length += step
        fuel_length += step + spec.climb_weight * max(0.0, z0 - sz)
        threat += subpath_threat_cost(sx, sy, sz, t_origin, x0, y0, z0, t_start, knot_start,
                                      knot_start, knots, params)
    clock = t_start
    for i in range(n - 1):
        d = moves[i]
        if threatened[i]:
            threat += move_threat[i]
        length += step_len[d]
        fuel_length += spec.fuel_len[d]
        clock += step_dt[d]
    if t_goal > 0.0:
        x0, y0, z0 = xy[last, 0], xy[last, 1], spec.node_z[last]
        gx, gy, gz = spec.goal[0], spec.goal[1], spec.goal[2]
        step = norm3(gx - x0, gy - y0, gz - z0)
        length += step
        fuel_length += step + spec.climb_weight * max(0.0, gz - z0)
        threat += subpath_threat_cost(x0, y0, z0, clock, gx, gy, gz, clock + t_goal, knot_start,
                                      knot_start, knots, params)
    cost = threat + spec.fuel_weight * fuel_length
    if spec.with_extras:
        cost += _path_extra(path, moves, n, spec)
    if corners is not None:
        cost += path_corner_cost(moves, n, corners)
    return length, cost


@step_kernel
def _path_extra(path: np.ndarray, moves: np.ndarray, n: int, spec: WalkSpec) -> float:
    """What an objective's subpath and waypoint terms add to S → path[0..n-1] → D: the start
    connector's, each move's and the goal connector's extras."""
    extra = spec.start_extra
    for i in range(n - 1):
        extra += spec.move_extra[path[i], moves[i]]
    return extra + spec.goal_extra


@step_kernel
def _path_length(path: np.ndarray, moves: np.ndarray, n: int, spec: WalkSpec) -> float:
    """Length of S → path[0..n-1] → D."""
    xy = spec.xy
    first, last = path[0], path[n - 1]
    length = norm3(xy[first, 0] - spec.start[0], xy[first, 1] - spec.start[1],
                   spec.node_z[first] - spec.start[2])
    for i in range(n - 1):
        length += spec.step_len[moves[i]]
    return length + norm3(spec.goal[0] - xy[last, 0], spec.goal[1] - xy[last, 1],
                          spec.goal[2] - spec.node_z[last])


@step_kernel
def _walk_ant(a: int, spec: WalkSpec, st: ColonyState, corners: CornerWalk | None) -> None:
    """Ant ``a`` walks from the start node until it reaches the goal node, meets a dead end,
    or uses ``max_steps`` moves (Step 3); its path, status and length go to ``st``, and its
    cost, scored with an objective's ``corners``, when the colony ranks by cost."""
    state = st.seeds[a:a + 1]
    weights = st.scratch[a]
    seen = st.visited[numba.get_thread_id()]
    paths, moves, flags = st.paths[a], st.moves[a], st.threatened[a]
    move_threat, clocks = st.move_threat[a], st.clocks[a]
    stamp = st.counters[2] * st.seeds.shape[0] + a + 1
    cur = spec.start_node
    clock = spec.t_start
    n = 1
    paths[0] = cur
    clocks[0] = clock
    seen[cur] = stamp
    taken = 0
    status = ANT_STEP_LIMIT
    while taken < spec.max_steps:
        if cur == spec.goal_node:
            break
        total, reaching = _transition_weights(cur, clock, weights, st.threat_scratch[a],
                                              st.near[a], st.near_offsets[a], st.reached[a],
                                              st.knot_scan[a], seen, stamp, st.tau, spec)
        taken += 1
        if total <= 0.0:
            if not spec.backtrack or n == 1:
                status = ANT_DEAD_END
                break
            n -= 1
            clock = clocks[n - 1]
            cur = paths[n - 1]
            continue
        d = _roulette(weights, total, state)
        j = spec.neighbors[cur, d]
        moves[n - 1] = d
        flags[n - 1] = reaching > 0
        if reaching and spec.optimise_cost:
            move_threat[n - 1] = _move_threat_cost(cur, j, clock, clock + spec.step_dt[d],
                                                   st.reached[a], 0, reaching, st.knot_scan[a],
                                                   spec)
        paths[n] = j
        clock += spec.step_dt[d]
        clocks[n] = clock
        n += 1
        seen[j] = stamp
        cur = j
    if cur == spec.goal_node:
        status = ANT_SUCCESS
    st.status[a] = status
    st.lengths[a] = n
    st.steps[a] = taken
    st.length[a] = np.inf
    st.cost[a] = np.inf
    if status == ANT_SUCCESS:
        if spec.optimise_cost:
            st.length[a], st.cost[a] = _path_cost(moves, flags, move_threat, paths, n, spec,
                                                  corners)
        else:
            st.length[a] = _path_length(paths, moves, n, spec)


@step_kernel
def deposit(tau: np.ndarray, rho: float, q: float, paths: np.ndarray, moves: np.ndarray,
            lengths: np.ndarray, status: np.ndarray, quality: np.ndarray,
            elite_nodes: np.ndarray, elite_moves: np.ndarray, elite_count: int,
            elite_amount: float) -> None:
    """τ ← (1 − ρ) τ + Σ_t Δτ^t with Δτ^t = Q / quality_t on the edges of each successful ant
    (eqs. 14–15; quality is the length L_t, or the total cost I_t for ACO + APF, floored at
    :data:`MIN_QUALITY` so that a path of no cost still deposits a finite amount), plus
    ``elite_amount`` on the first ``elite_count`` nodes' edges of the best-so-far path (the
    Elitist Ant System; 0 = off)."""
    tau *= 1.0 - rho
    for a in range(paths.shape[0]):
        if status[a] != ANT_SUCCESS:
            continue
        amount = q / max(quality[a], MIN_QUALITY)
        for i in range(lengths[a] - 1):
            tau[paths[a, i], moves[a, i]] += amount
    if elite_amount > 0.0:
        for i in range(elite_count - 1):
            tau[elite_nodes[i], elite_moves[i]] += elite_amount


@njit(cache=True)
def bound_pheromone(tau: np.ndarray, tau_max: float, ratio: float) -> None:
    """Clamp τ into [τ_max / ratio, τ_max] (the MAX–MIN Ant System, Stützle and Hoos 2000)."""
    tau_min = tau_max / ratio
    flat = tau.reshape(-1)
    for i in range(flat.shape[0]):
        flat[i] = min(max(flat[i], tau_min), tau_max)


#: Relative difference under which two path keys count as equal (:func:`_record_best`).
TIE_TOLERANCE = 1e-12


@njit(cache=True)
def iteration_best(spec: WalkSpec, st: ColonyState) -> int:
    """The last iteration's best successful ant (−1: none), by cost or length as the colony
    ranks; keys within a relative :data:`TIE_TOLERANCE` are ties, kept by the earlier ant."""
    key = st.cost if spec.optimise_cost else st.length
    a = -1
    for i in range(key.shape[0]):
        if st.status[i] == ANT_SUCCESS and (a < 0 or key[i] < key[a] * (1.0 - TIE_TOLERANCE)):
            a = i
    return a


@njit(cache=True)
def _record_best(spec: WalkSpec, st: ColonyState, corners: CornerWalk | None) -> bool:
    """Keep the iteration's best ant when it beats the best-so-far path; True if it did.

    Keys within a relative :data:`TIE_TOLERANCE` are ties, kept by the earlier ant and the
    earlier iteration: many lattice paths have the same cost, and rounding must not choose
    among them (a translated or rotated scenario then gives the same walks)."""
    key = st.cost if spec.optimise_cost else st.length
    a = iteration_best(spec, st)
    if a < 0 or key[a] >= st.best[BEST_KEY] * (1.0 - TIE_TOLERANCE):
        return False
    n = st.lengths[a]
    st.best_nodes[:n] = st.paths[a, :n]
    st.best_moves[:n] = st.moves[a, :n]
    st.best[BEST_NODES] = n
    st.best[BEST_KEY] = key[a]
    if spec.optimise_cost:
        st.best[BEST_LENGTH], st.best[BEST_COST] = st.length[a], st.cost[a]
    else:
        _fill_move_threats(st.paths[a], st.moves[a], st.threatened[a], st.move_threat[a], n,
                           spec)
        st.best[BEST_LENGTH], st.best[BEST_COST] = _path_cost(st.moves[a], st.threatened[a],
                                                              st.move_threat[a], st.paths[a],
                                                              n, spec, corners)
    return True


@njit(cache=True)
def offer_best(spec: WalkSpec, st: ColonyState, nodes: np.ndarray, moves: np.ndarray,
               corners: CornerWalk | None) -> bool:
    """Make the lattice path through ``nodes`` (by ``moves``: its moves' indices) the
    best-so-far when it beats it by the colony's own key (cost or length, as
    :func:`_record_best` ranks); True if it did. The colony's local search hands it the paths
    it finds; one longer than an ant's longest, or with a step that is no move (−1: a wait),
    is refused (False)."""
    n = nodes.shape[0]
    if n > st.best_nodes.shape[0] or n < 1:
        return False
    for i in range(n - 1):
        if moves[i] < 0:
            return False
    threatened = np.ones(n, dtype=np.bool_)
    move_threat = np.zeros(n)
    _fill_move_threats(nodes, moves, threatened, move_threat, n, spec)
    length, cost = _path_cost(moves, threatened, move_threat, nodes, n, spec, corners)
    key = cost if spec.optimise_cost else length
    if not key < st.best[BEST_KEY] * (1.0 - TIE_TOLERANCE):
        return False
    st.best_nodes[:n] = nodes
    st.best_moves[:n - 1] = moves[:n - 1]
    st.best[BEST_NODES] = n
    st.best[BEST_KEY] = key
    st.best[BEST_LENGTH], st.best[BEST_COST] = length, cost
    st.counters[1] = 0
    return True


@njit(cache=True, parallel=True)
def run_iterations(spec: WalkSpec, st: ColonyState, count: int, history: np.ndarray,
                   corners: CornerWalk | None) -> int:
    """Run up to ``count`` iterations (walks, best-so-far, deposit) and write one history row
    each (:data:`HISTORY_FIELDS`), the paths scored with an objective's ``corners`` (None:
    none); stop early on stagnation. Returns the iterations run.

    An iteration's walks run one ant per prange index (eqs. 11–13). Each ant draws from its
    own SplitMix64 state ``st.seeds[a]``, so the outcome does not depend on the number of
    threads; each walk's own stamp clears its tabu list. The parallel loop is here, in the
    function Python calls, and not in a compiled function this one calls: numba's cache
    reloads a function that calls a cached parallel one as a crash (numba issue 8578)."""
    for it in range(count):
        st.counters[2] += 1
        for a in prange(st.seeds.shape[0]):
            _walk_ant(a, spec, st, corners)
        improved = _record_best(spec, st, corners)
        st.counters[1] = 0 if improved else st.counters[1] + 1
        successes = 0
        dead = 0
        total_length = 0.0
        for a in range(st.status.shape[0]):
            st.counters[0] += st.steps[a]
            if st.status[a] == ANT_SUCCESS:
                successes += 1
                total_length += st.length[a]
            elif st.status[a] == ANT_DEAD_END:
                dead += 1
        ants = st.status.shape[0]
        history[it, 0] = st.best[BEST_COST]
        history[it, 1] = st.best[BEST_LENGTH]
        history[it, 2] = total_length / successes if successes else np.nan
        history[it, 3] = successes / ants
        history[it, 4] = dead / ants
        quality = st.cost if spec.optimise_cost else st.length
        found = st.best[BEST_NODES] > 0
        best_key = max(st.best[BEST_KEY], MIN_QUALITY)
        elite = spec.elitist * spec.q / best_key if found else 0.0
        deposit(st.tau, spec.rho, spec.q, st.paths, st.moves, st.lengths, st.status, quality,
                st.best_nodes, st.best_moves, int(st.best[BEST_NODES]), elite)
        if spec.tau_ratio > 0.0 and found:
            bound_pheromone(st.tau, (1.0 + spec.elitist) * spec.q / (spec.rho * best_key),
                            spec.tau_ratio)
        if spec.stagnation > 0 and st.counters[1] >= spec.stagnation:
            return it + 1
    return count
