"""Planners behind one interface and a registry by name."""

from uavplan.planners import aco, exact, metaheuristic
from uavplan.planners.base import Planner, get_planner, planner_names

__all__ = ["Planner", "aco", "exact", "get_planner", "metaheuristic", "planner_names"]
