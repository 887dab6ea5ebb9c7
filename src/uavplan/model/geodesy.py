"""Local map metres ↔ WGS-84 (pymap3d's ENU conversions), shared by every geographic output.

Map x is east and y north, in metres from the scenario's ``geo_origin``; ``geo_origin.alt``
is the origin's height above mean sea level (AMSL), and the map is flat at that height.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np
import pymap3d

__all__ = ["Origin", "to_geodetic", "to_local"]


class Origin(Protocol):
    """Where map point (0, 0) lies: WGS-84 latitude and longitude (degrees) and its height
    above mean sea level (m) — a scenario's ``geo_origin``."""

    lat: float
    lon: float
    alt: float


def to_geodetic(xy: np.ndarray, origin: Origin, altitude: float = 0.0
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Map points → lat, lon (degrees) and the AMSL height ``altitude`` metres above the
    origin (the same for every point: "above home")."""
    xy = np.asarray(xy, dtype=float).reshape(-1, 2)
    lat, lon, _ = pymap3d.enu2geodetic(xy[:, 0], xy[:, 1], np.zeros(len(xy)), origin.lat,
                                       origin.lon, origin.alt)
    return (np.asarray(lat, dtype=float), np.asarray(lon, dtype=float),
            np.full(len(xy), origin.alt + altitude))


def to_local(lat: np.ndarray, lon: np.ndarray, origin: Origin) -> np.ndarray:
    """WGS-84 lat/lon (degrees) on the map's plane → map metres (east, north) of ``origin``."""
    east, north, _ = pymap3d.geodetic2enu(np.asarray(lat, dtype=float),
                                          np.asarray(lon, dtype=float), origin.alt, origin.lat,
                                          origin.lon, origin.alt)
    return np.column_stack([np.atleast_1d(east), np.atleast_1d(north)])
