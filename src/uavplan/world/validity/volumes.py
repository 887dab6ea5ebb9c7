"""Static validity in 3-D: the one place that says whether a point or a straight 3-D move is
free of the map edge, the altitude band, the static threat volumes, the no-fly columns and
the terrain, and within the climb and descent limits (docs/model.md, "3-D"). It is to a 3-D
scenario what :mod:`uavplan.world.validity.obstacles` is to a 2-D one.

- A static threat is a vertical cylinder: blocked where the horizontal distance to its centre
  is at most r + uav.radius and z lies in [z_min − uav.radius, z_max + uav.radius] (a missing
  z_min or z_max is unbounded, so a threat without either is an infinite column, its 2-D
  meaning). A dome is a ball: blocked within 3-D distance r + uav.radius of (x, y, z_min).
  Both tests are exact for a straight move (closed form, no sampling).
- No-fly polygons and blocked occupancy cells are infinite columns: the 2-D tests of
  :class:`~uavplan.world.validity.obstacles.StaticObstacles` on the move's horizontal projection.
- A point must lie in the map and in the band [altitude.min, altitude.max], and at least
  terrain.clearance above the ground (the bilinear heightmap); a move must keep that
  clearance all along (exact: :func:`~uavplan.world.validity.ground.segment_ground_gap`).
- A move may climb at most max_climb_angle and descend at most max_descent_angle from the
  horizontal (relative tolerance ``ANGLE_TOLERANCE``, so a lattice move at the limit passes).

The lattice asks with a small ``margin`` (``grid.GRID_MARGIN``) beyond the evaluator's tests,
so every move it allows is also accepted by an evaluator that asks with none.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from uavplan.errors import ScenarioError
from uavplan.jit import njit
from uavplan.model.scenario import BAND_TOLERANCE, MapBounds, Scenario
from uavplan.model.terrain import Heightmap, band_z_span, terrain_from_scenario
from uavplan.world.portable import portable_hypot, scalar_hypot
from uavplan.world.threats import origin_segment_distance
from uavplan.world.validity.ground import segment_ground_gap
from uavplan.world.validity.obstacles import StaticObstacles, clip_to_slab

__all__ = ["ANGLE_TOLERANCE", "BAND_TOLERANCE", "StaticVolumes", "climb_allowed"]

#: Relative slack of the climb and descent test (a move exactly at the limit is allowed).
ANGLE_TOLERANCE = 1e-9


def climb_allowed(a: np.ndarray, b: np.ndarray, max_climb_deg: float,
                  max_descent_deg: float) -> np.ndarray:
    """True for moves a → b ((n, 3) each) whose climb (descent) angle from the horizontal is at
    most ``max_climb_deg`` (``max_descent_deg``); 90 is no limit."""
    a = np.asarray(a, dtype=float).reshape(-1, 3)
    b = np.asarray(b, dtype=float).reshape(-1, 3)
    dz = b[:, 2] - a[:, 2]
    dh = portable_hypot(b[:, 0] - a[:, 0], b[:, 1] - a[:, 1])
    ok = np.ones(len(a), dtype=bool)
    for sign, limit in ((1.0, max_climb_deg), (-1.0, max_descent_deg)):
        if limit < 90.0:
            rise = sign * dz
            ok &= rise <= math.tan(math.radians(limit)) * dh * (1 + ANGLE_TOLERANCE) + 1e-12
    return ok


@dataclass(frozen=True)
class StaticVolumes:
    """A 3-D scenario's static obstacles, inflated by uav.radius.

    Attributes
    ----------
    bounds : the map rectangle; band : (altitude.min, altitude.max)
    cylinders : (n, 5) float64, rows x, y, r + uav.radius, z_min − uav.radius,
        z_max + uav.radius (±inf where unbounded), sorted by x
    domes : (m, 4) float64, rows x, y, z, r + uav.radius, sorted by x
    cylinder_index, dome_index : (n,), (m,) index of each row in ``scenario.static_threats``
    columns : no-fly polygons and blocked cells, tested in plan view
    terrain : the heightmap or None; clearance : required height above it
    max_climb_deg, max_descent_deg : the climb and descent limits
    z_span : the lowest and highest z the band allows anywhere (:func:`band_z_span`)
    band_ground : the terrain the band is measured from (``altitude.above: ground``), or None
        for a band of z
    band_on_moves : whether the band binds every point of a move (``altitude.hold: path``) or
        its ends only (``hold: waypoints``)
    """

    bounds: MapBounds
    band: tuple[float, float]
    cylinders: np.ndarray
    domes: np.ndarray
    cylinder_index: np.ndarray
    dome_index: np.ndarray
    columns: StaticObstacles
    terrain: Heightmap | None
    clearance: float
    max_climb_deg: float
    max_descent_deg: float
    z_span: tuple[float, float]
    band_ground: Heightmap | None = None
    band_on_moves: bool = True

    @classmethod
    def from_scenario(cls, scenario: Scenario) -> StaticVolumes:
        """Collect a 3-D scenario's static volumes (a 2-D scenario is refused)."""
        band = scenario.altitude
        if band is None:
            raise ScenarioError(scenario.name, "altitude", "static volumes need a 3-D "
                                "scenario (an altitude block)")
        pad = scenario.uav.radius
        cylinders, domes, cyl_index, dome_index = [], [], [], []
        for i, threat in enumerate(scenario.static_threats):
            if threat.shape == "dome":
                domes.append([*threat.center, threat.z_min, threat.radius + pad])
                dome_index.append(i)
            else:
                low = -math.inf if threat.z_min is None else threat.z_min - pad
                high = math.inf if threat.z_max is None else threat.z_max + pad
                cylinders.append([*threat.center, threat.radius + pad, low, high])
                cyl_index.append(i)
        cyl = np.asarray(cylinders, dtype=float).reshape(-1, 5)
        dome = np.asarray(domes, dtype=float).reshape(-1, 4)
        cyl_order = np.argsort(cyl[:, 0], kind="stable")
        dome_order = np.argsort(dome[:, 0], kind="stable")
        columns = StaticObstacles.from_scenario(scenario, circles=False)
        terrain = terrain_from_scenario(scenario)
        over_ground = terrain if band.above == "ground" else None
        return cls(scenario.bounds, (band.min, band.max),
                   np.ascontiguousarray(cyl[cyl_order]), np.ascontiguousarray(dome[dome_order]),
                   np.asarray(cyl_index, dtype=np.int64)[cyl_order],
                   np.asarray(dome_index, dtype=np.int64)[dome_order], columns, terrain,
                   0.0 if terrain is None else terrain.clearance,
                   band.max_climb_angle, band.max_descent_angle, band_z_span(scenario),
                   over_ground, band.hold == "path")

    # -- points --------------------------------------------------------------------------

    @functools.cached_property
    def band_ceiling(self) -> Heightmap:
        """The band's ground negated: its exact ground gap under a move with z negated is the
        least of (ground − z) along the move, so the band's top less it is the move's least
        depth under that top (:meth:`segment_band_gap`)."""
        assert self.band_ground is not None
        negated = -self.band_ground.heights
        negated.setflags(write=False)  # the type the ground kernels are compiled for
        return Heightmap(negated, self.band_ground.cell_size, self.band_ground.origin)

    def band_heights(self, points: np.ndarray) -> np.ndarray:
        """The height each point's band is measured in: z, or z above the ground."""
        p = np.asarray(points, dtype=float)
        if self.band_ground is None:
            return p[..., 2]
        return p[..., 2] - self.band_ground.height_at(p[..., 0], p[..., 1])

    @property
    def band_tolerance(self) -> float:
        """How far a point may lie outside the band and count as in it: 0 for a band of z,
        :data:`BAND_TOLERANCE` for one over the ground (whose heights are interpolated)."""
        return 0.0 if self.band_ground is None else BAND_TOLERANCE

    def points_in_band(self, points: np.ndarray) -> np.ndarray:
        """True for points with altitude.min ≤ z ≤ altitude.max; for a band over the ground,
        with its height above the ground in the band to within :data:`BAND_TOLERANCE`."""
        h = self.band_heights(points)
        tol = self.band_tolerance
        return (h >= self.band[0] - tol) & (h <= self.band[1] + tol)

    def segment_band_gap(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """min along each move of its distance inside the band (negative: out of it by that
        much), exact: the least of (height − altitude.min) and (altitude.max − height).
        Between two points in a band of z a move stays in it (z is linear along it), so for
        such a band this is taken at the ends, and so it is for a band held at the waypoints
        only (``altitude.hold: waypoints``)."""
        a, b = _rows(a), _rows(b)
        low, high = self.band
        if self.band_ground is None or not self.band_on_moves:
            ends = np.stack([self.band_heights(a), self.band_heights(b)])
            return np.minimum(ends - low, high - ends).min(axis=0)
        floor = segment_ground_gap(self.band_ground, a, b) - low
        flipped = np.array([1.0, 1.0, -1.0])
        ceiling = high + segment_ground_gap(self.band_ceiling, a * flipped, b * flipped)
        return np.minimum(floor, ceiling)

    def ground_gap(self, points: np.ndarray) -> np.ndarray:
        """Height of each point above the ground less the required clearance (inf without
        terrain)."""
        p = np.asarray(points, dtype=float)
        if self.terrain is None:
            return np.full(p.shape[:-1], np.inf)
        return p[..., 2] - self.terrain.height_at(p[..., 0], p[..., 1]) - self.clearance

    def points_free(self, points: np.ndarray, margin: float = 0.0) -> np.ndarray:
        """True for points in the map and the band, clear of every volume and column by more
        than ``margin``, and at least clearance + ``margin`` above the ground."""
        p = _rows(points)
        ok = self.points_in_band(p) & self.columns.points_free(p[:, :2], margin)
        if len(self.cylinders) or len(self.domes):
            todo = np.flatnonzero(ok)
            ok[todo] = ~_hits(p[todo], p[todo], self.cylinders, self.domes, margin)
        if self.terrain is not None:
            ok &= self.ground_gap(p) >= margin
        return ok

    # -- moves ---------------------------------------------------------------------------

    def climb_allowed(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """True for moves within the climb and descent limits."""
        return climb_allowed(a, b, self.max_climb_deg, self.max_descent_deg)

    def segments_hit_volumes(self, a: np.ndarray, b: np.ndarray, margin: float = 0.0
                             ) -> np.ndarray:
        """True for moves that come within ``margin`` of a cylinder or dome (exact)."""
        a, b = _rows(a), _rows(b)
        return _hits(a, b, self.cylinders, self.domes, margin)

    def segment_ground_gap(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """min along each move of (height above ground − clearance) (inf without terrain)."""
        a, b = _rows(a), _rows(b)
        if self.terrain is None:
            return np.full(len(a), np.inf)
        return segment_ground_gap(self.terrain, a, b) - self.clearance

    def segments_free(self, a: np.ndarray, b: np.ndarray, margin: float = 0.0, *,
                      check_climb: bool = True) -> np.ndarray:
        """True for straight moves that stay in the map and the band, clear every volume,
        column and the terrain (by ``margin`` beyond each test) and, with ``check_climb``,
        keep within the climb and descent limits."""
        a, b = _rows(a), _rows(b)
        ok = (self.points_in_band(a) & self.points_in_band(b)
              & self.columns.segments_free(a[:, :2], b[:, :2], margin))
        if check_climb:
            ok &= self.climb_allowed(a, b)
        if len(self.cylinders) or len(self.domes):
            todo = np.flatnonzero(ok)
            ok[todo] = ~_hits(a[todo], b[todo], self.cylinders, self.domes, margin)
        if self.terrain is not None:
            todo = np.flatnonzero(ok)
            ok[todo] = self.segment_ground_gap(a[todo], b[todo]) >= margin
        if self.band_ground is not None:  # held as its points are, without the margin
            todo = np.flatnonzero(ok)
            ok[todo] = self.segment_band_gap(a[todo], b[todo]) >= -BAND_TOLERANCE
        return ok

    def segment_volume_clearance(self, a: np.ndarray, b: np.ndarray
                                 ) -> tuple[np.ndarray, np.ndarray]:
        """For each move: the least clearance to the cylinders and domes and the index in
        ``scenario.static_threats`` of the threat it is least clear of (−1 without any).

        A cylinder's clearance at a point is max(horizontal distance − radius, z_min − z,
        z − z_max) (inflated values): positive outside, 0 on its surface, minus the depth
        inside; a dome's is the 3-D distance less its radius. Minimised exactly over the move
        for domes and to 1e-12 of the move's parameter for cylinders (a convex function)."""
        a, b = _rows(a), _rows(b)
        gap, row, is_dome = _clearances(a, b, self.cylinders, self.domes)
        index = np.full(len(a), -1, dtype=np.int64)
        dome, cylinder = (row >= 0) & is_dome, (row >= 0) & ~is_dome
        index[dome] = self.dome_index[row[dome]]
        index[cylinder] = self.cylinder_index[row[cylinder]]
        return gap, index

    #: What a point that is not free lies in, for the messages of planners and the evaluator.
    not_free_where: ClassVar[str] = ("a static threat, a no-fly zone or a blocked cell, outside "
                                     "the altitude band or too near the ground")

    def segment_clearance(self, a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Per move [a, b]: the clearance to the cylinders, domes and no-fly polygons
        (negative: entering one), and whether its plan view comes within uav.radius of a
        blocked cell."""
        a, b = _rows(a), _rows(b)
        gap = np.minimum(self.segment_volume_clearance(a, b)[0],
                         self.columns.segment_polygon_clearance(a[:, :2], b[:, :2]))
        return gap, self.columns.segments_touch_blocked(a[:, :2], b[:, :2])

    def vertical_excess(self, points: np.ndarray) -> float:
        """Metres the polyline dips under the terrain clearance (summed over its moves) and
        leaves the altitude band (summed over its waypoints, or over its moves for a band
        above the ground held along them, which a move can leave between two waypoints in
        it)."""
        points = _rows(points)
        ground = float(np.maximum(0.0, -self.segment_ground_gap(points[:-1], points[1:])).sum())
        if self.band_ground is not None and self.band_on_moves:
            band = self.segment_band_gap(points[:-1], points[1:]) + BAND_TOLERANCE
            return ground + float(np.maximum(0.0, -band).sum())
        low, high = self.band[0] - self.band_tolerance, self.band[1] + self.band_tolerance
        h = self.band_heights(points)
        return ground + float(np.maximum(0.0, low - h).sum() + np.maximum(0.0, h - high).sum())

    def vertical_violations(self, a: np.ndarray, b: np.ndarray) -> list[str | None]:
        """Why each move leaves the altitude band, comes within the terrain clearance of the
        ground or climbs or descends too steeply (the first of these), or None."""
        a, b = _rows(a), _rows(b)
        band = self.segment_band_gap(a, b) >= -self.band_tolerance
        ground = self.segment_ground_gap(a, b)
        climb = self.climb_allowed(a, b)
        lo, hi = self.band
        over = "" if self.band_ground is None else " above the ground"
        out: list[str | None] = [None] * len(a)
        for i in range(len(a)):
            if not band[i]:
                out[i] = f"leaves the altitude band [{lo:g}, {hi:g}]{over}"
            elif ground[i] < 0:
                out[i] = (f"comes within the terrain clearance {self.clearance:g} m of the "
                          f"ground (by {-ground[i]:.4g} m)")
            elif not climb[i]:
                out[i] = (f"climbs or descends steeper than {self.max_climb_deg:g}° / "
                          f"{self.max_descent_deg:g}°")
        return out

    def violations(self, a: np.ndarray, b: np.ndarray) -> list[str | None]:
        """Why each move is not free (the first reason found: map and columns, volumes, then
        :meth:`vertical_violations`), or None when it is."""
        a, b = _rows(a), _rows(b)
        columns = self.columns.segments_free(a[:, :2], b[:, :2])
        gap, which = self.segment_volume_clearance(a, b)
        vertical = self.vertical_violations(a, b)
        out: list[str | None] = []
        for i in range(len(a)):
            if not columns[i]:
                out.append("leaves the map or enters a no-fly zone or blocked cell")
            elif gap[i] <= 0:
                out.append(f"enters static threat {which[i]} (clearance {gap[i]:.4g})")
            else:
                out.append(vertical[i])
        return out


def _rows(points: np.ndarray) -> np.ndarray:
    """``points`` as a contiguous (n, 3) float array (one point may come as a flat triple)."""
    return np.ascontiguousarray(np.asarray(points, dtype=float).reshape(-1, 3))


@njit(cache=True)
def _segment_point_distance3(a: np.ndarray, b: np.ndarray, cx: float, cy: float, cz: float
                             ) -> float:
    """Distance from (cx, cy, cz) to the 3-D segment [a, b]."""
    return origin_segment_distance(a[0] - cx, a[1] - cy, a[2] - cz, b[0] - cx, b[1] - cy,
                                   b[2] - cz)


@njit(cache=True)
def _meets_cylinder(a: np.ndarray, b: np.ndarray, c: np.ndarray, margin: float) -> bool:
    """Whether the segment [a, b] comes within ``margin`` of cylinder row ``c`` (a closed
    set): the part of the segment within its z-span (widened by ``margin``), then that part's
    horizontal distance to its axis against its radius plus ``margin``."""
    ta, tb = clip_to_slab(a[2], b[2] - a[2], c[3] - margin, c[4] + margin, 0.0, 1.0)
    if ta > tb:
        return False
    dx, dy = b[0] - a[0], b[1] - a[1]
    return origin_segment_distance(a[0] + ta * dx - c[0], a[1] + ta * dy - c[1], 0.0,
                                   a[0] + tb * dx - c[0], a[1] + tb * dy - c[1],
                                   0.0) <= c[2] + margin


@njit(cache=True)
def _hits(a: np.ndarray, b: np.ndarray, cyl: np.ndarray, dome: np.ndarray, margin: float
          ) -> np.ndarray:
    """True where move s comes within ``margin`` of a cylinder or a dome (closed sets)."""
    out = np.zeros(a.shape[0], dtype=np.bool_)
    cyl_reach = cyl[:, 2].max() + margin if cyl.shape[0] else 0.0
    dome_reach = dome[:, 3].max() + margin if dome.shape[0] else 0.0
    for s in range(a.shape[0]):
        lo = min(a[s, 0], b[s, 0])
        hi = max(a[s, 0], b[s, 0])
        i0 = np.searchsorted(cyl[:, 0], lo - cyl_reach)
        i1 = np.searchsorted(cyl[:, 0], hi + cyl_reach, side="right")
        for j in range(i0, i1):
            if _meets_cylinder(a[s], b[s], cyl[j], margin):
                out[s] = True
                break
        if out[s]:
            continue
        i0 = np.searchsorted(dome[:, 0], lo - dome_reach)
        i1 = np.searchsorted(dome[:, 0], hi + dome_reach, side="right")
        for j in range(i0, i1):
            if _segment_point_distance3(a[s], b[s], dome[j, 0], dome[j, 1],
                                        dome[j, 2]) <= dome[j, 3] + margin:
                out[s] = True
                break
    return out


@njit(cache=True)
def _cylinder_gap_at(a: np.ndarray, b: np.ndarray, c: np.ndarray, t: float) -> float:
    """The clearance of cylinder row ``c`` at the point a + t (b − a): max(horizontal gap,
    below its bottom, above its top)."""
    x = a[0] + t * (b[0] - a[0])
    y = a[1] + t * (b[1] - a[1])
    z = a[2] + t * (b[2] - a[2])
    return max(scalar_hypot(x - c[0], y - c[1]) - c[2], c[3] - z, z - c[4])


@njit(cache=True)
def _cylinder_gap(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> float:
    """min over t in [0, 1] of the cylinder clearance (convex in t: golden-section search)."""
    lo, hi = 0.0, 1.0
    ratio = 0.6180339887498949
    x1 = hi - ratio * (hi - lo)
    x2 = lo + ratio * (hi - lo)
    f1 = _cylinder_gap_at(a, b, c, x1)
    f2 = _cylinder_gap_at(a, b, c, x2)
    for _ in range(90):
        if f1 <= f2:
            hi, x2, f2 = x2, x1, f1
            x1 = hi - ratio * (hi - lo)
            f1 = _cylinder_gap_at(a, b, c, x1)
        else:
            lo, x1, f1 = x1, x2, f2
            x2 = lo + ratio * (hi - lo)
            f2 = _cylinder_gap_at(a, b, c, x2)
    return min(f1, f2, _cylinder_gap_at(a, b, c, 0.0), _cylinder_gap_at(a, b, c, 1.0))


@njit(cache=True)
def _clearances(a: np.ndarray, b: np.ndarray, cyl: np.ndarray, dome: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per move: the least clearance to the cylinders and domes, the row it is least clear of
    (−1 without any) and whether that row is a dome."""
    n = a.shape[0]
    gap = np.full(n, np.inf)
    row = np.full(n, -1, dtype=np.int64)
    is_dome = np.zeros(n, dtype=np.bool_)
    for s in range(n):
        for j in range(cyl.shape[0]):
            g = _cylinder_gap(a[s], b[s], cyl[j])
            if _meets_cylinder(a[s], b[s], cyl[j], 0.0):  # touching the solid is entering it
                g = min(g, 0.0)
            if g < gap[s]:
                gap[s], row[s], is_dome[s] = g, j, False
        for j in range(dome.shape[0]):
            g = _segment_point_distance3(a[s], b[s], dome[j, 0], dome[j, 1],
                                         dome[j, 2]) - dome[j, 3]
            if g < gap[s]:
                gap[s], row[s], is_dome[s] = g, j, True
    return gap, row, is_dome
