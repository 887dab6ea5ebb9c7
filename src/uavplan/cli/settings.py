"""Planner settings as a user writes them on the command line: ``KEY=VALUE`` overrides,
``PLANNER.KEY=VALUE`` for one planner of several, comma-separated planner lists and the seed.

Every problem is one :class:`~uavplan.errors.ParameterError` naming the option. The planners
are imported only when a setting is checked against them, so reading settings is cheap.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import yaml

from uavplan.errors import ParameterError
from uavplan.model.parsing import parse_yaml_value

__all__ = ["parse_settings", "planner_list", "settings_per_planner"]


def parse_settings(settings: Iterable[str], **options: Any) -> dict[str, Any]:
    """``KEY=VALUE`` pairs, each value read as YAML (``3``, ``0.5``, ``die``, ``[1, 2]``),
    then each of ``options`` that is not None (a dedicated option such as ``--ants`` wins
    over ``--set``). ``time_limit`` is refused with a pointer to ``--time-limit``: it limits a
    run and is set the same way for every planner."""
    params: dict[str, Any] = {}
    for item in settings:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise ParameterError("--set", key or item, "expected KEY=VALUE", item)
        if key.strip().rpartition(".")[2] == "time_limit":
            raise ParameterError("--set", key.strip(), "the time limit is no planner parameter: "
                                 "give --time-limit SECONDS (plan, compare) or time_limit in a "
                                 "bench config")
        try:
            params[key.strip()] = parse_yaml_value(value)
        except yaml.YAMLError:
            raise ParameterError("--set", key, "value is not readable", value) from None
    return params | {key: value for key, value in options.items() if value is not None}


def planner_list(planners: str) -> list[str]:
    """The names of a comma-separated ``--planners`` list (at least one)."""
    names = [n.strip() for n in planners.split(",") if n.strip()]
    if not names:
        raise ParameterError("--planners", "", "give at least one planner", planners)
    return names


def settings_per_planner(names: list[str], settings: Iterable[str]
                         ) -> list[tuple[str, dict[str, Any]]]:
    """Each planner of ``names`` with its parameters: ``NAME.KEY=VALUE`` sets KEY for that
    planner only, ``KEY=VALUE`` for every listed planner whose parameters have KEY. Every
    planner is validated with its parameters before anything runs."""
    from uavplan.experiments.runs import planner_from_settings
    from uavplan.planners import get_planner

    chosen: dict[str, dict[str, Any]] = {name: {} for name in names}
    for key, value in parse_settings(settings).items():
        name, dot, field = key.rpartition(".")
        if dot and name not in chosen:
            raise ParameterError("--set", key, f"{name} is not among --planners")
        targets = [name] if dot else [n for n in names
                                      if field in type(get_planner(n).params).model_fields]
        if not targets:
            raise ParameterError("--set", key, "no listed planner has this parameter")
        for target in targets:
            chosen[target][field] = value
    for name, params in chosen.items():
        planner_from_settings(name, params)
    return list(chosen.items())
