"""The scale suite: what it places, that it is reproducible, that its threats cross the path."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import MOVINGAI
from uavplan.experiments.generate import (
    SCALE_CASES,
    PlacementError,
    ScaleCase,
    movingai_scenario,
    scale_scenario,
)
from uavplan.world.core import Problem
from uavplan.world.threats import ThreatTable


@pytest.mark.parametrize("case", SCALE_CASES[:3], ids=lambda c: c.name)
def test_scale_case_places_every_threat_apart(case: ScaleCase) -> None:
    scenario = scale_scenario(case, seed=3)
    assert len(scenario.static_threats) == case.n_static
    assert len(scenario.mobile_threats) == case.n_mobile
    centres = np.array([t.center for t in scenario.static_threats])
    radii = np.array([t.radius for t in scenario.static_threats])
    gaps = np.hypot(*(centres[:, None] - centres[None]).transpose(2, 0, 1)) - radii - radii[:, None]
    np.fill_diagonal(gaps, np.inf)
    assert gaps.min() >= 2 * scenario.grid.resolution
    assert all(t.core_radius > 0 for t in scenario.mobile_threats)
    assert scale_scenario(case, seed=3) == scenario
    assert scale_scenario(case, seed=4) != scenario


def test_mobile_threats_reach_the_straight_line_when_the_uav_passes() -> None:
    scenario = scale_scenario(SCALE_CASES[2], seed=0)
    start, goal = np.array(scenario.start), np.array(scenario.goal)
    table = ThreatTable.from_scenario(scenario)
    times = np.linspace(0, np.linalg.norm(goal - start) / scenario.uav.speed, 2001)
    line = start + (goal - start) * (times / times[-1])[:, None]
    for k in range(table.count):
        centres = np.array([table.positions(t)[k] for t in times])
        assert np.hypot(*(centres - line).T).min() < 0.05  # sampling: 0.04 s at ≤ 1.8 m/s


def test_too_many_static_threats_is_refused() -> None:
    with pytest.raises(PlacementError, match="placed"):
        scale_scenario(ScaleCase(4, 400, 0))


def test_movingai_case_crosses_the_shortest_path() -> None:
    scenario = movingai_scenario(MOVINGAI / "Boston_0_256.map", n_mobile=4, seed=1)
    assert scenario.occupancy is not None and len(scenario.mobile_threats) == 4
    from uavplan.planners import get_planner

    assert get_planner("astar").plan(Problem.from_scenario(scenario)).status.value == "infeasible"
