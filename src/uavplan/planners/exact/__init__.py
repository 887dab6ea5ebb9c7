"""The exact reference planners (docs/model.md §9): ``astar`` and ``optimal`` (:mod:`.search`) on
their compiled searches (:mod:`.kernels`: one binary heap, lattice A* and the sparse
space-time A*)."""

from uavplan.planners.exact.search import (
    AStar,
    AStarParams,
    Optimal,
    OptimalParams,
    SpaceTimeProblem,
)

__all__ = ["AStar", "AStarParams", "Optimal", "OptimalParams", "SpaceTimeProblem"]
