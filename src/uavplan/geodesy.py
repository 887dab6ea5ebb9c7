"""Local map metres ↔ WGS-84 (pymap3d's ENU conversions), shared by every geographic output.

Map x is east and y north, in metres from the scenario's ``geo_origin``; ``geo_origin.alt``
is the origin's height above mean sea level (AMSL), and the map is flat at that height.
"""

from __future__ import annotations

import numpy as np
import pymap3d

from uavplan.scenario import GeoOrigin

__all__ = ["to_geodetic"]


def to_geodetic(xy: np.ndarray, origin: GeoOrigin, altitude: float = 0.0
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Map points → lat, lon (degrees) and the AMSL height ``altitude`` metres above the
    origin (the same for every point: "above home")."""
    xy = np.asarray(xy, dtype=float).reshape(-1, 2)
    lat, lon, _ = pymap3d.enu2geodetic(xy[:, 0], xy[:, 1], np.zeros(len(xy)), origin.lat,
                                       origin.lon, origin.alt)
    return (np.asarray(lat, dtype=float), np.asarray(lon, dtype=float),
            np.full(len(xy), origin.alt + altitude))
