"""The same seed gives the same path and cost on every machine (docs/model.md, "Same answer on
every machine"): costs pinned to the last bit and paths by a digest of their bytes, for every
lattice planner in both frames, 2-D and 3-D, the population planners (short runs, and
full-length runs of each) and a warm-started closed-loop flight. CI runs this file as is and
again with numpy's AVX2 and AVX-512 kernels off (NPY_DISABLE_CPU_FEATURES) and OpenBLAS's
kernel for a CPU without FMA (OPENBLAS_CORETYPE=Sandybridge); the values held unchanged on an
AVX-512 machine, with those kernels off, with OpenBLAS's Katmai and Sandy Bridge kernels and
with NUMBA_CPU_NAME=generic."""

from __future__ import annotations

import hashlib

import numpy as np
import pytest

from uavplan import bundled_scenario, load_scenario
from uavplan.experiments.simulate import simulate
from uavplan.model.scenario import scenario_from_dict
from uavplan.planners import get_planner
from uavplan.planners.smoothing import smooth_result
from uavplan.world.core import Problem, World

pytestmark = pytest.mark.pinned

#: Short colony runs (SHORT), pinned as the ants' own paths (COLONY: no corridor search) and
#: with the default corridor search after them (CORRIDOR).
SHORT = {"ants": 12, "iterations": 15}
COLONY = SHORT | {"corridor": 0}
POPULATION = {"pop_size": 10, "iterations": 8}

#: (scenario, planner, frame) → (total cost, sha1 of the waypoints' bytes)[:12].
PINNED: dict[tuple[str, str, str | None], tuple[float, str]] = {
    ('paper-set1-mixed', 'aco', 'aligned'): (29.87437693888107, '18ffb0737639'),
    ('paper-set1-mixed', 'aco', 'map'): (22.834864828886182, '28382a2b98a2'),
    ('paper-set1-mixed', 'aco-apf', 'aligned'): (20.60367059244377, 'b58c496bd7f4'),
    ('paper-set1-mixed', 'aco-apf', 'map'): (20.957700270871943, 'd211c85520f7'),
    ('paper-set1-mixed', 'astar', 'aligned'): (29.732981690113313, '06bddf4ecfc0'),
    ('paper-set1-mixed', 'astar', 'map'): (23.083840632943286, 'cd63b43d2541'),
    ('paper-set1-mixed', 'cmaes', None): (69.51530560204814, '9e8b4d34dfe6'),
    ('paper-set1-mixed', 'optimal', 'aligned'): (18.850110078671253, '5c5daa43e578'),
    ('paper-set1-mixed', 'optimal', 'map'): (19.396003624808998, 'bd2bbbfd05f7'),
    ('paper-set1-mixed', 'pso', None): (46.87595310916665, '95c3780ed73e'),
    ('paper-set2-mixed-3d', 'aco', 'aligned'): (21.144337833283224, '2f3825f7f64d'),
    ('paper-set2-mixed-3d', 'aco', 'map'): (21.201325562686737, 'e512585e2356'),
    ('paper-set2-mixed-3d', 'aco-apf', 'aligned'): (19.440659808152272, '08a1edd32c4f'),
    ('paper-set2-mixed-3d', 'aco-apf', 'map'): (18.250130490507043, 'eba9c6987add'),
    ('paper-set2-mixed-3d', 'astar', 'aligned'): (17.71603392081813, '78513aa9dd20'),
    ('paper-set2-mixed-3d', 'astar', 'map'): (21.194688924293715, '7d67601ea873'),
    ('paper-set2-mixed-3d', 'optimal', 'aligned'): (16.106636192034546, '9418154d41ba'),
    ('paper-set2-mixed-3d', 'optimal', 'map'): (16.782871982530473, '417648325e65'),
    ('paper-set2-mixed-3d', 'pso', None): (60.79969532230082, 'be7eb84d0e8f'),
    ('paper-set3-mobile', 'aco', 'aligned'): (16.106175064505162, '861674a5191a'),
    ('paper-set3-mobile', 'aco', 'map'): (19.762858367999584, 'b8d40e54861a'),
    ('paper-set3-mobile', 'aco-apf', 'aligned'): (17.58991177693496, 'd9d1e822f690'),
    ('paper-set3-mobile', 'aco-apf', 'map'): (20.20646665008864, '401e9433c797'),
    ('paper-set3-mobile', 'astar', 'aligned'): (16.106175064505162, '861674a5191a'),
    ('paper-set3-mobile', 'astar', 'map'): (17.825136288515072, 'f822b3f02146'),
    ('paper-set3-mobile', 'optimal', 'aligned'): (16.0888348162006, 'd89849b31e74'),
    ('paper-set3-mobile', 'optimal', 'map'): (17.599133262299386, 'bcdd65931ea0'),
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


#: SHORT colony runs with their default corridor search after them (the exact search within 3
#: steps of the ants' best path): (total cost, digest).
CORRIDOR: dict[tuple[str, str, str], tuple[float, str]] = {
    ('paper-set1-mixed', 'aco', 'aligned'): (18.850110078671253, '5c5daa43e578'),
    ('paper-set1-mixed', 'aco', 'map'): (19.396003624808998, 'bd2bbbfd05f7'),
    ('paper-set1-mixed', 'aco-apf', 'aligned'): (18.850110078671253, '5c5daa43e578'),
    ('paper-set1-mixed', 'aco-apf', 'map'): (19.396003624808998, 'bd2bbbfd05f7'),
    ('paper-set2-mixed-3d', 'aco', 'aligned'): (16.558168922734055, 'b4866dedbc18'),
    ('paper-set2-mixed-3d', 'aco', 'map'): (16.782871982530473, '417648325e65'),
    ('paper-set2-mixed-3d', 'aco-apf', 'aligned'): (16.558168922734055, 'b4866dedbc18'),
    ('paper-set2-mixed-3d', 'aco-apf', 'map'): (16.782871982530473, '417648325e65'),
    ('paper-set3-mobile', 'aco', 'aligned'): (16.0888348162006, 'd89849b31e74'),
    ('paper-set3-mobile', 'aco', 'map'): (17.599133262299386, 'bcdd65931ea0'),
    ('paper-set3-mobile', 'aco-apf', 'aligned'): (16.0888348162006, 'd89849b31e74'),
    ('paper-set3-mobile', 'aco-apf', 'map'): (17.690613203725995, 'cada53da7732'),
}


@pytest.mark.parametrize(("name", "planner", "frame"), sorted(CORRIDOR))
def test_a_colony_run_with_its_corridor_search_is_the_same_everywhere(name: str, planner: str,
                                                                       frame: str) -> None:
    problem = Problem.from_scenario(load_scenario(bundled_scenario(name)))
    result = get_planner(planner, **SHORT, frame=frame).plan(problem, seed=3)
    assert result.stats.extras["corridor_rounds"] >= 1
    assert (result.metrics.total_cost, _digest(result.path.waypoints)) == CORRIDOR[
        (name, planner, frame)]


#: Full-length population runs (the planners' defaults, 40 × 150, seed 1) on paper-set3-mobile:
#: a last-bit difference in an optimiser's step compounds over the generations, so short runs
#: would not show one (with numpy's exp and power and the cma package, `pso`, `ga`, `fa` and
#: `cmaes` each ended elsewhere with AVX-512 off).
LONG_RUNS: dict[str, tuple[float, str]] = {
    'cmaes': (16.967699182807397, 'e8cb770a18c9'),
    'de': (16.996055361228414, '35dccce36ad2'),
    'fa': (16.971076082284924, '9bd6ca16b170'),
    'ga': (17.070122210692357, 'd8010daea18d'),
    'pso': (17.104252641034087, 'a6b95ef28f9e'),
}


@pytest.mark.parametrize("planner", sorted(LONG_RUNS))
def test_a_full_population_run_is_the_same_everywhere(planner: str) -> None:
    problem = Problem.from_scenario(load_scenario(bundled_scenario("paper-set3-mobile")))
    result = get_planner(planner).plan(problem, seed=1)
    assert (result.metrics.total_cost, _digest(result.path.waypoints)) == LONG_RUNS[planner]


#: Smoothed colony paths (``plan --smooth``: shortcuts, then scipy's B-spline fit, accepted
#: or not by the evaluator), 12 ants × 15 iterations, seed 3: (total cost, digest).
SMOOTHED: dict[tuple[str, str], tuple[float, str]] = {
    ('paper-set1-mixed', 'aco'): (21.41880833952574, '5003d01696'),
    ('paper-set1-mixed', 'aco-apf'): (19.181930754516756, 'a9508bae32'),
    ('paper-set2-mixed-3d', 'aco'): (19.955400843095873, '92dd3db12a'),
    ('paper-set2-mixed-3d', 'aco-apf'): (17.083436737931912, '6dfa81c26b'),
    ('paper-set3-mobile', 'aco'): (16.4954612407146, 'f458891282'),
    ('paper-set3-mobile', 'aco-apf'): (16.4954612407146, 'f458891282'),
}


@pytest.mark.parametrize(("name", "planner"), sorted(SMOOTHED))
def test_a_smoothed_path_is_the_same_everywhere(name: str, planner: str) -> None:
    problem = Problem.from_scenario(load_scenario(bundled_scenario(name)))
    smoothed = smooth_result(problem, get_planner(planner, **COLONY).plan(problem, seed=3))
    assert (smoothed.metrics.total_cost, _digest(smoothed.path.waypoints)[:10]) == SMOOTHED[
        (name, planner)]


#: The warm-started closed-loop flight: (flown cost under the truth, replans, digest).
FLIGHT: tuple[float, int, str] = (17.39707314289849, 2, 'fb05da9c72ae')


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
