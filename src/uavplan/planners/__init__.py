"""Planners behind one interface and a registry by name."""

from uavplan.planners import aco, exact
from uavplan.planners.base import Planner, get_planner, planner_names

__all__ = ["Planner", "aco", "exact", "get_planner", "planner_names"]
