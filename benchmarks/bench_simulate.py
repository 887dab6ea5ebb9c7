"""One-shot plans against closed-loop replanning over random worlds whose threats turn.

Each pair: a 20 m × 20 m world, up to three static threats, two or three mobile threats with
hard cores. BELIEF moves them at constant velocity; TRUTH follows the belief until a random
moment, then turns each by up to ±120° at 0.5–1.5 times its speed. The one-shot plan (planned
on the belief, flown blind) and the closed loop (sensing 6 m, observing every second) fly the
same planner with the same seed through the truth.

    .venv/bin/python benchmarks/bench_simulate.py [--pairs 50]

Writes benchmarks/results/simulate.md.
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np

from _machine import bench_parser, machine_description
from uavplan.experiments.simulate import simulate
from uavplan.model.scenario import ScenarioError, scenario_from_dict
from uavplan.planners import get_planner
from uavplan.world.core import Problem, World

RESULTS = Path(__file__).parent / "results" / "simulate.md"
HORIZON = 60.0


def world_pair(rng: np.random.Generator) -> tuple:
    start = [1.5, float(rng.uniform(3, 17))]
    goal = [18.5, float(rng.uniform(3, 17))]
    statics = []
    for _ in range(int(rng.integers(0, 4))):
        centre = rng.uniform([5, 3], [15, 17])
        if min(math.dist(centre, start), math.dist(centre, goal)) > 3:
            statics.append({"center": centre.tolist(), "radius": float(rng.uniform(0.8, 1.6))})
    believed, true = [], []
    for _ in range(int(rng.integers(2, 4))):
        crossing = np.array(start) + rng.uniform(0.3, 0.7) * (np.array(goal) - start)
        arrival = math.dist(start, crossing)  # when the UAV would pass there at 1 m/s
        speed = rng.uniform(0.4, 1.0)
        heading = rng.uniform(0, 2 * math.pi)
        velocity = speed * np.array([math.cos(heading), math.sin(heading)])
        centre = crossing - velocity * arrival + rng.normal(0, 4, size=2)
        common = {"radius": 2.0, "core_radius": 0.8, "weight": 1.0}
        believed.append({"center": centre.tolist(), "velocity": velocity.tolist(), **common})
        turn_at = float(rng.uniform(1, 8))
        angle = rng.uniform(-2 * math.pi / 3, 2 * math.pi / 3)
        c, s = math.cos(angle), math.sin(angle)
        turned = rng.uniform(0.5, 1.5) * np.array([c * velocity[0] - s * velocity[1],
                                                   s * velocity[0] + c * velocity[1]])
        at_turn = centre + velocity * turn_at
        end = at_turn + turned * (HORIZON - turn_at)
        true.append({"trajectory": [[0.0, *centre.tolist()], [turn_at, *at_turn.tolist()],
                                    [HORIZON, *end.tolist()]], **common})
    base = {"name": "random-pair", "map": {"xmin": 0, "xmax": 20, "ymin": 0, "ymax": 20},
            "start": start, "goal": goal, "static_threats": statics,
            "grid": {"resolution": 0.5}}
    return (scenario_from_dict(base | {"mobile_threats": believed}),
            scenario_from_dict(base | {"mobile_threats": true}))


def main() -> None:
    parser = bench_parser(__doc__)
    parser.add_argument("--pairs", type=int, default=50)
    parser.add_argument("--iterations", type=int, default=150)
    parser.add_argument("--stagnation", type=int, default=30)
    args = parser.parse_args()
    rng = np.random.default_rng(2018)
    planner = get_planner("aco-apf", iterations=args.iterations, stagnation=args.stagnation)
    outcomes = {"one-shot": [], "replanning": [], "replanning, warm start": []}
    per_replan: dict[str, list[float]] = {"replanning": [], "replanning, warm start": []}
    tried = 0
    started = time.perf_counter()
    while len(outcomes["one-shot"]) < args.pairs:
        tried += 1
        belief, truth = world_pair(rng)
        first = planner.plan(Problem.from_scenario(belief), seed=tried)
        if not first.ok:  # a belief with no plan at all says nothing about replanning
            continue
        try:
            blind = simulate(World.from_scenario(belief), World.from_scenario(truth), planner,
                             seed=tried, sensing_range=0.0,
                             replan_every=math.inf)
            loop = simulate(World.from_scenario(belief), World.from_scenario(truth), planner,
                            seed=tried, sensing_range=6.0,
                            replan_every=1.0)
            warm = simulate(World.from_scenario(belief), World.from_scenario(truth), planner,
                            seed=tried, sensing_range=6.0,
                            replan_every=1.0, warm_start=True)
        except ScenarioError:
            continue
        outcomes["one-shot"].append(blind)
        outcomes["replanning"].append(loop)
        outcomes["replanning, warm start"].append(warm)
        per_replan["replanning"].extend(loop.plan_times_s[1:])
        per_replan["replanning, warm start"].extend(warm.plan_times_s[1:])
    both = [i for i in range(args.pairs) if all(runs[i].status == "arrived"
                                                for runs in outcomes.values())]
    lines = [
        "# Fly, sense, replan: one-shot against closed loop",
        "",
        f"Machine: {machine_description()}.",
        f"{args.pairs} random belief/truth pairs (threats turn by up to ±120° at a random "
        f"moment), `aco-apf` with at most {args.iterations} iterations, stopping after "
        f"{args.stagnation} without improvement, the same seed for every flight; closed loop: "
        "sensing range 6 m, observations every 1 s, deviation 0.5 m; the warm start seeds each "
        "replan with the last plan's pheromone "
        f"({time.perf_counter() - started:.0f} s in all, `benchmarks/bench_simulate.py`).",
        "",
        "| flight | arrived | collided | stuck | timeout | mean true total cost (all "
        "arrived) | mean replans | time per replan, median (ms) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for name, runs in outcomes.items():
        counts = {k: sum(r.status == k for r in runs)
                  for k in ("arrived", "collided", "stuck", "timeout")}
        cost = np.mean([runs[i].metrics.total_cost for i in both]) if both else math.nan
        times = per_replan.get(name, [])
        replan_ms = f"{1e3 * np.median(times):.0f}" if times else "–"
        lines.append(f"| {name} | {counts['arrived']} | {counts['collided']} | "
                     f"{counts['stuck']} | {counts['timeout']} | {cost:.3f} "
                     f"(n = {len(both)}) | {np.mean([r.replans for r in runs]):.2f} | "
                     f"{replan_ms} |")
    RESULTS.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
