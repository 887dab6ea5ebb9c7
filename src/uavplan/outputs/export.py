"""Autopilot and GIS files from a planned path: QGroundControl ``.plan``, MAVLink ``QGC WPL
110``, GeoJSON (RFC 7946), KML and CSV.

Map x is east and y north, in metres from the scenario's ``geo_origin`` (WGS-84, via pymap3d's
ENU conversions); waypoints fly at ``altitude`` metres above home, or, for a 3-D path, at
their own z (metres above ``geo_origin.alt``; see :func:`uavplan.outputs.mission.waypoint_altitudes`
for the mission frames).
"""

from __future__ import annotations

import csv
import io
import json
import math
import xml.etree.ElementTree as ET
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path as FilePath
from pathlib import PurePath
from typing import Any, Literal

import numpy as np
import shapely
import shapely.ops
from shapely.geometry.polygon import orient

from uavplan.errors import OutputError, printable
from uavplan.model.files import STDOUT, refuse_input, write_text
from uavplan.model.geodesy import to_geodetic
from uavplan.model.scenario import AXES, GeoOrigin, Scenario
from uavplan.model.terrain import band_z_span
from uavplan.outputs.mission import (
    MAV_AUTOPILOT,
    MAV_FRAME_GLOBAL_RELATIVE_ALT,
    MAV_FRAME_GLOBAL_TERRAIN_ALT,
    MAV_TYPE,
    AltitudeFrame,
    Autopilot,
    Mission,
    MissionItem,
    Vehicle,
    build_mission,
    check_altitude,
    check_path_dimensions,
    home_item,
    with_cruise_altitude,
    wpl_text,
)
from uavplan.result import GEODETIC_COLUMNS, Path

__all__ = ["WRITERS", "ExportOptions", "Exported", "Writer", "export_mission", "export_path",
           "format_of", "to_geodetic", "write_export", "writer_of"]

Format = Literal["plan", "wpl", "geojson", "kml", "csv"]
#: The formats that are flyable missions, and the options only they read.
MISSION_FORMATS = ("plan", "wpl")
MISSION_OPTIONS = ("autopilot", "vehicle", "acceptance_radius", "departure_utc", "altitude_frame")
CIRCLE_SIDES = 64


@dataclass(frozen=True)
class ExportOptions:
    """How to export: the options of :func:`export_path` (missions use them all, the GIS
    formats the altitude and the planner's name)."""

    altitude: float | None = None
    planner: str = ""
    autopilot: Autopilot = "px4"
    vehicle: Vehicle = "multirotor"
    acceptance_radius: float | None = None
    departure_utc: str | None = None
    altitude_frame: AltitudeFrame = "relative"


@dataclass(frozen=True)
class Exported:
    """What a writer made: the file's text, and the files to write beside it when it goes to a
    regular file (name suffix → text), such as a mission's schedule."""

    text: str
    beside: dict[str, str] = field(default_factory=dict)


@dataclass(frozen=True)
class Writer:
    """One export format: its name (``--format``), the file suffixes that stand for it, and the
    function that writes a path in it."""

    name: str
    suffixes: tuple[str, ...]
    write: Callable[[Scenario, Path, ExportOptions], Exported]


#: Every export format by name, in the order the help lists them: a new format is one
#: :func:`_writer` here.
WRITERS: dict[str, Writer] = {}


def _writer(name: str, *suffixes: str
            ) -> Callable[[Callable[[Scenario, Path, ExportOptions], Exported]],
                          Callable[[Scenario, Path, ExportOptions], Exported]]:
    """Register the decorated function as the writer of format ``name``."""
    def register(write: Callable[[Scenario, Path, ExportOptions], Exported]
                 ) -> Callable[[Scenario, Path, ExportOptions], Exported]:
        WRITERS[name] = Writer(name, suffixes, write)
        return write
    return register


def _origin(scenario: Scenario, fmt: str) -> GeoOrigin:
    if scenario.geo_origin is None:
        raise OutputError(scenario.name, "geo_origin",
                          f"a {fmt} export needs the scenario's geo_origin {{lat, lon, alt}}")
    return scenario.geo_origin


def _finite(*arrays: np.ndarray) -> None:
    for array in arrays:
        if not np.isfinite(np.asarray(array, dtype=float)).all():
            raise OutputError("export", "path", "non-finite coordinates cannot be written")


def _circle_ring(center: tuple[float, float], radius: float) -> np.ndarray:
    """A closed counter-clockwise ring of CIRCLE_SIDES vertices around a static threat."""
    angles = np.linspace(0.0, 2 * math.pi, CIRCLE_SIDES + 1)
    ring = np.column_stack([center[0] + radius * np.cos(angles),
                            center[1] + radius * np.sin(angles)])
    ring[-1] = ring[0]
    return ring


def _plan_item(seq: int, item: MissionItem) -> dict[str, Any]:
    """One QGroundControl ``SimpleItem`` (NaN parameters as ``null``, as QGC writes them)."""
    params = [None if math.isnan(v) else v for v in (*item.params, item.lat, item.lon, item.alt)]
    entry: dict[str, Any] = {"autoContinue": True, "command": item.command, "doJumpId": seq,
                             "frame": item.frame, "params": params, "type": "SimpleItem"}
    if item.frame == MAV_FRAME_GLOBAL_RELATIVE_ALT:
        entry.update({"AMSLAltAboveTerrain": None, "Altitude": item.alt, "AltitudeMode": 1})
    elif item.frame == MAV_FRAME_GLOBAL_TERRAIN_ALT:  # QGC's AltitudeModeTerrainFrame
        entry.update({"AMSLAltAboveTerrain": None, "Altitude": item.alt, "AltitudeMode": 4})
    return entry


def _fenced(scenario: Scenario) -> list[int]:
    """The static threats a 2-D geofence may exclude: all of them in 2-D; in 3-D only those
    that are columns over the whole altitude band (a fence around one the path flies over or
    under would stop the vehicle)."""
    band = scenario.altitude
    if band is None:
        return list(range(len(scenario.static_threats)))
    pad = scenario.uav.radius
    low, high = band_z_span(scenario)
    return [i for i, t in enumerate(scenario.static_threats)
            if t.shape != "dome" and (t.z_min is None or t.z_min - pad <= low)
            and (t.z_max is None or t.z_max + pad >= high)]


def _heights(scenario: Scenario, path: Path, altitude: float | None
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Latitude, longitude and AMSL height of every waypoint: ``altitude`` above the origin
    for a 2-D path, geo_origin.alt + z for a 3-D one."""
    origin = scenario.geo_origin
    assert origin is not None
    check_path_dimensions(scenario, path, altitude)
    lat, lon, _ = to_geodetic(path.waypoints[:, :2], origin)
    points = with_cruise_altitude(path.waypoints, check_altitude(altitude))
    return lat, lon, origin.alt + points[:, 2]


def _plan(scenario: Scenario, mission: Mission) -> str:
    """A QGroundControl ``.plan`` (file format version 1, mission version 2) with the static
    threats as exclusion geofence circles."""
    origin = _origin(scenario, "plan")
    circles = []
    for i in _fenced(scenario):
        threat = scenario.static_threats[i]
        clat, clon, _ = to_geodetic([threat.center], origin)
        circles.append({"circle": {"center": [float(clat[0]), float(clon[0])],
                                   "radius": threat.radius + scenario.uav.radius},
                        "inclusion": False, "version": 1})
    polygons = []
    for zone in scenario.no_fly_zones:
        for part in _hole_free_parts(shapely.Polygon(zone.polygon, zone.holes)):
            lat, lon, _ = to_geodetic(np.asarray(orient(part, sign=1.0).exterior.coords), origin)
            polygons.append({"inclusion": False,
                             "polygon": np.column_stack([lat, lon])[:-1].tolist(), "version": 1})
    plan = {
        "fileType": "Plan",
        "geoFence": {"circles": circles, "polygons": polygons, "version": 2},
        "groundStation": "QGroundControl",
        "mission": {"cruiseSpeed": mission.speed, "firmwareType": MAV_AUTOPILOT[mission.autopilot],
                    "globalPlanAltitudeMode": 4 if mission.altitude_frame == "terrain" else 1,
                    "hoverSpeed": mission.speed,
                    "items": [_plan_item(seq, item)
                              for seq, item in enumerate(mission.items, start=1)],
                    "plannedHomePosition": list(mission.home),
                    "vehicleType": MAV_TYPE[mission.vehicle], "version": 2},
        "rallyPoints": {"points": [], "version": 2},
        "version": 1,
    }
    return json.dumps(plan, indent=2, allow_nan=False) + "\n"


def _hole_free_parts(zone: shapely.Polygon) -> list[shapely.Polygon]:
    """Polygons without holes whose union is ``zone``, for a geofence, which has none: a zone
    with a hole is cut by the vertical line through a point inside it, and each piece again
    until none has a hole (an exclusion fence of the outer ring alone would fence in home
    and a path that fly inside the hole)."""
    parts, pending = [], [zone]
    while pending:  # a worklist: a zone may hold thousands of holes
        piece = pending.pop()
        if not piece.interiors:
            parts.append(piece)
            continue
        x = shapely.Polygon(piece.interiors[0]).representative_point().x
        _, low, _, high = piece.bounds
        cut = shapely.LineString([(x, low - 1.0), (x, high + 1.0)])
        pending.extend(reversed(shapely.ops.split(piece, cut).geoms))
    return parts


def _unwrapped(lon: np.ndarray) -> np.ndarray:
    """Longitudes made continuous along a line (steps of more than 180° taken the short way)."""
    return np.degrees(np.unwrap(np.radians(lon)))


def _wrapped(lon: np.ndarray | float) -> np.ndarray:
    """Longitudes brought into [−180, 180)."""
    return (np.asarray(lon, dtype=float) + 180.0) % 360.0 - 180.0


def _world_copy(lon: float) -> int:
    """Which 360° copy of the world an unwrapped longitude lies in (0 for [−180, 180))."""
    return math.floor((lon + 180.0) / 360.0)


def _split_line(lon: np.ndarray, lat: np.ndarray, values: np.ndarray
                ) -> list[tuple[list[list[float]], list[list[float]]]]:
    """A line's parts where it crosses the antimeridian (RFC 7946 §3.1.9): each part's
    ``[lon, lat]`` positions and the rows of ``values`` (one row per point: height, time, …)
    at them; a crossing point, written on both sides, gets its position and values
    interpolated along its segment."""
    lon = _unwrapped(lon)
    parts: list[tuple[list[list[float]], list[list[float]]]] = [([], [])]
    for i in range(len(lon)):
        if i and _world_copy(lon[i - 1]) != _world_copy(lon[i]):
            edge = 360.0 * max(_world_copy(lon[i - 1]), _world_copy(lon[i])) - 180.0
            f = (edge - lon[i - 1]) / (lon[i] - lon[i - 1])
            cut_lat = float(lat[i - 1] + f * (lat[i] - lat[i - 1]))
            cut = (values[i - 1] + f * (values[i] - values[i - 1])).tolist()
            side = 180.0 if lon[i] > lon[i - 1] else -180.0
            parts[-1][0].append([side, cut_lat])
            parts[-1][1].append(cut)
            parts.append(([[-side, cut_lat]], [cut]))
        parts[-1][0].append([float(_wrapped(lon[i])), float(lat[i])])
        parts[-1][1].append(values[i].tolist())
    return parts


def _clip_ring(ring: np.ndarray, meridian: float, west: bool) -> np.ndarray:
    """Sutherland–Hodgman clip of a convex closed ``[lon, lat]`` ring to the part west (or
    east) of ``meridian``."""
    inside = ring[:, 0] <= meridian if west else ring[:, 0] >= meridian
    out = []
    for i in range(len(ring) - 1):
        a, b = ring[i], ring[i + 1]
        if inside[i]:
            out.append(a)
        if inside[i] != inside[i + 1]:
            f = (meridian - a[0]) / (b[0] - a[0])
            out.append([meridian, a[1] + f * (b[1] - a[1])])
    if out:
        out.append(out[0])
    return np.asarray(out, dtype=float).reshape(-1, 2)


def _polygon_geometry(rings: list[tuple[np.ndarray, np.ndarray]]) -> dict[str, Any]:
    """Closed ``(lon, lat)`` rings (the exterior first, then holes) as a Polygon, or as a
    MultiPolygon of the two sides when the exterior crosses the antimeridian."""
    unwrapped = [np.column_stack([_unwrapped(lon), lat]) for lon, lat in rings]
    exterior = unwrapped[0]
    low, high = _world_copy(exterior[:, 0].min()), _world_copy(exterior[:, 0].max())
    if low == high:
        for ring in unwrapped:
            ring[:, 0] = _wrapped(ring[:, 0])
        return {"type": "Polygon", "coordinates": [ring.tolist() for ring in unwrapped]}
    meridian = 360.0 * high - 180.0
    pieces = []
    for west, side in ((True, 180.0), (False, -180.0)):
        piece = []
        for ring in unwrapped:
            clipped = _clip_ring(ring, meridian, west)
            if len(clipped) >= 4:
                clipped[:, 0] = np.where(clipped[:, 0] == meridian, side,
                                         _wrapped(clipped[:, 0]))
                piece.append(clipped.tolist())
        pieces.append(piece)
    return {"type": "MultiPolygon", "coordinates": pieces}


def _zone_rings(scenario: Scenario, origin: GeoOrigin) -> list[list[tuple[np.ndarray, np.ndarray]]]:
    """Each no-fly zone's closed rings as ``(lon, lat)`` arrays, the exterior first and
    counter-clockwise, holes clockwise (RFC 7946 §3.1.6)."""
    zones = []
    for zone in scenario.no_fly_zones:
        shape = orient(shapely.Polygon(zone.polygon, zone.holes), sign=1.0)
        rings = []
        for ring in (shape.exterior, *shape.interiors):
            lat, lon, _ = to_geodetic(np.asarray(ring.coords), origin)
            rings.append((lon, lat))
        zones.append(rings)
    return zones


def _threat_extent(scenario: Scenario, index: int) -> dict[str, Any]:
    """A static threat's vertical extent as properties (AMSL heights; None: unbounded, as
    every threat of a 2-D scenario is: a column of no stated height)."""
    threat = scenario.static_threats[index]
    origin = scenario.geo_origin
    assert origin is not None
    pad = scenario.uav.radius
    if threat.shape == "dome":
        return {"shape": "dome", "center_height_amsl_m": origin.alt + threat.z_min}
    return {"shape": "cylinder",
            "bottom_amsl_m": None if threat.z_min is None else origin.alt + threat.z_min - pad,
            "top_amsl_m": None if threat.z_max is None else origin.alt + threat.z_max + pad}


def _geojson(scenario: Scenario, path: Path, altitude: float | None, planner: str) -> str:
    """RFC 7946 GeoJSON: the path (heights AMSL, ``geo_origin.alt`` + altitude, or + z in 3-D)
    and the static threats as polygons with their vertical extent as properties;
    lines and polygons that cross the antimeridian are cut there."""
    origin = _origin(scenario, "geojson")
    lat, lon, alt = _heights(scenario, path, altitude)
    _finite(lat, lon, alt, path.times)
    per_point = [alt, path.times] + ([path.waypoints[:, 2]] if path.is_3d else [])
    parts = _split_line(lon, lat, np.column_stack(per_point))
    coordinates = [[[*position, row[0]] for position, row in zip(*part, strict=True)]
                   for part in parts]

    def along(column: int) -> list[Any]:
        """A per-point value in the nesting of the line's coordinates."""
        values = [[row[column] for row in part[1]] for part in parts]
        return values[0] if len(parts) == 1 else values

    line = ({"type": "LineString", "coordinates": coordinates[0]} if len(parts) == 1
            else {"type": "MultiLineString", "coordinates": coordinates})
    properties: dict[str, Any] = {"kind": "path", "scenario": scenario.name,
                                  "planner": planner, "times_s": along(1)}
    if path.is_3d:
        properties["z_m"] = along(2)
    else:
        properties["altitude_m"] = check_altitude(altitude)
    properties["height_reference"] = "AMSL"
    features: list[dict[str, Any]] = [{"type": "Feature", "geometry": line,
                                       "properties": properties}]
    for i, threat in enumerate(scenario.static_threats):
        ring = _circle_ring(threat.center, threat.radius + scenario.uav.radius)
        rlat, rlon, _ = to_geodetic(ring, origin)
        extra = _threat_extent(scenario, i)
        features.append({
            "type": "Feature", "geometry": _polygon_geometry([(rlon, rlat)]),
            "properties": {"kind": "static_threat", "index": i,
                           "radius_m": threat.radius + scenario.uav.radius, **extra},
        })
    for i, rings in enumerate(_zone_rings(scenario, origin)):
        features.append({"type": "Feature", "geometry": _polygon_geometry(rings),
                         "properties": {"kind": "no_fly_zone", "index": i}})
    return json.dumps({"type": "FeatureCollection", "features": features}, indent=1,
                      allow_nan=False) + "\n"


def _kml(scenario: Scenario, path: Path, altitude: float | None, planner: str) -> str:
    origin = _origin(scenario, "kml")
    lat, lon, height = _heights(scenario, path, altitude)
    _finite(lat, lon, height)
    kml = ET.Element("kml", xmlns="http://www.opengis.net/kml/2.2")
    document = ET.SubElement(kml, "Document")
    # XML 1.0 cannot hold most control characters, even escaped: names keep them as text
    ET.SubElement(document, "name").text = printable(f"{scenario.name} ({planner})")
    placemark = ET.SubElement(document, "Placemark")
    ET.SubElement(placemark, "name").text = "path"
    line = ET.SubElement(placemark, "LineString")
    ET.SubElement(line, "altitudeMode").text = "absolute"
    ET.SubElement(line, "coordinates").text = " ".join(
        f"{o:.9f},{a:.9f},{h}" for a, o, h in zip(lat, lon, height, strict=True))
    for i, threat in enumerate(scenario.static_threats):
        rlat, rlon, _ = to_geodetic(_circle_ring(threat.center,
                                                 threat.radius + scenario.uav.radius), origin)
        zone = ET.SubElement(document, "Placemark")
        ET.SubElement(zone, "name").text = f"static threat {i}"
        polygon = ET.SubElement(zone, "Polygon")
        top = _threat_extent(scenario, i).get("top_amsl_m")
        if top is not None:  # a 3-D cylinder with a top: a prism up to it (AMSL)
            ET.SubElement(polygon, "extrude").text = "1"
            ET.SubElement(polygon, "altitudeMode").text = "absolute"
        else:
            top = 0.0
        boundary = ET.SubElement(ET.SubElement(polygon, "outerBoundaryIs"), "LinearRing")
        ET.SubElement(boundary, "coordinates").text = " ".join(
            f"{o:.9f},{a:.9f},{top:g}" for a, o in zip(rlat, rlon, strict=True))
    for i, rings in enumerate(_zone_rings(scenario, origin)):
        zone = ET.SubElement(document, "Placemark")
        ET.SubElement(zone, "name").text = f"no-fly zone {i}"
        polygon = ET.SubElement(zone, "Polygon")
        for j, (lon_ring, lat_ring) in enumerate(rings):
            boundary = ET.SubElement(ET.SubElement(
                polygon, "outerBoundaryIs" if j == 0 else "innerBoundaryIs"), "LinearRing")
            ET.SubElement(boundary, "coordinates").text = " ".join(
                f"{o:.9f},{a:.9f},0" for a, o in zip(lat_ring, lon_ring, strict=True))
    ET.indent(kml)
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(kml, encoding="unicode") + "\n"


def _csv(scenario: Scenario, path: Path, altitude: float | None) -> str:
    """x, y (z), t of every waypoint, and with a geo_origin its latitude, longitude and AMSL
    height (as in :func:`_heights`)."""
    _finite(path.waypoints, path.times)
    check_path_dimensions(scenario, path, altitude)
    buffer = io.StringIO()
    writer = csv.writer(buffer)
    names = [*AXES[:path.dims], "t"]
    if scenario.geo_origin is None:
        writer.writerow(names)
        writer.writerows(np.column_stack([path.waypoints, path.times]).tolist())
        return buffer.getvalue()
    lat, lon, alt = _heights(scenario, path, altitude)
    writer.writerow([*names, *GEODETIC_COLUMNS])
    for point, t, a, o, h in zip(path.waypoints, path.times, lat, lon, alt, strict=True):
        writer.writerow([*point, t, f"{a:.9f}", f"{o:.9f}", h])
    return buffer.getvalue()


def export_mission(scenario: Scenario, mission: Mission, fmt: Literal["plan", "wpl"]) -> str:
    """The text of a built mission as a QGroundControl ``.plan`` or a ``QGC WPL 110`` file."""
    if fmt == "plan":
        return _plan(scenario, mission)
    return wpl_text([home_item(*mission.home), *mission.items])  # line 0 is home


def _mission(scenario: Scenario, path: Path, options: ExportOptions,
             fmt: Literal["plan", "wpl"]) -> Exported:
    """A flyable mission (:func:`uavplan.outputs.mission.build_mission`, built once), with its
    schedule beside it: the planned time of every waypoint, which the mission cannot hold."""
    mission = build_mission(scenario, path, autopilot=options.autopilot,
                            vehicle=options.vehicle, altitude=options.altitude,
                            acceptance_radius=options.acceptance_radius,
                            departure_utc=options.departure_utc,
                            altitude_frame=options.altitude_frame)
    return Exported(export_mission(scenario, mission, fmt),
                    {".schedule.json": json.dumps(mission.schedule(), indent=1) + "\n"})


@_writer("plan", ".plan")
def _plan_writer(scenario: Scenario, path: Path, options: ExportOptions) -> Exported:
    return _mission(scenario, path, options, "plan")


@_writer("wpl", ".waypoints", ".wpl")
def _wpl_writer(scenario: Scenario, path: Path, options: ExportOptions) -> Exported:
    return _mission(scenario, path, options, "wpl")


@_writer("geojson", ".geojson")
def _geojson_writer(scenario: Scenario, path: Path, options: ExportOptions) -> Exported:
    return Exported(_geojson(scenario, path, options.altitude, options.planner))


@_writer("kml", ".kml")
def _kml_writer(scenario: Scenario, path: Path, options: ExportOptions) -> Exported:
    return Exported(_kml(scenario, path, options.altitude, options.planner))


@_writer("csv", ".csv")
def _csv_writer(scenario: Scenario, path: Path, options: ExportOptions) -> Exported:
    return Exported(_csv(scenario, path, options.altitude))


def writer_of(fmt: str) -> Writer:
    """The registered writer of format ``fmt``; another name is an OutputError."""
    if fmt not in WRITERS:
        raise OutputError("export", "format", f"choose from {', '.join(WRITERS)}", fmt)
    return WRITERS[fmt]


def format_of(file: str) -> str:
    """The export format a file name's suffix stands for (a :data:`WRITERS` entry's suffixes).

    >>> format_of("run/mission.waypoints")
    'wpl'
    """
    suffix = PurePath(file).suffix.lower()
    by_suffix = {s: w.name for w in WRITERS.values() for s in w.suffixes}
    if suffix not in by_suffix:
        raise OutputError(file, "", f"cannot tell the format from the name: give --format or "
                                      f"a file ending in {', '.join(by_suffix)}", suffix or None)
    return by_suffix[suffix]


def _exported(scenario: Scenario, path: Path, fmt: str, options: ExportOptions) -> Exported:
    if options.altitude_frame == "terrain" and not path.is_3d:
        raise OutputError("export", "altitude_frame", "terrain is for a 3-D path; a 2-D path "
                          "flies at --altitude above home", options.altitude_frame)
    if fmt not in MISSION_FORMATS:
        _refuse_mission_options(fmt, options)
    if options.altitude is not None:
        options = replace(options, altitude=check_altitude(options.altitude))
    return writer_of(fmt).write(scenario, path, options)


def _refuse_mission_options(fmt: str, options: ExportOptions) -> None:
    """Refuse, for a GIS format, an option only a flyable mission reads (it would be ignored)."""
    defaults = ExportOptions()
    for name in MISSION_OPTIONS:
        value = getattr(options, name)
        if value != getattr(defaults, name):
            raise OutputError("export", name, f"is an option of the flyable missions "
                              f"({', '.join(MISSION_FORMATS)}), which {fmt} is not", value)


def _regular_file(file: FilePath) -> bool:
    """Whether ``file`` is a regular file that others can sit beside: not a device, a pipe or
    a name under /dev or /proc (``/dev/stdout`` may lead to a regular file)."""
    return file.absolute().parts[1:2] not in (("dev",), ("proc",)) and file.is_file()


def export_path(scenario: Scenario, path: Path, fmt: Format, altitude: float | None = None,
                planner: str = "", *, autopilot: Autopilot = "px4",
                vehicle: Vehicle = "multirotor", acceptance_radius: float | None = None,
                departure_utc: str | None = None,
                altitude_frame: AltitudeFrame = "relative") -> str:
    """The text of ``path`` in ``fmt``; every format but csv needs ``scenario.geo_origin``.

    ``plan`` and ``wpl`` are flyable missions for ``autopilot`` and ``vehicle``
    (:func:`uavplan.outputs.mission.build_mission`); ``altitude`` (default 30) is metres above home
    everywhere for a 2-D path. A 3-D path flies at its own z (give no ``altitude``); its
    missions write them in ``altitude_frame``, ``relative`` (above home) or ``terrain``.

    Examples
    --------
    >>> from uavplan import bundled_scenario, load_scenario
    >>> from uavplan.evaluation.evaluate import path_times
    >>> from uavplan.result import Path
    >>> scenario = load_scenario(bundled_scenario("paper-set1-mobile"))
    >>> waypoints = np.array([scenario.start, scenario.goal])
    >>> path = Path(waypoints, path_times(waypoints, scenario.uav.speed))
    >>> export_path(scenario, path, "wpl").splitlines()[0]
    'QGC WPL 110'
    """
    options = ExportOptions(altitude, planner, autopilot, vehicle, acceptance_radius,
                            departure_utc, altitude_frame)
    return _exported(scenario, path, fmt, options).text


def write_export(scenario: Scenario, path: Path, output: FilePath, fmt: Format | None = None,
                 altitude: float | None = None, planner: str = "", *,
                 autopilot: Autopilot = "px4", vehicle: Vehicle = "multirotor",
                 acceptance_radius: float | None = None, departure_utc: str | None = None,
                 altitude_frame: AltitudeFrame = "relative",
                 inputs: Sequence[FilePath] = ()) -> list[FilePath]:
    """Write ``path`` in ``fmt`` (default: from the name, :func:`format_of`) to ``output``, or
    to standard output for ``-``; the options are :func:`export_path`'s.

    A mission (plan, wpl) written to a regular file gets ``OUTPUT.schedule.json`` beside it:
    the planned time of every waypoint, which the mission file itself cannot hold (a device
    such as /dev/null or /dev/stdout gets none). No file written may be one of ``inputs``.
    Returns the regular files written (standard output and devices are none).
    """
    fmt = fmt or format_of(str(output))
    options = ExportOptions(altitude, planner, autopilot, vehicle, acceptance_radius,
                            departure_utc, altitude_frame)
    exported = _exported(scenario, path, fmt, options)
    beside = [output.with_name(output.name + suffix) for suffix in exported.beside]
    if str(output) != STDOUT:
        for file in [output, *beside]:
            refuse_input(file, inputs)
    write_text(output, exported.text, f"{fmt} file")
    if str(output) == STDOUT or not _regular_file(output):
        return []
    for file, text in zip(beside, exported.beside.values(), strict=True):
        write_text(file, text, file.name.split(".")[-2])
    return [output, *beside]
