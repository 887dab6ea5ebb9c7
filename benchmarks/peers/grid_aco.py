"""The grid ant colony of AutonomousVehicleControlBeginnersGuide (Shisato Yano and
contributors, MIT licence: LICENSE-AutonomousVehicleControlBeginnersGuide.txt), its search
alone, for side-by-side runs on the same occupancy grids.

From src/components/plan/aco/ant_colony_path_planner.py at commit
34a0b448463960a79dd16dec5f5d02aedafb62d5: the heuristic, neighbour map, transition rule, path
construction with cycle removal, evaporation, elitist deposit and stagnation stop are that
file's, line for line; left out are the world/grid conversion (this class takes cells), the
post-processing of the best path (pruning, shortcuts, densifying: not part of the search, and
off the 8-connected lattice) and the plotting. ``best_cost`` is the 8-connected length of the
best path, as in the original.
"""

from __future__ import annotations

import itertools

import numpy as np

_MOVES_8 = [(-1, 0), (1, 0), (0, -1), (0, 1), (-1, -1), (-1, 1), (1, -1), (1, 1)]


class GridACO:
    """The peer's colony on ``free[row, col]`` from cell ``start`` to ``goal`` ((col, row))."""

    def __init__(self, free: np.ndarray, start: tuple[int, int], goal: tuple[int, int], *,
                 n_ants: int = 12, n_iterations: int = 25, alpha: float = 1.0,
                 beta: float = 5.0, evaporation: float = 0.30, q: float = 150.0,
                 max_steps: int | None = None, elite_fraction: float = 0.10,
                 stagnation_limit: int | None = 8, seed: int = 10) -> None:
        self.free_mask = free
        self.rows, self.cols = free.shape
        self.start_idx, self.goal_idx = tuple(start), tuple(goal)
        self.n_ants, self.n_iterations = n_ants, n_iterations
        self.alpha, self.beta, self.evaporation, self.q = alpha, beta, evaporation, q
        self.max_steps = max_steps or 3 * (self.rows + self.cols)
        self.elite_fraction, self.stagnation_limit = elite_fraction, stagnation_limit
        self._rng = np.random.default_rng(seed)
        self.pheromone = np.ones((self.rows, self.cols), dtype=float)
        self.pheromone[~self.free_mask] = 0.0
        self.heuristic_weight = self._build_heuristic() ** self.beta
        self.neighbor_map = self._build_neighbor_map()
        self.best_path: list[tuple[int, int]] | None = None
        self.best_cost = np.inf
        self.steps = 0

    def _is_free_idx(self, node: tuple[int, int]) -> bool:
        return (0 <= node[0] < self.cols and 0 <= node[1] < self.rows
                and bool(self.free_mask[node[1], node[0]]))

    def _build_heuristic(self) -> np.ndarray:
        yy, xx = np.indices((self.rows, self.cols))
        gx, gy = self.goal_idx
        heuristic = 1.0 / (np.hypot(xx - gx, yy - gy) + 1e-6)
        heuristic[~self.free_mask] = 0.0
        return heuristic

    def _build_neighbor_map(self) -> list[list[tuple]]:
        neighbor_map: list[list[tuple]] = [[() for _ in range(self.cols)]
                                           for _ in range(self.rows)]
        for y in range(self.rows):
            for x in range(self.cols):
                if self._is_free_idx((x, y)):
                    neighbor_map[y][x] = tuple(self._neighbors_for_node((x, y)))
        return neighbor_map

    def _neighbors_for_node(self, node: tuple[int, int]) -> list[tuple[int, int]]:
        x, y = node
        result = []
        for dx, dy in _MOVES_8:
            next_node = (x + dx, y + dy)
            if not self._is_free_idx(next_node):
                continue
            if abs(dx) == 1 and abs(dy) == 1 and (not self._is_free_idx((x + dx, y))
                                                  or not self._is_free_idx((x, y + dy))):
                continue
            result.append(next_node)
        return result

    @staticmethod
    def _path_cost(path: list[tuple[int, int]]) -> float:
        return sum(float(np.hypot(a[0] - b[0], a[1] - b[1]))
                   for a, b in itertools.pairwise(path))

    def _choose_next(self, candidates: list, visited: set) -> tuple[int, int]:
        weights = []
        total = 0.0
        for node in candidates:
            x, y = node
            weight = (self.pheromone[y, x] ** self.alpha * self.heuristic_weight[y, x]
                      * (0.25 if node in visited else 1.0))
            weights.append(weight)
            total += weight
        if total <= 0.0 or not np.isfinite(total):
            return candidates[int(self._rng.integers(len(candidates)))]
        threshold = self._rng.random() * total
        cumulative = 0.0
        for node, weight in zip(candidates, weights, strict=True):
            cumulative += weight
            if cumulative >= threshold:
                return node
        return candidates[-1]

    def _construct_path(self) -> list[tuple[int, int]] | None:
        current = self.start_idx
        path = [current]
        visited = {current}
        for _ in range(self.max_steps):
            if current == self.goal_idx:
                return self._remove_cycles(path)
            candidates = self.neighbor_map[current[1]][current[0]]
            self.steps += 1
            if not candidates:
                return None
            if self.goal_idx in candidates:
                path.append(self.goal_idx)
                return self._remove_cycles(path)
            unvisited = [node for node in candidates if node not in visited]
            current = self._choose_next(unvisited or list(candidates), visited)
            path.append(current)
            visited.add(current)
        return self._remove_cycles(path) if path[-1] == self.goal_idx else None

    @staticmethod
    def _remove_cycles(path: list) -> list:
        cleaned: list = []
        index_by_node: dict = {}
        for node in path:
            if node in index_by_node:
                keep_until = index_by_node[node] + 1
                for removed in cleaned[keep_until:]:
                    index_by_node.pop(removed, None)
                cleaned = cleaned[:keep_until]
                continue
            index_by_node[node] = len(cleaned)
            cleaned.append(node)
        return cleaned

    def _evaporate_pheromone(self) -> None:
        self.pheromone *= 1.0 - self.evaporation
        self.pheromone[~self.free_mask] = 0.0
        self.pheromone = np.maximum(self.pheromone, 1e-6)
        self.pheromone[~self.free_mask] = 0.0

    def _deposit_pheromone(self, path: list, cost: float, multiplier: float = 1.0) -> None:
        if cost <= 0.0:
            return
        amount = multiplier * self.q / cost
        for x, y in path:
            self.pheromone[y, x] += amount

    def search(self) -> float:
        """Run the colony; return the best path's length (inf when none was found)."""
        stale_iterations = 0
        for _ in range(self.n_iterations):
            iteration_paths = []
            improved = False
            for _ in range(self.n_ants):
                path = self._construct_path()
                if path is None:
                    continue
                cost = self._path_cost(path)
                iteration_paths.append((path, cost))
                if cost < self.best_cost:
                    self.best_cost, self.best_path, improved = cost, path, True
            self._evaporate_pheromone()
            if iteration_paths:
                iteration_paths.sort(key=lambda item: item[1])
                n_elite = max(1, int(len(iteration_paths) * self.elite_fraction))
                for path, cost in iteration_paths[:n_elite]:
                    self._deposit_pheromone(path, cost, multiplier=1.0)
                if self.best_path is not None:
                    self._deposit_pheromone(self.best_path, self.best_cost, multiplier=2.0)
            if improved:
                stale_iterations = 0
            elif self.best_path is not None:
                stale_iterations += 1
            if (self.best_path is not None and self.stagnation_limit is not None
                    and stale_iterations >= self.stagnation_limit):
                break
        return self.best_cost
