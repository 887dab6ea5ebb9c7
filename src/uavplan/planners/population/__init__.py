"""The population metaheuristics (``pso``, ``ga``, ``de``, ``fa``, ``cmaes``) on one waypoint
encoding, each scored by the one evaluator (:mod:`.metaheuristic`; on pymoo, the
``population`` extra, in :mod:`.algorithms`, imported when a run starts; CMA-ES's strategy in
:mod:`.cmaes`)."""

from uavplan.planners.population.metaheuristic import (
    CMAESPlanner,
    DEPlanner,
    FireflyPlanner,
    GAPlanner,
    MetaheuristicParams,
    PSOPlanner,
)

__all__ = ["CMAESPlanner", "DEPlanner", "FireflyPlanner", "GAPlanner", "MetaheuristicParams",
           "PSOPlanner"]
