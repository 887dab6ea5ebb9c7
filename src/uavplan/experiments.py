"""Experiments: run every scenario × planner × seed, then analyse the rows (compare, Table 1).

Running and analysing are apart (OMPL's Benchmark → log → statistics): runs produce rows (the
``--json`` result object of each run, plus ``scenario_file`` and ``gap_to_optimal``), and the
tables are computed from rows alone.
"""

from __future__ import annotations

import csv
import io
import math
import multiprocessing
import os
import warnings
from collections import defaultdict
from collections.abc import Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = [
    "PairTest",
    "RunSpec",
    "Summary",
    "compare",
    "default_workers",
    "paired_tests",
    "percent",
    "run_many",
    "run_one",
    "summarize",
    "table_csv",
    "table_markdown",
]

METRICS = ("threat_cost", "fuel_cost", "total_cost", "total_turn_deg")


@dataclass(frozen=True)
class RunSpec:
    """One run: a scenario file, a planner with parameters, a seed."""

    scenario_file: str
    planner: str
    params: tuple[tuple[str, Any], ...] = ()
    seed: int | None = None


def run_one(spec: RunSpec, time_limit: float | None = None) -> dict[str, Any]:
    """Plan one run and return its row (the result object plus ``scenario_file``)."""
    from uavplan.planners import get_planner
    from uavplan.scenario import load_scenario

    scenario = load_scenario(spec.scenario_file)
    result = get_planner(spec.planner, **dict(spec.params)).plan(scenario, seed=spec.seed,
                                                                 time_limit=time_limit)
    row = result.to_dict()
    row["scenario_file"] = spec.scenario_file
    return row


def default_workers() -> int:
    """The cores this process may use."""
    return max(1, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity")
               else os.cpu_count() or 1)


def run_many(specs: Sequence[RunSpec], workers: int | None = None) -> list[dict[str, Any]]:
    """Run ``specs`` over ``workers`` processes (default: every core), rows in spec order."""
    workers = workers or default_workers()
    if workers == 1 or len(specs) <= 1:
        return [run_one(spec) for spec in specs]
    # spawn, not fork: numba's OpenMP threads make forking the parent process unsafe
    context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=min(workers, len(specs)), mp_context=context) as pool:
        return list(pool.map(run_one, specs, chunksize=1))


def _with_gaps(rows: list[dict[str, Any]], workers: int | None) -> list[dict[str, Any]]:
    """Run ``optimal`` once per scenario and lattice frame the other rows used, and give each
    row its gap I / I* − 1 to the optimum of its own lattice."""
    frames = sorted({(r["scenario_file"], r["stats"].get("frame")) for r in rows
                     if r["planner"] != "optimal" and r["stats"].get("frame")})
    specs = [RunSpec(file, "optimal", (("frame", frame),)) for file, frame in frames]
    optima = run_many(specs, workers)
    best = {(o["scenario_file"], o["stats"].get("frame")): o for o in optima}
    for row in rows:
        optimum = best.get((row["scenario_file"], row["stats"].get("frame")))
        row["gap_to_optimal"] = None
        if optimum and optimum["metrics"] and row["metrics"] and row["status"] == "success":
            row["gap_to_optimal"] = row["metrics"]["total_cost"] / optimum["metrics"][
                "total_cost"] - 1.0
    for optimum in optima:
        optimum["gap_to_optimal"] = 0.0 if optimum["status"] == "success" else None
    return rows + optima


def compare(scenario_files: Sequence[str], planners: Sequence[tuple[str, dict[str, Any]]],
            seeds: Iterable[int], workers: int | None = None) -> list[dict[str, Any]]:
    """Every scenario × planner × seed; ``optimal`` (if listed) runs once per scenario and
    lattice frame and every row gets ``gap_to_optimal`` against the optimum of its lattice."""
    seeds = list(seeds)
    with_optimal = any(name == "optimal" for name, _ in planners)
    specs = [RunSpec(str(file), name, tuple(sorted(params.items())), seed)
             for file in scenario_files for name, params in planners if name != "optimal"
             for seed in seeds]
    rows = run_many(specs, workers)
    if with_optimal:
        return _with_gaps(rows, workers)
    for row in rows:
        row["gap_to_optimal"] = None
    return rows


@dataclass(frozen=True)
class Summary:
    """Mean ± std of the metrics of one (scenario, planner) group, with its gap and timing."""

    scenario: str
    planner: str
    frame: str
    runs: int
    successes: int
    mean: dict[str, float]
    std: dict[str, float]
    median_gap: float | None
    plan_time_s: float


def _mean_std(values: list[float]) -> tuple[float, float]:
    if not values:
        return math.nan, math.nan
    return float(np.mean(values)), float(np.std(values, ddof=1)) if len(values) > 1 else 0.0


def summarize(rows: Iterable[dict[str, Any]]) -> list[Summary]:
    """Group rows by (scenario, planner, lattice frame) in first-seen order; statistics over
    the successful runs."""
    groups: dict[tuple[str, str, str], list[dict[str, Any]]] = defaultdict(list)
    for row in rows:
        groups[(row["scenario"], row["planner"], row["stats"].get("frame", ""))].append(row)
    out = []
    for (scenario, planner, frame), members in groups.items():
        ok = [r for r in members if r["status"] == "success"]
        stats = {m: _mean_std([r["metrics"][m] for r in ok]) for m in METRICS}
        gaps = [r["gap_to_optimal"] for r in ok if r.get("gap_to_optimal") is not None]
        out.append(Summary(
            scenario, planner, frame, len(members), len(ok), {m: s[0] for m, s in stats.items()},
            {m: s[1] for m, s in stats.items()}, float(np.median(gaps)) if gaps else None,
            float(np.mean([r["stats"].get("plan_time_s", math.nan) for r in members]))))
    return out


@dataclass(frozen=True)
class PairTest:
    """Wilcoxon signed-rank test of two planners' total cost on paired seeds."""

    scenario: str
    first: str
    second: str
    pairs: int
    median_difference: float
    p_value: float


def paired_tests(rows: Iterable[dict[str, Any]], metric: str = "total_cost") -> list[PairTest]:
    """For each scenario and planner pair, a two-sided Wilcoxon signed-rank p-value over the
    seeds both planners succeeded on (zero differences dropped; p = 1 when none remain)."""
    from scipy.stats import wilcoxon

    by_key: dict[tuple[str, str], dict[int, float]] = defaultdict(dict)
    for row in rows:
        if row["status"] == "success" and row["seed"] is not None:
            by_key[(row["scenario"], row["planner"])][row["seed"]] = row["metrics"][metric]
    scenarios = list(dict.fromkeys(s for s, _ in by_key))
    tests = []
    for scenario in scenarios:
        planners = [p for s, p in by_key if s == scenario]
        for i, first in enumerate(planners):
            for second in planners[i + 1:]:
                a, b = by_key[(scenario, first)], by_key[(scenario, second)]
                seeds = sorted(set(a) & set(b))
                diff = np.array([a[s] - b[s] for s in seeds])
                nonzero = diff[np.abs(diff) > 1e-12]
                p = 1.0
                if len(nonzero):
                    with warnings.catch_warnings():
                        warnings.simplefilter("ignore", RuntimeWarning)
                        p = float(wilcoxon(nonzero).pvalue)
                tests.append(PairTest(scenario, first, second, len(seeds),
                                      float(np.median(diff)) if len(diff) else math.nan, p))
    return tests


def percent(fraction: float) -> str:
    """A gap as a percentage, with rounding noise around zero shown as 0.00 %."""
    return f"{0.0 if abs(fraction) < 5e-5 else 100 * fraction:.2f}%"


def _pm(mean: float, std: float) -> str:
    return "–" if math.isnan(mean) else f"{mean:.3f} ± {std:.3f}"


def table_markdown(summaries: Sequence[Summary], tests: Sequence[PairTest]) -> str:
    """The Table 1-style table and the pairwise tests as Markdown."""
    lines = ["| scenario | planner | lattice | runs | success | threat cost | path cost | "
             "total cost | total turn (°) | median gap to optimal | plan time (s) |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for s in summaries:
        gap = "–" if s.median_gap is None else f"{percent(s.median_gap)}"
        lines.append(f"| {s.scenario} | {s.planner} | {s.frame} | {s.runs} | {s.successes} | "
                     f"{_pm(s.mean['threat_cost'], s.std['threat_cost'])} | "
                     f"{_pm(s.mean['fuel_cost'], s.std['fuel_cost'])} | "
                     f"{_pm(s.mean['total_cost'], s.std['total_cost'])} | "
                     f"{s.mean['total_turn_deg']:.0f} | {gap} | "
                     f"{s.plan_time_s:.3f} |")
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
        writer.writerow([s.scenario, s.planner, s.frame, s.runs, s.successes,
                         *[v for m in METRICS for v in (s.mean[m], s.std[m])],
                         "" if s.median_gap is None else s.median_gap, s.plan_time_s])
    return buffer.getvalue()
