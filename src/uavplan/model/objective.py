"""The ``objective`` block of a scenario: the cost a planner minimises, as a weighted sum of
named terms (OMPL's MultiOptimizationObjective). Without the block the cost is the paper's,
I = I_T + I_F (eq. 8, with the climb weight in 3-D); with it, ``total_cost`` is
Σ weight · value over the terms, each value computed by the evaluator
(:mod:`uavplan.evaluation.objective`) and reported term by term in ``metrics.terms``.

Terms (values per path; "interior" waypoints exclude the start and the goal):

- ``threat``: the paper's I_T (eq. 9); ``fuel``: its I_F = w_F · L (eq. 10, plus the climb
  weight's share in 3-D): the two together, weight 1 each, are the default cost;
- ``length``: L, the 3-D length; ``climb``: the total ascent; ``time``: the flight time;
  ``hover``: the seconds spent waiting in place (``uav.can_hover``); ``energy``:
  ``per_metre`` · L + ``per_metre_climbed`` · ascent;
- ``altitude_deviation``: |h − ``reference``| summed over the interior waypoints
  (``per: node``) or integrated along the path by eq. 9's five-point rule (``per: length``),
  h the altitude ``above`` the ground (the terrain) or the sea (z);
- ``danger_band``: per static threat and subpath, zero when the subpath stays more than
  ``width`` from the threat's rim (its radius plus uav.radius, horizontally), rising linearly to
  ``value`` at the rim;
- ``turn``: at each interior waypoint the heading change in the horizontal plane (degrees), and
  ``climb_angle_change``: the change of the climb angle there (degrees), each counted when it
  exceeds ``threshold_deg``: whole, or with ``excess`` only the part above the threshold.
"""

from dataclasses import dataclass
from typing import Annotated, Literal, Self

from pydantic import Field, StrictBool, model_validator

from uavplan.model.fields import Finite, NonNegative, Positive, StrictModel

__all__ = ["CORNER_KINDS", "EDGE_KINDS", "TERM_KINDS", "LinearForm", "Objective",
           "ObjectiveTerm", "linear_form", "split_objective"]

#: Most terms in one objective.
MAX_TERMS = 32
#: A turn or climb-angle threshold: at least 0 and below the largest angle change, 180°.
ThresholdDeg = Annotated[float, Field(strict=True, allow_inf_nan=False, ge=0, lt=180)]


class _Term(StrictModel):
    """What every term has: its weight in the sum and the name it is reported by (default:
    the term's kind)."""

    term: str
    weight: NonNegative = 1.0
    name: Annotated[str, Field(min_length=1, max_length=64)] | None = None

    @property
    def label(self) -> str:
        """The key of this term in ``metrics.terms``."""
        return self.name or self.term


class ThreatTerm(_Term):
    """The paper's threat cost I_T (eq. 9)."""

    term: Literal["threat"]


class FuelTerm(_Term):
    """The paper's fuel cost I_F = w_F · L (eq. 10), with the climb weight's share in 3-D."""

    term: Literal["fuel"]


class LengthTerm(_Term):
    """The path's 3-D length (m)."""

    term: Literal["length"]


class ClimbTerm(_Term):
    """The total ascent (m)."""

    term: Literal["climb"]


class TimeTerm(_Term):
    """The flight time (s)."""

    term: Literal["time"]


class HoverTerm(_Term):
    """The seconds spent hovering (waiting in place; ``uav.can_hover``)."""

    term: Literal["hover"]


class EnergyTerm(_Term):
    """``per_metre`` · L + ``per_metre_climbed`` · ascent."""

    term: Literal["energy"]
    per_metre: NonNegative = 1.0
    per_metre_climbed: NonNegative = 0.0


class AltitudeDeviationTerm(_Term):
    """Deviation from a reference height, above the ground or the sea."""

    term: Literal["altitude_deviation"]
    reference: Finite
    above: Literal["ground", "sea"] = "sea"
    per: Literal["node", "length"] = "node"


class DangerBandTerm(_Term):
    """A linear penalty in a band of ``width`` metres outside each static threat's rim."""

    term: Literal["danger_band"]
    width: Positive
    value: NonNegative


class TurnTerm(_Term):
    """Heading changes in the horizontal plane above ``threshold_deg``."""

    term: Literal["turn"]
    threshold_deg: ThresholdDeg = 0.0
    excess: StrictBool = False


class ClimbAngleChangeTerm(_Term):
    """Changes of the climb angle above ``threshold_deg``."""

    term: Literal["climb_angle_change"]
    threshold_deg: ThresholdDeg = 0.0
    excess: StrictBool = False


ObjectiveTerm = Annotated[
    ThreatTerm | FuelTerm | LengthTerm | ClimbTerm | TimeTerm | HoverTerm | EnergyTerm
    | AltitudeDeviationTerm | DangerBandTerm | TurnTerm | ClimbAngleChangeTerm,
    Field(discriminator="term")]

#: Every term kind, in the order the docs list them.
TERM_KINDS = ("threat", "fuel", "length", "climb", "time", "hover", "energy",
              "altitude_deviation", "danger_band", "turn", "climb_angle_change")
#: The kinds that are no weighted sum of I_T, L, the ascent and the hover but a sum over a
#: path's subpaths and waypoints that does not depend on time (what a lattice search adds to
#: its moves), and the kinds charged at corners (which need the incoming move in its state).
EDGE_KINDS, CORNER_KINDS = ("altitude_deviation", "danger_band"), ("turn", "climb_angle_change")


class Objective(StrictModel):
    """A weighted sum of named terms (see the module's docstring)."""

    terms: tuple[ObjectiveTerm, ...] = Field(min_length=1, max_length=MAX_TERMS)

    @model_validator(mode="after")
    def _unique_names(self) -> Self:
        labels = [term.label for term in self.terms]
        repeated = sorted({label for label in labels if labels.count(label) > 1})
        if repeated:
            raise ValueError(f"terms are reported by name, and {repeated[0]!r} is used twice: "
                             "give one a name")
        return self

    @property
    def first_corner_term(self) -> int | None:
        """The index of the first term of weight above 0 charged at corners (a turn or a
        climb-angle change), or None without one."""
        return next((i for i, t in enumerate(self.terms)
                     if t.term in CORNER_KINDS and t.weight > 0), None)


@dataclass(frozen=True)
class LinearForm:
    """An objective that equals ``threat`` · I_T + ``length`` · L + ``ascent`` · (metres
    climbed) + ``hover`` · (seconds hovering) for every path: eq. 8's form with other weights,
    which a lattice planner's edge costs (threat weights T_k, w_F, the climb weight and the
    hover weight) can state exactly."""

    threat: float
    length: float
    ascent: float
    hover: float = 0.0


def linear_form(objective: Objective, *, fuel_weight: float, climb_weight: float, speed: float,
                time_model: str, three_d: bool) -> LinearForm:
    """``objective`` as a :class:`LinearForm`, given the scenario's w_F, climb weight, UAV speed
    and time model, or a ValueError naming the first term that is not of that form.

    ``fuel`` is w_F · (L + climb weight · ascent) (eq. 10), ``energy`` per_metre · L +
    per_metre_climbed · ascent, and ``time`` L / v plus the hover under ``time_model:
    distance`` (under ``step`` a diagonal move takes as long as an axis move, which no weight
    on L states). A term of weight 0 adds nothing, whatever its kind, and on a plane
    (``three_d`` false) the ascent is always 0, so a climb's weight adds nothing either. (An
    objective states the cost of hovering itself, with its ``hover`` term: ``costs.hover_weight``
    is the paper's cost's.)
    """
    threat = length = ascent = hover = 0.0
    for i, term in enumerate(objective.terms):
        w = term.weight
        if w == 0:
            continue
        if isinstance(term, ThreatTerm):
            threat += w
        elif isinstance(term, FuelTerm):
            length += w * fuel_weight
            ascent += w * fuel_weight * climb_weight
        elif isinstance(term, LengthTerm):
            length += w
        elif isinstance(term, ClimbTerm):
            ascent += w
        elif isinstance(term, EnergyTerm):
            length += w * term.per_metre
            ascent += w * term.per_metre_climbed
        elif isinstance(term, TimeTerm) and time_model == "distance":
            length += w / speed
            hover += w
        elif isinstance(term, HoverTerm):
            hover += w
        else:
            raise ValueError(f"terms[{i}] ({term.label}) is not a weighted sum of the threat "
                             "cost, the length, the ascent and the hover")
    if not three_d:
        ascent = 0.0
    if ascent > 0 and length == 0:
        raise ValueError("an objective that charges the ascent must charge the length too")
    return LinearForm(threat, length, ascent, hover)


def split_objective(objective: Objective, kinds: tuple[str, ...] = EDGE_KINDS
                    ) -> tuple[Objective, tuple[ObjectiveTerm, ...]]:
    """``objective`` with its terms of ``kinds`` weighted 0 (the rest in place, so that a
    term is still named by its index), and those terms of weight above 0."""
    edge = tuple(t for t in objective.terms if t.term in kinds and t.weight > 0)
    rest = tuple(t.model_copy(update={"weight": 0.0}) if t.term in kinds else t
                 for t in objective.terms)
    return objective.model_copy(update={"terms": rest}), edge
