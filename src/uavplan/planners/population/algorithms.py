"""The parts of the population planners that stand on pymoo (the ``population`` extra): the
waypoint encoding as a pymoo problem, pymoo's PSO, GA and DE with their ``exp`` and ``power``
made portable, the firefly algorithm and CMA-ES on pymoo's algorithm interface and a run's
clock as a pymoo termination. Imported by :mod:`.metaheuristic` when a run starts, so
that the planners are registered and listed without pymoo.

Encoding (aligned frame, eq. 1): M interior waypoints at evenly spaced x′ = i |SD| / (M + 1),
one decision variable y′_i each, bounded so that the waypoint lies in the map. A candidate is
scored by the one evaluator: its total cost I when feasible, otherwise
``FEASIBLE_BOUND + 1 + violation``, where FEASIBLE_BOUND exceeds the cost of any feasible
candidate, so every feasible path beats every infeasible one. :meth:`WaypointProblem.encode`
reads any polyline onto the encoding, which is how a run starts from a lattice path.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from pymoo.algorithms.soo.nonconvex.de import DE
from pymoo.algorithms.soo.nonconvex.ga import FitnessSurvival
from pymoo.algorithms.soo.nonconvex.pso import PSO
from pymoo.core.algorithm import Algorithm
from pymoo.core.individual import Individual
from pymoo.core.population import Population
from pymoo.core.problem import Problem as PymooProblem
from pymoo.core.sampling import Sampling
from pymoo.core.termination import Termination as PymooTermination
from pymoo.core.variable import get
from pymoo.operators.crossover.sbx import SBX
from pymoo.operators.mutation.pm import PM
from pymoo.operators.sampling.rnd import FloatRandomSampling
from pymoo.util.display.single import SingleObjectiveOutput
from pymoo.util.optimum import filter_optimum

from uavplan.evaluation.evaluate import Metrics, evaluate
from uavplan.evaluation.objective import PathBounds, objective_bound
from uavplan.model.terrain import terrain_from_scenario
from uavplan.planners.base import TerminationClock
from uavplan.planners.population.cmaes import CovarianceAdaptation, mirrored
from uavplan.world.core import Problem
from uavplan.world.geometry import AlignedFrame
from uavplan.world.portable import PortableArray, portable_exp

__all__ = ["CMAES", "ClockTermination", "Firefly", "PortableDE", "PortablePM", "PortablePSO",
           "PortableSBX", "SamplingWith", "WaypointProblem"]


class WaypointProblem(PymooProblem):
    """Minimise the evaluator's total cost over the y′ offsets of M waypoints, and in 3-D
    their altitudes too (M more variables, each in the altitude band, and for a band above
    the ground each a height above the ground under its waypoint): every candidate scored
    on the one problem, so its threats and obstacles are built once."""

    def __init__(self, problem: Problem, waypoints: int,
                 stop: TerminationClock | None = None) -> None:
        self.problem = problem
        #: The run's clock, read between candidates (:meth:`_evaluate`).
        self.stop = stop
        self.scenario = scenario = problem.scenario
        self.frame = AlignedFrame.from_endpoints(scenario.start_xy, scenario.goal_xy)
        length = math.dist(scenario.start_xy, scenario.goal_xy)
        self.x_aligned = length * np.arange(1, waypoints + 1) / (waypoints + 1)
        band = scenario.altitude
        #: The ground a band above it is measured from (the world's), or None.
        self.ground = getattr(problem.validity, "band_ground", None)
        low, high = self._bounds()
        self.feasible_bound = self._feasible_bound(high - low, length)
        if band is not None:
            low = np.concatenate([low, np.full(waypoints, band.min)])
            high = np.concatenate([high, np.full(waypoints, band.max)])
        super().__init__(n_var=len(low), n_obj=1, xl=low, xu=high)

    def _bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """For each x′_i, the y′ interval whose point lies in the map rectangle."""
        b = self.scenario.bounds
        c, s = self.frame.direction
        sx, sy = self.frame.origin
        low = np.full(len(self.x_aligned), -np.inf)
        high = np.full(len(self.x_aligned), np.inf)
        # map point = S + x′ (c, s) + y′ (−s, c); each bound is linear in y′
        for base, slope, lo, hi in ((sx + self.x_aligned * c, -s, b.xmin, b.xmax),
                                    (sy + self.x_aligned * s, c, b.ymin, b.ymax)):
            if abs(slope) < 1e-12:
                continue
            a, z = (lo - base) / slope, (hi - base) / slope
            low = np.maximum(low, np.minimum(a, z))
            high = np.minimum(high, np.maximum(a, z))
        return low, high

    def _feasible_bound(self, spans: np.ndarray, length: float) -> float:
        """An upper bound on the total cost of any candidate: its longest possible length (each
        waypoint moves at most its span off the line) times the fuel weight plus the largest
        threat cost per metre of eq. 9, Σ_k T_k / d_min,k² (for a shrinking threat, d_min is
        taken at a thousandth of its radius)."""
        climb = (len(spans) + 1) * float(np.ptp(self._z_span()))  # 0 in a plane
        longest = length + 2.0 * float(np.abs(spans).sum()) + climb + 1.0
        longest += self.scenario.climb_weight * climb
        per_metre = self.scenario.costs.fuel_weight
        for threat in self.scenario.mobile_threats:
            shrink = 1.0 if threat.radius_rate >= 0 else 1e-3
            floor = max(threat.core_radius, 0.1 * threat.radius * shrink)
            per_metre += threat.weight / floor**2
        objective = self.scenario.objective
        if objective is None:
            return longest * per_metre
        return objective_bound(objective, self._path_bounds(longest, len(spans), per_metre))

    def _path_bounds(self, longest: float, interior: int, per_metre: float) -> PathBounds:
        """The bounds every term of a candidate stays within (:func:`objective_bound`)."""
        scenario = self.scenario
        fuel = longest * scenario.costs.fuel_weight
        band = scenario.altitude
        sea = self._z_span()
        terrain = terrain_from_scenario(scenario)
        ground = sea if terrain is None else (sea[0] - float(terrain.heights.max()),
                                              sea[1] - float(terrain.heights.min()))
        if self.ground is not None and band is not None and band.hold == "path":
            ground = (band.min, band.max)  # between waypoints too
        return PathBounds(longest=longest, interior=interior, threat=longest * per_metre - fuel,
                          fuel=fuel, duration=longest / scenario.uav.speed,
                          static_threats=len(scenario.static_threats), sea_heights=sea,
                          ground_heights=ground)

    def _z_span(self) -> tuple[float, float]:
        """The lowest and highest z a waypoint can take (the band's, over the ground too;
        (0, 0) in a plane)."""
        return self.problem.validity.z_span

    def _heights_under(self, xy: np.ndarray) -> np.ndarray:
        """The ground under each waypoint (x, y) of a band above it, as a column."""
        assert self.ground is not None
        return self.ground.height_at(xy[:, 0], xy[:, 1])[:, None]

    def encode(self, waypoints: np.ndarray) -> np.ndarray:
        """The candidate nearest a polyline from start to goal (map frame): at each station
        x′_i, the y′ (and in 3-D the altitude) where the polyline crosses it, read along the
        polyline's x′ made non-decreasing (its running maximum, so a stretch that turns back
        is passed at the x′ where it returns), each clipped to its variable's bounds. The
        inverse of :meth:`decode` on any polyline that :meth:`decode` made."""
        points = np.asarray(waypoints, dtype=float)
        aligned = self.frame.to_aligned(points[:, :2])
        along = np.maximum.accumulate(aligned[:, 0])
        count = len(self.x_aligned)
        offsets = np.clip(np.interp(self.x_aligned, along, aligned[:, 1]), self.xl[:count],
                          self.xu[:count])
        altitudes = np.array([np.interp(self.x_aligned, along, z) for z in points[:, 2:].T]
                             ).T.reshape(count, -1)  # none in 2-D
        if self.ground is not None:
            inner = self.frame.to_map(np.column_stack([self.x_aligned, offsets]))
            altitudes = altitudes - self._heights_under(inner)
        y = np.concatenate([offsets, altitudes.ravel()])
        return np.clip(y, self.xl, self.xu)

    def decode(self, y: np.ndarray) -> np.ndarray:
        """Waypoints S, W_1..W_M, D in the original frame (with their altitudes in 3-D)."""
        count = len(self.x_aligned)
        inner = self.frame.to_map(np.column_stack([self.x_aligned, y[:count]]))
        altitudes = y[count:].reshape(count, -1)  # none in 2-D
        if self.ground is not None:
            altitudes = altitudes + self._heights_under(inner)
        return np.vstack([self.scenario.start, np.column_stack([inner, altitudes]),
                          self.scenario.goal])

    def score(self, y: np.ndarray) -> tuple[float, Metrics]:
        """The penalised cost of one candidate and its metrics."""
        waypoints = self.decode(y)
        metrics = evaluate(self.problem, waypoints)
        if metrics.feasible:
            return metrics.total_cost, metrics
        violation = max(0.0, -(metrics.min_static_clearance or 0.0)) + max(
            0.0, -(metrics.min_mobile_clearance or 0.0)) + self.problem.validity.vertical_excess(
            waypoints)
        return self.feasible_bound + 1.0 + violation, metrics

    def _evaluate(self, X: np.ndarray, out: dict[str, Any], *args: Any, **kwargs: Any) -> None:
        """Score each candidate; once the run's time limit has passed (or it was cancelled)
        the rest of the generation stays unscored (inf) after the first, so that a large
        population cannot hold the run past its limit: the run ends after this generation,
        with the best candidate scored."""
        scores = np.full((len(X), 1), np.inf)
        for i, x in enumerate(X):
            if i and self.stop is not None and self.stop.out_of_time():
                break
            scores[i, 0] = self.score(x)[0]
        out["F"] = scores


class SamplingWith(Sampling):
    """An algorithm's own sampling (``base``: uniform, or PSO's Latin hypercube) with the first
    sample replaced by ``candidate``: a first population that holds a known path and is
    otherwise drawn as usual."""

    def __init__(self, candidate: np.ndarray, base: Sampling) -> None:
        super().__init__()
        self.candidate = np.asarray(candidate, dtype=float)
        self.base = base

    def _do(self, problem: PymooProblem, n_samples: int, *args: Any, random_state: Any = None,
            **kwargs: Any) -> np.ndarray:
        X = np.array(self.base._do(problem, n_samples, *args, random_state=random_state,
                                   **kwargs), dtype=float)
        X[0] = self.candidate
        return X


class Firefly(Algorithm):
    """The firefly algorithm (Yang 2008) on pymoo's algorithm interface.

    Each firefly moves towards every brighter one by β0 e^(−γ r²) of the way (r measured in
    units of the variables' ranges) plus a random step α (u − ½) times the range, with α decaying
    by ``alpha_decay`` per generation; the brightest only takes the random step.
    """

    def __init__(self, pop_size: int = 40, alpha: float = 0.2, beta0: float = 1.0,
                 gamma: float = 1.0, alpha_decay: float = 0.97,
                 sampling: Sampling | None = None, **kwargs: Any) -> None:
        super().__init__(output=SingleObjectiveOutput(), **kwargs)
        self.pop_size = pop_size
        self.alpha = alpha
        self.beta0 = beta0
        self.gamma = gamma
        self.alpha_decay = alpha_decay
        self.sampling = FloatRandomSampling() if sampling is None else sampling

    def _initialize_infill(self) -> Population:
        return self.sampling.do(self.problem, self.pop_size, random_state=self.random_state)

    def _initialize_advance(self, infills: Population | None = None, **kwargs: Any) -> None:
        self.pop = infills

    def _infill(self) -> Population:
        low, high = self.problem.bounds()
        span = high - low
        X = self.pop.get("X")
        F = self.pop.get("F")[:, 0]
        unit = X / span
        distance2 = ((unit[:, None, :] - unit[None, :, :]) ** 2).sum(axis=-1)
        pull = self.beta0 * portable_exp(-self.gamma * distance2) * (F[None, :] < F[:, None])
        pulled = (pull[:, :, None] * X[None, :, :]).sum(axis=1)  # pull @ X in a fixed order
        moved = X + (pulled - pull.sum(axis=1, keepdims=True) * X) / np.maximum(
            1.0, pull.sum(axis=1, keepdims=True))
        moved += self.alpha * (self.random_state.random(X.shape) - 0.5) * span
        return Population.new("X", np.clip(moved, low, high))

    def _advance(self, infills: Population | None = None, **kwargs: Any) -> None:
        self.pop = infills
        self.alpha *= self.alpha_decay

    def _set_optimum(self) -> None:
        """The best candidate of every generation so far, not of the last one alone: every
        firefly moves, the brightest too, so the best one found would otherwise be lost (as
        pymoo's CMA-ES keeps its own)."""
        pop = self.pop if self.opt is None else Population.merge(self.opt, self.pop)
        self.opt = filter_optimum(pop, least_infeasible=True)


class PortablePSO(PSO):
    """pymoo's PSO with its two uses of numpy's transcendental kernels made portable (their
    last bits differ between CPUs, and the swarm would follow another trajectory): the
    adaptive inertia weight w = 1 / (1 + 1.5 e^(−2.6 f)) (Zhan et al. 2009) taken with
    :func:`~uavplan.world.portable.portable_exp`, and the polynomial mutation of the best
    particle (pymoo's ``pertube_best``) done by :class:`PortablePM`, with the same draws in
    the same order."""

    def _infill(self) -> Population:
        perturb, self.pertube_best = self.pertube_best, False
        try:
            off = super()._infill()
        finally:
            self.pertube_best = perturb
        if perturb:
            best = FitnessSurvival().do(self.problem, self.pop, n_survive=1,
                                        return_indices=True)[0]
            mutation = PortablePM(prob=0.9, eta=self.random_state.uniform(5, 30),
                                  at_least_once=False)
            mutant = mutation(self.problem, Population(Individual(X=self.pop[best].X)),
                              random_state=self.random_state)[0]
            off[best].set("X", mutant.X)
        return off

    def _adapt(self) -> None:
        super()._adapt()
        self.w = 1.0 / (1.0 + 1.5 * portable_exp(-2.6 * self.f))


class PortableDE(DE):
    """pymoo's DE with its variant's polynomial mutation (eta 20, at least one variable) done
    by :class:`PortablePM`."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        mutation = self.mating.mutation
        self.mating.mutation = PortablePM(prob=get(mutation.prob), eta=get(mutation.eta),
                                          at_least_once=mutation.at_least_once)


class _OnPortableArray:
    """A pymoo operator whose ``_do`` runs on a
    :class:`~uavplan.world.portable.PortableArray`, so that its ``np.power`` is the same on
    every machine."""

    def _do(self, problem: PymooProblem, X: np.ndarray, *args: Any, **kwargs: Any
            ) -> np.ndarray:
        return np.asarray(super()._do(problem, X.view(PortableArray), *args, **kwargs))


class PortableSBX(_OnPortableArray, SBX):
    """pymoo's simulated binary crossover, portably (:class:`_OnPortableArray`)."""


class PortablePM(_OnPortableArray, PM):
    """pymoo's polynomial mutation, portably (:class:`_OnPortableArray`)."""


class CMAES(Algorithm):
    """CMA-ES (:class:`~uavplan.planners.population.cmaes.CovarianceAdaptation`) on pymoo's
    algorithm interface, on the variables scaled to the unit cube, with IPOP restarts (Auger
    and Hansen 2005): when a run converges it starts again from the first mean with twice the
    population, at most ``restarts`` times; after the last it sets ``converged`` and ends the
    run. The best candidate ever evaluated is the optimum."""

    def __init__(self, pop_size: int, sigma: float, restarts: int,
                 x0: np.ndarray | None = None, **kwargs: Any) -> None:
        super().__init__(output=SingleObjectiveOutput(), **kwargs)
        self.pop_size = pop_size
        self.sigma = sigma
        self.restarts = restarts
        self.x0 = x0
        self.converged = False

    def _initialize_infill(self) -> Population:
        low, high = self.problem.bounds()
        self._low, self._span = low, high - low
        self._mean0 = (self.random_state.random(len(low)) if self.x0 is None
                       else np.clip((np.asarray(self.x0, dtype=float) - low) / self._span,
                                    0.0, 1.0))
        self._restarted = 0
        self.strategy = CovarianceAdaptation(self._mean0, self.sigma, self.pop_size,
                                             self.random_state)
        first = self._infill()
        if self.x0 is None:
            return first
        return Population.merge(Population.new("X", np.atleast_2d(self.x0)), first)

    def _infill(self) -> Population:
        return Population.new("X", self._low + self._span * mirrored(self.strategy.ask()))

    def _initialize_advance(self, infills: Population | None = None, **kwargs: Any) -> None:
        """The first generation; a given x0 was evaluated with it (so that the run's best is
        never worse than its start) and is not one of the strategy's samples."""
        self._tell(infills if self.x0 is None else infills[1:])
        self.pop = infills

    def _advance(self, infills: Population | None = None, **kwargs: Any) -> None:
        self._tell(infills)
        self.pop = infills

    def _tell(self, samples: Population) -> None:
        """Update the strategy; when it has converged, restart it or end the run."""
        self.strategy.tell(samples.get("F")[:, 0])
        if not self.strategy.converged():
            return
        if self._restarted == self.restarts:
            self.converged = True
            self.termination.force_termination = True  # whatever termination the run has
            return
        self._restarted += 1
        self.strategy = CovarianceAdaptation(self._mean0, self.sigma,
                                             self.strategy.constants.popsize * 2,
                                             self.random_state)

    def _set_optimum(self) -> None:
        pop = self.pop if self.opt is None else Population.merge(self.opt, self.pop)
        self.opt = filter_optimum(pop, least_infeasible=True)


class ClockTermination(PymooTermination):
    """A run's :class:`~uavplan.planners.base.TerminationClock` as pymoo's termination:
    asked after every generation, with the best score so far for stagnation; an algorithm
    that sets ``converged`` (:class:`CMAES` with no restart left) ends the run there."""

    def __init__(self, stop: TerminationClock, budget: int) -> None:
        super().__init__()
        self.stop = stop
        self.budget = budget

    def update(self, algorithm: Algorithm) -> float:
        """pymoo's update, which skips :meth:`_update` once an algorithm has forced the end;
        the clock then says why (``converged``) unless it already had a reason."""
        if getattr(algorithm, "converged", False) and not self.stop.reason:
            self.stop.reason = "converged"
        return super().update(algorithm)

    def _update(self, algorithm: Algorithm) -> float:
        best = float(algorithm.opt.get("F")[0, 0])
        return 1.0 if self.stop.update(algorithm.n_gen, self.budget, best) else 0.0
