"""Fleets by prioritized planning: 8 vehicles whose routes all cross, on an 80 m map with 20
static circles and 5 cored mobile threats (`fleet_scenario`, map seeds 0–9, none of which were
used to choose anything), planned by `optimal` and by `aco-apf` (seed 1).

    .venv/bin/python benchmarks/bench_fleet.py [--maps 0 1 2] [--uavs 8]

*time* is the whole `plan_fleet` call after the kernels are loaded; *lower bound* is the sum
of every vehicle's own optimum (`optimal`, planned alone among the threats); *solo conflicts*
counts the pairs of those own optima closer than the separation, the conflicts a fleet plan
must remove. Goals: conflict-free in ≤ 10 s, total cost ≤ 1.05 × the lower bound. Writes
benchmarks/results/fleet.md.
"""

from __future__ import annotations

import time
from pathlib import Path

from _machine import bench_parser, write_results
from uavplan.evaluation.fleet import evaluate_fleet
from uavplan.experiments.generate import fleet_scenario
from uavplan.planners import get_planner
from uavplan.planners.base import prepare_planners
from uavplan.planners.fleet import plan_fleet
from uavplan.world.core import World

RESULTS = Path(__file__).parent / "results" / "fleet.md"
PLANNERS = (("optimal", None), ("aco-apf", 1))
TIME_GOAL, COST_GOAL = 10.0, 1.05


def _lower_bound(world: World) -> tuple[float, int]:
    """The sum of the vehicles' own optima and how many pairs of them conflict."""
    optimal = get_planner("optimal")
    count = len(world.scenario.fleet.uavs)
    alone = [optimal.plan(world.vehicle_problem(i)).path for i in range(count)]
    own, fleet = evaluate_fleet(world, alone)
    return sum(m.total_cost for m in own), len(fleet.conflicts)


def main() -> None:
    parser = bench_parser(__doc__)
    parser.add_argument("--maps", type=int, nargs="+", default=list(range(10)))
    parser.add_argument("--uavs", type=int, default=8)
    args = parser.parse_args()
    prepare_planners([name for name, _ in PLANNERS])
    rows, met = [], []
    for seed in args.maps:
        world = World.from_scenario(fleet_scenario(seed, n_uavs=args.uavs))
        bound, solo_conflicts = _lower_bound(world)
        for name, planner_seed in PLANNERS:
            tick = time.perf_counter()
            result = plan_fleet(world, get_planner(name), seed=planner_seed)
            seconds = time.perf_counter() - tick
            total = result.metrics.total_cost
            ratio = None if total is None else total / bound
            closest = result.metrics.closest
            goal = result.ok and seconds <= TIME_GOAL and ratio is not None and ratio <= COST_GOAL
            met.append(goal)
            rows.append(
                f"| {seed} | {name} | {result.status.value} | {seconds:.2f} | "
                f"{result.orderings} | {'–' if total is None else f'{total:.3f}'} | "
                f"{bound:.3f} | {'–' if ratio is None else f'{ratio:.4f}'} | "
                f"{'–' if closest is None else f'{closest.clearance:.4f}'} | {solo_conflicts} | "
                f"{'yes' if goal else 'no'} |")
    write_results(RESULTS, "Fleets: prioritized planning of crossing vehicles", [
        f"`benchmarks/bench_fleet.py`: {args.uavs} vehicles from evenly spaced points of a "
        "circle to the points opposite (every route crosses every other near the centre), an "
        "80 m map at 0.5 m (map frame), 20 static circles, 5 mobile threats with cores "
        "crossing the routes, separation 2 m, speed 1 m/s. *closest* is the least clearance "
        "between any two vehicles in the air, computed exactly; *met* is the goal: "
        f"conflict-free, ≤ {TIME_GOAL:g} s and total cost ≤ {COST_GOAL:g} × the lower bound.",
        "",
        "| map seed | planner | status | time (s) | orders tried | total cost | lower bound "
        "| cost / bound | closest (m) | solo conflicts | met |",
        "|---|---|---|---|---|---|---|---|---|---|---|", *rows, "",
        f"Goal met in {sum(met)} of {len(met)} runs."])


if __name__ == "__main__":
    main()
