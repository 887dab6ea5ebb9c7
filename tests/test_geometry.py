"""Frames (eq. 1) and segment distances against independent computations."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from uavplan.model.scenario import MapBounds
from uavplan.world.geometry import AlignedFrame, turn_angles
from uavplan.world.validity.obstacles import StaticObstacles

coord = st.floats(-1e3, 1e3, allow_nan=False)
point = st.tuples(coord, coord)


@given(point, point, st.lists(point, min_size=1, max_size=20))
def test_frame_round_trip_is_identity(start, goal, points) -> None:
    frame = AlignedFrame.from_endpoints(start, goal)
    p = np.array(points)
    np.testing.assert_allclose(frame.to_map(frame.to_aligned(p)), p, atol=1e-9)


@given(point, point)
def test_start_maps_to_origin_and_goal_to_sd_on_the_x_axis(start, goal) -> None:
    frame = AlignedFrame.from_endpoints(start, goal)
    np.testing.assert_allclose(frame.to_aligned(start), [0.0, 0.0], atol=1e-9)
    np.testing.assert_allclose(frame.to_aligned(goal), [math.dist(start, goal), 0.0], atol=1e-9)


def test_eq1_by_hand() -> None:
    # S = (1, 2), D = (1, 5): θ = 90°, so R(θ) = [[0, 1], [-1, 0]] and (3, 2) -> (0, -2).
    frame = AlignedFrame.from_endpoints((1.0, 2.0), (1.0, 5.0))
    np.testing.assert_allclose(frame.to_aligned([3.0, 2.0]), [0.0, -2.0], atol=1e-12)
    np.testing.assert_allclose(frame.rotate_to_aligned([0.0, 1.0]), [1.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(frame.rotation, [[0.0, 1.0], [-1.0, 0.0]], atol=1e-12)


@settings(max_examples=200, deadline=None)  # the first call may compile the kernel
@given(point, point, point)
def test_segment_circle_clearance_matches_dense_sampling(a, b, c) -> None:
    """The exact segment–circle test of docs/model.md §3: a circle of radius 0 at c is cleared by
    the segment's distance to c."""
    s = np.linspace(0.0, 1.0, 20001)[:, None]
    sampled = np.linalg.norm(np.array(a) + s * (np.array(b) - np.array(a)) - np.array(c),
                             axis=1).min()
    bounds = MapBounds(xmin=-1e4, xmax=1e4, ymin=-1e4, ymax=1e4)
    circle = StaticObstacles(bounds, np.array([c], dtype=float), np.zeros(1))
    exact = float(circle.segment_circle_clearance(np.array([a]), np.array([b]))[0])
    step = math.dist(a, b) / 20000
    assert exact <= sampled + 1e-9
    assert sampled - exact <= step + 1e-9


def test_turn_angles_by_hand() -> None:
    angles = np.degrees(turn_angles(np.array([[0, 0], [1, 0], [1, 0], [2, 1], [2, 2]])))
    np.testing.assert_allclose(angles, [45.0, 45.0])


@settings(max_examples=100, deadline=None)  # the first call may compile the kernel
@given(st.integers(min_value=0, max_value=2**32 - 1),
       st.sampled_from([0.0, 0.05, 0.5]))
def test_the_windowed_circle_test_decides_as_the_exact_clearance(seed: int, margin: float
                                                                 ) -> None:
    """``segments_clear_of_circles`` (only the circles near each segment) says what
    ``segment_circle_clearance > margin`` (the exact minimum over every circle) says, on random
    circles of unequal radii and random short and long segments, some grazing a rim."""
    rng = np.random.default_rng(seed)
    centers = rng.uniform(0.0, 20.0, (30, 2))
    radii = rng.uniform(0.1, 3.0, 30)
    a = rng.uniform(0.0, 20.0, (400, 2))
    b = a + rng.normal(0.0, rng.choice([0.3, 4.0]), (400, 2))
    rim = centers[0] + np.array([radii[0] + margin, 0.0])  # margin from the first rim
    a, b = np.vstack([a, rim]), np.vstack([b, rim + np.array([0.0, 1.0])])
    circles = StaticObstacles(MapBounds(xmin=0.0, xmax=20.0, ymin=0.0, ymax=20.0), centers,
                              radii)
    exact = circles.segment_circle_clearance(a, b) > margin
    assert np.array_equal(circles.segments_clear_of_circles(a, b, margin), exact)
    assert np.array_equal(circles.segments_clear_of_circles(a, a, margin),
                          circles.circle_clearance(a) > margin)
