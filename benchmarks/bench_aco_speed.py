"""Ant-steps per second of the compiled colony against a plain pure-Python walk.

Both walk the same lattice with the same rules, the paper's (``preset: paper``: η of eq. 12,
roulette, death at a dead end, deposit of eqs. 14–15; mobile cores are hard), the Python walk
checking and summing every threat at every step; the ratio is measured side by side in one run,
on the paper's set 1 and on the scale suite's 80 m and 160 m maps with 10 and 20 mobile threats
with cores. The compiled colony also runs with its defaults, and with the threat index off.
Compile time is excluded and reported.

    .venv/bin/python benchmarks/bench_aco_speed.py [--iterations 100]

Writes benchmarks/results/aco_speed.md.
"""

from __future__ import annotations

import math
import os
import random
import time
from pathlib import Path

import numpy as np

from _machine import bench_parser, machine_description
from uavplan import bundled_scenario, load_scenario
from uavplan.experiments.generate import SCALE_CASES, scale_scenario
from uavplan.planners import get_planner
from uavplan.planners.base import prepare_planners
from uavplan.planners.colony import ACOAPFParams
from uavplan.world.core import Problem
from uavplan.world.lattice import build_lattice
from uavplan.world.lattice.grid import lattice_step_times

RESULTS = Path(__file__).parent / "results" / "aco_speed.md"


def python_colony(scenario, params: ACOAPFParams, frame: str, apf: bool, seed: int,
                  iterations: int) -> tuple[int, float]:
    """The same colony, one Python statement at a time: (ant-steps walked, loop CPU seconds)."""
    lattice = build_lattice(scenario, frame)
    neighbors = lattice.neighbors.tolist()
    xy = lattice.xy.tolist()
    step_len = lattice.step_length.tolist()
    step_dt = lattice_step_times(lattice, scenario).tolist()
    gx, gy = lattice.goal
    to_goal = [math.hypot(x - gx, y - gy) for x, y in xy]
    eta_beta = [(1 / (1e-6 + g)) ** params.beta for g in to_goal]
    threats = [(t.center, t.velocity or (0.0, 0.0), t.radius, t.weight, t.core_radius)
               for t in scenario.mobile_threats]
    uav_radius = scenario.uav.radius
    w_f = scenario.costs.fuel_weight
    tau = [[params.tau0] * 8 for _ in xy]
    rng = random.Random(seed)
    max_steps = 4 * (lattice.ncols + lattice.nrows)
    steps = 0

    def field_cost(x: float, y: float, t: float) -> float:
        fx = fy = 0.0
        for (cx, cy), (vx, vy), radius, weight, _core in threats:
            dx, dy = x - (cx + vx * t), y - (cy + vy * t)
            d = math.hypot(dx, dy)
            if 0 < d <= radius:
                scale = weight / (d * max(d, 0.1 * radius) ** 2)
                fx += scale * dx
                fy += scale * dy
        return math.hypot(fx, fy)

    def enters_core(a: list[float], b: list[float], t0: float, t1: float) -> bool:
        for (cx, cy), (vx, vy), _radius, _weight, core in threats:
            if core + uav_radius <= 0:
                continue
            rx, ry = a[0] - (cx + vx * t0), a[1] - (cy + vy * t0)
            dx = b[0] - a[0] - vx * (t1 - t0)
            dy = b[1] - a[1] - vy * (t1 - t0)
            dd = dx * dx + dy * dy
            u = min(max(-(rx * dx + ry * dy) / dd, 0.0), 1.0) if dd > 0 else 0.0
            if math.hypot(rx + u * dx, ry + u * dy) <= core + uav_radius + 1e-9:
                return True
        return False

    started = time.process_time()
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
                    if j < 0 or j in seen or enters_core(xy[cur], xy[j], clock,
                                                         clock + step_dt[d]):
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
    return steps, time.process_time() - started


SCENARIOS = ("paper-set1-mixed", "scale-80m-60s-10m", "scale-160m-200s-20m")


def load(name: str):
    """A bundled scenario or an open-map case of the scale suite, by name."""
    if name.startswith("scale-"):
        return next(scale_scenario(case) for case in SCALE_CASES if case.name == name)
    return load_scenario(bundled_scenario(name))


def compiled_rows(name: str, scenario, iterations: int, py_rate: float) -> list[tuple]:
    """The compiled colony ``name`` under the paper preset (1 and 2 threads), its defaults and
    its defaults without the threat index (1 thread)."""
    rows = []
    for setting, threads, extra in (("paper preset", 1, {"preset": "paper"}),
                                    ("paper preset", 2, {"preset": "paper"}),
                                    ("defaults", 1, {}),
                                    ("defaults, threat index off", 1, {"threat_index": False})):
        planner = get_planner(name, iterations=iterations, threads=threads, snapshots=(),
                              **extra)
        stats = planner.plan(Problem.from_scenario(scenario), seed=1).stats
        rate = stats.extras["ant_steps"] / stats.search_time_s
        whole = stats.extras["ant_steps"] / stats.extras["search_cpu_s"]
        rows.append((scenario.name, name, setting, threads, rate, whole, py_rate,
                     whole / py_rate, stats.plan_time_s, stats.extras["ant_steps"]))
    return rows


def main() -> None:
    parser = bench_parser(__doc__)
    parser.add_argument("--iterations", type=int, default=100)
    parser.add_argument("--python-iterations", type=int, default=10)
    args = parser.parse_args()
    started = time.perf_counter()
    prepare_planners(["aco", "aco-apf"])
    compile_s = time.perf_counter() - started
    rows = []
    for scenario_name in SCENARIOS:
        scenario = load(scenario_name)
        for name, frame, apf in (("aco", "map", False), ("aco-apf", "aligned", True)):
            params = ACOAPFParams(iterations=args.python_iterations, preset="paper")
            py_steps, py_seconds = python_colony(scenario, params, frame, apf, 1,
                                                 args.python_iterations)
            rows += compiled_rows(name, scenario, args.iterations, py_steps / py_seconds)
    lines = [
        "# Colony speed: compiled kernels against a pure-Python walk",
        "",
        f"Machine: {machine_description()}. Load average (1, 5, 15 min) at the end: "
        f"{', '.join(f'{x:.2f}' for x in os.getloadavg())} (the machine is shared).",
        f"50 ants, {args.iterations} compiled iterations against {args.python_iterations} "
        "pure-Python iterations under the same rules (the paper preset), measured side by side "
        "in one run (`benchmarks/bench_aco_speed.py`); the compiled colony also runs with its "
        "defaults and with its threat index off. *search ant-steps/s* is the compiled search "
        "loop's rate in wall-clock time (walks and pheromone updates); as the machine is "
        "shared, the comparison with Python is made in CPU time (`stats['search_cpu_s']`, the "
        "CPU seconds of every thread of the process during the search loop): *ant-steps per "
        "CPU-s* on both sides, and *ratio* is that of the two (against the Python walk of the "
        "same scenario and planner, whatever the compiled setting). *plan time* is the whole "
        "compiled `plan` call in wall-clock time (lattice, distance field, threat index, "
        "search, final evaluation). Kernel load "
        f"time excluded: {compile_s:.2f} s on this run (they load from numba's on-disk cache "
        "once compiled).",
        "",
        "| scenario | planner | setting | threads | search ant-steps/s (wall) | compiled "
        "ant-steps per CPU-s | pure Python ant-steps per CPU-s | ratio | plan time (s) | "
        "ant-steps |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for case, name, setting, threads, rate, whole, py_rate, ratio, plan_s, steps in rows:
        lines.append(f"| {case} | {name} | {setting} | {threads} | {rate:,.0f} | {whole:,.0f} "
                     f"| {py_rate:,.0f} | {ratio:.1f}× | {plan_s:.3f} | {steps:,} |")
    RESULTS.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    np.seterr(all="ignore")
    main()
