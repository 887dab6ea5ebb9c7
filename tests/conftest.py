"""Shared helpers for the test suite."""

from __future__ import annotations

import copy
import json
import math
import os
import shutil
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from hypothesis import assume
from hypothesis import strategies as st

from uavplan import bundled_scenario
from uavplan.model.scenario import Scenario, scenario_from_dict

#: The benchmark data vendored with the project (Moving AI maps, the classic grid), with their
#: licences: data/ at the repository root.
DATA = Path(__file__).resolve().parents[1] / "data"
MOVINGAI = DATA / "movingai"


@pytest.fixture
def chromium() -> str:
    """The headless browser of the viewer tests: skipped without one, except in CI
    (``CI=true``), where a viewer test that cannot run is a failure, not a silent skip."""
    found = shutil.which("chromium") or shutil.which("chromium-browser")
    if found is None:
        reason = "Debian's chromium is not installed (scripts/test.sh installs it)"
        if os.environ.get("CI", "").lower() == "true":
            pytest.fail(f"{reason}, and CI=true: the browser viewer test must run")
        pytest.skip(reason)
    return found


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


@st.composite
def random_scenarios(draw, size: float = 10.0):
    """A 10 × 10 world with up to 4 static and 3 mobile threats (some with cores)."""
    def point():
        return [draw(st.floats(0.5, size - 0.5)), draw(st.floats(0.5, size - 0.5))]

    statics = [{"center": point(), "radius": draw(st.floats(0.3, 1.5)),
                "influence": draw(st.floats(0, 1))} for _ in range(draw(st.integers(0, 4)))]
    mobiles = [{"center": point(), "velocity": [draw(st.floats(-0.6, 0.6)),
                                                draw(st.floats(-0.6, 0.6))],
                "radius": draw(st.floats(0.5, 3.0)), "weight": draw(st.floats(0.1, 3.0)),
                "core_radius": draw(st.sampled_from([0.0, 0.0, 0.3]))}
               for _ in range(draw(st.integers(0, 3)))]
    start, goal = point(), point()
    assume(math.dist(start, goal) >= 1.0)
    return scenario_from_dict({
        "name": "random", "map": {"xmin": 0.0, "xmax": size, "ymin": 0.0, "ymax": size},
        "start": start, "goal": goal, "static_threats": statics, "mobile_threats": mobiles,
        "grid": {"resolution": 0.7, "frame": draw(st.sampled_from(["aligned", "map"]))},
        "time_model": draw(st.sampled_from(["distance", "step"])),
        "uav": {"speed": draw(st.floats(0.5, 2.0)), "radius": draw(st.floats(0.0, 0.2))}})


def crowded_scenario(track_knots: int = 3, **changes: Any) -> Scenario:
    """Twelve mobile threats with cores on a 30 m map: constant velocity, a trajectory (of
    ``track_knots`` knots), a growing radius and a UAV radius, so that every part of the threat
    index is exercised."""
    rng = np.random.default_rng(4)
    threats = [{"center": rng.uniform(3, 27, 2).round(3).tolist(),
                "velocity": rng.uniform(-0.7, 0.7, 2).round(3).tolist(),
                "radius": float(rng.uniform(1.5, 3.0)), "core_radius": 0.6,
                "weight": float(rng.uniform(0.5, 2.0))} for _ in range(10)]
    track = [[0, 10, 25], [20, 20, 5], [40, 5, 15]]
    if track_knots != 3:  # a long track winding along the same corners
        times = np.linspace(0.0, 40.0, track_knots)
        xs, ys = np.interp(times, [0, 20, 40], [10, 20, 5]), np.interp(times, [0, 20, 40],
                                                                       [25, 5, 15])
        track = np.column_stack([times, xs + np.sin(times), ys]).round(6).tolist()
    threats.append({"trajectory": track, "radius": 2.5, "core_radius": 0.8})
    threats.append({"center": [15, 15], "radius": 1.0, "radius_rate": 0.05, "core_radius": 0.4})
    document = {"map": {"xmin": 0, "xmax": 30, "ymin": 0, "ymax": 30}, "start": [1.5, 2.0],
                "goal": [28.0, 27.5], "uav": {"radius": 0.1},
                "grid": {"resolution": 0.5, "frame": "aligned"},
                "static_threats": [{"center": [12, 12], "radius": 3, "influence": 1},
                                   {"center": [20, 22], "radius": 2.5, "influence": 1}],
                "mobile_threats": threats}
    document.update(changes)
    return make_scenario(**document)
