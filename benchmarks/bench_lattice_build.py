"""Building a large lattice: the free test of every node and move against the static circles,
decided by the exact clearance (the minimum over every circle, as the evaluator reports it)
and by the windowed test the lattice uses (only the circles within reach of each move), side
by side on the same moves, with the answers checked equal; then the whole lattice build.

    .venv/bin/python benchmarks/bench_lattice_build.py [--resolution 0.15] [--repeats 3]

The map is the scale suite's 160 m case (200 circles, seed 11) at ``resolution`` metres: about
1.2 million nodes at 0.15 m. Writes benchmarks/results/lattice_build.md.
"""

from __future__ import annotations

import statistics
import time
from pathlib import Path

import numpy as np

from _machine import bench_parser, write_results
from uavplan.experiments.generate import ScaleCase, scale_scenario
from uavplan.world.core import Problem
from uavplan.world.lattice.grid import OFFSETS, PlaneLayout, plane_layout

RESULTS = Path(__file__).parent / "results" / "lattice_build.md"


def _seconds(call, repeats: int) -> tuple[float, object]:
    """Median wall-clock seconds of ``call()`` over ``repeats`` runs, and its last answer."""
    times, answer = [], None
    for _ in range(repeats):
        tick = time.perf_counter()
        answer = call()
        times.append(time.perf_counter() - tick)
    return statistics.median(times), answer


def _moves(layout: PlaneLayout) -> tuple[np.ndarray, np.ndarray]:
    """Both ends of every move between two nodes of the layout (each of the 8 directions from
    every node whose neighbour lies on the lattice)."""
    col, row = np.divmod(np.arange(layout.ncols * layout.nrows), layout.ncols)[::-1]
    starts, ends = [], []
    for dc, dr in OFFSETS:
        inside = ((col + dc >= 0) & (col + dc < layout.ncols) & (row + dr >= 0)
                  & (row + dr < layout.nrows))
        nodes = np.flatnonzero(inside)
        starts.append(layout.xy[nodes])
        ends.append(layout.xy[nodes + dr * layout.ncols + dc])
    return np.concatenate(starts), np.concatenate(ends)


def main() -> None:
    parser = bench_parser(__doc__)
    parser.add_argument("--resolution", type=float, default=0.15)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    scenario = scale_scenario(ScaleCase(160, 200, 20), 11, resolution=args.resolution)
    obstacles = Problem.from_scenario(scenario).obstacles
    a, b = _moves(plane_layout(scenario, "aligned"))
    obstacles.segments_clear_of_circles(a[:10], b[:10])  # load the kernels before timing
    obstacles.segment_circle_clearance(a[:10], b[:10])
    exact_s, exact = _seconds(lambda: obstacles.segment_circle_clearance(a, b) > 0.0,
                              args.repeats)
    window_s, window = _seconds(lambda: obstacles.segments_clear_of_circles(a, b),
                                args.repeats)
    assert np.array_equal(exact, window), "the two tests disagree"
    build_s, lattice = _seconds(lambda: Problem.from_scenario(scenario).lattice("aligned"),
                                args.repeats)
    write_results(RESULTS, "Building a large lattice", [
        f"`benchmarks/bench_lattice_build.py`: the scale suite's 160 m case (200 circles, seed "
        f"11) at {args.resolution:g} m, {lattice.size:,} nodes; {len(a):,} moves tested "
        f"against the circles; median of {args.repeats} runs, wall-clock seconds, in one run.",
        "",
        "| what | seconds |",
        "|---|---|",
        f"| every move against the circles, exact clearance > 0 | {exact_s:.3f} |",
        f"| every move against the circles, windowed test (the lattice's) | {window_s:.3f} |",
        f"| ratio | {exact_s / window_s:.1f}× |",
        f"| the whole lattice build (nodes, moves, S and D) | {build_s:.3f} |",
        "",
        f"The two tests gave the same answer for all {len(a):,} moves "
        f"({int((~window).sum()):,} blocked).",
    ])


if __name__ == "__main__":
    main()
