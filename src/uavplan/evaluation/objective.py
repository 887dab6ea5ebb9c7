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
    CORNER_KINDS,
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
from uavplan.world.portable import portable_hypot

__all__ = ["ANGLE_TIE_DEG", "PathBounds", "PathScores", "PiecewiseCost", "hover_seconds",
           "objective_bound", "objective_values", "weighted_total"]

#: An angle within this many degrees of a term's threshold counts as at it (not over): a
#: lattice turns by exactly 45° or 90°, which ``arctan2`` may return a last bit above on another
#: CPU's SIMD path (docs/model.md, "Same answer on every machine").
ANGLE_TIE_DEG = 1e-9
#: A horizontal step shorter than this (m) has no projection for the corner terms: the
#: connector straight up from a start between altitude levels keeps a last-bit offset when the
#: path is moved back to map coordinates, which must not turn the path.
FLAT_STEP = 1e-9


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
        return float(_deviations(term, scores.problem, points[1:-1]).sum())
    samples = _deviation_samples(term, scores.problem, points[:-1], points[1:], scores.lengths)
    total = 0.0
    for sample in samples:
        total += float(sample.sum())
    return float(total / len(SAMPLE_FRACTIONS))


def _deviations(term: AltitudeDeviationTerm, problem: Problem, points: np.ndarray
                ) -> np.ndarray:
    """|h − reference| at each point."""
    return np.abs(_height(term, problem, points) - term.reference)


def _deviation_samples(term: AltitudeDeviationTerm, problem: Problem, a: np.ndarray,
                       b: np.ndarray, lengths: np.ndarray) -> np.ndarray:
    """(samples, subpaths): L · |h − reference| at eq. 9's five sample points of each
    subpath [a, b]."""
    return np.array([lengths * _deviations(term, problem, a + s * (b - a))
                     for s in SAMPLE_FRACTIONS])


def _height(term: AltitudeDeviationTerm, problem: Problem, points: np.ndarray) -> np.ndarray:
    """The points' heights above the sea (z) or the ground (z less the terrain under them)."""
    if term.above == "sea":
        return points[:, 2]
    terrain = problem.validity.terrain
    assert terrain is not None  # the scenario checks it
    return points[:, 2] - terrain.height_at(points[:, 0], points[:, 1])


def _danger_band(term: DangerBandTerm, scores: PathScores) -> float:
    """Σ over static threats and subpaths of value · (1 − gap / width) inside the band, gap the
    horizontal distance from the subpath to the threat's rim (radius plus uav.radius), taken
    as 0 for a subpath that passes over or under a threat of limited height (so a term is at
    most ``value``)."""
    if not len(scores.problem.obstacles.centers):
        return 0.0
    gap = _rim_gaps(scores.problem, scores.points[:-1], scores.points[1:])
    inside = gap <= term.width
    return float(_band_values(term, gap[inside]).sum())


def _rim_gaps(problem: Problem, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(subpaths, static threats): the horizontal gap from each subpath [a, b] to each
    threat's rim (radius plus uav.radius), 0 where it reaches the rim."""
    obstacles = problem.obstacles
    distance = _segment_point_distances(a[:, :2], b[:, :2], obstacles.centers)
    return np.maximum(distance - obstacles.radii[None, :], 0.0)


def _band_charges(term: DangerBandTerm, problem: Problem, a: np.ndarray, b: np.ndarray
                  ) -> np.ndarray:
    """Each subpath's charge by the band, Σ over static threats of value · (1 − gap / width)
    inside it, computed for the subpaths that :func:`_may_reach_rims` keeps (every other one
    is charged exactly 0): a lattice has millions of moves, few of them near a threat."""
    charges = np.zeros(len(a))
    near = np.flatnonzero(_may_reach_rims(problem, a, b, term.width))
    if len(near):
        gap = _rim_gaps(problem, a[near], b[near])
        charges[near] = np.where(gap <= term.width, _band_values(term, gap), 0.0).sum(axis=1)
    return charges


def _may_reach_rims(problem: Problem, a: np.ndarray, b: np.ndarray, width: float
                    ) -> np.ndarray:
    """Whether each subpath [a, b] may come within ``width`` of a static threat's rim: its
    horizontal bounding box, grown by the rim's radius plus ``width`` (and a billionth of that
    plus 1e-9 m, against rounding), holds the threat's centre. A subpath for which no box
    does is farther than that from every rim."""
    obstacles = problem.obstacles
    x_low, x_high = np.minimum(a[:, 0], b[:, 0]), np.maximum(a[:, 0], b[:, 0])
    y_low, y_high = np.minimum(a[:, 1], b[:, 1]), np.maximum(a[:, 1], b[:, 1])
    near = np.zeros(len(a), dtype=bool)
    for (x, y), radius in zip(obstacles.centers, obstacles.radii, strict=True):
        reach = (radius + width) * (1 + 1e-9) + 1e-9
        near |= (x_low - reach <= x) & (x <= x_high + reach) & (y_low - reach <= y) & (
            y <= y_high + reach)
    return near


def _band_values(term: DangerBandTerm, gap: np.ndarray) -> np.ndarray:
    """value · (1 − gap / width): the band's charge at a gap inside it."""
    return term.value * (1.0 - gap / term.width)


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
    return _over_threshold(_turn_degrees(*_projections(scores.points)), term)


def _turn_degrees(before: np.ndarray, after: np.ndarray) -> np.ndarray:
    """The heading change (degrees) from each horizontal move ``before`` to ``after``."""
    cross = before[:, 0] * after[:, 1] - before[:, 1] * after[:, 0]
    dot = np.sum(before * after, axis=1)
    return np.degrees(same_everywhere_atan2(np.abs(cross), dot))


def _climb_angle_change(term: ClimbAngleChangeTerm, scores: PathScores) -> float:
    """Changes of the climb angle (degrees) at each interior waypoint, over the threshold:
    the climb of each move is atan2(Δz, the length of its horizontal projection), as SPSO
    takes it (a zero projection replaced as for the turn); 0 on a plane."""
    points = in_space(scores.points)
    rise = np.diff(points[:, 2])
    return _over_threshold(_climb_change_degrees(*_projections(points), rise[:-1], rise[1:]),
                           term)


def _climb_change_degrees(before: np.ndarray, after: np.ndarray, rise_in: np.ndarray,
                          rise_out: np.ndarray) -> np.ndarray:
    """|climb out − climb in| (degrees), each climb atan2(rise, horizontal move length)."""
    climb_in = np.degrees(same_everywhere_atan2(rise_in, np.linalg.norm(before, axis=1)))
    climb_out = np.degrees(same_everywhere_atan2(rise_out, np.linalg.norm(after, axis=1)))
    return np.abs(climb_out - climb_in)


def _projections(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For each interior waypoint, the horizontal projections of the move into it and out of
    it; a move with no projection (shorter than :data:`FLAT_STEP`) is replaced by the nearest
    earlier (into) or later (out of) move with one, and is zero when there is none."""
    steps = np.diff(points[:, :2], axis=0)
    moving = np.flatnonzero(portable_hypot(steps[:, 0], steps[:, 1]) > FLAT_STEP)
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
    return float(_charged_angles(angles, term)[_over(angles, term)].sum())


def _over(angles: np.ndarray, term: TurnTerm | ClimbAngleChangeTerm) -> np.ndarray:
    """True for the angles a term charges: above its threshold by more than
    :data:`ANGLE_TIE_DEG`."""
    return angles > term.threshold_deg + ANGLE_TIE_DEG


def _charged_angles(angles: np.ndarray, term: TurnTerm | ClimbAngleChangeTerm) -> np.ndarray:
    """What each angle adds where it is charged: itself, or with ``excess`` the part above
    the threshold."""
    return angles - term.threshold_deg if term.excess else angles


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


@dataclass(frozen=True)
class PiecewiseCost:
    """A problem's cost split into what each subpath, each interior waypoint and each corner
    (a waypoint between two moves) adds, so that a search over waypoints can add it up: for a
    path flown at uav.speed without waits, on a problem without mobile threats (whose cost
    and clearance depend on when a subpath is flown), the sum over its pieces is the
    evaluator's total cost up to rounding. Each piece is computed by the term functions the
    evaluator uses; the path's corners must have non-zero horizontal moves on both sides.
    With ``kinds``, only the objective's terms of those kinds are added up (and the paper's
    cost of a scenario without an objective not at all)."""

    problem: Problem
    kinds: tuple[str, ...] | None = None

    def __post_init__(self) -> None:
        objective = self.problem.scenario.objective
        timed = (objective is None and self.kinds is None) or any(
            t.term == "threat" and t.weight > 0 for t in self._terms)
        if self.problem.threats.count and timed:
            raise ValueError("the cost of a problem with mobile threats depends on when each "
                             "subpath is flown: it has no piecewise form")

    @property
    def _terms(self) -> tuple[ObjectiveTerm, ...]:
        objective = self.problem.scenario.objective
        terms = () if objective is None else tuple(objective.terms)
        return tuple(t for t in terms if self.kinds is None or t.term in self.kinds)

    @property
    def has_corners(self) -> bool:
        """True when some weighted term charges corners (a turn or a climb-angle change)."""
        return any(t.term in CORNER_KINDS and t.weight > 0 for t in self._terms)

    def subpaths(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """What each straight subpath a_i → b_i adds (for the paper's cost, I_F: eq. 10)."""
        a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        lengths = np.linalg.norm(b - a, axis=1)
        rise = np.maximum(0.0, in_space(b)[:, 2] - in_space(a)[:, 2])
        scenario = self.problem.scenario
        fuel = scenario.costs.fuel_weight * (lengths + scenario.climb_weight * rise)
        if scenario.objective is None:
            return fuel if self.kinds is None else np.zeros(len(a))
        total = np.zeros(len(a))
        for term in self._terms:
            total += term.weight * self._subpath_term(term, a, b, lengths, rise, fuel)
        return total

    def _subpath_term(self, term: ObjectiveTerm, a: np.ndarray, b: np.ndarray,
                      lengths: np.ndarray, rise: np.ndarray, fuel: np.ndarray) -> np.ndarray:
        """One term's value on each subpath (0 for a term of waypoints or corners)."""
        kind = term.term
        if kind == "altitude_deviation":
            if term.per == "node":
                return np.zeros(len(a))
            samples = _deviation_samples(term, self.problem, a, b, lengths)
            return samples.sum(axis=0) / len(SAMPLE_FRACTIONS)
        if kind == "danger_band":
            return _band_charges(term, self.problem, a, b)
        if kind == "energy":
            return term.per_metre * lengths + term.per_metre_climbed * rise
        if kind == "fuel":
            return fuel
        if kind == "length":
            return lengths
        if kind == "climb":
            return rise
        if kind == "time":
            return lengths / self.problem.scenario.uav.speed
        return np.zeros(len(a))  # threat (no mobile threats), hover (no waits), corner terms

    def nodes(self, points: np.ndarray) -> np.ndarray:
        """What each point adds as an interior waypoint (an altitude deviation per node)."""
        points = np.asarray(points, dtype=float)
        total = np.zeros(len(points))
        for term in self._terms:
            if term.term == "altitude_deviation" and term.per == "node":
                total += term.weight * _deviations(term, self.problem, points)
        return total

    def corners(self, a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
        """What each corner a_i → b_i → c_i adds at b_i (turn and climb-angle terms)."""
        a, b, c = (in_space(np.asarray(p, dtype=float)) for p in (a, b, c))
        before, after = b[:, :2] - a[:, :2], c[:, :2] - b[:, :2]
        total = np.zeros(len(a))
        for term in self._terms:
            if term.term not in CORNER_KINDS or term.weight == 0:
                continue
            angles = (_turn_degrees(before, after) if term.term == "turn" else
                      _climb_change_degrees(before, after, b[:, 2] - a[:, 2], c[:, 2] - b[:, 2]))
            total += term.weight * np.where(_over(angles, term), _charged_angles(angles, term),
                                            0.0)
        return total
