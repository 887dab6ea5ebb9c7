"""SPSO's own 3-D benchmark (examples/spso/spso-benchmark.yaml), scored by its own cost
(F = 5·J1 + J2 + 10·J3 + J4, the evaluator's objective, equal to MyCost.m): the population
planners on SPSO's encoding size (10 interior nodes), started at random and from the shortest
lattice path (``initial=lattice``), within a wall-clock budget per run, each path then handed
to ``--max-nodes 10`` (the cheapest path of at most 10 interior waypoints along it);
``optimal`` on the whole F, the exact optimum over the paths of its lattice (every lattice node
a waypoint, so J2, J3 and J4 are charged at each), then the same choice along it; and
``aco-apf`` on the whole F on the same lattice, with its defaults and without its corridor
search (``corridor: 0``, the ants' own path), then the same choice.

    .venv/bin/python benchmarks/bench_spso.py [--seeds 1 2 3] [--time-limit 50] [--jobs 2]

Each run is one ``uavplan plan ... --json`` process (its kernels load before its clock starts;
``plan_time_s`` is the clock). SPSO itself, run as shipped (500 particles × 200 iterations,
three seeds), scored 4,686–4,741 in 29–48 minutes each. Goal (the issue): ≤ 4,650 in ≤ 60 s.
Writes benchmarks/results/spso.md.
"""

from __future__ import annotations

import functools
import json
import statistics
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

from _machine import bench_parser, write_results

ROOT = Path(__file__).resolve().parents[1]
RESULTS = Path(__file__).parent / "results" / "spso.md"
SCENARIO = ROOT / "examples" / "spso" / "spso-benchmark.yaml"
PLANNERS = ("pso", "cmaes")
STARTS = ("random", "lattice")
GOAL_COST, GOAL_S = 4650.0, 60.0
TERRAIN = ROOT / "examples" / "spso" / "chrismas-terrain.npy"


@functools.cache
def _grounds() -> tuple[Any, np.ndarray]:
    """The scenario's ground as the evaluator reads it, and the terrain's pixels."""
    from uavplan.model.scenario import load_scenario
    from uavplan.world.core import Problem

    return (Problem.from_scenario(load_scenario(SCENARIO)).validity.band_ground,
            np.load(TERRAIN))


def mycost(waypoints: list[list[float]]) -> float:
    """MyCost.m (its port in tests/spso_mycost.py) on a path's interior nodes, heights above
    the ground taken under each node as the evaluator takes them (bilinear on the pixels)."""
    sys.path.insert(0, str(ROOT / "tests"))
    from spso_mycost import my_cost

    ground, heights = _grounds()
    inner = np.asarray(waypoints, dtype=float)[1:-1]
    above = inner[:, 2] - ground.height_at(inner[:, 0], inner[:, 1])
    return my_cost(list(inner[:, 0]), list(inner[:, 1]), list(above), heights)


def run(planner: str, initial: str, seed: int, time_limit: float) -> tuple[dict, float]:
    """One plan's JSON result and the process's wall time (s) less its kernels' loading."""
    command = [sys.executable, "-m", "uavplan.cli.main", "plan", str(SCENARIO), "--planner",
               planner, "--seed", str(seed), "--set", "waypoints=10", "--set",
               f"initial={initial}", "--iterations", "1000000", "--time-limit",
               str(time_limit), "--max-nodes", "10", "--json"]
    started = time.perf_counter()
    done = subprocess.run(command, capture_output=True, text=True, check=False, cwd=ROOT)
    result = json.loads(done.stdout)
    return result, time.perf_counter() - started - (result["stats"].get("compile_time_s") or 0.0)


def lattice_then_fewer_nodes(planner: str, seed: int | None, **params: object
                             ) -> tuple[dict, float]:
    """A lattice planner with ``params`` on SPSO's whole objective, its path handed to the
    choice of at most 10 waypoints along it: the result's dictionary and the seconds it took,
    kernels loaded before."""
    from uavplan.model.scenario import load_scenario
    from uavplan.planners import get_planner
    from uavplan.planners.node_budget import limit_nodes
    from uavplan.world.core import Problem

    problem = Problem.from_scenario(load_scenario(SCENARIO))
    started = time.perf_counter()
    result = limit_nodes(problem, get_planner(planner, **params).plan(problem, seed=seed), 10)
    return result.to_dict(), time.perf_counter() - started - (result.stats.compile_time_s or 0)


def main() -> None:
    parser = bench_parser(__doc__)
    parser.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    parser.add_argument("--time-limit", type=float, default=50.0)
    parser.add_argument("--jobs", type=int, default=2)
    args = parser.parse_args()
    cases = [(p, i, s) for p in PLANNERS for i in STARTS for s in args.seeds]
    with ThreadPoolExecutor(args.jobs) as pool:
        results = list(pool.map(lambda case: run(*case, args.time_limit), cases))
    cases.append(("optimal", "lattice optimum", "–"))
    results.append(lattice_then_fewer_nodes("optimal", None))
    for label, params in (("aco-apf", {}), ("aco-apf, corridor 0", {"corridor": 0})):
        for seed in args.seeds:
            cases.append((label, "—", seed))
            results.append(lattice_then_fewer_nodes("aco-apf", seed, **params))
    rows = ["| planner | first population | seed | status | planner's F | F, ≤ 10 nodes "
            "| MyCost.m | nodes | length (J1) | J2 | J3 | J4 | plan s | wall s | goal met |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    best: dict[tuple[str, str], list[float]] = {}
    for (planner, initial, seed), (result, wall) in zip(cases, results, strict=True):
        metrics, stats = result["metrics"], result["stats"]
        terms = metrics["terms"]
        cost = metrics["total_cost"]
        planned = stats.get("unlimited_total_cost", cost)
        best.setdefault((planner, initial), []).append(cost)
        met = cost <= GOAL_COST and wall <= GOAL_S
        rows.append(f"| {planner} | {initial} | {seed} | {result['status']} | {planned:.1f} "
                    f"| {cost:.1f} | {mycost(result['path']['waypoints']):.1f} "
                    f"| {metrics['waypoints'] - 2} "
                    f"| {terms['length']:.1f} | {terms['danger_band']:.2f} "
                    f"| {terms['altitude_deviation']:.3f} "
                    f"| {terms['turn'] + terms['climb_angle_change']:.1f} "
                    f"| {stats['plan_time_s']:.1f} | {wall:.1f} | {'yes' if met else 'no'} |")
    rows += ["", "| planner | first population | median F, ≤ 10 nodes | best F |",
             "|---|---|---|---|"]
    rows += [f"| {planner} | {initial} | {statistics.median(costs):.1f} | {min(costs):.1f} |"
             for (planner, initial), costs in best.items()]
    note = (f"`benchmarks/bench_spso.py`: {len(args.seeds)} seeds per row, 10 interior "
            f"waypoints, time limit {args.time_limit:g} s per run, {args.jobs} runs at a time, "
            f"each then `--max-nodes 10`; wall s is the whole command less its kernels' "
            f"loading (the planner's time limit, the choice of waypoints and the scoring). "
            f"J4 is the turn and climb-angle-change terms together. `optimal`'s F is the "
            f"exact minimum over the paths of its lattice (10 m, every node a waypoint): a "
            f"floor for lattice paths, not for paths of 10 nodes, which pay J2–J4 at fewer "
            f"places; `aco-apf` (no time limit) plans the same lattice, with its defaults and "
            f"with `corridor: 0` (the ants' own path, without the exact search around it). "
            f"Goal: F ≤ {GOAL_COST:,.0f} in ≤ {GOAL_S:g} s (SPSO as shipped: "
            f"4,686–4,741 in 29–48 min).")
    write_results(RESULTS, "SPSO's benchmark, scored by its own cost", rows, note)


if __name__ == "__main__":
    main()
