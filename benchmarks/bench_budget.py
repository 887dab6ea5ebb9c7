"""The colony against the exact search under a time budget on lattices of more than a million
nodes: `aco-apf` (seeds 1–3) and `optimal`, each given the same ``--time-limit``, side by side
in one run, on the scale suite's 160 m case (200 circles, 20 cored threats) at 0.15 m.

    .venv/bin/python benchmarks/bench_budget.py [--budgets 1 5] [--maps 11 12]

Each row is one `plan` call after the kernels are loaded; *seconds* is the whole call. The
set-up (lattice, distance field, APF table) is part of the time limit but is not interrupted,
so a budget shorter than it is overrun by it. Writes benchmarks/results/budget.md.
"""

from __future__ import annotations

import time
from pathlib import Path

from _machine import bench_parser, write_results
from uavplan.experiments.generate import ScaleCase, scale_scenario
from uavplan.planners import get_planner
from uavplan.planners.base import prepare_planners
from uavplan.world.core import Problem

RESULTS = Path(__file__).parent / "results" / "budget.md"
RESOLUTION = 0.15
SEEDS = (1, 2, 3)


def _row(label: str, budget: float, planner: str, run: str, result, seconds: float) -> str:
    cost = "–" if result.metrics is None else f"{result.metrics.total_cost:.3f}"
    bound = result.stats.extras.get("bound")
    return (f"| {label} | {budget:g} | {planner} | {run} | {result.status.value} | {cost} | "
            f"{'–' if bound is None else f'{bound:.3f}'} | {seconds:.2f} |")


def main() -> None:
    parser = bench_parser(__doc__)
    parser.add_argument("--budgets", type=float, nargs="+", default=[1.0, 5.0])
    parser.add_argument("--maps", type=int, nargs="+", default=[11, 12])
    args = parser.parse_args()
    prepare_planners(["aco-apf", "optimal"])
    rows, nodes = [], 0
    for seed in args.maps:
        scenario = scale_scenario(ScaleCase(160, 200, 20), seed, resolution=RESOLUTION)
        label = f"160 m, map seed {seed}"
        for budget in args.budgets:
            runs = [("optimal", "–", {"frame": "aligned"}, None)]
            runs += [("aco-apf", f"seed {s}", {}, s) for s in SEEDS]
            for planner, run, params, planner_seed in runs:
                problem = Problem.from_scenario(scenario)
                tick = time.perf_counter()
                result = get_planner(planner, **params).plan(problem, seed=planner_seed,
                                                             time_limit=budget)
                rows.append(_row(label, budget, planner, run, result,
                                 time.perf_counter() - tick))
                nodes = problem.lattice("aligned").size
    write_results(RESULTS, "The colony and the exact search under a time budget", [
        f"`benchmarks/bench_budget.py`: the scale suite's 160 m case at {RESOLUTION:g} m "
        f"({nodes:,} nodes on the aligned lattice), `optimal` and `aco-apf` with its defaults "
        "under the same time limit; *bound* is the exact search's proved lower bound; "
        "*seconds* the whole `plan` call.",
        "",
        "| map | budget (s) | planner | run | status | cost | bound | seconds |",
        "|---|---|---|---|---|---|---|---|",
        *rows,
    ])


if __name__ == "__main__":
    main()
