"""What ``uavplan planners [NAME]`` shows: every registered planner with the first paragraph
of its class docstring, and a planner's parameters read from its ``params_type`` (pydantic
``model_fields``: type, bounds from the ``ge``/``gt``/``le``/``lt`` metadata, default and
``Field(description=...)``). Nothing is listed by hand, so a new or registered planner and a
new parameter appear here as they are."""

from __future__ import annotations

import re
import types
from typing import Any, Literal, Union, get_args, get_origin

from uavplan.planners.registry import planner_class, planner_names

__all__ = ["parameter_entries", "planner_entries"]

#: RST roles and literals of a docstring, as plain text: ``x`` and :class:`x` become x.
_MARKUP = re.compile(r":[a-z]+:`~?([^`]+)`|``([^`]+)``")
#: Bound metadata of a field (annotated_types) and how each reads.
_BOUNDS = {"ge": "≥", "gt": ">", "le": "≤", "lt": "<"}


def _summary(cls: type) -> str:
    """The first paragraph of ``cls``'s docstring on one line, without RST markup."""
    paragraph = (cls.__doc__ or "").strip().split("\n\n", 1)[0]
    return _MARKUP.sub(lambda m: m.group(1) or m.group(2), " ".join(paragraph.split()))


def planner_entries() -> list[dict[str, str]]:
    """Each planner of the registry, in its order: ``name`` and ``description``."""
    return [{"name": name, "description": _summary(planner_class(name))}
            for name in planner_names()]


def _type_text(annotation: Any) -> str:
    """A parameter's type as a user writes its value: ``int``, ``one of: a, b``, ``list of
    int``, ``X or none``."""
    origin, args = get_origin(annotation), get_args(annotation)
    if origin is Literal:
        return "one of: " + ", ".join(str(a) for a in args)
    if origin in (Union, types.UnionType):
        kinds = [_type_text(a) for a in args if a is not type(None)]
        return " or ".join(kinds) + (" or none" if type(None) in args else "")
    if origin in (tuple, list):
        return "list of " + _type_text(args[0]) if args else "list"
    return getattr(annotation, "__name__", str(annotation))


def _bounds(metadata: list[Any]) -> dict[str, float]:
    """The field's bounds, e.g. ``{"ge": 1, "le": 10000}``."""
    return {key: getattr(item, key) for item in metadata for key in _BOUNDS
            if getattr(item, key, None) is not None}


def _number(value: float) -> str:
    """``10000``, ``0.05``: integers in full, others as short as they read."""
    return str(int(value)) if float(value).is_integer() else f"{value:g}"


def _range_text(bounds: dict[str, float]) -> str:
    """``[1, 10000]``, ``(0, 1)``, ``≥ 0``: the bounds as an interval when both ends hold."""
    low = next(((k, bounds[k]) for k in ("ge", "gt") if k in bounds), None)
    high = next(((k, bounds[k]) for k in ("le", "lt") if k in bounds), None)
    if low and high:
        return (f"{'[' if low[0] == 'ge' else '('}{_number(low[1])}, "
                f"{_number(high[1])}{']' if high[0] == 'le' else ')'}")
    return " ".join(f"{_BOUNDS[pair[0]]} {_number(pair[1])}" for pair in (low, high) if pair)


def parameter_entries(name: str) -> list[dict[str, Any]]:
    """The parameters of planner ``name`` (an unknown name is the registry's one-line
    ParameterError): ``name``, ``type``, ``bounds`` (``ge``/``gt``/``le``/``lt``), ``range``
    (the bounds as text), ``default`` (as JSON) and ``description``."""
    params_type = planner_class(name).params_type
    defaults = params_type().model_dump(mode="json")
    entries = []
    for field, info in params_type.model_fields.items():
        bounds = _bounds(info.metadata)
        entries.append({"name": field, "type": _type_text(info.annotation), "bounds": bounds,
                        "range": _range_text(bounds), "default": defaults[field],
                        "description": info.description or ""})
    return entries
