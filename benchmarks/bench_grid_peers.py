"""`aco` against the grid ant colony of AutonomousVehicleControlBeginnersGuide (the best
Python peer found, benchmarks/peers/grid_aco.py), side by side on the same occupancy grids:
a 100 × 100 grid with 20 % of cells blocked at random (corner to corner) and the longest
queries of Moving AI's random512-20-0. Both 8-connected without corner cutting, 50 ants ×
100 iterations, the same seeds; `aco` with its defaults but without the corridor search that
ends a default run (the peer has none: the two colonies' own search is compared), the peer with
its own (α 1, β 5, evaporation 0.3, Q 150, 10 % elite, stop after 8 iterations without
improvement).

    .venv/bin/python benchmarks/bench_grid_peers.py [--seeds 3] [--queries 2]

Writes benchmarks/results/grid_peers.md.
"""

from __future__ import annotations

import os
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from _machine import bench_parser, machine_description
from bench_colony_scale import movingai_queries, random_grid
from peers.grid_aco import GridACO
from uavplan.model.occupancy import load_occupancy
from uavplan.model.scenario import Scenario
from uavplan.planners import get_planner
from uavplan.planners.base import prepare_planners
from uavplan.world.core import Problem

RESULTS = Path(__file__).parent / "results" / "grid_peers.md"
ANTS, ITERATIONS = 50, 100


def free_cells(scenario: Scenario) -> np.ndarray:
    """``free[row, col]`` of the scenario's occupancy grid, as uavplan reads it."""
    occupancy = scenario.occupancy
    return ~load_occupancy(occupancy.file, occupancy.format).astype(bool)


def cell(point: tuple[float, float]) -> tuple[int, int]:
    return int(point[0]), int(point[1])


def shortest_on_cells(free: np.ndarray, start: tuple[int, int], goal: tuple[int, int]) -> float:
    """8-connected shortest length without corner cutting, by Dijkstra on ``free`` itself: the
    check that the peer sees the grid as uavplan does (it must equal `astar`'s length)."""
    rows, cols = free.shape
    index = np.arange(rows * cols).reshape(rows, cols)
    sources, targets, weights = [], [], []
    for dy, dx in ((0, 1), (1, 0), (1, 1), (1, -1)):
        y0, y1 = max(0, -dy), rows - max(0, dy)
        x0, x1 = max(0, -dx), cols - max(0, dx)
        ok = free[y0:y1, x0:x1] & free[y0 + dy:y1 + dy, x0 + dx:x1 + dx]
        if dx and dy:
            ok &= free[y0 + dy:y1 + dy, x0:x1] & free[y0:y1, x0 + dx:x1 + dx]
        sources.append(index[y0:y1, x0:x1][ok])
        targets.append(index[y0 + dy:y1 + dy, x0 + dx:x1 + dx][ok])
        weights.append(np.full(ok.sum(), float(np.hypot(dx, dy))))
    graph = coo_matrix((np.concatenate(weights), (np.concatenate(sources),
                                                   np.concatenate(targets))),
                       shape=(rows * cols, rows * cols)).tocsr()
    distance = dijkstra(graph, directed=False, indices=index[start[1], start[0]])
    return float(distance[index[goal[1], goal[0]]])


def compare(scenario: Scenario, seeds: int) -> list[str]:
    """One table row per planner on ``scenario``."""
    shortest = get_planner("astar").plan(Problem.from_scenario(scenario)).metrics.length
    free = free_cells(scenario)
    start, goal = cell(scenario.start), cell(scenario.goal)
    check = shortest_on_cells(free, start, goal)
    if abs(check - shortest) > 1e-6 * shortest:
        raise SystemExit(f"{scenario.name}: the peer's grid has shortest {check}, astar "
                         f"{shortest}: not the same grid")
    rows = []
    for name in ("aco", "peer"):
        lengths, times, rates = [], [], []
        for seed in range(seeds):
            started = time.process_time()
            if name == "aco":
                result = get_planner("aco", ants=ANTS, iterations=ITERATIONS, corridor=0,
                                     snapshots=()).plan(Problem.from_scenario(scenario), seed=seed)
                length = result.metrics.length if result.ok else np.inf
                steps = result.stats.extras["ant_steps"]
            else:
                peer = GridACO(free, start, goal, n_ants=ANTS, n_iterations=ITERATIONS,
                               seed=seed)
                length, steps = peer.search(), peer.steps
            seconds = time.process_time() - started
            lengths.append(length)
            times.append(seconds)
            rates.append(steps / seconds)
            print(scenario.name, name, seed, f"{length:.2f}", f"{seconds:.1f} s", flush=True)
        found = [x for x in lengths if np.isfinite(x)]
        gap = (f"{100 * (statistics.median(found) / shortest - 1):.2f} %"
               if len(found) == seeds else "n/a")
        best = f"{min(found):.1f} / {statistics.median(found):.1f} / {max(found):.1f}" if found \
            else "n/a"
        label = "`aco` (defaults, corridor 0)" if name == "aco" else "peer grid ACO"
        rows.append(f"| {scenario.name} (shortest {shortest:.1f}) | {label} | {len(found)}/{seeds}"
                    f" | {best} | {gap} | {statistics.median(times):.1f} | "
                    f"{statistics.median(rates):,.0f} |")
    return rows


def main() -> None:
    parser = bench_parser(__doc__)
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--queries", type=int, default=2)
    args = parser.parse_args()
    load_s = prepare_planners(["aco", "aco-apf"])
    with tempfile.TemporaryDirectory() as folder:
        scenarios = [random_grid(Path(folder), 100, 0),
                     *movingai_queries("random512-20-0", args.queries)]
        rows = [row for scenario in scenarios for row in compare(scenario, args.seeds)]
    lines = [
        "# `aco` against the best Python grid ACO",
        "",
        f"Machine: {machine_description()}. Load average (1, 5, 15 min) at the end: "
        f"{', '.join(f'{x:.2f}' for x in os.getloadavg())}.",
        f"`benchmarks/bench_grid_peers.py`: {ANTS} ants × {ITERATIONS} iterations, seeds "
        f"0–{args.seeds - 1}, one thread, 8-connected without corner cutting (the peer's grid "
        "is checked to give `astar`'s shortest length). *length*: min / median / max of the "
        "best path; *gap*: median length over the shortest minus one; *time*: median CPU "
        f"seconds of a run (`aco` kernels loaded first, {load_s:.2f} s); *ant-steps/s*: per "
        "CPU second. The peer is AutonomousVehicleControlBeginnersGuide's "
        "`AntColonyPathPlanner` search (benchmarks/peers/grid_aco.py, MIT licence) with its "
        "own parameters.",
        "",
        "| grid | planner | found | length | gap | time (s) | ant-steps/s |",
        "|---|---|---|---|---|---|---|",
        *rows,
    ]
    RESULTS.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
