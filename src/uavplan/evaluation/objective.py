"""The values of a scenario's objective terms on a path (:mod:`uavplan.model.objective`), for
the one evaluator: each term is one function of the path's points and times, and the same
number whichever planner produced the path. The angle terms follow Phung & Ha's SPSO
(``MyCost.m``, J4): angles in degrees at each interior waypoint, the turn between the
horizontal projections of the moves before and after it, a zero-length projection replaced by
the nearest non-zero one on its side.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from uavplan.model.objective import (
    TERM_KINDS,
    AltitudeDeviationTerm,
    ClimbAngleChangeTerm,
    DangerBandTerm,
    EnergyTerm,
    Objective,
    ObjectiveTerm,
    TurnTerm,
)
from uavplan.world.core import Problem
from uavplan.world.geometry import SAMPLE_FRACTIONS, in_space, same_everywhere_atan2

__all__ = ["ANGLE_TIE_DEG", "PathBounds", "PathScores", "hover_seconds", "objective_bound",
           "objective_values", "weighted_total"]

#: An angle within this many degrees of a term's threshold counts as at it (not over): a
#: lattice turns by exactly 45° or 90°, which ``arctan2`` may return a last bit above on another
#: CPU's SIMD path (docs/model.md, "Same answer on every machine").
ANGLE_TIE_DEG = 1e-9


@dataclass(frozen=True)
class PathScores:
    """What the terms are computed from: a path in its problem's coordinates (rows of
    [x, y] or [x, y, z]), its times and subpath lengths, the paper's two costs and the
    seconds it hovers."""

    problem: Problem
    points: np.ndarray
    times: np.ndarray
    lengths: np.ndarray
    threat: float
    fuel: float
    #: Seconds spent hovering (:func:`hover_seconds`).
    hover: float

    @property
    def ascent(self) -> float:
        """Total climb (m): 0 on a plane."""
        return float(np.maximum(0.0, np.diff(in_space(self.points)[:, 2])).sum())


def hover_seconds(lengths: np.ndarray, times: np.ndarray) -> float:
    """Seconds spent on subpaths of length 0: the waits of a UAV that can hover."""
    return float(np.diff(times)[lengths == 0.0].sum())


@dataclass(frozen=True)
class PathBounds:
    """What bounds every term on a family of feasible paths: their longest length, how many
    interior waypoints they have, the largest threat and fuel costs, the longest flight time,
    the static threats' count, and the range of heights above the sea and above the ground
    their points can have."""

    longest: float
    interior: int
    threat: float
    fuel: float
    duration: float
    static_threats: int
    sea_heights: tuple[float, float]
    ground_heights: tuple[float, float]


def objective_bound(objective: Objective, bounds: PathBounds) -> float:
    """An upper bound of the objective on any feasible path of the family: Σ weight · each
    term's largest value (a danger band is at most its value per threat and subpath, an angle
    change at most 180° per interior waypoint)."""
    total = 0.0
    for term in objective.terms:
        total += term.weight * _term_bound(term, bounds)
    return total


def _term_bound(term: ObjectiveTerm, b: PathBounds) -> float:
    """The largest value ``term`` takes on a path of the family ``b``."""
    if term.term == "altitude_deviation":
        low, high = b.ground_heights if term.above == "ground" else b.sea_heights
        worst = max(abs(high - term.reference), abs(low - term.reference))
        return worst * (b.interior if term.per == "node" else b.longest)
    if term.term == "danger_band":
        return term.value * b.static_threats * (b.interior + 1)
    if term.term == "energy":
        return (term.per_metre + term.per_metre_climbed) * b.longest
    if term.term in ("turn", "climb_angle_change"):
        return 180.0 * b.interior
    return {"threat": b.threat, "fuel": b.fuel, "length": b.longest, "climb": b.longest,
            "time": b.duration, "hover": b.duration}[term.term]


def objective_values(objective: Objective, scores: PathScores) -> dict[str, float]:
    """Each term's value (unweighted), by its label, in the order the objective lists them."""
    return {term.label: _TERMS[term.term](term, scores) for term in objective.terms}


def weighted_total(objective: Objective, values: dict[str, float]) -> float:
    """Σ weight · value: the objective's total cost."""
    return float(sum(term.weight * values[term.label] for term in objective.terms))


def _altitude_deviation(term: AltitudeDeviationTerm, scores: PathScores) -> float:
    """|h − reference| over the interior waypoints, or along the path by eq. 9's five-point
    rule, h above the ground or the sea."""
    points = scores.points
    if term.per == "node":
        interior = points[1:-1]
        return float(np.abs(_height(term, scores, interior) - term.reference).sum())
    a, b = points[:-1], points[1:]
    total = 0.0
    for s in SAMPLE_FRACTIONS:
        total += float((scores.lengths * np.abs(
            _height(term, scores, a + s * (b - a)) - term.reference)).sum())
    return float(total / len(SAMPLE_FRACTIONS))


def _height(term: AltitudeDeviationTerm, scores: PathScores, points: np.ndarray) -> np.ndarray:
    """The points' heights above the sea (z) or the ground (z less the terrain under them)."""
    if term.above == "sea":
        return points[:, 2]
    terrain = scores.problem.validity.terrain
    assert terrain is not None  # the scenario checks it
    return points[:, 2] - terrain.height_at(points[:, 0], points[:, 1])


def _danger_band(term: DangerBandTerm, scores: PathScores) -> float:
    """Σ over static threats and subpaths of value · (1 − gap / width) inside the band, gap the
    horizontal distance from the subpath to the threat's rim (radius plus uav.radius), taken
    as 0 for a subpath that passes over or under a threat of limited height (so a term is at
    most ``value``)."""
    obstacles = scores.problem.obstacles
    if not len(obstacles.centers):
        return 0.0
    a, b = scores.points[:-1, :2], scores.points[1:, :2]
    distance = _segment_point_distances(a, b, obstacles.centers)
    gap = np.maximum(distance - obstacles.radii[None, :], 0.0)
    inside = gap <= term.width
    return float((term.value * (1.0 - gap[inside] / term.width)).sum())


def _segment_point_distances(a: np.ndarray, b: np.ndarray, centers: np.ndarray) -> np.ndarray:
    """(segments, points) distances from each point to each segment [a, b] in the plane."""
    ab = (b - a)[:, None, :]
    ac = centers[None, :, :] - a[:, None, :]
    squared = np.sum(ab * ab, axis=2)
    moving = squared > 0
    along = np.where(moving, np.sum(ac * ab, axis=2) / np.where(moving, squared, 1.0), 0.0)
    nearest = ab * np.clip(along, 0.0, 1.0)[:, :, None]
    return np.linalg.norm(ac - nearest, axis=2)


def _turn(term: TurnTerm, scores: PathScores) -> float:
    """Heading changes (degrees) between horizontal projections, over the threshold."""
    before, after = _projections(scores.points)
    cross = before[:, 0] * after[:, 1] - before[:, 1] * after[:, 0]
    dot = np.sum(before * after, axis=1)
    return _over_threshold(np.degrees(same_everywhere_atan2(np.abs(cross), dot)), term)


def _climb_angle_change(term: ClimbAngleChangeTerm, scores: PathScores) -> float:
    """Changes of the climb angle (degrees) at each interior waypoint, over the threshold:
    the climb of each move is atan2(Δz, the length of its horizontal projection), as SPSO
    takes it (a zero projection replaced as for the turn); 0 on a plane."""
    points = in_space(scores.points)
    before, after = _projections(points)
    rise = np.diff(points[:, 2])
    climb_in = np.degrees(same_everywhere_atan2(rise[:-1], np.linalg.norm(before, axis=1)))
    climb_out = np.degrees(same_everywhere_atan2(rise[1:], np.linalg.norm(after, axis=1)))
    return _over_threshold(np.abs(climb_out - climb_in), term)


def _projections(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For each interior waypoint, the horizontal projections of the move into it and out of
    it; a move with a zero projection is replaced by the nearest earlier (into) or later (out
    of) move with a non-zero one, and stays zero when there is none."""
    steps = np.diff(points[:, :2], axis=0)
    moving = np.flatnonzero((steps != 0.0).any(axis=1))
    count = len(steps)
    last_before = np.full(count, -1)
    first_after = np.full(count, -1)
    if len(moving):
        index = np.searchsorted(moving, np.arange(count), side="right") - 1
        last_before = np.where(index >= 0, moving[np.maximum(index, 0)], -1)
        index = np.searchsorted(moving, np.arange(count), side="left")
        first_after = np.where(index < len(moving), moving[np.minimum(index, len(moving) - 1)],
                               -1)
    padded = np.vstack([steps, np.zeros((1, 2))])  # index −1: the zero vector
    return padded[last_before[:-1]], padded[first_after[1:]]


def _over_threshold(angles: np.ndarray, term: TurnTerm | ClimbAngleChangeTerm) -> float:
    """The angles above the term's threshold (by more than :data:`ANGLE_TIE_DEG`), summed
    whole or by their excess."""
    over = angles[angles > term.threshold_deg + ANGLE_TIE_DEG]
    if term.excess:
        over = over - term.threshold_deg
    return float(over.sum())


def _energy(term: EnergyTerm, scores: PathScores) -> float:
    """per_metre · L + per_metre_climbed · ascent."""
    return float(term.per_metre * scores.lengths.sum() + term.per_metre_climbed * scores.ascent)


_TERMS: dict[str, Callable[..., float]] = {
    "threat": lambda term, scores: scores.threat,
    "fuel": lambda term, scores: scores.fuel,
    "length": lambda term, scores: float(scores.lengths.sum()),
    "climb": lambda term, scores: scores.ascent,
    "time": lambda term, scores: float(scores.times[-1] - scores.times[0]),
    "hover": lambda term, scores: scores.hover,
    "energy": _energy,
    "altitude_deviation": _altitude_deviation,
    "danger_band": _danger_band,
    "turn": _turn,
    "climb_angle_change": _climb_angle_change,
}
assert tuple(_TERMS) == TERM_KINDS  # one function per kind the model accepts
