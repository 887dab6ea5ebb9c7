"""Ant-steps per second of the compiled colony against a plain pure-Python walk.

Both walk the same lattice with the same heuristic, roulette and deposit (eqs. 11–15); the
ratio is measured side by side in one run. Compile time is excluded and reported.

    .venv/bin/python benchmarks/bench_aco_speed.py [--iterations 100]

Writes benchmarks/results/aco_speed.md.
"""

from __future__ import annotations

import argparse
import math
import random
import time
from pathlib import Path

import numpy as np

from _machine import machine_description
from uavplan import bundled_scenario, load_scenario
from uavplan.grid import build_lattice, lattice_step_times
from uavplan.planners import get_planner
from uavplan.planners.aco import ACOParams, warm_up

RESULTS = Path(__file__).parent / "results" / "aco_speed.md"


def python_colony(scenario, params: ACOParams, frame: str, apf: bool, seed: int,
                  iterations: int) -> tuple[int, float]:
    """The same colony, one Python statement at a time: (ant-steps walked, loop seconds)."""
    lattice = build_lattice(scenario, frame)
    neighbors = lattice.neighbors.tolist()
    xy = lattice.xy.tolist()
    step_len = lattice.step_length.tolist()
    step_dt = lattice_step_times(lattice, scenario).tolist()
    gx, gy = lattice.goal
    to_goal = [math.hypot(x - gx, y - gy) for x, y in xy]
    eta_beta = [(1 / (1e-6 + g)) ** params.beta for g in to_goal]
    threats = [(t.center, t.velocity or (0.0, 0.0), t.radius, t.weight)
               for t in scenario.mobile_threats]
    w_f = scenario.costs.fuel_weight
    tau = [[params.tau0] * 8 for _ in xy]
    rng = random.Random(seed)
    max_steps = 4 * (lattice.ncols + lattice.nrows)
    steps = 0

    def field_cost(x: float, y: float, t: float) -> float:
        fx = fy = 0.0
        for (cx, cy), (vx, vy), radius, weight in threats:
            dx, dy = x - (cx + vx * t), y - (cy + vy * t)
            d = math.hypot(dx, dy)
            if 0 < d <= radius:
                scale = weight / (d * max(d, 0.1 * radius) ** 2)
                fx += scale * dx
                fy += scale * dy
        return math.hypot(fx, fy)

    started = time.perf_counter()
    for _ in range(iterations):
        walks = []
        for _ant in range(params.ants):
            cur, clock, seen, path, moves = lattice.start_node, 0.0, {lattice.start_node}, [], []
            path.append(cur)
            for _step in range(max_steps):
                if cur == lattice.goal_node:
                    break
                weights = []
                for d in range(8):
                    j = neighbors[cur][d]
                    if j < 0 or j in seen:
                        weights.append(0.0)
                        continue
                    if apf:
                        mx, my = (xy[cur][0] + xy[j][0]) / 2, (xy[cur][1] + xy[j][1]) / 2
                        g = (w_f * step_len[d] + w_f * to_goal[j] + params.lambda_t * step_len[d]
                             * field_cost(mx, my, clock + step_dt[d] / 2))
                        eta_b = (1 / (1e-6 + g)) ** params.beta
                    else:
                        eta_b = eta_beta[j]
                    t = tau[cur][d]
                    weights.append((t if params.alpha == 1 else t**params.alpha) * eta_b)
                steps += 1
                total = sum(weights)
                if total <= 0:
                    break
                r = rng.random() * total
                chosen = 0
                for d in range(8):
                    if weights[d] > 0:
                        chosen = d
                        r -= weights[d]
                        if r < 0:
                            break
                d = chosen
                j = neighbors[cur][d]
                moves.append(d)
                path.append(j)
                seen.add(j)
                clock += step_dt[d]
                cur = j
            if cur == lattice.goal_node:
                walks.append((path, moves, sum(step_len[d] for d in moves)))
        for row in tau:
            for d in range(8):
                row[d] *= 1 - params.rho
        for path, moves, length in walks:
            for node, d in zip(path, moves, strict=False):
                tau[node][d] += params.q / length
    return steps, time.perf_counter() - started


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--iterations", type=int, default=100)
    parser.add_argument("--python-iterations", type=int, default=10)
    parser.add_argument("--scenario", default="paper-set1-mixed")
    args = parser.parse_args()
    scenario = load_scenario(bundled_scenario(args.scenario))
    started = time.perf_counter()
    warm_up()
    for name in ("aco", "aco-apf"):  # first calls: compile or load every kernel, untimed
        get_planner(name, ants=2, iterations=2, threads=2).plan(scenario, seed=0)
    compile_s = time.perf_counter() - started
    rows = []
    for name, frame, apf in (("aco", "map", False), ("aco-apf", "aligned", True)):
        params = ACOParams(iterations=args.python_iterations)
        py_steps, py_seconds = python_colony(scenario, params, frame, apf, 1,
                                             args.python_iterations)
        py_rate = py_steps / py_seconds
        for threads in (1, 2):
            planner = get_planner(name, iterations=args.iterations, threads=threads,
                                  snapshots=())
            result = planner.plan(scenario, seed=1)
            rate = result.stats["ant_steps"] / result.stats["search_time_s"]
            whole = result.stats["ant_steps"] / result.stats["plan_time_s"]
            rows.append((name, threads, rate, py_rate, rate / py_rate, whole,
                         result.stats["plan_time_s"], result.stats["ant_steps"]))
    lines = [
        "# Colony speed: compiled kernels against a pure-Python walk",
        "",
        f"Machine: {machine_description()}.",
        f"Scenario `{args.scenario}`, 50 ants, {args.iterations} compiled iterations against "
        f"{args.python_iterations} pure-Python iterations, measured side by side in one run "
        "(`benchmarks/bench_aco_speed.py`). Rates count the iterations' walks and pheromone "
        "updates (the search loop) on both sides; the last columns give the rate over the whole "
        "`plan` call (lattice, reachability check, history, final evaluation) and its time. "
        f"Compile time excluded: {compile_s:.2f} s on this run (the first calls of both "
        "planners; kernels load from numba's on-disk cache once compiled).",
        "",
        "| planner | threads | compiled ant-steps/s | pure Python ant-steps/s | ratio | "
        "whole plan ant-steps/s | plan time (s) | ant-steps |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for name, threads, rate, py_rate, ratio, whole, plan_s, steps in rows:
        lines.append(f"| {name} | {threads} | {rate:,.0f} | {py_rate:,.0f} | {ratio:.1f}× | "
                     f"{whole:,.0f} | {plan_s:.3f} | {steps:,} |")
    RESULTS.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    np.seterr(all="ignore")
    main()
