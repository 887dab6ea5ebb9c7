"""Static validity: the one place that says whether a point or a straight move is free of the
map edge, the inflated static threats, the no-fly polygons and blocked occupancy cells
(docs/model.md §3).

Both the grid builder and the evaluator ask this module; the grid adds a small safety margin
(``margin``) so that every move the grid allows is also accepted by the evaluator. The safety
margin uav.radius holds for both kinds of static obstacle: it inflates every circle, and a
point or move must stay farther than it from every blocked cell.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np
import shapely

from uavplan.jit import njit
from uavplan.model.occupancy import load_occupancy
from uavplan.model.scenario import MapBounds, Scenario
from uavplan.world.portable import scalar_hypot
from uavplan.world.threats import origin_segment_distance

__all__ = ["MAP_TOLERANCE", "StaticObstacles"]

#: How far outside the map rectangle a waypoint may lie and still count as in it (the
#: evaluator's rule, :meth:`~uavplan.world.core.World.outside_map`).
MAP_TOLERANCE = 1e-9
#: How far outside it a lattice node or move end may lie and count as in it: a tenth of the
#: evaluator's tolerance, above the rounding of coordinates on maps up to about 10⁵ m across,
#: so that a node that lies on the map's edge is kept whichever way its coordinates rounded (a
#: moved or turned map keeps its edge rows).
NODE_EDGE_SLACK = MAP_TOLERANCE / 10


@dataclass(frozen=True)
class StaticObstacles:
    """Inflated no-fly circles (radius r + uav.radius), and no-fly polygons and an optional
    blocked-cell grid that every point and move must keep ``standoff`` (uav.radius) from."""

    bounds: MapBounds
    centers: np.ndarray
    radii: np.ndarray
    blocked: np.ndarray | None = None
    cell_size: float = 1.0
    standoff: float = 0.0
    polygons: tuple[shapely.Polygon, ...] = field(default=())

    @classmethod
    def from_scenario(cls, scenario: Scenario, *, circles: bool = True) -> StaticObstacles:
        """Collect the scenario's static threats (inflated by uav.radius), no-fly polygons and
        occupancy grid; ``circles=False`` leaves the static threats out (3-D validity tests
        them as volumes and keeps the rest, infinite columns, here)."""
        threats = scenario.static_threats if circles else []
        centers = np.array([t.center for t in threats], dtype=float).reshape(-1, 2)
        radii = np.array([t.radius for t in threats], dtype=float)
        radii = radii + scenario.uav.radius
        blocked, cell = None, 1.0
        if scenario.occupancy is not None:
            blocked = load_occupancy(scenario.occupancy.file, scenario.occupancy.format)
            cell = scenario.occupancy.cell_size
        polygons = tuple(shapely.Polygon(z.polygon, z.holes) for z in scenario.no_fly_zones)
        for polygon in polygons:
            shapely.prepare(polygon)
        return cls(scenario.bounds, centers, radii, blocked, cell, scenario.uav.radius, polygons)

    @functools.cached_property
    def _circles_by_x(self) -> tuple[np.ndarray, np.ndarray]:
        """Circle centres and radii sorted by centre x, for the pruned clearance kernel."""
        order = np.argsort(self.centers[:, 0], kind="stable")
        return np.ascontiguousarray(self.centers[order]), np.ascontiguousarray(self.radii[order])

    def polygon_clearance(self, geometries: np.ndarray) -> np.ndarray:
        """Distance from each point or segment geometry to the nearest no-fly polygon, less
        uav.radius; a geometry that enters a polygon's interior gets minus the length (or, for
        a point, minus the depth) it lies inside. ``inf`` without polygons."""
        best = np.full(len(geometries), np.inf)
        for polygon in self.polygons:
            gap = shapely.distance(geometries, polygon) - self.standoff
            inside = shapely.intersects(geometries, polygon) & ~shapely.touches(geometries,
                                                                                polygon)
            if inside.any():
                parts = geometries[inside]
                depth = np.where(shapely.get_type_id(parts) == 0,
                                 shapely.distance(parts, polygon.boundary),
                                 shapely.length(shapely.intersection(parts, polygon)))
                gap[inside] = -np.maximum(depth, 1e-12) - self.standoff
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
        return self.segment_circle_clearance(points, points)

    def segment_circle_clearance(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Distance from each segment [a, b] to the nearest inflated rim (negative: crossing).

        Compiled, with memory linear in the number of segments whatever the number of circles.
        """
        a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        shape = a.shape[:-1]
        if len(self.radii) == 0:
            return np.full(shape, np.inf)
        centers, radii = self._circles_by_x
        return _segment_circle_clearance(np.ascontiguousarray(a.reshape(-1, 2)),
                                         np.ascontiguousarray(b.reshape(-1, 2)), centers,
                                         radii, float(radii.max())).reshape(shape)

    def segments_clear_of_circles(self, a: np.ndarray, b: np.ndarray, margin: float = 0.0
                                  ) -> np.ndarray:
        """True for each segment [a, b] farther than ``margin`` from every inflated rim:
        :meth:`segment_circle_clearance` > ``margin``, decided without the exact minimum, so
        that only the circles within reach of the segment are looked at."""
        a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        shape = a.shape[:-1]
        if len(self.radii) == 0:
            return np.ones(shape, dtype=bool)
        centers, radii = self._circles_by_x
        return _segments_clear_of_circles(np.ascontiguousarray(a.reshape(-1, 2)),
                                          np.ascontiguousarray(b.reshape(-1, 2)), centers,
                                          radii, float(radii.max()), margin).reshape(shape)

    def points_in_map(self, points: np.ndarray, slack: float = NODE_EDGE_SLACK) -> np.ndarray:
        """True for points inside the closed map rectangle, or outside it by no more than
        ``slack`` (:data:`NODE_EDGE_SLACK` for the lattice, :data:`MAP_TOLERANCE` for the
        evaluator)."""
        p = np.asarray(points, dtype=float)
        b = self.bounds
        return ((p[..., 0] >= b.xmin - slack) & (p[..., 0] <= b.xmax + slack)
                & (p[..., 1] >= b.ymin - slack) & (p[..., 1] <= b.ymax + slack))

    def points_off_grid(self, points: np.ndarray) -> np.ndarray:
        """True for points outside the occupancy grid (never, without one)."""
        p = np.asarray(points, dtype=float)
        if self.blocked is None:
            return np.zeros(p.shape[:-1], dtype=bool)
        rows, cols = self.blocked.shape
        return ((p[..., 0] < 0) | (p[..., 0] > cols * self.cell_size)
                | (p[..., 1] < 0) | (p[..., 1] > rows * self.cell_size))

    def points_free(self, points: np.ndarray, margin: float = 0.0) -> np.ndarray:
        """True for points in the map and on the grid, farther than uav.radius + margin from
        every blocked cell and every no-fly polygon, and than r + margin from every inflated
        circle centre (a node is free iff this holds, docs/model.md §3); in the map means
        within :data:`NODE_EDGE_SLACK` of it (:meth:`points_in_map`)."""
        p = np.asarray(points, dtype=float)
        free = (self.points_in_map(p) & ~self.points_off_grid(p)
                & ~self.segments_touch_blocked(p, p, margin).reshape(p.shape[:-1])
                & self.segments_clear_of_circles(p, p, margin))
        if self.polygons:
            clear = self.polygon_clearance(shapely.points(p.reshape(-1, 2))) > margin
            free &= clear.reshape(p.shape[:-1])
        return free

    def segments_touch_blocked(self, a: np.ndarray, b: np.ndarray, margin: float = 0.0
                               ) -> np.ndarray:
        """True for segments that come within uav.radius + ``margin`` of a blocked cell's
        closed square (Euclidean distance).

        With uav.radius 0, touching a corner counts, so a diagonal between two cells beside a
        blocked one is not free: the Moving AI rule of no corner cutting falls out of the
        exact test.
        """
        a = np.asarray(a, dtype=float).reshape(-1, 2)
        b = np.asarray(b, dtype=float).reshape(-1, 2)
        if self.blocked is None:
            return np.zeros(len(a), dtype=bool)
        clearance = self.standoff + margin
        return _blocked_distances(a, b, self.blocked, self.cell_size, clearance) <= clearance

    def segment_cell_clearance(self, a: np.ndarray, b: np.ndarray, reach: float) -> np.ndarray:
        """Distance from each segment [a, b] to the nearest blocked cell, less uav.radius,
        looked for up to ``reach`` (a larger clearance reads as ``reach`` − uav.radius; inf
        without an occupancy grid)."""
        a = np.asarray(a, dtype=float).reshape(-1, 2)
        b = np.asarray(b, dtype=float).reshape(-1, 2)
        if self.blocked is None:
            return np.full(len(a), np.inf)
        distance = _blocked_distances(a, b, self.blocked, self.cell_size, reach)
        return np.minimum(distance, reach) - self.standoff

    #: What a point that is not free lies in, for the messages of planners and the evaluator.
    not_free_where: ClassVar[str] = "a static threat, a no-fly zone or a blocked cell"

    def segment_clearance(self, a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Per move [a, b]: the clearance to the inflated circles and the no-fly polygons
        (negative: entering one), and whether it comes within uav.radius of a blocked cell."""
        gap = np.minimum(self.segment_circle_clearance(a, b), self.segment_polygon_clearance(a, b))
        return gap, self.segments_touch_blocked(a, b)

    def vertical_violations(self, a: np.ndarray, b: np.ndarray) -> list[str | None]:
        """No move of a plane leaves a band, the ground or a climb limit: all None."""
        return [None] * len(np.asarray(a).reshape(-1, 2))

    def vertical_excess(self, points: np.ndarray) -> float:
        """A plane has no band or ground to leave: 0."""
        return 0.0

    @property
    def terrain(self) -> None:
        """A plane has no ground under it."""
        return None

    @property
    def z_span(self) -> tuple[float, float]:
        """A plane's paths fly at z = 0 (the z that :func:`~uavplan.world.geometry.in_space`
        gives a 2-D point)."""
        return (0.0, 0.0)

    def segment_ground_gap(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """A plane has no ground to near: inf for every move."""
        return np.full(len(np.asarray(a).reshape(-1, 2)), np.inf)

    def segments_free(self, a: np.ndarray, b: np.ndarray, margin: float = 0.0) -> np.ndarray:
        """True for straight moves that stay in the map (both ends within
        :data:`NODE_EDGE_SLACK` of it) and clear every static obstacle."""
        a = np.asarray(a, dtype=float).reshape(-1, 2)
        b = np.asarray(b, dtype=float).reshape(-1, 2)
        return (self.points_in_map(a) & self.points_in_map(b)
                & self.segments_clear_of_circles(a, b, margin)
                & (self.segment_polygon_clearance(a, b) > margin)
                & ~self.segments_touch_blocked(a, b, margin))


@njit(cache=True)
def _point_segment_distance(px: float, py: float, ax: float, ay: float, bx: float, by: float
                            ) -> float:
    """Distance from point p to segment [a, b]."""
    return origin_segment_distance(ax - px, ay - py, 0.0, bx - px, by - py, 0.0)


@njit(cache=True)
def _segment_circle_clearance(a: np.ndarray, b: np.ndarray, centers: np.ndarray,
                              radii: np.ndarray, max_radius: float) -> np.ndarray:
    """min over circles of (distance from segment s to the centre − radius), for each s.

    ``centers`` are sorted by x: a circle whose centre lies ``g`` beyond the segment's x-range
    is at least g − max_radius from it, so the scan outwards stops once that exceeds the best
    found (exact, and close to linear in the number of segments for spread-out threats).
    """
    out = np.empty(a.shape[0])
    cx = centers[:, 0]
    n = cx.shape[0]
    for s in range(a.shape[0]):
        lo = min(a[s, 0], b[s, 0])
        hi = max(a[s, 0], b[s, 0])
        i0 = np.searchsorted(cx, lo)
        i1 = np.searchsorted(cx, hi, side="right")
        best = math.inf
        for j in range(i0, i1):
            best = min(best, _point_segment_distance(cx[j], centers[j, 1], a[s, 0], a[s, 1],
                                                     b[s, 0], b[s, 1]) - radii[j])
        j = i1
        while j < n and cx[j] - hi - max_radius < best:
            best = min(best, _point_segment_distance(cx[j], centers[j, 1], a[s, 0], a[s, 1],
                                                     b[s, 0], b[s, 1]) - radii[j])
            j += 1
        j = i0 - 1
        while j >= 0 and lo - cx[j] - max_radius < best:
            best = min(best, _point_segment_distance(cx[j], centers[j, 1], a[s, 0], a[s, 1],
                                                     b[s, 0], b[s, 1]) - radii[j])
            j -= 1
        out[s] = best
    return out


@njit(cache=True)
def _segments_clear_of_circles(a: np.ndarray, b: np.ndarray, centers: np.ndarray,
                               radii: np.ndarray, max_radius: float, margin: float
                               ) -> np.ndarray:
    """For each segment s: is (distance from s to every centre − its radius) > ``margin``?

    ``centers`` are sorted by x, and a circle whose centre lies more than max_radius + margin
    beyond the segment's x-range or y-range cannot be within ``margin`` of it, so only the
    circles in that window are tested (with a slack of 1e-9 m, far above the rounding of a
    distance, so that a circle left out is farther than ``margin`` whatever the rounding):
    the same answers as :func:`_segment_circle_clearance` > ``margin``, at the cost of the
    few circles near each segment.
    """
    out = np.ones(a.shape[0], dtype=np.bool_)
    cx, cy = centers[:, 0], centers[:, 1]
    reach = max_radius + margin + 1e-9
    for s in range(a.shape[0]):
        lo = min(a[s, 0], b[s, 0]) - reach
        hi = max(a[s, 0], b[s, 0]) + reach
        bottom = min(a[s, 1], b[s, 1]) - reach
        top = max(a[s, 1], b[s, 1]) + reach
        for j in range(np.searchsorted(cx, lo), np.searchsorted(cx, hi, side="right")):
            if cy[j] < bottom or cy[j] > top:
                continue
            if _point_segment_distance(cx[j], cy[j], a[s, 0], a[s, 1], b[s, 0],
                                       b[s, 1]) - radii[j] <= margin:
                out[s] = False
                break
    return out


@njit(cache=True)
def clip_to_slab(p: float, d: float, bmin: float, bmax: float, lo: float, hi: float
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
    lo, hi = clip_to_slab(ax, bx - ax, x0, x1, 0.0, 1.0)
    if lo > hi:
        return False
    lo, hi = clip_to_slab(ay, by - ay, y0, y1, lo, hi)
    return lo <= hi


@njit(cache=True)
def _segment_box_distance(ax: float, ay: float, bx: float, by: float, x0: float, y0: float,
                          x1: float, y1: float) -> float:
    """Euclidean distance between segment a→b and the closed box [x0, x1] × [y0, y1].

    Zero when they meet; otherwise the minimum is reached at an end of the segment or at a
    corner of the box (two disjoint convex sets)."""
    if _segment_touches_box(ax, ay, bx, by, x0, y0, x1, y1):
        return 0.0
    best = math.inf
    for px, py in ((ax, ay), (bx, by)):
        best = min(best, scalar_hypot(max(x0 - px, 0.0, px - x1), max(y0 - py, 0.0, py - y1)))
    for cx, cy in ((x0, y0), (x1, y0), (x0, y1), (x1, y1)):
        best = min(best, _point_segment_distance(cx, cy, ax, ay, bx, by))
    return best


@njit(cache=True)
def _blocked_distances(a: np.ndarray, b: np.ndarray, blocked: np.ndarray, cell: float,
                       reach: float) -> np.ndarray:
    """For each segment: the distance to the nearest blocked cell's closed square among the
    cells within ``reach`` of its bounding box (inf when there is none)."""
    rows, cols = blocked.shape
    span = int(np.ceil(reach / cell)) + 1
    out = np.full(a.shape[0], np.inf)
    for s in range(a.shape[0]):
        c0 = max(0, int(np.floor(min(a[s, 0], b[s, 0]) / cell)) - span)
        c1 = min(cols - 1, int(np.floor(max(a[s, 0], b[s, 0]) / cell)) + span)
        r0 = max(0, int(np.floor(min(a[s, 1], b[s, 1]) / cell)) - span)
        r1 = min(rows - 1, int(np.floor(max(a[s, 1], b[s, 1]) / cell)) + span)
        for r in range(r0, r1 + 1):
            for c in range(c0, c1 + 1):
                if blocked[r, c]:
                    out[s] = min(out[s], _segment_box_distance(
                        a[s, 0], a[s, 1], b[s, 0], b[s, 1], c * cell, r * cell,
                        (c + 1) * cell, (r + 1) * cell))
            if out[s] == 0.0:
                break
    return out
