"""How long the quick commands take over a bare interpreter: ``uavplan --help`` and
``uavplan validate`` (which import no compiler, scipy or extra; tests/test_startup.py checks
the imports).

    .venv/bin/python benchmarks/bench_startup.py [--runs 9]

Each command runs in a fresh process, after one untimed run that leaves the bytecode cache an
installed package has (``PYTHONDONTWRITEBYTECODE`` is dropped from the environment); the table
gives the median and the fastest of the runs and the median over ``python -c pass``, in wall-
clock seconds and in CPU seconds (user + system, which a busy machine inflates less). Goal: at
most 0.3 s over it on a quiet machine.
Writes benchmarks/results/startup.md.
"""

from __future__ import annotations

import os
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

from _machine import bench_parser, machine_description

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "results" / "startup.md"
GOAL_S = 0.3
COMMANDS = {
    "python -c pass": ["-c", "pass"],
    "uavplan --help": ["-m", "uavplan.cli.main", "--help"],
    "uavplan validate paper-set1-mixed": ["-m", "uavplan.cli.main", "validate",
                                          "paper-set1-mixed"],
    "uavplan validate paper-set1-mixed-3d": ["-m", "uavplan.cli.main", "validate",
                                             "paper-set1-mixed-3d"],
    "uavplan validate terrain-valley-3d": ["-m", "uavplan.cli.main", "validate",
                                           "terrain-valley-3d"],
    "uavplan validate examples/spso/spso-benchmark.yaml": [
        "-m", "uavplan.cli.main", "validate", str(ROOT / "examples/spso/spso-benchmark.yaml")],
}


def seconds(arguments: list[str]) -> tuple[float, float]:
    """Wall and CPU seconds of one fresh interpreter running ``arguments``."""
    environment = {name: value for name, value in os.environ.items()
                   if name != "PYTHONDONTWRITEBYTECODE"} | {"PYTHONPATH": str(ROOT / "src")}
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    started = time.perf_counter()
    subprocess.run([sys.executable, *arguments], check=True, env=environment,
                   stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - started
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def main() -> None:
    parser = bench_parser(__doc__)
    parser.add_argument("--runs", type=int, default=9)
    args = parser.parse_args()
    load_before = os.getloadavg()
    times: dict[str, list[tuple[float, float]]] = {name: [] for name in COMMANDS}
    for arguments in COMMANDS.values():
        seconds(arguments)
    for _ in range(args.runs):  # interleaved, so a change in load reaches every command alike
        for name, arguments in COMMANDS.items():
            times[name].append(seconds(arguments))
    bare = [statistics.median(run[k] for run in times["python -c pass"]) for k in (0, 1)]
    rows = []
    for name, runs in times.items():
        wall, cpu = ([run[k] for run in runs] for k in (0, 1))
        over = statistics.median(wall) - bare[0]
        goal = "–" if name.startswith("python") else ("yes" if over <= GOAL_S else "no")
        rows.append(f"| `{name}` | {statistics.median(wall):.3f} | {min(wall):.3f} | "
                    f"{over:.3f} | {statistics.median(cpu) - bare[1]:.3f} | {goal} |")
    lines = [
        "# Start-up of the quick commands",
        "",
        f"Machine: {machine_description()}. Load average (1, 5, 15 min) before: "
        f"{', '.join(f'{x:.2f}' for x in load_before)}; after: "
        f"{', '.join(f'{x:.2f}' for x in os.getloadavg())}.",
        "",
        f"`benchmarks/bench_startup.py`: {args.runs} fresh processes per command, the commands "
        f"taking turns, seconds of wall clock. Goal: at most {GOAL_S} s over `python -c pass` "
        "on a quiet machine.",
        "",
        "| command | median | fastest | median over python | CPU over python | goal met |",
        "|---|---|---|---|---|---|",
        *rows,
    ]
    RESULTS.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
