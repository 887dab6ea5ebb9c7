"""Cost of ``optimal`` against its time resolution (``time_model: distance``).

For ``time_model: distance`` the time-expanded search merges labels that reach a node in the same
time bucket; this measures the optimum found against the bucket width on every bundled scenario
and on the open-map cases of the scale suite.

    .venv/bin/python benchmarks/bench_optimal_resolution.py

Writes benchmarks/results/optimal_resolution.md.
"""

from __future__ import annotations

import os
from pathlib import Path

from _machine import bench_parser, machine_description
from uavplan import bundled_scenario, bundled_scenarios, load_scenario
from uavplan.experiments.generate import scale_suite
from uavplan.planners import get_planner
from uavplan.world.core import Problem

ROOT = Path(__file__).resolve().parents[1]
RESULTS = Path(__file__).parent / "results" / "optimal_resolution.md"
FRACTIONS = (1.0, 0.5, 0.25, 0.125, 0.0625)


def main() -> None:
    bench_parser(__doc__).parse_args()
    header = " | ".join(f"h/{round(1 / f)}v" if f < 1 else "h/v" for f in FRACTIONS)
    lines = [
        "# `optimal`: total cost against time resolution",
        "",
        f"Machine: {machine_description()}.",
        "Bundled scenarios (aligned lattice, h' ≈ 0.5 m) and the scale suite (open maps: "
        "aligned, h' ≈ 0.5 m; city maps: map frame, h = 1 m), all `time_model: distance` with "
        "v = 1 m/s; optimum I* for time buckets of h'/v down to h'/(16 v), then the plan time "
        "and stored states of the default h'/(4 v) and the 1-minute load average after it "
        "(`benchmarks/bench_optimal_resolution.py`).",
        "",
        f"| scenario | {header} | spread | time at h/4v (s) | stored states at h/4v | load |",
        "|---|" + "---|" * (len(FRACTIONS) + 4),
    ]
    scenarios = [load_scenario(bundled_scenario(name)) for name in bundled_scenarios()]
    for scenario in scenarios + scale_suite(ROOT / "data" / "movingai"):
        h = get_planner("astar").plan(
            Problem.from_scenario(scenario)).stats.spacing / scenario.uav.speed
        costs = []
        default = None
        for fraction in FRACTIONS:
            result = get_planner("optimal",
                                 time_resolution=h * fraction).plan(Problem.from_scenario(scenario))
            costs.append(result.metrics.total_cost)
            if fraction == 0.25:
                default = result
        spread = max(costs) - min(costs)
        lines.append(f"| {scenario.name} | " + " | ".join(f"{c:.4f}" for c in costs)
                     + f" | {spread:.2e} | {default.stats.plan_time_s:.2f} | "
                       f"{default.stats.extras['stored_states']:,} | {os.getloadavg()[0]:.2f} |")
        print(lines[-1], flush=True)
    RESULTS.write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
