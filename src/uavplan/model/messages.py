"""Validation problems as the project's one-line errors: the first problem pydantic found
in a document, named by its field path (``map.xmax``, ``mobile_threats[2].trajectory``), as a
:class:`~uavplan.errors.ScenarioError`."""

from __future__ import annotations

from typing import Any

from pydantic import ValidationError

from uavplan.errors import ScenarioError
from uavplan.model.objective import TERM_KINDS

__all__ = ["AtFieldError", "first_error"]


class AtFieldError(ValueError):
    """A scenario-level problem located at a field path (reported by :func:`first_error`)."""

    def __init__(self, field: str, problem: str, value: Any = None) -> None:
        super().__init__(problem)
        self.field = field
        self.problem = problem
        self.value = value


def _loc_text(loc: tuple[Any, ...]) -> str:
    """The field path of a pydantic error location as the file writes it: without the names
    pydantic adds for a type, a validator or the tag of an objective term (terms[0].weight,
    not terms[0].threat.weight)."""
    text = ""
    for before, part in zip((None, *loc), loc, strict=False):
        if isinstance(part, int):
            text += f"[{part}]"
        elif part in {"tuple[float, float]", "list[tuple[float, float, float]]"} or (
            isinstance(part, str) and part.startswith(("function-", "tagged-union"))
        ) or (isinstance(before, int) and part in TERM_KINDS):
            continue
        else:
            text += ("." if text else "") + str(part)
    return text


#: Fields that hold one point or vector ([x, y] or [x, y, z]).
_POINT_FIELDS = frozenset({"start", "goal", "center", "velocity", "origin"})


def _is_point(loc: tuple[Any, ...]) -> bool:
    """True when ``loc`` is a point or trajectory point (not a sequence of them, which are
    tuples too): a point field, an item of a trajectory or polygon, a point of a hole."""
    if not loc:
        return False
    if loc[-1] in _POINT_FIELDS:
        return True
    return isinstance(loc[-1], int) and len(loc) >= 2 and (
        loc[-2] in ("trajectory", "polygon") or (len(loc) >= 3 and loc[-3] == "holes"))


def first_error(exc: ValidationError, source: str) -> ScenarioError:
    """The first problem of a pydantic ValidationError as a one-line ScenarioError."""
    errors = exc.errors(include_url=False)
    error = errors[0]
    loc = tuple(error["loc"])
    located = error.get("ctx", {}).get("error")
    if isinstance(located, AtFieldError):
        prefix = _loc_text(loc)
        field = f"{prefix}.{located.field}" if prefix else located.field
        problem = located.problem + (f" [+{len(errors) - 1} more]" if len(errors) > 1 else "")
        return ScenarioError(source, field, problem, located.value)
    problem = error["msg"].removeprefix("Value error, ")
    if error["type"] == "extra_forbidden":
        problem = "unknown field"
    wrong_length = error["type"] in {"too_long", "too_short"} and _is_point(loc)
    if wrong_length or (error["type"] == "missing" and loc and isinstance(loc[-1], int)):
        if error["type"] == "missing":
            loc = loc[:-1]
        problem = ("must be [t, x, y] (or [t, x, y, z] with an altitude block)"
                   if "trajectory" in loc
                   else "must be [x, y] (or [x, y, z] with an altitude block)")
    if error["type"] == "too_long" and not wrong_length:
        problem = f"has more than the limit of {error['ctx']['max_length']:,} items"
    if error["type"] == "too_short" and not wrong_length:
        problem = f"needs at least {error['ctx']['min_length']:,} items"
    if len(errors) > 1:
        problem += f" [+{len(errors) - 1} more]"
    value = error.get("input")
    if isinstance(value, dict):
        value = None
    if "(got " in problem:
        value = None
    return ScenarioError(source, _loc_text(loc), problem, value)
