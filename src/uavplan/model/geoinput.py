"""Geographic input: a scenario document in latitude/longitude and operators' files, brought
into the local map frame before validation.

- Points (``start``, ``goal``, a static threat's or a mobile threat's ``center``) may be given
  as ``{lat, lon}``; they become map metres east and north of ``geo_origin`` (pymap3d).
- ``no_fly_zones`` entries with a ``file`` (GeoJSON Polygon / MultiPolygon features, or KML
  Polygons, in lon/lat) become one zone per polygon, with its holes.
- A mobile threat with a ``track`` file (CSV ``t,lat,lon[,alt]`` or GeoJSON Point features
  with a ``t`` property — e.g. ADS-B reports) becomes a ``trajectory`` through the reports,
  extended at the last report's velocity for ``prediction_s`` seconds.

Every problem is a one-line :class:`ScenarioError` naming the file and the field.
"""

from __future__ import annotations

import copy
import math
from pathlib import Path
from types import ModuleType
from typing import TYPE_CHECKING, Any, NamedTuple

from uavplan.errors import ScenarioError
from uavplan.model.files import regular_file, resolve_reference

if TYPE_CHECKING:
    from uavplan.model.geodesy import Origin

__all__ = ["add_geographic_forms", "localize"]

#: Seconds a track is extended past its last report at the last velocity, unless a threat sets
#: ``prediction_s``.
DEFAULT_PREDICTION_S = 600.0
#: Longest ``prediction_s`` (s): a day.
MAX_PREDICTION_S = 86_400.0


class _Origin(NamedTuple):
    lat: float
    lon: float
    alt: float


def _origin(data: dict[str, Any], source: str, field: str) -> Origin:
    """The document's ``geo_origin``, checked as the scenario model will check it."""
    raw = data.get("geo_origin")
    if not isinstance(raw, dict):
        raise ScenarioError(source, field, "latitude/longitude input needs geo_origin "
                            "{lat, lon, alt}")
    values = [raw.get("lat"), raw.get("lon"), raw.get("alt", 0.0)]
    if not all(isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)
               for v in values) or not (-90 <= values[0] <= 90 and -180 <= values[1] <= 180):
        raise ScenarioError(source, "geo_origin", "must be {lat, lon, alt} in range")
    return _Origin(*(float(v) for v in values))


def _is_geo_point(value: Any) -> bool:
    """Whether ``value`` is meant as a latitude/longitude point (a mapping naming lat or lon;
    :func:`~uavplan.model.geofiles.local_point` holds it to exactly those two keys)."""
    return isinstance(value, dict) and bool({"lat", "lon"} & set(value))


def _geofiles() -> ModuleType:
    """The geographic readers (:mod:`uavplan.model.geofiles`), imported on the first
    geographic form: they need numpy and pymap3d, which a plain scenario does not."""
    from uavplan.model import geofiles

    return geofiles


def localize(data: dict[str, Any], source: str, base_dir: Path | None, confine: bool = False
             ) -> dict[str, Any]:
    """``data`` with every geographic form replaced by its map-frame equivalent (a copy; the
    document is returned unchanged when it has none). Zone and track files resolve as
    :func:`uavplan.model.files.resolve_reference` says (``confine``: within ``base_dir``)."""
    if not isinstance(data, dict):
        return data
    out = copy.copy(data)
    for field in ("start", "goal"):
        if _is_geo_point(out.get(field)):
            out[field] = _geofiles().local_point(out[field], _origin(out, source, field),
                                                 source, field)
    for group in ("static_threats", "mobile_threats"):
        threats = out.get(group)
        if not isinstance(threats, list):
            continue
        out[group] = [dict(t) if isinstance(t, dict) else t for t in threats]
        for i, threat in enumerate(out[group]):
            if isinstance(threat, dict) and _is_geo_point(threat.get("center")):
                field = f"{group}[{i}].center"
                origin = _origin(out, source, field)
                threat["center"] = _geofiles().local_point(threat["center"], origin, source,
                                                           field)
    mobile = out.get("mobile_threats")
    for i, threat in enumerate(mobile if isinstance(mobile, list) else []):
        if isinstance(threat, dict) and "track" in threat:
            field = f"mobile_threats[{i}].track"
            if "trajectory" in threat:
                raise ScenarioError(source, f"mobile_threats[{i}]", "give either track or "
                                    "trajectory, not both")
            track = regular_file(resolve_reference(threat.pop("track"), base_dir, source, field,
                                                   confine), "track file", source, field)
            prediction = threat.pop("prediction_s", DEFAULT_PREDICTION_S)
            if (not isinstance(prediction, int | float) or isinstance(prediction, bool)
                    or not 0 <= prediction <= MAX_PREDICTION_S):
                raise ScenarioError(source, f"mobile_threats[{i}].prediction_s",
                                    f"must be seconds in [0, {MAX_PREDICTION_S:g}]", prediction)
            threat["trajectory"] = _geofiles().read_track(
                track, _origin(out, source, field), prediction, (source, field),
                three_d=out.get("altitude") is not None)
    zones = out.get("no_fly_zones")
    if isinstance(zones, list) and any(isinstance(z, dict) and "file" in z for z in zones):
        expanded = []
        for i, zone in enumerate(zones):
            if isinstance(zone, dict) and "file" in zone:
                field = f"no_fly_zones[{i}].file"
                extra = sorted(set(zone) - {"file"})
                if extra:
                    raise ScenarioError(source, f"no_fly_zones[{i}].{extra[0]}", "unknown field "
                                        "beside file (a zone file's polygons are used as they "
                                        "are)")
                file = regular_file(resolve_reference(zone["file"], base_dir, source, field,
                                                      confine), "zone file", source, field)
                expanded += _geofiles().read_zones(file, _origin(out, source, field),
                                                   (source, field))
            else:
                expanded.append(zone)
        out["no_fly_zones"] = expanded
    return out


def add_alternative(field: dict[str, Any], alternative: dict[str, Any]) -> None:
    """Let a field of a JSON Schema (in place) also take ``alternative``, a form loading turns
    into one the model holds: its type becomes ``anyOf`` its forms so far and that one."""
    forms = field.pop("anyOf", None) or [
        {k: field.pop(k) for k in list(field) if k not in ("title", "default")}]
    field["anyOf"] = [*forms, alternative]


def add_geographic_forms(schema: dict[str, Any]) -> None:
    """Extend the scenario model's JSON Schema (in place) with the forms :func:`localize`
    accepts before validation: ``{lat, lon}`` for start, goal and threat centres, a mobile
    threat's ``track`` and ``prediction_s``, and a ``{file}`` entry of ``no_fly_zones``. The
    schema then describes every file ``validate`` accepts (their values' finer rules, such as
    needing ``geo_origin``, stay with ``validate``)."""
    defs = schema["$defs"]
    defs["GeoPoint"] = {
        "type": "object", "title": "GeoPoint", "additionalProperties": False,
        "description": "A WGS-84 position, turned into map metres east and north of "
                       "geo_origin",
        "required": ["lat", "lon"],
        "properties": {"lat": {"type": "number", "minimum": -90, "maximum": 90},
                       "lon": {"type": "number", "minimum": -180, "maximum": 180}}}
    defs["ZoneFile"] = {
        "type": "object", "title": "ZoneFile", "additionalProperties": False,
        "description": "Every polygon of a GeoJSON or KML file (lon/lat), one zone each",
        "required": ["file"], "properties": {"file": {"type": "string", "minLength": 1}}}
    geo_point = {"$ref": "#/$defs/GeoPoint"}
    for properties in (schema["properties"], defs["StaticThreat"]["properties"],
                       defs["MobileThreat"]["properties"]):
        for name in ("start", "goal", "center"):
            if name in properties:
                add_alternative(properties[name], geo_point)
    defs["MobileThreat"]["properties"] |= {
        "track": {"type": "string", "minLength": 1, "title": "Track",
                  "description": "A CSV (t,lat,lon[,alt]) or GeoJSON file of reports, "
                                 "becoming the trajectory"},
        "prediction_s": {"type": "number", "minimum": 0, "maximum": MAX_PREDICTION_S,
                         "default": DEFAULT_PREDICTION_S, "title": "Prediction S"}}
    zones = schema["properties"]["no_fly_zones"]
    zones["items"] = {"anyOf": [zones["items"], {"$ref": "#/$defs/ZoneFile"}]}
