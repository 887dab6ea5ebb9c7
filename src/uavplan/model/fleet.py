"""A fleet: several UAVs planned in one airspace, kept a minimum separation apart
(docs/model.md, "Fleets").

Each vehicle has its own start, goal and start time, and may have its own speed and radius
(else the scenario's ``uav`` block's). A vehicle is in the airspace from its start time until
it arrives; before and after, it is on the ground and blocks nobody.
"""

from typing import Annotated, Self

from pydantic import Field, field_validator

from uavplan.model.fields import (
    MAX_MAGNITUDE,
    NonNegative,
    Positive,
    Speed,
    StartTime,
    StrictModel,
)

__all__ = ["MAX_FLEET", "Fleet", "FleetUAV"]

#: Most vehicles in one fleet (the MAPF benchmark's largest instances have 1,000 agents).
MAX_FLEET = 1_000

#: A vehicle's coordinates: [x, y], or [x, y, z] in a scenario with an ``altitude`` block.
VehiclePoint = Annotated[tuple[Annotated[float, Field(strict=True, allow_inf_nan=False,
                                                      ge=-MAX_MAGNITUDE, le=MAX_MAGNITUDE)],
                               ...], Field(min_length=2, max_length=3)]


class FleetUAV(StrictModel):
    """One vehicle of a fleet: its name (used in results and file names), where and when it
    leaves, where it goes, and optionally its own ground speed and radius."""

    name: Annotated[str, Field(min_length=1, max_length=64, pattern=r"^[A-Za-z0-9_.-]+$")]
    start: VehiclePoint
    goal: VehiclePoint
    start_time: StartTime = 0.0
    speed: Speed | None = None
    radius: NonNegative | None = None

    def moved(self, dx: float, dy: float) -> Self:
        """This vehicle with its start and goal moved by (dx, dy)."""
        return self.model_copy(update={
            "start": (self.start[0] + dx, self.start[1] + dy, *self.start[2:]),
            "goal": (self.goal[0] + dx, self.goal[1] + dy, *self.goal[2:])})


class Fleet(StrictModel):
    """The vehicles, in their default priority order, and the least distance between any two
    of them in the air, body to body (centre distance less both radii)."""

    separation: Positive
    uavs: Annotated[tuple[FleetUAV, ...], Field(min_length=1, max_length=MAX_FLEET)]

    @field_validator("uavs")
    @classmethod
    def _names_unique(cls, uavs: tuple[FleetUAV, ...]) -> tuple[FleetUAV, ...]:
        seen: set[str] = set()
        for uav in uavs:
            if uav.name in seen:
                raise ValueError(f"two vehicles are named {uav.name!r}: names must be unique")
            seen.add(uav.name)
        return uavs

    @property
    def names(self) -> tuple[str, ...]:
        """The vehicles' names, in order."""
        return tuple(uav.name for uav in self.uavs)

    def moved(self, dx: float, dy: float) -> Self:
        """This fleet with every start and goal moved by (dx, dy)."""
        return self.model_copy(update={"uavs": tuple(u.moved(dx, dy) for u in self.uavs)})
