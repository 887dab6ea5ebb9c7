"""The colony at scale: `aco` and `aco-apf`, with their defaults, without their end-of-run
corridor search (the ants' own paths) and with the paper preset, on
the scale suite (the same scenarios as benchmarks/bench_optimal_scale.py) against the optimum
in benchmarks/results/optimal_scale.json, and `aco` on random occupancy grids with 20 % of
cells blocked against the shortest path (`astar`).

    .venv/bin/python benchmarks/bench_colony_scale.py [--seeds 5] [--queries 3]
    .venv/bin/python benchmarks/bench_colony_scale.py --choices [--seeds 2]

Writes benchmarks/results/colony_scale.md; with ``--choices``, the measurements the ants'
parameters were picked by (each option added in turn to the paper preset, on two scale cases
and two of the paper's sets; then the corridor search of the defaults, which
benchmarks/bench_corridor.py chose on other maps) to benchmarks/results/colony_choices.md.
Each run is one `plan` call in this process after the kernels are loaded (their load time is
reported apart); *time* is the whole call (lattice, distance field, threat index, search,
evaluation), *ant-steps/s* the search loop's rate.
"""

from __future__ import annotations

import json
import os
import statistics
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from _machine import bench_parser, machine_description
from uavplan import bundled_scenario, load_scenario
from uavplan.experiments.generate import SCALE_CASES, scale_scenario, scale_suite
from uavplan.model.occupancy import read_movingai_scen
from uavplan.model.scenario import Scenario, scenario_from_dict
from uavplan.planners import get_planner
from uavplan.planners.base import prepare_planners
from uavplan.world.core import Problem

ROOT = Path(__file__).resolve().parents[1]
MOVINGAI = ROOT / "data" / "movingai"
FLOORS = Path(__file__).parent / "results" / "optimal_scale.json"
RESULTS = Path(__file__).parent / "results" / "colony_scale.md"
CHOICES = Path(__file__).parent / "results" / "colony_choices.md"
#: The options tried, each row adding to the paper preset (which has no corridor search); the
#: row marked "the defaults" is the defaults, the three after it try more on the ants' own search.
CHOICE_SETTINGS = {
    "paper preset": {"preset": "paper"},
    "+ elitist e = 3": {"preset": "paper", "elitist": 3.0},
    "+ geodesic h": {"preset": "paper", "elitist": 3.0, "heuristic": "geodesic"},
    "+ backtracking": {"preset": "paper", "elitist": 3.0, "heuristic": "geodesic",
                       "dead_end": "backtrack"},
    "+ detour η, u = 1": {"preset": "paper", "elitist": 3.0, "heuristic": "geodesic",
                          "dead_end": "backtrack", "eta": "detour", "detour_unit": 1.0,
                          "lambda_t": 4.0},
    "+ detour η, u = 4": {"preset": "paper", "elitist": 3.0, "heuristic": "geodesic",
                          "dead_end": "backtrack", "eta": "detour", "lambda_t": 4.0},
    "+ λ_T = 8": {"corridor": 0},
    "+ corridor 3 (the defaults)": {},
    "λ_T = 8 + MAX–MIN bounds (ratio 50)": {"corridor": 0, "tau_ratio": 50.0},
    "λ_T = 8 + elitist e = 10": {"corridor": 0, "elitist": 10.0},
    "λ_T = 8 with β = 4": {"corridor": 0, "beta": 4.0},
}
CHOICE_CASES = ("paper-set1-mixed", "paper-set3-mixed", "scale-40m-20s-5m", "scale-80m-60s-10m")
SETTINGS = {"defaults": {}, "corridor off": {"corridor": 0}, "paper preset": {"preset": "paper"}}
#: The issue's goal figures for aco-apf with defaults: (max median gap %, max seconds per run).
GOALS = {"scale-80m-60s-10m": (5.0, 20.0), "scale-160m-200s-20m": (10.0, 60.0),
         "Boston_0_256-10m": (10.0, 60.0), "den520d-10m": (10.0, 60.0)}


@dataclass
class Row:
    """One planner and setting on one case over all seeds."""

    case: str
    planner: str
    setting: str
    successes: int
    runs: int
    gaps: list[float]
    times: list[float]
    rates: list[float]

    def cells(self, goal: tuple[float, float] | None) -> list[str]:
        gap = statistics.median(self.gaps) if len(self.gaps) == self.runs else None
        time_s = statistics.median(self.times)
        met = "–"
        if goal is not None:
            met = "yes" if (self.successes == self.runs and gap is not None
                            and gap <= goal[0] and max(self.times) <= goal[1]) else "no"
        return [self.case, self.planner, self.setting, f"{self.successes}/{self.runs}",
                "n/a" if gap is None else f"{gap:.2f} %",
                f"{statistics.median(self.rates):,.0f}" if self.rates else "–",
                f"{time_s:.1f}", f"{max(self.times):.1f}", met]


def run_case(scenario: Scenario, floor: float | None, planner: str, setting: str,
             seeds: int) -> Row:
    """``seeds`` runs of ``planner`` with ``setting`` on ``scenario``; gaps against ``floor``."""
    row = Row(scenario.name, planner, setting, 0, seeds, [], [], [])
    for seed in range(seeds):
        result = get_planner(planner, snapshots=(),
                             **SETTINGS[setting]).plan(Problem.from_scenario(scenario),
                                                                               seed=seed)
        stats = result.stats
        row.times.append(stats.plan_time_s)
        if stats.search_time_s:
            row.rates.append(stats.extras["ant_steps"] / stats.search_time_s)
        if result.ok and result.metrics.feasible:
            row.successes += 1
            if floor is not None:
                row.gaps.append(100 * (result.metrics.total_cost / floor - 1))
        print(scenario.name, planner, setting, seed, result.status.value,
              f"{stats.plan_time_s:.1f} s", flush=True)
    return row


def random_grid(folder: Path, size: int, seed: int) -> Scenario:
    """A ``size`` × ``size`` occupancy grid with 20 % of cells blocked at random (corner cells
    free), from corner to corner."""
    grid = (np.random.default_rng(seed).random((size, size)) < 0.2).astype(np.uint8)
    grid[0, 0] = grid[-1, -1] = 0
    np.save(folder / f"random{size}.npy", grid)
    return scenario_from_dict({"name": f"random{size}-20-seed{seed}", "start": [0.5, 0.5],
                               "goal": [size - 0.5, size - 0.5],
                               "occupancy": {"file": f"random{size}.npy", "format": "npy"}},
                              base_dir=folder)


def movingai_queries(stem: str, count: int) -> list[Scenario]:
    """The ``count`` longest queries of a Moving AI map's .scen file as scenarios."""
    queries = sorted(read_movingai_scen(MOVINGAI / f"{stem}.map.scen"),
                     key=lambda q: q.optimal_length)[-count:]
    scenarios = []
    for i, query in enumerate(reversed(queries)):
        start, goal = query.points()
        scenarios.append(scenario_from_dict({
            "name": f"{stem}-query{i}", "start": list(start), "goal": list(goal),
            "occupancy": {"file": str(MOVINGAI / f"{stem}.map"), "format": "movingai"}}))
    return scenarios


def grid_rows(scenarios: list[Scenario], seeds: int) -> list[list[str]]:
    """`aco` (each of SETTINGS) against `astar` on each occupancy-grid scenario."""
    rows = []
    for scenario in scenarios:
        shortest = get_planner("astar").plan(Problem.from_scenario(scenario)).metrics.length
        for setting in SETTINGS:
            row = Row(scenario.name, "aco", setting, 0, seeds, [], [], [])
            for seed in range(seeds):
                result = get_planner("aco", snapshots=(), **SETTINGS[setting]).plan(
                    Problem.from_scenario(scenario), seed=seed)
                row.times.append(result.stats.plan_time_s)
                row.rates.append(result.stats.extras["ant_steps"] / result.stats.search_time_s)
                if result.ok:
                    row.successes += 1
                    row.gaps.append(100 * (result.metrics.length / shortest - 1))
                print(scenario.name, setting, seed, result.status.value, flush=True)
            cells = row.cells(None)
            cells[0] = f"{scenario.name} (shortest {shortest:.1f})"
            rows.append(cells[:-1])
    return rows


def table(header: list[str], rows: list[list[str]]) -> list[str]:
    return ["| " + " | ".join(header) + " |", "|" + "---|" * len(header),
            *("| " + " | ".join(r) + " |" for r in rows)]


def choices(seeds: int) -> None:
    """Each option of CHOICE_SETTINGS on CHOICE_CASES: success, median gap, median time."""
    load_s = prepare_planners(["aco", "aco-apf"])
    floors = {r["scenario"]: r["total_cost"] for r in json.loads(FLOORS.read_text())
              if r["status"] == "success"}
    scenarios = []
    for name in CHOICE_CASES:
        if name.startswith("scale-"):
            scenarios.append(next(scale_scenario(c) for c in SCALE_CASES if c.name == name))
        else:
            scenarios.append(load_scenario(bundled_scenario(name)))
    for scenario in scenarios:
        if scenario.name not in floors:
            floors[scenario.name] = get_planner("optimal").plan(
                Problem.from_scenario(scenario)).metrics.total_cost
    rows = []
    for label, setting in CHOICE_SETTINGS.items():
        cells = [label]
        for scenario in scenarios:
            gaps, times, ok = [], [], 0
            for seed in range(seeds):
                result = get_planner("aco-apf", snapshots=(),
                                     **setting).plan(Problem.from_scenario(scenario),
                                                                               seed=seed)
                times.append(result.stats.plan_time_s)
                if result.ok:
                    ok += 1
                    gaps.append(100 * (result.metrics.total_cost / floors[scenario.name] - 1))
            gap = f"{statistics.median(gaps):.2f} %" if ok == seeds else "n/a"
            cells.append(f"{ok}/{seeds}, {gap}, {statistics.median(times):.1f} s")
            print(label, scenario.name, cells[-1], flush=True)
        rows.append(cells)
    lines = [
        "# The colony's options, one at a time",
        "",
        f"Machine: {machine_description()}. Load average (1, 5, 15 min) at the end: "
        f"{', '.join(f'{x:.2f}' for x in os.getloadavg())} (shared machine: times are noisy).",
        f"`benchmarks/bench_colony_scale.py --choices`: `aco-apf`, seeds 0–{seeds - 1}, 50 ants "
        f"× 400 iterations, one thread, kernels loaded first ({load_s:.2f} s). Each cell: "
        "successful runs, median gap to `optimal` (benchmarks/results/optimal_scale.json for "
        "the scale cases, computed here for the paper's sets), median plan time. Rows add one "
        "option at a time to the paper preset, the end-of-run corridor search last (the "
        "defaults); the last three try more on the ants' own search, without the corridor.",
        "",
        *table(["setting", *CHOICE_CASES], rows),
    ]
    CHOICES.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


def main() -> None:
    parser = bench_parser(__doc__)
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--queries", type=int, default=3,
                        help="longest random512-20-0 queries to run")
    parser.add_argument("--choices", action="store_true",
                        help="measure the options one at a time instead")
    args = parser.parse_args()
    if args.choices:
        choices(args.seeds)
        return
    load_s = prepare_planners(["aco", "aco-apf"])
    floors = {r["scenario"]: r["total_cost"] for r in json.loads(FLOORS.read_text())
              if r["status"] == "success"}
    started = time.perf_counter()
    suite_rows = []
    for scenario in scale_suite(MOVINGAI):
        for planner in ("aco-apf", "aco"):
            for setting in SETTINGS:
                row = run_case(scenario, floors.get(scenario.name), planner, setting,
                               args.seeds)
                goal = GOALS.get(scenario.name) if (planner, setting) == ("aco-apf",
                                                                          "defaults") else None
                suite_rows.append(row.cells(goal))
    with tempfile.TemporaryDirectory() as folder:
        grids = [random_grid(Path(folder), 100, 0),
                 *movingai_queries("random512-20-0", args.queries)]
        occupancy_rows = grid_rows(grids, args.seeds)
    lines = [
        "# The colony at scale",
        "",
        f"Machine: {machine_description()}. Load average (1, 5, 15 min) at the end: "
        f"{', '.join(f'{x:.2f}' for x in os.getloadavg())}; the machine is shared, so times "
        "are noisy.",
        f"`benchmarks/bench_colony_scale.py`, seeds 0–{args.seeds - 1}, one thread, 50 ants × "
        f"400 iterations; kernels loaded once before the runs ({load_s:.2f} s); whole benchmark "
        f"{time.perf_counter() - started:.0f} s. *success*: runs whose path the evaluator "
        "accepts; *gap*: median of I / I* − 1 over the seeds, I* the `optimal` floor of "
        "benchmarks/results/optimal_scale.json (n/a when a run failed or the case has no "
        "floor; `aco` plans on the map-frame lattice, the floor is on the scenario's aligned "
        "one); *time*: median and worst whole `plan` call; *goal met*: the issue's figures for "
        "`aco-apf` with defaults (every seed succeeds, median gap ≤ 5 % at 80 m and ≤ 10 % at "
        "160 m and on the city maps, every run ≤ 20 s at 80 m and ≤ 60 s beyond).",
        "",
        "## Scale suite",
        "",
        *table(["case", "planner", "setting", "success", "gap", "ant-steps/s", "time (s)",
                "worst time (s)", "goal met"], suite_rows),
        "",
        "## `aco` on random occupancy grids (20 % blocked) against the shortest path",
        "",
        "A 100 × 100 grid drawn with seed 0 (corner to corner) and the "
        f"{args.queries} longest queries of Moving AI's random512-20-0; 8-connected, no corner "
        "cutting; *gap* is the median length over the shortest path (`astar`) minus one.",
        "",
        *table(["grid", "planner", "setting", "success", "gap", "ant-steps/s", "time (s)",
                "worst time (s)"], occupancy_rows),
    ]
    RESULTS.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
