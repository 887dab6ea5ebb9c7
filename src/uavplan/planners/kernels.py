"""Compiled kernels of the ant colony: the ants' walks (eqs. 11–13) and the pheromone update
(eqs. 14–15).

Randomness: every ant of every iteration gets its own 64-bit seed drawn from the run's numpy
SeedSequence and walks on a SplitMix64 stream of it, so a result depends on the seed alone and
not on how many threads walk the ants.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit, prange

from uavplan.evaluate import subpath_threat_cost
from uavplan.potential import field_from_states, threat_states_at
from uavplan.threats import first_core_entered

__all__ = [
    "ANT_DEAD_END",
    "ANT_STEP_LIMIT",
    "ANT_SUCCESS",
    "CORE_MARGIN",
    "HISTORY_FIELDS",
    "ColonyState",
    "WalkSpec",
    "deposit",
    "new_colony_state",
    "run_iterations",
    "uniform",
    "walk_colony",
]

ANT_SUCCESS, ANT_DEAD_END, ANT_STEP_LIMIT = 0, 1, 2
#: Planners keep this far clear of a core, so the evaluator accepts every move they allow.
CORE_MARGIN = 1e-9
#: Columns of the per-iteration history that :func:`run_iterations` writes.
HISTORY_FIELDS = ("best_cost", "best_length", "mean_length", "success_rate", "dead_end_rate")
BEST_NODES, BEST_KEY, BEST_LENGTH, BEST_COST = range(4)


class WalkSpec(NamedTuple):
    """What the kernels read, fixed for one run: lattice, heuristic, clocks, threats, rules."""

    neighbors: np.ndarray
    xy: np.ndarray
    step_len: np.ndarray
    step_dt: np.ndarray
    node_cost: np.ndarray
    eta_beta: np.ndarray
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


class ColonyState(NamedTuple):
    """What the kernels change: pheromone, random states, per-ant outputs, best-so-far path.

    ``best`` holds [node count, key (length or cost), length, total cost] of the best path;
    ``counters`` holds [ant-steps so far, iterations since the best improved].
    """

    tau: np.ndarray
    seeds: np.ndarray
    visited: np.ndarray
    scratch: np.ndarray
    threat_scratch: np.ndarray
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


def new_colony_state(ants: int, nodes: int, max_steps: int, tau0: float, seed: int | None,
                     threats: int = 0) -> ColonyState:
    """Fresh run state: τ = τ0, one SplitMix64 state per ant from the run's SeedSequence."""
    rng = np.random.default_rng(np.random.SeedSequence(seed))
    return ColonyState(
        tau=np.full((nodes, 8), tau0),
        seeds=rng.integers(0, 2**64, size=ants, dtype=np.uint64),
        visited=np.zeros((ants, nodes), dtype=bool),
        scratch=np.zeros((ants, 8)),
        threat_scratch=np.zeros((ants, 2, threats, 3)),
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
        counters=np.zeros(2, dtype=np.int64),
    )


@njit(cache=True, nogil=True)
def uniform(state: np.ndarray) -> float:
    """Next uniform [0, 1) double of a SplitMix64 stream held in ``state[0]`` (uint64)."""
    z = state[0] + np.uint64(0x9E3779B97F4A7C15)
    state[0] = z
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    z = z ^ (z >> np.uint64(31))
    return float(z >> np.uint64(11)) * (1.0 / 9007199254740992.0)


@njit(cache=True, nogil=True, inline="always")
def _power(x: float, exponent: float) -> float:
    """x ** exponent, by repeated squaring when the exponent is a small whole number."""
    if exponent == math.floor(exponent) and 0.0 <= exponent <= 64.0:
        result = 1.0
        n = int(exponent)
        while n:
            if n & 1:
                result *= x
            x *= x
            n >>= 1
        return result
    return x ** exponent


@njit(cache=True, nogil=True, inline="always")
def _transition_weights(cur: int, clock: float, weights: np.ndarray, threats: np.ndarray,
                        visited: np.ndarray, tau: np.ndarray, spec: WalkSpec) -> float:
    """Fill ``weights[d] = τ_ij^α η_ij^β`` over the allowed moves (eqs. 11–13); return the sum.

    η_ij = 1 / (ε + move_weight·d_ij + λ_T d_ij c_mob(mid_ij, t_mid) + node_cost[j]). With
    move_weight = λ_T = 0 it depends on j alone and ``eta_beta[j]`` holds η_j^β precomputed:
    the classic η_j = 1/‖j − D‖ of MODEL §7; otherwise it is the APF heuristic of MODEL §8.
    Moves of one parity of :data:`~uavplan.grid.OFFSETS` (axis, diagonal) share a duration, so
    the threats are placed once per parity in ``threats`` (2 × n × 3 work space).
    """
    xy, step_len, step_dt = spec.xy, spec.step_len, spec.step_dt
    dynamic = spec.move_weight > 0.0 or spec.lambda_t > 0.0
    if spec.lambda_t > 0.0:  # threats at the middle of an axis (0) and a diagonal (1) move
        for parity in range(2):
            threat_states_at(clock + 0.5 * step_dt[parity], spec.knot_start, spec.knots,
                             spec.threat_params, threats[parity])
    total = 0.0
    for d in range(8):
        weights[d] = 0.0
        j = spec.neighbors[cur, d]
        if j < 0 or visited[j]:
            continue
        t_next = clock + step_dt[d]
        if spec.check_cores and first_core_entered(
                xy[cur, 0], xy[cur, 1], clock, xy[j, 0], xy[j, 1], t_next, spec.uav_radius,
                CORE_MARGIN, spec.knot_start, spec.knots, spec.threat_params) >= 0:
            continue
        if dynamic:
            g = spec.move_weight * step_len[d] + spec.node_cost[j]
            if spec.lambda_t > 0.0:
                fx, fy = field_from_states(0.5 * (xy[cur, 0] + xy[j, 0]),
                                           0.5 * (xy[cur, 1] + xy[j, 1]), threats[d & 1],
                                           spec.threat_params)
                g += spec.lambda_t * step_len[d] * math.hypot(fx, fy)
            eta_b = _power(1.0 / (spec.eps + g), spec.beta)
        else:
            eta_b = spec.eta_beta[j]
        t = tau[cur, d]
        w = _power(t, spec.alpha) * eta_b
        weights[d] = w
        total += w
    return total


@njit(cache=True, nogil=True)
def _roulette(weights: np.ndarray, total: float, state: np.ndarray) -> int:
    """Draw a move with probability weights[d] / total (eq. 11)."""
    r = uniform(state) * total
    chosen = -1
    for d in range(8):
        if weights[d] > 0.0:
            chosen = d
            r -= weights[d]
            if r < 0.0:
                return d
    return chosen


@njit(cache=True, nogil=True)
def _path_cost(path: np.ndarray, moves: np.ndarray, n: int, spec: WalkSpec
               ) -> tuple[float, float]:
    """(length, total cost I of eq. 8) of S → path[0..n-1] → D with the ant's clock, the UAV
    leaving S at ``t_origin``."""
    xy, step_dt, step_len = spec.xy, spec.step_dt, spec.step_len
    start, goal, t_start, t_goal = spec.start, spec.goal, spec.t_start, spec.t_goal
    t_origin = spec.t_origin
    knot_start, knots, params = spec.knot_start, spec.knots, spec.threat_params
    length = 0.0
    threat = 0.0
    sx, sy = start[0], start[1]
    x0, y0 = xy[path[0], 0], xy[path[0], 1]
    if t_start > t_origin:
        length += math.hypot(x0 - sx, y0 - sy)
        threat += subpath_threat_cost(sx, sy, t_origin, x0, y0, t_start, knot_start, knots,
                                      params)
    clock = t_start
    for i in range(n - 1):
        d = moves[i]
        x1, y1 = xy[path[i + 1], 0], xy[path[i + 1], 1]
        threat += subpath_threat_cost(x0, y0, clock, x1, y1, clock + step_dt[d], knot_start,
                                      knots, params)
        length += step_len[d]
        clock += step_dt[d]
        x0, y0 = x1, y1
    if t_goal > 0.0:
        length += math.hypot(goal[0] - x0, goal[1] - y0)
        threat += subpath_threat_cost(x0, y0, clock, goal[0], goal[1], clock + t_goal, knot_start,
                                      knots, params)
    return length, threat + spec.fuel_weight * length


@njit(cache=True, nogil=True)
def _path_length(path: np.ndarray, moves: np.ndarray, n: int, spec: WalkSpec) -> float:
    """Length of S → path[0..n-1] → D."""
    xy = spec.xy
    length = math.hypot(xy[path[0], 0] - spec.start[0], xy[path[0], 1] - spec.start[1])
    for i in range(n - 1):
        length += spec.step_len[moves[i]]
    return length + math.hypot(spec.goal[0] - xy[path[n - 1], 0],
                               spec.goal[1] - xy[path[n - 1], 1])


@njit(cache=True, nogil=True)
def _walk_ant(a: int, spec: WalkSpec, st: ColonyState) -> None:
    """Ant ``a`` walks from the start node until it reaches the goal node, meets a dead end,
    or uses ``max_steps`` moves (Step 3); its path, status and length go to ``st``."""
    state = st.seeds[a:a + 1]
    weights = st.scratch[a]
    seen = st.visited[a]
    paths, moves = st.paths[a], st.moves[a]
    cur = spec.start_node
    clock = spec.t_start
    n = 1
    paths[0] = cur
    seen[cur] = True
    taken = 0
    status = ANT_STEP_LIMIT
    while taken < spec.max_steps:
        if cur == spec.goal_node:
            break
        total = _transition_weights(cur, clock, weights, st.threat_scratch[a], seen, st.tau,
                                    spec)
        taken += 1
        if total <= 0.0:
            if not spec.backtrack or n == 1:
                status = ANT_DEAD_END
                break
            n -= 1
            clock -= spec.step_dt[moves[n - 1]]
            cur = paths[n - 1]
            continue
        d = _roulette(weights, total, state)
        j = spec.neighbors[cur, d]
        moves[n - 1] = d
        paths[n] = j
        n += 1
        clock += spec.step_dt[d]
        seen[j] = True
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
            st.length[a], st.cost[a] = _path_cost(paths, moves, n, spec)
        else:
            st.length[a] = _path_length(paths, moves, n, spec)
    seen[:] = False


@njit(cache=True, parallel=True)
def walk_colony(spec: WalkSpec, st: ColonyState) -> None:
    """One iteration's walks, one ant per prange index (eqs. 11–13).

    Each ant draws from its own SplitMix64 state ``st.seeds[a]``, so the outcome does not
    depend on the number of threads.
    """
    for a in prange(st.seeds.shape[0]):
        _walk_ant(a, spec, st)


@njit(cache=True)
def deposit(tau: np.ndarray, rho: float, q: float, paths: np.ndarray, moves: np.ndarray,
            lengths: np.ndarray, status: np.ndarray, quality: np.ndarray,
            elite_nodes: np.ndarray, elite_moves: np.ndarray, elite_count: int,
            elite_amount: float) -> None:
    """τ ← (1 − ρ) τ + Σ_t Δτ^t with Δτ^t = Q / quality_t on the edges of each successful ant
    (eqs. 14–15; quality is the length L_t, or the total cost I_t for ACO + APF), plus
    ``elite_amount`` on the first ``elite_count`` nodes' edges of the best-so-far path (the
    Elitist Ant System; 0 = off)."""
    tau *= 1.0 - rho
    for a in range(paths.shape[0]):
        if status[a] != ANT_SUCCESS:
            continue
        amount = q / quality[a]
        for i in range(lengths[a] - 1):
            tau[paths[a, i], moves[a, i]] += amount
    if elite_amount > 0.0:
        for i in range(elite_count - 1):
            tau[elite_nodes[i], elite_moves[i]] += elite_amount


@njit(cache=True)
def _record_best(spec: WalkSpec, st: ColonyState) -> bool:
    """Keep the iteration's best ant when it beats the best-so-far path; True if it did."""
    key = st.cost if spec.optimise_cost else st.length
    a = -1
    for i in range(key.shape[0]):
        if st.status[i] == ANT_SUCCESS and (a < 0 or key[i] < key[a]):
            a = i
    if a < 0 or key[a] >= st.best[BEST_KEY]:
        return False
    n = st.lengths[a]
    st.best_nodes[:n] = st.paths[a, :n]
    st.best_moves[:n] = st.moves[a, :n]
    st.best[BEST_NODES] = n
    st.best[BEST_KEY] = key[a]
    if spec.optimise_cost:
        st.best[BEST_LENGTH], st.best[BEST_COST] = st.length[a], st.cost[a]
    else:
        st.best[BEST_LENGTH], st.best[BEST_COST] = _path_cost(st.paths[a], st.moves[a], n, spec)
    return True


@njit(cache=True)
def run_iterations(spec: WalkSpec, st: ColonyState, count: int, history: np.ndarray) -> int:
    """Run up to ``count`` iterations (walks, best-so-far, deposit) and write one history row
    each (:data:`HISTORY_FIELDS`); stop early on stagnation. Returns the iterations run."""
    for it in range(count):
        walk_colony(spec, st)
        improved = _record_best(spec, st)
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
        elite = spec.elitist * spec.q / st.best[BEST_KEY] if st.best[BEST_NODES] > 0 else 0.0
        deposit(st.tau, spec.rho, spec.q, st.paths, st.moves, st.lengths, st.status, quality,
                st.best_nodes, st.best_moves, int(st.best[BEST_NODES]), elite)
        if spec.stagnation > 0 and st.counters[1] >= spec.stagnation:
            return it + 1
    return count
