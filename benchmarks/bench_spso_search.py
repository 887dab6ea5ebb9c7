"""How low SPSO's own cost F goes (examples/spso/spso-benchmark.yaml): a multi-start local
search over paths of 2 to 6 free interior nodes, each scored by the evaluator (F, the
scenario's objective; infeasible paths refused), to tell how far the best planners' 4,660.5
is from what any path of few nodes reaches.

Each start puts k nodes at random stations along the straight line from start to goal,
offset across it (normal, σ = ``--spread`` m), 150 m above the ground (where J3 is 0); then
Nelder–Mead (adaptive) and Powell polish the nodes' x, y and height above the ground. Not a
proof of optimality: a bound on what this search finds in the time given.

    .venv/bin/python benchmarks/bench_spso_search.py [--seconds 600] [--jobs 2]

Writes benchmarks/results/spso_search.md.
"""

from __future__ import annotations

import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from _machine import bench_parser, write_results

ROOT = Path(__file__).resolve().parents[1]
RESULTS = Path(__file__).parent / "results" / "spso_search.md"
SCENARIO = ROOT / "examples" / "spso" / "spso-benchmark.yaml"
#: The score of a candidate the evaluator refuses (above every feasible F).
REFUSED = 1e7


def _search(seed: int, seconds: float, spread: float) -> dict:
    """One process's multi-start search: its best F, nodes and the starts it polished."""
    from scipy.optimize import minimize

    from uavplan import evaluate, load_scenario
    from uavplan.world.core import Problem

    problem = Problem.from_scenario(load_scenario(SCENARIO))
    band, ground = problem.scenario.altitude, problem.validity.band_ground
    start, goal = np.array(problem.scenario.start), np.array(problem.scenario.goal)
    line = goal[:2] - start[:2]
    across = np.array([-line[1], line[0]]) / np.linalg.norm(line)

    def path(v: np.ndarray) -> np.ndarray:
        nodes = v.reshape(-1, 3)
        z = nodes[:, 2] + ground.height_at(nodes[:, 0], nodes[:, 1])
        return np.vstack([start, np.column_stack([nodes[:, :2], z]), goal])

    def score(v: np.ndarray) -> float:
        heights = v.reshape(-1, 3)[:, 2]
        if (heights < band.min).any() or (heights > band.max).any():
            return REFUSED
        metrics = evaluate(problem, path(v))
        return metrics.total_cost if metrics.feasible else REFUSED

    rng = np.random.default_rng(seed)
    best, nodes, starts = np.inf, None, 0
    began = time.perf_counter()
    while time.perf_counter() - began < seconds:
        k = int(rng.integers(2, 7))
        stations = np.sort(rng.uniform(0.05, 0.95, k))
        xy = start[:2] + stations[:, None] * line + rng.normal(0.0, spread, k)[:, None] * across
        v = np.column_stack([xy, np.full(k, 0.5 * (band.min + band.max))]).ravel()
        if score(v) >= REFUSED:
            continue
        starts += 1
        found = minimize(score, v, method="Nelder-Mead",
                         options={"maxfev": 1500 * k, "adaptive": True})
        found = minimize(score, found.x, method="Powell", options={"maxfev": 1500 * k})
        if found.fun < best:
            best, nodes = float(found.fun), path(found.x)
    return {"seed": seed, "best": best, "nodes": None if nodes is None else nodes.tolist(),
            "starts": starts}


def main() -> None:
    parser = bench_parser(__doc__)
    parser.add_argument("--seconds", type=float, default=600.0)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--spread", type=float, default=100.0)
    args = parser.parse_args()
    seeds = list(range(1, args.jobs + 1))
    with ProcessPoolExecutor(args.jobs) as pool:
        runs = list(pool.map(_search, seeds, [args.seconds] * len(seeds),
                             [args.spread] * len(seeds)))
    rows = ["| search seed | feasible starts polished | best F | interior nodes |",
            "|---|---|---|---|"]
    for run in runs:
        inner = len(run["nodes"]) - 2 if run["nodes"] else 0
        rows.append(f"| {run['seed']} | {run['starts']} | {run['best']:.1f} | {inner} |")
    overall = min(runs, key=lambda r: r["best"])
    rows += ["", "The best path's waypoints (x, y, z):", "",
             *(f"- {np.round(p, 2).tolist()}" for p in overall["nodes"] or [])]
    note = (f"`benchmarks/bench_spso_search.py --seconds {args.seconds:g} --jobs {args.jobs} "
            f"--spread {args.spread:g}`: starts of 2–6 nodes 150 m above the ground, offset "
            f"across the straight line (σ = {args.spread:g} m), polished by Nelder–Mead and "
            f"Powell on the evaluator's F. The planners' best (benchmarks/results/spso.md): "
            f"4,660.5; the goal: 4,650.")
    write_results(RESULTS, "SPSO's cost: a multi-start local search of paths of few nodes",
                  rows, note)


if __name__ == "__main__":
    main()
