"""Mobile-threat motion (docs/model.md §4) as flat arrays and compiled scalar functions.

Every mobile threat is stored as a list of knots ``(t, x, y)`` with a velocity before the first
knot and after the last one. A constant-velocity threat (the paper's §3.1 model) is one knot at
t = 0 with its velocity on both sides; a ``trajectory`` is its knots with zero velocity outside
them (held at its ends). Between knots motion is linear, so the minimum distance between the UAV
flying a straight move and a threat has a closed form on each piece.

The ``@njit`` functions take a :class:`ThreatTable`'s arrays so that the planners' kernels call
exactly the code the evaluator uses.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from uavplan.jit import njit, step_kernel
from uavplan.model.scenario import MobileThreat, Scenario
from uavplan.world.portable import portable_hypot, scalar_hypot

__all__ = [
    "P_CORE",
    "P_HAS_Z",
    "P_RADIUS",
    "P_RATE",
    "P_WEIGHT",
    "SCANNED_KNOTS",
    "ThreatTable",
    "active_radius",
    "farther_than",
    "first_core_entered",
    "first_knot_after",
    "flight_threat",
    "height_offset",
    "knot_scan_start",
    "knot_window_end",
    "last_knot_before",
    "mobile_clearance",
    "norm3",
    "origin_segment_closest",
    "origin_segment_distance",
    "segment_comes_within",
    "segment_min_distance",
    "threat_position",
    "threat_position_from",
    "threat_radius",
    "threat_speeds",
]

(P_RADIUS, P_RATE, P_CORE, P_WEIGHT, P_VBX, P_VBY, P_VAX, P_VAY, P_VBZ, P_VAZ,
 P_HAS_Z, P_FROM, P_UNTIL) = range(13)


@dataclass(frozen=True)
class ThreatTable:
    """Mobile threats as arrays for compiled code.

    Attributes
    ----------
    knot_start : (n + 1,) int64 — threat k's knots are rows ``knot_start[k]:knot_start[k+1]``
    knots : (K, 4) float64 — ``t, x, y, z`` per knot, times increasing within a threat
    params : (n, 13) float64 — radius, radius_rate, core_radius, weight, velocity before the
        first knot (x, y), velocity after the last knot (x, y), the vertical velocities
        before and after, 1 for a threat with a height (a sphere: distances in 3-D) or 0
        for a vertical column (z 0, distances horizontal: the 2-D meaning), and the times
        from and until which the threat is in the airspace (−inf and inf unless ``active``
        says otherwise: outside them it neither costs nor blocks)
    """

    knot_start: np.ndarray
    knots: np.ndarray
    params: np.ndarray

    @property
    def count(self) -> int:
        """Number of mobile threats."""
        return len(self.params)

    @classmethod
    def from_threats(cls, threats: list[MobileThreat]) -> ThreatTable:
        """Flatten scenario threats into arrays."""
        starts = [0]
        knots: list[list[float]] = []
        params = []
        for threat in threats:
            if threat.trajectory is not None:
                knots.extend([[*p, 0.0][:4] for p in threat.trajectory])
                before = after = (0.0, 0.0, 0.0)
            else:
                assert threat.center is not None
                knots.append([0.0, *threat.center, 0.0][:4])
                before = after = (*(threat.velocity or (0.0, 0.0)), 0.0)[:3]
            starts.append(len(knots))
            params.append([threat.radius, threat.radius_rate, threat.core_radius, threat.weight,
                           before[0], before[1], after[0], after[1], before[2], after[2],
                           float(threat.has_z), *(threat.active or (-math.inf, math.inf))])
        return cls(np.asarray(starts, dtype=np.int64),
                   np.asarray(knots, dtype=np.float64).reshape(-1, 4),
                   np.asarray(params, dtype=np.float64).reshape(-1, 13))

    @classmethod
    def from_scenario(cls, scenario: Scenario) -> ThreatTable:
        """The scenario's mobile threats as arrays."""
        return cls.from_threats(scenario.mobile_threats)

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The three arrays in the order the compiled functions take them."""
        return self.knot_start, self.knots, self.params

    def positions(self, t: float | np.ndarray) -> np.ndarray:
        """Horizontal positions of every threat at time(s) ``t``: shape ``t.shape + (n, 2)``."""
        return self.positions_3d(t)[..., :2]

    def positions_3d(self, t: float | np.ndarray) -> np.ndarray:
        """Positions (x, y, z) of every threat at time(s) ``t``, z 0 for a column: shape
        ``t.shape + (n, 3)``."""
        times = np.atleast_1d(np.asarray(t, dtype=float))
        out = _positions_many(times.ravel(), *self.arrays())
        return out.reshape((*np.shape(t), self.count, 3))

    def offsets_from(self, t: float, point: np.ndarray | tuple[float, ...]) -> np.ndarray:
        """(n, 3): each threat's position at ``t`` less ``point`` ([x, y] or [x, y, z]), with
        no vertical part for a column: the vector whose norm is the distance to the threat."""
        offsets = self.positions_3d(t) - np.append(np.asarray(point, dtype=float), 0.0)[:3]
        offsets[:, 2] *= self.has_height
        return offsets

    @property
    def has_height(self) -> np.ndarray:
        """(n,) bool: the threats with a height (spheres), the others being columns."""
        return self.params[:, P_HAS_Z] > 0.0

    def radii(self, t: float | np.ndarray) -> np.ndarray:
        """Influence radii R_k(t) = max(0, R_k + radius_rate · t), 0 for a threat not in the
        airspace at t: shape ``t.shape + (n,)``."""
        times = np.asarray(t, dtype=float)[..., None]
        radii = np.maximum(0.0, self.params[:, P_RADIUS] + self.params[:, P_RATE] * times)
        return np.where(self.active_at(t), radii, 0.0)

    def active_at(self, t: float | np.ndarray) -> np.ndarray:
        """Whether each threat is in the airspace at time(s) ``t``: shape ``t.shape + (n,)``."""
        times = np.asarray(t, dtype=float)[..., None]
        return (self.params[:, P_FROM] <= times) & (times <= self.params[:, P_UNTIL])


def flight_threat(waypoints: np.ndarray, times: np.ndarray, core_radius: float
                  ) -> MobileThreat:
    """A vehicle flying ``waypoints`` at ``times`` (a path in map coordinates) as a mobile
    threat whose core is ``core_radius`` and whose influence costs nothing (weight 0). It is
    in the airspace from its first time to its last (a fleet's vehicle takes off at its start
    and leaves on arrival); a 3-D flight is a sphere. A waypoint at the same time as the one
    before it adds nothing to the motion and is left out (knot times increase strictly)."""
    keep = np.concatenate([[True], np.diff(times) > 0])
    knots = tuple((float(t), *map(float, p))
                  for t, p in zip(times[keep], waypoints[keep], strict=True))
    return MobileThreat.model_construct(
        trajectory=knots, radius=core_radius, core_radius=core_radius, weight=0.0,
        active=(float(times[0]), float(times[-1])))


#: Knot counts up to which a threat's knots are scanned in order; longer tracks are bisected.
#: Both find the same knot, so no number depends on which; the scan is the faster for the few
#: knots of most threats, the bisection keeps long tracks (thousands of knots) O(log n).
SCANNED_KNOTS = 16


@step_kernel(inline="always")
def last_knot_before(t: float, first: int, last: int, knots: np.ndarray) -> int:
    """The last of the knots ``first..last`` (times increasing) earlier than ``t``, by
    bisection; ``first`` when none is (knots[first] is the threat's first knot)."""
    lo, hi = first, last + 1  # knots[lo] < t, or lo == first; knots[hi] >= t, or hi past last
    while hi - lo > 1:
        middle = (lo + hi) >> 1
        if knots[middle, 0] < t:
            lo = middle
        else:
            hi = middle
    return lo


@step_kernel(inline="always")
def threat_position(k: int, t: float, knot_start: np.ndarray, knots: np.ndarray,
                    params: np.ndarray) -> tuple[float, float, float]:
    """Position (x, y, z) of threat ``k`` at time ``t`` (linear between knots, extrapolated
    outside; z 0 for a column)."""
    return threat_position_from(k, t, knot_start[k], knot_start, knots, params)


@step_kernel(inline="always")
def threat_position_from(k: int, t: float, scan_from: int, knot_start: np.ndarray,
                         knots: np.ndarray, params: np.ndarray) -> tuple[float, float, float]:
    """:func:`threat_position`, threat k's knots scanned from ``scan_from``, one of them no
    later than the last knot before ``t``: the same position, in fewer steps along a long
    track when the caller knows where it is on it."""
    first = knot_start[k]
    last = knot_start[k + 1] - 1
    if t <= knots[first, 0]:
        dt = t - knots[first, 0]
        return (knots[first, 1] + params[k, P_VBX] * dt, knots[first, 2] + params[k, P_VBY] * dt,
                knots[first, 3] + params[k, P_VBZ] * dt)
    if t >= knots[last, 0]:
        dt = t - knots[last, 0]
        return (knots[last, 1] + params[k, P_VAX] * dt, knots[last, 2] + params[k, P_VAY] * dt,
                knots[last, 3] + params[k, P_VAZ] * dt)
    i = scan_from
    while knots[i + 1, 0] < t:
        i += 1
    w = (t - knots[i, 0]) / (knots[i + 1, 0] - knots[i, 0])
    return (knots[i, 1] + w * (knots[i + 1, 1] - knots[i, 1]),
            knots[i, 2] + w * (knots[i + 1, 2] - knots[i, 2]),
            knots[i, 3] + w * (knots[i + 1, 3] - knots[i, 3]))


@step_kernel(inline="always")
def height_offset(k: int, z: float, threat_z: float, params: np.ndarray) -> float:
    """z − z_k for a threat with a height, 0 for a column (distances to it are horizontal)."""
    return (z - threat_z) * params[k, P_HAS_Z]


@step_kernel
def norm3(x: float, y: float, z: float) -> float:
    """|(x, y, z)|, exactly the portable ``hypot(x, y)`` when z is 0 (so 2-D numbers stay bit
    for bit what they were). A function of its own, not inlined: inlined into its callers'
    loops, the hypot's branches slowed the colony's walk."""
    horizontal = scalar_hypot(x, y)
    return horizontal if z == 0.0 else scalar_hypot(horizontal, z)


def threat_speeds(knot_start: np.ndarray, knots: np.ndarray, params: np.ndarray
                  ) -> np.ndarray:
    """An upper bound on each threat's speed (3-D for one with a height; a column's vertical
    speed is 0): its velocities outside its knots and the speed of every piece between knots
    (knot times increase strictly)."""
    speeds = np.maximum(
        portable_hypot(portable_hypot(params[:, P_VBX], params[:, P_VBY]), params[:, P_VBZ]),
        portable_hypot(portable_hypot(params[:, P_VAX], params[:, P_VAY]), params[:, P_VAZ]))
    for k in range(len(params)):
        steps = np.diff(knots[knot_start[k]:knot_start[k + 1]], axis=0)
        if len(steps):
            piece = portable_hypot(portable_hypot(steps[:, 1], steps[:, 2]), steps[:, 3])
            speeds[k] = max(speeds[k], float((piece / steps[:, 0]).max()))
    return speeds


@step_kernel(inline="always")
def threat_radius(k: int, t: float, params: np.ndarray) -> float:
    """Influence radius R_k(t) = max(0, R_k + radius_rate · t) (docs/model.md §4), whether or not
    the threat is in the airspace at t: linear in t, so its larger end value bounds it over
    an interval (what the reach filters need)."""
    return max(0.0, params[k, P_RADIUS] + params[k, P_RATE] * t)


@step_kernel(inline="always")
def active_radius(k: int, t: float, params: np.ndarray) -> float:
    """:func:`threat_radius` while threat k is in the airspace, 0 before it enters and after
    it leaves (``active``): the radius the eq. 9 samples and the field read."""
    if t < params[k, P_FROM] or t > params[k, P_UNTIL]:
        return 0.0
    return threat_radius(k, t, params)


#: Relative slack of :func:`farther_than`, far above the rounding of either side.
_FARTHER_SLACK = 1e-12


@step_kernel(inline="always")
def farther_than(dx: float, dy: float, dz: float, reach: float) -> bool:
    """True only if ``norm3(dx, dy, dz) > reach`` for certain, by squares and without the
    square root (an overflow-safe hypot costs a root and a division more): a filter that never
    drops a point the exact distance would keep, so that distance is computed only for what
    passes it."""
    return reach < 0.0 or dx * dx + dy * dy + dz * dz > reach * reach * (1.0 + _FARTHER_SLACK)


@step_kernel(inline="always")
def origin_segment_closest(ax: float, ay: float, az: float, bx: float, by: float,
                           bz: float) -> tuple[float, float, float]:
    """The point of the segment [a, b] closest to the origin: a + u (b − a)."""
    dx, dy, dz = bx - ax, by - ay, bz - az
    dd = dx * dx + dy * dy + dz * dz
    u = 0.0
    if dd > 0.0:
        u = min(max(-(ax * dx + ay * dy + az * dz) / dd, 0.0), 1.0)
    return ax + u * dx, ay + u * dy, az + u * dz


@step_kernel
def origin_segment_distance(ax: float, ay: float, az: float, bx: float, by: float,
                            bz: float) -> float:
    """Distance from the origin to the segment [a, b]: min over u of |a + u (b − a)|."""
    return _origin_segment_measure(ax, ay, az, bx, by, bz, False)


@step_kernel(inline="always")
def _origin_segment_measure(ax: float, ay: float, az: float, bx: float, by: float, bz: float,
                            squared: bool) -> float:
    """:func:`origin_segment_distance`, or with ``squared`` its square without the root."""
    x, y, z = origin_segment_closest(ax, ay, az, bx, by, bz)
    return x * x + y * y + z * z if squared else norm3(x, y, z)


@step_kernel(inline="always")
def knot_scan_start(k: int, t: float, knot_start: np.ndarray, knots: np.ndarray) -> int:
    """A knot of threat k from which a scan for time ``t`` may start (no later than the last
    knot before t, :func:`threat_position_from`): its first knot on a track of at most
    :data:`SCANNED_KNOTS`, else the last knot before t by bisection."""
    first, end = knot_start[k], knot_start[k + 1]
    return first if end - first <= SCANNED_KNOTS else last_knot_before(t, first, end - 1, knots)


@step_kernel(inline="always")
def first_knot_after(t: float, k: int, knot_start: np.ndarray, knots: np.ndarray) -> int:
    """Index of threat k's first knot later than ``t`` (``knot_start[k + 1]`` when none is)."""
    end = knot_start[k + 1]
    i = knot_scan_start(k, t, knot_start, knots)
    while i < end and knots[i, 0] <= t:
        i += 1
    return i


@step_kernel(inline="always")
def knot_window_end(k: int, t1: float, knot_start: np.ndarray, knots: np.ndarray) -> int:
    """``stop`` such that threat k's knots ``knot_scan_start(k, t0):stop`` place it at every
    time in [t0, t1] as its whole track does, bit for bit: one past its first knot after t1 (its
    last if none is). No time of [t0, t1] falls before the window's first knot unless that is
    the track's first, nor after its last unless that is the track's last, so neither end is
    extrapolated from where the track is not."""
    return min(knot_start[k + 1], first_knot_after(t1, k, knot_start, knots) + 1)


@step_kernel
def _segment_min_measure(x0: float, y0: float, z0: float, t0: float, x1: float, y1: float,
                         z1: float, t1: float, k: int, knot_start: np.ndarray,
                         knots: np.ndarray, params: np.ndarray, squared: bool) -> float:
    """:func:`segment_min_distance`, or with ``squared`` the least square distance of its
    pieces (no square root)."""
    t_from, t_until = params[k, P_FROM], params[k, P_UNTIL]
    if t0 > t_until or t1 < t_from:
        return math.inf
    if t1 > t0 and (t0 < t_from or t1 > t_until):
        a, b = max(t0, t_from), min(t1, t_until)
        wa, wb = (a - t0) / (t1 - t0), (b - t0) / (t1 - t0)
        x0, y0, z0, x1, y1, z1 = (x0 + wa * (x1 - x0), y0 + wa * (y1 - y0), z0 + wa * (z1 - z0),
                                  x0 + wb * (x1 - x0), y0 + wb * (y1 - y0), z0 + wb * (z1 - z0))
        t0, t1 = a, b
    if t1 <= t0:
        px, py, pz = threat_position(k, t0, knot_start, knots, params)
        return _origin_segment_measure(x0 - px, y0 - py, height_offset(k, z0, pz, params),
                                       x1 - px, y1 - py, height_offset(k, z1, pz, params),
                                       squared)
    best = math.inf
    a = t0
    first = knot_start[k]
    i = first_knot_after(t0, k, knot_start, knots)
    last = knot_start[k + 1]
    while a < t1:
        while i < last and knots[i, 0] <= a:
            i += 1
        b = t1 if i >= last else min(t1, knots[i, 0])
        wa = (a - t0) / (t1 - t0)
        wb = (b - t0) / (t1 - t0)
        scan_from = max(first, i - 2)  # knots[i - 1] <= a < knots[i]: a and b follow i - 2 or later
        pax, pay, paz = threat_position_from(k, a, scan_from, knot_start, knots, params)
        pbx, pby, pbz = threat_position_from(k, b, scan_from, knot_start, knots, params)
        best = min(best, _origin_segment_measure(
            x0 + wa * (x1 - x0) - pax, y0 + wa * (y1 - y0) - pay,
            height_offset(k, z0 + wa * (z1 - z0), paz, params),
            x0 + wb * (x1 - x0) - pbx, y0 + wb * (y1 - y0) - pby,
            height_offset(k, z0 + wb * (z1 - z0), pbz, params), squared))
        a = b
    return best


@step_kernel
def segment_min_distance(x0: float, y0: float, z0: float, t0: float, x1: float, y1: float,
                         z1: float, t1: float, k: int, knot_start: np.ndarray,
                         knots: np.ndarray, params: np.ndarray) -> float:
    """Minimum distance between the UAV flying (x0, y0, z0, t0) → (x1, y1, z1, t1) and threat
    ``k`` (horizontal for a column).

    The time window is split at the threat's knots; on each piece both move linearly, so the
    relative position moves along a segment and the minimum has a closed form. A window of no
    duration is read as the whole segment against the threat frozen at ``t0``. Only the part
    of the window in which the threat is in the airspace counts (inf when none does).
    """
    return _segment_min_measure(x0, y0, z0, t0, x1, y1, z1, t1, k, knot_start, knots, params,
                                False)


@step_kernel
def segment_comes_within(x0: float, y0: float, z0: float, t0: float, x1: float, y1: float,
                         z1: float, t1: float, k: int, knot_start: np.ndarray,
                         knots: np.ndarray, params: np.ndarray, limit: float) -> bool:
    """``segment_min_distance(...) <= limit``, exactly, deciding by squares (no square root)
    unless the square lies within :data:`_FARTHER_SLACK` of ``limit``²; the move checks of
    every planner ask this, many times per step. Exact for distances and limits above about
    1e-150 m, where neither square falls into the subnormal range."""
    if limit < 0.0:
        return False
    square = _segment_min_measure(x0, y0, z0, t0, x1, y1, z1, t1, k, knot_start, knots, params,
                                  True)
    bound = limit * limit
    if square > bound * (1.0 + _FARTHER_SLACK):
        return False
    if square < bound * (1.0 - _FARTHER_SLACK):
        return True
    return segment_min_distance(x0, y0, z0, t0, x1, y1, z1, t1, k, knot_start, knots,
                                params) <= limit


@step_kernel
def first_core_entered(x0: float, y0: float, z0: float, t0: float, x1: float, y1: float,
                       z1: float, t1: float, uav_radius: float, margin: float,
                       knot_start: np.ndarray, knots: np.ndarray, params: np.ndarray) -> int:
    """Index of the first threat whose core (plus ``uav_radius``) the move comes within
    ``margin`` of, or −1 (docs/model.md §4: such a move is forbidden)."""
    for k in range(params.shape[0]):
        limit = params[k, P_CORE] + uav_radius
        if limit <= 0.0:
            continue
        if segment_comes_within(x0, y0, z0, t0, x1, y1, z1, t1, k, knot_start, knots, params,
                                limit + margin):
            return k
    return -1


@njit(cache=True)
def mobile_clearance(points: np.ndarray, times: np.ndarray, margin: float,
                     knot_start: np.ndarray, knots: np.ndarray, params: np.ndarray
                     ) -> tuple[np.ndarray, np.ndarray]:
    """Per segment of ``points`` ((N, 3): a plane's at z 0, ``geometry.in_space``): the least
    (distance to a core − core_radius − uav.radius) over the threats, and the first threat
    whose core it enters (else the nearest; −1 without threats). Memory linear in the
    segments, whatever the number of threats."""
    gap = np.full(points.shape[0] - 1, np.inf)
    which = np.full(points.shape[0] - 1, -1, dtype=np.int64)
    for i in range(points.shape[0] - 1):
        for k in range(params.shape[0]):
            d = segment_min_distance(points[i, 0], points[i, 1], points[i, 2], times[i],
                                     points[i + 1, 0], points[i + 1, 1], points[i + 1, 2],
                                     times[i + 1], k, knot_start, knots, params)
            clearance = d - params[k, P_CORE] - margin
            if clearance < gap[i] and not gap[i] < 0:
                which[i] = k
            gap[i] = min(gap[i], clearance)
    return gap, which


@njit(cache=True)
def _positions_many(times: np.ndarray, knot_start: np.ndarray, knots: np.ndarray,
                    params: np.ndarray) -> np.ndarray:
    n = params.shape[0]
    out = np.empty((times.shape[0], n, 3))
    for i in range(times.shape[0]):
        for k in range(n):
            out[i, k, 0], out[i, k, 1], out[i, k, 2] = threat_position(k, times[i], knot_start,
                                                                       knots, params)
    return out
