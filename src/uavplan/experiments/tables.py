"""The tables of a batch's statistics: Markdown (Table 1 style, with the paired tests) and CSV."""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Sequence

from uavplan.experiments.statistics import METRICS, PairTest, Summary

__all__ = ["percent", "table_csv", "table_markdown"]


def percent(fraction: float) -> str:
    """A gap as a percentage, with rounding noise around zero shown as 0.00 %."""
    return f"{0.0 if abs(fraction) < 5e-5 else 100 * fraction:.2f}%"


def _number(value: float, spec: str) -> str:
    return "–" if math.isnan(value) else format(value, spec)


def _pm(mean: float, std: float) -> str:
    return "–" if math.isnan(mean) else f"{mean:.3f} ± {std:.3f}"


def table_markdown(summaries: Sequence[Summary], tests: Sequence[PairTest]) -> str:
    """The Table 1-style table and the pairwise tests as Markdown."""
    lines = ["| scenario | planner | lattice | runs | success | threat cost | path cost | "
             "total cost | total turn (°) | median gap to optimal | plan time (s) |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for s in summaries:
        gap = "–" if s.median_gap is None else f"{percent(s.median_gap)}"
        lines.append(f"| {s.scenario_label} | {s.label} | {s.frame} | {s.runs} | {s.successes} | "
                     f"{_pm(s.mean['threat_cost'], s.std['threat_cost'])} | "
                     f"{_pm(s.mean['fuel_cost'], s.std['fuel_cost'])} | "
                     f"{_pm(s.mean['total_cost'], s.std['total_cost'])} | "
                     f"{_number(s.mean['total_turn_deg'], '.0f')} | {gap} | "
                     f"{_number(s.plan_time_s, '.3f')} |")
    if tests:
        lines += ["", "| scenario | planners | paired seeds | median difference of total "
                      "cost | Wilcoxon p |", "|---|---|---|---|---|"]
        for t in tests:
            lines.append(f"| {t.scenario} | {t.first} − {t.second} | {t.pairs} | "
                         f"{t.median_difference:+.3f} | {t.p_value:.2g} |")
    return "\n".join(lines) + "\n"


def table_csv(summaries: Sequence[Summary]) -> str:
    """The summary table as CSV, one row per (scenario, planner)."""
    buffer = io.StringIO()
    writer = csv.writer(buffer)
    writer.writerow(["scenario", "planner", "frame", "runs", "successes",
                     *[f"{m}_{k}" for m in METRICS for k in ("mean", "std")],
                     "median_gap_to_optimal", "plan_time_s"])
    for s in summaries:
        writer.writerow([s.scenario_label, s.label, s.frame, s.runs, s.successes,
                         *[v for m in METRICS for v in (s.mean[m], s.std[m])],
                         "" if s.median_gap is None else s.median_gap, s.plan_time_s])
    return buffer.getvalue()
