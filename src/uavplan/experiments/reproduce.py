"""The paper's experiments (Huang et al. 2018, §4): Table 1 and Figs. 6–15 on the bundled sets.

Both colony planners run with one parameter set (their defaults, as the paper uses "the same
parameters settings", without the corridor search that ends a default run: the table compares
the two colonies' own search, which an exact search around their paths would mask), over many
seeds, beside the exact optimum of each lattice.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from uavplan import bundled_scenario
from uavplan.experiments.compare import compare
from uavplan.experiments.runs import ERROR, Progress, row_stats
from uavplan.experiments.statistics import Summary, paired_tests, summarize
from uavplan.experiments.tables import percent, table_csv, table_markdown
from uavplan.model.files import make_folder, write_text, writing
from uavplan.model.scenario import load_scenario
from uavplan.outputs.report import row_appender, rows_text

__all__ = ["PAPER_TABLE1", "ReproduceConfig", "reproduce"]

SETS = (1, 2, 3)
KINDS = ("mixed", "mobile")
ALGORITHMS = ("aco", "aco-apf")
#: Table 1 of the paper: (mobile-threat cost, path cost, total cost).
PAPER_TABLE1 = {
    (1, "mixed", "aco"): (12.4028, 17.6167, 30.0194),
    (1, "mixed", "aco-apf"): (2.8986, 19.3137, 22.2123),
    (1, "mobile", "aco"): (12.8763, 16.7765, 29.6528),
    (1, "mobile", "aco-apf"): (12.3041, 15.8794, 28.1835),
    (2, "mixed", "aco"): (6.9403, 11.7823, 18.7226),
    (2, "mixed", "aco-apf"): (2.7300, 13.7539, 16.4839),
    (2, "mobile", "aco"): (3.5272, 12.3882, 15.9155),
    (2, "mobile", "aco-apf"): (2.5983, 12.3882, 14.9865),
    (3, "mixed", "aco"): (5.3881, 15.5480, 20.9361),
    (3, "mixed", "aco-apf"): (2.2357, 14.5539, 16.7896),
    (3, "mobile", "aco"): (3.6721, 14.5137, 18.1858),
    (3, "mobile", "aco-apf"): (2.3367, 13.9480, 16.2847),
}
#: Which figure of the paper each path panel stands for (sets 1 and 2; set 3 has none).
PAPER_FIGURE = {(1, "mixed", "aco-apf"): 8, (1, "mixed", "aco"): 9,
                (1, "mobile", "aco-apf"): 10, (1, "mobile", "aco"): 11,
                (2, "mixed", "aco-apf"): 12, (2, "mixed", "aco"): 13,
                (2, "mobile", "aco-apf"): 14, (2, "mobile", "aco"): 15}
LABEL = {"aco": "ACO", "aco-apf": "ACO + APF", "optimal": "optimal"}


@dataclass(frozen=True)
class ReproduceConfig:
    """How much to run: seeds, iterations and snapshot iterations."""

    seeds: int = 30
    iterations: int = 400
    snapshots: tuple[int, ...] = (100, 200, 300, 400)
    workers: int | None = None
    planners: tuple[str, ...] = ALGORITHMS

    @classmethod
    def quick(cls) -> ReproduceConfig:
        """The README's main job: every table and figure in well under two minutes."""
        return cls(seeds=6)


def _name(set_number: int, kind: str) -> str:
    return f"paper-set{set_number}-{kind}"


def _planners(config: ReproduceConfig) -> list[tuple[str, dict[str, Any]]]:
    """The colony planners with one parameter set (corridor off), any others at their
    defaults, and optimal."""
    colony = {"iterations": config.iterations, "corridor": 0,
              "snapshots": [s for s in config.snapshots if s <= config.iterations]}
    chosen = [(name, colony if name in ALGORITHMS else {}) for name in config.planners
              if name != "optimal"]
    return [*chosen, ("optimal", {})]


def _lookup(summaries: Sequence[Summary], scenario: str, planner: str, frame: str | None = None
            ) -> Summary | None:
    for s in summaries:
        if s.scenario == scenario and s.planner == planner and (frame is None or
                                                                  s.frame == frame):
            return s
    return None


def _table1(rows: list[dict[str, Any]], planners: Sequence[str] = ALGORITHMS
            ) -> tuple[str, str]:
    """Table 1 beside the paper's numbers, as Markdown and CSV."""
    summaries = summarize(rows)
    tests = {(t.scenario, t.first, t.second): t for t in paired_tests(rows)}
    head = ("| set | threats | algorithm | mobile-threat cost | path cost | total cost | "
            "paper: threat / path / total | median gap to optimal | total turn (°) | lattice |")
    md = [head, "|---|---|---|---|---|---|---|---|---|---|"]
    csv_rows = ["set,threats,algorithm,threat_mean,threat_std,path_mean,path_std,total_mean,"
                "total_std,paper_threat,paper_path,paper_total,median_gap,total_turn_deg,lattice"]
    for set_number in SETS:
        for kind in KINDS:
            scenario = _name(set_number, kind)
            for algorithm in planners:
                s = _lookup(summaries, scenario, algorithm)
                if s is None:
                    continue
                paper = PAPER_TABLE1.get((set_number, kind, algorithm), (math.nan,) * 3)
                gap = "–" if s.median_gap is None else f"{percent(s.median_gap)}"
                cells = [f"{s.mean[m]:.3f} ± {s.std[m]:.3f}"
                         for m in ("threat_cost", "fuel_cost", "total_cost")]
                quoted = ("–" if math.isnan(paper[0]) else
                          f"{paper[0]:.2f} / {paper[1]:.2f} / {paper[2]:.2f}")
                md.append(f"| {set_number} | {kind} | {LABEL.get(algorithm, algorithm)} | "
                          + " | ".join(cells) + f" | {quoted} | {gap} | "
                            f"{s.mean['total_turn_deg']:.0f} | {s.frame} |")
                csv_rows.append(",".join(str(v) for v in (
                    set_number, kind, algorithm,
                    *[x for m in ("threat_cost", "fuel_cost", "total_cost")
                      for x in (s.mean[m], s.std[m])], *paper,
                    "" if s.median_gap is None else s.median_gap, s.mean["total_turn_deg"],
                    s.frame)))
            for frame in ("aligned", "map"):
                optimum = _lookup(summaries, scenario, "optimal", frame)
                if optimum is not None:
                    md.append(f"| {set_number} | {kind} | optimal ({frame} lattice) | "
                              f"{optimum.mean['threat_cost']:.3f} | {optimum.mean['fuel_cost']:.3f}"
                              f" | {optimum.mean['total_cost']:.3f} | – | 0.00% | "
                              f"{optimum.mean['total_turn_deg']:.0f} | {frame} |")
            test = tests.get((scenario, "aco", "aco-apf"))
            if test is not None:
                md.append(f"| {set_number} | {kind} | ACO − (ACO + APF), total cost | median "
                          f"{test.median_difference:+.3f} over {test.pairs} seeds | | Wilcoxon "
                          f"p = {test.p_value:.2g} | | | | |")
    return "\n".join(md) + "\n", "\n".join(csv_rows) + "\n"


def _representative(rows: list[dict[str, Any]], scenario: str, planner: str
                    ) -> dict[str, Any] | None:
    """The run whose total cost is the median of its group (lower median for even counts)."""
    group = sorted((r for r in rows if r["scenario"] == scenario and r["planner"] == planner
                    and r["status"] == "success"), key=lambda r: r["metrics"]["total_cost"])
    return group[(len(group) - 1) // 2] if group else None


def _convergence_figure(rows: list[dict[str, Any]], set_number: int, file: Path) -> None:
    from uavplan.viz.plot import new_figure, plot_convergence

    figure = new_figure(figsize=(11, 4.2))
    axes = figure.subplots(1, 2)
    for ax, kind, letter in zip(axes, KINDS, "ab", strict=True):
        scenario = _name(set_number, kind)
        series = {a: [r["history"]["best_length"] for r in rows
                      if r["scenario"] == scenario and r["planner"] == a
                      and r["status"] != ERROR] for a in ALGORITHMS}
        plot_convergence(series, ax)
        ax.set_title(f"({letter}) set {set_number}, "
                     + ("static and mobile threats" if kind == "mixed" else "mobile threats only"))
    figure.tight_layout()
    with writing(file, "figure"):
        figure.savefig(file, dpi=110)


def _path_figure(rows: list[dict[str, Any]], set_number: int, kind: str, planner: str,
                 file: Path) -> None:
    from uavplan.viz.plot import new_figure, plot_path, plot_scenario, plot_uav_positions

    scenario_name = _name(set_number, kind)
    run = _representative(rows, scenario_name, planner)
    if run is None:
        return
    from uavplan.world.core import World

    scenario = load_scenario(run["scenario_file"])
    world = World.from_scenario(scenario)
    frame = row_stats(run).frame
    optimum = next((r for r in rows if r["scenario"] == scenario_name
                    and r["planner"] == "optimal" and row_stats(r).frame == frame
                    and r["status"] == "success"), None)
    times = run["path"]["times"]
    moments = np.linspace(0.0, times[-1], 4).tolist()
    snapshots = sorted(run["snapshots"].items(), key=lambda kv: int(kv[0]))
    figure = new_figure(figsize=(3.3 * (1 + len(snapshots)), 3.6))
    axes = np.atleast_1d(figure.subplots(1, 1 + len(snapshots)))
    plot_scenario(world, axes[0], times=moments, track_until=times[-1])
    if optimum is not None:
        plot_path(optimum["path"]["waypoints"], axes[0], label="optimal", ls="--", lw=1.2)
    plot_path(run["path"]["waypoints"], axes[0], label=planner)
    plot_uav_positions(run["path"]["waypoints"], times, moments, axes[0])
    axes[0].set_title(f"(a) entire path, I = {run['metrics']['total_cost']:.2f}", fontsize=9)
    axes[0].legend(fontsize=7, loc="best")
    for ax, (iteration, waypoints), letter in zip(axes[1:], snapshots, "bcdefgh", strict=False):
        plot_scenario(world, ax, times=moments, track_until=times[-1])
        plot_path(waypoints, ax, label=planner)
        ax.set_title(f"({letter}) k = {iteration}", fontsize=9)
    for ax in axes:
        ax.set_xlabel("")
        ax.set_ylabel("")
        ax.tick_params(labelsize=7)
    paper = PAPER_FIGURE.get((set_number, kind, planner))
    figure.suptitle(f"{scenario_name}: {LABEL[planner]}, seed {run['seed']} (median run)"
                    + (f" — cf. paper Fig. {paper}" if paper else ""), fontsize=10)
    figure.tight_layout()
    with writing(file, "figure"):
        figure.savefig(file, dpi=100)


def _write_tables(rows: list[dict[str, Any]], out: Path, planners: Sequence[str]) -> None:
    """rows.jsonl, table1.md/.csv and table.md/.csv of ``rows``."""
    write_text(out / "rows.jsonl", rows_text(rows))
    md, csv_text = _table1(rows, planners)
    write_text(out / "table1.md", md)
    write_text(out / "table1.csv", csv_text)
    write_text(out / "table.md", table_markdown(summarize(rows), paired_tests(rows)))
    write_text(out / "table.csv", table_csv(summarize(rows)))


def reproduce(out: Path, config: ReproduceConfig | None = None,
              progress: Progress | None = None) -> list[dict[str, Any]]:
    """Run the paper's experiments and write table1.md/.csv, table.md, rows.jsonl and the
    figures into ``out``; return every run's row.

    Each row is appended to rows.jsonl as it finishes; on an interrupt (KeyboardInterrupt)
    the rows and tables of the runs finished so far are written before it propagates; the
    figures need every run.
    """
    config = config or ReproduceConfig()
    make_folder(out)
    files = [str(bundled_scenario(_name(i, k))) for i in SETS for k in KINDS]
    rows: list[dict[str, Any]] = []
    try:
        compare(files, _planners(config), range(config.seeds), config.workers, rows, progress,
                row_appender(out / "rows.jsonl"))
    except KeyboardInterrupt:
        _write_tables(rows, out, config.planners)
        raise
    _write_tables(rows, out, config.planners)
    for set_number in SETS:
        _convergence_figure(rows, set_number, out / f"convergence-set{set_number}.png")
        for kind in KINDS:
            for planner in (p for p in ALGORITHMS if p in config.planners):
                _path_figure(rows, set_number, kind, planner,
                             out / f"paths-set{set_number}-{kind}-{planner}.png")
    return rows
