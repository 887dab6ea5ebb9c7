"""Fleets on the MAPF benchmark's maps (Stern et al. 2019): success rate against the number
of agents, uavplan's prioritized planning (with ``optimal`` and with ``sipp`` as the
single-vehicle planner) beside PythonRobotics' (its PriorityBasedPlanner with its SafeInterval
planner, vendored unmodified under benchmarks/peers/pythonrobotics).

Each instance is the first k queries of the map's bundled ``.scen`` file whose start and goal
cells are both unused by an earlier agent of the instance (so no two agents start or end in
one cell), on the map's 1 m cells, for k in ``--agents``. uavplan plans the fleet with
``plan_fleet`` and each of ``--planners`` (8-connected moves at 1 m/s, waits allowed,
`separation` 0.5 m between centres, exactly checked between waypoints too; a vehicle leaves
the airspace when it arrives), under a time limit of ``--budget`` seconds for the whole
fleet. The peer plans the same agents on its own model (4-connected moves of one cell per time
step, waits allowed, one agent per cell per step, agents ordered by distance), stopped by an
alarm after the same budget. A run succeeds when every agent has a path and, for uavplan, the
evaluator finds every pair separated; *time* is the whole call (the peer's includes building
its reservation table); *Σ length / Σ optimum* compares uavplan's total flown length with the
sum of the ``.scen`` optimal (octile) lengths, the fleet's lower bound without waits.

    .venv/bin/python benchmarks/bench_mapf.py [--maps random512-20-0 den520d Boston_0_256]
        [--agents 10 20 30 50 100 200] [--budget 30] [--planners optimal sipp] [--no-peer]

An instance is not run for a planner that ran out of time on a smaller instance of the same
map (each instance holds the smaller ones' agents); it counts as unsolved.

Writes benchmarks/results/mapf.md and benchmarks/results/mapf.png.
"""

from __future__ import annotations

import contextlib
import io
import signal
import sys
import time
from pathlib import Path
from types import FrameType
from typing import Any

import numpy as np

from _machine import bench_parser, write_results
from uavplan.model.occupancy import MovingAIQuery, read_movingai_scen
from uavplan.model.scenario import scenario_from_dict
from uavplan.planners import get_planner
from uavplan.planners.base import prepare_planners
from uavplan.planners.fleet import plan_fleet
from uavplan.result import Status
from uavplan.viz.plot import new_figure
from uavplan.world.core import World

ROOT = Path(__file__).resolve().parents[1]
MOVINGAI = ROOT / "data" / "movingai"
PEERS = Path(__file__).resolve().parent / "peers" / "pythonrobotics"
RESULTS = Path(__file__).parent / "results" / "mapf.md"
FIGURE = Path(__file__).parent / "results" / "mapf.png"
SEPARATION = 0.5


def instance(name: str, agents: int) -> list[MovingAIQuery]:
    """The first ``agents`` queries of the map's ``.scen`` file with start and goal cells no
    earlier agent uses."""
    used: set[tuple[int, int]] = set()
    chosen = []
    for query in read_movingai_scen(MOVINGAI / f"{name}.map.scen"):
        if query.start in used or query.goal in used or query.start == query.goal:
            continue
        used |= {query.start, query.goal}
        chosen.append(query)
        if len(chosen) == agents:
            return chosen
    raise SystemExit(f"{name}: the .scen file has fewer than {agents} usable queries")


def fleet_world(name: str, queries: list[MovingAIQuery]) -> World:
    """The map with one vehicle per query, all leaving at t = 0."""
    uavs = [{"name": f"u{i}", "start": list(q.points()[0]), "goal": list(q.points()[1])}
            for i, q in enumerate(queries)]
    return World.from_scenario(scenario_from_dict({
        "schema_version": 1, "name": f"{name}-{len(queries)}",
        "occupancy": {"file": str(MOVINGAI / f"{name}.map"), "format": "movingai"},
        "grid": {"frame": "map"}, "uav": {"speed": 1.0, "radius": 0.0, "can_hover": True},
        "fleet": {"separation": SEPARATION, "uavs": uavs}}))


def run_uavplan(world: World, planner: str, budget: float) -> dict[str, Any]:
    """uavplan's prioritized planning of the fleet within ``budget`` seconds."""
    tick = time.perf_counter()
    result = plan_fleet(world, get_planner(planner), seed=0, time_limit=budget)
    seconds = time.perf_counter() - tick
    lengths = [v.metrics.length for v in result.vehicles if v.metrics is not None]
    planned = sum(v.result is not None and v.result.ok for v in result.vehicles)
    return {"ok": result.ok, "seconds": seconds, "planned": planned,
            "length": sum(lengths) if result.ok else None,
            "why": "" if result.ok else ("time limit" if result.status is Status.TIMEOUT
                                         else result.status.value)}


class _OutOfTimeError(Exception):
    """The peer's alarm rang."""


def _ring(signum: int, frame: FrameType | None) -> None:
    """The alarm's handler: stop the peer where it is."""
    raise _OutOfTimeError


def run_peer(world: World, queries: list[MovingAIQuery], budget: float) -> dict[str, Any]:
    """PythonRobotics' PriorityBasedPlanner with SafeIntervalPathPlanner on the same map and
    agents, stopped after ``budget`` seconds."""
    if str(PEERS) not in sys.path:
        sys.path.insert(0, str(PEERS))
    from PathPlanning.TimeBasedPathPlanning.BaseClasses import StartAndGoal
    from PathPlanning.TimeBasedPathPlanning.GridWithDynamicObstacles import Grid
    from PathPlanning.TimeBasedPathPlanning.Node import Position
    from PathPlanning.TimeBasedPathPlanning.PriorityBasedPlanner import PriorityBasedPlanner
    from PathPlanning.TimeBasedPathPlanning.SafeInterval import SafeIntervalPathPlanner

    blocked = world.obstacles.blocked
    assert blocked is not None
    # a .scen cell (column, row) is the peer's (x, y), and the world's blocked[row, column]
    agents = [StartAndGoal(i + 1, Position(*q.start), Position(*q.goal))
              for i, q in enumerate(queries)]
    horizon = int(2 * max(q.optimal_length for q in queries)) + 50
    tick = time.perf_counter()
    signal.signal(signal.SIGALRM, _ring)
    signal.setitimer(signal.ITIMER_REAL, budget)
    try:
        with contextlib.redirect_stdout(io.StringIO()):
            grid = Grid(np.array([blocked.shape[1], blocked.shape[0]]), num_obstacles=0,
                        time_limit=horizon)
            grid.reservation_matrix[blocked.T] = -1  # a blocked cell is never free
            _, paths = PriorityBasedPlanner.plan(grid, agents, SafeIntervalPathPlanner)
        ok, why = len(paths) == len(agents), ""
    except _OutOfTimeError:
        ok, why = False, "time limit"
    except Exception as exc:  # the peer signals every failure with a bare Exception
        ok, why = False, str(exc).split(":")[0][:60]
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
    return {"ok": ok, "seconds": time.perf_counter() - tick, "why": why}


def _outcome(run: dict[str, Any]) -> str:
    """A run's outcome as a table cell."""
    return "solved" if run["ok"] else f"failed ({run['why']})"


def _seconds(run: dict[str, Any]) -> str:
    """A run's seconds as a table cell (– when not run)."""
    return "–" if run["seconds"] is None else f"{run['seconds']:.1f}"


#: How the table and the figure name each planner.
LABELS = {"optimal": "uavplan, `optimal`", "sipp": "uavplan, `sipp`",
          "peer": "PythonRobotics (SIPP)"}
_STYLES = {"optimal": ("o-", "tab:green"), "sipp": ("^-", "tab:blue"), "peer": ("s--", "tab:red")}


def _figure(rows: list[dict[str, Any]], maps: list[str], who: list[str]) -> None:
    """Solved or not against the number of agents, a panel per map, a line per planner."""
    figure = new_figure(figsize=(9, 3.2))
    for n, name in enumerate(maps):
        ax = figure.add_subplot(1, len(maps), n + 1)
        mine = [r for r in rows if r["map"] == name]
        ks = [r["agents"] for r in mine]
        for planner in who:
            style, color = _STYLES.get(planner, ("x-", "tab:gray"))
            ax.plot(ks, [100 * r[planner]["ok"] for r in mine], style, color=color,
                    label=LABELS.get(planner, planner).replace("`", ""))
        ax.set_xscale("log")
        ax.set_xticks(ks, [str(k) for k in ks])
        ax.set_ylim(-5, 105)
        ax.set_title(name, fontsize=9)
        ax.set_xlabel("agents")
        if n == 0:
            ax.set_ylabel("solved within the budget (%)")
        ax.grid(alpha=0.3)
    figure.axes[0].legend(fontsize=7, loc="center left")
    figure.tight_layout()
    figure.savefig(FIGURE, dpi=110)


def main() -> None:
    parser = bench_parser(__doc__)
    parser.add_argument("--maps", nargs="+",
                        default=["random512-20-0", "den520d", "Boston_0_256"])
    parser.add_argument("--agents", type=int, nargs="+", default=[10, 20, 30, 50, 100, 200])
    parser.add_argument("--budget", type=float, default=30.0)
    parser.add_argument("--planners", nargs="+", default=["optimal", "sipp"])
    parser.add_argument("--no-peer", action="store_true")
    args = parser.parse_args()
    prepare_planners(args.planners)
    who = [*args.planners, *([] if args.no_peer else ["peer"])]
    rows = []
    for name in args.maps:
        out_of_time: dict[str, int] = {}
        for agents in sorted(args.agents):
            queries = instance(name, agents)
            world = fleet_world(name, queries)
            row: dict[str, Any] = {"map": name, "agents": agents,
                                   "bound": sum(q.optimal_length for q in queries)}
            for planner in who:
                if planner in out_of_time:  # a superset of an instance it ran out of time on
                    row[planner] = {"ok": False, "seconds": None, "planned": None,
                                    "length": None, "why": f"not run: time limit at "
                                                           f"{out_of_time[planner]} agents"}
                    continue
                row[planner] = (run_peer(world, queries, args.budget) if planner == "peer"
                                else run_uavplan(world, planner, args.budget))
                if row[planner]["why"] == "time limit":
                    out_of_time[planner] = agents
            rows.append(row)
            print(row, flush=True)
    body = ["| map | agents | planner | outcome | time (s) | vehicles planned | "
            "Σ length / Σ optimum |", "|---|---|---|---|---|---|---|"]
    for row in rows:
        for planner in who:
            run = row[planner]
            ratio = ("–" if run.get("length") is None
                     else f"{run['length'] / row['bound']:.4f}")
            planned = ("–" if run.get("planned") is None
                       else f"{run['planned']} of {row['agents']}")
            body.append(f"| {row['map']} | {row['agents']} | {LABELS.get(planner, planner)} | "
                        f"{_outcome(run)} | {_seconds(run)} | {planned} | {ratio} |")
    _figure(rows, args.maps, who)
    body += ["", f"![success rate against agents]({FIGURE.name})"]
    write_results(RESULTS, "Fleets on the MAPF benchmark's maps", body,
                  f"`benchmarks/bench_mapf.py`, separation {SEPARATION} m, budget "
                  f"{args.budget:g} s per instance.")


if __name__ == "__main__":
    main()
