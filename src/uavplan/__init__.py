"""uavplan: UAV path planning through static and moving threats.

ACO and ACO + APF after Huang et al., "A New Dynamic Path Planning Approach for Unmanned Aerial
Vehicles" (Complexity, 2018), scored by one evaluator and measured against exact optima.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path as _FilePath

from uavplan.errors import OutputError, ParameterError, UavplanError
from uavplan.evaluation.evaluate import Metrics, evaluate
from uavplan.model.scenario import Scenario, ScenarioError, load_scenario
from uavplan.result import Path, Result, Status
from uavplan.world.core import Problem, Query, World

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
]

__version__ = "0.1.0"


def bundled_scenarios(dimensions: int | None = None) -> list[str]:
    """Names of the scenario files shipped with uavplan: all of them, or with ``dimensions``
    2 or 3 the 2-D ones or the 3-D ones (a bundled 3-D scenario's name ends in ``-3d``)."""
    folder = resources.files("uavplan") / "data" / "scenarios"
    names = sorted(p.name.removesuffix(".yaml") for p in folder.iterdir()
                   if p.name.endswith(".yaml"))
    if dimensions is None:
        return names
    return [name for name in names if name.endswith("-3d") == (dimensions == 3)]


def bundled_scenario(name: str) -> _FilePath:
    """Path of a bundled scenario file by name (see :func:`bundled_scenarios`)."""
    path = _FilePath(str(resources.files("uavplan") / "data" / "scenarios" / f"{name}.yaml"))
    if not path.is_file():
        raise ScenarioError(name, "", f"no bundled scenario of that name; choose from "
                                      f"{', '.join(bundled_scenarios())}")
    return path
