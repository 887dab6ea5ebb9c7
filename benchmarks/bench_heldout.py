"""The colony with its defaults on a third set of held-out maps, run once every default was
fixed: map seeds 51–53 (scale and encounter generators) and 61 (uniform generator), colony
seeds 4–6, none of them used before for anything. It checks that the held-out figures of
`bench_corridor.py` (choice maps 11–13/21, test maps 31–33/41, colony seeds 1–3) hold on maps
and seeds nobody looked at: the same sets, sizes and goals (median gap to the optimum of the
same aligned lattice ≤ 2 % up to 40 m, ≤ 3 % at 80–160 m, success on every seed).

    .venv/bin/python benchmarks/bench_heldout.py

Writes benchmarks/results/heldout.md.
"""

from __future__ import annotations

from pathlib import Path

from _machine import bench_parser, write_results
from bench_corridor import SETTINGS, held_out_sets, set_rows
from uavplan.planners.base import prepare_planners

RESULTS = Path(__file__).parent / "results" / "heldout.md"
#: Map seeds of the scale and encounter generators and of the uniform generator.
MAP_SEEDS, UNIFORM_SEED = (51, 52, 53), 61
#: The colony seeds run on each map: FIRST_SEED and the next SEEDS − 1.
FIRST_SEED, SEEDS = 4, 3


def main() -> None:
    bench_parser(__doc__).parse_args()
    load_s = prepare_planners(["aco-apf", "optimal"])
    defaults = {"defaults (corridor 3)": SETTINGS["defaults (corridor 3)"]}
    rows = ["| fresh held-out set | setting | success | median gap | worst gap | time (s) "
            "| improved |", "|---|---|---|---|---|---|---|"]
    for label, scenarios in held_out_sets(MAP_SEEDS, UNIFORM_SEED).items():
        rows += set_rows(label, scenarios, defaults, SEEDS, FIRST_SEED)
    write_results(RESULTS, "The colony's defaults on fresh held-out maps", [
        "`benchmarks/bench_heldout.py`: `aco-apf` with its defaults (400 iterations, 50 ants, "
        f"corridor 3), colony seeds {FIRST_SEED}–{FIRST_SEED + SEEDS - 1} on each map; gap = "
        "I / I* − 1 against `optimal` on the same aligned lattice; time is the median `plan` "
        "call in seconds; *improved* counts the runs in which the corridor search replaced the "
        "colony's path. Maps and seeds first run here, after every default was fixed.",
        "",
        *rows,
    ], f"Kernel load before the runs: {load_s:.1f} s.")


if __name__ == "__main__":
    main()
