"""Running many plans: one row per run, over a pool of worker processes.

A row is the ``--json`` result object of a run plus its ``scenario_file``. A run that cannot
run — a scenario its planner refuses, a memory guard, an exception, a worker process that
dies — is a row too, with status ``error`` and the reason as its message: one run never costs
the others their rows.
"""

from __future__ import annotations

import multiprocessing
import os
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from uavplan.experiments import interrupts

if TYPE_CHECKING:
    from uavplan.result import RunStats

__all__ = ["ERROR", "WORKER_BYTES", "Progress", "RunSpec", "Task", "default_workers", "error_row",
           "planner_from_settings", "row_stats", "run_many", "run_one", "worker_limit"]

#: The status of a row whose run could not run (its message says why).
ERROR = "error"
#: ``progress(done, total)``: how many of the runs are done.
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
    from uavplan.world.core import Problem

    scenario = None
    try:
        scenario = load_scenario(spec.scenario_file)
        planner = get_planner(spec.planner, **dict(spec.params))
        result = planner.plan(Problem.from_scenario(scenario), seed=spec.seed,
                              time_limit=time_limit)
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

