"""Corner terms (``turn``, ``climb_angle_change``) in the colony: each ant's path is scored on
the exact search's automaton (:class:`~uavplan.planners.exact.corners.CornerTable`), so the
pheromone it deposits (Q / I, eq. 15) and the best-so-far rank by them.

An ant knows its whole path once it has walked it, so its score needs no promises: a run of
moves without a horizontal projection takes the promise of the move with one that ends it
(or of the path's end), as the evaluator does (SPSO's rule), and the automaton gives the
evaluator's own charges.

η does not see them (docs/model.md, "Objectives"): a corner's charge in η is myopic, and
measured so it steered the ants into longer paths with more turning; the colony's corridor
search (``corridor``, ``local_search``) is exact for them.

The kernels take a :class:`CornerWalk` or ``None``: numba compiles the ``None`` case as its
own specialisation with the corner branch pruned, so a colony without corner terms runs the
walk it ran before them.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from uavplan.jit import step_kernel
from uavplan.planners.exact.corners import CornerTable
from uavplan.planners.exact.kernels import CORNER_GOAL, CORNER_START

__all__ = ["CornerWalk", "corner_walk", "path_corner_cost"]


class CornerWalk(NamedTuple):
    """A :class:`~uavplan.planners.exact.corners.CornerTable` as the colony's kernels read it:
    its transitions (``first``, ``next``, ``cost``; ``moves`` table moves, of which the first
    ``lattice_moves`` are the lattice's), ``promise`` and ``projected``."""

    first: np.ndarray
    next: np.ndarray
    cost: np.ndarray
    moves: int
    lattice_moves: int
    promise: np.ndarray
    projected: np.ndarray


def corner_walk(table: CornerTable, lattice_moves: int) -> CornerWalk | None:
    """The :class:`CornerWalk` of ``table`` on a lattice of ``lattice_moves`` moves, or None
    for the one-state table of an objective without corner terms."""
    if table.states == 1:
        return None
    return CornerWalk(table.first, table.next, table.cost, table.moves, lattice_moves,
                      table.promise, table.projected)


@step_kernel(inline="always")
def _table_move(moves: np.ndarray, n: int, i: int, corners: CornerWalk) -> int:
    """Table move ``i`` of the path S → nodes[0..n-1] → D: the start connector, the lattice
    moves, the goal connector."""
    if i == 0:
        return corners.lattice_moves + CORNER_START
    if i == n:
        return corners.lattice_moves + CORNER_GOAL
    return moves[i - 1]


@step_kernel(inline="always")
def _run_end(moves: np.ndarray, n: int, i: int, corners: CornerWalk) -> int:
    """The first table move from ``i`` on that has a horizontal projection (−1: none), the
    move that ends a run without one."""
    for k in range(i, n + 1):
        m = _table_move(moves, n, k, corners)
        if corners.projected[m]:
            return m
    return -1


@step_kernel
def path_corner_cost(moves: np.ndarray, n: int, corners: CornerWalk) -> float:
    """What the corner terms add to the path S → nodes[0..n-1] → D (moves ``moves[:n - 1]``):
    the automaton walked along its table moves, each run without a projection on the
    promise of the move that ends it; inf for a path the automaton does not hold."""
    state = 0
    total = 0.0
    for i in range(n + 1):
        at = state * corners.moves + _table_move(moves, n, i, corners)
        pick, last = corners.first[at], corners.first[at + 1]
        if pick == last:  # a move no path of the table's lattice makes here
            return np.inf
        if last - pick > 1:
            end = _run_end(moves, n, i + 1, corners)
            while pick < last - 1 and corners.promise[corners.next[pick]] != end:
                pick += 1
        total += corners.cost[pick]
        state = corners.next[pick]
    return total
