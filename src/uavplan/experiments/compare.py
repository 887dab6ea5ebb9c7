"""compare: every scenario × planner × seed, with each row's gap to the exact optimum.

Running and analysing are apart (OMPL's Benchmark → log → statistics): the runs
(:mod:`uavplan.experiments.runs`) produce rows, the statistics
(:mod:`uavplan.experiments.statistics`) and tables (:mod:`uavplan.experiments.tables`) are
computed from rows alone. This module adds the optimum: one run per scenario and lattice, and
``gap_to_optimal`` on every row.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from functools import partial
from typing import Any

from uavplan.experiments.runs import Progress, RunSpec, row_stats, run_many, run_one

__all__ = ["assign_gaps", "compare", "gap"]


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


def assign_gaps(rows: list[dict[str, Any]], optima: list[dict[str, Any]]) -> None:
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
            progress: Progress | None = None,
            on_row: Callable[[dict[str, Any]], None] | None = None,
            time_limit: float | None = None) -> list[dict[str, Any]]:
    """Every scenario × planner × seed; ``optimal`` (if listed, alone or not) runs once per
    scenario and lattice frame with its own parameters, and every row gets ``gap_to_optimal``
    against the optimum of its scenario file and lattice. ``time_limit`` (seconds) holds for
    every run, the optimum's included, as ``plan --time-limit`` does for one.

    ``finished``, when given, holds every finished row as it comes: an interrupt
    (KeyboardInterrupt) leaves it with the rows done so far, their gaps assigned from the
    optima already done. ``progress(done, total)`` follows the runs, and ``on_row(row)`` gets
    each row as it finishes (before the gaps, which need the optima).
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
            if on_row is not None:
                on_row(row)
            if progress is not None:
                progress(len(rows), max(total, len(rows)))
        return take

    task = partial(run_one, time_limit=time_limit)
    try:
        colony = run_many(specs, workers, collect(colony), task)
        if optimal:
            optimum_specs = _optimum_specs(colony, files, optimal[0])
            total = len(specs) + len(optimum_specs)
            optima = run_many(optimum_specs, workers, collect(optima), task)
    finally:
        assign_gaps(colony, optima)
    rows[:] = colony + optima
    return rows

