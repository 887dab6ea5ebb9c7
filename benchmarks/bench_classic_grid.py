"""The classic 20 × 20 grid-ACO example (data/classic-aco-grid): best path length of
``aco`` with 50 ants and 100 iterations over many seeds, beside the optimum 37.899 (8-connected,
no corner cutting) and the peers measured in that folder's README.txt.

    .venv/bin/python benchmarks/bench_classic_grid.py [--seeds 21]

Writes benchmarks/results/classic_grid.md.
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

import numpy as np

from _machine import bench_parser, machine_description
from uavplan.model.scenario import scenario_from_dict
from uavplan.planners import get_planner
from uavplan.world.core import Problem
from uavplan.world.lattice import build_lattice
from uavplan.world.lattice.grid import goal_distance_field

ROOT = Path(__file__).resolve().parents[1]
GRID = ROOT / "data" / "classic-aco-grid" / "grid.json"
RESULTS = Path(__file__).parent / "results" / "classic_grid.md"
OPTIMUM = 37.899

SETTINGS = {
    "defaults (detour η, geodesic distance, backtracking, e = 3, corridor 3)": {},
    "defaults without the corridor search (corridor 0)": {"corridor": 0},
    "the paper preset (eqs. 11–15 alone: e = 0, dies at dead ends)": {"preset": "paper"},
    "paper preset with the Elitist Ant System (e = 3)": {"preset": "paper", "elitist": 3.0},
    "paper preset, backtracking at dead ends": {"preset": "paper", "dead_end": "backtrack"},
    "paper preset, geodesic distance (distance field)": {"preset": "paper",
                                                         "heuristic": "geodesic"},
}


def classic_scenario(folder: Path):
    grid = np.array(json.loads(GRID.read_text()), dtype=np.uint8)
    np.save(folder / "grid.npy", grid)
    return scenario_from_dict({"name": "classic-aco-grid", "start": [0.5, 0.5],
                               "goal": [19.5, 19.5],
                               "occupancy": {"file": "grid.npy", "format": "npy"}},
                              base_dir=folder)


def main() -> None:
    parser = bench_parser(__doc__)
    parser.add_argument("--seeds", type=int, default=21)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        scenario = classic_scenario(Path(folder))
        lattice = build_lattice(scenario)
        exact = goal_distance_field(lattice)[lattice.start_node]
        lines = [
            "# The classic 20 × 20 grid-ACO example",
            "",
            f"Machine: {machine_description()}.",
            f"`aco`, 50 ants, 100 iterations, {args.seeds} seeds (0–{args.seeds - 1}), start "
            "cell (0, 0), goal cell (19, 19), 8-connected without corner cutting; lattice "
            f"optimum {exact:.3f} (README: {OPTIMUM}). Other parameters at their defaults "
            "(α = 1, β = 7, ρ = 0.05, Q = 1, τ0 = 1) unless the row says otherwise "
            f"(`benchmarks/bench_classic_grid.py`). Load average at the end: "
            f"{', '.join(f'{x:.2f}' for x in os.getloadavg())}.",
            "",
            "| setting | best length min / median / max | median gap | seeds at the optimum |"
            " ant-steps/s |",
            "|---|---|---|---|---|",
        ]
        for label, extra in SETTINGS.items():
            planner = get_planner("aco", ants=50, iterations=100, **extra)
            results = [planner.plan(Problem.from_scenario(scenario),
                                    seed=s) for s in range(args.seeds)]
            lengths = np.array([r.metrics.length for r in results])
            rate = (sum(r.stats.extras["ant_steps"] for r in results)
                    / sum(r.stats.search_time_s for r in results))
            at_opt = int((lengths <= exact + 1e-6).sum())
            lines.append(f"| {label} | {lengths.min():.2f} / {np.median(lengths):.2f} / "
                         f"{lengths.max():.2f} | {100 * (np.median(lengths) / exact - 1):.2f}% "
                         f"| {at_opt} of {args.seeds} | {rate:,.0f} |")
    lines += [
        "",
        "Peers, from data/classic-aco-grid/README.txt (3 seeds, min / median / max):",
        "the classic MATLAB code 35.80 / 36.38 / 36.38 *with* corner cutting (optimum 34.385),",
        "about 2.1 thousand ant-steps/s; the PythonRobotics pull request 36.38 / 40.04 / 41.46",
        "with corner cutting, about 90 thousand; ShisatoYano's grid ACO 38.49 / 38.73 / 40.14",
        "without corner cutting, about 220 thousand.",
    ]
    RESULTS.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
