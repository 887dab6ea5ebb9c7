"""What is free: the static obstacles of a plane (:mod:`.obstacles`: circles, polygons,
blocked cells) and the static volumes of a 3-D world (:mod:`.volumes`: cylinders, domes,
the altitude band, the terrain, the climb limits), behind one protocol."""

from __future__ import annotations

from typing import TYPE_CHECKING, Protocol

import numpy as np

from uavplan.world.validity.obstacles import StaticObstacles
from uavplan.world.validity.volumes import StaticVolumes

if TYPE_CHECKING:
    from uavplan.model.scenario import Scenario
    from uavplan.model.terrain import Heightmap

__all__ = ["StaticObstacles", "StaticValidity", "StaticVolumes", "static_validity"]


class StaticValidity(Protocol):
    """The static half of OMPL's StateValidityChecker and MotionValidator: one answer to
    "is this point / move free" for a 2-D or 3-D world, so callers never branch on the
    dimension. Points and moves are (n, d) arrays, d the world's dimension."""

    #: What a point that is not free lies in (for messages).
    not_free_where: str
    #: The ground under the UAV (None in a plane, and in 3-D without a heightmap).
    terrain: Heightmap | None
    #: The lowest and highest z a path may take anywhere ((0, 0) in a plane).
    z_span: tuple[float, float]

    def points_free(self, points: np.ndarray, margin: float = 0.0) -> np.ndarray:
        """True for each point clear of everything static by more than ``margin``."""
        ...

    def segments_free(self, a: np.ndarray, b: np.ndarray, margin: float = 0.0) -> np.ndarray:
        """True for each straight move [a, b] clear of everything static by more than
        ``margin`` (within the climb limits in 3-D)."""
        ...

    def segment_clearance(self, a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Per move: the least clearance to the static threats and no-fly zones (negative:
        entering one), and whether it touches a blocked cell."""
        ...

    def vertical_violations(self, a: np.ndarray, b: np.ndarray) -> list[str | None]:
        """Per move: why it leaves the band, nears the ground or climbs too steeply, or
        None (always None in a plane)."""
        ...

    def segment_ground_gap(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Per move: the least height above the ground less the required clearance (inf
        without terrain)."""
        ...

    def vertical_excess(self, points: np.ndarray) -> float:
        """Metres by which the polyline ``points`` dips under the ground clearance (summed
        over its moves) and its waypoints leave the altitude band (0 in a plane): how far a
        candidate is from vertical feasibility, for a penalty with a slope."""
        ...


def static_validity(scenario: Scenario, obstacles: StaticObstacles) -> StaticValidity:
    """What decides what is free in ``scenario``: its volumes in 3-D (built here, once), else
    its plane ``obstacles`` (the one place that picks the plane or the volumes)."""
    return StaticVolumes.from_scenario(scenario) if scenario.is_3d else obstacles
