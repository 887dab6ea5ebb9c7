"""Parameter study of ``aco-apf``: its gap to the optimum against each parameter in turn.

One parameter varies at a time around the base setting (the defaults without the corridor search
that ends a default run, so that the ants' own search is measured, or ``--base KEY=VALUE``);
every value runs on the six bundled 2-D scenarios (the paper's sets) over ``--seeds`` seeds.
Reported per value: the median gap to the optimum of each scenario, their mean and their
maximum, and the mean plan time.

    .venv/bin/python benchmarks/bench_parameter_study.py [--seeds 8] [--base elitist=3]

Writes benchmarks/results/parameter_study.md and docs/figures/parameter-study.png.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import yaml

from _machine import bench_parser, machine_description
from uavplan import bundled_scenario, bundled_scenarios
from uavplan.experiments.compare import compare
from uavplan.experiments.statistics import summarize

ROOT = Path(__file__).resolve().parents[1]
RESULTS = Path(__file__).parent / "results" / "parameter_study.md"
FIGURE = ROOT / "docs" / "figures" / "parameter-study.png"
SWEEPS = {
    "ants": [10, 25, 50, 100],
    "iterations": [100, 200, 400, 800],
    "alpha": [0.5, 1.0, 2.0],
    "beta": [1.0, 3.0, 5.0, 7.0, 10.0],
    "rho": [0.02, 0.05, 0.1, 0.3, 0.5],
    "lambda_t": [0.0, 0.5, 1.0, 2.0, 4.0],
    "lambda_r": [0.0, 0.01, 0.1, 1.0],
    "elitist": [0.0, 1.0, 3.0, 10.0],
}


def gaps(files: list[str], params: dict, seeds: int) -> tuple[list[float], float]:
    """Median gap to the optimum per scenario, and the mean plan time."""
    rows = compare(files, [("aco-apf", params), ("optimal", {})], range(seeds))
    summaries = [s for s in summarize(rows) if s.planner == "aco-apf"]
    return [s.median_gap for s in summaries], float(np.mean([s.plan_time_s for s in summaries]))


def main() -> None:
    parser = bench_parser(__doc__)
    parser.add_argument("--seeds", type=int, default=8)
    parser.add_argument("--base", action="append", default=[], metavar="KEY=VALUE")
    args = parser.parse_args()
    base = {"corridor": 0} | {k: yaml.safe_load(v)
                              for k, v in (item.split("=", 1) for item in args.base)}
    files = [str(bundled_scenario(name)) for name in bundled_scenarios(2)]
    started = time.perf_counter()
    results: dict[str, list[tuple[float, list[float], float]]] = {}
    for parameter, values in SWEEPS.items():
        results[parameter] = []
        for value in values:
            per_scenario, seconds = gaps(files, {**base, parameter: value}, args.seeds)
            results[parameter].append((value, per_scenario, seconds))
            print(parameter, value, [f"{100 * g:.2f}" for g in per_scenario], flush=True)
    names = " | ".join(bundled_scenarios(2))
    ants_only = " (corridor 0: the ants' own search)" if base.get("corridor") == 0 else ""
    lines = [
        "# Parameter study of `aco-apf`",
        "",
        f"Machine: {machine_description()}.",
        f"Base setting: the defaults with {base}{ants_only}; one parameter "
        f"varied at a time; {args.seeds} seeds per scenario; gap = I / I* − 1 against "
        f"`optimal` on the same (aligned) lattice; {time.perf_counter() - started:.0f} s in all "
        "(`benchmarks/bench_parameter_study.py`).",
        "",
        f"| parameter | value | mean of median gaps | max | {names} | plan time (s) |",
        "|---|---|---|---|" + "---|" * len(bundled_scenarios(2)) + "---|",
    ]
    for parameter, entries in results.items():
        for value, per_scenario, seconds in entries:
            cells = " | ".join(f"{100 * g:.2f}%" for g in per_scenario)
            lines.append(f"| {parameter} | {value} | {100 * np.mean(per_scenario):.2f}% | "
                         f"{100 * np.max(per_scenario):.2f}% | {cells} | {seconds:.2f} |")
    RESULTS.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    plot(results)


def plot(results) -> None:
    from uavplan.viz.plot import new_figure

    figure = new_figure(figsize=(14, 6))
    axes = figure.subplots(2, 4)
    for ax, (parameter, entries) in zip(axes.ravel(), results.items(), strict=True):
        values = [e[0] for e in entries]
        per = np.array([e[1] for e in entries]) * 100
        ax.plot(values, per.mean(axis=1), "o-", label="mean over scenarios")
        ax.plot(values, per.max(axis=1), "s--", label="worst scenario")
        ax.set_title(parameter)
        ax.set_ylabel("median gap to optimum (%)")
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=8)
    figure.tight_layout()
    FIGURE.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(FIGURE, dpi=100)


if __name__ == "__main__":
    main()
