"""Population metaheuristics on a waypoint encoding: PSO, GA and DE from pymoo, and the firefly
algorithm and CMA-ES on pymoo's algorithm interface (the paper's future work asks for PSO, GA and
FA beside ACO); the encoding and the algorithms themselves are in :mod:`.algorithms`.

pymoo is the ``population`` extra: without it the planners are still registered and listed,
and constructing one is a one-line
:class:`~uavplan.errors.MissingExtraError` naming ``pip install 'uavplan[population]'``.
"""

from __future__ import annotations

import math
import time
from typing import TYPE_CHECKING, Annotated, Any, ClassVar, Literal

import numpy as np
from pydantic import Field

from uavplan.errors import ScenarioError, import_extra
from uavplan.evaluation.evaluate import path_times
from uavplan.planners.base import (
    Callback,
    IterationInfo,
    Planner,
    PlannerParams,
    PlannerSpecs,
    TerminationClock,
    endpoint_result,
    finish,
    stop_outcome,
)
from uavplan.planners.registry import register
from uavplan.result import Path, Result, RunStats, WarmState
from uavplan.world.core import Problem
from uavplan.world.geometry import polyline_lengths

if TYPE_CHECKING:
    from pymoo.core.algorithm import Algorithm

__all__ = ["CMAESPlanner", "DEPlanner", "FireflyPlanner", "GAPlanner", "MetaheuristicParams",
           "PSOPlanner"]

#: The module of the pymoo algorithms every population planner runs: importing it (and with it
#: every part of pymoo they use) is the check that the ``population`` extra is installed and
#: recent enough.
_ALGORITHMS = "uavplan.planners.population.algorithms"

#: What the decision variables of each interior waypoint are, per coordinate after the first.
_ENCODED = ("y′ offsets", "altitudes")


class MetaheuristicParams(PlannerParams):
    """Parameters shared by the population planners."""

    waypoints: Annotated[int, Field(ge=1, le=200, description="interior waypoints M")] = 12
    pop_size: Annotated[int, Field(ge=2, le=10_000, description="population size")] = 40
    iterations: Annotated[int, Field(ge=1, le=1_000_000, description="generations")] = 150
    initial: Annotated[Literal["random", "lattice"], Field(description=(
        "the first population: random (uniform in the bounds) or lattice (one candidate is "
        "the shortest lattice path, astar's, read onto the waypoints; CMA-ES starts its mean "
        "there)"))] = "random"


class _PopulationPlanner(Planner):
    """The shared run: encoding, pymoo's minimize, history, termination and the Result."""

    name: ClassVar[str]
    specs: ClassVar[PlannerSpecs] = PlannerSpecs(iterative=True, anytime=True,
                                                 supports_callback=True,
                                                 supports_objective=True)
    params_type = MetaheuristicParams
    #: The budget of the tiny run that loads the evaluator's kernels before the clock starts
    #: (:func:`~uavplan.planners.prepare.prepare_kernels`).
    prepare_budget: ClassVar[dict[str, Any]] = {"pop_size": 4, "iterations": 2}
    def __init__(self, **params: object) -> None:
        import_extra(_ALGORITHMS, "population", f"planner {self.name}", package="pymoo")
        super().__init__(**params)

    def algorithm(self, initial: np.ndarray | None) -> Algorithm:
        """The pymoo algorithm this planner runs, its first population holding ``initial``
        when one is given (``initial: lattice``)."""
        raise NotImplementedError

    def _solve(self, problem: Problem, *, seed: int | None, stop: TerminationClock,
               callback: Callback | None, warm_start: WarmState | None) -> Result:
        """Optimise the waypoint offsets; the best candidate is the path (on a cancel, the
        best of the last finished generation)."""
        from pymoo.core.callback import Callback as PymooCallback
        from pymoo.optimize import minimize

        from uavplan.planners.population.algorithms import ClockTermination, WaypointProblem

        started = time.perf_counter()
        p = self.params
        refused = endpoint_result(self.name, problem, seed, p)
        if refused is not None:
            return refused
        encoding = WaypointProblem(problem, p.waypoints, stop)
        initial = (_lattice_candidate(problem, encoding, seed, stop) if p.initial == "lattice"
                   else None)
        budget = stop.budget(p.iterations)
        history: list[float] = []
        best: list[np.ndarray] = []
        evaluations = [0]

        class Record(PymooCallback):
            def notify(self, algorithm: Algorithm) -> None:
                cost = float(algorithm.opt.get("F")[0, 0])
                history.append(cost)
                evaluations[0] = algorithm.evaluator.n_eval
                best[:] = [np.array(algorithm.opt.get("X")[0], dtype=float)]
                if callback is not None:
                    callback(IterationInfo(len(history), budget, cost, math.nan,
                                           float(cost <= encoding.feasible_bound)))

        search_started = time.perf_counter()
        try:
            minimize(encoding, self.algorithm(initial), ClockTermination(stop, budget),
                     copy_termination=False, seed=_library_seed(seed), callback=Record(),
                     verbose=False)
        except KeyboardInterrupt:
            stop.cancelled()
        status, message = stop_outcome(stop, bool(best), "no candidate")
        if not best:
            return finish(self.name, problem, seed, p, None, status, message)
        waypoints = encoding.decode(best[0])
        scenario = problem.scenario
        path = Path(waypoints, path_times(waypoints, scenario.uav.speed, scenario.start_time))
        feasible = [h if h <= encoding.feasible_bound else None for h in history]
        stats = RunStats(plan_time_s=time.perf_counter() - started,
                         setup_time_s=search_started - started,
                         search_time_s=time.perf_counter() - search_started,
                         termination=stop.reason, iterations=len(history), frame="aligned",
                         extras={"evaluations": evaluations[0],
                                 "encoding": f"{p.waypoints} waypoints, "
                                             + " and ".join(_ENCODED[:scenario.dims - 1]),
                                 "length": float(polyline_lengths(waypoints).sum()),
                                 **_initial_stats(encoding, initial, p.initial)})
        return finish(self.name, problem, seed, p, path, status, message,
                      history={"best_cost": feasible}, stats=stats)


@register
class PSOPlanner(_PopulationPlanner):
    """Particle swarm optimisation (pymoo's PSO) on the waypoint encoding."""

    name = "pso"

    def algorithm(self, initial: np.ndarray | None) -> Algorithm:
        from uavplan.planners.population.algorithms import PortablePSO

        return PortablePSO(pop_size=self.params.pop_size,
                           **_sampling(initial, latin_hypercube=True))


@register
class GAPlanner(_PopulationPlanner):
    """A real-coded genetic algorithm (pymoo's GA: SBX crossover, polynomial mutation)."""

    name = "ga"

    def algorithm(self, initial: np.ndarray | None) -> Algorithm:
        from pymoo.algorithms.soo.nonconvex.ga import GA

        from uavplan.planners.population.algorithms import PortablePM, PortableSBX

        return GA(pop_size=self.params.pop_size, eliminate_duplicates=True,
                  crossover=PortableSBX(), mutation=PortablePM(), **_sampling(initial))


@register
class DEPlanner(_PopulationPlanner):
    """Differential evolution (pymoo's DE, DE/rand/1/bin)."""

    name = "de"

    def algorithm(self, initial: np.ndarray | None) -> Algorithm:
        from uavplan.planners.population.algorithms import PortableDE

        return PortableDE(pop_size=self.params.pop_size, **_sampling(initial))


@register
class FireflyPlanner(_PopulationPlanner):
    """The firefly algorithm (:class:`Firefly`) on the waypoint encoding."""

    name = "fa"

    def algorithm(self, initial: np.ndarray | None) -> Algorithm:
        from uavplan.planners.population.algorithms import Firefly

        return Firefly(pop_size=self.params.pop_size, **_sampling(initial))


class CMAESParams(MetaheuristicParams):
    """The population planners' parameters and CMA-ES's restarts."""

    restarts: Annotated[int, Field(ge=0, le=20, description=(
        "IPOP restarts: a converged run starts again with twice the population, at most "
        "this many times; then the run ends (termination: converged)"))] = 2


@register
class CMAESPlanner(_PopulationPlanner):
    """CMA-ES (:class:`~uavplan.planners.population.algorithms.CMAES`: the tutorial's
    (μ/μ_w, λ)-CMA-ES with IPOP restarts, the same bits on every machine) on the waypoint
    encoding."""

    name = "cmaes"
    params_type = CMAESParams

    def algorithm(self, initial: np.ndarray | None) -> Algorithm:
        from uavplan.planners.population.algorithms import CMAES

        # from a known path, steps of a twentieth of each range search near it
        sigma = 0.3 if initial is None else 0.05
        return CMAES(pop_size=self.params.pop_size, sigma=sigma,
                     restarts=self.params.restarts, x0=initial)


def _lattice_candidate(problem: Problem, encoding: Any, seed: int | None,
                       stop: TerminationClock) -> np.ndarray | None:
    """The shortest lattice path (``astar`` on ``problem``, its world shared, within what is
    left of the run's time) read onto the encoding (:meth:`WaypointProblem.encode`), even when
    it crosses a mobile core (it is then scored as infeasible, and still a passage between
    the static threats); None when astar finds none in time, its lattice is over the memory
    budget or the run is cancelled, and the first population is then drawn at random (or the
    cancelled run ends). The lattice's construction is not itself bounded by the time limit:
    a search that starts late is stopped by it."""
    from uavplan.model.objective import LinearForm
    from uavplan.planners.registry import get_planner

    if stop.out_of_time():
        return None
    shortest = problem.with_paper_cost(LinearForm(threat=0.0, length=1.0, ascent=0.0))
    limit = stop.rule.time_limit
    left = None if limit is None else max(limit - stop.elapsed, 1e-3)
    try:
        found = get_planner("astar").plan(shortest, seed=seed, time_limit=left,
                                          cancel=stop.cancel)
    except ScenarioError:  # a lattice over the memory budget: start at random
        return None
    except KeyboardInterrupt:
        stop.cancelled()
        return None
    if found.path is None:
        return None
    return encoding.encode(found.path.waypoints)


def _sampling(initial: np.ndarray | None, *, latin_hypercube: bool = False) -> dict[str, Any]:
    """pymoo's first-population keyword for a population that holds ``initial`` and is
    otherwise drawn as the algorithm draws it by default (uniformly, or for PSO by Latin
    hypercube); none without one."""
    if initial is None:
        return {}
    from pymoo.operators.sampling.lhs import LHS
    from pymoo.operators.sampling.rnd import FloatRandomSampling

    from uavplan.planners.population.algorithms import SamplingWith

    base = LHS() if latin_hypercube else FloatRandomSampling()
    return {"sampling": SamplingWith(initial, base)}


def _initial_stats(encoding: Any, initial: np.ndarray | None, requested: str
                   ) -> dict[str, Any]:
    """For a run asked to start from the lattice: the lattice candidate's penalised cost
    (``None`` when astar found no path and the population was drawn at random)."""
    if requested != "lattice":
        return {}
    return {"initial_cost": None if initial is None else encoding.score(initial)[0]}


def _library_seed(seed: int | None) -> int | None:
    """The seed pymoo is handed: one in [1, 2³¹ − 1] drawn from ``SeedSequence(seed)``, so
    that every user seed, 0 and ones of any size included, gives its own stream."""
    if seed is None:
        return None
    return int(np.random.SeedSequence(seed).generate_state(1)[0]) % (2**31 - 1) + 1
