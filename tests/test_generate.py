"""The scale suite: what it places, that it is reproducible, that its threats cross the path."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import MOVINGAI
from uavplan.errors import ScenarioError
from uavplan.experiments.generate import (
    ENCOUNTERS,
    OVERTAKING_CLEARANCE,
    SCALE_CASES,
    PlacementError,
    ScaleCase,
    encounter_scenario,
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


@pytest.mark.parametrize("seed", [0, 5])
def test_encounter_threats_meet_the_uav_as_their_kind_says(seed: int) -> None:
    """Each threat of the encounter generator is where the UAV flying SD straight is when it
    gets there (within rounding to 4 decimals); head-on ones move against the route, overtaking
    ones with it and slower, crossing ones across it, and turning ones turn there by 60–120°.
    The static circles are clustered, apart by two cells and clear of the endpoints."""
    scenario = encounter_scenario(seed, 40.0)
    start, goal = np.array(scenario.start), np.array(scenario.goal)
    along = (goal - start) / np.linalg.norm(goal - start)
    table = ThreatTable.from_scenario(scenario)
    times = np.linspace(0, np.linalg.norm(goal - start) / scenario.uav.speed, 40001)
    line = start + (goal - start) * (times / times[-1])[:, None]
    gap = np.linalg.norm(table.positions(times) - line[:, None], axis=2).min(axis=0)
    assert gap.max() < 2e-3
    for i, threat in enumerate(scenario.mobile_threats):
        kind = ENCOUNTERS[i % len(ENCOUNTERS)]
        assert threat.core_radius > 0
        if kind == "turning":
            points = np.array(threat.trajectory)[:, 1:]
            before, after = points[1] - points[0], points[2] - points[1]
            turn = np.degrees(np.arccos(before @ after / np.linalg.norm(before)
                                        / np.linalg.norm(after)))
            assert 60 - 1e-6 <= turn <= 120 + 1e-6 and abs(before @ along) < 1e-3
            continue
        velocity = np.array(threat.velocity)
        cosine = velocity @ along / np.linalg.norm(velocity)
        expected = {"head-on": -1.0, "overtaking": 1.0, "crossing": 0.0}[kind]
        assert cosine == pytest.approx(expected, abs=1e-3)
        if kind == "overtaking":
            assert np.linalg.norm(velocity) < 0.61 * scenario.uav.speed
    centres = np.array([t.center for t in scenario.static_threats])
    radii = np.array([t.radius for t in scenario.static_threats])
    gaps = np.hypot(*(centres[:, None] - centres[None]).transpose(2, 0, 1)) - radii - radii[:, None]
    np.fill_diagonal(gaps, np.inf)
    assert gaps.min() >= 2 * scenario.grid.resolution
    assert min(np.linalg.norm(centres - p, axis=1).min() for p in (start, goal)) > radii.max()
    # Clustered: the counts in 4 × 4 quadrats vary more than a uniform field's (index of
    # dispersion 1; the scale generator's hard-core circles stay below it).
    counts = np.histogram2d(*centres.T, bins=4, range=[[0, 40], [0, 40]])[0].ravel()
    assert counts.var() / counts.mean() > 1.5
    assert encounter_scenario(seed, 40.0) == scenario
    assert encounter_scenario(seed + 1, 40.0) != scenario


@pytest.mark.parametrize("seed", range(6))
def test_an_overtaking_threat_starts_clear_of_the_uav_even_on_a_short_route(seed: int) -> None:
    """On a 12 m map the overtaking threats start at least their core plus the clearance ahead
    of the start (they would start on it if placed by the fraction alone); a route too short
    for any such start is refused."""
    scenario = encounter_scenario(seed, 12.0, clusters=1, per_cluster=1, n_mobile=4)
    start = np.array(scenario.start)
    table = ThreatTable.from_scenario(scenario)
    for k, threat in enumerate(scenario.mobile_threats):
        if ENCOUNTERS[k % len(ENCOUNTERS)] == "overtaking":
            gap = np.linalg.norm(table.positions(0.0)[k] - start)
            assert gap >= threat.core_radius + OVERTAKING_CLEARANCE - 1e-3
    with pytest.raises(PlacementError, match="too short for an overtaking threat"):
        encounter_scenario(seed, 1.5, clusters=1, per_cluster=1, n_mobile=2)


def _movingai_map(folder, scen: str, blocked_start: bool = False):
    """A 20 × 20 open Moving AI map in ``folder`` with ``scen`` as its .scen file."""
    rows = ["." * 20 for _ in range(20)]
    if blocked_start:
        rows[1] = ".@" + "." * 18
    map_file = folder / "open.map"
    map_file.write_text("type octile\nheight 20\nwidth 20\nmap\n" + "\n".join(rows) + "\n")
    (folder / "open.map.scen").write_text(scen)
    return map_file


@pytest.mark.parametrize(("scen", "problem"), [
    ("version 1\n0\topen.map\t20\t20\tX\t1\t5\t5\t5.0\n", "open.map.scen:2: fields 1 and 3-8"),
    ("version 1\n0\topen.map\t20\t20\t1\t1\t5\t5\tnan\n", "open.map.scen:2: cells and the"),
    ("version 1\n", "open.map.scen: holds no query"),
])
def test_a_bad_movingai_query_list_is_a_one_line_error(tmp_path, scen, problem) -> None:
    with pytest.raises(ScenarioError, match=problem):
        movingai_scenario(_movingai_map(tmp_path, scen))


@pytest.mark.parametrize("query", ["other.map\t20\t20", "open.map\t20\t30"])
def test_a_movingai_query_list_of_another_map_is_a_one_line_error(tmp_path, query) -> None:
    """A .scen names its map and the map's size in every query: a list with one of another
    map (here not the longest, the one planned) is refused, not planned."""
    scen = (f"version 1\n0\topen.map\t20\t20\t1\t1\t15\t15\t19.79898987\n"
            f"0\t{query}\t1\t1\t5\t5\t5.65685425\n")
    with pytest.raises(ScenarioError, match=r"open\.map\.scen:3: its queries are for \S+ "
                                            r"of 20 × \d+ cells, not open\.map of 20 × 20"):
        movingai_scenario(_movingai_map(tmp_path, scen))


def test_a_movingai_query_without_a_path_is_a_one_line_error(tmp_path) -> None:
    scen = "version 1\n0\topen.map\t20\t20\t1\t1\t15\t15\t19.79898987\n"
    with pytest.raises(ScenarioError, match=r"open.map.scen:2: its longest query has no "
                                            r"path on the map: invalid_start"):
        movingai_scenario(_movingai_map(tmp_path, scen, blocked_start=True))


def test_a_movingai_query_off_the_map_names_its_line(tmp_path) -> None:
    """The query's ends are checked as a scenario's, and the error names the .scen line."""
    scen = ("version 1\n0\topen.map\t20\t20\t1\t1\t5\t5\t5.65685425\n"
            "0\topen.map\t20\t20\t1\t1\t25\t1\t24.0\n")
    with pytest.raises(ScenarioError, match=r"open\.map\.scen:3: goal: point lies outside "
                                            r"the map"):
        movingai_scenario(_movingai_map(tmp_path, scen))


def test_the_smallest_map_side_still_has_threats_of_some_size() -> None:
    """Coordinates and radii are written to 0.1 mm: on the smallest map side allowed every
    threat keeps a radius; a smaller side is refused, naming it."""
    from uavplan.errors import ParameterError
    from uavplan.experiments.generate import generate_scenarios
    from uavplan.experiments.limits import MIN_SIZE

    (scenario,) = generate_scenarios(1, seed=1, size=MIN_SIZE)
    assert all(t.radius > 0 for t in (*scenario.static_threats, *scenario.mobile_threats))
    with pytest.raises(ParameterError, match=r"size: must be in \[0.01, 1e\+06\]"):
        generate_scenarios(1, seed=1, size=MIN_SIZE / 10)

