"""The paper's two colony planners on one engine (:mod:`uavplan.planners.colony.engine`).

``aco`` is the paper's baseline (docs/model.md §7): map-frame grid, η = 1/‖j − D‖, deposit Q / L,
blind to the mobile threats' cost. ``aco-apf`` is the proposed algorithm (§8, Steps 1–4):
aligned-frame grid, each ant's clock, the APF heuristic and deposit Q / I. The two differ only
in the parts plugged into :class:`~uavplan.planners.colony.engine.ColonySetup`.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Annotated, ClassVar

import numpy as np
from pydantic import Field

from uavplan.planners.base import PlannerSpecs
from uavplan.planners.colony.engine import (
    ACOParams,
    Colony,
    ColonySetup,
    colony_fuel_weight,
)
from uavplan.planners.exact.corners import corner_table
from uavplan.planners.exact.search import move_extras
from uavplan.planners.registry import register
from uavplan.world.core import Problem
from uavplan.world.lattice import LatticeLike, connector_times
from uavplan.world.potential import repulsive_potential

__all__ = ["ACO", "ACOAPF", "ACOAPFParams"]

#: U_r grows without bound at a rim; nodes a hair outside one get this finite value instead.
_MAX_REPULSION = 1e12


class ACOAPFParams(ACOParams):
    """Parameters of ``aco-apf``: the colony's, and the weights of the potential field in η."""

    lambda_t: Annotated[float, Field(ge=0, description="weight λ_T of the mobile field in "
                                                       "η")] = 8.0
    lambda_r: Annotated[float, Field(ge=0, description="weight λ_R of the static repulsion "
                                                       "U_r in η")] = 0.01



@register
class ACO(Colony):
    """Classic grid ACO, the paper's baseline (docs/model.md §7, eqs. 11–15).

    Examples
    --------
    >>> from uavplan import Problem, bundled_scenario, load_scenario
    >>> problem = Problem.from_scenario(load_scenario(bundled_scenario("paper-set1-mixed")))
    >>> result = ACO(ants=10, iterations=20).plan(problem, seed=1)
    >>> result.status.value, result.metrics.feasible
    ('success', True)
    """

    name = "aco"
    default_frame = "map"
    params_type = ACOParams

    def setup(self, problem: Problem, lattice: LatticeLike, to_goal: np.ndarray) -> ColonySetup:
        """η_j = 1 / ‖j − D‖ (``eta: cost_to_go``) or the detour form of d_ij + ‖j − D‖;
        deposit Q / L; threats' cost unseen (cores stay hard)."""
        scenario = problem.scenario
        t_start, t_goal = connector_times(lattice, scenario)
        detour = self.params.eta == "detour"
        return ColonySetup(lattice, self._distance_to_goal(lattice, to_goal), float(detour),
                           0.0, False, colony_fuel_weight(scenario),
                           self.params.detour_unit * lattice.spacing if detour else 0.0,
                           problem.step_times(lattice), t_start, t_goal)


@register
class ACOAPF(Colony):
    """ACO guided by the artificial potential field, the paper's proposal (docs/model.md §8).

    Examples
    --------
    >>> from uavplan import Problem, bundled_scenario, load_scenario
    >>> problem = Problem.from_scenario(load_scenario(bundled_scenario("paper-set1-mixed")))
    >>> result = ACOAPF(ants=10, iterations=20).plan(problem, seed=1)
    >>> result.status.value, result.stats.frame
    ('success', 'aligned')
    """

    name = "aco-apf"
    default_frame = "aligned"
    params_type = ACOAPFParams
    params: ACOAPFParams
    specs: ClassVar[PlannerSpecs] = replace(Colony.specs, supports_edge_terms=True,
                                            supports_corner_terms=True)

    def setup(self, problem: Problem, lattice: LatticeLike, to_goal: np.ndarray) -> ColonySetup:
        """η_ij = 1 / (ε + g_ij + h_j) with g_ij = w_F d + λ_T d c_mob + λ_R U_r(j) and
        h_j = w_F ‖j − D‖; deposit Q / I. In 3-D, U_r counts the static threats that are
        columns (no vertical extent) only: a volume the UAV may fly over or under is left to
        the lattice, where it is hard, rather than pushing the ants off a way past it. An
        objective's danger bands and altitude deviations add to g_ij and to each ant's cost
        what each move pays for them (:func:`~uavplan.planners.exact.search.move_extras`), its
        turns and climb-angle changes what each corner pays
        (:mod:`uavplan.planners.colony.corners`)."""
        scenario = problem.scenario
        obstacles = problem.obstacles
        columns = np.array([not t.is_volume for t in scenario.static_threats], dtype=bool)
        influence = np.array([t.influence for t in scenario.static_threats], dtype=float)
        repulsion = repulsive_potential(lattice.xy, obstacles.centers[columns],
                                        obstacles.radii[columns], influence[columns])
        repulsion = np.minimum(repulsion, _MAX_REPULSION)
        w_f = colony_fuel_weight(scenario)
        node_cost = (w_f * self._distance_to_goal(lattice, to_goal)
                     + self.params.lambda_r * repulsion)
        t_start, t_goal = connector_times(lattice, scenario)
        unit = (self.params.detour_unit * w_f * lattice.spacing if self.params.eta == "detour"
                else 0.0)
        extras = move_extras(problem, lattice, np.isfinite(to_goal))
        return ColonySetup(lattice, node_cost, w_f, self.params.lambda_t, True, w_f, unit,
                           problem.step_times(lattice), t_start, t_goal, extras,
                           corner_table(problem, lattice))
