"""The population metaheuristics (``pso``, ``ga``, ``de``, ``fa``, ``cmaes``) on one waypoint
encoding, each scored by the one evaluator (:mod:`.metaheuristic`, on pymoo and cma)."""

from uavplan.planners.population.metaheuristic import (
    CMAESPlanner,
    DEPlanner,
    Firefly,
    GAPlanner,
    MetaheuristicParams,
    PSOPlanner,
    WaypointProblem,
)

__all__ = ["CMAESPlanner", "DEPlanner", "Firefly", "GAPlanner", "MetaheuristicParams",
           "PSOPlanner", "WaypointProblem"]
