"""Flyable autopilot missions from a planned path, for PX4 and ArduPilot.

A planned path is a timed polyline in local metres. A vehicle flies it in AUTO only as a
*mission*: a takeoff to the cruise altitude, a speed change to the planned speed (the timing
that dodges the mobile threats depends on it), the waypoints that matter, and a landing or a
return to launch. This module builds that item sequence once, independent of file format;
``export`` writes it as a QGroundControl ``.plan`` or a ``QGC WPL 110`` file and ``link``
uploads it over MAVLink.

Conventions (docs/model.md, "Missions"):

- Altitudes of mission items are metres above home (``MAV_FRAME_GLOBAL_RELATIVE_ALT``); home
  is the start point at ``geo_origin.alt``, which is AMSL.
- A 3-D path carries its own altitudes: map z is metres above ``geo_origin.alt`` (the datum of
  the heightmap too), and home is the ground under the start (z 0 without terrain, the
  heightmap's height with it). Each waypoint flies at its own z, written above home
  (``altitude_frame: relative``, the default) or, in a terrain scenario, above the ground
  under it (``altitude_frame: terrain``, ``MAV_FRAME_GLOBAL_TERRAIN_ALT``: the autopilot then
  follows its own terrain data); the takeoff climbs to the first waypoint's altitude.
- Waypoints are the path's vertices after merging collinear lattice steps; the merged path is
  checked with the evaluator and refused if it is not feasible.
- The acceptance radius is the largest that keeps the flown corner-cut inside the path's
  clearance: a vehicle that switches to the next waypoint within ``R`` of the current one
  leaves the polyline by at most ``R``. It is at most half the shortest leg (so no waypoint is
  skipped) and at most the smaller of the static and mobile clearances the evaluator reports.
  A vehicle that cannot fly so tight a radius (a fixed wing's turn radius ``v² / (g tan φ)``)
  is refused with a one-line error.
- Timing: the mission flies each leg at its planned ground speed (a DO_CHANGE_SPEED after the
  takeoff, and another wherever the speed changes: under ``time_model: step`` a diagonal
  lattice step is flown √2 times faster than an axis step, and merged legs never mix the
  two); each waypoint's planned time goes to a companion schedule. On ArduPilot a departure
  time of day becomes a ``MAV_CMD_NAV_DELAY`` (time-of-day form) after the takeoff; PX4
  delays by seconds only, so a time of day is refused there.
"""

from __future__ import annotations

import math
import re
from dataclasses import asdict, dataclass, field
from typing import Literal

import numpy as np

from uavplan.errors import OutputError
from uavplan.evaluation.evaluate import evaluate
from uavplan.model.geodesy import to_geodetic
from uavplan.model.scenario import Scenario
from uavplan.result import Path
from uavplan.world.core import Problem
from uavplan.world.geometry import polyline_lengths

__all__ = ["ALTITUDE_FRAMES", "AUTOPILOTS", "MAX_ALTITUDE_M", "VEHICLES", "Mission",
           "MissionItem", "acceptance_floor", "arrivals_and_holds", "build_mission",
           "check_altitude", "check_path_dimensions", "home_item", "merge_collinear",
           "waypoint_altitudes", "with_cruise_altitude", "wpl_text"]

Autopilot = Literal["px4", "ardupilot"]
AltitudeFrame = Literal["relative", "terrain"]
ALTITUDE_FRAMES: tuple[str, ...] = ("relative", "terrain")
#: The cruise altitude of a 2-D path when none is given (m above home).
DEFAULT_ALTITUDE_M = 30.0
Vehicle = Literal["multirotor", "fixed-wing", "vtol"]
AUTOPILOTS: tuple[str, ...] = ("px4", "ardupilot")
VEHICLES: tuple[str, ...] = ("multirotor", "fixed-wing", "vtol")

# MAVLink common.xml values (checked against pymavlink's dialect in the tests).
MAV_CMD_NAV_WAYPOINT = 16
MAV_CMD_NAV_RETURN_TO_LAUNCH = 20
MAV_CMD_NAV_LAND = 21
MAV_CMD_NAV_TAKEOFF = 22
MAV_CMD_NAV_VTOL_TAKEOFF = 84
MAV_CMD_NAV_VTOL_LAND = 85
MAV_CMD_NAV_DELAY = 93
MAV_CMD_DO_CHANGE_SPEED = 178
MAV_FRAME_GLOBAL = 0
MAV_FRAME_MISSION = 2
MAV_FRAME_GLOBAL_RELATIVE_ALT = 3
MAV_FRAME_GLOBAL_TERRAIN_ALT = 10
SPEED_TYPE_GROUNDSPEED = 1
MAV_AUTOPILOT = {"px4": 12, "ardupilot": 3}
MAV_TYPE = {"multirotor": 2, "fixed-wing": 1, "vtol": 20}

#: Highest cruise altitude accepted (m above home); higher is almost surely a unit mistake.
MAX_ALTITUDE_M = 10_000.0
#: Smallest acceptance radius a multirotor autopilot takes: PX4 NAV_ACC_RAD and ArduPilot
#: WPNAV_RADIUS both stop at 5 cm.
MULTIROTOR_MIN_RADIUS_M = 0.05
#: Relative amount by which the radius a path allows may fall short of the vehicle's floor
#: and still be the floor: what rounding takes from half a leg or a clearance computed in
#: floating point, far below any distance the autopilot resolves.
RADIUS_ROUNDING = 1e-9
#: Seconds a hold may differ from a whole number and still be that number for ArduPilot (the
#: planned times it is the difference of carry the clock's rounding).
HOLD_TOLERANCE_S = 1e-6
#: Relative difference under which two legs fly at one speed (their times carry the rounding
#: of the scenario's clock).
SPEED_TOLERANCE = 1e-6
#: Default roll limits of the fixed-wing controllers (PX4 FW_R_LIM, ArduPlane ROLL_LIMIT_DEG).
FIXED_WING_ROLL_LIMIT_DEG = {"px4": 50.0, "ardupilot": 45.0}
#: Takeoff pitch for fixed wings (NAV_TAKEOFF param 1), degrees.
FIXED_WING_TAKEOFF_PITCH_DEG = 15.0
GRAVITY = 9.80665


@dataclass(frozen=True)
class MissionItem:
    """One MAVLink mission item: ``command`` with params 1–4, position (param 5–7)."""

    command: int
    frame: int
    params: tuple[float, float, float, float]
    lat: float
    lon: float
    alt: float


def home_item(lat: float, lon: float, alt: float) -> MissionItem:
    """The home position as a mission item (absolute frame, AMSL): item 0 of a WPL file and of
    an ArduPilot upload."""
    return MissionItem(MAV_CMD_NAV_WAYPOINT, MAV_FRAME_GLOBAL, (0.0, 0.0, 0.0, 0.0), lat, lon,
                       alt)


def wpl_text(items: list[MissionItem]) -> str:
    """``QGC WPL 110`` text of ``items`` numbered from 0, item 0 marked current (home)."""
    rows = ["QGC WPL 110"]
    for seq, item in enumerate(items):
        rows.append("\t".join(str(v) for v in (
            seq, int(seq == 0), item.frame, item.command, *item.params, f"{item.lat:.9f}",
            f"{item.lon:.9f}", item.alt, 1)))
    return "\n".join(rows) + "\n"


@dataclass(frozen=True)
class Mission:
    """A mission ready to write or upload: ``items`` exclude the home position; ``path`` is the
    merged path its waypoint items fly, in map metres with the planned times of arrival (a
    wait is one waypoint item held for its duration, so after a hold the next leg lasts the
    hold and the flight: ``path`` is the schedule's, not a path to re-evaluate). ``speed`` is
    the ground speed set after the takeoff, that of the first leg; a later leg planned at
    another speed has its own DO_CHANGE_SPEED after the waypoint it leaves."""

    autopilot: Autopilot
    vehicle: Vehicle
    home: tuple[float, float, float]
    items: tuple[MissionItem, ...]
    cruise_altitude: float
    speed: float
    acceptance_radius: float
    path: Path
    departure_utc: str | None = None
    parameters: dict[str, float] = field(default_factory=dict)
    altitude_frame: AltitudeFrame = "relative"

    def schedule(self) -> dict[str, object]:
        """The companion schedule: when each waypoint item is to be reached (scenario clock),
        the ground speed it leaves at where that changes, and the vehicle parameters the
        mission relies on."""
        return {
            "autopilot": self.autopilot, "vehicle": self.vehicle,
            "altitude_reference": ("metres above the ground under each waypoint (terrain frame)"
                                   if self.altitude_frame == "terrain" else
                                   f"metres above home ({self.home[2]:.3f} m AMSL)"),
            "home": list(self.home), "cruise_altitude_m": self.cruise_altitude,
            "speed_m_s": self.speed, "acceptance_radius_m": self.acceptance_radius,
            "departure_utc": self.departure_utc, "parameters": self.parameters,
            "waypoints": self._timed_waypoints(),
        }

    def _timed_waypoints(self) -> list[dict[str, object]]:
        """Each waypoint item with its planned time of arrival, its hold, and the speed a
        DO_CHANGE_SPEED right after it sets for the next leg."""
        entries: list[dict[str, object]] = []
        times = iter(self.path.times.tolist())
        for seq, item in enumerate(self.items, start=1):
            if item.command == MAV_CMD_NAV_WAYPOINT:
                entries.append({"item": seq, "lat": item.lat, "lon": item.lon, "alt_m": item.alt,
                                "t_s": next(times)}
                               | ({"hold_s": item.params[0]} if item.params[0] else {}))
            elif item.command == MAV_CMD_DO_CHANGE_SPEED and entries:
                entries[-1]["leaves_at_m_s"] = item.params[1]
        return entries

    def to_dict(self) -> dict[str, object]:
        """JSON-ready form (items as dicts)."""
        data = asdict(self)
        data["items"] = [asdict(item) for item in self.items]
        data["path"] = self.path.to_dict()
        return data


def check_altitude(altitude: float | None, source: str = "export") -> float:
    """The cruise altitude above home (None: :data:`DEFAULT_ALTITUDE_M`), refused unless
    0 < altitude ≤ MAX_ALTITUDE_M."""
    if altitude is None:
        return DEFAULT_ALTITUDE_M
    if not (math.isfinite(altitude) and 0 < altitude <= MAX_ALTITUDE_M):
        raise OutputError(source, "altitude", f"must be above 0 and at most "
                          f"{MAX_ALTITUDE_M:g} m above home", altitude)
    return float(altitude)


def merge_collinear(path: Path, tolerance: float = 1e-9) -> Path:
    """``path`` without the interior vertices where it goes straight on at the same speed
    (same heading and ground speed before and after): positions and times of the flight are
    unchanged. A diagonal lattice step of ``time_model: step`` is flown faster than an axis
    step, so a run of diagonals never merges with the axis leg it continues."""
    points = np.asarray(path.waypoints, dtype=float)
    if len(points) <= 2:
        return path
    times = np.asarray(path.times, dtype=float)
    space = np.pad(points, ((0, 0), (0, 3 - points.shape[1])))  # (N, 3): z 0 on a plane
    steps, lengths = np.diff(space, axis=0), polyline_lengths(space)
    before, after = steps[:-1], steps[1:]
    cross = np.linalg.norm(np.cross(before, after), axis=1)
    scale = lengths[:-1] * lengths[1:]
    dot = (before * after).sum(axis=1)
    speeds = _speeds(lengths, np.diff(times))
    straight = ((np.abs(cross) <= tolerance * np.maximum(scale, 1e-300)) & (dot > 0)
                & ~_speed_changes(speeds[:-1], speeds[1:]))
    keep = np.concatenate([[True], ~straight, [True]])
    return Path(points[keep], times[keep])


def _speeds(lengths: np.ndarray, seconds: np.ndarray) -> np.ndarray:
    """Ground speed of legs of ``lengths`` flown in ``seconds`` (0 for a wait in place)."""
    return np.divide(lengths, seconds, out=np.zeros_like(lengths), where=seconds > 0)


def _speed_changes(current: np.ndarray, following: np.ndarray) -> np.ndarray:
    """Whether each ``following`` speed differs from the ``current`` one beyond
    :data:`SPEED_TOLERANCE`."""
    return np.abs(following - current) > SPEED_TOLERANCE * np.maximum(current, following)


def leg_speeds(path: Path, holds: np.ndarray, speed: float) -> np.ndarray:
    """The ground speed of each leg of a mission's ``path`` (waypoints with their times of
    arrival, each held ``holds`` seconds before leaving): length over the time from leaving
    one waypoint to reaching the next; a leg flown at the UAV's ``speed`` reads that speed
    exactly."""
    seconds = np.diff(np.asarray(path.times, dtype=float)) - holds[:-1]
    speeds = _speeds(polyline_lengths(path.waypoints), seconds)
    return np.where(_speed_changes(np.full_like(speeds, speed), speeds), speeds, speed)


def arrivals_and_holds(path: Path) -> tuple[Path, np.ndarray]:
    """The waypoints a mission flies to, with the time of arrival at each and the seconds to
    hold there (NAV_WAYPOINT's param 1): a run of equal waypoints, a wait in place, becomes
    one waypoint held for the run's duration."""
    points = np.asarray(path.waypoints, dtype=float)
    times = np.asarray(path.times, dtype=float)
    arrived = np.concatenate([[True], np.any(points[1:] != points[:-1], axis=1)])
    first = np.flatnonzero(arrived)
    leave = np.append(first[1:] - 1, len(points) - 1)
    return Path(points[first], times[first]), times[leave] - times[first]


def acceptance_floor(autopilot: Autopilot, vehicle: Vehicle, speed: float) -> float:
    """The smallest acceptance radius the vehicle can honour: a multirotor's autopilot limit,
    or a fixed wing's turn radius v² / (g tan φ_max) at the controller's default roll limit."""
    if vehicle == "multirotor":
        return MULTIROTOR_MIN_RADIUS_M
    roll = math.radians(FIXED_WING_ROLL_LIMIT_DEG[autopilot])
    return max(MULTIROTOR_MIN_RADIUS_M, speed * speed / (GRAVITY * math.tan(roll)))


def _allowed_radius(scenario: Scenario, path: Path) -> float:
    """The largest acceptance radius that keeps the flight within the path's clearance: to
    static circles, polygons and mobile cores (as the evaluator reports them) and to blocked
    occupancy cells, and at most half the shortest leg."""
    problem = Problem.from_scenario(scenario)
    metrics = evaluate(problem, path.waypoints, path.times)
    if not metrics.feasible:
        raise OutputError(scenario.name, "path", f"the path to export is not feasible: "
                          f"{metrics.violation}")
    legs = polyline_lengths(path.waypoints)
    legs = legs[legs > 0]  # a wait in place is no leg
    ground = problem.validity.segment_ground_gap(path.waypoints[:-1], path.waypoints[1:])
    limits = [0.5 * float(legs.min())]
    limits += [c for c in (metrics.min_static_clearance, metrics.min_mobile_clearance,
                           max(0.0, float(ground.min())))
               if c is not None and math.isfinite(c)]
    cells = problem.obstacles.segment_cell_clearance(
        path.waypoints[:-1, :2], path.waypoints[1:, :2],
        reach=min(limits) + scenario.uav.radius)
    return min(min(limits), float(cells.min()))


def with_cruise_altitude(waypoints: np.ndarray, cruise: float) -> np.ndarray:
    """(N, 3) points: a 3-D path's own, or a 2-D path's at ``cruise`` metres (its z column
    when it has one, else the cruise altitude), so that one mission builder serves both."""
    points = np.asarray(waypoints, dtype=float)
    return np.column_stack([points, np.full(len(points), cruise)])[:, :3]


def waypoint_altitudes(scenario: Scenario, waypoints: np.ndarray,
                       frame: AltitudeFrame = "relative") -> tuple[np.ndarray, int, float]:
    """Each 3-D waypoint's mission altitude in ``frame``, the MAVLink frame that says so, and
    home's AMSL height (docs/model.md, "Missions" and "3-D"): ``relative`` is z less the
    ground under the start (0 without terrain), ``terrain`` z less the ground under each
    waypoint (a terrain scenario only)."""
    from uavplan.model.terrain import terrain_from_scenario

    if scenario.geo_origin is None:
        raise OutputError(scenario.name, "geo_origin",
                          "a mission needs the scenario's geo_origin {lat, lon, alt}")
    points = np.asarray(waypoints, dtype=float)
    ground = terrain_from_scenario(scenario)
    home_ground = 0.0 if ground is None else float(ground.height_at(points[0, 0], points[0, 1]))
    if frame == "terrain":
        if ground is None:
            raise OutputError(scenario.name, "altitude_frame", "the terrain frame needs a "
                              "scenario with terrain", frame)
        heights = points[:, 2] - ground.height_at(points[:, 0], points[:, 1])
        mav_frame = MAV_FRAME_GLOBAL_TERRAIN_ALT
    elif frame == "relative":
        heights = points[:, 2] - home_ground
        mav_frame = MAV_FRAME_GLOBAL_RELATIVE_ALT
    else:
        raise OutputError("export", "altitude_frame", f"choose from "
                          f"{', '.join(ALTITUDE_FRAMES)}", frame)
    if not (np.isfinite(heights).all() and np.abs(heights).max() <= MAX_ALTITUDE_M):
        raise OutputError("export", "path", f"waypoint altitudes must be finite and within "
                          f"±{MAX_ALTITUDE_M:g} m of the reference")
    if heights[0] <= 0:
        raise OutputError("export", "path", f"the first waypoint is not above the "
                          f"{'ground' if frame == 'terrain' else 'home'}: nothing to take off "
                          "to", float(heights[0]))
    return heights, mav_frame, scenario.geo_origin.alt + home_ground


def check_path_dimensions(scenario: Scenario, path: Path, altitude: float | None) -> None:
    """Refuse a 2-D path for a 3-D scenario and the reverse, and a cruise altitude for a 3-D
    path (which carries its own)."""
    dims, expected = path.waypoints.shape[1], len(scenario.start)
    if dims != expected:
        raise OutputError(scenario.name, "path", f"the path is {dims}-D but the scenario is "
                          f"{expected}-D")
    if path.is_3d and altitude is not None:
        raise OutputError("export", "altitude", "a 3-D path carries its own altitudes: give "
                          "no cruise altitude", altitude)


def _departure_item(autopilot: Autopilot, departure_utc: str) -> MissionItem:
    """``MAV_CMD_NAV_DELAY`` until ``HH:MM:SS`` UTC (ArduPilot only)."""
    if autopilot != "ardupilot":
        raise OutputError("export", "departure_utc", "PX4 missions can wait a number of "
                          "seconds only, not until a time of day; start the mission on time "
                          "or use --autopilot ardupilot", departure_utc)
    clock = re.fullmatch(r"([0-9]{2}):([0-9]{2}):([0-9]{2})", departure_utc)
    if clock is None:
        raise OutputError("export", "departure_utc", "expected HH:MM:SS", departure_utc)
    hour, minute, second = (int(part) for part in clock.groups())
    if not (0 <= hour < 24 and 0 <= minute < 60 and 0 <= second < 60):
        raise OutputError("export", "departure_utc", "expected HH:MM:SS", departure_utc)
    return MissionItem(MAV_CMD_NAV_DELAY, MAV_FRAME_MISSION,
                       (-1.0, float(hour), float(minute), float(second)), 0.0, 0.0, 0.0)


def _takeoff(autopilot: Autopilot, vehicle: Vehicle, lat: float, lon: float,
             altitude: float, frame: int = MAV_FRAME_GLOBAL_RELATIVE_ALT) -> MissionItem:
    """Takeoff over the start: ArduPilot takes off where it stands (lat/lon 0), PX4 to the
    item's position."""
    command = MAV_CMD_NAV_VTOL_TAKEOFF if vehicle == "vtol" else MAV_CMD_NAV_TAKEOFF
    pitch = FIXED_WING_TAKEOFF_PITCH_DEG if vehicle == "fixed-wing" else 0.0
    if autopilot == "ardupilot":
        lat = lon = 0.0
    return MissionItem(command, frame, (pitch, 0.0, 0.0, math.nan), lat, lon, altitude)


def _ending(vehicle: Vehicle, lat: float, lon: float,
            frame: int = MAV_FRAME_GLOBAL_RELATIVE_ALT) -> MissionItem:
    """Land at the goal (multirotor, VTOL) or return to launch (a fixed wing needs a landing
    approach the planner does not design)."""
    if vehicle == "fixed-wing":
        return MissionItem(MAV_CMD_NAV_RETURN_TO_LAUNCH, MAV_FRAME_MISSION, (0.0, 0.0, 0.0, 0.0),
                           0.0, 0.0, 0.0)
    command = MAV_CMD_NAV_VTOL_LAND if vehicle == "vtol" else MAV_CMD_NAV_LAND
    return MissionItem(command, frame, (0.0, 0.0, 0.0, math.nan), lat, lon, 0.0)


def _whole_seconds(holds: np.ndarray) -> np.ndarray:
    """``holds`` as the whole seconds ArduPilot holds for (it truncates NAV_WAYPOINT's param
    1), refused where a hold is not one: the difference of two planned times of a whole
    number of seconds apart is taken as that number."""
    whole = np.round(holds)
    fractional = np.abs(holds - whole) > HOLD_TOLERANCE_S
    if fractional.any():
        raise OutputError("export", "autopilot", "ArduPilot holds a whole number of seconds at "
                          "a waypoint (it truncates param 1) and the path waits "
                          f"{float(holds[fractional][0]):g} s: export it for PX4, or plan "
                          "waits of whole seconds (h / v a whole number)")
    return whole


def _speed_item(speed: float) -> MissionItem:
    """MAV_CMD_DO_CHANGE_SPEED to ``speed`` m/s over the ground, for the legs that follow."""
    return MissionItem(MAV_CMD_DO_CHANGE_SPEED, MAV_FRAME_MISSION,
                       (float(SPEED_TYPE_GROUNDSPEED), speed, -1.0, 0.0), 0.0, 0.0, 0.0)


def _radius_parameters(autopilot: Autopilot, vehicle: Vehicle, radius: float
                       ) -> dict[str, float]:
    """Vehicle parameters that set the acceptance radius where the autopilot ignores the
    waypoint's own (ArduCopter WPNAV_RADIUS in cm, ArduPlane WP_RADIUS in m)."""
    if autopilot == "px4":
        return {}
    if vehicle == "multirotor":
        return {"WPNAV_RADIUS": round(radius * 100.0, 1)}
    return {"WP_RADIUS": round(radius, 2)}


def build_mission(scenario: Scenario, path: Path, *, autopilot: Autopilot = "px4",
                  vehicle: Vehicle = "multirotor", altitude: float | None = None,
                  acceptance_radius: float | None = None,
                  departure_utc: str | None = None,
                  altitude_frame: AltitudeFrame = "relative") -> Mission:
    """The flyable mission for ``path`` (see the module docstring for every convention):
    a 2-D path at ``altitude`` (default DEFAULT_ALTITUDE_M) above home, a 3-D path at its own
    altitudes in ``altitude_frame``."""
    if scenario.geo_origin is None:
        raise OutputError(scenario.name, "geo_origin",
                          "a mission needs the scenario's geo_origin {lat, lon, alt}")
    check_path_dimensions(scenario, path, altitude)
    if altitude_frame == "terrain" and autopilot == "px4":
        raise OutputError("export", "altitude_frame", "PX4 missions take altitudes above home "
                          "or above mean sea level only (it refuses terrain-frame items): use "
                          "altitude frame relative, or autopilot ardupilot", altitude_frame)
    cruise = check_altitude(altitude)
    merged = merge_collinear(path)
    allowed = _allowed_radius(scenario, merged)
    merged, holds = arrivals_and_holds(merged)
    if vehicle == "fixed-wing" and holds.any():
        raise OutputError("export", "vehicle", "the path waits in place, which a fixed wing "
                          "cannot: plan it for a UAV that cannot hover")
    if autopilot == "ardupilot":
        holds = _whole_seconds(holds)
    speeds = leg_speeds(merged, holds, scenario.uav.speed)
    speed = float(speeds[0])
    fastest = float(speeds.max())
    floor = acceptance_floor(autopilot, vehicle, fastest)
    if floor * (1 - RADIUS_ROUNDING) <= allowed < floor:
        allowed = floor  # a leg of twice the floor, or a clearance of it, as rounding left it
    radius = allowed if acceptance_radius is None else acceptance_radius
    if not (math.isfinite(radius) and floor <= radius <= allowed):
        raise OutputError("export", "acceptance_radius", f"the path allows at most "
                          f"{allowed:.3g} m and a {autopilot} {vehicle} at {fastest:g} m/s "
                          f"needs at least {floor:.3g} m", acceptance_radius)
    lat, lon, _ = to_geodetic(merged.waypoints[:, :2], scenario.geo_origin)
    heights, mav_frame, home_amsl = waypoint_altitudes(
        scenario, with_cruise_altitude(merged.waypoints, cruise), altitude_frame)
    altitude = float(heights[0])
    yaw = math.nan if autopilot == "px4" else 0.0
    items = [_takeoff(autopilot, vehicle, float(lat[0]), float(lon[0]), altitude, mav_frame),
             _speed_item(speed)]
    if departure_utc is not None:
        items.append(_departure_item(autopilot, departure_utc))
    changes = np.concatenate([[False], _speed_changes(speeds[:-1], speeds[1:]), [False]])
    for a, o, h, hold, change, following in zip(lat, lon, heights, holds.tolist(), changes,
                                                np.append(speeds, speed), strict=True):
        items.append(MissionItem(MAV_CMD_NAV_WAYPOINT, mav_frame, (hold, radius, 0.0, yaw),
                                 float(a), float(o), float(h)))
        if change:  # the next leg flies at another speed (a diagonal step of time_model: step)
            items.append(_speed_item(float(following)))
    items.append(_ending(vehicle, float(lat[-1]), float(lon[-1]), mav_frame))
    return Mission(autopilot, vehicle, (float(lat[0]), float(lon[0]), home_amsl),
                   tuple(items), altitude, speed, radius, merged, departure_utc,
                   _radius_parameters(autopilot, vehicle, radius), altitude_frame)
