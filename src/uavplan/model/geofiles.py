"""Geographic files and points brought into map metres: ``{lat, lon}`` points, GeoJSON and
KML zones, CSV and GeoJSON tracks (pymap3d through :mod:`uavplan.model.geodesy`). Loaded by
:func:`uavplan.model.geoinput.localize` only when a document has a geographic form, so reading
a plain scenario needs neither numpy nor pymap3d.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from uavplan.errors import ScenarioError, glimpse
from uavplan.model.fields import MAX_MAGNITUDE, MAX_TRAJECTORY_POINTS
from uavplan.model.files import csv_number, csv_rows, parse_json, read_text
from uavplan.model.geodesy import Origin, to_local

__all__ = ["TRACK_READERS", "ZONE_READERS", "local_point", "read_track", "read_zones"]


def local_point(value: dict[str, Any], origin: Origin, source: str, field: str
                 ) -> list[float]:
    keys = set(value)
    if keys != {"lat", "lon"}:
        wrong = (f"unknown key {sorted(keys - {'lat', 'lon'})[0]!r}" if keys - {"lat", "lon"}
                 else f"no {sorted({'lat', 'lon'} - keys)[0]}")
        raise ScenarioError(source, field, f"a lat/lon point is {{lat, lon}} ({wrong})")
    lat, lon = value["lat"], value["lon"]
    if not all(isinstance(v, int | float) and math.isfinite(v) for v in (lat, lon)) or not (
            -90 <= lat <= 90 and -180 <= lon <= 180):
        raise ScenarioError(source, field, "lat must be in [-90, 90] and lon in [-180, 180]",
                            value)
    return [round(float(v), 6) for v in to_local([lat], [lon], origin)[0]]


def _geojson_polygons(text: str, source: str) -> list[Any]:
    """Every Polygon (and each part of a MultiPolygon) of a GeoJSON document: rings of
    ``[lon, lat]``, the exterior first (their shapes are checked by :func:`_rings`)."""
    stack, polygons = [parse_json(text, source)], []
    while stack:
        node = stack.pop()
        if not isinstance(node, dict):
            continue
        kind = node.get("type")
        if kind == "FeatureCollection":
            stack.extend(reversed(_members(node, "features", source)))
        elif kind == "Feature":
            stack.append(node.get("geometry"))
        elif kind == "GeometryCollection":
            stack.extend(reversed(_members(node, "geometries", source)))
        elif kind == "Polygon":
            polygons.append(node.get("coordinates"))
        elif kind == "MultiPolygon":
            polygons.extend(_members(node, "coordinates", source))
    return polygons


def _members(node: dict[str, Any], key: str, source: str) -> list[Any]:
    """``node[key]``, which GeoJSON defines as an array (missing is none)."""
    members = node.get(key, [])
    if not isinstance(members, list):
        raise ScenarioError(source, f"{node['type']}.{key}", "must be a list",
                            type(members).__name__)
    return members


def _numbers_only(position: Any) -> bool:
    """Whether a GeoJSON position holds numbers only (numpy would read ``true`` as 1 and
    ``"5.5"`` as 5.5); a position of another shape is left to the ring's shape check."""
    return not isinstance(position, list) or all(
        isinstance(v, int | float) and not isinstance(v, bool) for v in position)


def _rings(polygon: Any, source: str, field: str) -> list[np.ndarray]:
    """A polygon's rings as float arrays of ``[lon, lat]`` rows, checked: a list of rings,
    the exterior first, each of at least 3 finite positions within [-180, 180] × [-90, 90]."""
    if not isinstance(polygon, list) or not polygon:
        raise ScenarioError(source, field, "a polygon needs an exterior ring of [lon, lat] "
                            "positions", polygon)
    rings = []
    for ring in polygon:
        if isinstance(ring, list) and not all(_numbers_only(position) for position in ring):
            raise ScenarioError(source, field, "a position is a list of numbers, not of strings "
                                "or booleans", ring)
        try:
            array = np.asarray(ring, dtype=float)
        except (ValueError, TypeError):
            array = np.empty((0, 0))
        if array.ndim != 2 or array.shape[1] not in (2, 3) or len(array) < 3:
            raise ScenarioError(source, field, "rings must be lists of at least 3 [lon, lat] "
                                "positions", ring)
        lon, lat = array[:, 0], array[:, 1]
        if not (np.isfinite(array).all() and (np.abs(lon) <= 180).all()
                and (np.abs(lat) <= 90).all()):
            raise ScenarioError(source, field, "lon must be in [-180, 180] and lat in [-90, 90]",
                                ring)
        rings.append(array[:, :2])
    return rings


def _kml_ring(element: ET.Element | None, source: str) -> list[list[float]]:
    text = element.text if element is not None else None
    if not text:
        raise ScenarioError(source, "Polygon", "a ring without coordinates")
    try:
        return [[float(v) for v in triple.split(",")[:2]] for triple in text.split()]
    except ValueError:
        raise ScenarioError(source, "Polygon", "coordinates must be lon,lat[,alt]") from None


def _kml_polygons(text: str, source: str) -> list[Any]:
    """Every KML Polygon: outer boundary then inner boundaries, rings of ``[lon, lat]``. The
    elements are read by their local names, so a file in the OGC KML 2.2 namespace, in Google's
    older ones or in none (as hand-written files often are) reads alike."""
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise ScenarioError(source, "", f"not KML: {exc}") from None
    for element in root.iter():
        if isinstance(element.tag, str):  # comments and processing instructions have none
            element.tag = element.tag.rpartition("}")[2]
    if root.tag != "kml":
        raise ScenarioError(source, "", "not KML: its root element is not <kml>", root.tag)
    polygons = []
    for polygon in root.iter("Polygon"):
        outer = polygon.find("outerBoundaryIs/LinearRing/coordinates")
        inner = polygon.findall("innerBoundaryIs/LinearRing/coordinates")
        polygons.append([_kml_ring(outer, source)] + [_kml_ring(r, source) for r in inner])
    return polygons


def _reader(file: Path, readers: dict[str, Callable[[str, str], Any]], kind: str,
            reference: tuple[str, str]) -> Callable[[str, str], Any]:
    """The reader of ``file``'s format, told by its suffix; a file of another kind (a GPX
    track, say) is refused in one line naming the ``reference`` to it (scenario file, field)
    rather than parsed as the wrong format."""
    reader = readers.get(file.suffix.lower())
    if reader is None:
        raise ScenarioError(*reference, f"a {kind}'s suffix tells its format, one of "
                            f"{', '.join(readers)}", file.name)
    return reader


def read_zones(file: Path, origin: Origin, reference: tuple[str, str]
               ) -> list[dict[str, Any]]:
    """The polygons of a GeoJSON or KML file (by its suffix, :data:`ZONE_READERS`) as zones
    in map metres (``{"polygon": [[x, y], ...], "holes": [[[x, y], ...], ...]}``);
    ``reference``: the scenario file and field that name it."""
    source = str(file)
    reader = _reader(file, ZONE_READERS, "zone file", reference)
    polygons = reader(read_text(file, "zone file"), source)
    if not polygons:
        raise ScenarioError(source, "", "has no Polygon or MultiPolygon")
    zones = []
    for number, polygon in enumerate(polygons):
        local = [to_local(r[:, 1], r[:, 0], origin)
                 for r in _rings(polygon, source, f"polygon {number}")]
        local = [ring[:-1] if len(ring) > 1 and np.allclose(ring[0], ring[-1]) else ring
                 for ring in local]
        zones.append({"polygon": local[0].round(6).tolist(),
                      "holes": [ring.round(6).tolist() for ring in local[1:]]})
    return zones


def _geojson_track(text: str, source: str) -> list[list[Any]]:
    """``[t, lat, lon(, alt)]`` of each Point feature of a GeoJSON track, unchecked."""
    document = parse_json(text, source)
    features = document.get("features") if isinstance(document, dict) else None
    if not isinstance(features, list):
        raise ScenarioError(source, "features", "a GeoJSON track is a FeatureCollection of "
                            "Point features with a 't' property")
    rows = []
    for number, feature in enumerate(features):
        try:
            t = feature["properties"]["t"]
            position = feature["geometry"]["coordinates"]
            rows.append([t, position[1], position[0], *position[2:3]])
        except (KeyError, TypeError, IndexError):
            raise ScenarioError(source, f"features[{number}]", "must be a Point feature with "
                                "a 't' property") from None
    return rows


def _csv_track(text: str, source: str) -> list[list[Any]]:
    """``[t, lat, lon(, alt)]`` of each row of a CSV track (header t,lat,lon[,alt], in any
    order, other columns ignored), unchecked."""
    table = csv_rows(text, source)
    header = [name.strip().lower() for name in table[0]] if table else []
    wanted = [name for name in ("t", "lat", "lon", "alt") if name in header]
    if not {"t", "lat", "lon"} <= set(wanted):
        raise ScenarioError(source, "header", "a CSV track needs columns t, lat, lon",
                            glimpse(table[0] if table else ""))
    for name in wanted:
        if header.count(name) > 1:
            raise ScenarioError(source, "header", f"column {name!r} appears more than once")
    columns = [header.index(name) for name in wanted]
    rows = []
    for number, row in enumerate(table[1:], 2):
        if not any(cell.strip() for cell in row):
            continue
        if len(row) < len(header):
            raise ScenarioError(f"{source}:{number}", "", f"expected {len(header)} values",
                                len(row))
        try:
            rows.append([csv_number(row[c]) for c in columns])
        except ValueError:
            raise ScenarioError(f"{source}:{number}", "", f"{', '.join(wanted)} must be "
                                "numbers") from None
    return rows


def _track_rows(file: Path, reference: tuple[str, str]) -> np.ndarray:
    """``[t, lat, lon]`` rows (``[t, lat, lon, alt]`` when every report has an altitude) of a
    CSV or GeoJSON Point track (by its suffix, :data:`TRACK_READERS`), checked: numbers (not
    booleans or text), finite, lat and lon in range, times increasing strictly."""
    source = str(file)
    reader = _reader(file, TRACK_READERS, "track file", reference)
    rows = reader(read_text(file, "track file"), source)
    if not rows:
        raise ScenarioError(source, "", "a track needs at least one report")
    width = len(rows[0])
    for number, row in enumerate(rows):
        if len(row) != width:
            raise ScenarioError(source, f"report {number}", "every report needs an altitude "
                                "when one has")
        for name, value in zip(("t", "lat", "lon", "alt"), row, strict=False):
            if (not isinstance(value, int | float) or isinstance(value, bool)
                    or not math.isfinite(value)):
                raise ScenarioError(source, f"report {number}.{name}", "must be a finite number",
                                    value)
        if not (-90 <= row[1] <= 90 and -180 <= row[2] <= 180):
            raise ScenarioError(source, f"report {number}", "lat must be in [-90, 90] and lon "
                                "in [-180, 180]", row[1:3])
    array = np.asarray(rows, dtype=float)
    if (np.diff(array[:, 0]) <= 0).any():
        raise ScenarioError(source, "t", "report times must increase strictly")
    return array


def read_track(file: Path, origin: Origin, prediction_s: float, reference: tuple[str, str],
               three_d: bool = False) -> list[list[float]]:
    """A track file as a ``[[t, x, y], ...]`` trajectory in map metres: the reports, then one
    knot ``prediction_s`` after the last at the last leg's velocity (constant-velocity
    prediction; a single report stays put).

    In a 3-D scenario (``three_d``) a track with altitudes (AMSL) is ``[[t, x, y, z], ...]``
    with z above ``origin.alt``, the map's datum: the threat is then a sphere at that height.
    Without altitudes it stays a vertical column, as in 2-D, where altitudes are not used.
    ``reference``: the scenario file and field that name the track.
    """
    rows = _track_rows(file, reference)
    source = str(file)
    if len(rows) + (prediction_s > 0) > MAX_TRAJECTORY_POINTS:
        raise ScenarioError(source, "", f"a track may have at most {MAX_TRAJECTORY_POINTS:,} "
                            "reports, its prediction included", len(rows))
    xy = to_local(rows[:, 1], rows[:, 2], origin)
    knots = np.column_stack([rows[:, 0], xy])
    if three_d and rows.shape[1] == 4:
        knots = np.column_stack([knots, rows[:, 3] - origin.alt])
    _check_knots(knots, source, "report")
    if len(knots) >= 2 and prediction_s > 0:
        last, before = knots[-1], knots[-2]
        with np.errstate(over="ignore", invalid="ignore"):  # checked just below
            velocity = (last[1:] - before[1:]) / (last[0] - before[0])
            predicted = np.array([last[0] + prediction_s, *(last[1:] + velocity * prediction_s)])
        _check_knots(predicted[None], source, f"prediction {prediction_s:g} s past the last "
                     "report (at the last two reports' velocity)")
        knots = np.vstack([knots, predicted])
    return knots.round(6).tolist()


def _check_knots(knots: np.ndarray, source: str, what: str) -> None:
    """Every time and map coordinate of a track's ``knots`` is a number a scenario may hold
    (finite, within ±MAX_MAGNITUDE), refused naming the report (or the prediction) in the
    track file rather than a trajectory the user never wrote."""
    bad = ~(np.isfinite(knots) & (np.abs(knots) <= MAX_MAGNITUDE))
    if bad.any():
        row, column = (int(v) for v in np.argwhere(bad)[0])
        name, unit = (("t", "s"), ("x", "m"), ("y", "m"), ("z", "m"))[column]
        where = f"{what} {row}" if what == "report" else what
        raise ScenarioError(source, where, f"{name} in the map must be within "
                            f"±{MAX_MAGNITUDE:g} {unit}", float(knots[row, column]))


#: The zone file formats, by suffix.
ZONE_READERS: dict[str, Callable[[str, str], Any]] = {
    ".geojson": _geojson_polygons, ".json": _geojson_polygons, ".kml": _kml_polygons}
#: The track file formats, by suffix.
TRACK_READERS: dict[str, Callable[[str, str], Any]] = {
    ".csv": _csv_track, ".geojson": _geojson_track, ".json": _geojson_track}
