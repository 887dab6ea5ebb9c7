"""The colony planners (docs/model.md §7–8): kernel against eqs. 11–15, seeds, statuses, quality."""

from __future__ import annotations

import itertools
import json
import math

import numpy as np
import pytest
from scipy.stats import chisquare

from conftest import DATA, crowded_scenario, make_scenario
from uavplan import Status, bundled_scenario, load_scenario
from uavplan.evaluation.evaluate import evaluate
from uavplan.model.scenario import scenario_from_dict
from uavplan.planners import get_planner
from uavplan.planners.base import CancelToken
from uavplan.planners.colony.kernels import (
    ANT_SUCCESS,
    HISTORY_FIELDS,
    MIN_QUALITY,
    ColonyState,
    WalkSpec,
    bound_pheromone,
    deposit,
    heuristic_table,
    move_classes,
    new_colony_state,
    run_iterations,
)
from uavplan.planners.threat_index import build_threat_index
from uavplan.world.core import Problem
from uavplan.world.geometry import in_space
from uavplan.world.lattice import build_lattice
from uavplan.world.lattice.grid import OFFSETS
from uavplan.world.potential import mobile_cost
from uavplan.world.threats import ThreatTable

EPS = 1e-6


def _one_step_spec(lattice, table, node_cost, start_node, *, move_weight, lambda_t, alpha,
                   beta, detour_unit) -> WalkSpec:
    """The walk's input for ants of one step from ``start_node`` (no goal node, no cores, no
    fuel or climb weight, no objective extras), ``static_eta`` left for the caller."""
    index = build_threat_index(lattice.xy, lattice.step_length, lattice.step_length, 0.0, 2.0,
                               0.0, *table.arrays())
    move_class, class_dt = move_classes(lattice.step_length)
    knot_start, knots, threat_params = table.arrays()
    return WalkSpec(
        neighbors=lattice.neighbors, xy=lattice.xy, node_z=lattice.node_z,
        step_len=lattice.step_length, fuel_len=lattice.step_length,
        step_dt=lattice.step_length, move_class=move_class, class_dt=class_dt,
        node_cost=node_cost, static_eta=np.zeros((0, len(OFFSETS))), move_weight=move_weight,
        lambda_t=lambda_t, eps=EPS, start_node=start_node, goal_node=-1,
        start=in_space(lattice.xy[start_node]), goal=in_space(lattice.goal), t_origin=0.0,
        t_start=0.0, t_goal=0.0, max_steps=1, backtrack=False, check_cores=False,
        uav_radius=0.0, fuel_weight=1.0, climb_weight=0.0, optimise_cost=False,
        knot_start=knot_start, knots=knots, threat_params=threat_params, alpha=alpha, beta=beta,
        rho=0.5, q=1.0, elitist=0.0, stagnation=0, tau_ratio=0.0, detour_unit=detour_unit,
        with_extras=False, move_extra=np.zeros((1, 1)), start_extra=0.0, goal_extra=0.0,
        node_bucket=index.node_bucket, index_offsets=index.offsets, index_ids=index.ids,
        index_knots=index.knots_from, buckets=index.buckets, slice_t0=index.t0,
        slice_dt=index.dt, slices=index.slices, threat_speed=index.speed,
        move_time=index.move_time, move_travel=index.move_travel)


def _walk_once(spec: WalkSpec, state: ColonyState) -> None:
    """One iteration of the colony's compiled loop: every ant walks once (then the deposit)."""
    run_iterations(spec, state, 1, np.zeros((1, len(HISTORY_FIELDS))), None)


def _first_moves(lattice, tau, node_cost, move_weight, lambda_t, table, alpha, beta, ants,
                 start_node):
    """Walk `ants` one-step ants from `start_node` and return the direction each chose."""
    spec = _one_step_spec(lattice, table, node_cost, start_node, move_weight=move_weight,
                          lambda_t=lambda_t, alpha=alpha, beta=beta, detour_unit=0.0)
    spec = spec._replace(static_eta=heuristic_table(spec, (1 / (EPS + node_cost)) ** beta))
    state = new_colony_state(spec, ants, 1.0, 7)
    state.tau[:] = tau
    _walk_once(spec, state)
    return state.moves[:, 0]


def test_classic_transition_frequencies_follow_eq_11() -> None:
    scenario = make_scenario(static_threats=[], mobile_threats=[], start=[0.5, 0.5],
                             goal=[4.5, 3.5], map={"xmin": 0, "xmax": 5, "ymin": 0, "ymax": 4},
                             grid={"resolution": 1.0, "frame": "map"})
    lattice = build_lattice(scenario)
    centre = 1 * lattice.ncols + 1  # (col 1, row 1) at (1.5, 1.5): all 8 moves allowed
    tau = np.ones((lattice.size, 8))
    tau[centre] = [1.0, 2.0, 0.5, 1.5, 1.0, 3.0, 0.25, 1.0]
    node_cost = np.linalg.norm(lattice.xy - lattice.goal, axis=1)
    alpha, beta = 1.3, 2.0
    # Hand-computed eq. 11: P_d ∝ τ_d^α η_d^β, η = 1/(‖j − D‖ + ε), D = (4.5, 3.5). The
    # neighbours E, NE, N, NW, W, SW, S, SE of (1.5, 1.5) lie (2, 2), (2, 1), (3, 1), (4, 1),
    # (4, 2), (4, 3), (3, 3), (2, 3) from D:
    dist = [math.sqrt(8), math.sqrt(5), math.sqrt(10), math.sqrt(17), math.sqrt(20), 5.0,
            math.sqrt(18), math.sqrt(13)]
    weights = np.array([tau[centre, d] ** alpha * (1 / (dist[d] + EPS)) ** beta
                        for d in range(8)])
    expected = weights / weights.sum()
    ants = 60_000
    chosen = _first_moves(lattice, tau, node_cost, 0.0, 0.0, ThreatTable.from_threats([]),
                          alpha, beta, ants, centre)
    counts = np.bincount(chosen, minlength=8)
    assert chisquare(counts, expected * ants).pvalue > 1e-3
    # and the test has power: a different β is rejected
    wrong = np.array([tau[centre, d] ** alpha * (1 / dist[d]) ** 1.5 for d in range(8)])
    assert chisquare(counts, wrong / wrong.sum() * ants).pvalue < 1e-6


def test_apf_transition_frequencies_follow_eq_11_with_the_apf_heuristic() -> None:
    scenario = make_scenario(static_threats=[], start=[0.5, 0.5], goal=[2.5, 2.5],
                             map={"xmin": 0, "xmax": 3, "ymin": 0, "ymax": 3},
                             grid={"resolution": 1.0, "frame": "map"},
                             mobile_threats=[{"center": [2.2, 1.0], "velocity": [0.0, 0.3],
                                              "radius": 2.0, "weight": 2.0}])
    lattice = build_lattice(scenario)
    table = ThreatTable.from_scenario(scenario)
    centre, lambda_t, w_f = 4, 1.5, 1.0
    h = w_f * np.linalg.norm(lattice.xy - lattice.goal, axis=1)
    tau = np.ones((lattice.size, 8))
    # η_ij = 1 / (ε + w_F d_ij + λ_T d_ij c_mob(mid, t_mid) + h_j) (docs/model.md §8),
    # t_mid = d_ij / 2.
    weights = []
    for d in range(8):
        j = lattice.neighbors[centre, d]
        d_ij = lattice.step_length[d]
        mid = 0.5 * (lattice.xy[centre] + lattice.xy[j])
        c = float(mobile_cost(mid, d_ij / 2, table))
        weights.append((1 / (EPS + w_f * d_ij + lambda_t * d_ij * c + h[j])) ** 3.0)
    expected = np.array(weights) / sum(weights)
    ants = 60_000
    chosen = _first_moves(lattice, tau, h, w_f, lambda_t, table, 1.0, 3.0, ants, centre)
    counts = np.bincount(chosen, minlength=8)
    assert chisquare(counts, expected * ants).pvalue > 1e-3


def test_one_pheromone_update_equals_eqs_14_and_15() -> None:
    tau = np.full((4, 8), 2.0)
    paths = np.array([[0, 1, 3, 0], [0, 2, 0, 0], [0, 1, 0, 0]])
    moves = np.array([[0, 2, 0, 0], [2, 0, 0, 0], [0, 0, 0, 0]])
    lengths = np.array([3, 2, 2])
    status = np.array([ANT_SUCCESS, ANT_SUCCESS, 1])  # the third ant died
    quality = np.array([4.0, 5.0, np.inf])
    deposit(tau, 0.25, 2.0, paths, moves, lengths, status, quality, np.zeros(0, dtype=np.int64),
            np.zeros(0, dtype=np.int64), 0, 0.0)
    # τ ← (1 − 0.25)·2 = 1.5 everywhere; ant 0 adds Q/L = 2/4 = 0.5 on (0, E) and (1, N);
    # ant 1 adds 2/5 = 0.4 on (0, N); the dead ant adds nothing.
    expected = np.full((4, 8), 1.5)
    expected[0, 0] += 0.5
    expected[1, 2] += 0.5
    expected[0, 2] += 0.4
    np.testing.assert_allclose(tau, expected)


@pytest.mark.parametrize("name", ["aco", "aco-apf"])
def test_same_seed_same_result_different_seed_different_path(name) -> None:
    scenario = load_scenario(bundled_scenario("paper-set1-mixed"))
    planner = get_planner(name, ants=20, iterations=30, corridor=0)
    a = planner.plan(Problem.from_scenario(scenario), seed=11)
    b = planner.plan(Problem.from_scenario(scenario), seed=11)
    c = planner.plan(Problem.from_scenario(scenario), seed=12)
    assert a.to_dict()["path"] == b.to_dict()["path"]
    assert a.history == b.history
    assert a.path.waypoints.shape != c.path.waypoints.shape or not np.array_equal(
        a.path.waypoints, c.path.waypoints)


@pytest.mark.parametrize("name", ["aco", "aco-apf"])
def test_threads_do_not_change_the_result(name) -> None:
    scenario = load_scenario(bundled_scenario("paper-set2-mixed"))
    one = get_planner(name, ants=16, iterations=20, corridor=0,
                      threads=1).plan(Problem.from_scenario(scenario), seed=5)
    two = get_planner(name, ants=16, iterations=20, corridor=0,
                      threads=2).plan(Problem.from_scenario(scenario), seed=5)
    assert one.to_dict()["path"] == two.to_dict()["path"]


@pytest.mark.parametrize("name", ["aco", "aco-apf"])
def test_result_contract(name) -> None:
    scenario = load_scenario(bundled_scenario("paper-set3-mixed"))
    planner = get_planner(name, ants=20, iterations=60, snapshots=(10, 50))
    result = planner.plan(Problem.from_scenario(scenario), seed=2)
    assert result.status is Status.SUCCESS and result.metrics.feasible
    np.testing.assert_allclose(result.path.waypoints[0], scenario.start)
    np.testing.assert_allclose(result.path.waypoints[-1], scenario.goal)
    assert (np.diff(result.path.times) > 0).all()
    again = evaluate(Problem.from_scenario(scenario), result.path.waypoints, result.path.times)
    assert again == result.metrics
    objective = "best_length" if name == "aco" else "best_cost"  # what each variant minimises
    best = [c for c in result.history[objective] if c is not None]
    assert all(b2 <= b1 + 1e-12 for b1, b2 in itertools.pairwise(best))
    assert len(result.history["success_rate"]) == 60
    assert set(result.snapshots) == {10, 50}
    assert result.stats.extras["ant_steps"] > 0 and result.stats.iterations == 60
    stats = result.stats  # load/compile time apart from setup and search
    assert stats.compile_time_s >= 0 and stats.extras["search_cpu_s"] > 0
    assert stats.plan_time_s >= stats.setup_time_s + stats.search_time_s
    assert result.seed == 2 and result.params["ants"] == 20
    straight = evaluate(Problem.from_scenario(scenario), [scenario.start, scenario.goal])
    assert result.metrics.length >= straight.length - 1e-9


def test_aco_apf_has_lower_mean_threat_cost_than_aco_on_the_mixed_sets() -> None:
    """The paper's comparison of the two colonies' own search (no corridor search after it)."""
    seeds = range(10)
    for i in (1, 2, 3):
        scenario = load_scenario(bundled_scenario(f"paper-set{i}-mixed"))
        cost = {name: np.mean([get_planner(name, iterations=200,
                                           corridor=0).plan(Problem.from_scenario(scenario),
                                                            seed=s)
                               .metrics.threat_cost for s in seeds])
                for name in ("aco", "aco-apf")}
        assert cost["aco-apf"] < cost["aco"], (i, cost)


def _classic_grid(tmp_path):
    grid = np.array(json.loads((DATA / "classic-aco-grid" / "grid.json").read_text()),
                    dtype=np.uint8)
    np.save(tmp_path / "grid.npy", grid)
    return scenario_from_dict({"name": "classic-aco-grid", "start": [0.5, 0.5],
                               "goal": [19.5, 19.5],
                               "occupancy": {"file": "grid.npy", "format": "npy"}},
                              base_dir=tmp_path)


def test_classic_grid_median_within_one_percent_of_the_optimum(tmp_path) -> None:
    scenario = _classic_grid(tmp_path)
    planner = get_planner("aco", ants=50, iterations=100, corridor=0)
    lengths = [planner.plan(Problem.from_scenario(scenario),
                            seed=s).metrics.length for s in range(11)]
    assert np.median(lengths) <= 37.899 * 1.01
    assert min(lengths) >= 37.899 - 1e-3  # no path beats the optimum


def test_start_goal_and_reachability_statuses(tmp_path) -> None:
    inside = make_scenario(start=[5.0, 4.5])
    problem = Problem.from_scenario(inside)
    assert get_planner("aco", iterations=5).plan(problem).status is Status.INVALID_START
    assert get_planner("aco-apf", iterations=5).plan(
        Problem.from_scenario(make_scenario(goal=[5.0, 4.5]))).status is Status.INVALID_GOAL
    ring = [{"center": [9.0 + 1.6 * math.cos(a), 8.0 + 1.6 * math.sin(a)], "radius": 0.6}
            for a in np.linspace(0, 2 * math.pi, 16, endpoint=False)]
    enclosed = make_scenario(static_threats=ring)
    for name in ("aco", "aco-apf"):
        result = get_planner(name).plan(Problem.from_scenario(enclosed), seed=1)
        assert result.status is Status.UNREACHABLE and result.path is None


def test_cancel_returns_the_best_path_so_far() -> None:
    scenario = load_scenario(bundled_scenario("paper-set1-mobile"))

    def interrupt(info) -> None:
        if info.iteration == 5:
            raise KeyboardInterrupt

    result = get_planner("aco-apf", ants=10).plan(Problem.from_scenario(scenario), seed=1,
                                                  callback=interrupt)
    assert result.status is Status.CANCELLED and result.metrics.feasible
    assert result.stats.iterations == 5


def test_a_cancel_in_the_iteration_that_stagnates_stands() -> None:
    """A cancel that arrives in the iteration whose best stops improving ends the run as
    cancelled and nothing runs after it: the stagnation must not replace it (the corridor
    search then ran after the cancel)."""
    scenario = load_scenario(bundled_scenario("paper-set1-mobile"))
    token = CancelToken()
    best: list[float] = []

    def cancel_when_flat(info) -> None:
        if best and info.best_cost >= best[-1]:
            token.cancel()
        best.append(info.best_cost)

    result = get_planner("aco-apf", ants=10, stagnation=1).plan(
        Problem.from_scenario(scenario), seed=1, callback=cancel_when_flat, cancel=token)
    assert token.cancelled
    assert result.status is Status.CANCELLED and result.stats.termination == "cancelled"
    assert "corridor_rounds" not in result.stats.extras and result.metrics.feasible


def test_a_cancel_in_the_last_iteration_stands() -> None:
    """A cancel that arrives with the last iteration of the budget ends the run as cancelled,
    not as a run that used its iterations (which went on to the corridor search)."""
    scenario = load_scenario(bundled_scenario("paper-set1-mobile"))
    token = CancelToken()

    def cancel_at_the_end(info) -> None:
        if info.iteration == info.iterations:
            token.cancel()

    result = get_planner("aco-apf", ants=10, iterations=6).plan(
        Problem.from_scenario(scenario), seed=1, callback=cancel_at_the_end, cancel=token)
    assert result.status is Status.CANCELLED and result.stats.termination == "cancelled"
    assert result.stats.iterations == 6 and "corridor_rounds" not in result.stats.extras


def test_time_limit_and_stagnation_stop_the_run() -> None:
    scenario = load_scenario(bundled_scenario("paper-set1-mobile"))
    timed = get_planner("aco", ants=10, iterations=10**6).plan(Problem.from_scenario(scenario),
                                                               seed=1, time_limit=0.3)
    assert timed.stats.termination == "time_limit" and timed.ok
    flat = get_planner("aco", ants=10, iterations=10**6,
                       stagnation=15).plan(Problem.from_scenario(scenario), seed=1)
    assert flat.stats.termination == "stagnation" and flat.ok


def test_mobile_cores_are_never_entered() -> None:
    scenario = load_scenario(bundled_scenario("paper-set2-mixed"))
    cored = scenario.model_copy(update={"mobile_threats": [
        t.model_copy(update={"core_radius": 1.0}) for t in scenario.mobile_threats]})
    for name in ("aco", "aco-apf"):
        result = get_planner(name, ants=20, iterations=50).plan(Problem.from_scenario(cored),
                                                                seed=3)
        assert result.ok and result.metrics.min_mobile_clearance > 0


@pytest.mark.parametrize(("params", "field"), [
    ({"rho": 1.0}, "rho"), ({"rho": 0.0}, "rho"), ({"ants": 0}, "ants"),
    ({"iterations": 0}, "iterations"), ({"alpha": -1}, "alpha"), ({"beta": -0.5}, "beta"),
    ({"colour": 1}, "colour"),
])
def test_bad_parameters_name_the_field(params, field) -> None:
    from uavplan import ScenarioError

    with pytest.raises(ScenarioError, match=f": {field}: "):
        get_planner("aco", **params)


@pytest.mark.parametrize(("name", "settings", "track_knots"), [
    ("aco-apf", {}, 3), ("aco", {}, 3),
    ("aco-apf", {"eta": "cost_to_go", "dead_end": "die", "heuristic": "euclidean"}, 3),
    ("aco-apf", {}, 400), ("aco", {}, 400),
])
def test_the_threat_index_never_changes_a_walk(name, settings, track_knots) -> None:
    """Nor where the scans of a long track start: without the index every threat's knots are
    scanned from its first."""
    scenario = crowded_scenario(track_knots)
    runs = [get_planner(name, ants=12, iterations=15, threat_index=on, **settings)
            .plan(Problem.from_scenario(scenario), seed=9) for on in (True, False)]
    assert runs[0].ok
    assert runs[0].to_dict()["path"] == runs[1].to_dict()["path"]
    assert runs[0].history == runs[1].history
    assert runs[0].stats.extras["ant_steps"] == runs[1].stats.extras["ant_steps"]


def test_zero_fuel_weight_minimises_the_threat_cost_alone() -> None:
    scenario = load_scenario(bundled_scenario("paper-set1-mixed"))
    free_fuel = scenario.model_copy(update={"costs": scenario.costs.model_copy(
        update={"fuel_weight": 0.0})})
    priced = get_planner("aco-apf", iterations=100).plan(Problem.from_scenario(scenario), seed=0)
    free = get_planner("aco-apf", iterations=100).plan(Problem.from_scenario(free_fuel), seed=0)
    assert free.ok and free.metrics.feasible
    assert free.metrics.fuel_cost == 0.0
    assert free.metrics.total_cost == free.metrics.threat_cost
    assert free.metrics.threat_cost < priced.metrics.threat_cost  # 0 here; > 1 with w_F = 1
    assert math.isfinite(free.history["best_cost"][-1])


def test_a_path_of_no_cost_deposits_a_finite_amount() -> None:
    tau = np.ones((2, 8))
    deposit(tau, 0.5, 1.0, np.array([[0, 1]]), np.array([[0, 0]]), np.array([2]),
            np.array([ANT_SUCCESS]), np.array([0.0]), np.zeros(0, dtype=np.int64),
            np.zeros(0, dtype=np.int64), 0, 0.0)
    assert tau[0, 0] == 0.5 + 1.0 / MIN_QUALITY and np.isfinite(tau).all()


def test_the_paper_preset_sets_the_papers_rules_unless_a_parameter_is_given() -> None:
    paper = get_planner("aco-apf", preset="paper").params
    assert (paper.eta, paper.heuristic, paper.dead_end, paper.elitist, paper.tau_ratio,
            paper.corridor) == ("cost_to_go", "euclidean", "die", 0.0, 0.0, 0)
    assert get_planner("aco", preset="paper", elitist=2.0).params.elitist == 2.0
    defaults = get_planner("aco").params
    assert (defaults.eta, defaults.heuristic, defaults.dead_end, defaults.corridor) == (
        "detour", "geodesic", "backtrack", 3)


def test_the_detour_form_follows_eq_11_with_the_hand_computed_heuristic() -> None:
    scenario = make_scenario(static_threats=[], mobile_threats=[], start=[0.5, 0.5],
                             goal=[4.5, 3.5], map={"xmin": 0, "xmax": 5, "ymin": 0, "ymax": 4},
                             grid={"resolution": 1.0, "frame": "map"})
    lattice = build_lattice(scenario)
    centre = 1 * lattice.ncols + 1
    h = np.linalg.norm(lattice.xy - lattice.goal, axis=1)
    table = ThreatTable.from_threats([])
    unit, beta = 2.0, 3.0
    spec = _one_step_spec(lattice, table, h, centre, move_weight=1.0, lambda_t=0.0, alpha=1.0,
                          beta=beta, detour_unit=unit)
    spec = spec._replace(static_eta=heuristic_table(spec, h))
    ants = 60_000
    state = new_colony_state(spec, ants, 1.0, 3)
    _walk_once(spec, state)
    counts = np.bincount(state.moves[:, 0], minlength=8)
    # η_d = 1 / (1 + max(0, d_ij + ‖j − D‖ − ‖i − D‖) / u), ‖i − D‖ = √13 from (1.5, 1.5)
    dist = np.array([math.sqrt(8), math.sqrt(5), math.sqrt(10), math.sqrt(17), math.sqrt(20),
                     5.0, math.sqrt(18), math.sqrt(13)])
    step = np.array([1, math.sqrt(2)] * 4)
    eta = 1 / (1 + np.maximum(0, step + dist - math.sqrt(13)) / unit)
    expected = eta**beta / (eta**beta).sum()
    assert chisquare(counts, expected * ants).pvalue > 1e-3


def test_max_min_bounds_clamp_every_edge_by_hand() -> None:
    tau = np.array([[0.01, 0.5, 3.0, 1.0]])
    bound_pheromone(tau, 2.0, 10.0)  # [τ_max / ratio, τ_max] = [0.2, 2]
    np.testing.assert_array_equal(tau, [[0.2, 0.5, 2.0, 1.0]])


def test_threads_do_not_change_a_walk_among_cored_threats() -> None:
    scenario = crowded_scenario()
    one, two = (get_planner("aco-apf", ants=16, iterations=10,
                            threads=t).plan(Problem.from_scenario(scenario), seed=3)
                for t in (1, 2))
    assert one.ok and one.metrics.feasible
    assert one.to_dict()["path"] == two.to_dict()["path"] and one.history == two.history


def test_the_per_ant_memory_model_is_what_the_colony_allocates() -> None:
    from uavplan.planners.colony.aco import ACOAPF
    from uavplan.planners.colony.engine import _ant_bytes, _walk_spec
    from uavplan.world.core import Problem

    def per_ant(state) -> int:
        return sum(a.nbytes for a in state._asdict().values() if isinstance(a, np.ndarray)
                   and a.ndim >= 1 and a.shape[0] == 7)

    scenario = crowded_scenario()
    world = Problem.from_scenario(scenario)
    planner = ACOAPF(max_steps=300)
    lattice = world.lattice("aligned")
    spec = _walk_spec(planner.setup(world, lattice, world.goal_distance("aligned")), world,
                      planner.params, 0)
    state = new_colony_state(spec, 7, 1.0, seed=1)
    threats, classes = len(scenario.mobile_threats), len(spec.class_dt)
    assert threats > 0 and classes == 2
    assert per_ant(state) == _ant_bytes(7, 300, threats, 8, classes)
