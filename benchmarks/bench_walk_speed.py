"""The colony's walk speed in this tree against a base revision, side by side in one run.

Each round runs, in a fresh process per tree and alternating between them, `aco-apf` with its
defaults (50 ants, the compiled loop alone: walks, best-so-far, deposit) on the scale suite's
80 m and 160 m maps with 10 and 20 cored threats; the fastest round of each tree counts, in CPU
seconds of the loop. Both trees must walk the same ants to the same best path, which the table
checks, so the ratio is of the same work.

    .venv/bin/python benchmarks/bench_walk_speed.py --base 9e6bcbf [--rounds 5] [--out NAME]

Writes benchmarks/results/walk_speed.md (or NAME.md there).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

from _machine import compared_trees, comparison_parser, write_results

RESULTS = Path(__file__).parent / "results" / "walk_speed.md"
CASES = ("scale-80m-60s-10m", "scale-160m-200s-20m")
#: What each process runs: the case's colony loop after one iteration that loads the kernels.
MEASURE = """
import json, sys, time
import numpy as np
from uavplan.experiments.generate import SCALE_CASES, scale_scenario
from uavplan.planners import get_planner
from uavplan.planners.base import lattice_frame
from uavplan.planners.colony.engine import _walk_spec
from uavplan.planners.colony.kernels import (BEST_COST, HISTORY_FIELDS, new_colony_state,
                                             run_iterations)
from uavplan.world.core import Problem

name, iterations = sys.argv[1], int(sys.argv[2])
problem = Problem.from_scenario(next(scale_scenario(c) for c in SCALE_CASES if c.name == name))
planner = get_planner("aco-apf")
frame = lattice_frame(planner.params.frame, planner.default_frame)
lattice = problem.lattice(frame)
setup = planner.setup(problem, lattice, problem.goal_distance(frame))
spec = _walk_spec(setup, problem, planner.params, 0)
state = new_colony_state(spec, planner.params.ants, planner.params.tau0, 1)
history = np.zeros((iterations + 1, len(HISTORY_FIELDS)))
# a tree whose kernels take an objective's corner terms is given none
corners = (None,) * (run_iterations.py_func.__code__.co_argcount - 4)
run_iterations(spec, state, 1, history[:1], *corners)
cpu = time.process_time()
run_iterations(spec, state, iterations, history[1:], *corners)
cpu = time.process_time() - cpu
print(json.dumps({"steps": int(state.counters[0]), "cpu": cpu,
                  "best": float(state.best[BEST_COST])}))
"""


def measure(src: Path, case: str, iterations: int) -> dict[str, float]:
    """One process's measurement of ``case`` with the package at ``src``."""
    env = {**os.environ, "PYTHONPATH": str(src), "NUMBA_NUM_THREADS": "1"}
    out = subprocess.run([sys.executable, "-c", MEASURE, case, str(iterations)], env=env,
                         capture_output=True, text=True, check=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def main() -> None:
    parser = comparison_parser(__doc__)
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--iterations", type=int, default=100)
    parser.add_argument("--out", default=RESULTS.stem,
                        help="name of the results file in benchmarks/results, without .md")
    args = parser.parse_args()
    rows = []
    with compared_trees(args.base) as (base, trees):
        for case in CASES:
            for src in trees.values():
                measure(src, case, 1)
            runs: dict[str, list[dict[str, float]]] = {label: [] for label in trees}
            for _ in range(args.rounds):
                for label, src in trees.items():
                    runs[label].append(measure(src, case, args.iterations))
            fastest = {label: min(r["cpu"] for r in found) for label, found in runs.items()}
            first = {label: found[0] for label, found in runs.items()}
            same = (first["base"]["steps"] == first["this tree"]["steps"]
                    and first["base"]["best"] == first["this tree"]["best"])
            steps = first["this tree"]["steps"]
            rows.append(f"| {case} | {steps:,} | {steps / fastest['base'] / 1e6:.2f} M | "
                        f"{steps / fastest['this tree'] / 1e6:.2f} M | "
                        f"{fastest['base'] / fastest['this tree']:.2f}× | "
                        f"{'yes' if same else 'NO'} |")
    write_results(RESULTS.with_stem(args.out), "The colony's walk speed against a base revision", [
        f"`benchmarks/bench_walk_speed.py --base {base} --rounds {args.rounds} --iterations "
        f"{args.iterations}{'' if args.out == RESULTS.stem else ' --out ' + args.out}`: "
        "`aco-apf` with its defaults, "
        f"{args.iterations} iterations of 50 ants after one that loads the kernels, one "
        f"thread; the fastest of {args.rounds} rounds per tree, the trees alternating, in "
        "ant-steps per CPU second of the compiled loop; *same walks*: both trees walked the "
        "same number of ant-steps to the same best cost, bit for bit.",
        "",
        f"| scenario | ant-steps | base ({base}) per CPU-s | this tree per CPU-s | speed-up | "
        "same walks |",
        "|---|---|---|---|---|---|",
        *rows,
    ])


if __name__ == "__main__":
    main()
