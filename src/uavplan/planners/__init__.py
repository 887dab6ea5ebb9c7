"""Planners behind one base class and one registry by name: the colony (:mod:`.colony`), the
exact references (:mod:`.exact`) and the population metaheuristics (:mod:`.population`).
Listing the names imports no planner; a planner's module is imported when it is first asked
for (:mod:`.registry`)."""

from uavplan.planners.registry import get_planner, planner_class, planner_names, register

__all__ = ["get_planner", "planner_class", "planner_names", "register"]
