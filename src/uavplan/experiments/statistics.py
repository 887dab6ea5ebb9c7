"""The statistics of a batch's rows: mean ± std per group, and Wilcoxon tests between planners.

The rows are those of :mod:`uavplan.experiments.runs` (``compare``, ``reproduce``, ``bench``);
the statistics are computed from rows alone, never by running anything.
"""

from __future__ import annotations

import json
import math
import warnings
from collections import defaultdict
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np

from uavplan.experiments.runs import ERROR, row_stats

__all__ = ["METRICS", "PairTest", "Summary", "paired_tests", "summarize"]

METRICS = ("threat_cost", "fuel_cost", "total_cost", "total_turn_deg")
#: Parameters not shown in a planner's label: the lattice has its own column.
_UNLABELLED = frozenset({"frame"})


@dataclass(frozen=True)
class Summary:
    """Mean ± std of the metrics of one group — a scenario file, a planner with one parameter
    setting, a lattice frame — with its gap and timing.

    ``scenario`` and ``planner`` are the plain names; ``scenario_label`` adds the file when two
    files share a name, ``label`` the parameters that tell this setting of the planner from
    its others in the same rows (``aco (elitist=0)``).
    """

    scenario: str
    planner: str
    frame: str
    runs: int
    successes: int
    mean: dict[str, float]
    std: dict[str, float]
    median_gap: float | None
    plan_time_s: float
    label: str
    scenario_label: str


def _mean_std(values: list[float]) -> tuple[float, float]:
    if not values:
        return math.nan, math.nan
    return float(np.mean(values)), float(np.std(values, ddof=1)) if len(values) > 1 else 0.0


def _scenario_key(row: dict[str, Any]) -> str:
    """Rows are of one scenario when they name one file (older rows without it: one name)."""
    return str(row.get("scenario_file") or row["scenario"])


def _params_key(row: dict[str, Any]) -> str:
    return json.dumps(row.get("params") or {}, sort_keys=True)


def _planner_labels(rows: list[dict[str, Any]]) -> dict[tuple[str, str], str]:
    """(planner, parameters key) → the planner's name with the parameters whose values differ
    between its settings in ``rows``."""
    settings: dict[str, dict[str, dict[str, Any]]] = defaultdict(dict)
    for row in rows:
        settings[row["planner"]][_params_key(row)] = row.get("params") or {}
    labels = {}
    for planner, by_key in settings.items():
        keys = sorted({k for params in by_key.values() for k in params} - _UNLABELLED)
        differing = [k for k in keys
                     if len({json.dumps(p.get(k), sort_keys=True) for p in by_key.values()}) > 1]
        for key, params in by_key.items():
            shown = ", ".join(f"{k}={json.dumps(params.get(k))}" for k in differing)
            labels[(planner, key)] = f"{planner} ({shown})" if shown else planner
    return labels


def _scenario_labels(rows: list[dict[str, Any]]) -> dict[str, tuple[str, str]]:
    """Scenario key → (its name, the name with the file beside it when another file has the
    same name)."""
    names: dict[str, str] = {}
    for row in rows:
        if row["status"] != ERROR or _scenario_key(row) not in names:
            names[_scenario_key(row)] = row["scenario"]
    counts: dict[str, int] = defaultdict(int)
    for name in names.values():
        counts[name] += 1
    return {key: (name, name if counts[name] == 1 else f"{name} ({key})")
            for key, name in names.items()}


def summarize(rows: Iterable[dict[str, Any]]) -> list[Summary]:
    """Group rows by (scenario file, planner and parameters, lattice frame) in first-seen
    order; statistics over the successful runs."""
    rows = list(rows)
    labels, scenario_labels = _planner_labels(rows), _scenario_labels(rows)
    groups: dict[tuple[str, str, str, str], list[dict[str, Any]]] = defaultdict(list)
    for row in rows:
        groups[(_scenario_key(row), row["planner"], _params_key(row),
                row_stats(row).frame or "")].append(row)
    out = []
    for (scenario, planner, params, frame), members in groups.items():
        ok = [r for r in members if r["status"] == "success"]
        stats = {m: _mean_std([r["metrics"][m] for r in ok]) for m in METRICS}
        gaps = [r["gap_to_optimal"] for r in ok if r.get("gap_to_optimal") is not None]
        times = [t for r in members if (t := row_stats(r).plan_time_s) is not None]
        out.append(Summary(
            scenario_labels[scenario][0], planner, frame, len(members), len(ok),
            {m: s[0] for m, s in stats.items()}, {m: s[1] for m, s in stats.items()},
            float(np.median(gaps)) if gaps else None,
            float(np.mean(times)) if times else math.nan, labels[(planner, params)],
            scenario_labels[scenario][1]))
    return out


def _named_by_frame(by_setting: dict[tuple[str, str, str, str], dict[int, float]]
                    ) -> dict[tuple[str, str], dict[int, float]]:
    """The values of each (scenario, label, frame, parameters) under its name in the tests,
    one name per summary row: its label; ``label [frame]`` where the scenario holds the label
    on more than one frame; and the parameters too where that still names two settings (a
    frame set to the planner's own beside none)."""
    def named(scenario: str, label: str, frame: str, params: str) -> str:
        settings = [key for key in by_setting if key[:2] == (scenario, label)]
        if len(settings) == 1:
            return label
        if sum(key[2] == frame for key in settings) == 1:
            return f"{label} [{frame}]"
        return f"{label} [{frame}, {params}]"

    return {(key[0], named(*key)): values for key, values in by_setting.items()}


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
    """For each scenario file and pair of planner settings, a two-sided Wilcoxon signed-rank
    p-value over the seeds both succeeded on (zero differences dropped; p = 1 when none
    remain). Planners and scenarios are named by their :class:`Summary` labels, a setting run
    on two lattice frames in one scenario by its label and frame (``aco [map]``), as the
    summary's rows group them; each pair is ordered by name, so the sign of a difference does
    not depend on the order the rows came in (compare's spec order, bench's completion
    order)."""
    from scipy.stats import wilcoxon

    rows = list(rows)
    labels, scenario_labels = _planner_labels(rows), _scenario_labels(rows)
    by_setting: dict[tuple[str, str, str, str], dict[int, float]] = defaultdict(dict)
    for row in rows:
        if row["status"] == "success" and row["seed"] is not None:
            params = _params_key(row)
            by_setting[(_scenario_key(row), labels[(row["planner"], params)],
                        row_stats(row).frame or "", params)][row["seed"]] = row["metrics"][metric]
    by_key = _named_by_frame(by_setting)
    scenarios = list(dict.fromkeys(s for s, _ in by_key))
    tests = []
    for scenario in scenarios:
        planners = sorted(p for s, p in by_key if s == scenario)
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
                tests.append(PairTest(scenario_labels[scenario][1], first, second, len(seeds),
                                      float(np.median(diff)) if len(diff) else math.nan, p))
    return tests

