"""Batch experiments on dask.distributed: one task per (scenario, planner, seed), every finished
row appended to a JSONL file at once, a rerun skipping the rows already there.

A CONFIG (YAML or JSON) names ``scenarios`` (paths or globs, relative to the config file, or
names of bundled scenarios), an optional ``generate`` block, ``planners`` [{name, params}],
``seeds`` (a count or a list) and an optional per-task ``time_limit``.

A task that fails (its planner refuses, a guard trips, its worker dies) writes an error row
and the batch goes on; an exclusive lock on the rows file keeps a second run on the same file
from writing the same tasks again.
"""

from __future__ import annotations

import fcntl
import glob
import json
import logging
import os
import warnings
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager, suppress
from pathlib import Path
from typing import IO, Annotated, Any

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from uavplan.errors import OutputError, ParameterError, import_extra
from uavplan.experiments import interrupts
from uavplan.experiments.compare import assign_gaps
from uavplan.experiments.generate import (
    MAX_COUNT,
    MAX_GENERATED_MOBILE,
    MAX_GENERATED_STATIC,
    MAX_SIZE,
    MIN_SIZE,
)
from uavplan.experiments.runs import (
    ERROR,
    RunSpec,
    default_workers,
    error_row,
    planner_from_settings,
    run_one,
)
from uavplan.experiments.statistics import METRICS
from uavplan.model.files import (
    MAX_TEXT_BYTES,
    float_sized_int,
    make_folder,
    read_bytes,
    read_text,
    regular_file,
    writing,
)
from uavplan.model.messages import first_error
from uavplan.model.parsing import MAX_SCENARIO_BYTES, parse_document
from uavplan.model.scenario import GridSpec, ScenarioError
from uavplan.planners.base import lattice_frame, prepare_planners
from uavplan.result import Status

__all__ = ["MAX_SEEDS", "BadRowsWarning", "BenchConfig", "load_config", "pending_tasks",
           "read_rows", "run_bench", "task_key"]

#: Seeds a batch may ask for per scenario and planner.
MAX_SEEDS = 100_000
#: Seconds to wait for a scheduler address to answer.
CONNECT_TIMEOUT_S = 3


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class GenerateSpec(_Strict):
    """Random scenarios to add to the batch (``uavplan generate`` with these options)."""

    count: Annotated[int, Field(ge=1, le=MAX_COUNT)]
    seed: Annotated[int, Field(ge=0)] = 0
    size: Annotated[float, Field(ge=MIN_SIZE, le=MAX_SIZE)] = 20.0
    n_static: Annotated[int, Field(ge=0, le=MAX_GENERATED_STATIC)] = 6
    n_mobile: Annotated[int, Field(ge=0, le=MAX_GENERATED_MOBILE)] = 2


class PlannerSpec(_Strict):
    """One planner of the batch and its parameters."""

    name: str
    params: dict[str, Any] = {}


class BenchConfig(_Strict):
    """A batch: scenarios × planners × seeds."""

    scenarios: list[str] = []
    generate: GenerateSpec | None = None
    planners: list[PlannerSpec] = Field(min_length=1)
    seeds: (Annotated[int, Field(ge=1, le=MAX_SEEDS)]
            | Annotated[list[Annotated[int, Field(ge=0)]], Field(min_length=1,
                                                               max_length=MAX_SEEDS)]) = 10
    time_limit: Annotated[float, Field(gt=0)] | None = None

    @field_validator("seeds")
    @classmethod
    def _distinct(cls, seeds: int | list[int]) -> int | list[int]:
        if isinstance(seeds, list) and len(set(seeds)) < len(seeds):
            repeated = next(seed for seed in seeds if seeds.count(seed) > 1)
            raise ValueError(f"seed {repeated} is listed more than once: each seed is one task")
        return seeds

    def seed_list(self) -> list[int]:
        """The seeds: 0 … N−1 for a count, or the list as given."""
        return list(range(self.seeds)) if isinstance(self.seeds, int) else list(self.seeds)


def load_config(path: Path) -> tuple[BenchConfig, list[str]]:
    """Read a config and resolve its scenario files (globs, then generated scenarios written
    beside the config in ``generated/``)."""
    from uavplan.experiments.generate import generate_scenarios, write_scenarios

    data = parse_document(path, read_text(path, "bench config"))
    try:
        config = BenchConfig.model_validate(data)
    except ValidationError as exc:
        raise first_error(exc, str(path)) from None
    for planner in config.planners:
        planner_from_settings(planner.name, planner.params)
    files: list[str] = []
    for pattern in config.scenarios:
        files.extend(_scenario_files(path, pattern))
    if config.generate is not None:
        g = config.generate
        folder = path.parent / "generated" / f"seed-{g.seed}"
        files.extend(str(f) for f in write_scenarios(
            generate_scenarios(g.count, g.seed, g.size, g.n_static, g.n_mobile), folder))
    if not files:
        raise ScenarioError(str(path), "scenarios", "no scenario: give scenarios or generate")
    return config, files


def _scenario_files(config_file: Path, pattern: str) -> list[str]:
    """The files a ``scenarios`` entry names: a path or glob relative to the config file, or
    the name of a bundled scenario."""
    from uavplan import bundled_scenario, bundled_scenarios

    full = pattern if os.path.isabs(pattern) else str(config_file.parent / pattern)
    matches = sorted(glob.glob(full))
    if not matches and pattern in bundled_scenarios():
        matches = [str(bundled_scenario(pattern))]
    if not matches:
        raise ScenarioError(str(config_file), "scenarios", "matches no file", pattern)
    return matches


def task_key(scenario_file: str, planner: str, params: dict[str, Any], seed: int | None) -> str:
    """The identity of one task, as stored in its row (for resuming)."""
    return json.dumps([os.path.abspath(scenario_file), planner, params, seed], sort_keys=True)


#: The planner that needs no seed: the exact optimum runs once per scenario, not per seed.
DETERMINISTIC = frozenset({"optimal"})
#: The statuses a row may have.
STATUSES = frozenset({*Status, ERROR})


class BadRowsWarning(UserWarning):
    """A rows file holds lines that are not complete rows (skipped, and rerun on resume)."""


def _tasks(config: BenchConfig, files: list[str]) -> list[tuple[str, RunSpec]]:
    """One task per (scenario file, planner setting, seed); ``optimal`` without a seed, and
    once more on each other lattice frame the batch's planners plan the file on, so that
    every row has an optimum on its own lattice to take its gap to (as compare runs one per
    frame used); a task listed twice (an optimum the config also names on that frame) once."""
    tasks = {task_key(file, p.name, params, seed):
             RunSpec(file, p.name, tuple(sorted(params.items())), seed)
             for file in files for p in config.planners
             for params in _settings_of(p, file, config)
             for seed in ([None] if p.name in DETERMINISTIC else config.seed_list())}
    return list(tasks.items())


def _settings_of(planner: PlannerSpec, file: str, config: BenchConfig
                 ) -> list[dict[str, Any]]:
    """The parameter settings ``planner`` runs with on ``file``: its own, and for ``optimal``
    with no frame of its own, one more per other frame the other planners plan on."""
    if planner.name not in DETERMINISTIC or "frame" in planner.params:
        return [planner.params]
    scenario_frame = _grid_frame(file)
    if scenario_frame is None:  # a file that does not read: its tasks give its error rows
        return [planner.params]
    own = _frame_of(planner, scenario_frame)
    others = {_frame_of(p, scenario_frame) for p in config.planners
              if p.name not in DETERMINISTIC}
    return [planner.params, *({**planner.params, "frame": frame}
                              for frame in sorted(others - {own, None}))]


def _grid_frame(file: str) -> str | None:
    """The ``grid.frame`` a scenario file states (its default when it states none), read from
    the document alone, not the scenario it loads into (that is each task's); None when the
    file does not read as a document with a grid."""
    try:
        document = parse_document(Path(file), read_text(Path(file), "scenario file",
                                                        MAX_SCENARIO_BYTES))
    except ScenarioError:
        return None
    grid = document.get("grid", {}) if isinstance(document, dict) else None
    frame = grid.get("frame", GridSpec.model_fields["frame"].default) if isinstance(
        grid, dict) else None
    return frame if frame in ("aligned", "map") else None


def _frame_of(planner: PlannerSpec, scenario_frame: str) -> str | None:
    """The lattice frame ``planner`` plans on (None: it plans no lattice)."""
    made = planner_from_settings(planner.name, planner.params)
    choice = getattr(made.params, "frame", None)
    if choice is None:
        return None
    return lattice_frame(choice, getattr(made, "default_frame", None)) or scenario_frame


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _is_row(row: Any) -> bool:
    """True for a row bench and summarize can use: an object naming its scenario (and file),
    planner and a known status, with the metrics of a successful run."""
    if not isinstance(row, dict) or not all(
            isinstance(row.get(key), str) for key in ("scenario", "scenario_file", "planner",
                                                      "status")):
        return False
    if row["status"] not in STATUSES or not isinstance(row.get("task", ""), str):
        return False
    if not isinstance(row.get("params") or {}, dict) or not isinstance(row.get("stats") or {},
                                                                      dict):
        return False
    metrics = row.get("metrics")
    return row["status"] != Status.SUCCESS or (
        isinstance(metrics, dict) and all(_is_number(metrics.get(m)) for m in METRICS))


def _parse_rows(raw: bytes, source: str) -> list[dict[str, Any]]:
    """The complete rows of a rows file's bytes; every other line (cut short by a crash,
    torn bytes, a value that is no row) is skipped and reported in one BadRowsWarning."""
    rows, bad = [], []
    for number, line in enumerate(raw.split(b"\n"), 1):
        if not line.strip():
            continue
        try:
            row = json.loads(line.decode("utf-8"), parse_int=float_sized_int)
        except (UnicodeDecodeError, ValueError, RecursionError):
            row = None
        if _is_row(row):
            rows.append(row)
        else:
            bad.append(number)
    if bad:
        shown = ", ".join(map(str, bad[:5])) + (", ..." if len(bad) > 5 else "")
        warnings.warn(f"{source}: skipped {len(bad)} line{'s' * (len(bad) > 1)} that "
                      f"{'are' if len(bad) > 1 else 'is'} not a complete row (line "
                      f"{shown})", BadRowsWarning, stacklevel=3)
    return rows


def pending_tasks(config: BenchConfig, files: list[str], rows_file: Path
                  ) -> tuple[list[tuple[str, RunSpec]], int]:
    """The tasks whose rows are not in ``rows_file`` yet, and how many are (a line that is
    not a complete row is reported and its task run again)."""
    done = {row["task"] for row in _parse_rows(read_bytes(rows_file, "rows file"),
                                               str(rows_file)) if "task" in row} if (
        rows_file.exists() and rows_file.stat().st_size) else set()
    tasks = _tasks(config, files)
    pending = [t for t in tasks if t[0] not in done]
    return pending, len(tasks) - len(pending)


def _run_task(key: str, spec: RunSpec, time_limit: float | None) -> dict[str, Any]:
    """One task on a worker (a worker that joined after the start warms its kernels here)."""
    prepare_planners()
    row = run_one(spec, time_limit)
    row["task"] = key
    return row


@contextmanager
def _locked_rows(rows_file: Path) -> Iterator[IO[bytes]]:
    """The rows file opened for appending, held under an exclusive lock (one bench at a time
    per file), repaired if a crash cut its last line short: a complete last row is ended, a
    torn one removed (its task runs again). A file this run created and left empty (the
    scheduler did not answer) is removed."""
    created = not rows_file.exists()
    if not created:
        regular_file(rows_file, "rows file")
    make_folder(rows_file.parent)
    with writing(rows_file, "rows"):
        handle = rows_file.open("a+b")
    try:
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise OutputError(str(rows_file), "", "another bench is writing to this file; "
                              "wait for it or give another -o") from None
        with writing(rows_file, "rows"):
            _repair_last_line(handle, str(rows_file))
        yield handle
    finally:
        if created and handle.tell() == 0:
            with suppress(OSError):
                rows_file.unlink()
        handle.close()


def _repair_last_line(handle: IO[bytes], source: str) -> None:
    """End a last line that has no newline, or cut it off when it is not a complete row."""
    if handle.seek(0, os.SEEK_END) > MAX_TEXT_BYTES:
        return  # too large to resume from: pending_tasks refuses it in one line
    handle.seek(0)
    data = handle.read()
    if not data or data.endswith(b"\n"):
        return
    cut = data.rfind(b"\n") + 1
    try:
        complete = _is_row(json.loads(data[cut:].decode("utf-8"), parse_int=float_sized_int))
    except (UnicodeDecodeError, ValueError, RecursionError):
        complete = False
    if complete:
        handle.write(b"\n")
    else:
        handle.truncate(cut)
        warnings.warn(f"{source}: removed a last line cut short by an interrupted run (its "
                      "task runs again)", BadRowsWarning, stacklevel=4)
    handle.seek(0, os.SEEK_END)


@contextmanager
def _client(scheduler: str) -> Iterator[Any]:
    """A dask client: of a LocalCluster (one single-threaded worker process per core, started
    ignoring SIGINT so that only this process handles Ctrl-C) or of a scheduler address.

    On an interrupt the local workers are stopped at once rather than drained. Without the
    ``bench`` extra: one :class:`~uavplan.errors.MissingExtraError` naming it."""
    distributed = import_extra("dask.distributed", "bench", "bench")
    cluster = None
    if scheduler == "local":
        interrupts.quiet_resource_tracker()
        with interrupts.children_ignore_interrupts():
            cluster = distributed.LocalCluster(n_workers=default_workers(),
                                               threads_per_worker=1,
                                               processes=True, dashboard_address=":0",
                                               silence_logs=logging.ERROR)
        client = distributed.Client(cluster)
    else:
        client = _connect(distributed.Client, scheduler)
    try:
        yield client
    except BaseException:
        # a cluster drains its busy workers slowly: stop them, leave the rest to the exit
        _quiet_teardown()
        if cluster is not None:
            for nanny in list(cluster.workers.values()):
                nanny.close_gracefully()  # a worker process that ends is not restarted
            interrupts.stop_children()
        with suppress(OSError):
            client.close(timeout=1)
        raise
    _quiet_teardown()
    with suppress(OSError):  # a close that times out has nothing left to save
        client.close(timeout=2)
        if cluster is not None:
            cluster.close(timeout=2)


def _quiet_teardown() -> None:
    """Silence what dask logs while its comms close (a CommClosedError traceback, from its
    own threads, once every row is written): nothing there is news to the user."""
    for name in ("distributed", "tornado", "asyncio"):
        logging.getLogger(name).setLevel(logging.CRITICAL)


def _connect(client_type: type, address: str) -> Any:
    """A client of the scheduler at ``address``, or one ParameterError when none answers."""
    try:
        return client_type(address, timeout=CONNECT_TIMEOUT_S)
    except (OSError, TimeoutError, ValueError) as exc:
        reason = " ".join(str(exc).split()) or type(exc).__name__
        raise ParameterError("--scheduler", "", f"no dask scheduler answers there: "
                             f"{reason[:120]}", address) from None


def run_bench(config: BenchConfig, files: list[str], rows_file: Path, scheduler: str = "local",
              progress: Callable[[int, int], None] | None = None) -> tuple[int, int]:
    """Run the pending tasks on dask.distributed, appending each finished row to ``rows_file``
    at once (a failed task as an error row). ``scheduler`` is ``local`` (a LocalCluster of one
    single-threaded worker process per core) or a scheduler address. Returns (rows written
    now, rows already there)."""
    from dask.distributed import as_completed

    with _locked_rows(rows_file) as handle:
        pending, done = pending_tasks(config, files, rows_file)
        if not pending:
            return 0, done
        written = 0
        with _client(scheduler) as client:
            client.run(prepare_planners)
            futures = {client.submit(_run_task, key, spec, config.time_limit,
                                     key=f"task-{i}-{os.getpid()}", pure=False): (key, spec)
                       for i, (key, spec) in enumerate(pending)}
            for future in as_completed(futures):
                with writing(rows_file, "rows"):
                    handle.write((json.dumps(_row_of(future, *futures[future])) + "\n"
                                  ).encode())
                    handle.flush()
                written += 1
                if progress is not None:
                    progress(written, len(pending))
    return written, done


def _row_of(future: Any, key: str, spec: RunSpec) -> dict[str, Any]:
    """A finished task's row; a task whose worker died (or that raised) is an error row."""
    try:
        return future.result()
    except Exception as exc:  # the task's own failures are rows already: this is the worker's
        return error_row(spec, f"{type(exc).__name__}: {exc}") | {"task": key}


def read_rows(rows_file: Path) -> Iterable[dict[str, Any]]:
    """The complete rows of a JSONL file, one per task (the last written, should a task appear
    twice), each with its ``gap_to_optimal`` when ``optimal`` ran on its scenario and lattice
    (as compare gives it). A line that is not a complete row is skipped and reported in one
    BadRowsWarning."""
    rows: dict[Any, dict[str, Any]] = {}
    for number, row in enumerate(_parse_rows(read_bytes(rows_file, "rows file"),
                                             str(rows_file))):
        rows[row.get("task", number)] = row
    unique = list(rows.values())
    optima = [row for row in unique if row["planner"] == "optimal"]
    if optima:
        assign_gaps([row for row in unique if row["planner"] != "optimal"], optima)
    return unique
