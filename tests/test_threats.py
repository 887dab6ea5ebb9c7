"""Threat motion (docs/model.md §4) and the closed-form moving distance against dense sampling."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from uavplan.model.scenario import MobileThreat
from uavplan.world.threats import (
    ThreatTable,
    first_knot_after,
    knot_scan_start,
    knot_window_end,
    last_knot_before,
    segment_comes_within,
    segment_min_distance,
    threat_position,
    threat_position_from,
)

coord = st.floats(-20, 20, allow_nan=False)
speed = st.floats(-2, 2, allow_nan=False)


def test_constant_velocity_and_trajectory_positions_by_hand() -> None:
    table = ThreatTable.from_threats([
        MobileThreat(center=(1.0, 2.0), velocity=(0.5, -1.0), radius=1.0),
        MobileThreat(trajectory=[(2.0, 0.0, 0.0), (4.0, 2.0, 4.0)], radius=2.0, radius_rate=-0.5),
    ])
    pos = table.positions(np.array([0.0, 1.0, 3.0, 10.0]))
    np.testing.assert_allclose(pos[:, 0], [[1, 2], [1.5, 1], [2.5, -1], [6, -8]])
    np.testing.assert_allclose(pos[:, 1], [[0, 0], [0, 0], [1, 2], [2, 4]])
    np.testing.assert_allclose(table.radii(np.array([0.0, 2.0, 10.0]))[:, 1], [2.0, 1.0, 0.0])


@st.composite
def threats(draw):
    if draw(st.booleans()):
        return MobileThreat(center=(draw(coord), draw(coord)), velocity=(draw(speed), draw(speed)),
                            radius=1.0)
    n = draw(st.integers(1, 5))
    times = np.cumsum(draw(st.lists(st.floats(0.1, 5), min_size=n, max_size=n))) - 2.0
    return MobileThreat(trajectory=[(float(t), draw(coord), draw(coord)) for t in times],
                        radius=1.0)


@settings(max_examples=200, deadline=None)
@given(threats(), coord, coord, coord, coord, st.floats(-3, 3), st.floats(0.0, 8.0), coord,
       coord)
def test_segment_min_distance_matches_dense_sampling(threat, x0, y0, x1, y1, t0, duration, z0,
                                                     z1):
    table = ThreatTable.from_threats([threat])
    t1 = t0 + duration
    exact = segment_min_distance(x0, y0, z0, t0, x1, y1, z1, t1, 0, *table.arrays())
    # A threat without a height is a column: the UAV's altitudes change nothing.
    assert exact == segment_min_distance(x0, y0, 0.0, t0, x1, y1, 0.0, t1, 0, *table.arrays())
    s = np.linspace(0.0, 1.0, 40001)
    uav = np.column_stack([x0 + s * (x1 - x0), y0 + s * (y1 - y0)])
    threat_xy = table.positions(t0 + s * duration)[:, 0]
    relative = uav - threat_xy
    sampled = np.linalg.norm(relative, axis=1).min()
    # Between two samples the relative position moves by at most the largest sample step.
    tolerance = np.linalg.norm(np.diff(relative, axis=0), axis=1).max() + 1e-9
    assert exact <= sampled + 1e-9
    assert sampled - exact <= tolerance


@st.composite
def threats_of_any_kind(draw):
    """A column or a ball (with z), moving at constant velocity or along knots, maybe in the
    airspace for a window only, maybe growing or shrinking."""
    ball = draw(st.booleans())
    extra = {"radius_rate": draw(st.sampled_from([0.0, -0.1, 0.2]))}
    if draw(st.booleans()):
        start = draw(st.floats(-3, 3))
        extra["active"] = (start, start + draw(st.floats(0.1, 6)))
    if draw(st.booleans()):
        centre = (draw(coord), draw(coord), *([draw(coord)] if ball else []))
        velocity = (draw(speed), draw(speed), *([draw(speed)] if ball else []))
        return MobileThreat(center=centre, velocity=velocity, radius=5.0, **extra)
    n = draw(st.integers(1, 4))
    times = np.cumsum(draw(st.lists(st.floats(0.1, 5), min_size=n, max_size=n))) - 2.0
    return MobileThreat(trajectory=[(float(t), draw(coord), draw(coord),
                                     *([draw(coord)] if ball else [])) for t in times],
                        radius=5.0, **extra)


@settings(max_examples=400, deadline=None)
@given(threats_of_any_kind(), coord, coord, coord, coord, coord, coord, st.floats(-3, 3),
       st.sampled_from([0.0, 0.5, 3.0]), st.floats(-1e-12, 1e-12), st.floats(0.0, 30.0))
def test_segment_comes_within_decides_as_the_exact_distance(threat, x0, y0, z0, x1, y1, z1, t0,
                                                            duration, nudge, limit):
    """Deciding by squares gives ``segment_min_distance <= limit`` exactly, for columns and
    balls, windows and changing radii, moves of no duration: at limits drawn anywhere, and at
    the distance itself give or take a relative 1e-12 and a few ulps, where only the exact
    distance can decide."""
    table = ThreatTable.from_threats([threat])
    t1 = t0 + duration
    exact = segment_min_distance(x0, y0, z0, t0, x1, y1, z1, t1, 0, *table.arrays())
    limits = [limit, -limit]
    if np.isfinite(exact):
        near = exact * (1.0 + nudge)
        limits += [exact, near, np.nextafter(exact, 0.0), np.nextafter(exact, np.inf),
                   np.nextafter(np.nextafter(exact, np.inf), np.inf)]
    for bound in limits:
        assert segment_comes_within(x0, y0, z0, t0, x1, y1, z1, t1, 0, *table.arrays(),
                                    bound) == (exact <= bound)


@st.composite
def long_tracks(draw):
    """A trajectory of 1 to 60 knots (past SCANNED_KNOTS, where the knots are bisected), its
    times increasing, and a time to place it at: before, after, between or on a knot."""
    n = draw(st.integers(1, 60))
    times = np.cumsum(draw(st.lists(st.floats(0.05, 3), min_size=n, max_size=n))) - 5.0
    knots = [(float(t), draw(coord), draw(coord)) for t in times]
    t = draw(st.one_of(st.floats(-8.0, float(times[-1]) + 3.0),
                       st.sampled_from([float(v) for v in times])))
    return MobileThreat(trajectory=knots, radius=1.0), t


@settings(max_examples=300, deadline=None)
@given(long_tracks())
def test_a_scan_from_any_knot_before_t_places_a_threat_where_a_scan_from_the_first_does(case
                                                                                        ) -> None:
    threat, t = case
    table = ThreatTable.from_threats([threat])
    knot_start, knots, params = table.arrays()
    times = knots[:, 0]
    first, last = int(knot_start[0]), int(knot_start[1]) - 1
    before = int(np.searchsorted(times, t, side="left")) - 1  # the last knot earlier than t
    assert last_knot_before(t, first, last, knots) == max(first, before)
    assert first_knot_after(t, 0, knot_start, knots) == np.searchsorted(times, t, side="right")
    expected = threat_position(0, t, knot_start, knots, params)
    for scan_from in range(first, max(first, before) + 1):
        assert threat_position_from(0, t, scan_from, knot_start, knots, params) == expected


@settings(max_examples=100, deadline=None)
@given(long_tracks(), coord, coord, st.floats(0.0, 4.0))
def test_the_moving_distance_to_a_long_track_matches_dense_sampling(case, x0, y0, duration
                                                                    ) -> None:
    threat, t0 = case
    table = ThreatTable.from_threats([threat])
    x1, y1, t1 = x0 + 1.5, y0 - 0.5, t0 + duration
    exact = segment_min_distance(x0, y0, 0.0, t0, x1, y1, 0.0, t1, 0, *table.arrays())
    s = np.linspace(0.0, 1.0, 40001)
    uav = np.column_stack([x0 + s * (x1 - x0), y0 + s * (y1 - y0)])
    relative = uav - table.positions(t0 + s * (t1 - t0))[:, 0]
    sampled = np.linalg.norm(relative, axis=1).min()
    tolerance = np.linalg.norm(np.diff(relative, axis=0), axis=1).max() + 1e-9
    assert exact <= sampled + 1e-9
    assert sampled - exact <= tolerance


@settings(max_examples=200, deadline=None)
@given(long_tracks(), st.floats(0.0, 4.0), coord, coord)
def test_a_knot_window_places_a_threat_over_its_times_as_the_whole_track_does(case, duration,
                                                                             x0, y0) -> None:
    threat, t0 = case
    t1 = t0 + duration
    table = ThreatTable.from_threats([threat])
    knot_start, knots, params = table.arrays()
    scan, stop = knot_scan_start(0, t0, knot_start, knots), knot_window_end(0, t1, knot_start,
                                                                            knots)
    window = (np.array([0, stop - scan]), knots[scan:stop].copy(), params)
    inside = knots[:, 0][(knots[:, 0] >= t0) & (knots[:, 0] <= t1)]
    for t in [t0, t1, *np.linspace(t0, t1, 7), *inside]:
        assert threat_position(0, t, *window) == threat_position(0, t, knot_start, knots, params)
    move = (x0, y0, 0.0, t0, x0 + 1.0, y0 - 2.0, 0.0, t1, 0)
    assert segment_min_distance(*move, *window) == segment_min_distance(*move, *table.arrays())
