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


@settings(max_examples=200)
@given(point, point, point)
def test_segment_circle_clearance_matches_dense_sampling(a, b, c) -> None:
    """The exact segment–circle test of MODEL.md §3: a circle of radius 0 at c is cleared by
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
