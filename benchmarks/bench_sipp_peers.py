"""``sipp`` and ``optimal`` beside PythonRobotics' SafeInterval and SpaceTimeAStar on
PythonRobotics' own obstacle arrangements (vendored unmodified under
benchmarks/peers/pythonrobotics), expansions and time, in one run.

Each arrangement is built by PythonRobotics' ``Grid`` (21 × 21 cells, 100 time steps; its
RANDOM arrangement draws from the seed its BaseClasses module sets) and planned by its two
planners on its own model: 4-connected moves of one cell per step, waits, a cell reserved by an
obstacle at a step is closed. The same obstacles are then a uavplan scenario: cells of 1 m,
each obstacle a trajectory threat through its cell centres at 1 s per step with a core of
0.5 m, a UAV of radius 0 at 1 m/s that can hover, ``time_model: step`` (every move one second,
as there), on uavplan's own 8-connected lattice. *Expanded* is what each search reports (its
expansions); *time* is the plan call (PythonRobotics' includes its safe intervals; uavplan's
excludes numba's compilation, done before); *arrival* is when the path reaches the goal.

    .venv/bin/python benchmarks/bench_sipp_peers.py

Writes benchmarks/results/sipp_peers.md.
"""

from __future__ import annotations

import contextlib
import io
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from _machine import bench_parser, write_results
from uavplan.model.scenario import scenario_from_dict
from uavplan.planners import get_planner
from uavplan.planners.base import prepare_planners
from uavplan.world.core import Problem

PEERS = Path(__file__).resolve().parent / "peers" / "pythonrobotics"
RESULTS = Path(__file__).parent / "results" / "sipp_peers.md"
SIDE = 21

sys.path.insert(0, str(PEERS))
from PathPlanning.TimeBasedPathPlanning.GridWithDynamicObstacles import (  # noqa: E402
    Grid,
    ObstacleArrangement,
)
from PathPlanning.TimeBasedPathPlanning.Node import Position  # noqa: E402
from PathPlanning.TimeBasedPathPlanning.SafeInterval import (  # noqa: E402
    SafeIntervalPathPlanner,
)
from PathPlanning.TimeBasedPathPlanning.SpaceTimeAStar import SpaceTimeAStar  # noqa: E402

#: The arrangements of PythonRobotics' own examples: (name, arrangement, obstacles, start,
#: goal); the first is SafeInterval.py's main, the second SpaceTimeAStar.py's.
CASES = [
    ("arrangement 1 (SafeInterval.py)", ObstacleArrangement.ARRANGEMENT1, 250, (1, 18),
     (19, 19)),
    ("arrangement 1 (SpaceTimeAStar.py)", ObstacleArrangement.ARRANGEMENT1, 40, (1, 5),
     (19, 19)),
    ("random, 40 obstacles", ObstacleArrangement.RANDOM, 40, (1, 5), (19, 19)),
    ("narrow corridor", ObstacleArrangement.NARROW_CORRIDOR, 250, (1, 18), (19, 19)),
]


def peer_run(planner: Any, grid: Grid, start: tuple[int, int], goal: tuple[int, int]
             ) -> dict[str, Any]:
    """One PythonRobotics plan: expansions, seconds and arrival step (None: no path)."""
    tick = time.perf_counter()
    try:
        with contextlib.redirect_stdout(io.StringIO()):
            path = planner.plan(grid, Position(*start), Position(*goal), False)
    except Exception:  # the peer signals "no path" with a bare Exception
        return {"expanded": None, "seconds": time.perf_counter() - tick, "arrival": None}
    return {"expanded": path.expanded_node_count, "seconds": time.perf_counter() - tick,
            "arrival": float(path.goal_reached_time())}


def scenario_of(grid: Grid, start: tuple[int, int], goal: tuple[int, int]) -> dict[str, Any]:
    """The arrangement as a uavplan scenario (see the module docstring)."""
    threats = [{"trajectory": [[float(t), float(p.x), float(p.y)] for t, p in enumerate(path)],
                "radius": 0.5, "core_radius": 0.5, "weight": 0.0}
               for path in grid.obstacle_paths]
    return {"schema_version": 1, "name": "pythonrobotics",
            "map": {"xmin": -0.5, "xmax": SIDE - 0.5, "ymin": -0.5, "ymax": SIDE - 0.5},
            "start": [float(start[0]), float(start[1])], "goal": [float(goal[0]),
                                                                  float(goal[1])],
            "uav": {"speed": 1.0, "radius": 0.0, "can_hover": True},
            "grid": {"resolution": 1.0, "frame": "map"}, "time_model": "step",
            "mobile_threats": threats}


def ours(name: str, problem: Problem) -> dict[str, Any]:
    """One uavplan plan: expansions, seconds and arrival (None: no feasible path)."""
    result = get_planner(name).plan(problem)
    return {"expanded": result.stats.extras.get("expanded"),
            "seconds": result.stats.plan_time_s,
            "arrival": float(result.path.times[-1]) if result.ok else None}


def _cell(run: dict[str, Any]) -> str:
    """A run's expansions, time and arrival as table cells."""
    expanded = "–" if run["expanded"] is None else f"{run['expanded']:,}"
    arrival = "no path" if run["arrival"] is None else f"{run['arrival']:g}"
    return f"{expanded} | {run['seconds']:.4f} | {arrival}"


def main() -> None:
    bench_parser(__doc__).parse_args()
    prepare_planners(["sipp", "optimal"])
    body = ["| arrangement | planner | expanded | time (s) | arrival (s) |",
            "|---|---|---|---|---|"]
    for label, arrangement, count, start, goal in CASES:
        grid = Grid(np.array([SIDE, SIDE]), num_obstacles=count,
                    obstacle_avoid_points=[Position(*start), Position(*goal)],
                    obstacle_arrangement=arrangement)
        problem = Problem.from_scenario(scenario_from_dict(scenario_of(grid, start, goal)))
        runs = {"PythonRobotics SafeInterval": peer_run(SafeIntervalPathPlanner, grid, start,
                                                        goal),
                "PythonRobotics SpaceTimeAStar": peer_run(SpaceTimeAStar, grid, start, goal),
                "uavplan `sipp`": ours("sipp", problem),
                "uavplan `optimal`": ours("optimal", problem)}
        for planner, run in runs.items():
            body.append(f"| {label} | {planner} | {_cell(run)} |")
            print(body[-1], flush=True)
    write_results(RESULTS, "Safe intervals beside PythonRobotics", body,
                  "`benchmarks/bench_sipp_peers.py`, PythonRobotics at commit b38c510e.")


if __name__ == "__main__":
    main()
