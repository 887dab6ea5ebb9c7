"""uavplan: UAV path planning through static and moving threats.

ACO and ACO + APF after Huang et al., "A New Dynamic Path Planning Approach for Unmanned Aerial
Vehicles" (Complexity, 2018), scored by one evaluator and measured against exact optima.
"""

from __future__ import annotations

import importlib
from pathlib import Path as _FilePath
from typing import Any

from uavplan.errors import OutputError, ParameterError, ScenarioError, UavplanError

__all__ = [
    "Metrics",
    "OutputError",
    "ParameterError",
    "Path",
    "Problem",
    "Query",
    "Result",
    "Scenario",
    "ScenarioError",
    "Status",
    "UavplanError",
    "World",
    "bundled_scenario",
    "bundled_scenarios",
    "evaluate",
    "load_scenario",
    "scenario_path",
]

__version__ = "0.1.0"

#: The names above that live in modules with compiled kernels (numba) or pydantic models,
#: imported on first use (PEP 562) so that ``import uavplan`` and the command line's help and
#: ``validate`` stay quick.
_LAZY = {"Metrics": "uavplan.evaluation.evaluate", "evaluate": "uavplan.evaluation.evaluate",
         "Scenario": "uavplan.model.scenario", "load_scenario": "uavplan.model.scenario",
         "Path": "uavplan.result", "Result": "uavplan.result", "Status": "uavplan.result",
         "Problem": "uavplan.world.core", "Query": "uavplan.world.core",
         "World": "uavplan.world.core"}


def __getattr__(name: str) -> Any:
    if name not in _LAZY:
        raise AttributeError(f"module 'uavplan' has no attribute {name!r}")
    value = getattr(importlib.import_module(_LAZY[name]), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))


def _scenario_folder() -> Any:
    """The folder of the bundled scenario files (a Traversable)."""
    from importlib import resources

    return resources.files("uavplan") / "data" / "scenarios"


def bundled_scenarios(dimensions: int | None = None) -> list[str]:
    """Names of the scenario files shipped with uavplan: all of them, or with ``dimensions``
    2 or 3 the 2-D ones or the 3-D ones (a bundled 3-D scenario's name ends in ``-3d``)."""
    folder = _scenario_folder()
    names = sorted(p.name.removesuffix(".yaml") for p in folder.iterdir()
                   if p.name.endswith(".yaml"))
    if dimensions is None:
        return names
    return [name for name in names if name.endswith("-3d") == (dimensions == 3)]


def bundled_scenario(name: str) -> _FilePath:
    """Path of a bundled scenario file by name (see :func:`bundled_scenarios`)."""
    path = _FilePath(str(_scenario_folder() / f"{name}.yaml"))
    if not path.is_file():
        raise ScenarioError(name, "", f"no bundled scenario of that name; choose from "
                                      f"{', '.join(bundled_scenarios())}")
    return path


def scenario_path(argument: str) -> _FilePath:
    """A scenario argument: a file, or the name of a bundled scenario (an empty one is
    refused: it would name the current folder)."""
    if not argument:
        raise ScenarioError("scenario", "", "is empty: give a scenario file or the name of a "
                            "bundled scenario (uavplan scenarios lists them)")
    path = _FilePath(argument)
    if not path.exists() and argument in bundled_scenarios():
        return bundled_scenario(argument)
    return path
