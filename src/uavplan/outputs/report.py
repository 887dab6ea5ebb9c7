"""What the commands write and read back: a run's ``--out`` folder, a comparison's tables, a
flight's files, the JSON and text they print, and result files (of ``plan``, ``simulate`` or
``compare`` rows) read for ``export``, ``animate`` and ``view``. Every file error is one
ScenarioError (reading) or OutputError (writing) naming the path.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable, Sequence
from fnmatch import fnmatch
from pathlib import Path as FilePath
from typing import TYPE_CHECKING, Any

import numpy as np

from uavplan import scenario_path
from uavplan.errors import count_text
from uavplan.evaluation.evaluate import Metrics, PathError, check_path, evaluate
from uavplan.model.files import (
    make_folder,
    parse_json,
    read_text,
    refuse_input,
    write_text,
    writing,
)
from uavplan.model.scenario import Scenario, ScenarioError, load_scenario
from uavplan.result import Path, Result, path_from_document, read_path, write_path

if TYPE_CHECKING:
    from uavplan.evaluation.fleet import FleetMetrics
    from uavplan.planners.fleet import FleetResult
    from uavplan.world.core import Problem, World

__all__ = ["batch_failures", "comparison_table", "fleet_flight_summary", "fleet_missions",
           "fleet_names", "fleet_summary",
           "flight_summary", "json_text", "metrics_text", "parameters_text", "planners_text",
           "read_flights", "read_result", "result_inputs", "result_scenario_file",
           "row_appender", "rows_text", "run_summary", "scenario_path", "scenario_reference",
           "score_fleet_file", "score_path_file", "write_fleet_flight_outputs",
           "write_fleet_outputs", "write_flight_outputs", "write_run_outputs",
           "write_table_outputs"]


def _relative_to(document: dict[str, Any], folder: FilePath) -> dict[str, Any]:
    """``document`` with its ``scenario_file`` relative to ``folder``, where it is written, so
    the folder can move with the scenario (a bundled name stays a name)."""
    reference = document.get("scenario_file")
    if not reference or not FilePath(reference).is_absolute():
        return document
    return document | {"scenario_file": os.path.relpath(reference, folder.resolve())}


def json_text(document: Any) -> str:
    """``document`` as the commands print and write JSON: indented, strict (no NaN)."""
    return json.dumps(document, indent=1, allow_nan=False) + "\n"


def metrics_text(metrics: Metrics) -> str:
    """The metrics as aligned ``name  value`` lines (floats to four decimals, None as -), an
    objective's terms each on a line of its own as ``term <name>``."""
    values = metrics.to_dict()
    terms = values.pop("terms", None) or {}
    values |= {f"term {name}": value for name, value in terms.items()}
    return "".join(f"{key:>22}  {_value_text(value)}\n" for key, value in values.items())


def _value_text(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.4f}"
    return "-" if value is None else str(value)


def run_summary(result: Result) -> str:
    """What ``plan`` prints without ``--json``: planner, status and why, the seed (none for a
    planner that draws no random numbers), the metrics, whether an optimum is exact, and the
    planning time."""
    text = (f"{result.planner} on {result.scenario}: {result.status.value}"
            + (f" ({result.message})" if result.message else "") + _seed_text(result.seed)
            + "\n")
    if result.metrics is not None:
        text += metrics_text(result.metrics)
    if result.stats.extras.get("exact") is False:
        text += (f"{'exact':>22}  no: arrival times merged into "
                 f"{result.stats.extras['time_bucket_s']:.4g} s buckets, optimal up to that "
                 "rounding (exact with time_model: step); the path's cost is exact\n")
    if result.stats.plan_time_s is not None:
        text += f"{'plan_time_s':>22}  {result.stats.plan_time_s:.3f}\n"
    return text


def _seed_text(seed: int | None) -> str:
    return "" if seed is None else f", seed {seed}"


def fleet_summary(result: FleetResult) -> str:
    """What ``plan`` prints for a fleet without ``--json``: planner, status and why, the seed,
    the fleet's total cost, makespan and closest approach, then one line per vehicle."""
    metrics = result.metrics
    text = (f"{result.planner} on {result.scenario}: {result.status.value}"
            + (f" ({result.message})" if result.message else "") + _seed_text(result.seed)
            + f", {count_text(result.orderings, 'priority order')} tried\n")
    text += f"{'total_cost':>22}  {_value_text(metrics.total_cost)}\n"
    text += _search_text(result)
    text += f"{'makespan':>22}  {_value_text(metrics.makespan)}\n"
    text += _closest_text(metrics)
    for run in result.vehicles:
        status = "not planned" if run.result is None else run.result.status.value
        cost = "" if run.metrics is None else f", I = {run.metrics.total_cost:.4f}"
        text += f"{run.name:>22}  {status}{cost}\n"
    return text + f"{'plan_time_s':>22}  {result.plan_time_s:.3f}\n"


def _search_text(result: FleetResult) -> str:
    """The summary line of a conflict-based search: its lower bound, whether the plan is
    proved the joint optimum (on the lattice ``optimal`` searched, to its time buckets unless
    every run was exact: a planner on another lattice may find a cheaper plan), and the nodes
    it expanded (nothing for prioritized planning)."""
    if result.method != "cbs":
        return ""
    extras = result.extras
    proof = f"stopped: {extras['termination']}"
    if extras["optimal"]:
        proof = "proved optimal on its lattice" + ("" if extras["exact"] else
                                                   ", to its time buckets")
    return (f"{'bound':>22}  {_value_text(extras['bound'])} ({proof}, "
            f"{count_text(extras['nodes'], 'node')} expanded)\n")


def _closest_text(metrics: FleetMetrics) -> str:
    """The summary line of a fleet's closest pair (none with fewer than two paths)."""
    closest = metrics.closest
    if closest is None:
        return ""
    return (f"{'closest approach':>22}  {closest.first}-{closest.second} "
            f"{_value_text(closest.clearance)} (separation {metrics.separation:g})\n")


def flight_summary(flight: Any, planner: str, seed: int | None) -> str:
    """What ``simulate`` prints without ``--json``: the outcome, when it replanned, why it
    stopped, the seed and the flown path's metrics."""
    replans = (f" at t = {', '.join(f'{t:.1f}' for t in flight.replan_times)} s"
               if flight.replans else "")
    text = (f"{planner}: {flight.status} after {count_text(flight.replans, 'replan')}{replans}"
            + (f" ({flight.message})" if flight.message else "") + _seed_text(seed) + "\n")
    return text + ("" if flight.metrics is None else metrics_text(flight.metrics))


def fleet_flight_summary(flight: Any, planner: str, seed: int | None) -> str:
    """What ``simulate`` prints for a fleet without ``--json``: the outcome and why, the seed,
    the fleet's closest approach, then one line per vehicle."""
    text = (f"{planner}: {flight.status} after {count_text(flight.replans, 'replan')}"
            + (f" ({flight.message})" if flight.message else "") + _seed_text(seed) + "\n")
    text += _closest_text(flight.metrics)
    for vehicle in flight.vehicles:
        cost = "" if vehicle.metrics is None else f", I = {vehicle.metrics.total_cost:.4f}"
        text += (f"{vehicle.name:>22}  {vehicle.status}, "
                 f"{count_text(vehicle.replans, 'replan')}{cost}\n")
    return text


def planners_text(entries: list[dict[str, str]]) -> str:
    """What ``planners`` prints: one planner a line, its name and what it is."""
    width = max((len(e["name"]) for e in entries), default=0)
    return "".join(f"{e['name']:<{width}}  {e['description']}\n" for e in entries)


def parameters_text(name: str, description: str, entries: list[dict[str, Any]]) -> str:
    """What ``planners NAME`` prints: the planner, then each parameter's name, type and
    range, default and meaning in aligned columns."""
    rows = [(e["name"], " ".join(filter(None, (e["type"], e["range"]))),
             json.dumps(e["default"], ensure_ascii=False), e["description"] or "–")
            for e in entries]
    header = ("parameter", "type and range", "default", "meaning")
    widths = [max(len(r[i]) for r in [header, *rows]) for i in range(3)]
    lines = [f"{name}: {description}", "", *(
        "  ".join(cell.ljust(w) for cell, w in zip(row[:3], widths, strict=True)) + "  " + row[3]
        for row in [header, *rows])]
    return "\n".join(lines) + "\n"


def batch_failures(rows: list[dict[str, Any]]) -> list[str]:
    """Each distinct reason a run of a batch (compare, reproduce) could not run, once."""
    return list(dict.fromkeys(f"{r['planner']} on {r['scenario']}: {r['message']}"
                              for r in rows if r["status"] == "error"))


def _save(ax: Any, file: FilePath) -> None:
    from uavplan.viz.plot import save_figure

    with writing(file, "figure"):
        save_figure(ax, file)


def _path_figure(world: World, path: Path, label: str, title: str, file: FilePath) -> None:
    """The world with its threats at four moments of the flight and the UAV then."""
    from uavplan.viz.plot import legend_beside, plot_path, plot_scenario, plot_uav_positions

    moments = np.linspace(path.times[0], path.times[-1], 4).tolist()
    ax = plot_scenario(world, times=moments, track_until=float(path.times[-1]))
    plot_path(path.waypoints, ax, label=label)
    plot_uav_positions(path.waypoints, path.times, moments, ax)
    ax.set_title(title)
    legend_beside(ax)
    _save(ax, file)


#: The files an output folder holds: the run's document, its path (one per vehicle of a fleet,
#: ``STEM-NAME.csv``), the figures and the flight's animation.
RESULT_FILE = "result.json"
PATH_STEM, FLOWN_STEM = "path", "flown"
PLOT_FILE, THREAT_FILE, PROFILE_FILE, FLIGHT_FILE = (
    "plot.png", "threat.png", "profile.png", "flight.gif")


def write_run_outputs(result: Result, problem: Problem, document: dict[str, Any],
                      out: FilePath) -> None:
    """``result.json`` (``document``), ``path.csv``, ``plot.png`` and ``threat.png`` of one
    planning run of ``problem``, and for a 3-D path ``profile.png``, its altitude profile (the
    figures only for a path the evaluator could score)."""
    from uavplan.viz.plot import figure_text, plot_threat_profile

    scenario = problem.scenario

    make_folder(out)
    write_text(out / RESULT_FILE, json_text(_relative_to(document, out)))
    if result.path is None:
        return
    path_file = out / f"{PATH_STEM}.csv"
    with writing(path_file):
        write_path(result.path, path_file)
    if result.metrics is None:
        return
    name, planner = figure_text(scenario.name), figure_text(result.planner)
    _path_figure(problem.world, result.path, planner,
                 f"{name}: {planner}, I = {result.metrics.total_cost:.3f}", out / PLOT_FILE)
    for figure in _FIGURES_OF_DIMENSION[result.path.dims]:
        figure(scenario, result.path, name, planner, out)
    profile = plot_threat_profile(problem, result.path.waypoints, result.path.times,
                                  label=planner)
    profile.set_title(f"{name}: I_T = {result.metrics.threat_cost:.3f}")
    _save(profile, out / THREAT_FILE)


def write_fleet_outputs(result: FleetResult, world: World, document: dict[str, Any],
                        out: FilePath) -> None:
    """``result.json`` (``document``), ``path-NAME.csv`` for every vehicle with a path, and
    ``plot.png``: the world with every vehicle's path and where each is at four moments."""
    make_folder(out)
    write_text(out / RESULT_FILE, json_text(_relative_to(document, out)))
    flown = [(run.name, run.result.path) for run in result.vehicles
             if run.result is not None and run.result.path is not None and run.result.ok]
    total = result.metrics.total_cost
    _write_fleet_paths(world, flown, PATH_STEM, out,
                       f"{result.planner}, {len(flown)} vehicles"
                       + ("" if total is None else f", ΣI = {total:.3f}"))


def write_fleet_flight_outputs(flight: Any, truth: World, document: dict[str, Any],
                               out: FilePath) -> None:
    """A fleet's closed-loop flight (:class:`~uavplan.experiments.fleet_flight.FleetFlight`):
    ``result.json`` (``document``), ``flown-NAME.csv`` per vehicle, ``plot.png`` and
    ``flight.gif`` with every vehicle in the ``truth`` world."""
    from uavplan.viz.animate import animate
    from uavplan.viz.plot import fleet_flights

    make_folder(out)
    write_text(out / RESULT_FILE, json_text(_relative_to(document, out)))
    flown = [(v.name, v.flown) for v in flight.vehicles if len(v.waypoints) >= 2]
    title = f"{document['planner']}: {flight.status}, {count_text(flight.replans, 'replan')}"
    _write_fleet_paths(truth, flown, FLOWN_STEM, out, title)
    if flown:
        animate(truth, fleet_flights(truth.scenario, flown), out / FLIGHT_FILE, title,
                frames=60)


def _write_fleet_paths(world: World, flown: list[tuple[str, Path]], stem: str, out: FilePath,
                       title: str) -> None:
    """``STEM-NAME.csv`` for each vehicle's path in ``flown``, and ``plot.png`` with every
    vehicle and where each is at four moments (none without a path)."""
    from uavplan.viz.plot import (
        figure_text,
        fleet_flights,
        legend_beside,
        plot_fleet,
        plot_scenario,
    )

    for name, path in flown:
        path_file = out / f"{stem}-{name}.csv"
        with writing(path_file):
            write_path(path, path_file)
    if not flown:
        return
    moments = np.linspace(0.0, max(float(p.times[-1]) for _, p in flown), 4).tolist()
    ax = plot_scenario(world, times=moments, track_until=moments[-1])
    plot_fleet(fleet_flights(world.scenario, flown), moments, ax)
    ax.set_title(f"{figure_text(world.scenario.name)}: {figure_text(title)}")
    legend_beside(ax)
    _save(ax, out / PLOT_FILE)


def _altitude_profile(scenario: Scenario, path: Path, name: str, planner: str,
                      out: FilePath) -> None:
    """``profile.png``: the path's altitude along it, over the ground and the threats."""
    from uavplan.viz.plot import plot_altitude_profile

    altitude = plot_altitude_profile(scenario, path.waypoints, label=planner)
    altitude.legend(fontsize="small")
    altitude.set_title(f"{name}: altitude along the path")
    _save(altitude, out / PROFILE_FILE)


#: The figures an output folder gets beyond the path's and the threat cost's, by the path's
#: dimension: a 3-D path's altitude profile.
_FIGURES_OF_DIMENSION = {2: (), 3: (_altitude_profile,)}


def rows_text(rows: list[dict[str, Any]]) -> str:
    """``rows`` as a rows file holds them: one JSON object a line."""
    return "".join(json.dumps(row) + "\n" for row in rows)


def row_appender(file: FilePath) -> Callable[[dict[str, Any]], None]:
    """Empty the rows file ``file`` and return ``append(row)``, which adds one row to it at
    once: the rows finished so far are on disk whatever ends the batch (the whole file, with
    the gaps to the optimum, is written again at its end)."""
    write_text(file, "")

    def append(row: dict[str, Any]) -> None:
        with writing(file), file.open("a") as handle:
            handle.write(rows_text([row]))

    return append


def write_table_outputs(rows: list[dict[str, Any]], out: FilePath) -> None:
    """``rows.jsonl``, ``table.md`` and ``table.csv`` of a comparison, the rows first."""
    from uavplan.experiments.statistics import summarize
    from uavplan.experiments.tables import table_csv

    make_folder(out)
    write_text(out / "rows.jsonl", rows_text(rows))
    write_text(out / "table.md", comparison_table(rows))
    write_text(out / "table.csv", table_csv(summarize(rows)))


def comparison_table(rows: list[dict[str, Any]]) -> str:
    """The Markdown table of a comparison's rows: mean ± std per scenario and planner, and
    the paired tests between planners."""
    from uavplan.experiments.statistics import paired_tests, summarize
    from uavplan.experiments.tables import table_markdown

    return table_markdown(summarize(rows), paired_tests(rows))


def write_flight_outputs(flight: Any, truth: World, document: dict[str, Any],
                         out: FilePath) -> None:
    """A closed-loop flight's ``flown.csv``, ``result.json`` (``document``), ``plot.png`` and
    ``flight.gif`` in the ``truth`` world: the true threats, and dashed where the UAV
    believed them."""
    from uavplan.viz.animate import animate
    from uavplan.viz.plot import figure_text, solo_flight

    make_folder(out)
    flown = Path(flight.waypoints, flight.times)
    flown_file = out / f"{FLOWN_STEM}.csv"
    with writing(flown_file):
        write_path(flown, flown_file)
    write_text(out / RESULT_FILE, json_text(_relative_to(document, out)))
    _path_figure(truth, flown, f"flown ({count_text(flight.replans, 'replan')})",
                 f"{figure_text(truth.scenario.name)}: {flight.status}", out / PLOT_FILE)
    animate(truth, solo_flight(flown, document["planner"]), out / FLIGHT_FILE,
            document["planner"], frames=60, beliefs=flight.belief_tables())


def scenario_reference(argument: str) -> str:
    """How a result file names its scenario: a bundled name as such, a file by absolute path
    (made relative to the folder the result is written in, see ``write_run_outputs``)."""
    from uavplan import bundled_scenarios

    if not FilePath(argument).exists() and argument in bundled_scenarios():
        return argument
    return str(FilePath(argument).resolve())


def score_path_file(scenario: Scenario, file: FilePath) -> Metrics:
    """The evaluator's metrics of the path in ``file`` (JSON or CSV); a path it cannot score
    is a PathError naming the file."""
    waypoints, times = read_path(file)
    try:
        from uavplan.world.core import Problem

        return evaluate(Problem.from_scenario(scenario), waypoints, times)
    except PathError as exc:
        raise PathError(str(file), exc.field, exc.problem, exc.value) from None


def score_fleet_file(scenario: Scenario, file: FilePath
                     ) -> tuple[list[Metrics | None], FleetMetrics]:
    """The evaluator's metrics of the fleet result in ``file`` (``plan``'s ``--json`` of a
    fleet scenario), a vehicle without a path read as none: each vehicle's and the fleet's
    (:func:`~uavplan.evaluation.fleet.evaluate_fleet`)."""
    from uavplan.evaluation.fleet import evaluate_fleet
    from uavplan.world.core import World

    if file.suffix.lower() == ".csv":
        raise ScenarioError(str(file), "", "a fleet scenario's paths come as its fleet result "
                            "(the result.json of plan --out, or plan --json), which holds "
                            "every vehicle's; a CSV holds one path")
    paths = _fleet_paths(scenario, _result_document(file), str(file))
    return evaluate_fleet(World.from_scenario(scenario), paths)


def _fleet_paths(scenario: Scenario, document: dict[str, Any], source: str
                 ) -> list[Path | None]:
    """Each fleet vehicle's path in a fleet result ``document``, in fleet order (None for a
    vehicle without one), each one the evaluator can score for that vehicle."""
    from uavplan.evaluation.evaluate import path_times

    assert scenario.fleet is not None
    entries = document.get("fleet")
    if not isinstance(entries, list):
        raise ScenarioError(source, "fleet", "a fleet scenario's paths come as a fleet result "
                            "(plan --json): a 'fleet' list of {name, path}")
    by_name = _entries_by_name(entries, source)
    paths: list[Path | None] = []
    for index, uav in enumerate(scenario.fleet.uavs):
        entry = by_name.get(uav.name)
        if entry is None or entry.get("path") is None:
            paths.append(None)
            continue
        waypoints, times = path_from_document(entry, f"{source}: fleet {uav.name}")
        vehicle = scenario.vehicle(index)
        try:
            check_path(vehicle, waypoints, times)
        except PathError as exc:
            raise PathError(f"{source}: fleet {uav.name}", f"path.{exc.field}", exc.problem,
                            exc.value) from None
        stamps = (path_times(waypoints, vehicle.uav.speed, vehicle.start_time)
                  if times is None else times)
        paths.append(Path(waypoints, np.asarray(stamps, dtype=float)))
    return paths


def _entries_by_name(entries: list[Any], source: str) -> dict[str, dict[str, Any]]:
    """A fleet result's entries by vehicle name, each an object with a name of its own."""
    by_name: dict[str, dict[str, Any]] = {}
    for i, entry in enumerate(entries):
        if not isinstance(entry, dict):
            raise ScenarioError(source, f"fleet[{i}]", "must be an object {name, path}",
                                entry)
        name = entry.get("name")
        if not isinstance(name, str):
            raise ScenarioError(source, f"fleet[{i}].name", "must be a vehicle's name (a "
                                "string)", name)
        if name in by_name:
            raise ScenarioError(source, f"fleet[{i}].name", "names a vehicle given before",
                                name)
        by_name[name] = entry
    return by_name


def _result_document(result_file: FilePath) -> dict[str, Any]:
    """The JSON object of a result file (a syntax error or another value is one line)."""
    source = str(result_file)
    document = parse_json(read_text(result_file, "result file"), source, allow_nan=True)
    if not isinstance(document, dict):
        raise ScenarioError(source, "", "a result file is a JSON object")
    return document


def _scenario_of(result_file: FilePath, document: dict[str, Any], scenario: str | None
                 ) -> FilePath:
    """The scenario file of a result: ``scenario`` when given, else the file's
    ``scenario_file`` (relative to the result's folder when it is there)."""
    reference = scenario or document.get("scenario_file")
    if not reference:
        raise ScenarioError(str(result_file), "scenario_file",
                            "not in the file: give the scenario with --scenario")
    if not isinstance(reference, str) or "\0" in reference:
        raise ScenarioError(str(result_file), "scenario_file", "must be a file name or the "
                            "name of a bundled scenario", reference)
    beside = result_file.parent / str(reference)
    if scenario is None and not FilePath(reference).is_absolute() and beside.exists():
        reference = str(beside)
    return scenario_path(str(reference))


def _referenced_files(document: Any, folder: FilePath) -> list[FilePath]:
    """Every file a scenario document names (zone, track, occupancy and terrain files),
    relative ones resolved in ``folder``, the scenario's."""
    found: list[FilePath] = []
    stack = [document]
    while stack:
        node = stack.pop()
        if isinstance(node, dict):
            found += [folder / value for key, value in node.items()
                      if key in ("file", "track") and isinstance(value, str) and value]
            stack += list(node.values())
        elif isinstance(node, list):
            stack += node
    return found


def result_inputs(result_file: FilePath, scenario: str | None = None) -> list[FilePath]:
    """What a command reading ``result_file`` reads: the result, its scenario file and every
    file the scenario names; none of them may be overwritten by its output."""
    return [result_file, *scenario_inputs(result_scenario_file(result_file, scenario))]


def result_scenario_file(result_file: FilePath, scenario: str | None = None) -> FilePath:
    """The scenario file a command reading ``result_file`` loads: ``scenario`` when given,
    else the result's ``scenario_file``."""
    return _scenario_of(result_file, _result_document(result_file), scenario)


def scenario_inputs(scenario_file: FilePath) -> list[FilePath]:
    """A scenario file and every file it names: what a command reading it reads."""
    from uavplan.model.parsing import parse_document

    named = parse_document(scenario_file, read_text(scenario_file, "scenario file"))
    return [scenario_file, *_referenced_files(named, scenario_file.parent)]


#: The files ``plan --out`` and ``simulate --out`` write in their folder, of one UAV or of a
#: fleet (``*``: a vehicle's name).
RUN_OUTPUTS = {
    ("plan", False): (RESULT_FILE, f"{PATH_STEM}.csv", PLOT_FILE, THREAT_FILE, PROFILE_FILE),
    ("plan", True): (RESULT_FILE, f"{PATH_STEM}-*.csv", PLOT_FILE),
    ("simulate", False): (RESULT_FILE, f"{FLOWN_STEM}.csv", PLOT_FILE, FLIGHT_FILE),
    ("simulate", True): (RESULT_FILE, f"{FLOWN_STEM}-*.csv", PLOT_FILE, FLIGHT_FILE),
}


def refuse_run_outputs_over(out: FilePath, inputs: Sequence[FilePath], command: str,
                            fleet: bool) -> None:
    """Refuse an ``--out`` folder where a file ``command`` writes (:data:`RUN_OUTPUTS`) is one
    of its ``inputs`` (by any name): checked before the run, so nothing is planned in vain."""
    if not out.is_dir():
        return
    patterns = RUN_OUTPUTS[(command, fleet)]
    for file in out.iterdir():
        if any(fnmatch(file.name, pattern) for pattern in patterns):
            refuse_input(file, inputs)


def read_result(result_file: FilePath, scenario: str | None = None, uav: str | None = None
                ) -> tuple[Scenario, Path, str]:
    """The scenario, timed path and planner of a result file: the ``--json`` or
    ``result.json`` of ``plan`` and ``simulate``, or one compare row. The scenario is the
    file's ``scenario_file`` unless ``scenario`` is given; the path must be one the evaluator
    can score (finite, times increasing). Of a fleet's result, ``uav`` names the vehicle
    read, and the scenario is that vehicle's (:meth:`Scenario.vehicle
    <uavplan.model.scenario.Scenario.vehicle>`)."""
    from uavplan.evaluation.evaluate import path_times

    source = str(result_file)
    document = _result_document(result_file)
    loaded = load_scenario(_scenario_of(result_file, document, scenario))
    if "fleet" in document or uav is not None:
        loaded, document = _vehicle_of(source, loaded, document, uav)
    if not isinstance(document.get("path"), dict):
        raise ScenarioError(source, "path", "has no path to use", document.get("status"))
    waypoints, times = path_from_document(document, source)
    if len(waypoints) < 2:
        raise ScenarioError(source, "path", "has no path to use", document.get("status"))
    try:
        check_path(loaded, waypoints, times)
    except PathError as exc:
        raise PathError(source, f"path.{exc.field}", exc.problem, exc.value) from None
    times = path_times(waypoints, loaded.uav.speed, loaded.start_time) if times is None else times
    return loaded, Path(waypoints, np.asarray(times, dtype=float)), str(document.get("planner", ""))


def fleet_missions(result_file: FilePath, scenario: str | None = None,
                   uav: str | None = None) -> tuple[list[tuple[str, Scenario, Path]], str]:
    """The vehicles of a fleet result to write missions for, each as (name, its scenario, its
    path), all of them or the one ``uav`` names, and the planner; the scenario is read once.
    A result whose vehicles are not all planned or not all kept apart (the evaluator's check
    of every pair) is refused: missions of a fleet are written for a conflict-free plan only,
    and all of them or none."""
    from uavplan.evaluation.fleet import evaluate_fleet
    from uavplan.world.core import World

    source = str(result_file)
    document = _result_document(result_file)
    loaded, paths = _fleet_result(source, document, _scenario_of(result_file, document,
                                                                   scenario), uav)
    assert loaded.fleet is not None
    names = list(loaded.fleet.names)
    missing = [name for name, path in zip(names, paths, strict=True) if path is None]
    if missing:
        raise ScenarioError(source, "fleet", f"has no path for {', '.join(missing)}: a fleet's "
                            "missions need every vehicle planned")
    _, fleet = evaluate_fleet(World.from_scenario(loaded), paths)
    if fleet.conflicts:
        worst = min(fleet.conflicts, key=lambda c: c.clearance)
        raise ScenarioError(source, "fleet", f"{len(fleet.conflicts)} pairs come closer than "
                            f"the separation {fleet.separation:g} (closest: {worst.first}-"
                            f"{worst.second}, {worst.clearance:.4g}): no missions written")
    vehicles = [(name, loaded.vehicle(i), path) for i, (name, path)
                in enumerate(zip(names, paths, strict=True)) if path is not None
                and uav in (None, name)]
    return vehicles, str(document.get("planner", ""))


def _fleet_result(source: str, document: dict[str, Any], scenario_file: str, uav: str | None
                  ) -> tuple[Scenario, list[Path | None]]:
    """The fleet scenario of a fleet result ``document`` and each vehicle's path in it
    (:func:`_fleet_paths`), refused if the scenario has no fleet or no vehicle ``uav``."""
    loaded = load_scenario(scenario_file)
    if loaded.fleet is None:
        raise ScenarioError(source, "fleet", "is a fleet's result, but its scenario has no "
                            "fleet")
    names = list(loaded.fleet.names)
    if uav is not None and uav not in names:
        raise ScenarioError(source, "fleet", f"has no vehicle {uav!r}; it has "
                            f"{', '.join(names)}", uav)
    return loaded, _fleet_paths(loaded, document, source)


def read_flights(result_file: FilePath, scenario: str | None = None, uav: str | None = None
                 ) -> tuple[Scenario, list[tuple[str, Path]], str]:
    """What a figure of a result file draws: the scenario, each vehicle's (name, timed path)
    and the planner. For a single UAV's result, :func:`read_result`'s one path, named by the
    planner; for a fleet's result, the fleet's scenario and every vehicle that has a path, in
    fleet order, or the one ``uav`` names."""
    source = str(result_file)
    document = _result_document(result_file)
    if "fleet" not in document:
        loaded, path, planner = read_result(result_file, scenario, uav)
        if loaded.fleet is not None:
            raise ScenarioError(source, "fleet", "is one UAV's result, but its scenario has a "
                                "fleet: give the UAV's own scenario with --scenario")
        return loaded, [(planner, path)], planner
    loaded, paths = _fleet_result(source, document,
                                  _scenario_of(result_file, document, scenario), uav)
    assert loaded.fleet is not None
    flights = [(name, path) for name, path in zip(loaded.fleet.names, paths, strict=True)
               if path is not None and uav in (None, name)]
    if not flights:
        raise ScenarioError(source, "fleet", "has no vehicle with a path to draw"
                            if uav is None else f"has no path for vehicle {uav!r}")
    return loaded, flights, str(document.get("planner", ""))


def fleet_names(result_file: FilePath) -> list[str]:
    """The vehicles of a fleet result file, in order (empty for a single UAV's result)."""
    fleet = _result_document(result_file).get("fleet")
    if not isinstance(fleet, list):
        return []
    return [str(entry.get("name")) for entry in fleet if isinstance(entry, dict)]


def _vehicle_of(source: str, loaded: Scenario, document: dict[str, Any], uav: str | None
                ) -> tuple[Scenario, dict[str, Any]]:
    """Vehicle ``uav``'s scenario and entry of a fleet result."""
    fleet = document.get("fleet")
    if not isinstance(fleet, list) or loaded.fleet is None:
        raise ScenarioError(source, "fleet", "is not a fleet's result: leave out --uav")
    names = list(loaded.fleet.names)
    if uav is None:
        raise ScenarioError(source, "fleet", f"holds a fleet ({', '.join(names)}): choose a "
                            "vehicle with --uav NAME")
    if uav not in names:
        raise ScenarioError(source, "fleet", f"has no vehicle {uav!r}; it has "
                            f"{', '.join(names)}", uav)
    index = names.index(uav)
    entry = next((e for e in fleet if isinstance(e, dict) and e.get("name") == uav), None)
    if entry is None:
        raise ScenarioError(source, f"fleet[{index}]", f"has no entry for vehicle {uav!r}")
    return loaded.vehicle(index), entry | {"planner": document.get("planner", "")}
