"""Batch experiments on dask.distributed: one task per (scenario, planner, seed), every finished
row appended to a JSONL file at once, a rerun skipping the rows already there.

A CONFIG (YAML or JSON) names ``scenarios`` (paths or globs, relative to the config file),
an optional ``generate`` block, ``planners`` [{name, params}], ``seeds`` (a count or a list) and
an optional per-task ``time_limit``.
"""

from __future__ import annotations

import glob
import json
import os
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Annotated, Any

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from uavplan.experiments import RunSpec, default_workers, run_one
from uavplan.planners.aco import warm_up
from uavplan.scenario import ScenarioError, first_error, parse_document, read_text

__all__ = ["BenchConfig", "load_config", "pending_tasks", "run_bench", "task_key"]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class GenerateSpec(_Strict):
    """Random scenarios to add to the batch (``uavplan generate`` with these options)."""

    count: Annotated[int, Field(ge=1)]
    seed: int = 0
    size: Annotated[float, Field(gt=0)] = 20.0
    n_static: Annotated[int, Field(ge=0)] = 6
    n_mobile: Annotated[int, Field(ge=0)] = 2


class PlannerSpec(_Strict):
    """One planner of the batch and its parameters."""

    name: str
    params: dict[str, Any] = {}


class BenchConfig(_Strict):
    """A batch: scenarios × planners × seeds."""

    scenarios: list[str] = []
    generate: GenerateSpec | None = None
    planners: list[PlannerSpec] = Field(min_length=1)
    seeds: int | list[int] = 10
    time_limit: Annotated[float, Field(gt=0)] | None = None

    def seed_list(self) -> list[int]:
        """The seeds: 0 … N−1 for a count, or the list as given."""
        return list(range(self.seeds)) if isinstance(self.seeds, int) else list(self.seeds)


def load_config(path: Path) -> tuple[BenchConfig, list[str]]:
    """Read a config and resolve its scenario files (globs, then generated scenarios written
    beside the config in ``generated/``)."""
    from uavplan.generate import generate_scenarios, write_scenarios
    from uavplan.planners import get_planner

    data = parse_document(path, read_text(path, "bench config"))
    try:
        config = BenchConfig.model_validate(data)
    except ValidationError as exc:
        raise first_error(exc, str(path)) from None
    for planner in config.planners:
        get_planner(planner.name, **planner.params)
    files: list[str] = []
    for pattern in config.scenarios:
        full = pattern if os.path.isabs(pattern) else str(path.parent / pattern)
        matches = sorted(glob.glob(full))
        if not matches:
            raise ScenarioError(str(path), "scenarios", "matches no file", pattern)
        files.extend(matches)
    if config.generate is not None:
        g = config.generate
        folder = path.parent / "generated" / f"seed-{g.seed}"
        files.extend(str(f) for f in write_scenarios(
            generate_scenarios(g.count, g.seed, g.size, g.n_static, g.n_mobile), folder))
    if not files:
        raise ScenarioError(str(path), "scenarios", "no scenario: give scenarios or generate")
    return config, files


def task_key(scenario_file: str, planner: str, params: dict[str, Any], seed: int | None) -> str:
    """The identity of one task, as stored in its row (for resuming)."""
    return json.dumps([os.path.abspath(scenario_file), planner, params, seed], sort_keys=True)


def _tasks(config: BenchConfig, files: list[str]) -> list[tuple[str, RunSpec]]:
    return [(task_key(file, p.name, p.params, seed),
             RunSpec(file, p.name, tuple(sorted(p.params.items())), seed))
            for file in files for p in config.planners for seed in config.seed_list()]


def pending_tasks(config: BenchConfig, files: list[str], rows_file: Path
                  ) -> tuple[list[tuple[str, RunSpec]], int]:
    """The tasks whose rows are not in ``rows_file`` yet, and how many are."""
    done = set()
    if rows_file.exists():
        for line in rows_file.read_text().splitlines():
            try:
                done.add(json.loads(line)["task"])
            except (json.JSONDecodeError, KeyError, TypeError):
                continue  # a line cut short by a crash is simply run again
    tasks = _tasks(config, files)
    return [t for t in tasks if t[0] not in done], len(tasks) - sum(
        1 for t in tasks if t[0] not in done)


def _run_task(key: str, spec: RunSpec, time_limit: float | None) -> dict[str, Any]:
    """One task on a worker (a worker that joined after the start warms its kernels here)."""
    warm_up()
    row = run_one(spec, time_limit)
    row["task"] = key
    return row


def run_bench(config: BenchConfig, files: list[str], rows_file: Path, scheduler: str = "local",
              progress: Callable[[int, int], None] | None = None) -> tuple[int, int]:
    """Run the pending tasks on dask.distributed, appending each finished row to ``rows_file``
    at once. ``scheduler`` is ``local`` (a LocalCluster of one single-threaded worker process
    per core) or a scheduler address. Returns (rows written now, rows already there)."""
    from dask.distributed import Client, LocalCluster, as_completed

    pending, done = pending_tasks(config, files, rows_file)
    if not pending:
        return 0, done
    if scheduler == "local":
        cluster = LocalCluster(n_workers=default_workers(), threads_per_worker=1,
                               processes=True, dashboard_address=None)
        client = Client(cluster)
    else:
        cluster = None
        client = Client(scheduler)
    written = 0
    try:
        client.run(warm_up)
        futures = [client.submit(_run_task, key, spec, config.time_limit, key=f"task-{i}",
                                 pure=False) for i, (key, spec) in enumerate(pending)]
        rows_file.parent.mkdir(parents=True, exist_ok=True)
        cut_short = rows_file.exists() and not rows_file.read_bytes().endswith(b"\n") and (
            rows_file.stat().st_size > 0)
        with rows_file.open("a") as handle:
            if cut_short:  # the last row of a crashed run: end it so new rows start afresh
                handle.write("\n")
            for future in as_completed(futures):
                handle.write(json.dumps(future.result()) + "\n")
                handle.flush()
                written += 1
                if progress is not None:
                    progress(written, len(pending))
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    return written, done


def read_rows(rows_file: Path) -> Iterable[dict[str, Any]]:
    """The complete rows of a JSONL file."""
    for line in read_text(rows_file, "rows file").splitlines():
        try:
            yield json.loads(line)
        except json.JSONDecodeError:
            continue
