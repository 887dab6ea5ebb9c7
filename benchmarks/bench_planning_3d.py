"""Planning in 3-D at size: the benchmark volume of
``uavplan.experiments.generate.volume_scenario`` (100 m ×
100 m × 40 m at 1 m horizontal and 2 m vertical resolution, 20 static and 10 mobile threats),
each planner run in a fresh process so its peak RSS is its own.

    .venv/bin/python benchmarks/bench_planning_3d.py [--seeds 3]

Writes benchmarks/results/planning_3d.md. Goal on the project's 2-core machine: ``aco-apf``
and ``optimal`` each at most 60 s per run.
"""

from __future__ import annotations

import json
import os
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

from _machine import bench_parser, machine_description
from uavplan.experiments.generate import volume_scenario
from uavplan.planners import get_planner
from uavplan.world.core import World

RESULTS = Path(__file__).parent / "results" / "planning_3d.md"
PLANNERS = ("astar", "optimal", "aco", "aco-apf")
GOAL_S = 60.0


def child(planner: str, seed: int) -> None:
    """Plan the volume with ``planner`` and ``seed``; print one JSON line of measurements."""
    problem = World.from_scenario(volume_scenario()).problem()
    started = time.perf_counter()
    lattice = problem.lattice()
    lattice_s = time.perf_counter() - started
    result = get_planner(planner).plan(problem, seed=seed)
    row = {"planner": planner, "seed": seed, "status": result.status.value,
           "total_cost": result.metrics.total_cost if result.metrics else None,
           "feasible": bool(result.metrics and result.metrics.feasible),
           "time_s": time.perf_counter() - started, "lattice_s": lattice_s,
           "compile_s": result.stats.compile_time_s or 0.0,
           "nodes": lattice.size, "moves": int(lattice.neighbors.shape[1]),
           "peak_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}
    print(json.dumps(row))


def measure(planner: str, seed: int) -> dict:
    out = subprocess.run([sys.executable, __file__, "--child", planner, str(seed)],
                         capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = bench_parser(__doc__)
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--child", nargs=2)
    args = parser.parse_args()
    if args.child:
        child(args.child[0], int(args.child[1]))
        return
    measure("aco-apf", 0)  # compile every kernel once, outside the measurements
    rows = []
    floor = None
    for planner in PLANNERS:
        seeds = range(args.seeds) if planner.startswith("aco") else range(1)
        runs = [measure(planner, seed) for seed in seeds]
        for run in runs:
            print(json.dumps(run), flush=True)
        if planner == "optimal":
            floor = runs[0]["total_cost"]
        costs = [r["total_cost"] for r in runs if r["feasible"]]
        gap = (f"{100 * (statistics.median(costs) / floor - 1):.2f} %"
               if floor and len(costs) == len(runs) else "n/a")
        worst = max(r["time_s"] for r in runs)
        goal = ("yes" if worst <= GOAL_S else "no") if planner in ("optimal", "aco-apf") else "–"
        rows.append(f"| {planner} | {sum(r['feasible'] for r in runs)}/{len(runs)} | "
                    f"{statistics.median(costs) if costs else float('nan'):.3f} | {gap} | "
                    f"{statistics.median(r['time_s'] for r in runs):.1f} | {worst:.1f} | "
                    f"{max(r['peak_mib'] for r in runs):.0f} | {goal} |")
    first = runs[0]
    lines = [
        "# Planning in 3-D at size",
        "",
        f"Machine: {machine_description()}. Load average (1, 5, 15 min) at the end: "
        f"{', '.join(f'{x:.2f}' for x in os.getloadavg())}.",
        "`benchmarks/bench_planning_3d.py`: `uavplan.experiments.generate.volume_scenario()` "
        "(100 m × 100 m "
        f"× 40 m band from 2 m, 1 m horizontal and 2 m vertical resolution: {first['nodes']:,} "
        f"nodes, {first['moves']} moves each; 20 static threats as towers, low blocks, domes "
        "and columns, 10 mobile threats crossing the route, half of them spheres), every "
        "planner at its defaults, each run in a fresh process (kernels loaded from the cache; "
        "*time* is the whole run: lattice, distance field, search, evaluation). *gap*: median "
        "total cost over `optimal`'s minus one. Goal: `aco-apf` and `optimal` ≤ 60 s per run.",
        "",
        "| planner | feasible | median cost | gap | time (s) | worst time (s) | peak RSS (MiB) "
        "| goal met |",
        "|---|---|---|---|---|---|---|---|",
        *rows,
    ]
    RESULTS.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
