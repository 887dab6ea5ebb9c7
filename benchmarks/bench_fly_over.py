"""What flying over saves: the optimum of each bundled 3-D scenario against the optimum of
the same scenario with every static volume made an infinite column (the UAV must go round
what it could fly over or under), and against the 2-D paper set it was lifted from; the
lifted paper sets also with start and goal at ``CRUISE`` m, above their low towers.

    .venv/bin/python benchmarks/bench_fly_over.py

Writes benchmarks/results/fly_over.md.
"""

from __future__ import annotations

from pathlib import Path

from _machine import bench_parser, machine_description
from uavplan import bundled_scenario, bundled_scenarios, load_scenario
from uavplan.model.scenario import Scenario
from uavplan.planners import get_planner
from uavplan.world.core import Problem

RESULTS = Path(__file__).parent / "results" / "fly_over.md"
#: The altitude of the "cruising" variants of the lifted paper sets (their band is 1–5 m).
CRUISE = 3.0


def columns_only(scenario: Scenario) -> Scenario:
    """``scenario`` with every static threat an infinite column (no vertical extent)."""
    threats = [t.model_copy(update={"z_min": None, "z_max": None, "shape": None})
               for t in scenario.static_threats]
    return scenario.model_copy(update={"static_threats": threats})


def cruising(scenario: Scenario) -> Scenario:
    """``scenario`` with start and goal at :data:`CRUISE` m."""
    return scenario.model_copy(update={"name": f"{scenario.name} at {CRUISE:g} m",
                                       "start": (*scenario.start_xy, CRUISE),
                                       "goal": (*scenario.goal_xy, CRUISE)})


def optimum(scenario: Scenario) -> tuple[float, float, float]:
    """(total cost, length, highest altitude) of the optimum (nan when there is none)."""
    result = get_planner("optimal").plan(Problem.from_scenario(scenario))
    if not result.ok:
        return float("nan"), float("nan"), float("nan")
    top = float(result.path.waypoints[:, 2].max()) if result.path.is_3d else float("nan")
    return result.metrics.total_cost, result.metrics.length, top


def main() -> None:
    bench_parser(__doc__).parse_args()
    rows = []
    for name in bundled_scenarios(3):
        flat = name.removesuffix("-3d")
        lifted = flat in bundled_scenarios(2)
        two_d = f"{optimum(load_scenario(bundled_scenario(flat)))[0]:.3f}" if lifted else "–"
        scenario = load_scenario(bundled_scenario(name))
        for case in (scenario, cruising(scenario)) if lifted else (scenario,):
            over, round_ = optimum(case), optimum(columns_only(case))
            saving = 100 * (1 - over[0] / round_[0])
            rows.append(f"| {case.name} | {over[0]:.3f} | {over[2]:.1f} | {round_[0]:.3f} | "
                        f"{saving:.1f} % | {two_d} |")
    lines = [
        "# What flying over saves",
        "",
        f"Machine: {machine_description()}.",
        "`benchmarks/bench_fly_over.py`: `optimal` on each bundled 3-D scenario (*over*: the "
        "volumes as given, so the UAV may climb over a low one) and on the same scenario with "
        "every static threat an infinite column (*round*); *saving*: 1 − over / round of the "
        "total cost; *2-D*: the optimum of the paper set the scenario was lifted from.",
        "",
        "| scenario | over: total cost | highest z (m) | round: total cost | saving | 2-D |",
        "|---|---|---|---|---|---|",
        *rows,
    ]
    RESULTS.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
