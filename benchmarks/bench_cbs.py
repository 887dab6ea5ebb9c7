"""Conflict-based search against prioritized planning on the paper's lattices: the six
bundled 2-D paper scenarios (20 m maps at 0.5 m, aligned frames, their static and mobile
threats) with fleets of 2 to 4 UAVs whose routes all cross (`crossing_fleet`, route seeds
0–2, none of them used to choose anything), each vehicle planned by `optimal`.

    .venv/bin/python benchmarks/bench_cbs.py [--uavs 2 3 4] [--routes 0 1 2] [--time-limit 60]

*lower bound* is the sum of every vehicle's own optimum; *prioritized* is the prioritized
plan (the search's starting upper bound); *proved* says the search finished and its plan is
the joint optimum on the lattice (to the time buckets of `time_model: distance`); *bound* is
the least total cost the search had not ruled out when it stopped. Goal: the joint optimum
proved for every fleet of ≤ 4 UAVs. Writes benchmarks/results/cbs.md.
"""

from __future__ import annotations

import itertools
import math
import time
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from _machine import bench_parser, write_results
from uavplan import scenario_path
from uavplan.evaluation.fleet import evaluate_fleet
from uavplan.model.scenario import scenario_from_dict
from uavplan.planners import get_planner
from uavplan.planners.base import prepare_planners
from uavplan.planners.fleet import plan_fleet
from uavplan.world.core import World

RESULTS = Path(__file__).parent / "results" / "cbs.md"
SCENARIOS = [f"paper-set{k}-{kind}" for k in (1, 2, 3) for kind in ("mixed", "mobile")]
SEPARATION = 1.0
#: Routes run between points of this circle (m) around the map's centre.
RADIUS = 7.5


def crossing_fleet(name: str, uavs: int, routes: int) -> World:
    """Scenario ``name`` with a fleet of ``uavs`` vehicles from points of a circle around the
    map's centre to the points opposite, the circle turned by an angle drawn from ``routes``;
    a point within half a metre of a static threat moves in along its ray, or turns by up to
    0.3 rad, until it is clear."""
    data: dict[str, Any] = yaml.safe_load(scenario_path(name).read_text())
    rng = np.random.default_rng(routes)
    turn = rng.uniform(0.0, 2 * math.pi)
    bounds = data["map"]
    centre = np.array([(bounds["xmin"] + bounds["xmax"]) / 2,
                       (bounds["ymin"] + bounds["ymax"]) / 2])
    circles = [(np.array(t["center"][:2]), t["radius"] + 0.5) for t in data["static_threats"]]

    def clear_point(angle: float) -> list[float]:
        for reach, turn_by in itertools.product(np.linspace(RADIUS, 3.0, 19),
                                                (0.0, 0.1, -0.1, 0.2, -0.2, 0.3, -0.3)):
            point = centre + reach * np.array([math.cos(angle + turn_by),
                                               math.sin(angle + turn_by)])
            if all(np.linalg.norm(point - c) > r for c, r in circles):
                return [round(float(v), 3) for v in point]
        raise ValueError(f"no free point near the ray at {angle:.3f} rad in {name}")

    fleet = []
    for k in range(uavs):
        angle = turn + math.pi * k / uavs
        fleet.append({"name": f"u{k}", "start": clear_point(angle),
                      "goal": clear_point(angle + math.pi)})
    for field in ("start", "goal"):
        data.pop(field, None)
    data["fleet"] = {"separation": SEPARATION, "uavs": fleet}
    data["name"] = f"{name}-fleet{uavs}-routes{routes}"
    return World.from_scenario(scenario_from_dict(data))


def _lower_bound(world: World) -> tuple[float, int]:
    """The sum of the vehicles' own optima and how many pairs of them conflict."""
    optimal = get_planner("optimal")
    alone = [optimal.plan(world.vehicle_problem(i)).path
             for i in range(len(world.scenario.fleet.uavs))]
    own, fleet = evaluate_fleet(world, alone)
    return sum(m.total_cost for m in own), len(fleet.conflicts)


def _cost(value: float | None) -> str:
    return "–" if value is None else f"{value:.3f}"


def main() -> None:
    parser = bench_parser(__doc__)
    parser.add_argument("--uavs", type=int, nargs="+", default=[2, 3, 4])
    parser.add_argument("--routes", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--time-limit", type=float, default=60.0)
    args = parser.parse_args()
    prepare_planners(["optimal"])
    rows, proved, total = [], 0, 0
    for name in SCENARIOS:
        for uavs in args.uavs:
            for routes in args.routes:
                world = crossing_fleet(name, uavs, routes)
                bound, solo_conflicts = _lower_bound(world)
                tick = time.perf_counter()
                result = plan_fleet(world, get_planner("optimal"), method="cbs",
                                    time_limit=args.time_limit)
                seconds = time.perf_counter() - tick
                extras = result.extras
                total += 1
                proved += bool(extras["optimal"])
                rows.append(
                    f"| {name} | {uavs} | {routes} | {solo_conflicts} | {bound:.3f} | "
                    f"{_cost(extras['incumbent_cost'])} | {result.status.value} | "
                    f"{_cost(result.metrics.total_cost)} | {_cost(extras['bound'])} | "
                    f"{'yes' if extras['optimal'] else 'no'} | {extras['nodes']} | "
                    f"{seconds:.2f} |")
                print(rows[-1], flush=True)
    write_results(RESULTS, "Conflict-based search on the paper's lattices", [
        f"`benchmarks/bench_cbs.py`: fleets of {', '.join(map(str, args.uavs))} UAVs on the "
        "six 2-D paper scenarios, routes from points of a 7.5 m circle around the centre to "
        f"the points opposite (route seeds {', '.join(map(str, args.routes))}), separation "
        f"{SEPARATION:g} m, speed 1 m/s, each vehicle planned by `optimal`; "
        f"{args.time_limit:g} s per fleet. *solo conflicts* counts the pairs of the vehicles' "
        "own optima closer than the separation; *prioritized* is the prioritized plan's "
        "total cost (the search's first upper bound); *bound* the least cost the search had "
        "not ruled out when it stopped (equal to the plan's cost when proved).",
        "",
        "| scenario | UAVs | routes | solo conflicts | lower bound | prioritized | status "
        "| total cost | bound | proved | nodes | time (s) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|", *rows, "",
        f"The joint optimum proved for {proved} of {total} fleets."])


if __name__ == "__main__":
    main()
