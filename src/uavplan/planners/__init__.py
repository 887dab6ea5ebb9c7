"""Planners behind one interface and a registry by name."""

from uavplan.planners import aco
from uavplan.planners.base import Planner, get_planner, planner_names

__all__ = ["Planner", "aco", "get_planner", "planner_names"]
