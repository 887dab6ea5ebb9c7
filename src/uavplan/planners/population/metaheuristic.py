"""Population metaheuristics on a waypoint encoding: PSO, GA, DE and CMA-ES from pymoo, and the
firefly algorithm on pymoo's algorithm interface (the paper's future work asks for PSO, GA and
FA beside ACO).

Encoding (aligned frame, eq. 1): M interior waypoints at evenly spaced x′ = i |SD| / (M + 1),
one decision variable y′_i each, bounded so that the waypoint lies in the map. A candidate is
scored by the one evaluator: its total cost I when feasible, otherwise
``FEASIBLE_BOUND + 1 + violation``, where FEASIBLE_BOUND exceeds the cost of any feasible
candidate, so every feasible path beats every infeasible one.
"""

from __future__ import annotations

import math
import time
from typing import Annotated, Any, ClassVar

import numpy as np
from pydantic import Field
from pymoo.core.algorithm import Algorithm
from pymoo.core.population import Population
from pymoo.core.problem import Problem
from pymoo.core.termination import Termination as PymooTermination
from pymoo.operators.sampling.rnd import FloatRandomSampling
from pymoo.util.display.single import SingleObjectiveOutput

from uavplan.evaluation.evaluate import Metrics, evaluate, path_times
from uavplan.model.scenario import Scenario
from uavplan.planners.base import (
    Callback,
    IterationInfo,
    PlannerParams,
    PlannerSpecs,
    TerminationClock,
    endpoint_result,
    finish,
    register,
)
from uavplan.result import Path, Result, RunStats, Status, WarmState
from uavplan.world.core import World, as_world
from uavplan.world.geometry import AlignedFrame, polyline_lengths

__all__ = ["CMAESPlanner", "DEPlanner", "Firefly", "GAPlanner", "MetaheuristicParams",
           "PSOPlanner", "WaypointProblem"]


class MetaheuristicParams(PlannerParams):
    """Parameters shared by the population planners."""

    waypoints: Annotated[int, Field(ge=1, le=200, description="interior waypoints M")] = 12
    pop_size: Annotated[int, Field(ge=2, le=10_000, description="population size")] = 40
    iterations: Annotated[int, Field(ge=1, le=1_000_000, description="generations")] = 150


class WaypointProblem(Problem):
    """Minimise the evaluator's total cost over the y′ offsets of M waypoints, and in 3-D
    their altitudes too (M more variables, each in the altitude band): every candidate scored
    on the one World, so its threats and obstacles are built once."""

    def __init__(self, problem: Scenario | World, waypoints: int) -> None:
        self.world = as_world(problem)
        self.scenario = scenario = self.world.scenario
        self.frame = AlignedFrame.from_endpoints(scenario.start_xy, scenario.goal_xy)
        length = math.dist(scenario.start_xy, scenario.goal_xy)
        self.x_aligned = length * np.arange(1, waypoints + 1) / (waypoints + 1)
        low, high = self._bounds()
        self.feasible_bound = self._feasible_bound(high - low, length)
        band = scenario.altitude
        if band is not None:
            low = np.concatenate([low, np.full(waypoints, band.min)])
            high = np.concatenate([high, np.full(waypoints, band.max)])
        super().__init__(n_var=len(low), n_obj=1, xl=low, xu=high)

    def _bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """For each x′_i, the y′ interval whose point lies in the map rectangle."""
        b = self.scenario.bounds
        c, s = math.cos(self.frame.theta), math.sin(self.frame.theta)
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
        band = self.scenario.altitude
        climb = 0.0 if band is None else (len(spans) + 1) * (band.max - band.min)
        longest = length + 2.0 * float(np.abs(spans).sum()) + climb + 1.0
        if band is not None:
            longest += band.climb_weight * climb
        per_metre = self.scenario.costs.fuel_weight
        for threat in self.scenario.mobile_threats:
            shrink = 1.0 if threat.radius_rate >= 0 else 1e-3
            floor = max(threat.core_radius, 0.1 * threat.radius * shrink)
            per_metre += threat.weight / floor**2
        return longest * per_metre

    def decode(self, y: np.ndarray) -> np.ndarray:
        """Waypoints S, W_1..W_M, D in the original frame (with their altitudes in 3-D)."""
        count = len(self.x_aligned)
        inner = self.frame.to_map(np.column_stack([self.x_aligned, y[:count]]))
        if self.scenario.is_3d:
            inner = np.column_stack([inner, y[count:]])
        return np.vstack([self.scenario.start, inner, self.scenario.goal])

    def score(self, y: np.ndarray) -> tuple[float, Metrics]:
        """The penalised cost of one candidate and its metrics."""
        waypoints = self.decode(y)
        metrics = evaluate(self.world, waypoints)
        if metrics.feasible:
            return metrics.total_cost, metrics
        violation = max(0.0, -(metrics.min_static_clearance or 0.0)) + max(
            0.0, -(metrics.min_mobile_clearance or 0.0)) + self._vertical_violation(waypoints)
        return self.feasible_bound + 1.0 + violation, metrics

    def _vertical_violation(self, waypoints: np.ndarray) -> float:
        """In 3-D, how far the candidate dips under the terrain clearance and leaves the band,
        in metres (0 in 2-D): the penalty's slope out of the ground."""
        volumes = self.world.volumes
        if volumes is None:
            return 0.0
        ground = volumes.segment_ground_gap(waypoints[:-1], waypoints[1:])
        low, high = volumes.band
        z = waypoints[:, 2]
        return (float(np.maximum(0.0, -ground).sum())
                + float(np.maximum(0.0, low - z).sum() + np.maximum(0.0, z - high).sum()))

    def _evaluate(self, X: np.ndarray, out: dict[str, Any], *args: Any, **kwargs: Any) -> None:
        out["F"] = np.array([[self.score(x)[0]] for x in X])


class Firefly(Algorithm):
    """The firefly algorithm (Yang 2008) on pymoo's algorithm interface.

    Each firefly moves towards every brighter one by β0 e^(−γ r²) of the way (r measured in
    units of the variables' ranges) plus a random step α (u − ½) times the range, with α decaying
    by ``alpha_decay`` per generation; the brightest only takes the random step.
    """

    def __init__(self, pop_size: int = 40, alpha: float = 0.2, beta0: float = 1.0,
                 gamma: float = 1.0, alpha_decay: float = 0.97, **kwargs: Any) -> None:
        super().__init__(output=SingleObjectiveOutput(), **kwargs)
        self.pop_size = pop_size
        self.alpha = alpha
        self.beta0 = beta0
        self.gamma = gamma
        self.alpha_decay = alpha_decay
        self.sampling = FloatRandomSampling()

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
        pull = self.beta0 * np.exp(-self.gamma * distance2) * (F[None, :] < F[:, None])
        moved = X + (pull @ X - pull.sum(axis=1, keepdims=True) * X) / np.maximum(
            1.0, pull.sum(axis=1, keepdims=True))
        moved += self.alpha * (self.random_state.random(X.shape) - 0.5) * span
        return Population.new("X", np.clip(moved, low, high))

    def _advance(self, infills: Population | None = None, **kwargs: Any) -> None:
        self.pop = infills
        self.alpha *= self.alpha_decay


def _library_seed(seed: int | None) -> int | None:
    """A seed in [1, 2³¹ − 1] drawn from ``SeedSequence(seed)``: the cma package reads 0 as
    "pick one at random", so a user's seed 0 must not reach it as 0."""
    if seed is None:
        return None
    return int(np.random.SeedSequence(seed).generate_state(1)[0]) % (2**31 - 1) + 1


class _Stopping(PymooTermination):
    """A run's :class:`~uavplan.planners.base.TerminationClock` as pymoo's termination:
    asked after every generation, with the best score so far for stagnation."""

    def __init__(self, stop: TerminationClock, budget: int) -> None:
        super().__init__()
        self.stop = stop
        self.budget = budget

    def _update(self, algorithm: Algorithm) -> float:
        best = float(algorithm.opt.get("F")[0, 0])
        return 1.0 if self.stop.update(algorithm.n_gen, self.budget, best) else 0.0


class _PopulationPlanner:
    """The shared run: encoding, pymoo's minimize, history, termination and the Result."""

    name: ClassVar[str]
    specs: ClassVar[PlannerSpecs] = PlannerSpecs(iterative=True, anytime=True,
                                                 supports_callback=True)
    #: The budget of the tiny run that loads the evaluator's kernels before the clock starts
    #: (:func:`~uavplan.planners.prepare.prepare_kernels`).
    prepare_budget: ClassVar[dict[str, Any]] = {"pop_size": 4, "iterations": 2}

    def __init__(self, **params: object) -> None:
        self.params = MetaheuristicParams(**params)

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.params!r})"

    def algorithm(self) -> Algorithm:
        """The pymoo algorithm this planner runs."""
        raise NotImplementedError

    def plan(self, world: World, *, seed: int | None, stop: TerminationClock,
             callback: Callback | None, warm_start: WarmState | None) -> Result:
        """Optimise the waypoint offsets; the best candidate is the path."""
        from pymoo.core.callback import Callback as PymooCallback
        from pymoo.optimize import minimize

        started = time.perf_counter()
        p = self.params
        refused = endpoint_result(self.name, world, seed, p)
        if refused is not None:
            return refused
        problem = WaypointProblem(world, p.waypoints)
        budget = stop.budget(p.iterations)
        history: list[float] = []

        class Record(PymooCallback):
            def notify(self, algorithm: Algorithm) -> None:
                best = float(algorithm.opt.get("F")[0, 0])
                history.append(best)
                if callback is not None:
                    callback(IterationInfo(len(history), budget, best, math.nan, 0.0))

        status, message = Status.SUCCESS, ""
        search_started = time.perf_counter()
        try:
            outcome = minimize(problem, self.algorithm(), _Stopping(stop, budget),
                               copy_termination=False, seed=_library_seed(seed),
                               callback=Record(), verbose=False)
            best_y = outcome.X
        except KeyboardInterrupt:
            status, message, best_y = Status.CANCELLED, "cancelled", None
            stop.reason = "cancelled"
        if best_y is None:
            return finish(self.name, world, seed, p, None, status, message or "no candidate")
        waypoints = problem.decode(np.asarray(best_y, dtype=float))
        scenario = world.scenario
        path = Path(waypoints, path_times(waypoints, scenario.uav.speed, scenario.start_time))
        feasible = [h if h <= problem.feasible_bound else None for h in history]
        stats = RunStats(plan_time_s=time.perf_counter() - started,
                         setup_time_s=search_started - started,
                         search_time_s=time.perf_counter() - search_started,
                         termination=stop.reason, iterations=len(history), frame="aligned",
                         extras={"evaluations": len(history) * p.pop_size,
                                 "encoding": f"{p.waypoints} waypoints, y′ offsets"
                                             + (" and altitudes" if scenario.is_3d else ""),
                                 "length": float(polyline_lengths(waypoints).sum())})
        return finish(self.name, world, seed, p, path, status, message,
                      history={"best_cost": feasible}, stats=stats)


@register
class PSOPlanner(_PopulationPlanner):
    """Particle swarm optimisation (pymoo's PSO) on the waypoint encoding."""

    name = "pso"

    def algorithm(self) -> Algorithm:
        from pymoo.algorithms.soo.nonconvex.pso import PSO

        return PSO(pop_size=self.params.pop_size)


@register
class GAPlanner(_PopulationPlanner):
    """A real-coded genetic algorithm (pymoo's GA: SBX crossover, polynomial mutation)."""

    name = "ga"

    def algorithm(self) -> Algorithm:
        from pymoo.algorithms.soo.nonconvex.ga import GA

        return GA(pop_size=self.params.pop_size, eliminate_duplicates=True)


@register
class DEPlanner(_PopulationPlanner):
    """Differential evolution (pymoo's DE, DE/rand/1/bin)."""

    name = "de"

    def algorithm(self) -> Algorithm:
        from pymoo.algorithms.soo.nonconvex.de import DE

        return DE(pop_size=self.params.pop_size)


@register
class FireflyPlanner(_PopulationPlanner):
    """The firefly algorithm (:class:`Firefly`) on the waypoint encoding."""

    name = "fa"

    def algorithm(self) -> Algorithm:
        return Firefly(pop_size=self.params.pop_size)


@register
class CMAESPlanner(_PopulationPlanner):
    """CMA-ES (pymoo's wrapper of the ``cma`` package) on the waypoint encoding."""

    name = "cmaes"

    def algorithm(self) -> Algorithm:
        from pymoo.algorithms.soo.nonconvex.cmaes import CMAES

        return CMAES(popsize=self.params.pop_size, sigma=0.3, restarts=2)
