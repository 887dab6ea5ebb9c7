"""Shared helpers for the test suite."""

from __future__ import annotations

import copy
import json
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
import yaml

from uavplan import bundled_scenario
from uavplan.scenario import Scenario, scenario_from_dict

#: The project's shared data (Moving AI maps, the classic grid): ../shared beside the checkout,
#: or wherever UAVPLAN_SHARED points.
SHARED = Path(os.environ.get("UAVPLAN_SHARED",
                             Path(__file__).resolve().parents[1].parent / "shared"))
MOVINGAI = SHARED / "data" / "movingai"


def base_dict() -> dict[str, Any]:
    """A small valid scenario as a plain dict (tests mutate copies of it)."""
    return {
        "schema_version": 1,
        "name": "tiny",
        "map": {"xmin": 0.0, "xmax": 10.0, "ymin": 0.0, "ymax": 10.0},
        "start": [1.0, 1.0],
        "goal": [9.0, 8.0],
        "uav": {"speed": 1.0, "radius": 0.0},
        "grid": {"resolution": 0.5, "frame": "aligned"},
        "time_model": "distance",
        "costs": {"fuel_weight": 1.0},
        "static_threats": [{"center": [5.0, 4.5], "radius": 1.0, "influence": 1.0}],
        "mobile_threats": [{"center": [6.0, 1.0], "velocity": [0.0, 0.5], "radius": 2.0}],
    }


def make_scenario(**changes: Any) -> Scenario:
    """``base_dict()`` with top-level fields replaced, validated."""
    data = copy.deepcopy(base_dict())
    data.update(changes)
    return scenario_from_dict(data)


@pytest.fixture
def write_scenario(tmp_path: Path) -> Callable[..., Path]:
    """Write a dict (or raw text) as a scenario file and return its path."""

    def write(data: dict[str, Any] | str, suffix: str = ".yaml") -> Path:
        path = tmp_path / f"scenario{suffix}"
        if isinstance(data, str):
            path.write_text(data)
        elif suffix == ".json":
            path.write_text(json.dumps(data))
        else:
            path.write_text(yaml.safe_dump(data))
        return path

    return write


@pytest.fixture(scope="session")
def set1_mixed() -> Path:
    return bundled_scenario("paper-set1-mixed")
