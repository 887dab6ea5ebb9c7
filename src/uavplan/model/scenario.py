"""The scenario: what the UAV must fly through (docs/model.md §1).

A scenario is a frozen, strictly validated value read from YAML, JSON or TOML. Every problem
with a file is raised as :class:`ScenarioError`, whose text is one line
``FILE: field.path: problem (got VALUE)``; syntax errors name ``line:column``.
"""

import itertools
import math
import unicodedata
import warnings
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, Literal, Self

from pydantic import (
    Field,
    StrictBool,
    ValidationError,
    ValidationInfo,
    field_validator,
    model_validator,
)

from uavplan.errors import ScenarioError, printable
from uavplan.model.fields import (
    MAX_TRAJECTORY_POINTS,
    Finite,
    NonNegative,
    Positive,
    Speed,
    StartTime,
    StrictModel,
    ThreatRadius,
)
from uavplan.model.files import confined_by_default, read_text, resolve_reference
from uavplan.model.fleet import Fleet
from uavplan.model.heightfile import extent_covers
from uavplan.model.messages import AtFieldError, first_error
from uavplan.model.objective import LinearForm, Objective, ObjectiveTerm, linear_form
from uavplan.model.parsing import MAX_SCENARIO_BYTES, parse_document
from uavplan.model.terrainfile import checked_heightmap_extent, ground_heights

if TYPE_CHECKING:
    import numpy as np

__all__ = [
    "AXES",
    "BAND_TOLERANCE",
    "SCHEMA_VERSION",
    "UAV",
    "Altitude",
    "ClimbLimitWarning",
    "GeoOrigin",
    "GridSpec",
    "MapBounds",
    "MobileThreat",
    "NoFlyZone",
    "Occupancy",
    "Scenario",
    "ScenarioError",
    "StaticThreat",
    "Terrain",
    "load_scenario",
    "scenario_from_dict",
    "scenario_json_schema",
]

SCHEMA_VERSION = 1

#: Most static and mobile threats in one scenario (trajectory points per mobile threat:
#: :data:`~uavplan.model.fields.MAX_TRAJECTORY_POINTS`).
MAX_STATIC_THREATS = 10_000
MAX_MOBILE_THREATS = 1_000
#: Most lattice cells along the map's longer side (or altitude levels in the band): a finer
#: resolution is a typo, far beyond any memory, whose node count no float could hold.
MAX_CELLS_PER_SIDE = 10**9
#: Smallest area of a no-fly polygon per squared metre of its perimeter (a square has 1/16):
#: below it the polygon is a sliver of (nearly) collinear points, a digitising mistake whose
#: inflated outline depends on rounding.
MIN_ZONE_THINNESS = 1e-9
#: Distance (m) within which two points are one: a path ends "at" the goal within it, and a
#: goal this close to the start is refused.
POINT_TOLERANCE = 1e-6
#: How far (m) a height above the ground may lie outside a band over the ground and still be
#: in it (the scenario's start and goal, the lattice's nodes and moves, the evaluator): a point
#: placed at ``ground + min`` reads back as ``(ground + min) − ground``, which rounding may put
#: a last bit under ``min``.
BAND_TOLERANCE = 1e-9
#: The names of a point's coordinates, in order: a scenario's points and a path's waypoints
#: have the first ``dims`` of them.
AXES = ("x", "y", "z")

Point = tuple[Finite, Finite]
#: A point or vector [x, y], or [x, y, z] in a scenario with an ``altitude`` block.
Position = Annotated[tuple[Finite, ...], Field(min_length=2, max_length=3)]
#: A trajectory point [t, x, y], or [t, x, y, z] in a scenario with an ``altitude`` block.
TimedPosition = Annotated[tuple[Finite, ...], Field(min_length=3, max_length=4)]
#: A climb or descent angle limit (degrees above or below the horizontal; 90 = none).
Angle = Annotated[float, Field(strict=True, allow_inf_nan=False, gt=0, le=90)]


#: A JSON Schema pattern that finds what one line of text may not hold: a control character
#: (Unicode's Cc) or a line or paragraph separator, as :meth:`Scenario._one_line` checks (a
#: search, not an anchored match: Python's ``$`` also matches before a final newline).
LINE_BREAKING_PATTERN = "[\\u0000-\\u001f\\u007f-\\u009f\\u2028\\u2029]"


class MapBounds(StrictModel):
    """The rectangle a path may not leave, in the original frame xoy."""

    xmin: Finite
    xmax: Finite
    ymin: Finite
    ymax: Finite

    @model_validator(mode="after")
    def _ordered(self) -> Self:
        if not self.xmin < self.xmax:
            raise ValueError(f"xmin must be below xmax (got xmin={self.xmin}, xmax={self.xmax})")
        if not self.ymin < self.ymax:
            raise ValueError(f"ymin must be below ymax (got ymin={self.ymin}, ymax={self.ymax})")
        return self

    def contains(self, point: "Point | np.ndarray", tol: float = 1e-9) -> bool:
        """True when ``point`` lies in the closed rectangle (with a small tolerance)."""
        x, y = float(point[0]), float(point[1])
        return (self.xmin - tol <= x <= self.xmax + tol
                and self.ymin - tol <= y <= self.ymax + tol)


class UAV(StrictModel):
    """Constant ground speed, the safety margin added to every threat radius, and whether the
    vehicle can hover: hold its position for a while (a multirotor), which lets a planner wait
    in place and the evaluator accept a path that does (docs/model.md, "Waiting")."""

    speed: Speed = 1.0
    radius: NonNegative = 0.0
    can_hover: StrictBool = False


class GridSpec(StrictModel):
    """Planning lattice: cell size h and frame (``aligned`` is the paper's eq. 1)."""

    resolution: Positive = 0.5
    frame: Literal["aligned", "map"] = "aligned"


class Costs(StrictModel):
    """Weights of the cost terms: w_F of eq. 10, and the cost of each second spent hovering
    (added to eq. 8; 0, the default, leaves waiting free but for its threat exposure)."""

    fuel_weight: NonNegative = 1.0
    hover_weight: NonNegative = 0.0


class GeoOrigin(StrictModel):
    """Where map point (0, 0) lies on Earth (WGS-84); map x points east, y north."""

    lat: Annotated[float, Field(strict=True, allow_inf_nan=False, ge=-90, le=90)]
    lon: Annotated[float, Field(strict=True, allow_inf_nan=False, ge=-180, le=180)]
    alt: Finite = 0.0


class StaticThreat(StrictModel):
    """A no-fly circle of radius r with an APF repulsion range R_s beyond its rim (eq. 20).

    In a scenario with an ``altitude`` block it is a volume: a vertical cylinder from
    ``z_min`` to ``z_max`` (each unbounded when not given: without either it is an infinite
    column, the 2-D meaning), or with ``shape: dome`` a hemisphere of radius r centred at
    (x, y, z_min), a radar dome (``z_min`` required, no ``z_max``). ``shape`` not given is a
    cylinder.
    """

    center: Point
    radius: Positive
    influence: NonNegative = 0.0
    z_min: Finite | None = None
    z_max: Finite | None = None
    shape: Literal["cylinder", "dome"] | None = None

    @model_validator(mode="after")
    def _vertical_extent(self) -> Self:
        if self.shape == "dome":
            if self.z_min is None:
                raise ValueError("a dome needs z_min, the height of its centre")
            if self.z_max is not None:
                raise ValueError("a dome ends r above z_min: give no z_max")
        elif (self.z_min is not None and self.z_max is not None
              and not self.z_min < self.z_max):
            raise ValueError(f"z_min must be below z_max (got z_min={self.z_min}, "
                             f"z_max={self.z_max})")
        return self

    @property
    def is_volume(self) -> bool:
        """True when the threat has a vertical extent (it is not an infinite column)."""
        return self.z_min is not None or self.z_max is not None or self.shape is not None


class MobileThreat(StrictModel):
    """A moving threat: cost inside ``radius`` (eq. 9), hard inside ``core_radius``.

    Motion is either constant velocity from ``center`` at t = 0, or a piecewise-linear
    ``trajectory`` of ``[t, x, y]`` points (held at its ends). With an ``altitude`` block the
    centre may be [x, y, z], the velocity [vx, vy, vz] and the points [t, x, y, z]: the
    threat is then a sphere; a threat without z is a vertical column (horizontal distance
    only), exactly its 2-D meaning. ``active: [from, until]`` puts the threat in the airspace
    only between those times (a pop-up threat, a vehicle of a fleet): outside them it neither
    costs nor blocks.
    """

    center: Position | None = None
    velocity: Position | None = None
    trajectory: Annotated[tuple[TimedPosition, ...],
                          Field(max_length=MAX_TRAJECTORY_POINTS,
                                json_schema_extra={"minItems": 1})] | None = None
    radius: ThreatRadius
    core_radius: NonNegative = 0.0
    weight: NonNegative = 1.0
    radius_rate: Finite = 0.0
    active: tuple[Finite, Finite] | None = None

    @field_validator("active")
    @classmethod
    def _window_ordered(cls, value: tuple[float, float] | None) -> tuple[float, float] | None:
        if value is not None and not value[1] > value[0]:
            raise ValueError(f"must be [from, until] with until after from (got {list(value)})")
        return value

    @field_validator("trajectory")
    @classmethod
    def _increasing_times(cls, value: tuple[TimedPosition, ...] | None
                          ) -> tuple[TimedPosition, ...] | None:
        if value is None:
            return value
        if len(value) < 1:
            raise ValueError("a trajectory needs at least one [t, x, y] point")
        if len({len(p) for p in value}) > 1:
            raise ValueError("trajectory points must all be [t, x, y] or all [t, x, y, z]")
        times = [p[0] for p in value]
        for a, b in itertools.pairwise(times):
            if not b > a:
                raise ValueError(f"trajectory times must increase strictly (got {a} then {b})")
        return value

    @model_validator(mode="after")
    def _one_motion(self) -> Self:
        if self.trajectory is not None and (self.center is not None or self.velocity is not None):
            raise ValueError("give either center (with velocity) or trajectory, not both")
        if self.trajectory is None and self.center is None:
            raise ValueError("give center (with velocity) or trajectory")
        if (self.velocity is not None and len(self.velocity) == 3 and self.center is not None
                and len(self.center) == 2):
            raise ValueError("velocity has a vz but center has no z: a threat without z is a "
                             "vertical column")
        return self

    @property
    def has_z(self) -> bool:
        """True for a threat with a height (a sphere), False for a vertical column."""
        if self.trajectory is not None:
            return len(self.trajectory[0]) == 4
        return self.center is not None and len(self.center) == 3

    def moved(self, dx: float, dy: float) -> Self:
        """This threat with its centre or trajectory moved by (dx, dy) (see
        :meth:`Scenario.moved`)."""
        if self.trajectory is not None:
            timed = tuple((p[0], p[1] + dx, p[2] + dy, *p[3:]) for p in self.trajectory)
            return self.model_copy(update={"trajectory": timed})
        assert self.center is not None
        return self.model_copy(update={"center": (self.center[0] + dx, self.center[1] + dy,
                                                  *self.center[2:])})


class NoFlyZone(StrictModel):
    """A static no-fly polygon in map metres (with optional holes), inflated by uav.radius
    like every static obstacle. In a file, ``{file: zones.geojson}`` (or ``.kml``) stands for
    every polygon of that file, in lon/lat; it is expanded when the scenario is loaded."""

    polygon: tuple[Point, ...] = Field(min_length=3)
    holes: tuple[Annotated[tuple[Point, ...], Field(min_length=3)], ...] = ()

    @model_validator(mode="after")
    def _simple(self) -> Self:
        import shapely

        shape = shapely.Polygon(self.polygon, self.holes)
        if not shape.is_valid or shape.area <= 0:
            raise ValueError(f"must be a simple polygon with positive area "
                             f"({shapely.is_valid_reason(shape)})")
        if shape.area <= MIN_ZONE_THINNESS * shape.length ** 2:
            raise ValueError(f"is degenerate: its points are (nearly) collinear (area "
                             f"{shape.area:.3g} m² for a perimeter of {shape.length:.3g} m)")
        return self


class Occupancy(StrictModel):
    """Static obstacles from an occupancy grid file (Moving AI ``.map``, ``.npy`` or PNG)."""

    file: str
    format: Literal["movingai", "npy", "png"]
    cell_size: Positive = 1.0


class Altitude(StrictModel):
    """The flight altitude band and the vertical moves (the 3-D model, docs/model.md "3-D").

    ``min`` and ``max`` bound z (m), or with ``above: ground`` the height above the terrain
    (the scenario then needs ``terrain``; the lattice's levels span the ground's lowest
    height plus ``min`` to its highest plus ``max``); ``resolution`` is the lattice's
    vertical spacing dz;
    a move may climb at most ``max_climb_angle`` and descend at most ``max_descent_angle``
    degrees from the horizontal (90, the default, is no limit: a multirotor climbs
    vertically; a fixed wing wants 10–20); each metre climbed costs ``climb_weight`` metres'
    worth of fuel on top of eq. 10 (0, the default, is eq. 10 on the 3-D length). The band
    binds the whole path (``hold: path``, the default) or, as a benchmark that bounds the
    altitudes of its decision variables states it (SPSO's), its waypoints only
    (``hold: waypoints``); the terrain clearance binds every move either way.
    """

    min: Finite
    max: Finite
    resolution: Positive
    max_climb_angle: Angle = 90.0
    max_descent_angle: Angle = 90.0
    climb_weight: NonNegative = 0.0
    above: Literal["sea", "ground"] = "sea"
    hold: Literal["path", "waypoints"] = "path"

    @model_validator(mode="after")
    def _band(self) -> Self:
        if not self.min < self.max:
            raise ValueError(f"min must be below max (got min={self.min}, max={self.max})")
        if self.resolution > self.max - self.min:
            raise ValueError(f"resolution {self.resolution} is larger than the band "
                             f"{self.max - self.min}")
        if (self.max - self.min) / self.resolution > MAX_CELLS_PER_SIDE:
            raise ValueError(f"resolution {self.resolution} is too fine: the band of "
                             f"{self.max - self.min:g} m would span more than "
                             f"{MAX_CELLS_PER_SIDE:,} levels")
        return self


class Terrain(StrictModel):
    """Ground heights: a ``.npy`` heightmap (``heights[row, col]``, row 0 at the south) whose
    cell (0, 0) has its corner at ``origin`` and side ``cell_size``, or a GeoTIFF (with the
    ``geo`` extra: rasterio), whose pixel size is its geotransform's and whose lower-left
    corner is put at ``origin``. Each value is the height at its cell's centre, interpolated
    bilinearly between centres. A path must stay ``clearance`` metres above the ground.
    """

    file: str
    cell_size: Positive | None = None
    origin: Point = (0.0, 0.0)
    clearance: NonNegative = 0.0


def _check_objective(scenario: "Scenario") -> None:
    """Refuse an altitude term without the altitude block, or above the ground without
    terrain."""
    if scenario.objective is None:
        return
    for i, term in enumerate(scenario.objective.terms):
        if term.term != "altitude_deviation":
            continue
        if scenario.altitude is None:
            raise AtFieldError(f"objective.terms[{i}]", "altitude_deviation needs the "
                               "scenario's altitude block")
        if term.above == "ground" and scenario.terrain is None:
            raise AtFieldError(f"objective.terms[{i}].above", "ground needs the scenario's "
                               "terrain", term.above)


def _floor_z(band: Altitude, field: str) -> float:
    """The z at which a start or goal given as [x, y] flies: the bottom of an absolute band.
    Over the ground it depends on the terrain, which :func:`scenario_from_dict` reads to place
    the point (:func:`_placed_over_ground`); a scenario built without it must give z."""
    if band.above == "ground":
        raise AtFieldError(field, "give [x, y, z]: [x, y] under a band above the ground is "
                           "placed by load_scenario() or scenario_from_dict(), which read the "
                           "terrain")
    return band.min


#: Why a z is refused in a scenario without an ``altitude`` block.
_NO_BAND = "a z needs the scenario's altitude block"


def _placed_endpoint(point: tuple[float, ...], band: Altitude | None, field: str,
                     slack: float = 0.0) -> tuple[float, ...]:
    """A start or goal (``field``, a fleet vehicle's too) of the scenario's dimension: [x, y]
    without an altitude block; with one, [x, y] flies at the bottom of the band
    (:func:`_floor_z`), and its z must lie in a band of z (a band above the ground is held
    once the ground is read: :func:`_check_heights_over_ground`), within ``slack``."""
    if band is None:
        if len(point) != 2:
            raise AtFieldError(field, f"must be [x, y]; {_NO_BAND}", list(point))
        return point
    if len(point) == 2:
        point = (*point, _floor_z(band, field))
    if band.above == "sea" and not band.min - slack <= point[2] <= band.max + slack:
        raise AtFieldError(field, f"z lies outside the altitude band [{band.min:g}, "
                           f"{band.max:g}]", list(point))
    return point


def _distinct_endpoints(start: tuple[float, ...], goal: tuple[float, ...], field: str,
                        whose: str) -> None:
    """Refuse a goal (``field``) at ``whose`` start: there is no path to plan."""
    if math.dist(start, goal) <= POINT_TOLERANCE:
        raise AtFieldError(field, f"is {whose} start: there is no path to plan", list(goal))


class _QueryFields(StrictModel):
    """A query's start, goal and start time, checked as a scenario checks its own, the
    altitude band coming in the validation context (``{"band": ...}``); a z may stray
    :data:`BAND_TOLERANCE` out of the band, as a point flown along a move at its edge does."""

    start: Position
    goal: Position
    start_time: StartTime = 0.0

    @model_validator(mode="after")
    def _placed(self, info: ValidationInfo) -> Self:
        band = (info.context or {}).get("band")
        for field in ("start", "goal"):
            object.__setattr__(self, field, _placed_endpoint(getattr(self, field), band, field,
                                                             BAND_TOLERANCE))
        _distinct_endpoints(self.start, self.goal, "goal", "the")
        return self


def checked_query(scenario: "Scenario", start: Any, goal: Any, start_time: Any
                  ) -> tuple[tuple[float, ...], tuple[float, ...], float]:
    """(start, goal, start_time) of a query in ``scenario``'s world, held to the rules of
    the scenario's own (finite numbers of its dimension, in a band above the sea, a start
    time in range, a goal apart from the start, both in the map), or a one-line
    ScenarioError naming ``query.`` and the field. Over a band above the ground the planners
    judge a z (the endpoint statuses), as they judge a point in an obstacle."""
    try:
        fields = _QueryFields.model_validate(
            {"start": start, "goal": goal, "start_time": start_time},
            context={"band": scenario.altitude})
    except ValidationError as exc:
        raise first_error(exc, f"{scenario.name}: query") from None
    for field in ("start", "goal"):
        point = getattr(fields, field)
        if not scenario.bounds.contains(point, tol=POINT_TOLERANCE):
            raise ScenarioError(f"{scenario.name}: query", field, "point lies outside the map",
                                list(point))
    return fields.start, fields.goal, fields.start_time


def _check_z_use(scenario: "Scenario") -> None:
    """Refuse a z anywhere but the start and goal (:func:`_placed_endpoint`) in a scenario
    without an ``altitude`` block, and a band above the ground without terrain."""
    band = scenario.altitude
    if band is None:
        if scenario.terrain is not None:
            raise AtFieldError("terrain", "needs the scenario's altitude block")
        for i, threat in enumerate(scenario.static_threats):
            for name in ("z_min", "z_max", "shape"):
                if getattr(threat, name) is not None:
                    raise AtFieldError(f"static_threats[{i}].{name}", _NO_BAND,
                                        getattr(threat, name))
        for i, threat in enumerate(scenario.mobile_threats):
            for name in ("center", "velocity"):
                value = getattr(threat, name)
                if value is not None and len(value) != 2:
                    raise AtFieldError(f"mobile_threats[{i}].{name}",
                                   f"must be [x, y]; {_NO_BAND}", list(value))
            if threat.trajectory is not None and len(threat.trajectory[0]) != 3:
                raise AtFieldError(f"mobile_threats[{i}].trajectory",
                               f"must be [t, x, y] points; {_NO_BAND}")
    elif band.above == "ground" and scenario.terrain is None:
        raise AtFieldError("altitude.above", "ground needs the scenario's terrain", band.above)


class Scenario(StrictModel):
    """One planning problem (docs/model.md §1). Frozen all the way down: its sequences are tuples,
    so nothing, planner or caller, changes a validated scenario in place (a change is a new
    scenario, through :func:`scenario_from_dict` or ``model_validate``).

    ``start_time`` is the time at which the UAV is at ``start`` (0 unless replanning in flight);
    the threats are where their motion puts them then.
    """

    schema_version: Literal[1] = SCHEMA_VERSION
    name: str = Field(min_length=1, json_schema_extra={"not": {"pattern": LINE_BREAKING_PATTERN}})
    map: MapBounds | None = None
    start: Position
    goal: Position
    start_time: StartTime = 0.0
    uav: UAV = UAV()
    grid: GridSpec = GridSpec()
    time_model: Literal["distance", "step"] = "distance"
    costs: Costs = Costs()
    geo_origin: GeoOrigin | None = None
    static_threats: Annotated[tuple[StaticThreat, ...],
                              Field(max_length=MAX_STATIC_THREATS)] = ()
    mobile_threats: Annotated[tuple[MobileThreat, ...],
                              Field(max_length=MAX_MOBILE_THREATS)] = ()
    no_fly_zones: Annotated[tuple[NoFlyZone, ...], Field(max_length=MAX_STATIC_THREATS)] = ()
    occupancy: Occupancy | None = None
    description: str = ""
    altitude: Altitude | None = None
    terrain: Terrain | None = None
    objective: Objective | None = None
    fleet: Fleet | None = None

    @model_validator(mode="before")
    @classmethod
    def _first_vehicle_endpoints(cls, data: Any) -> Any:
        """With a fleet, a missing ``start``, ``goal`` or ``start_time`` is the first
        vehicle's."""
        fleet = data.get("fleet") if isinstance(data, dict) else None
        uavs = fleet.get("uavs") if isinstance(fleet, dict) else None
        if isinstance(fleet, dict) and not uavs:  # before start and goal are missed
            raise AtFieldError("fleet.uavs", "needs at least 1 vehicle", uavs)
        if not (isinstance(uavs, list | tuple) and isinstance(uavs[0], dict)):
            return data
        filled = {field: uavs[0][field] for field in ("start", "goal", "start_time")
                  if field not in data and field in uavs[0]}
        return {**data, **filled}

    @field_validator("name")
    @classmethod
    def _one_line(cls, name: str) -> str:
        """A name is printed in one-line messages and tables: no control characters, and no
        line or paragraph separator."""
        if any(unicodedata.category(c) in ("Cc", "Zl", "Zp") for c in name):
            raise ValueError("must be one line of text, without control characters")
        return name

    @model_validator(mode="after")
    def _map_given(self) -> Self:
        if self.map is None and self.occupancy is None:
            raise AtFieldError("map", "give map bounds or an occupancy grid")
        _check_z_use(self)
        _check_objective(self)
        for field in ("start", "goal"):
            object.__setattr__(self, field,
                               _placed_endpoint(getattr(self, field), self.altitude, field))
        _distinct_endpoints(self.start, self.goal, "goal", "the")
        if self.fleet is not None:
            object.__setattr__(self, "fleet", _checked_fleet(self, self.fleet))
        return self

    @property
    def is_3d(self) -> bool:
        """True for a scenario with an ``altitude`` block: start and goal are [x, y, z]."""
        return self.altitude is not None

    @property
    def dims(self) -> int:
        """Coordinates per point: 3 with an ``altitude`` block, else 2."""
        return len(self.start)

    @property
    def climb_weight(self) -> float:
        """Metres of fuel each metre climbed costs on top of its length (0 in 2-D)."""
        return self.altitude.climb_weight if self.altitude is not None else 0.0

    @property
    def start_xy(self) -> tuple[float, float]:
        """The start's horizontal position."""
        return (self.start[0], self.start[1])

    @property
    def goal_xy(self) -> tuple[float, float]:
        """The goal's horizontal position."""
        return (self.goal[0], self.goal[1])

    @property
    def horizontal_spacing(self) -> float:
        """The planning lattice's horizontal node spacing: h' = |SD| / round(|SD| / h) in the
        aligned frame (S and D both nodes, docs/model.md §3), h in the map frame, an occupancy
        grid's cell size there (``world.lattice.grid`` lays the lattice out on it)."""
        if self.grid.frame == "aligned":
            length = math.dist(self.start_xy, self.goal_xy)
            return length / max(1, round(length / self.grid.resolution))
        return self.map_spacing

    @property
    def map_spacing(self) -> float:
        """The map frame's lattice spacing: an occupancy grid's cell size (the lattice is laid
        out on its cells), else h = ``grid.resolution``."""
        return self.occupancy.cell_size if self.occupancy is not None else self.grid.resolution

    def vehicle(self, index: int) -> Self:
        """The single-UAV scenario of fleet vehicle ``index``: its start, goal and start time,
        its speed and radius (the ``uav`` block's where it gives none), no fleet, and the
        name ``scenario/vehicle`` (not revalidated)."""
        if self.fleet is None:
            raise ValueError(f"scenario {self.name!r} has no fleet")
        uav = self.fleet.uavs[index]
        own = {name: value for name in ("speed", "radius")
               if (value := getattr(uav, name)) is not None}
        return self.model_copy(update={
            "name": f"{self.name}/{uav.name}", "start": uav.start, "goal": uav.goal,
            "start_time": uav.start_time, "uav": self.uav.model_copy(update=own),
            "fleet": None})

    def moved(self, dx: float, dy: float) -> Self:
        """This scenario with every horizontal position (map, start, goal, threat centres and
        trajectories, zones, the terrain's origin) moved by (dx, dy), not revalidated: the
        frame a world far from (0, 0) is planned in (:attr:`uavplan.world.core.World.local`).
        Its ``geo_origin`` is dropped: it would name the wrong point on Earth. An occupancy
        grid's cells are anchored at (0, 0), so such a scenario is not moved."""
        if self.occupancy is not None:
            raise ValueError("an occupancy grid is anchored at (0, 0) and cannot be moved")

        def point(p: tuple[float, ...]) -> tuple[float, ...]:
            return (p[0] + dx, p[1] + dy, *p[2:])

        def ring(points: tuple[tuple[float, ...], ...]) -> tuple[tuple[float, ...], ...]:
            return tuple(point(p) for p in points)

        update: dict[str, Any] = {
            "geo_origin": None, "start": point(self.start), "goal": point(self.goal),
            "static_threats": tuple(t.model_copy(update={"center": point(t.center)})
                                    for t in self.static_threats),
            "mobile_threats": tuple(t.moved(dx, dy) for t in self.mobile_threats),
            "no_fly_zones": tuple(z.model_copy(update={
                "polygon": ring(z.polygon), "holes": tuple(ring(h) for h in z.holes)})
                for z in self.no_fly_zones)}
        if self.fleet is not None:
            update["fleet"] = self.fleet.moved(dx, dy)
        if self.map is not None:
            update["map"] = MapBounds.model_construct(
                xmin=self.map.xmin + dx, xmax=self.map.xmax + dx,
                ymin=self.map.ymin + dy, ymax=self.map.ymax + dy)
        if self.terrain is not None:
            update["terrain"] = self.terrain.model_copy(
                update={"origin": point(self.terrain.origin)})
        return self.model_copy(update=update)

    def linear_objective(self) -> LinearForm:
        """The cost this scenario asks for as a weighted sum of I_T, L, the ascent and the
        hover: the paper's I_T + w_F · (L + climb weight · ascent) + hover weight · hover
        without an ``objective``; a ValueError naming the first term that is not of that form
        (:func:`~uavplan.model.objective.linear_form`)."""
        fuel_weight = self.costs.fuel_weight
        if self.objective is None:
            return LinearForm(1.0, fuel_weight, fuel_weight * self.climb_weight,
                              self.costs.hover_weight)
        return linear_form(self.objective, fuel_weight=fuel_weight,
                           climb_weight=self.climb_weight, speed=self.uav.speed,
                           time_model=self.time_model, three_d=self.is_3d)

    def with_paper_cost(self, form: LinearForm, edge_terms: tuple[ObjectiveTerm, ...] = ()
                        ) -> Self:
        """This scenario with its paper's cost (eq. 8) equal to ``form`` and no ``objective``:
        each mobile threat's weight T_k times ``form.threat``, w_F = ``form.length``, the
        climb weight ``form.ascent / form.length`` and the hover weight ``form.hover`` (not
        revalidated). What a lattice planner
        searches when a scenario's objective is linear (:meth:`linear_objective`). With
        ``edge_terms`` (subpath, waypoint and corner terms:
        :data:`~uavplan.model.objective.EDGE_KINDS`, :data:`~uavplan.model.objective.CORNER_KINDS`)
        the objective is that paper's cost, as its threat, fuel and hover terms, plus them."""
        objective = None
        if edge_terms:
            paper = ({"term": "threat", "name": "paper threat"},
                     {"term": "fuel", "name": "paper fuel"},
                     {"term": "hover", "name": "paper hover", "weight": form.hover})
            objective = Objective.model_validate({"terms": [*paper, *edge_terms]})
        update: dict[str, Any] = {
            "objective": objective,
            "costs": self.costs.model_copy(update={"fuel_weight": form.length,
                                                   "hover_weight": form.hover}),
            "mobile_threats": tuple(t.model_copy(update={"weight": t.weight * form.threat})
                                    for t in self.mobile_threats)}
        if self.altitude is not None:
            climb = form.ascent / form.length if form.length > 0 else 0.0
            update["altitude"] = self.altitude.model_copy(update={"climb_weight": climb})
        return self.model_copy(update=update)

    @property
    def bounds(self) -> MapBounds:
        """The map rectangle (from ``map``, or from the occupancy grid's extent)."""
        if self.map is None:
            raise ScenarioError(self.name, "map", "an occupancy scenario's extent is set when "
                                "it is loaded with load_scenario() or scenario_from_dict()")
        return self.map


def _checked_fleet(scenario: Scenario, fleet: Fleet) -> Fleet:
    """The fleet with every vehicle's points of the scenario's dimension ([x, y] in 3-D flies
    at the bottom of the band), each vehicle's start and goal apart; the top-level start, goal
    and start time must be the first vehicle's."""
    uavs = []
    for i, uav in enumerate(fleet.uavs):
        where = f"fleet.uavs[{i}]"
        points = {field: _placed_endpoint(getattr(uav, field), scenario.altitude,
                                          f"{where}.{field}") for field in ("start", "goal")}
        _distinct_endpoints(points["start"], points["goal"], f"{where}.goal", "the vehicle's")
        uavs.append(uav.model_copy(update=points))
    first = uavs[0]
    for field in ("start", "goal", "start_time"):
        if tuple(_as_floats(getattr(scenario, field))) != tuple(_as_floats(getattr(first, field))):
            raise AtFieldError(field, f"must be the first vehicle's ({first.name}) "
                               f"{field}, {getattr(first, field)!s}, or be left out",
                               getattr(scenario, field))
    return fleet.model_copy(update={"uavs": tuple(uavs)})


def _as_floats(value: float | tuple[float, ...]) -> tuple[float, ...]:
    """A number or point as a tuple of floats, for comparing two fields."""
    return (float(value),) if isinstance(value, int | float) else tuple(map(float, value))


class ClimbLimitWarning(UserWarning):
    """A climb or descent angle limit that leaves the 3-D lattice no move up (or down)."""


def _warn_climb_limits(scenario: Scenario, source: str) -> None:
    """Warn when an angle limit is below the shallowest climb the 3-D lattice has, one level
    over a diagonal step (atan(dz / (√2 h'))): the lattice then has no move up (or down) at all,
    so a ridge becomes unreachable. The warning names the largest altitude.resolution whose
    shallowest climb is within the limit."""
    band = scenario.altitude
    if band is None:
        return
    diagonal = math.sqrt(2.0) * scenario.horizontal_spacing
    shallowest = math.degrees(math.atan2(band.resolution, diagonal))
    for field, limit, way in (("max_climb_angle", band.max_climb_angle, "climbing"),
                              ("max_descent_angle", band.max_descent_angle, "descending")):
        # as the lattice tests a move (world.validity.volumes.climb_allowed)
        if limit >= 90.0 or band.resolution <= math.tan(math.radians(limit)) * diagonal * (
                1 + 1e-9) + 1e-12:
            continue
        within = diagonal * math.tan(math.radians(limit))
        suggestion = math.floor(within * 1e3) / 1e3  # rounded down: still within the limit
        warnings.warn(f"{printable(source)}: altitude.{field}: {limit:g}° leaves no "
                      f"{way} move: the shallowest is {shallowest:.1f}° (altitude.resolution "
                      f"{band.resolution:g} m over a diagonal step of {diagonal:.4g} m); an "
                      f"altitude.resolution of at most {suggestion:g} m gives moves within "
                      "the limit", ClimbLimitWarning, stacklevel=3)


def _check_points_in_map(scenario: Scenario, source: str) -> None:
    bounds = scenario.bounds
    for field in ("start", "goal"):
        point = getattr(scenario, field)
        if not bounds.contains(point, tol=0.0):
            raise ScenarioError(source, field, "point lies outside the map", list(point))
    for i, uav in enumerate(scenario.fleet.uavs if scenario.fleet is not None else ()):
        for field in ("start", "goal"):
            point = getattr(uav, field)
            if not bounds.contains(point, tol=0.0):
                raise ScenarioError(source, f"fleet.uavs[{i}].{field}",
                                    "point lies outside the map", list(point))
    extent = max(bounds.xmax - bounds.xmin, bounds.ymax - bounds.ymin)
    if scenario.grid.resolution > extent:
        raise ScenarioError(source, "grid.resolution", "is larger than the map",
                            scenario.grid.resolution)
    if extent / scenario.grid.resolution > MAX_CELLS_PER_SIDE:
        raise ScenarioError(source, "grid.resolution", f"is too fine: the map's {extent:g} m "
                            f"would span more than {MAX_CELLS_PER_SIDE:,} cells",
                            scenario.grid.resolution)


def scenario_from_dict(data: Any, source: str = "<scenario>", base_dir: Path | None = None,
                       confine: bool | None = None) -> Scenario:
    """Validate a parsed document into a :class:`Scenario`.

    ``base_dir`` resolves a relative ``occupancy.file``, ``terrain.file`` and the zone and
    track files of geographic input (:mod:`uavplan.model.geoinput`, which also turns
    ``{lat, lon}`` points into map metres); an absolute path is taken as it is. With
    ``confine`` (default: :func:`uavplan.model.files.confined_by_default`, the command line's
    ``--confine-paths``) every such file must lie within ``base_dir``. When an occupancy grid
    is given and ``map`` is not, the map is the grid's extent.
    """
    if not isinstance(data, dict):
        raise ScenarioError(source, "", "the document must be a mapping of scenario fields",
                            type(data).__name__)
    from uavplan.model.geoinput import localize

    confine = confined_by_default() if confine is None else confine
    try:
        document = _placed_over_ground(localize(data, source, base_dir, confine), source,
                                       base_dir, confine)
        scenario = Scenario.model_validate(document)
    except ValidationError as exc:
        raise first_error(exc, source) from None
    if scenario.occupancy is not None:
        from uavplan.model.occupancy import load_occupancy

        occ_path = resolve_reference(scenario.occupancy.file, base_dir, source,
                                     "occupancy.file", confine)
        blocked = load_occupancy(occ_path, scenario.occupancy.format, source)
        size = scenario.occupancy.cell_size
        extent = MapBounds(xmin=0.0, xmax=blocked.shape[1] * size,
                           ymin=0.0, ymax=blocked.shape[0] * size)
        if scenario.map is None:
            scenario = scenario.model_copy(update={"map": extent})
        elif not _covers(extent, scenario.map):
            raise ScenarioError(source, "occupancy", f"the grid does not cover the map: its "
                                f"{blocked.shape[1]} × {blocked.shape[0]} cells of {size:g} m "
                                "span x, y", [extent.xmin, extent.xmax, extent.ymin,
                                              extent.ymax])
        scenario = scenario.model_copy(
            update={"occupancy": scenario.occupancy.model_copy(update={"file": str(occ_path)})})
    if scenario.terrain is not None:
        scenario = _resolve_terrain(scenario, source, base_dir, confine)
    _check_points_in_map(scenario, source)
    _warn_climb_limits(scenario, source)
    return scenario


def _covers(outer: MapBounds, inner: MapBounds) -> bool:
    """Whether the rectangle ``outer`` holds all of ``inner``, to :data:`POINT_TOLERANCE`
    (a grid's extent is its cells times their size, 3 × 0.3 = 0.8999999999999999)."""
    return all(outer.contains(corner, tol=POINT_TOLERANCE)
               for corner in ((inner.xmin, inner.ymin), (inner.xmax, inner.ymax)))


def _resolve_terrain(scenario: Scenario, source: str, base_dir: Path | None, confine: bool
                     ) -> Scenario:
    """The scenario with its terrain file's path resolved, once the heightmap is read and
    found to cover the map."""
    spec = scenario.terrain
    assert spec is not None
    file = resolve_reference(spec.file, base_dir, source, "terrain.file", confine)
    extent, cell_size = checked_heightmap_extent(file, spec.cell_size, spec.origin, source)
    b = scenario.bounds
    if not extent_covers(extent, cell_size, b.xmin, b.xmax, b.ymin, b.ymax):
        size = ("" if spec.cell_size is not None else
                f" at terrain.cell_size {cell_size:g} m, the default of a heightmap without one")
        raise ScenarioError(source, "terrain", f"the heightmap does not cover the map: its "
                            f"cells{size} span x, y", [round(v, 6) for v in extent])
    if scenario.altitude is not None and scenario.altitude.above == "ground":
        _check_heights_over_ground(scenario, file, source)
    return scenario.model_copy(update={"terrain": spec.model_copy(update={"file": str(file)})})


def _endpoint_fields(scenario: Scenario) -> list[tuple[str, tuple[float, ...]]]:
    """Every start and goal of the scenario, its fleet's included, with its field name."""
    points = [("start", scenario.start), ("goal", scenario.goal)]
    for i, uav in enumerate(scenario.fleet.uavs if scenario.fleet is not None else ()):
        points += [(f"fleet.uavs[{i}].start", uav.start), (f"fleet.uavs[{i}].goal", uav.goal)]
    return points


def _check_heights_over_ground(scenario: Scenario, file: Path, source: str) -> None:
    """Refuse a start or goal outside a band above the ground."""
    band, spec = scenario.altitude, scenario.terrain
    assert band is not None and spec is not None
    points = _endpoint_fields(scenario)
    ground = ground_heights(file, spec.cell_size, spec.origin, [p[:2] for _, p in points],
                            source)
    for (field, point), height in zip(points, ground, strict=True):
        above = point[2] - height
        if not band.min - BAND_TOLERANCE <= above <= band.max + BAND_TOLERANCE:
            raise ScenarioError(source, field, f"lies {above:.6g} m above the ground, outside "
                                f"the altitude band [{band.min:g}, {band.max:g}] above it",
                                list(point))


def _placed_over_ground(data: Any, source: str, base_dir: Path | None, confine: bool) -> Any:
    """``data`` with each start and goal (a fleet vehicle's too) given over the ground as
    [x, y, z]: ``{x, y, above_ground: h}`` anywhere, and [x, y] under ``altitude.above:
    ground`` (which flies at ``altitude.min`` above it), z being the bilinear ground under
    (x, y) plus that height. The document is returned unchanged when it has none; a terrain
    block that does not validate is left to the scenario's validation to report."""
    if not isinstance(data, dict):
        return data
    band = data.get("altitude")
    floor = band.get("min") if isinstance(band, dict) and band.get("above") == "ground" else None
    out = dict(data)
    wanted = [(holder, key, field, above) for holder, key, field in _endpoint_places(out)
              if (above := _height_over_ground(holder[key], floor, source, field)) is not None]
    if not wanted:
        return data
    terrain = out.get("terrain")
    try:
        spec = Terrain.model_validate(terrain)
    except ValidationError:
        if terrain is None:
            raise ScenarioError(source, wanted[0][2], "a height above the ground needs the "
                                "scenario's terrain") from None
        spec = None
    heights = [0.0] * len(wanted)
    if spec is not None:
        file = resolve_reference(spec.file, base_dir, source, "terrain.file", confine)
        heights = ground_heights(file, spec.cell_size, spec.origin,
                                 [_xy(holder[key]) for holder, key, _, _ in wanted], source)
    for (holder, key, _, above), ground in zip(wanted, heights, strict=True):
        holder[key] = [*_xy(holder[key]), ground + above]
    return out


def _endpoint_places(data: dict[str, Any]) -> list[tuple[dict[str, Any], str, str]]:
    """(holder, key, field name) of each start and goal in a document, its fleet's included;
    the fleet's mappings are copied so that placing a point leaves the caller's alone."""
    places = [(data, field, field) for field in ("start", "goal") if field in data]
    fleet = data.get("fleet")
    if isinstance(fleet, dict) and isinstance(fleet.get("uavs"), list):
        uavs = [dict(uav) if isinstance(uav, dict) else uav for uav in fleet["uavs"]]
        data["fleet"] = {**fleet, "uavs": uavs}
        places += [(uav, field, f"fleet.uavs[{i}].{field}") for i, uav in enumerate(uavs)
                   if isinstance(uav, dict) for field in ("start", "goal") if field in uav]
    return places


def _height_over_ground(point: Any, floor: Any, source: str, field: str) -> float | None:
    """The height above the ground at which ``point`` is given, or None when it is not given
    over the ground: ``h`` of ``{x, y, above_ground: h}``, or ``floor`` (a ground band's
    ``min``) for ``[x, y]``."""
    if isinstance(point, dict) and "above_ground" in point:
        if set(point) != {"x", "y", "above_ground"} or not all(
                _is_finite_number(point[k]) for k in ("x", "y", "above_ground")):
            raise ScenarioError(source, field, "a point over the ground is {x, y, "
                                "above_ground} with finite numbers", point)
        if point["above_ground"] < 0:
            raise ScenarioError(source, f"{field}.above_ground", "must be at least 0",
                                point["above_ground"])
        return float(point["above_ground"])
    is_plane_point = (isinstance(point, list | tuple) and len(point) == 2
                      and all(_is_finite_number(v) for v in point))
    if floor is not None and is_plane_point and _is_finite_number(floor):
        return float(floor)
    return None


def _xy(point: Any) -> tuple[float, float]:
    """The (x, y) of a point given as {x, y, ...} or [x, y]."""
    if isinstance(point, dict):
        return (float(point["x"]), float(point["y"]))
    return (float(point[0]), float(point[1]))


def _is_finite_number(value: Any) -> bool:
    return (isinstance(value, int | float) and not isinstance(value, bool)
            and math.isfinite(value))


def load_scenario(path: str | Path, confine: bool | None = None) -> Scenario:
    """Read and validate a scenario file (YAML, JSON or TOML by its suffix). The files it
    names resolve relative to its folder; ``confine`` keeps them within it
    (:func:`scenario_from_dict`).

    Examples
    --------
    >>> from uavplan import bundled_scenario
    >>> load_scenario(bundled_scenario("paper-set1-mixed")).name
    'paper-set1-mixed'
    """
    path = Path(path)
    data = parse_document(path, read_text(path, "scenario file", MAX_SCENARIO_BYTES))
    return scenario_from_dict(data, str(path), base_dir=path.parent, confine=confine)


def scenario_json_schema() -> dict[str, Any]:
    """The JSON Schema of a scenario file, generated from the model, with the geographic
    forms (:func:`uavplan.model.geoinput.add_geographic_forms`) that loading accepts."""
    from uavplan.model.geoinput import add_geographic_forms

    schema = Scenario.model_json_schema()
    add_geographic_forms(schema)
    _add_ground_point_form(schema)
    _endpoints_or_fleet(schema)
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    schema["title"] = "uavplan scenario"
    return schema


def _add_ground_point_form(schema: dict[str, Any]) -> None:
    """Extend the schema (in place) with ``{x, y, above_ground}`` for every start and goal,
    a fleet vehicle's too, which loading places over the ground (:func:`_placed_over_ground`)."""
    from uavplan.model.geoinput import add_alternative

    defs = schema["$defs"]
    defs["GroundPoint"] = {
        "type": "object", "title": "GroundPoint", "additionalProperties": False,
        "description": "A point at a height above the ground (the scenario's terrain) under it",
        "required": ["x", "y", "above_ground"],
        "properties": {"x": {"type": "number"}, "y": {"type": "number"},
                       "above_ground": {"type": "number", "minimum": 0}}}
    for properties in (schema["properties"], defs["FleetUAV"]["properties"]):
        for name in ("start", "goal"):
            add_alternative(properties[name], {"$ref": "#/$defs/GroundPoint"})


def _endpoints_or_fleet(schema: dict[str, Any]) -> None:
    """The choices between fields the loader makes (in place): a scenario needs ``start``
    and ``goal`` unless it has a ``fleet``, whose first vehicle gives them
    (:meth:`Scenario._first_vehicle_endpoints`), and ``map`` bounds or an ``occupancy`` grid;
    a mobile threat moves in one way: from a ``center`` (with a ``velocity``), along a
    ``trajectory`` or, in the geographic form, along a ``track``
    (:meth:`MobileThreat._one_motion`)."""
    schema["required"] = [f for f in schema["required"] if f not in ("start", "goal")]
    schema["allOf"] = [{"anyOf": [{"required": ["start", "goal"]}, {"required": ["fleet"]}]},
                       {"anyOf": [_given("map"), _given("occupancy")]}]
    threat = schema["$defs"]["MobileThreat"]
    motions = [m for m in ("center", "trajectory", "track") if m in threat["properties"]]
    threat["oneOf"] = [_given(motion) | {"not": {"anyOf": [
        _given(field) for field in _besides_motion(motion, motions)]}} for motion in motions]


def _given(field: str) -> dict[str, Any]:
    """A schema that holds when ``field`` is given, not null (the loader reads null as not
    given)."""
    return {"required": [field], "properties": {field: {"not": {"type": "null"}}}}


def _besides_motion(motion: str, motions: list[str]) -> list[str]:
    """The fields a mobile threat moving by ``motion`` may not give too: the other motions,
    and a ``velocity`` unless it moves from a ``center``."""
    return [m for m in motions if m != motion] + ([] if motion == "center" else ["velocity"])


def finite_or_none(value: float) -> float | None:
    """``value`` when finite, else None (JSON has no infinity)."""
    return value if math.isfinite(value) else None
