"""Time limits on long mobile-threat tracks, this tree against a base revision, side by side.

Recorded tracks are long: one report a second for an hour is 3,600 knots. Each case places
N threats with K-knot trajectories (each a slow loop over 500 s, so that a move sits between
two knots far along its track) on a 100 m map at 1 m, built through the Python API (a scenario
file holds at most 250,000 values), and plans it with ``--time-limit`` 2 s in a fresh process
per tree, the trees alternating. *wall* is the ``plan`` call from entry to return (final
scoring included), *plan_time_s* what the result reports.

    .venv/bin/python benchmarks/bench_long_tracks.py --base c483258 [--limit 2] [--out NAME]
        [--planners optimal] [--cases 1000x2,1000x5000]

Writes benchmarks/results/long_tracks.md (or NAME.md there).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

from _machine import compared_trees, comparison_parser, write_results

RESULTS = Path(__file__).parent / "results" / "long_tracks.md"
CASES = ((200, 5000), (1000, 5000))
PLANNERS = ("aco-apf", "optimal")
#: What each process runs: build the case, plan it once to load the kernels, then the timed plan.
MEASURE = """
import json, sys, time
import numpy as np
from uavplan import Problem, Scenario
from uavplan.planners import get_planner

planner, count, knots, limit = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), float(sys.argv[4])
rng = np.random.default_rng(3)
t = np.linspace(0.0, 500.0, knots)
threats = []
for k in range(count):
    cx, cy = rng.uniform(5, 95, 2)
    track = np.column_stack([t, cx + 8 * np.cos(t / 20 + k), cy + 8 * np.sin(t / 25 + k)])
    threats.append({"trajectory": track.tolist(), "radius": 3.0, "core_radius": 1.0})
scenario = Scenario.model_validate({
    "schema_version": 1, "name": "long-tracks", "map": {"xmin": 0, "xmax": 100, "ymin": 0,
    "ymax": 100}, "start": [2, 50], "goal": [98, 50], "uav": {"speed": 1.0, "radius": 0.0},
    "grid": {"resolution": 1.0, "frame": "aligned"}, "static_threats": [],
    "mobile_threats": threats})
problem = Problem.from_scenario(scenario)
get_planner(planner).plan(problem, time_limit=0.1, seed=1)
tick = time.perf_counter()
result = get_planner(planner).plan(problem, time_limit=limit, seed=1)
wall = time.perf_counter() - tick
print(json.dumps({"wall": wall, "plan": result.stats.plan_time_s, "status": result.status.value,
                  "iterations": result.stats.iterations,
                  "cost": result.metrics.total_cost if result.metrics else None}))
"""


def measure(src: Path, planner: str, count: int, knots: int, limit: float) -> dict:
    """One process's measurement with the package at ``src``."""
    env = {**os.environ, "PYTHONPATH": str(src)}
    out = subprocess.run([sys.executable, "-c", MEASURE, planner, str(count), str(knots),
                          str(limit)], env=env, capture_output=True, text=True,
                         check=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def _cases(text: str) -> list[tuple[int, int]]:
    """``THREATSxKNOTS,...`` as (threats, knots) pairs."""
    return [(int(count), int(knots)) for count, knots in
            (case.split("x") for case in text.split(","))]


def main() -> None:
    parser = comparison_parser(__doc__)
    parser.add_argument("--limit", type=float, default=2.0, help="--time-limit of each plan")
    parser.add_argument("--out", default=RESULTS.stem,
                        help="name of the results file in benchmarks/results, without .md")
    parser.add_argument("--planners", default=",".join(PLANNERS),
                        help="comma-separated planners")
    parser.add_argument("--cases", type=_cases, default=list(CASES),
                        help="comma-separated THREATSxKNOTS")
    args = parser.parse_args()
    rows = []
    command = " ".join(sys.argv[1:])
    with compared_trees(args.base) as (base, trees):
        for count, knots in args.cases:
            for planner in args.planners.split(","):
                found = {label: measure(src, planner, count, knots, args.limit)
                         for label, src in trees.items()}
                cells = [f"{r['wall']:.2f} s ({r['plan']:.2f} s) {r['status']}"
                         + ("" if r["iterations"] is None else f", {r['iterations']} iterations")
                         + ("" if r["cost"] is None else f", cost {r['cost']:.6f}")
                         for r in found.values()]
                rows.append(f"| {count} × {knots:,} | {planner} | {' | '.join(cells)} |")
    write_results(RESULTS.with_stem(args.out), "Time limits on long mobile-threat tracks", [
        f"`benchmarks/bench_long_tracks.py {command}`: threats × knots on a "
        f"100 m map at 1 m, `plan` with a {args.limit:g} s time limit after one that loads "
        "the kernels; each cell is the wall time of the call (the result's plan_time_s), its "
        "status, for the colony its iterations, and the evaluator's total cost of the path.",
        "",
        f"| threats × knots | planner | base ({base}) | this tree |",
        "|---|---|---|---|",
        *rows,
    ])


if __name__ == "__main__":
    main()
