"""The colony's corridor local search on maps it was not tuned on: `aco-apf` without it
(``corridor: 0``, the ants' own paths), with its defaults (``corridor: 3``: when the run ends,
the exact space-time search within 3 lattice steps of its best path replaces it while it finds a
cheaper one), and with ``local_search`` every 100 or 50 iterations on top (the iteration's best
ant re-optimised in its corridor during the run and offered as the best-so-far), against the
optimum on the same (aligned) lattice.

    .venv/bin/python benchmarks/bench_corridor.py [--seeds 3]

The maps are held out: the ants' parameters were chosen on the scale suite's seed 0 and the
paper's sets, and ``corridor: 3`` and the two ``local_search`` intervals are values fixed before
measuring, never tuned. Three generators with different layouts: the scale generator (circles
covering a fifth of the map, cored threats crossing the start–goal line), the uniform generator
(`generate_scenarios`: non-overlapping circles anywhere, threats in random directions), and the
encounter generator (`encounter_scenario`: circles in clusters, cored threats meeting the route
head-on, overtaking, crossing and turning). The *choice* maps (scale and encounter seeds 11–13,
uniform seed 21) are those on which ``corridor: 3`` was made the default; the *test* maps (seeds
31–33 and 41, the same sizes) were first run after that choice, to check it. Every run is one
`plan` call after the kernels are loaded; *time* is the whole call. Writes
benchmarks/results/corridor.md.
"""

from __future__ import annotations

import statistics
import time
from pathlib import Path

from _machine import bench_parser, write_results
from uavplan.experiments.generate import (
    ScaleCase,
    encounter_scenario,
    generate_scenarios,
    scale_scenario,
)
from uavplan.model.scenario import Scenario
from uavplan.planners import get_planner
from uavplan.planners.base import prepare_planners
from uavplan.world.core import Problem

RESULTS = Path(__file__).parent / "results" / "corridor.md"
#: The settings run on the choice maps.
SETTINGS = {"corridor off": {"corridor": 0}, "defaults (corridor 3)": {},
            "corridor 3, local search every 100": {"corridor": 3, "local_search": 100},
            "corridor 3, local search every 50": {"corridor": 3, "local_search": 50}}
#: The settings run on the test maps.
TEST_SETTINGS = ("corridor off", "defaults (corridor 3)")
#: Map seeds of the choice maps and of the test maps: (scale and encounter, uniform).
MAP_SEEDS = {"choice": ((11, 12, 13), 21), "test": ((31, 32, 33), 41)}


def held_out_sets(seeds: tuple[int, ...], uniform_seed: int) -> dict[str, list[Scenario]]:
    """The held-out maps by set, from the scale and encounter generators at ``seeds`` and the
    uniform generator at ``uniform_seed``."""
    named = f"seeds {seeds[0]}–{seeds[-1]}"
    return {
        f"scale generator, 40 m, 20 static, 5 mobile, {named}":
            [scale_scenario(ScaleCase(40, 20, 5), seed) for seed in seeds],
        f"scale generator, 80 m, 60 static, 10 mobile, {named}":
            [scale_scenario(ScaleCase(80, 60, 10), seed) for seed in seeds],
        f"scale generator, 160 m, 200 static, 20 mobile, {named}":
            [scale_scenario(ScaleCase(160, 200, 20), seed) for seed in seeds],
        f"uniform generator, 30 m, 12 static, 3 mobile, seed {uniform_seed}":
            generate_scenarios(3, uniform_seed, size=30.0, n_static=12, n_mobile=3),
        f"encounter generator, 40 m, 4 clusters, 8 mobile, {named}":
            [encounter_scenario(seed, 40.0, clusters=4, n_mobile=8) for seed in seeds],
        f"encounter generator, 80 m, 8 clusters, 12 mobile, {named}":
            [encounter_scenario(seed, 80.0, clusters=8, n_mobile=12) for seed in seeds],
    }


def set_rows(label: str, scenarios: list[Scenario], settings: dict[str, dict[str, int]],
             seeds: int, first_seed: int = 1) -> list[str]:
    """The table rows of one held-out set: each setting over ``seeds`` colony seeds from
    ``first_seed`` on each map, against ``optimal`` on the same lattice."""
    gaps: dict[str, list[float]] = {name: [] for name in settings}
    seconds: dict[str, list[float]] = {name: [] for name in settings}
    solved = dict.fromkeys(settings, 0)
    improved = dict.fromkeys(settings, 0)
    for scenario in scenarios:
        problem = Problem.from_scenario(scenario)
        floor = get_planner("optimal", frame="aligned").plan(problem)
        assert floor.ok, (scenario.name, floor.message)
        for seed in range(first_seed, first_seed + seeds):
            for name, params in settings.items():
                tick = time.perf_counter()
                result = get_planner("aco-apf", **params).plan(problem, seed=seed)
                seconds[name].append(time.perf_counter() - tick)
                if result.ok:
                    solved[name] += 1
                    gaps[name].append(result.metrics.total_cost
                                      / floor.metrics.total_cost - 1.0)
                extras = result.stats.extras
                improved[name] += (extras.get("corridor_rounds", 0) > 0
                                   or extras.get("local_search_improved", 0) > 0)
    runs = len(scenarios) * seeds
    return [f"| {label} | {name} | {solved[name]}/{runs} | "
            f"{100 * statistics.median(gaps[name]):.2f} % | {100 * max(gaps[name]):.2f} % | "
            f"{statistics.median(seconds[name]):.2f} | {improved[name]}/{runs} |"
            for name in settings]


def main() -> None:
    parser = bench_parser(__doc__)
    parser.add_argument("--seeds", type=int, default=3)
    args = parser.parse_args()
    load_s = prepare_planners(["aco-apf", "optimal"])
    head = ["| held-out set | setting | success | median gap | worst gap | time (s) | improved |",
            "|---|---|---|---|---|---|---|"]
    tables: dict[str, list[str]] = {}
    for kind, (seeds, uniform_seed) in MAP_SEEDS.items():
        settings = SETTINGS if kind == "choice" else {name: SETTINGS[name]
                                                        for name in TEST_SETTINGS}
        tables[kind] = [*head]
        for label, scenarios in held_out_sets(seeds, uniform_seed).items():
            tables[kind] += set_rows(label, scenarios, settings, args.seeds)
    write_results(RESULTS, "The colony's corridor local search on held-out maps", [
        f"`benchmarks/bench_corridor.py`: `aco-apf` (400 iterations, 50 ants), seeds 1–"
        f"{args.seeds} on each map; gap = I / I* − 1 against `optimal` on the same aligned "
        "lattice (its time buckets of h / (4v) make it a near-exact floor under the distance "
        "time model); time is the median `plan` call in seconds; *improved* counts the runs "
        "in which a corridor search replaced the colony's path (at the end or during the run).",
        "",
        "## The maps the default was chosen on",
        "",
        *tables["choice"],
        "",
        "## Test maps, first run after the choice",
        "",
        *tables["test"],
    ], f"Kernel load before the runs: {load_s:.1f} s.")


if __name__ == "__main__":
    main()
