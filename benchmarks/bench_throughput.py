"""Throughput of ``uavplan bench``: runs per second, serial against a dask LocalCluster.

The same tasks (generated scenarios × ``aco-apf`` × seeds) run once in this process, one after
another, and once on a LocalCluster of one single-threaded worker process per core, side by side.

    .venv/bin/python benchmarks/bench_throughput.py [--scenarios 12] [--seeds 4]

Writes benchmarks/results/bench_throughput.md.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

from _machine import bench_parser, machine_description
from uavplan.experiments.bench import BenchConfig, run_bench
from uavplan.experiments.generate import generate_scenarios, write_scenarios
from uavplan.experiments.runs import RunSpec, run_one
from uavplan.planners.base import prepare_planners

RESULTS = Path(__file__).parent / "results" / "bench_throughput.md"


def main() -> None:
    parser = bench_parser(__doc__)
    parser.add_argument("--scenarios", type=int, default=12)
    parser.add_argument("--seeds", type=int, default=4)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        files = [str(f) for f in write_scenarios(generate_scenarios(args.scenarios, 2026),
                                                 Path(folder))]
        config = BenchConfig(planners=[{"name": "aco-apf"}], seeds=args.seeds)
        tasks = len(files) * args.seeds
        prepare_planners(["aco-apf"])
        started = time.perf_counter()
        for file in files:
            for seed in range(args.seeds):
                run_one(RunSpec(file, "aco-apf", (), seed))
        serial = time.perf_counter() - started
        started = time.perf_counter()
        run_bench(config, files, Path(folder) / "rows.jsonl", "local")
        cluster = time.perf_counter() - started
    lines = [
        "# `uavplan bench` throughput: serial against a LocalCluster",
        "",
        f"Machine: {machine_description()}.",
        f"{tasks} tasks ({args.scenarios} generated scenarios × `aco-apf` at its defaults × "
        f"{args.seeds} seeds), measured side by side (`benchmarks/bench_throughput.py`). The "
        "cluster time includes starting the cluster and its workers and compiling (loading) the "
        "kernels once per worker.",
        "",
        "| run | time (s) | runs/s |",
        "|---|---|---|",
        f"| serial, one process | {serial:.1f} | {tasks / serial:.2f} |",
        f"| LocalCluster, one worker process per core | {cluster:.1f} | {tasks / cluster:.2f} |",
        "",
        f"Speed-up: {serial / cluster:.2f}×.",
    ]
    RESULTS.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
