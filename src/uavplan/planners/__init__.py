"""Planners behind one interface and a registry by name: the colony (:mod:`.colony`), the exact
references (:mod:`.exact`) and the population metaheuristics (:mod:`.population`);
importing this package registers them all."""

from uavplan.planners import colony, exact, population
from uavplan.planners.base import Planner, get_planner, planner_names

__all__ = ["Planner", "colony", "exact", "get_planner", "planner_names", "population"]
