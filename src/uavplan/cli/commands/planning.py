"""One run: plan (a path for a scenario) and simulate (a closed-loop flight)."""

from __future__ import annotations

import time
from pathlib import Path as FilePath
from typing import TYPE_CHECKING

import click

from uavplan.cli.commands.common import (
    EXIT_NO_PATH,
    EXIT_OK,
    FILE,
    PLANNERS_HELP,
    SEED,
    Seconds,
    confine_paths_option,
    echo,
    echo_json,
    load_argument,
)
from uavplan.cli.settings import parse_settings
from uavplan.cli.terminal import progress
from uavplan.errors import ParameterError
from uavplan.experiments import interrupts

if TYPE_CHECKING:
    from uavplan.model.scenario import Scenario
    from uavplan.planners.base import Planner
    from uavplan.result import Result

__all__ = ["plan", "planners_command", "simulate_command"]


@click.command()
@click.argument("scenario")
@click.option("--planner", "planner_name", required=True, metavar="NAME", help=PLANNERS_HELP)
@click.option("--seed", type=SEED, default=None,
              help="Random seed; without it one is drawn and recorded in the result.")
@click.option("--ants", type=int, default=None, help="Ants per iteration (colony planners).")
@click.option("--iterations", type=int, default=None, help="Iterations.")
@click.option("--set", "settings", multiple=True, metavar="KEY=VALUE",
              help="Any planner parameter, repeatable.")
@click.option("--time-limit", type=Seconds(), default=None, help="Seconds before stopping.")
@click.option("--out", type=FILE, default=None,
              help="Folder for result.json, path.csv, plot.png and threat.png.")
@click.option("--smooth", is_flag=True,
              help="Shortcut and spline-smooth the path, keeping every step that stays "
                   "feasible and no costlier (within what is left of --time-limit).")
@click.option("--max-nodes", type=click.IntRange(min=1, max=1000), default=None, metavar="N",
              help="Then the cheapest path of at most N interior waypoints along the planned "
                   "one, for objectives that charge per waypoint (no mobile threats).")
@click.option("--fleet-method", type=click.Choice(["prioritized", "cbs"]), default=None,
              help="How a fleet is planned: prioritized (default; one vehicle after "
                   "another) or cbs (conflict-based search: the joint optimum with optimal).")
@click.option("--json", "as_json", is_flag=True, help="Print the result as JSON.")
@confine_paths_option
def plan(scenario: str, planner_name: str, seed: int | None, ants: int | None,
         iterations: int | None, settings: tuple[str, ...], time_limit: float | None,
         out: FilePath | None, smooth: bool, max_nodes: int | None, fleet_method: str | None,
         as_json: bool) -> int:
    """Plan a path for SCENARIO (a file or a bundled name) with one planner.

    Exits 0 on success and 1 when the planner found no valid path (the status says why).
    """
    from uavplan import scenario_path
    from uavplan.experiments.runs import planner_from_settings
    from uavplan.outputs.report import (
        json_text,
        refuse_run_outputs_over,
        run_summary,
        scenario_inputs,
        scenario_reference,
        write_run_outputs,
    )
    from uavplan.world.core import Problem

    loaded = load_argument(scenario)
    if out is not None:
        refuse_run_outputs_over(out, scenario_inputs(scenario_path(scenario)), "plan",
                                loaded.fleet is not None)
    planner = planner_from_settings(planner_name, parse_settings(settings, ants=ants,
                                                                 iterations=iterations))
    if max_nodes is not None:
        from uavplan.planners.node_budget import unsupported

        refused = unsupported(loaded)
        if refused is not None:
            raise ParameterError(loaded.name, "--max-nodes", refused)
    if loaded.fleet is not None:
        return _plan_fleet(scenario, loaded, planner, seed, time_limit,
                           out, smooth, fleet_method or "prioritized", as_json)
    if fleet_method is not None:
        raise ParameterError(loaded.name, "--fleet-method", "only for a scenario with a fleet")
    total = getattr(planner.params, "iterations", 0)
    with progress("planning", not as_json and total > 0) as advance:
        problem = Problem.from_scenario(loaded)
        result = planner.plan(problem, seed=seed, time_limit=time_limit,
                              callback=None if advance is None else
                              lambda info: advance(info.iteration, total))
    interrupted = interrupts.requested() is not None
    if smooth and not interrupted:
        from uavplan.planners.smoothing import smooth_result

        result = smooth_result(problem, result, _smoothing_deadline(time_limit, result))
    if max_nodes is not None and not interrupted:
        from uavplan.planners.node_budget import limit_nodes

        result = limit_nodes(problem, result, max_nodes, field="--max-nodes")
    document = result.to_dict() | {"scenario_file": scenario_reference(scenario)}
    if out is not None and not interrupted:
        write_run_outputs(result, problem, document, out)
    echo(json_text(document) if as_json else run_summary(result), nl=False)
    _exit_if_interrupted(out)
    return EXIT_OK if result.ok else EXIT_NO_PATH


def _smoothing_deadline(time_limit: float | None, result: Result) -> float | None:
    """When ``--smooth`` must stop (a ``time.perf_counter()`` value): what is left of the time
    limit after the planner's own ``plan_time_s`` (kernel loading not counted, as for the
    planner), or None without a limit."""
    if time_limit is None:
        return None
    return time.perf_counter() + max(0.0, time_limit - (result.stats.plan_time_s or 0.0))


def _exit_if_interrupted(out: FilePath | None) -> None:
    """After an interrupted run has printed its ``cancelled`` result (with the best path an
    anytime planner kept), exit 130 (143 for SIGTERM) as every command does: nothing more
    runs (no smoothing, no ``--max-nodes``), and ``--out``, whose plots outlast the shutdown's
    grace, is not written."""
    if interrupts.requested() is None:
        return
    if out is not None:
        echo(f"uavplan: interrupted: {out} was not written; the result above is the run's "
             "so far", err=True)
    interrupts.check()


def _plan_fleet(argument: str, loaded: Scenario, planner: Planner, seed: int | None,
                time_limit: float | None, out: FilePath | None, smooth: bool, method: str,
                as_json: bool) -> int:
    """``plan`` of a scenario with a fleet: every vehicle, by ``method``."""
    from uavplan.outputs.report import (
        fleet_summary,
        json_text,
        scenario_reference,
        write_fleet_outputs,
    )
    from uavplan.planners.fleet import plan_fleet
    from uavplan.world.core import World

    if smooth:
        raise ParameterError(loaded.name, "--smooth", "not for a fleet: smoothing one "
                             "vehicle's path could bring it closer to another")
    world = World.from_scenario(loaded)
    with progress("planning the fleet", not as_json) as advance:
        result = plan_fleet(world, planner, method=method, seed=seed, time_limit=time_limit,
                            progress=advance)
    document = result.to_dict() | {"scenario_file": scenario_reference(argument)}
    if out is not None and interrupts.requested() is None:
        write_fleet_outputs(result, world, document, out)
    echo(json_text(document) if as_json else fleet_summary(result), nl=False)
    _exit_if_interrupted(out)
    return EXIT_OK if result.ok else EXIT_NO_PATH


@click.command("simulate")
@click.argument("belief")
@click.option("--truth", required=True,
              help="The same world with the mobile threats moving as they really do.")
@click.option("--planner", "planner_name", required=True, metavar="NAME", help=PLANNERS_HELP)
@click.option("--seed", type=SEED, default=None,
              help="Random seed; without it one is drawn and recorded in the result.")
@click.option("--sensing-range", type=click.FloatRange(min=0), default=5.0, show_default=True,
              help="Mobile threats within this distance are observed (m).")
@click.option("--replan-every", type=click.FloatRange(min=0, min_open=True), default=2.0,
              show_default=True, help="Seconds between observations.")
@click.option("--deviation", type=click.FloatRange(min=0), default=0.5, show_default=True,
              help="A sensed threat this far from its prediction triggers a replan (m).")
@click.option("--warm-start", is_flag=True,
              help="Seed each replan of a colony planner with the last plan's pheromone.")
@click.option("--set", "settings", multiple=True, metavar="KEY=VALUE",
              help="Planner parameter, repeatable.")
@click.option("--out", type=FILE, default=None,
              help="Folder for flown.csv, result.json, plot.png and flight.gif.")
@click.option("--json", "as_json", is_flag=True, help="Print the result as JSON.")
@confine_paths_option
def simulate_command(belief: str, truth: str, planner_name: str, seed: int | None,
                     sensing_range: float, replan_every: float, deviation: float,
                     warm_start: bool, settings: tuple[str, ...], out: FilePath | None,
                     as_json: bool) -> int:
    """Fly the plan for BELIEF through TRUTH, sensing and replanning. Exits 0 when the UAV
    arrives and 1 otherwise (collided, stuck, timeout, infeasible). The JSON (and --out's
    result.json) is a result file: export, animate and view read it. A fleet flies every
    vehicle, each replanning around the others' current plans."""
    from uavplan import scenario_path
    from uavplan.experiments.fleet_flight import simulate_fleet
    from uavplan.experiments.runs import planner_from_settings
    from uavplan.experiments.simulate import simulate
    from uavplan.outputs.report import (
        fleet_flight_summary,
        flight_summary,
        json_text,
        refuse_run_outputs_over,
        scenario_inputs,
        scenario_reference,
        write_fleet_flight_outputs,
        write_flight_outputs,
    )
    from uavplan.world.core import World

    believed = World.from_scenario(load_argument(belief))
    real = World.from_scenario(load_argument(truth))
    fleet = believed.scenario.fleet is not None
    if out is not None:
        refuse_run_outputs_over(out, [*scenario_inputs(scenario_path(belief)),
                                      *scenario_inputs(scenario_path(truth))], "simulate",
                                fleet)
    planner = planner_from_settings(planner_name, parse_settings(settings))
    fly = simulate_fleet if fleet else simulate
    with progress("flying") as advance:
        flight = fly(believed, real, planner, seed=seed, sensing_range=sensing_range,
                     replan_every=replan_every, deviation=deviation, warm_start=warm_start,
                     progress=None if advance is None else
                     lambda fraction: advance(round(100 * fraction), 100))
    interrupts.check()
    document = flight.to_dict() | {"planner": planner_name, "seed": flight.seed,
                                   "scenario_file": scenario_reference(truth)}
    if out is not None:
        (write_fleet_flight_outputs if fleet else write_flight_outputs)(flight, real, document,
                                                                         out)
    summary = fleet_flight_summary if fleet else flight_summary
    echo(json_text(document) if as_json else summary(flight, planner_name, flight.seed),
         nl=False)
    return EXIT_OK if flight.status == "arrived" else EXIT_NO_PATH


@click.command("planners")
@click.argument("name", required=False)
@click.option("--json", "as_json", is_flag=True, help="Print the list (or NAME's parameters) "
                                                     "as JSON.")
def planners_command(name: str | None, as_json: bool) -> int:
    """List every planner with what it is; with NAME, each of its parameters (for --set):
    type and range, default and meaning."""
    from uavplan.outputs.report import parameters_text, planners_text
    from uavplan.planners.catalog import parameter_entries, planner_entries

    entries = planner_entries()
    if name is None:
        if as_json:
            echo_json(entries)
        else:
            echo(planners_text(entries), nl=False)
        return EXIT_OK
    parameters = parameter_entries(name)
    description = next(e["description"] for e in entries if e["name"] == name)
    if as_json:
        echo_json({"name": name, "description": description, "parameters": parameters})
    else:
        echo(parameters_text(name, description, parameters), nl=False)
    return EXIT_OK
