"""Static validity: the one place that says whether a point or a straight move is free of the
map edge, the inflated static threats, the no-fly polygons and blocked occupancy cells
(MODEL.md §3).

Both the grid builder and the evaluator ask this module; the grid adds a small safety margin
(``margin``) so that every move the grid allows is also accepted by the evaluator.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import shapely
from numba import njit

from uavplan.geometry import point_segment_distance
from uavplan.occupancy import load_occupancy
from uavplan.scenario import MapBounds, Scenario

__all__ = ["StaticObstacles"]


@dataclass(frozen=True)
class StaticObstacles:
    """Inflated no-fly circles (radius r + uav.radius), no-fly polygons (kept ``margin`` =
    uav.radius away) and an optional blocked-cell grid."""

    bounds: MapBounds
    centers: np.ndarray
    radii: np.ndarray
    blocked: np.ndarray | None = None
    cell_size: float = 1.0
    polygons: tuple[shapely.Polygon, ...] = field(default=())
    polygon_margin: float = 0.0

    @classmethod
    def from_scenario(cls, scenario: Scenario) -> StaticObstacles:
        """Collect the scenario's static threats (inflated by uav.radius) and occupancy grid."""
        centers = np.array([t.center for t in scenario.static_threats], dtype=float).reshape(-1, 2)
        radii = np.array([t.radius for t in scenario.static_threats], dtype=float)
        radii = radii + scenario.uav.radius
        blocked, cell = None, 1.0
        if scenario.occupancy is not None:
            blocked = load_occupancy(scenario.occupancy.file, scenario.occupancy.format)
            cell = scenario.occupancy.cell_size
        polygons = tuple(shapely.Polygon(z.polygon, z.holes) for z in scenario.no_fly_zones)
        for polygon in polygons:
            shapely.prepare(polygon)
        return cls(scenario.bounds, centers, radii, blocked, cell, polygons, scenario.uav.radius)

    def polygon_clearance(self, geometries: np.ndarray) -> np.ndarray:
        """Distance from each point or segment geometry to the nearest no-fly polygon, less
        uav.radius; a geometry that enters a polygon's interior gets minus the length (or, for
        a point, minus the depth) it lies inside. ``inf`` without polygons."""
        best = np.full(len(geometries), np.inf)
        for polygon in self.polygons:
            gap = shapely.distance(geometries, polygon) - self.polygon_margin
            inside = shapely.intersects(geometries, polygon) & ~shapely.touches(geometries,
                                                                                polygon)
            if inside.any():
                parts = geometries[inside]
                depth = np.where(shapely.get_type_id(parts) == 0,
                                 shapely.distance(parts, polygon.boundary),
                                 shapely.length(shapely.intersection(parts, polygon)))
                gap[inside] = -np.maximum(depth, 1e-12) - self.polygon_margin
            best = np.minimum(best, gap)
        return best

    def segment_polygon_clearance(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """:meth:`polygon_clearance` of each segment [a, b]."""
        a, b = np.asarray(a, dtype=float).reshape(-1, 2), np.asarray(b, dtype=float).reshape(-1, 2)
        if not self.polygons:
            return np.full(len(a), np.inf)
        return self.polygon_clearance(shapely.linestrings(np.stack([a, b], axis=1)))

    def circle_clearance(self, points: np.ndarray) -> np.ndarray:
        """Distance from each point to the nearest inflated circle rim (inf without circles)."""
        points = np.asarray(points, dtype=float)
        if len(self.radii) == 0:
            return np.full(points.shape[:-1], np.inf)
        dist = np.linalg.norm(points[..., None, :] - self.centers, axis=-1)
        return (dist - self.radii).min(axis=-1)

    def segment_circle_clearance(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Distance from each segment [a, b] to the nearest inflated rim (negative: crossing)."""
        a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        best = np.full(a.shape[:-1], np.inf)
        for center, radius in zip(self.centers, self.radii, strict=True):
            best = np.minimum(best, point_segment_distance(a, b, center) - radius)
        return best

    def points_in_map(self, points: np.ndarray) -> np.ndarray:
        """True for points inside the closed map rectangle."""
        p = np.asarray(points, dtype=float)
        b = self.bounds
        return ((p[..., 0] >= b.xmin) & (p[..., 0] <= b.xmax)
                & (p[..., 1] >= b.ymin) & (p[..., 1] <= b.ymax))

    def points_in_blocked_cell(self, points: np.ndarray) -> np.ndarray:
        """True for points whose occupancy cell is blocked or off the grid."""
        p = np.asarray(points, dtype=float)
        if self.blocked is None:
            return np.zeros(p.shape[:-1], dtype=bool)
        col = np.floor(p[..., 0] / self.cell_size).astype(np.int64)
        row = np.floor(p[..., 1] / self.cell_size).astype(np.int64)
        rows, cols = self.blocked.shape
        inside = (col >= 0) & (col < cols) & (row >= 0) & (row < rows)
        out = np.ones(p.shape[:-1], dtype=bool)
        out[inside] = self.blocked[row[inside], col[inside]]
        return out

    def points_free(self, points: np.ndarray, margin: float = 0.0) -> np.ndarray:
        """True for points in the map, off blocked cells and farther than r + margin from
        every inflated circle centre and every polygon (a node is free iff this holds,
        MODEL.md §3)."""
        free = (self.points_in_map(points) & ~self.points_in_blocked_cell(points)
                & (self.circle_clearance(points) > margin))
        if self.polygons:
            p = np.asarray(points, dtype=float)
            flat = p.reshape(-1, 2)
            clear = self.polygon_clearance(shapely.points(flat)) > margin
            free &= clear.reshape(p.shape[:-1])
        return free

    def segments_touch_blocked(self, a: np.ndarray, b: np.ndarray, margin: float = 0.0
                               ) -> np.ndarray:
        """True for segments touching a blocked cell's closed square (grown by ``margin``).

        Touching a corner counts, so a diagonal between two cells beside a blocked one is not
        free: the Moving AI rule of no corner cutting falls out of the exact test.
        """
        a = np.asarray(a, dtype=float).reshape(-1, 2)
        b = np.asarray(b, dtype=float).reshape(-1, 2)
        if self.blocked is None:
            return np.zeros(len(a), dtype=bool)
        return _segments_touch_blocked(a, b, self.blocked, self.cell_size, margin)

    def segments_free(self, a: np.ndarray, b: np.ndarray, margin: float = 0.0) -> np.ndarray:
        """True for straight moves that stay in the map and clear every static obstacle."""
        a = np.asarray(a, dtype=float).reshape(-1, 2)
        b = np.asarray(b, dtype=float).reshape(-1, 2)
        return (self.points_in_map(a) & self.points_in_map(b)
                & (self.segment_circle_clearance(a, b) > margin)
                & (self.segment_polygon_clearance(a, b) > margin)
                & ~self.segments_touch_blocked(a, b, margin))


@njit(cache=True)
def _clip_axis(p: float, d: float, bmin: float, bmax: float, lo: float, hi: float
               ) -> tuple[float, float]:
    """One Liang–Barsky slab: narrow [lo, hi] to the parameters inside [bmin, bmax]."""
    if d == 0.0:
        return (lo, hi) if bmin <= p <= bmax else (1.0, 0.0)
    ta, tb = (bmin - p) / d, (bmax - p) / d
    if ta > tb:
        ta, tb = tb, ta
    return max(lo, ta), min(hi, tb)


@njit(cache=True)
def _segment_touches_box(ax: float, ay: float, bx: float, by: float, x0: float, y0: float,
                         x1: float, y1: float) -> bool:
    """Liang–Barsky: does segment a→b meet the closed box [x0, x1] × [y0, y1]?"""
    lo, hi = _clip_axis(ax, bx - ax, x0, x1, 0.0, 1.0)
    if lo > hi:
        return False
    lo, hi = _clip_axis(ay, by - ay, y0, y1, lo, hi)
    return lo <= hi


@njit(cache=True)
def _segments_touch_blocked(a: np.ndarray, b: np.ndarray, blocked: np.ndarray, cell: float,
                            margin: float) -> np.ndarray:
    rows, cols = blocked.shape
    out = np.zeros(a.shape[0], dtype=np.bool_)
    for s in range(a.shape[0]):
        lo_x, hi_x = min(a[s, 0], b[s, 0]) - margin, max(a[s, 0], b[s, 0]) + margin
        lo_y, hi_y = min(a[s, 1], b[s, 1]) - margin, max(a[s, 1], b[s, 1]) + margin
        c0 = max(0, int(np.floor(lo_x / cell)) - 1)
        c1 = min(cols - 1, int(np.floor(hi_x / cell)) + 1)
        r0 = max(0, int(np.floor(lo_y / cell)) - 1)
        r1 = min(rows - 1, int(np.floor(hi_y / cell)) + 1)
        for r in range(r0, r1 + 1):
            for c in range(c0, c1 + 1):
                if blocked[r, c] and _segment_touches_box(
                        a[s, 0], a[s, 1], b[s, 0], b[s, 1], c * cell - margin, r * cell - margin,
                        (c + 1) * cell + margin, (r + 1) * cell + margin):
                    out[s] = True
                    break
            if out[s]:
                break
    return out
