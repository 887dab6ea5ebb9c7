"""How far ``optimal`` scales: the scale suite, each case in a fresh process.

Every case of ``uavplan.experiments.generate.scale_suite`` (open maps of 20–160 m at 0.5 m,
Boston_0_256 and
den520d with 10 moving threats) is planned by ``optimal`` in its own subprocess, so the peak RSS
is that case's alone. Beside it, in another fresh process, the dense search (the test oracle
``tests/dense_optimal.py``, which allocates nodes × time buckets up front) solves the same
problem where its table fits in ``DENSE_BUDGET``. Harder variants of every case follow
(:data:`VARIANTS`): threat influence radii × 4 (10 m), which the optimum can no longer dodge
for free, then also threat weights × 10, then also w_F = 0.1, each making the threat cost a
larger share of the optimum and so the search's slack larger.

    .venv/bin/python benchmarks/bench_optimal_scale.py

Writes benchmarks/results/optimal_scale.md, and benchmarks/results/optimal_scale.json: the
optimum of each scale-suite case ({"scenario", "status", "total_cost", "exact", "time_s"}), the
floor the colony's scale benchmark measures its gaps against.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _machine import bench_parser, machine_description
from uavplan import load_scenario
from uavplan.experiments.generate import SCALE_CASES, scale_scenario, scale_suite, write_scenarios
from uavplan.model.scenario import Scenario
from uavplan.planners import get_planner
from uavplan.world.core import Problem

ROOT = Path(__file__).resolve().parents[1]
RESULTS = Path(__file__).parent / "results"
#: The dense oracle runs only where nodes × buckets × its bytes per state stay below this.
DENSE_BUDGET = 6 * 2**30
#: Bytes per state of the dense table (cost, exact time, closed flag).
DENSE_STATE_BYTES = 8 + 8 + 1
#: Goal figures on the project's 2-core machine: seconds and GiB per case.
GOALS = {"scale-80m-60s-10m": (60.0, 3.0), "scale-160m-200s-20m": (180.0, 4.0),
         "Boston_0_256-10m": (120.0, 4.0)}
TIME_LIMIT = 600.0
#: (title, name suffix, threat radius factor, threat weight factor, fuel weight or None).
VARIANTS = [("As generated", "", 1.0, 1.0, None),
            ("Threat radii × 4", "-wide", 4.0, 1.0, None),
            ("Threat radii × 4, weights × 10", "-wide-heavy", 4.0, 10.0, None),
            ("Threat radii × 4, weights × 10, w_F = 0.1", "-wide-heavy-light", 4.0, 10.0, 0.1)]


def variant(scenario: Scenario, suffix: str, radius: float, weight: float,
            fuel_weight: float | None) -> Scenario:
    """``scenario`` with its mobile threats' radii and weights scaled and its fuel weight set."""
    if not suffix:
        return scenario
    threats = [t.model_copy(update={"radius": radius * t.radius, "weight": weight * t.weight})
               for t in scenario.mobile_threats]
    costs = scenario.costs.model_copy(update={"fuel_weight": fuel_weight or
                                              scenario.costs.fuel_weight})
    return scenario.model_copy(update={"name": scenario.name + suffix, "costs": costs,
                                       "mobile_threats": threats})


def child(file: str, mode: str) -> None:
    """Plan one scenario file (``sparse``: the planner; ``dense``: the oracle) and print one
    JSON line with what was measured."""
    scenario = load_scenario(file)
    rss_before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    started = time.perf_counter()
    if mode == "sparse":
        result = get_planner("optimal").plan(Problem.from_scenario(scenario), time_limit=TIME_LIMIT)
        row = {"status": result.status.value, "exact": result.stats.extras.get("exact"),
               "total_cost": result.metrics.total_cost if result.metrics else None,
               "stats": result.stats.to_dict()}
    else:
        sys.path.insert(0, str(ROOT / "tests"))
        from dense_optimal import dense_optimum

        expanded = get_planner("optimal").space_time_problem(Problem.from_scenario(scenario))
        row = {"total_cost": dense_optimum(expanded.spec)}
    row["time_s"] = time.perf_counter() - started
    row["rss_before_mib"] = rss_before / 1024
    row["peak_rss_mib"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(json.dumps(row))


def run_child(file: Path, mode: str) -> dict:
    """Run :func:`child` in a fresh interpreter; its JSON line plus the load average then."""
    out = subprocess.run([sys.executable, __file__, "--child", str(file), mode],
                         capture_output=True, text=True, check=True)
    row = json.loads(out.stdout.strip().splitlines()[-1])
    row["load"] = os.getloadavg()[0]
    return row


def warm_up() -> None:
    """Compile (or load) the kernels once so that no child pays for compilation."""
    tiny = scale_scenario(SCALE_CASES[0])
    get_planner("optimal").plan(Problem.from_scenario(tiny))
    sys.path.insert(0, str(ROOT / "tests"))
    from dense_optimal import dense_optimum

    dense_optimum(get_planner("optimal").space_time_problem(Problem.from_scenario(tiny)).spec)


def goal_cell(name: str, row: dict) -> tuple[str, str]:
    """The goal figures of case ``name`` and whether ``row`` meets them."""
    if name not in GOALS:
        return "–", "–"
    seconds, gib = GOALS[name]
    met = row["time_s"] <= seconds and row["peak_rss_mib"] <= gib * 1024
    return f"≤ {seconds:g} s, ≤ {gib:g} GiB", "yes" if met else "**no**"


def table_row(scenario: Scenario, row: dict, dense: dict | None, dense_gib: float) -> str:
    """One Markdown row: the sparse search's measurements beside the dense search's."""
    stats = row["stats"]
    cost = "–" if row["total_cost"] is None else f"{row['total_cost']:.4f}"
    if dense is None:
        dense_cell = f"not run (needs {dense_gib:.1f} GiB)"
    else:
        agree = (row["total_cost"] is not None
                 and abs(dense["total_cost"] / row["total_cost"] - 1) <= 1e-9)
        dense_cell = (f"{dense['total_cost']:.4f} ({'equal' if agree else '**differs**'}; "
                      f"{dense['time_s']:.1f} s, {dense['peak_rss_mib']:,.0f} MiB)")
    goal, met = goal_cell(scenario.name, row)
    lattice = "×".join(str(n) for n in stats["lattice"])
    return (f"| {scenario.name} | {lattice} | {row['status']} | {cost} | {dense_cell} | "
            f"{row['time_s']:.2f} | {stats['search_time_s']:.2f} | {stats['expanded']:,} | "
            f"{stats['stored_states']:,} | {stats['peak_memory_mib']:.0f} | "
            f"{row['peak_rss_mib']:,.0f} | {row['load']:.2f} | {goal} | {met} |")


def main() -> None:
    parser = bench_parser(__doc__)
    parser.add_argument("--child", nargs=2, metavar=("FILE", "MODE"), help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        child(*args.child)
        return
    warm_up()
    suite = scale_suite(ROOT / "data" / "movingai")
    header = ("| scenario | lattice | status | I* | dense search I* (time, RSS) | time (s) | "
              "search (s) | expanded | stored states | search memory (MiB) | peak RSS (MiB) | "
              "load | goal | met |")
    lines = [
        "# `optimal` at scale",
        "",
        f"Machine: {machine_description()}.",
        "Each case in a fresh process (`benchmarks/bench_optimal_scale.py`): *time* is the "
        "whole plan (lattice, distance field, search, evaluation), *search* the space-time A* "
        "alone, *search memory* its own estimate of its arrays at their peak, *peak RSS* the "
        "process's maximum resident set (Python, numba and the lattice included), *load* the "
        "1-minute load average after the case. The dense search is the test oracle that "
        "allocates nodes × time buckets up front, run in its own fresh process where that "
        f"table fits in {DENSE_BUDGET / 2**30:g} GiB. `time_model: distance` with the default "
        "time bucket h/(4v): the cost is that of the bucketed optimum (docs/results.md); "
        f"a case stops at a time limit of {TIME_LIMIT:g} s.",
        "",
    ]
    floors = []
    with tempfile.TemporaryDirectory() as folder:
        for title, suffix, *factors in VARIANTS:
            lines += [f"## {title}", "", header, "|---" * 14 + "|"]
            for scenario in (variant(case, suffix, *factors) for case in suite):
                file = write_scenarios([scenario], Path(folder))[0]
                row = run_child(file, "sparse")
                cols, rows = row["stats"]["lattice"]
                size = cols * rows * row["stats"]["time_buckets"] * DENSE_STATE_BYTES
                dense = run_child(file, "dense") if size <= DENSE_BUDGET else None
                lines.append(table_row(scenario, row, dense, size / 2**30))
                print(lines[-1], flush=True)
                if not suffix:
                    floors.append({"scenario": scenario.name, "status": row["status"],
                                   "total_cost": row["total_cost"], "exact": row["exact"],
                                   "time_s": row["time_s"]})
                    (RESULTS / "optimal_scale.json").write_text(json.dumps(floors, indent=1)
                                                                + "\n")
            lines.append("")
    (RESULTS / "optimal_scale.md").write_text("\n".join(lines))


if __name__ == "__main__":
    main()
