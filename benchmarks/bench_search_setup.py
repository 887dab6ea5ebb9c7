"""Building `optimal`'s time-expanded problem on SPSO's benchmark (its objective's danger band,
altitude deviation, turn and climb-angle terms: the move extras and the corner automaton) in
this tree against a base revision, side by side in one run.

Each round builds, in a fresh process per tree and alternating between them, the problem on
the aligned and the map lattice (after one build that loads the kernels); the fastest round
of each tree counts. Both trees must build the same problem, every array and number of its
spec bit for bit, which the table checks.

    .venv/bin/python benchmarks/bench_search_setup.py --base f5773ab [--rounds 3]

Writes benchmarks/results/search_setup.md.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

from _machine import ROOT, compared_trees, comparison_parser, write_results

RESULTS = Path(__file__).parent / "results" / "search_setup.md"
SCENARIO = ROOT / "examples" / "spso" / "spso-benchmark.yaml"
#: What each process runs: one build that loads the kernels, then the timed one.
MEASURE = """
import hashlib, json, sys, time
import numpy as np
from uavplan import load_scenario
from uavplan.planners.exact.search import Optimal
from uavplan.world.core import Problem

problem = Problem.from_scenario(load_scenario(sys.argv[1]))
frame = sys.argv[2]
planner = Optimal(frame=frame)
problem.goal_distance(frame)
planner.space_time_problem(problem)
tick = time.perf_counter()
spec = planner.space_time_problem(problem).spec
seconds = time.perf_counter() - tick
digest = hashlib.sha256()
for name, value in zip(spec._fields, spec):
    digest.update(name.encode())
    digest.update(value.tobytes() if isinstance(value, np.ndarray) else repr(value).encode())
print(json.dumps({"seconds": seconds, "digest": digest.hexdigest(),
                  "nodes": int(spec.neighbors.shape[0]), "corner_states": int(spec.corner_states)}))
"""


def measure(src: Path, frame: str) -> dict[str, object]:
    """One process's build of the problem on ``frame`` with the package at ``src``."""
    env = {**os.environ, "PYTHONPATH": str(src)}
    out = subprocess.run([sys.executable, "-c", MEASURE, str(SCENARIO), frame], env=env,
                         capture_output=True, text=True, check=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def main() -> None:
    parser = comparison_parser(__doc__)
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    rows = []
    with compared_trees(args.base) as (base, trees):
        for frame in ("aligned", "map"):
            runs: dict[str, list[dict[str, object]]] = {label: [] for label in trees}
            for _ in range(args.rounds):
                for label, src in trees.items():
                    runs[label].append(measure(src, frame))
            fastest = {label: min(float(r["seconds"]) for r in found)
                       for label, found in runs.items()}
            same = len({str(r["digest"]) for found in runs.values() for r in found}) == 1
            first = runs["this tree"][0]
            rows.append(f"| {frame} | {first['nodes']:,} | {first['corner_states']:,} | "
                        f"{fastest['base']:.2f} | {fastest['this tree']:.2f} | "
                        f"{fastest['base'] / fastest['this tree']:.2f}× | "
                        f"{'yes' if same else 'NO'} |")
    write_results(RESULTS, "Building optimal's time-expanded problem against a base revision", [
        f"`benchmarks/bench_search_setup.py --base {base} --rounds {args.rounds}`: "
        "`Optimal.space_time_problem` on examples/spso/spso-benchmark.yaml (its lattice and "
        "goal distance built before the clock), in a fresh process per tree and round, the "
        f"trees alternating; the fastest of {args.rounds} rounds, wall seconds; *same problem*: "
        "every array and number of the search's spec equal, bit for bit, in every round of "
        "both trees.",
        "",
        f"| lattice | nodes | corner states | base ({base}) s | this tree s | speed-up | "
        "same problem |",
        "|---|---|---|---|---|---|---|",
        *rows,
    ])


if __name__ == "__main__":
    main()
