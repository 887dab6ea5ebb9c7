"""3-D static validity: exact tests of cylinders, domes, columns, band, terrain and climb
limits against brute-force sampling (no false 'clear')."""

from __future__ import annotations

import copy

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from conftest import base_dict
from uavplan.model.scenario import scenario_from_dict
from uavplan.world.validity.volumes import StaticVolumes, climb_allowed

BAND = {"min": 0.0, "max": 10.0, "resolution": 1.0}


def volumes_scenario(**changes):
    data = copy.deepcopy(base_dict())
    data.update(altitude=dict(BAND), uav={"speed": 1.0, "radius": 0.2},
                static_threats=[
                    {"center": [5.0, 4.5], "radius": 1.0, "z_min": 2.0, "z_max": 5.0},
                    {"center": [3.0, 6.0], "radius": 1.5, "z_min": 3.0, "shape": "dome"},
                    {"center": [7.0, 7.0], "radius": 0.8},
                    {"center": [8.0, 2.0], "radius": 1.0, "z_max": 4.0}])
    data.update(changes)
    return scenario_from_dict(data)


VOLUMES = StaticVolumes.from_scenario(volumes_scenario())


def _inside(volumes, p):
    c, d = volumes.cylinders, volumes.domes
    dh = np.hypot(p[:, None, 0] - c[:, 0], p[:, None, 1] - c[:, 1])
    in_cyl = ((dh <= c[:, 2]) & (p[:, None, 2] >= c[:, 3]) & (p[:, None, 2] <= c[:, 4])).any(1)
    in_dome = (np.linalg.norm(p[:, None, :] - d[:, :3], axis=2) <= d[:, 3]).any(1)
    return in_cyl | in_dome


def test_inflation_and_columns() -> None:
    cyl = {int(i): row for i, row in zip(VOLUMES.cylinder_index, VOLUMES.cylinders, strict=True)}
    np.testing.assert_allclose(cyl[0], [5.0, 4.5, 1.2, 1.8, 5.2])
    assert cyl[2][3] == -np.inf and cyl[2][4] == np.inf  # no z: an infinite column
    assert cyl[3][3] == -np.inf and cyl[3][4] == pytest.approx(4.2)
    np.testing.assert_allclose(VOLUMES.domes[0], [3.0, 6.0, 3.0, 1.7])


def test_points() -> None:
    points = np.array([[5.0, 4.5, 3.0], [5.0, 4.5, 5.5], [5.0, 4.5, 1.5], [7.0, 7.0, 9.9],
                       [3.0, 6.0, 4.6], [3.0, 6.0, 4.8], [1.0, 1.0, 10.5], [1.0, 1.0, -0.1],
                       [11.0, 1.0, 1.0]])
    assert VOLUMES.points_free(points).tolist() == [False, True, True, False, False, True,
                                                    False, False, False]


@settings(max_examples=300, deadline=None)
@given(st.lists(st.floats(0, 10), min_size=6, max_size=6))
def test_segments_never_falsely_clear(coords) -> None:
    a, b = np.array(coords[:3]), np.array(coords[3:])
    t = np.linspace(0.0, 1.0, 2001)[:, None]
    sampled = _inside(VOLUMES, a + t * (b - a)).any()
    hit = VOLUMES.segments_hit_volumes(a, b)[0]
    gap, which = VOLUMES.segment_volume_clearance(a, b)
    if sampled:
        assert hit
    assert (gap[0] <= 0) == hit
    assert which[0] in (0, 1, 2, 3)
    # a margin only ever blocks more
    assert VOLUMES.segments_hit_volumes(a, b, margin=0.05)[0] or not hit


def test_an_exact_graze_is_found_where_sampling_misses_it() -> None:
    # passes the column's rim at distance exactly 1 (radius 0.8 + 0.2) at one instant
    a, b = np.array([6.0, 6.0 - 1e-3, 1.0]), np.array([8.0, 6.0 + 1e-3, 1.0])
    mid = np.array([7.0, 6.0, 1.0])
    assert np.linalg.norm(mid[:2] - [7.0, 7.0]) == pytest.approx(1.0)
    assert VOLUMES.segments_hit_volumes(a, b)[0]
    assert not VOLUMES.segments_hit_volumes(a - [0, 1e-6, 0], b - [0, 1e-6, 0])[0]


def test_flying_over_a_low_cylinder_and_under_nothing() -> None:
    over = VOLUMES.segments_free([4.0, 3.0, 5.5], [6.0, 6.0, 5.5])
    through = VOLUMES.segments_free([4.0, 3.0, 4.0], [6.0, 6.0, 4.0])
    climbing_through = VOLUMES.segments_free([4.0, 3.0, 1.0], [6.0, 6.0, 6.0])
    assert over.tolist() == [True] and through.tolist() == [False]
    assert climbing_through.tolist() == [False]


@settings(max_examples=200, deadline=None)
@given(st.floats(-5, 5), st.floats(-5, 5), st.floats(-5, 5), st.floats(1, 90), st.floats(1, 90))
def test_climb_limits(dx, dy, dz, climb, descent) -> None:
    ok = climb_allowed([0, 0, 0], [dx, dy, dz], climb, descent)[0]
    angle = np.degrees(np.arctan2(abs(dz), np.hypot(dx, dy)))
    limit = climb if dz > 0 else descent
    if abs(dz) <= 1e-12 or limit == 90 or angle < limit - 1e-6:  # climb_allowed: 1e-12 m
        assert ok
    elif angle > limit + 1e-6:
        assert not ok


def test_terrain_clearance_on_points_and_moves(tmp_path) -> None:
    heights = np.zeros((4, 4))
    heights[1:3, 1:3] = 6.0  # a flat-topped hill in the middle
    np.save(tmp_path / "hill.npy", heights)
    data = copy.deepcopy(base_dict())
    data.update(altitude=dict(BAND), static_threats=[], map={"xmin": 0.0, "xmax": 8.0,
                "ymin": 0.0, "ymax": 8.0}, start=[0.5, 0.5, 3.0], goal=[7.5, 7.5, 3.0],
                terrain={"file": str(tmp_path / "hill.npy"), "cell_size": 2.0,
                         "clearance": 1.0})
    volumes = StaticVolumes.from_scenario(scenario_from_dict(data))
    assert volumes.points_free([[0.5, 0.5, 3.0], [4.0, 4.0, 7.0], [4.0, 4.0, 6.9]]).tolist() == [
        True, True, False]
    assert not volumes.segments_free([0.5, 4.0, 3.0], [7.5, 4.0, 3.0])[0]
    assert volumes.segments_free([0.5, 4.0, 7.5], [7.5, 4.0, 7.5])[0]
    reasons = volumes.violations([[0.5, 4.0, 3.0]], [[7.5, 4.0, 3.0]])
    assert "terrain clearance" in reasons[0]
