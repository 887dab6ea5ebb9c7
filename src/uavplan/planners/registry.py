"""The one list of planners: every built-in planner by name with the place its class lives,
imported on first use (so listing names imports no planner), and the planners registered
since (:func:`register`, for a planner defined outside the package)."""

from __future__ import annotations

import importlib
import threading
from typing import Any

from uavplan.errors import ParameterError

__all__ = ["BUILT_IN", "get_planner", "planner_class", "planner_names", "register"]

#: The built-in planners: name → ``module:Class``.
BUILT_IN: dict[str, str] = {
    "aco": "uavplan.planners.colony.aco:ACO",
    "aco-apf": "uavplan.planners.colony.aco:ACOAPF",
    "astar": "uavplan.planners.exact.search:AStar",
    "optimal": "uavplan.planners.exact.search:Optimal",
    "sipp": "uavplan.planners.exact.sipp:SafeIntervalPlanner",
    "cmaes": "uavplan.planners.population.metaheuristic:CMAESPlanner",
    "de": "uavplan.planners.population.metaheuristic:DEPlanner",
    "fa": "uavplan.planners.population.metaheuristic:FireflyPlanner",
    "ga": "uavplan.planners.population.metaheuristic:GAPlanner",
    "pso": "uavplan.planners.population.metaheuristic:PSOPlanner",
}
_REGISTERED: dict[str, type] = {}
#: One planner module imported at a time: two threads importing two planners of one package
#: at once could each hold the other's module lock (Python's import reports a deadlock).
_IMPORTING = threading.RLock()


def register(cls: type) -> type:
    """Class decorator: make a planner (a subclass of
    :class:`~uavplan.planners.base.Planner`) available by its ``name`` everywhere —
    ``uavplan plan --planner NAME``, ``compare``, ``bench``. A built-in name can only be
    taken by the built-in class itself."""
    name = cls.name  # type: ignore[attr-defined]
    built_in = BUILT_IN.get(name)
    if built_in is not None and built_in != f"{cls.__module__}:{cls.__qualname__}":
        raise ParameterError("planner", "name", "is a built-in planner's name", name)
    _REGISTERED[name] = cls
    return cls


def planner_names() -> list[str]:
    """Names of every planner, built in or registered, sorted."""
    return sorted(set(BUILT_IN) | set(_REGISTERED))


def planner_class(name: str) -> type:
    """The class of the planner ``name`` (importing its module on first use)."""
    if name in _REGISTERED:
        return _REGISTERED[name]
    if name not in BUILT_IN:
        raise ParameterError("planner", "name", f"unknown planner; choose from "
                             f"{', '.join(planner_names())}", name)
    module, qualname = BUILT_IN[name].split(":")
    with _IMPORTING:
        return getattr(importlib.import_module(module), qualname)


def get_planner(name: str, **params: Any) -> Any:
    """A planner by name with validated parameters.

    Raises :class:`~uavplan.errors.ParameterError` naming the parameter for an unknown name or
    a bad value.

    Examples
    --------
    >>> get_planner("aco", ants=20).params.ants
    20
    """
    from pydantic import ValidationError

    cls = planner_class(name)
    try:
        return cls(**params)
    except ValidationError as exc:
        error = exc.errors(include_url=False)[0]
        loc = ".".join(str(p) for p in error["loc"])
        problem = "unknown parameter" if error["type"] == "extra_forbidden" else error["msg"]
        raise ParameterError(f"planner {name}", loc, problem.removeprefix("Value error, "),
                             error.get("input")) from None
