"""The number types and the strict base model every file model is built of: finite,
bounded floats (no NaN, no infinity, no string or bool coerced to a number) in frozen models
that refuse unknown fields."""

from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field

__all__ = ["MAX_MAGNITUDE", "MAX_START_TIME", "MAX_TRAJECTORY_POINTS", "MIN_SPEED",
           "MIN_THREAT_RADIUS", "Finite", "NonNegative", "Positive", "Speed", "StartTime",
           "StrictModel", "ThreatRadius"]

#: Largest magnitude of any number in a scenario (m, s, m/s, weights): products of positions,
#: velocities and times then stay far from overflow, so no distance or cost turns into NaN.
MAX_MAGNITUDE = 1e12
#: Most points of one mobile threat's trajectory (a track's reports and its prediction too).
MAX_TRAJECTORY_POINTS = 10_000

Finite = Annotated[float, Field(strict=True, allow_inf_nan=False, ge=-MAX_MAGNITUDE,
                                le=MAX_MAGNITUDE)]
Positive = Annotated[float, Field(strict=True, allow_inf_nan=False, gt=0, le=MAX_MAGNITUDE)]
NonNegative = Annotated[float, Field(strict=True, allow_inf_nan=False, ge=0, le=MAX_MAGNITUDE)]

#: Latest start time (s, about 31 years): later clocks lose the precision the evaluator's
#: timestamp check needs (docs/model.md §4).
MAX_START_TIME = 1e9
#: Slowest UAV (m/s): a path's flight time L / v stays finite.
MIN_SPEED = 1e-6
#: A UAV's ground speed (m/s).
Speed = Annotated[float, Field(strict=True, allow_inf_nan=False, ge=MIN_SPEED,
                               le=MAX_MAGNITUDE)]
#: Smallest influence radius of a mobile threat (m): eq. 9 charges a sample T_k / (0.1 R_k(t))²
#: at most, 1e26 at this radius and T_k ≤ MAX_MAGNITUDE, and finite still for a threat that
#: shrinks (R_k(t) = R_k + rate · t stays 0 or above ~1e-22 m), where a radius of 1e-160 m
#: made a path's cost infinite.
MIN_THREAT_RADIUS = 1e-6
#: A mobile threat's influence radius R_k (m).
ThreatRadius = Annotated[float, Field(strict=True, allow_inf_nan=False, ge=MIN_THREAT_RADIUS,
                                      le=MAX_MAGNITUDE)]
#: When a UAV is at its start (s).
StartTime = Annotated[float, Field(strict=True, allow_inf_nan=False, ge=0, le=MAX_START_TIME)]


class StrictModel(BaseModel):
    """Frozen, no unknown fields, no NaN or infinity."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)
