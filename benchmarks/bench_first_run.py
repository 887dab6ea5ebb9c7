"""A new user's first ``uavplan plan``: how long it waits for numba with an empty kernel cache
(a fresh clone) beside the same command with the cache filled, and what ``uavplan prepare``
(run once by ``scripts/setup-venv.sh``) costs and leaves for the first plan.

    .venv/bin/python benchmarks/bench_first_run.py [--src SRC]

Each command runs in a fresh process with its own NUMBA_CACHE_DIR: *cold* in an empty one,
*warm* again in the same one right after. *after prepare* is the first plan in a cache that
only ``uavplan prepare`` has filled. ``--src`` is the source tree to run (default this
repository's ``src``; another tree measures another version the same way). Writes
benchmarks/results/first_run.md.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _machine import bench_parser, machine_description

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "results" / "first_run.md"
#: The first plans a reader of the README runs, at the planners' defaults.
CASES = {
    "2-D aco-apf": ["paper-set1-mixed", "--planner", "aco-apf", "--seed", "1"],
    "2-D optimal": ["paper-set1-mixed", "--planner", "optimal"],
    "3-D aco-apf": ["paper-set1-mixed-3d", "--planner", "aco-apf", "--seed", "1"],
}


def run(src: Path, cache: Path, arguments: list[str]) -> tuple[float, dict]:
    """Wall seconds of ``uavplan ARGUMENTS`` run from ``src`` with numba's cache in ``cache``,
    and the result's stats when it printed a result."""
    environment = os.environ | {"PYTHONPATH": str(src), "NUMBA_CACHE_DIR": str(cache)}
    started = time.perf_counter()
    out = subprocess.run([sys.executable, "-m", "uavplan.cli.main", *arguments],
                         capture_output=True, text=True, env=environment, check=False)
    seconds = time.perf_counter() - started
    if out.returncode not in (0, 1):
        raise SystemExit(f"uavplan {' '.join(arguments)} failed: {out.stderr.strip()}")
    stats = json.loads(out.stdout).get("stats", {}) if "--json" in arguments else {}
    return seconds, stats


def has_prepare(src: Path) -> bool:
    """True when the tree at ``src`` has the ``uavplan prepare`` command."""
    environment = os.environ | {"PYTHONPATH": str(src)}
    return subprocess.run([sys.executable, "-m", "uavplan.cli.main", "prepare", "--help"],
                          capture_output=True, env=environment, check=False).returncode == 0


def measure(src: Path) -> tuple[list[str], float | None]:
    """The table rows (one per case) and the seconds of ``uavplan prepare`` (None when the
    tree has no such command)."""
    rows = []
    with tempfile.TemporaryDirectory() as prepared:
        prepare_s = (run(src, Path(prepared), ["prepare"])[0] if has_prepare(src) else None)
        for name, arguments in CASES.items():
            plan = ["plan", *arguments, "--json"]
            with tempfile.TemporaryDirectory() as cache:
                cold, cold_stats = run(src, Path(cache), plan)
                warm, warm_stats = run(src, Path(cache), plan)
            after = f"{run(src, Path(prepared), plan)[0]:.1f}" if prepare_s is not None else "–"
            row = (f"| {name} | {cold:.1f} | {cold_stats.get('compile_time_s', 0.0):.1f} | "
                   f"{warm:.1f} | {warm_stats.get('compile_time_s', 0.0):.2f} | "
                   f"{warm_stats.get('plan_time_s', 0.0):.1f} | {after} |")
            print(row, flush=True)
            rows.append(row)
    return rows, prepare_s


def main() -> None:
    parser = bench_parser(__doc__)
    parser.add_argument("--src", type=Path, default=ROOT / "src")
    parser.add_argument("--output", type=Path, default=RESULTS)
    args = parser.parse_args()
    load_before = os.getloadavg()
    rows, prepare_s = measure(args.src.resolve())
    prepared = ("no `uavplan prepare` in this tree" if prepare_s is None
                else f"`uavplan prepare` in an empty cache took {prepare_s:.1f} s")
    lines = [
        "# The first plan",
        "",
        f"Machine: {machine_description()}. Load average (1, 5, 15 min) before: "
        f"{', '.join(f'{x:.2f}' for x in load_before)}; after: "
        f"{', '.join(f'{x:.2f}' for x in os.getloadavg())}.",
        "",
        "`benchmarks/bench_first_run.py`: `uavplan plan SCENARIO --planner P --json` at the "
        "planner's defaults, each in a fresh process. *cold*: numba's cache empty (a fresh "
        "clone); *warm*: the same command again; *compile* is the result's "
        "`stats.compile_time_s`, *plan* its `stats.plan_time_s`; *after prepare*: the first "
        f"plan in a cache filled only by `uavplan prepare` ({prepared}). Seconds, wall clock "
        "of the whole process.",
        "",
        "| first plan | cold | cold compile | warm | warm compile | warm plan | after prepare |",
        "|---|---|---|---|---|---|---|",
        *rows,
    ]
    args.output.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
