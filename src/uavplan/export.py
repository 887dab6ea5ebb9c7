"""Autopilot and GIS files from a planned path: QGroundControl ``.plan``, MAVLink ``QGC WPL
110``, GeoJSON (RFC 7946), KML and CSV.

Map x is east and y north, in metres from the scenario's ``geo_origin`` (WGS-84, via pymap3d's
ENU conversions); waypoints fly at ``altitude`` metres above home.
"""

from __future__ import annotations

import csv
import io
import json
import math
import xml.etree.ElementTree as ET
from pathlib import PurePath
from typing import Any, Literal

import numpy as np
import pymap3d

from uavplan.result import Path
from uavplan.scenario import GeoOrigin, Scenario, ScenarioError

__all__ = ["FORMATS", "SUFFIXES", "export_path", "format_of", "to_geodetic"]

Format = Literal["plan", "wpl", "geojson", "kml", "csv"]
FORMATS: tuple[str, ...] = ("plan", "wpl", "geojson", "kml", "csv")
#: The format each file suffix stands for.
SUFFIXES = {".plan": "plan", ".waypoints": "wpl", ".wpl": "wpl", ".geojson": "geojson",
            ".kml": "kml", ".csv": "csv"}
MAV_CMD_NAV_WAYPOINT = 16
MAV_FRAME_GLOBAL = 0
MAV_FRAME_GLOBAL_RELATIVE_ALT = 3
CIRCLE_SIDES = 64


def to_geodetic(xy: np.ndarray, origin: GeoOrigin, altitude: float = 0.0
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Map points (east, north in metres from the origin) → lat, lon (degrees) and the height
    ``altitude`` metres above the origin's (the same for every point: "above home")."""
    xy = np.asarray(xy, dtype=float).reshape(-1, 2)
    lat, lon, _ = pymap3d.enu2geodetic(xy[:, 0], xy[:, 1], np.zeros(len(xy)), origin.lat,
                                       origin.lon, origin.alt)
    return np.asarray(lat), np.asarray(lon), np.full(len(xy), origin.alt + altitude)


def _origin(scenario: Scenario, fmt: str) -> GeoOrigin:
    if scenario.geo_origin is None:
        raise ScenarioError(scenario.name, "geo_origin",
                            f"a {fmt} export needs the scenario's geo_origin {{lat, lon, alt}}")
    return scenario.geo_origin


def _finite(*arrays: np.ndarray) -> None:
    for array in arrays:
        if not np.isfinite(np.asarray(array, dtype=float)).all():
            raise ScenarioError("export", "path", "non-finite coordinates cannot be written")


def _circle_ring(center: tuple[float, float], radius: float) -> np.ndarray:
    """A closed counter-clockwise ring of CIRCLE_SIDES vertices around a static threat."""
    angles = np.linspace(0.0, 2 * math.pi, CIRCLE_SIDES + 1)
    ring = np.column_stack([center[0] + radius * np.cos(angles),
                            center[1] + radius * np.sin(angles)])
    ring[-1] = ring[0]
    return ring


def _plan(scenario: Scenario, path: Path, altitude: float, speed: float) -> str:
    origin = _origin(scenario, "plan")
    lat, lon, _ = to_geodetic(path.waypoints, origin)
    _finite(lat, lon)
    items = [{"AMSLAltAboveTerrain": None, "Altitude": altitude, "AltitudeMode": 1,
              "autoContinue": True, "command": MAV_CMD_NAV_WAYPOINT, "doJumpId": i + 1,
              "frame": MAV_FRAME_GLOBAL_RELATIVE_ALT,
              "params": [0, 0, 0, None, float(a), float(o), altitude], "type": "SimpleItem"}
             for i, (a, o) in enumerate(zip(lat, lon, strict=True))]
    circles = []
    for threat in scenario.static_threats:
        clat, clon, _ = to_geodetic([threat.center], origin)
        circles.append({"circle": {"center": [float(clat[0]), float(clon[0])],
                                   "radius": threat.radius + scenario.uav.radius},
                        "inclusion": False, "version": 1})
    plan = {
        "fileType": "Plan",
        "geoFence": {"circles": circles, "polygons": [], "version": 2},
        "groundStation": "QGroundControl",
        "mission": {"cruiseSpeed": speed, "firmwareType": 12, "globalPlanAltitudeMode": 1,
                    "hoverSpeed": speed, "items": items,
                    "plannedHomePosition": [float(lat[0]), float(lon[0]), origin.alt],
                    "vehicleType": 2, "version": 2},
        "rallyPoints": {"points": [], "version": 2},
        "version": 1,
    }
    return json.dumps(plan, indent=2, allow_nan=False) + "\n"


def _wpl(scenario: Scenario, path: Path, altitude: float) -> str:
    origin = _origin(scenario, "wpl")
    lat, lon, _ = to_geodetic(path.waypoints, origin)
    _finite(lat, lon)
    rows = ["QGC WPL 110",
            "\t".join(str(v) for v in (0, 1, MAV_FRAME_GLOBAL, MAV_CMD_NAV_WAYPOINT, 0, 0, 0, 0,
                                        f"{lat[0]:.9f}", f"{lon[0]:.9f}", origin.alt, 1))]
    for i, (a, o) in enumerate(zip(lat, lon, strict=True), start=1):
        rows.append("\t".join(str(v) for v in (
            i, 0, MAV_FRAME_GLOBAL_RELATIVE_ALT, MAV_CMD_NAV_WAYPOINT, 0, 0, 0, 0,
            f"{a:.9f}", f"{o:.9f}", altitude, 1)))
    return "\n".join(rows) + "\n"


def _geojson(scenario: Scenario, path: Path, altitude: float, planner: str) -> str:
    origin = _origin(scenario, "geojson")
    lat, lon, alt = to_geodetic(path.waypoints, origin, altitude)
    _finite(lat, lon, alt, path.times)
    features: list[dict[str, Any]] = [{
        "type": "Feature",
        "geometry": {"type": "LineString",
                     "coordinates": [[float(o), float(a), float(h)]
                                     for a, o, h in zip(lat, lon, alt, strict=True)]},
        "properties": {"kind": "path", "scenario": scenario.name, "planner": planner,
                       "times_s": path.times.tolist(), "altitude_m": altitude},
    }]
    for i, threat in enumerate(scenario.static_threats):
        ring = _circle_ring(threat.center, threat.radius + scenario.uav.radius)
        rlat, rlon, _ = to_geodetic(ring, origin)
        features.append({
            "type": "Feature",
            "geometry": {"type": "Polygon",
                         "coordinates": [[[float(o), float(a)] for a, o in
                                          zip(rlat, rlon, strict=True)]]},
            "properties": {"kind": "static_threat", "index": i,
                           "radius_m": threat.radius + scenario.uav.radius},
        })
    return json.dumps({"type": "FeatureCollection", "features": features}, indent=1,
                      allow_nan=False) + "\n"


def _kml(scenario: Scenario, path: Path, altitude: float, planner: str) -> str:
    origin = _origin(scenario, "kml")
    lat, lon, _ = to_geodetic(path.waypoints, origin)
    _finite(lat, lon)
    kml = ET.Element("kml", xmlns="http://www.opengis.net/kml/2.2")
    document = ET.SubElement(kml, "Document")
    ET.SubElement(document, "name").text = f"{scenario.name} ({planner})"
    placemark = ET.SubElement(document, "Placemark")
    ET.SubElement(placemark, "name").text = "path"
    line = ET.SubElement(placemark, "LineString")
    ET.SubElement(line, "altitudeMode").text = "relativeToGround"
    ET.SubElement(line, "coordinates").text = " ".join(
        f"{o:.9f},{a:.9f},{altitude}" for a, o in zip(lat, lon, strict=True))
    for i, threat in enumerate(scenario.static_threats):
        rlat, rlon, _ = to_geodetic(_circle_ring(threat.center,
                                                 threat.radius + scenario.uav.radius), origin)
        zone = ET.SubElement(document, "Placemark")
        ET.SubElement(zone, "name").text = f"static threat {i}"
        boundary = ET.SubElement(ET.SubElement(ET.SubElement(zone, "Polygon"),
                                               "outerBoundaryIs"), "LinearRing")
        ET.SubElement(boundary, "coordinates").text = " ".join(
            f"{o:.9f},{a:.9f},0" for a, o in zip(rlat, rlon, strict=True))
    ET.indent(kml)
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(kml, encoding="unicode") + "\n"


def _csv(scenario: Scenario, path: Path, altitude: float) -> str:
    _finite(path.waypoints, path.times)
    buffer = io.StringIO()
    writer = csv.writer(buffer)
    if scenario.geo_origin is None:
        writer.writerow(["x", "y", "t"])
        writer.writerows(np.column_stack([path.waypoints, path.times]).tolist())
    else:
        lat, lon, alt = to_geodetic(path.waypoints, scenario.geo_origin, altitude)
        writer.writerow(["x", "y", "t", "lat", "lon", "alt"])
        for (x, y), t, a, o, h in zip(path.waypoints, path.times, lat, lon, alt, strict=True):
            writer.writerow([x, y, t, f"{a:.9f}", f"{o:.9f}", h])
    return buffer.getvalue()


def format_of(file: str) -> str:
    """The export format a file name's suffix stands for (:data:`SUFFIXES`).

    >>> format_of("run/mission.waypoints")
    'wpl'
    """
    suffix = PurePath(file).suffix.lower()
    if suffix not in SUFFIXES:
        raise ScenarioError(file, "", f"cannot tell the format from the name: give --format or "
                                      f"a file ending in {', '.join(SUFFIXES)}", suffix or None)
    return SUFFIXES[suffix]


def export_path(scenario: Scenario, path: Path, fmt: Format, altitude: float = 30.0,
                planner: str = "") -> str:
    """The text of ``path`` in ``fmt``; every format but csv needs ``scenario.geo_origin``.

    Examples
    --------
    >>> from uavplan import bundled_scenario, load_scenario
    >>> from uavplan.result import Path
    >>> scenario = load_scenario(bundled_scenario("paper-set1-mobile"))
    >>> path = Path(np.array([scenario.start, scenario.goal]), np.array([0.0, 15.6]))
    >>> export_path(scenario, path, "wpl").splitlines()[0]
    'QGC WPL 110'
    """
    if not math.isfinite(altitude):
        raise ScenarioError("export", "altitude", "must be a finite number", altitude)
    if fmt == "plan":
        return _plan(scenario, path, altitude, scenario.uav.speed)
    if fmt == "wpl":
        return _wpl(scenario, path, altitude)
    if fmt == "geojson":
        return _geojson(scenario, path, altitude, planner)
    if fmt == "kml":
        return _kml(scenario, path, altitude, planner)
    if fmt == "csv":
        return _csv(scenario, path, altitude)
    raise ScenarioError("export", "format", f"choose from {', '.join(FORMATS)}", fmt)
