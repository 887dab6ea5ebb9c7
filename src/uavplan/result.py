"""Paths, statuses and the one Result type every planner returns (and its ``--json`` form)."""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from enum import StrEnum
from pathlib import Path as FilePath
from typing import Any

import numpy as np

from uavplan.errors import ScenarioError, glimpse
from uavplan.evaluation.evaluate import Metrics, PathError
from uavplan.model.files import csv_number, csv_rows, parse_json, read_text
from uavplan.model.scenario import AXES

__all__ = ["MAX_PATH_BYTES", "Path", "Result", "RunStats", "Status", "WarmState",
           "path_from_document", "read_path", "write_path"]

#: How every waypoint-shape message names the 3-D form.
_OR_3D = "(or [x, y, z] in a 3-D scenario)"
#: The columns after a path CSV's own that ``export`` writes with a geo_origin.
GEODETIC_COLUMNS = ("lat", "lon", "alt")
#: Largest path file read (about a million waypoints as text).
MAX_PATH_BYTES = 32 * 2**20


class Status(StrEnum):
    """Why a planner stopped. Only ``SUCCESS`` promises a feasible path.

    ``NOT_FOUND``: a stochastic search used its budget without finding a path although the
    goal is reachable on its lattice (``UNREACHABLE`` says that no path exists there).
    ``MEMORY_LIMIT``: an exact search reached its cap on stored states before it proved the
    optimum.
    """

    SUCCESS = "success"
    UNREACHABLE = "unreachable"
    TIMEOUT = "timeout"
    INVALID_START = "invalid_start"
    INVALID_GOAL = "invalid_goal"
    CANCELLED = "cancelled"
    INFEASIBLE = "infeasible"
    NOT_FOUND = "not_found"
    MEMORY_LIMIT = "memory_limit"


@dataclass(frozen=True, eq=False)
class Path:
    """A timed polyline in the original map frame: (n, 2) waypoints — (n, 3), [x, y, z], in a
    3-D scenario — and one time for each.

    Built only from a time per waypoint, each finite and none before the one ahead of it
    (PathError otherwise): a flight cannot go back in time, and everything that reads a
    Path (evaluator, missions, animations) relies on it.
    """

    waypoints: np.ndarray
    times: np.ndarray

    def __post_init__(self) -> None:
        shape, count = np.shape(self.waypoints), np.shape(self.times)
        if len(shape) != 2 or shape[1] not in (2, 3):
            raise PathError("path", "waypoints", f"must be a list of [x, y] points {_OR_3D}",
                            list(shape))
        if count != (shape[0],):
            raise PathError("path", "times", f"need one time per waypoint ({shape[0]})",
                            list(count))
        _check_times(self.times)

    def __eq__(self, other: object) -> bool:
        """The same waypoints and times, value for value (a Path holds arrays, which ``==``
        compares element by element); unhashable, as its arrays are."""
        if not isinstance(other, Path):
            return NotImplemented
        return (np.array_equal(self.waypoints, other.waypoints)
                and np.array_equal(self.times, other.times))

    __hash__ = None  # type: ignore[assignment]

    def to_dict(self) -> dict[str, list[Any]]:
        """``{"waypoints": [[x, y], ...], "times": [...]}`` (``[x, y, z]`` in 3-D)."""
        return {"waypoints": self.waypoints.tolist(), "times": self.times.tolist()}

    @property
    def is_3d(self) -> bool:
        """True for waypoints [x, y, z]."""
        return self.waypoints.shape[1] == 3

    @property
    def dims(self) -> int:
        """Coordinates per waypoint (2 or 3): what a writer names its columns by, so that one
        writer serves both."""
        return int(self.waypoints.shape[1])

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Path:
        """The path of a :meth:`to_dict` mapping."""
        waypoints = np.asarray(data["waypoints"], dtype=float)
        width = waypoints.shape[-1] if waypoints.ndim == 2 and len(waypoints) else 2
        return cls(waypoints.reshape(-1, width), np.asarray(data["times"], dtype=float))


@dataclass(frozen=True)
class RunStats:
    """How a run went, in the fields experiments, bench and reports read (each None when the
    planner does not measure it), plus the planner's own measures in ``extras``.

    In JSON (a ``--json`` result's ``stats``) it is one flat object: the fields that are set,
    then the extras, so ``{"iterations": 400, "ants": 50, "ant_steps": ..., "plan_time_s": 0.41}``
    reads back as ``iterations`` and ``plan_time_s`` with ``ants`` and ``ant_steps`` in
    ``extras``.
    """

    #: Wall-clock seconds of the whole plan call (kernel compilation excluded).
    plan_time_s: float | None = None
    #: Seconds before the search: lattice, distance field, heuristics.
    setup_time_s: float | None = None
    #: Seconds of the search loop itself.
    search_time_s: float | None = None
    #: Seconds spent before the clock started compiling or loading the compiled kernels this
    #: run calls (0 when this process had them ready): never part of a time limit.
    compile_time_s: float | None = None
    #: Why the search stopped: iterations, time_limit, stagnation, cancelled, or how an exact
    #: search ended (complete, memory_limit).
    termination: str | None = None
    #: Iterations run (colony iterations, generations; None for the exact searches).
    iterations: int | None = None
    #: The lattice frame searched on (``aligned`` or ``map``).
    frame: str | None = None
    #: Lattice columns and rows.
    lattice: tuple[int, ...] | None = None
    #: Lattice spacing h' in metres.
    spacing: float | None = None
    #: Planner-specific measures (ants, ant_steps, expanded, bound, ...), JSON values.
    extras: Mapping[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """The flat JSON object: the fields that are set, then the extras."""
        named = {f.name: getattr(self, f.name) for f in fields(self) if f.name != "extras"}
        if named["lattice"] is not None:
            named["lattice"] = list(named["lattice"])
        return {k: v for k, v in named.items() if v is not None} | dict(self.extras)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> RunStats:
        """The stats of a flat JSON object; keys that are not fields go to ``extras``."""
        names = {f.name for f in fields(cls)} - {"extras"}
        named = {k: v for k, v in data.items() if k in names}
        if named.get("lattice") is not None:
            named["lattice"] = tuple(named["lattice"])
        return cls(**named, extras={k: v for k, v in data.items() if k not in names})


@dataclass(frozen=True)
class WarmState:
    """What a planner leaves in its Result (``Result.warm_state``) for a later run to start
    from: opaque to everything but the planner kind that made it, and taken (``warm_start=``)
    only by planners whose specs declare ``supports_warm_start``. Never written to JSON.
    A state that holds positions keeps them in map coordinates (:meth:`moved`)."""

    def moved(self, dx: float, dy: float) -> WarmState:
        """This state with its horizontal positions moved by (dx, dy): itself when it holds
        none."""
        return self


@dataclass(frozen=True)
class Result:
    """What a planner returns: status, path, metrics from the evaluator, history, stats."""

    planner: str
    status: Status
    scenario: str
    seed: int | None
    params: dict[str, Any]
    path: Path | None
    metrics: Metrics | None
    message: str = ""
    history: dict[str, list[float]] = field(default_factory=dict)
    snapshots: dict[int, list[list[float]]] = field(default_factory=dict)
    stats: RunStats = field(default_factory=RunStats)
    #: The planner's state to warm-start a later run from (see :class:`WarmState`).
    warm_state: WarmState | None = field(default=None, repr=False, compare=False)

    def __post_init__(self) -> None:
        if self.status is Status.SUCCESS and (self.metrics is None or not self.metrics.feasible):
            raise ValueError("a result with status success must carry a feasible path")

    @property
    def ok(self) -> bool:
        """True when the planner succeeded."""
        return self.status is Status.SUCCESS

    def to_dict(self) -> dict[str, Any]:
        """The ``--json`` object."""
        return {
            "planner": self.planner,
            "status": self.status.value,
            "message": self.message,
            "seed": self.seed,
            "scenario": self.scenario,
            "params": self.params,
            "path": None if self.path is None else self.path.to_dict(),
            "metrics": None if self.metrics is None else self.metrics.to_dict(),
            "history": _json_safe(self.history),
            "snapshots": {str(k): v for k, v in self.snapshots.items()},
            "stats": _json_safe(self.stats.to_dict()),
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Result:
        """The Result of a :meth:`to_dict` object (a ``--json`` result or a row); its
        ``warm_state``, never written, is None."""
        path, metrics = data.get("path"), data.get("metrics")
        return cls(planner=data["planner"], status=_status(data["status"]),
                   scenario=data["scenario"], seed=data.get("seed"),
                   params=dict(data.get("params", {})),
                   path=None if path is None else Path.from_dict(path),
                   metrics=None if metrics is None else Metrics(**metrics),
                   message=data.get("message", ""), history=dict(data.get("history", {})),
                   snapshots={int(k): v for k, v in data.get("snapshots", {}).items()},
                   stats=RunStats.from_dict(data.get("stats", {})))


def _status(value: Any) -> Status:
    """The :class:`Status` named ``value``, or a one-line error: a row of ``compare`` or
    ``bench`` whose run raised has status ``error`` and records no result."""
    try:
        return Status(value)
    except ValueError:
        kinds = ", ".join(s.value for s in Status)
        raise ScenarioError("result", "status", f"must be one of {kinds} (a row with status "
                            "error records a run that raised, not a result)", value) from None


def _check_times(times: Any) -> None:
    """Refuse times that are not numbers, not finite, or that decrease (PathError naming the
    first bad one)."""
    try:
        values = np.asarray(times, dtype=float)
    except (TypeError, ValueError):
        raise PathError("path", "times", "must be numbers of seconds") from None
    bad = np.flatnonzero(~np.isfinite(values))
    if len(bad):
        raise PathError("path", f"times[{bad[0]}]", "must be a finite number of seconds",
                        float(values[bad[0]]))
    back = np.flatnonzero(np.diff(values) < 0)
    if len(back):
        i = int(back[0]) + 1
        raise PathError("path", f"times[{i}]", f"is before times[{i - 1}] = {values[i - 1]:g} "
                        "(times must not decrease)", float(values[i]))


def _json_safe(value: Any) -> Any:
    """``value`` with every non-finite float replaced by None (JSON has no inf or NaN)."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: _json_safe(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_json_safe(v) for v in value]
    return value


def _path_from_json(text: str, source: str) -> tuple[np.ndarray, np.ndarray | None]:
    try:
        data = parse_json(text, source, allow_nan=True, any_integer=True,
                          too_deep="nesting too deep for a path file")
    except ScenarioError as exc:
        raise PathError(exc.source, exc.field, exc.problem, exc.value) from None
    return path_from_document(data, source)


def path_from_document(data: Any, source: str) -> tuple[np.ndarray, np.ndarray | None]:
    """Waypoints and times of a parsed path file or result object (its ``path``)."""
    if isinstance(data, dict) and isinstance(data.get("path"), dict):
        data = data["path"]
    if not isinstance(data, dict) or "waypoints" not in data:
        raise PathError(source, "waypoints", "a path file needs a 'waypoints' list")
    unknown = set(data) - {"waypoints", "times"}
    if unknown:
        raise PathError(source, sorted(unknown)[0], "unknown field")
    points = data["waypoints"]
    if not isinstance(points, list) or not all(isinstance(point, list) for point in points):
        raise PathError(source, "waypoints", f"must be a list of [x, y] numbers {_OR_3D}")
    for i, point in enumerate(points):
        _check_numbers(point, f"waypoints[{i}]", source)
    if not points or {len(point) for point in points} not in ({2}, {3}):
        raise PathError(source, "waypoints", f"must be a list of [x, y] points {_OR_3D}, "
                        "all of one length", sorted({len(point) for point in points}))
    times = data.get("times")
    if times is not None:
        if not isinstance(times, list):
            raise PathError(source, "times", "must be a list of numbers", times)
        _check_numbers(times, "times", source)
    return (np.asarray(points, dtype=float),
            None if times is None else np.asarray(times, dtype=float))


#: The largest integer a path file may hold (a float that large is already refused as
#: non-finite or out of the map by the evaluator; an integer beyond a float's range would
#: overflow converting).
MAX_PATH_NUMBER = 1e300


def _check_numbers(values: list[Any], field: str, source: str) -> None:
    """Refuse an item of ``values`` that is not a JSON number (a string, a boolean, null, a
    list), naming it ``field[i]``: a path file is read as strictly as a scenario."""
    for i, value in enumerate(values):
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise PathError(source, f"{field}[{i}]", "must be a number", value)
        if isinstance(value, int) and not -MAX_PATH_NUMBER <= value <= MAX_PATH_NUMBER:
            raise PathError(source, f"{field}[{i}]", f"must be at most {MAX_PATH_NUMBER:g} in "
                            "size", value)


def _csv_numbers(row: list[str], source: str) -> list[float]:
    """The numbers of one CSV row, a cell that is not one refused naming ``source`` (its
    line)."""
    numbers = []
    for cell in row:
        try:
            numbers.append(csv_number(cell))
        except ValueError:
            raise PathError(source, "row", "not a number", glimpse(cell.strip())) from None
    return numbers


def _path_from_csv(text: str, source: str) -> tuple[np.ndarray, np.ndarray | None]:
    """Rows of a CSV ``x,y[,z][,t]`` (spaces around the names and the numbers are allowed),
    and of ``export``'s CSV, whose columns ``lat,lon,alt`` after them restate the map points on
    Earth and are not read."""
    rows = csv_rows(text, source)
    header = [name.strip() for name in rows[0]] if rows else []
    local = header[:-3] if header[-3:] == list(GEODETIC_COLUMNS) else header
    if local not in (["x", "y"], ["x", "y", "t"], ["x", "y", "z"], ["x", "y", "z", "t"]):
        raise PathError(source, "header", "a path CSV has the header x,y or x,y,t (x,y,z or "
                        "x,y,z,t in 3-D), then lat,lon,alt or not",
                        glimpse(rows[0] if rows else ""))
    body = [row for row in rows[1:] if any(cell.strip() for cell in row)]
    for number, row in enumerate(body, 2):
        if len(row) != len(header):
            raise PathError(f"{source}:{number}", "row", f"expected {len(header)} values",
                            len(row))
    values = np.array([_csv_numbers(row, f"{source}:{number}")
                       for number, row in enumerate(body, 2)]).reshape(-1, len(header))
    width = 3 if "z" in local else 2
    return values[:, :width], (values[:, len(local) - 1] if local[-1] == "t" else None)


def read_path(path: str | FilePath) -> tuple[np.ndarray, np.ndarray | None]:
    """Read a path file (JSON ``{"waypoints", "times"}`` or a result.json, or CSV
    ``x,y[,z][,t]``)."""
    path = FilePath(path)
    text = read_text(path, "path file", MAX_PATH_BYTES)
    if path.suffix.lower() == ".csv":
        waypoints, times = _path_from_csv(text, str(path))
        if waypoints.ndim != 2 or waypoints.shape[-1] not in (2, 3):
            raise PathError(str(path), "waypoints", f"must be a list of [x, y] points {_OR_3D}",
                            list(waypoints.shape))
        return waypoints, times
    return _path_from_json(text, str(path))


def write_path(path: Path, file: str | FilePath) -> None:
    """Write a path as JSON, or as CSV ``x,y,t`` (``x,y,z,t`` in 3-D) when the file name
    ends in .csv."""
    file = FilePath(file)
    if file.suffix.lower() == ".csv":
        rows = np.column_stack([path.waypoints, path.times])
        with file.open("w", newline="") as handle:
            writer = csv.writer(handle)
            writer.writerow([*AXES[:path.dims], "t"])
            writer.writerows(rows.tolist())
    else:
        file.write_text(json.dumps(path.to_dict(), indent=1) + "\n")
