"""Corner terms (``turn``, ``climb_angle_change``) as transitions of a small automaton, so that
the space-time search minimises them exactly with the incoming move in its state.

The evaluator charges each interior waypoint by the horizontal projections of the moves into
and out of it; a move with no horizontal projection (a climb straight up or down, a wait)
takes the projection of the nearest earlier move that has one on the way in, and of the
nearest later one on the way out (:func:`~uavplan.evaluation.objective._projections`, SPSO's
rule), its own rise kept. So a corner's charge depends on the last horizontal move ``a``
before it and, inside a run of moves without projection, on the horizontal move ``b`` that
ends the run. The automaton's states are

- ``FRESH``: no move yet;
- ``H(a)``: the last move was ``a``, which has a projection;
- ``Z(z, a, b)``: the last move ``z`` has none, ``a`` is the last move with one (or none
  yet), and the run is promised to end with ``b`` (or with the path: ``END``).

A move out of a state charges the corner at the current node and leads to the next state;
out of ``H(a)`` or ``FRESH`` a move without projection branches into one ``Z`` state per
promise, and out of ``Z(z, a, b)`` the only move with a projection allowed is ``b``. A path
may end in ``FRESH``, ``H`` or ``Z(…, END)``. Each branch is one label of the search, so the
search is exact over every promise. Every charge is the evaluator's own
(:meth:`~uavplan.evaluation.objective.PiecewiseCost.corners`), on the moves' vectors.

The moves of the table are the lattice's moves, then a wait, the start connector and the goal
connector (``CORNER_WAIT``, ``CORNER_START``, ``CORNER_GOAL`` of
:mod:`~uavplan.planners.exact.kernels`, counted from the lattice's move count); a connector of
no length (the start or goal is a node) and a lattice move that exists nowhere leave the state
as it is. A projection counts as none below :data:`~uavplan.evaluation.objective.FLAT_STEP`,
as the evaluator counts it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from uavplan.evaluation.objective import FLAT_STEP, PiecewiseCost
from uavplan.model.objective import CORNER_KINDS
from uavplan.planners.exact.kernels import CORNER_EXTRA, CORNER_GOAL, CORNER_START, CORNER_WAIT
from uavplan.world.core import Problem
from uavplan.world.geometry import in_space, vector_length
from uavplan.world.lattice import LatticeLike
from uavplan.world.lattice.grid import CONNECTOR_MIN
from uavplan.world.portable import portable_hypot

__all__ = ["NO_PROMISE", "CornerTable", "corner_table", "no_corners"]

#: :attr:`CornerTable.promise` of a state that promises nothing (``FRESH`` and ``H``).
NO_PROMISE = -2


@dataclass(frozen=True)
class CornerTable:
    """The automaton of one search: ``states`` states (0 is ``FRESH``); the successors of
    state c by table move m are ``next[first[c·moves + m]:first[c·moves + m + 1]]`` with
    the charges ``cost`` at the same places (``moves`` = lattice moves + 3); ``terminal[c]``
    says whether a path may end in state c; ``branching`` bounds the labels one expansion
    stores (every lattice move and the wait). For a walker that knows its whole path (the
    colony scores each ant's path after its walk): ``promise[c]`` is the move a ``Z`` state
    is promised to end its run with (−1: the path's end; −2 for ``FRESH`` and ``H``), and
    ``projected[m]`` says whether table move m exists and has a horizontal projection."""

    states: int
    moves: int
    first: np.ndarray
    next: np.ndarray
    cost: np.ndarray
    terminal: np.ndarray
    branching: int
    promise: np.ndarray
    projected: np.ndarray


def no_corners(lattice_moves: int) -> CornerTable:
    """The one-state table of an objective without corner terms: every move stays in
    ``FRESH`` at no charge, so the search is the one without corners, label for label."""
    moves = lattice_moves + CORNER_EXTRA
    return CornerTable(1, moves, np.arange(moves + 1, dtype=np.int64),
                       np.zeros(moves, dtype=np.int64), np.zeros(moves),
                       np.ones(1, dtype=np.bool_), lattice_moves + 1,
                       np.full(1, NO_PROMISE, dtype=np.int64), np.zeros(moves, dtype=np.bool_))


def corner_table(problem: Problem, lattice: LatticeLike) -> CornerTable:
    """The automaton of ``problem``'s corner terms on ``lattice`` (:func:`no_corners`
    without such terms)."""
    cost = PiecewiseCost(problem, kinds=CORNER_KINDS)
    count = lattice.neighbors.shape[1]
    if not cost.has_corners:
        return no_corners(count)
    vectors = _move_vectors(lattice)
    present = np.append((lattice.neighbors >= 0).any(axis=0), np.ones(3, dtype=bool))
    for connector in (CORNER_START, CORNER_GOAL):
        present[count + connector] = vector_length(vectors[count + connector]) > CONNECTOR_MIN
    return _Automaton(cost, vectors, present, count).table()


def _move_vectors(lattice: LatticeLike) -> np.ndarray:
    """(lattice moves + 3, 3): each lattice move's displacement (taken where it first
    exists; 0 for a move that exists nowhere), a wait's (0), and the two connectors'."""
    points = in_space(lattice.positions)
    count = lattice.neighbors.shape[1]
    vectors = np.zeros((count + CORNER_EXTRA, 3))
    for d in range(count):
        tails = np.flatnonzero(lattice.neighbors[:, d] >= 0)
        if len(tails):
            vectors[d] = points[lattice.neighbors[tails[0], d]] - points[tails[0]]
    vectors[count + CORNER_START] = points[lattice.start_node] - in_space(lattice.start)
    vectors[count + CORNER_GOAL] = in_space(lattice.goal) - points[lattice.goal_node]
    return vectors


class _Corner(NamedTuple):
    """A corner the automaton charges: the moves whose projections lead into and out of it
    (−1: none) and the rises of the moves into and out of it."""

    before: int
    after: int
    rise_in: float
    rise_out: float


class _Automaton:
    """Builds a :class:`CornerTable` from the table moves' vectors."""

    def __init__(self, cost: PiecewiseCost, vectors: np.ndarray, present: np.ndarray,
                 lattice_moves: int) -> None:
        self.cost = cost
        self.vectors = vectors
        self.present = present
        self.lattice_moves = lattice_moves
        self.flat = portable_hypot(vectors[:, 0], vectors[:, 1]) > FLAT_STEP
        self.level = [m for m in range(len(vectors)) if self.flat[m] and present[m]]
        self.plumb = [m for m in range(len(vectors)) if not self.flat[m] and present[m]]
        self.promises = [m for m in self.level if m != lattice_moves + CORNER_START] + [-1]
        self.index: dict[tuple, int] = {("fresh",): 0}
        for a in self.level:
            self.index[("h", a)] = len(self.index)
        for z in self.plumb:
            for a in [*self.level, -1]:
                for b in self.promises:
                    self.index[("z", z, a, b)] = len(self.index)

    def table(self) -> CornerTable:
        """The table: every state's successors by every table move, every charge computed
        in one call of the evaluator's corner cost."""
        moves = len(self.vectors)
        first = [0]
        successors: list[int] = []
        corners: list[_Corner | None] = []
        branching = 0
        for state in self.index:
            fan = 0
            for m in range(moves):
                pairs = self._successors(state, m)
                successors.extend(self.index[s] for s, _ in pairs)
                corners.extend(c for _, c in pairs)
                first.append(len(successors))
                if m <= self.lattice_moves + CORNER_WAIT:
                    fan += len(pairs)
            branching = max(branching, fan)
        terminal = np.array([s[0] != "z" or s[3] == -1 for s in self.index])
        promise = np.array([s[3] if s[0] == "z" else NO_PROMISE for s in self.index],
                           dtype=np.int64)
        projected = np.array([("h", m) in self.index for m in range(moves)])
        return CornerTable(len(self.index), moves, np.array(first, dtype=np.int64),
                           np.array(successors, dtype=np.int64), self._charges(corners),
                           terminal, branching, promise, projected)

    def _successors(self, state: tuple, m: int) -> list[tuple[tuple, _Corner | None]]:
        """(next state, the corner it charges or None) pairs of table move ``m`` out of
        ``state``."""
        if not self.present[m]:
            return [(state, None)]
        level = self.flat[m]
        if state[0] == "fresh":
            return ([(("h", m), None)] if level
                    else [(("z", m, -1, b), None) for b in self.promises])
        before, rise_in = self._horizontal(state), self._rise_in(state)
        rise_out = float(self.vectors[m, 2])
        if state[0] == "z":
            b = state[3]
            if level:
                return [(("h", m), _Corner(before, m, rise_in, rise_out))] if m == b else []
            return [(("z", m, before, b), _Corner(before, b, rise_in, rise_out))]
        if level:
            return [(("h", m), _Corner(before, m, rise_in, rise_out))]
        return [(("z", m, before, b), _Corner(before, b, rise_in, rise_out))
                for b in self.promises]

    @staticmethod
    def _horizontal(state: tuple) -> int:
        """The last move with a projection before the corner (−1: none)."""
        return state[1] if state[0] == "h" else state[2]

    def _rise_in(self, state: tuple) -> float:
        """The rise of the move into the corner (the last move: ``a`` of ``H(a)``, ``z`` of
        ``Z(z, a, b)``)."""
        return float(self.vectors[state[1], 2])

    def _charges(self, corners: list[_Corner | None]) -> np.ndarray:
        """The evaluator's charge at each corner (0 for None), whose projections in and out
        are those of its moves ``before`` and ``after`` (−1: none, the zero vector) with its
        rises: one call for all of them, the same numbers as one call per corner (the cost
        works row by row)."""
        charged = [(i, c) for i, c in enumerate(corners) if c is not None]
        charges = np.zeros(len(corners))
        if not charged:
            return charges
        into = np.zeros((len(charged), 3))
        out = np.zeros((len(charged), 3))
        for row, (_, corner) in enumerate(charged):
            if corner.before >= 0:
                into[row] = self.vectors[corner.before]
            if corner.after >= 0:
                out[row] = self.vectors[corner.after]
            into[row, 2], out[row, 2] = corner.rise_in, corner.rise_out
        origin = np.zeros((len(charged), 3))
        charges[[i for i, _ in charged]] = self.cost.corners(origin - into, origin, origin + out)
        return charges
