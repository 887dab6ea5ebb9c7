"""Experiments: run every scenario × planner × seed, then analyse the rows (compare, Table 1).

Running and analysing are apart (OMPL's Benchmark → log → statistics): runs produce rows (the
``--json`` result object of each run, plus ``scenario_file`` and ``gap_to_optimal``), and the
tables are computed from rows alone. A run that cannot run — a parameter its planner refuses,
a memory guard, an exception, a worker process that dies — is a row too, with status
``error`` and the reason as its message: one run never costs the others their rows.
"""

from __future__ import annotations

import csv
import io
import json
import math
import multiprocessing
import os
import warnings
from collections import defaultdict
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from uavplan.experiments import interrupts

if TYPE_CHECKING:
    from uavplan.result import RunStats

__all__ = [
    "ERROR",
    "PairTest",
    "Progress",
    "RunSpec",
    "Summary",
    "compare",
    "default_workers",
    "error_row",
    "gap",
    "paired_tests",
    "percent",
    "planner_from_settings",
    "row_stats",
    "run_many",
    "run_one",
    "summarize",
    "table_csv",
    "table_markdown",
]

METRICS = ("threat_cost", "fuel_cost", "total_cost", "total_turn_deg")
#: The status of a row whose run could not run (its message says why).
ERROR = "error"
#: Parameters not shown in a planner's label: the lattice has its own column.
_UNLABELLED = frozenset({"frame"})

Progress = Callable[[int, int], None]


@dataclass(frozen=True)
class RunSpec:
    """One run: a scenario file, a planner with parameters, a seed."""

    scenario_file: str
    planner: str
    params: tuple[tuple[str, Any], ...] = ()
    seed: int | None = None


def planner_from_settings(name: str, params: dict[str, Any]) -> Any:
    """The planner ``name`` with ``params`` as a user wrote them: a true/false given to a
    parameter that is not a switch is refused (validation would count it as 1 or 0)."""
    from uavplan.errors import ParameterError
    from uavplan.planners import get_planner

    fields = type(get_planner(name).params).model_fields
    for key, value in params.items():
        if isinstance(value, bool) and key in fields and fields[key].annotation is not bool:
            raise ParameterError(f"planner {name}", key, "expected a number, not true/false",
                                value)
    return get_planner(name, **params)


def error_row(spec: RunSpec, message: str) -> dict[str, Any]:
    """The row of a run that could not run: status ``error`` and why, no path.

    Its ``params`` are the planner's full parameters when the planner accepts them (as a
    finished run's are, so both group together), else the parameters as given.
    """
    from uavplan.model.scenario import ScenarioError
    from uavplan.planners import get_planner

    try:
        params = get_planner(spec.planner, **dict(spec.params)).params.model_dump(mode="json")
    except ScenarioError:
        params = dict(spec.params)
    return {"planner": spec.planner, "status": ERROR, "message": " ".join(message.split()),
            "seed": spec.seed, "scenario": Path(spec.scenario_file).stem, "params": params,
            "path": None, "metrics": None, "history": {}, "snapshots": {}, "stats": {},
            "scenario_file": spec.scenario_file}


def run_one(spec: RunSpec, time_limit: float | None = None) -> dict[str, Any]:
    """Plan one run and return its row (the result object plus ``scenario_file``); a run that
    raises is an :func:`error_row`."""
    from uavplan.model.scenario import ScenarioError, load_scenario
    from uavplan.planners import get_planner

    scenario = None
    try:
        scenario = load_scenario(spec.scenario_file)
        planner = get_planner(spec.planner, **dict(spec.params))
        result = planner.plan(scenario, seed=spec.seed, time_limit=time_limit)
    except Exception as exc:  # any failure of one run becomes its row, never the batch's end
        reason = str(exc) if isinstance(exc, ScenarioError) else f"{type(exc).__name__}: {exc}"
        row = error_row(spec, reason)
        if scenario is not None:
            row["scenario"] = scenario.name
        return row
    row = result.to_dict()
    row["scenario_file"] = spec.scenario_file
    return row


def row_stats(row: dict[str, Any]) -> RunStats:
    """The typed ``stats`` of a row (a row that could not run has none set)."""
    from uavplan.result import RunStats

    return RunStats.from_dict(row.get("stats") or {})


def default_workers() -> int:
    """The cores this process may use."""
    return max(1, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity")
               else os.cpu_count() or 1)


#: Memory one worker process of a batch needs at its peak (bytes): about 200 MB measured on
#: the bundled scenarios, with a margin.
WORKER_BYTES = 256 * 2**20


def worker_limit() -> int:
    """The most worker processes the machine allows: one per core this process may use, and
    no more than the available memory holds at WORKER_BYTES each (at least one)."""
    try:
        available = os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError):
        return default_workers()
    return max(1, min(default_workers(), available // WORKER_BYTES))


Task = Callable[[RunSpec], dict[str, Any]]


def _run_serially(specs: Sequence[RunSpec], task: Task,
                  done: Callable[[int, dict[str, Any]], None]) -> None:
    for i, spec in enumerate(specs):
        row = task(spec)
        interrupts.check()  # the planner turned the interrupt into `cancelled`: stop them all
        done(i, row)


def _run_in_pool(specs: Sequence[RunSpec], indices: list[int], workers: int, task: Task,
                 done: Callable[[int, dict[str, Any]], None]) -> list[int]:
    """Run ``specs[indices]`` over ``workers`` spawned processes; return the indices whose
    runs were lost because a worker process died (every other run is passed to ``done``)."""
    # spawn, not fork: numba's OpenMP threads make forking the parent process unsafe
    context = multiprocessing.get_context("spawn")
    interrupts.quiet_resource_tracker()
    pool = ProcessPoolExecutor(max_workers=min(workers, len(indices)), mp_context=context)
    lost: list[int] = []
    try:
        with interrupts.children_ignore_interrupts():
            futures: dict[Future, int] = {pool.submit(task, specs[i]): i for i in indices}
        pending = set(futures)
        while pending:
            finished, pending = wait(pending, return_when=FIRST_COMPLETED)
            for future in finished:
                try:
                    done(futures[future], future.result())
                except BrokenProcessPool:
                    lost.append(futures[future])
    except BaseException:
        _stop_pool(pool)
        raise
    pool.shutdown(wait=True)
    return sorted(lost)


def _stop_pool(pool: ProcessPoolExecutor) -> None:
    """Cancel what has not started and end the worker processes now, not after their runs.

    (ProcessPoolExecutor has no public call that stops its workers before Python 3.14's
    ``terminate_workers``; its process table is the one way.)
    """
    processes = list(getattr(pool, "_processes", {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for process in processes:
        process.terminate()
    for process in processes:
        process.join(1.0)
        if process.is_alive():
            process.kill()


def run_many(specs: Sequence[RunSpec], workers: int | None = None,
             on_row: Callable[[dict[str, Any]], None] | None = None, task: Task = run_one
             ) -> list[dict[str, Any]]:
    """Run ``task`` (:func:`run_one`) on each of ``specs`` over ``workers`` processes
    (default: every core), rows in spec order; ``on_row`` gets each row as it finishes.

    When a worker process dies, the runs it took down are run again one at a time, so the
    run that kills its process is found and becomes an error row while the others finish.
    """
    rows: list[dict[str, Any] | None] = [None] * len(specs)

    def done(i: int, row: dict[str, Any]) -> None:
        rows[i] = row
        if on_row is not None:
            on_row(row)

    workers = workers or default_workers()
    if workers == 1 or len(specs) <= 1:
        _run_serially(specs, task, done)
        return rows  # type: ignore[return-value]
    lost = _run_in_pool(specs, list(range(len(specs))), workers, task, done)
    while lost:
        suspect, rest = lost[0], lost[1:]
        if _run_in_pool(specs, [suspect], 1, task, done):
            done(suspect, error_row(specs[suspect], "the worker process running it died"))
        lost = _run_in_pool(specs, rest, workers, task, done) if rest else []
    return rows  # type: ignore[return-value]


def gap(cost: float, optimum: float) -> float | None:
    """The relative gap I / I* − 1 to the optimum. Against a zero-cost optimum (w_F = 0 and no
    threat on the way) a path of zero cost has gap 0 and any other an undefined gap (None)."""
    if optimum > 0:
        return cost / optimum - 1.0
    return 0.0 if math.isclose(cost, 0.0, abs_tol=1e-12) else None


def _optimum_specs(rows: list[dict[str, Any]], files: Sequence[str],
                   params: dict[str, Any]) -> list[RunSpec]:
    """One optimum per scenario and lattice frame its other rows used (or, for a scenario
    without such rows, one on the optimum's own frame), with the optimum's own parameters; a
    frame set for the optimum holds for all of its runs."""
    specs = []
    for file in files:
        frames = sorted({frame for r in rows if r["scenario_file"] == file
                         and (frame := row_stats(r).frame)})
        if "frame" in params or not frames:
            specs.append(RunSpec(file, "optimal", tuple(sorted(params.items()))))
        else:
            specs += [RunSpec(file, "optimal", tuple(sorted((params | {"frame": f}).items())))
                      for f in frames]
    return specs


def _assign_gaps(rows: list[dict[str, Any]], optima: list[dict[str, Any]]) -> None:
    """Give each row its gap to the optimum of its own scenario file and lattice frame."""
    best = {(o["scenario_file"], row_stats(o).frame): o["metrics"]["total_cost"]
            for o in optima if o["status"] == "success"}
    for row in rows:
        optimum = best.get((row["scenario_file"], row_stats(row).frame))
        row["gap_to_optimal"] = None
        if optimum is not None and row["status"] == "success":
            row["gap_to_optimal"] = gap(row["metrics"]["total_cost"], optimum)
    for optimum in optima:
        optimum["gap_to_optimal"] = 0.0 if optimum["status"] == "success" else None


def compare(scenario_files: Sequence[str], planners: Sequence[tuple[str, dict[str, Any]]],
            seeds: Iterable[int], workers: int | None = None,
            finished: list[dict[str, Any]] | None = None,
            progress: Progress | None = None) -> list[dict[str, Any]]:
    """Every scenario × planner × seed; ``optimal`` (if listed, alone or not) runs once per
    scenario and lattice frame with its own parameters, and every row gets ``gap_to_optimal``
    against the optimum of its scenario file and lattice.

    ``finished``, when given, holds every finished row as it comes: an interrupt
    (KeyboardInterrupt) leaves it with the rows done so far, their gaps assigned from the
    optima already done. ``progress(done, total)`` follows the runs.
    """
    files = [str(file) for file in scenario_files]
    seeds = list(seeds)
    optimal = [params for name, params in planners if name == "optimal"]
    specs = [RunSpec(file, name, tuple(sorted(params.items())), seed)
             for file in files for name, params in planners if name != "optimal"
             for seed in seeds]
    rows = [] if finished is None else finished
    colony: list[dict[str, Any]] = []
    optima: list[dict[str, Any]] = []
    total = len(specs) + (len(files) if optimal else 0)

    def collect(into: list[dict[str, Any]]) -> Callable[[dict[str, Any]], None]:
        def take(row: dict[str, Any]) -> None:
            into.append(row)
            rows.append(row)
            if progress is not None:
                progress(len(rows), max(total, len(rows)))
        return take

    try:
        colony = run_many(specs, workers, collect(colony))
        if optimal:
            optimum_specs = _optimum_specs(colony, files, optimal[0])
            total = len(specs) + len(optimum_specs)
            optima = run_many(optimum_specs, workers, collect(optima))
    finally:
        _assign_gaps(colony, optima)
    rows[:] = colony + optima
    return rows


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
    remain). Planners and scenarios are named by their :class:`Summary` labels."""
    from scipy.stats import wilcoxon

    rows = list(rows)
    labels, scenario_labels = _planner_labels(rows), _scenario_labels(rows)
    by_key: dict[tuple[str, str], dict[int, float]] = defaultdict(dict)
    for row in rows:
        if row["status"] == "success" and row["seed"] is not None:
            by_key[(_scenario_key(row), labels[(row["planner"], _params_key(row))])][
                row["seed"]] = row["metrics"][metric]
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
                tests.append(PairTest(scenario_labels[scenario][1], first, second, len(seeds),
                                      float(np.median(diff)) if len(diff) else math.nan, p))
    return tests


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
