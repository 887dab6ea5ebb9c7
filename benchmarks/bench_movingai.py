"""``astar`` on the Moving AI grid benchmarks (Sturtevant 2012) beside scipy and networkx.

Samples queries across the six maps of data/movingai, checks the length of every
``astar`` path against the ``.scen`` optimum, and times one query of each library on the same
lattice in the same run: the project's compiled A* (octile heuristic, binary heap), scipy's
``csgraph.dijkstra`` from the start (C, no early exit) and networkx's ``astar_path_length`` with
the same heuristic (on an evenly spread subset: it is slow). Graphs are built once per map,
outside the timings.

    .venv/bin/python benchmarks/bench_movingai.py [--per-map 40] [--networkx-per-map 5]

Writes benchmarks/results/movingai.md.
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import networkx as nx
import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from _machine import bench_parser, machine_description
from uavplan.model.occupancy import read_movingai_scen
from uavplan.model.scenario import scenario_from_dict
from uavplan.planners.exact.kernels import astar_lattice
from uavplan.world.lattice import build_lattice

MOVINGAI = Path(__file__).resolve().parents[1] / "data" / "movingai"
RESULTS = Path(__file__).parent / "results" / "movingai.md"
MAPS = ["arena", "den520d", "Boston_0_256", "8room_000", "maze512-1-0", "random512-20-0"]


def lattice_of(name: str):
    first = read_movingai_scen(MOVINGAI / f"{name}.map.scen")[0]
    start, goal = first.points()
    return build_lattice(scenario_from_dict({
        "name": name, "start": list(start), "goal": list(goal),
        "occupancy": {"file": str(MOVINGAI / f"{name}.map"), "format": "movingai"}}))


def graphs(lattice):
    source, direction = np.nonzero(lattice.neighbors >= 0)
    target = lattice.neighbors[source, direction]
    weight = lattice.step_length[direction]
    matrix = csr_matrix((weight, (source, target)), shape=(lattice.size, lattice.size))
    graph = nx.DiGraph()
    graph.add_weighted_edges_from(zip(source.tolist(), target.tolist(), weight.tolist(),
                                      strict=True))
    return matrix, graph


def sample(queries, count: int, rng: np.random.Generator):
    """Queries spread over the buckets (path lengths) of the file."""
    order = np.argsort([q.bucket for q in queries], kind="stable")
    picks = np.linspace(0, len(queries) - 1, count).round().astype(int)
    jitter = rng.integers(-2, 3, size=count)
    return [queries[order[min(max(p + j, 0), len(queries) - 1)]] for p, j in
            zip(picks, jitter, strict=True)]


def main() -> None:
    parser = bench_parser(__doc__)
    parser.add_argument("--per-map", type=int, default=40)
    parser.add_argument("--networkx-per-map", type=int, default=5)
    args = parser.parse_args()
    rng = np.random.default_rng(2012)
    astar_lattice(np.full((1, 8), -1, dtype=np.int64), np.ones(8), 1, 1.0, 1, 0.0, 0, 0)
    rows = []
    total = agree = 0
    for name in MAPS:
        lattice = lattice_of(name)
        matrix, graph = graphs(lattice)
        ncols, h = lattice.ncols, lattice.spacing

        def octile(a: int, b: int, ncols: int = ncols, h: float = h) -> float:
            dx, dy = abs(a % ncols - b % ncols), abs(a // ncols - b // ncols)
            return h * (max(dx, dy) + (math.sqrt(2) - 1) * min(dx, dy))

        times = {"astar": [], "scipy": [], "networkx": []}
        expanded = []
        for i, query in enumerate(sample(read_movingai_scen(MOVINGAI / f"{name}.map.scen"),
                                         args.per_map, rng)):
            s = query.start[1] * ncols + query.start[0]
            g = query.goal[1] * ncols + query.goal[0]
            tick = time.perf_counter()
            length, _, count = astar_lattice(lattice.neighbors, lattice.step_length, ncols, h,
                                             lattice.size, 0.0, s, g)
            times["astar"].append(time.perf_counter() - tick)
            expanded.append(count)
            tick = time.perf_counter()
            reference = dijkstra(matrix, directed=True, indices=s)[g]
            times["scipy"].append(time.perf_counter() - tick)
            if i % max(1, args.per_map // args.networkx_per_map) == 0:
                tick = time.perf_counter()
                nx_length = nx.astar_path_length(graph, s, g, heuristic=octile)
                times["networkx"].append(time.perf_counter() - tick)
                assert abs(nx_length - length) < 1e-6
            assert abs(reference - length) < 1e-6
            total += 1
            agree += abs(length - query.optimal_length) <= query.tolerance
        rows.append((name, f"{lattice.ncols}×{lattice.nrows}",
                     f"{len(times['astar'])} / {len(times['networkx'])}",
                     *(1e3 * np.median(times[k]) for k in ("astar", "scipy", "networkx")),
                     np.median(times["scipy"]) / np.median(times["astar"]),
                     int(np.median(expanded))))
    lines = [
        "# `astar` on the Moving AI benchmarks",
        "",
        f"Machine: {machine_description()}.",
        f"{total} queries sampled over the path-length buckets of the six maps of "
        "data/movingai (Sturtevant, *Benchmarks for Grid-Based Pathfinding*, IEEE "
        "TCIAIG 2012); 8-connected, diagonal √2, no corner cutting "
        "(`benchmarks/bench_movingai.py`).",
        "",
        f"**Agreement: {agree} of {total}** `astar` lengths equal the `.scen` optimal length "
        "within 1e-6 relative (or half a unit of the last digit the file prints, when it prints "
        "fewer: most `.scen` lengths carry 6 significant digits). Every length also equals "
        "scipy's Dijkstra to 1e-6, and networkx's A* on the queries it ran.",
        "",
        "Median time per query (ms); graphs built once per map outside the timings. scipy's "
        "Dijkstra has no early exit, so it settles the whole map each time; networkx's times "
        "are over its own subset of the queries.",
        "",
        "| map | lattice | queries (all / networkx) | astar | scipy dijkstra | networkx A* | "
        "scipy / astar | "
        "astar expanded (median) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for name, size, n, a, s, x, ratio, exp in rows:
        lines.append(f"| {name} | {size} | {n} | {a:.2f} | {s:.2f} | {x:.1f} | {ratio:.1f}× | "
                     f"{exp:,} |")
    RESULTS.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    assert agree == total, f"{total - agree} queries disagree with the .scen optimum"


if __name__ == "__main__":
    main()
