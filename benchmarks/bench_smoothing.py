"""Smoothing on the bundled scenarios: total cost, heading change and waypoints before and after
``smooth_path`` for the colony planners' median runs.

    .venv/bin/python benchmarks/bench_smoothing.py [--seeds 10]

Writes benchmarks/results/smoothing.md.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from _machine import bench_parser, machine_description
from uavplan import bundled_scenario, bundled_scenarios, load_scenario
from uavplan.planners import get_planner
from uavplan.planners.smoothing import smooth_result
from uavplan.world.core import Problem

RESULTS = Path(__file__).parent / "results" / "smoothing.md"


def main() -> None:
    parser = bench_parser(__doc__)
    parser.add_argument("--seeds", type=int, default=10)
    args = parser.parse_args()
    lines = [
        "# Smoothing that stays feasible",
        "",
        f"Machine: {machine_description()}.",
        f"Means over {args.seeds} seeds of each colony planner's path before → after "
        "`smooth_path` (shortcutting, then a B-spline re-sampled to 60 waypoints; each step kept "
        "only if the evaluator finds it feasible and no costlier, no more turning) "
        "(`benchmarks/bench_smoothing.py`).",
        "",
        "| scenario | planner | total cost | total turn (°) | max turn (°) | waypoints | "
        "still feasible |",
        "|---|---|---|---|---|---|---|",
    ]
    for name in bundled_scenarios():
        scenario = load_scenario(bundled_scenario(name))
        for planner in ("aco", "aco-apf"):
            pairs = []
            for seed in range(args.seeds):
                raw = get_planner(planner).plan(Problem.from_scenario(scenario), seed=seed)
                pairs.append((raw.metrics, smooth_result(Problem.from_scenario(scenario),
                                                         raw).metrics))
            before = {k: np.mean([getattr(b, k) for b, _ in pairs])
                      for k in ("total_cost", "total_turn_deg", "max_turn_deg", "waypoints")}
            after = {k: np.mean([getattr(a, k) for _, a in pairs])
                     for k in ("total_cost", "total_turn_deg", "max_turn_deg", "waypoints")}
            feasible = sum(a.feasible for _, a in pairs)
            lines.append(
                f"| {name} | {planner} | {before['total_cost']:.3f} → {after['total_cost']:.3f}"
                f" | {before['total_turn_deg']:.0f} → {after['total_turn_deg']:.0f} | "
                f"{before['max_turn_deg']:.0f} → {after['max_turn_deg']:.0f} | "
                f"{before['waypoints']:.0f} → {after['waypoints']:.0f} | "
                f"{feasible} of {len(pairs)} |")
    RESULTS.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
