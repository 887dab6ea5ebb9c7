"""The APF (eqs. 2–5, 16–21): forces are the negative gradients of the potentials."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from uavplan.model.scenario import MobileThreat
from uavplan.world.potential import (
    attractive_force,
    attractive_potential,
    mobile_cost,
    mobile_field,
    repulsive_force,
    repulsive_potential,
)
from uavplan.world.threats import ThreatTable

CENTERS = np.array([[2.0, 3.0], [6.0, 1.0]])
RADII = np.array([1.0, 0.5])
INFLUENCE = np.array([2.0, 1.5])


def _numeric_gradient(f, X: np.ndarray, h: float = 1e-6) -> np.ndarray:
    grad = np.zeros(2)
    for i in range(2):
        e = np.zeros(2)
        e[i] = h
        grad[i] = (f(X + e) - f(X - e)) / (2 * h)
    return grad


coord = st.floats(-5, 10, allow_nan=False)


@given(coord, coord)
def test_attractive_force_is_minus_gradient(x, y) -> None:
    X, goal = np.array([x, y]), np.array([4.0, -1.0])
    grad = _numeric_gradient(lambda p: attractive_potential(p, goal, k_a=1.7), X)
    np.testing.assert_allclose(attractive_force(X, goal, k_a=1.7), -grad, rtol=1e-5, atol=1e-6)


@given(coord, coord)
def test_repulsive_force_is_minus_gradient(x, y) -> None:
    X = np.array([x, y])
    rho = np.linalg.norm(X - CENTERS, axis=1) - RADII
    if np.any(np.abs(rho) < 1e-3) or np.any(np.abs(rho - INFLUENCE) < 1e-3):
        return  # the gradient is not defined on the rim or the influence boundary
    if np.any(rho <= 0):
        assert np.isinf(repulsive_potential(X, CENTERS, RADII, INFLUENCE))
        return
    grad = _numeric_gradient(lambda p: repulsive_potential(p, CENTERS, RADII, INFLUENCE, 2.0), X)
    np.testing.assert_allclose(repulsive_force(X, CENTERS, RADII, INFLUENCE, 2.0), -grad,
                               rtol=1e-4, atol=1e-6)


def test_repulsive_potential_by_hand() -> None:
    # ρ = |(2, 4.5) − (2, 3)| − 1 = 0.5 inside R_s = 2: U = ½·2·(1/0.5 − 1/2)² = 2.25.
    value = repulsive_potential(np.array([2.0, 4.5]), CENTERS[:1], RADII[:1], INFLUENCE[:1], 2.0)
    assert value == 2.25


def test_mobile_field_by_hand_eqs_2_to_5() -> None:
    threats = ThreatTable.from_threats([
        MobileThreat(center=(0.0, 0.0), velocity=(1.0, 0.0), radius=5.0, weight=2.0),
        MobileThreat(center=(4.0, 3.0), velocity=(0.0, 0.0), radius=5.0),
    ])
    # At t = 1 threat 0 is at (1, 0). X = (1, 3): c_0 = 2·(0, 3)/27 = (0, 2/9);
    # c_1 = (−3, 0)/27 = (−1/9, 0); |Σ c| = √(4/81 + 1/81) = √5 / 9 (eq. 5).
    X = np.array([1.0, 3.0])
    np.testing.assert_allclose(mobile_field(X, 1.0, threats), [-1 / 9, 2 / 9])
    np.testing.assert_allclose(mobile_cost(X, 1.0, threats), np.sqrt(5) / 9)
    assert mobile_cost(np.array([20.0, 20.0]), 1.0, threats) == 0.0


@pytest.mark.parametrize("offset", [0.0, 1e-300, 1e-9, 0.2, 0.5])
def test_the_mobile_cost_within_the_floor_is_t_over_d_min_squared_at_the_centre_too(
        offset: float) -> None:
    """Within d_min = max(core, 0.1 R) of a threat's centre c_mob is T / d_min² (the floor
    of eq. 9, docs/model.md §6), the centre included, where the field has no direction."""
    threats = ThreatTable.from_threats([MobileThreat(center=(3.0, 4.0), radius=5.0,
                                                     weight=2.0)])
    assert mobile_cost(np.array([3.0 + offset, 4.0]), 0.0, threats) == pytest.approx(
        2.0 / 0.5**2, rel=1e-15)


def test_the_field_at_a_threat_centre_adds_to_the_others_along_x() -> None:
    """At one threat's centre its T / d_min² is taken along x and summed with the others'."""
    threats = ThreatTable.from_threats([
        MobileThreat(center=(0.0, 0.0), radius=5.0),  # d_min 0.5: 4 along x
        MobileThreat(center=(0.0, 3.0), radius=5.0),  # (0, −3) / 27
    ])
    np.testing.assert_allclose(mobile_field(np.array([0.0, 0.0]), 0.0, threats),
                               [4.0, -1 / 9], rtol=1e-15)


def test_repulsive_potential_over_many_points_equals_the_sum_over_every_threat() -> None:
    rng = np.random.default_rng(0)
    X = rng.uniform(0, 30, (5000, 2))
    centers, radii = rng.uniform(0, 30, (25, 2)), rng.uniform(0.5, 3, 25)
    influence = np.where(rng.random(25) < 0.2, 0.0, rng.uniform(0.5, 2, 25))
    rho = np.linalg.norm(X[:, None, :] - centers, axis=-1) - radii  # eq. 20, every pair
    with np.errstate(divide="ignore"):
        term = 0.5 * (1 / rho - 1 / np.where(influence > 0, influence, np.inf)) ** 2
    expected = np.where(rho <= 0, np.inf, np.where(rho <= influence, term, 0.0)).sum(axis=1)
    got = repulsive_potential(X, centers, radii, influence)
    np.testing.assert_array_equal(np.isinf(got), np.isinf(expected))
    finite = np.isfinite(expected)
    np.testing.assert_allclose(got[finite], expected[finite], rtol=1e-12)
    assert (got[finite] > 0).sum() > 100  # many points feel some threat
