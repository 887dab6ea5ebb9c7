"""The ``uavplan`` command line (INTERFACE.md): a thin layer over the library.

Exit codes: 0 success; 1 the planner ran but found no valid path (or, for ``evaluate``, the
path is infeasible; for ``compare`` and ``reproduce``, some run did not succeed);
2 bad input, reported as one line on stderr with no traceback; 130 on Ctrl-C and 143 on
SIGTERM, after the finished rows are written.

Names of options: ``-o/--output`` is a file (``-`` for standard output where the output is
text), ``--out`` a folder.
"""

from __future__ import annotations

import json
import math
import secrets
import sys
import warnings
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path as FilePath
from typing import Any

import click
import yaml

from uavplan import bundled_scenarios, interrupts
from uavplan.evaluate import PathError, evaluate
from uavplan.experiments import planner_from_settings
from uavplan.files import STDOUT, write_text, writing
from uavplan.planners.base import IterationInfo, get_planner, planner_names
from uavplan.report import scenario_path
from uavplan.result import read_path
from uavplan.scenario import ScenarioError, load_scenario, scenario_json_schema

__all__ = ["cli", "main"]

EXIT_OK, EXIT_NO_PATH, EXIT_BAD_INPUT = 0, 1, 2
#: Seeds are non-negative integers (numpy's SeedSequence entropy).
SEED = click.IntRange(min=0)
PLANNERS_HELP = "one of: " + ", ".join(planner_names())


class _Seconds(click.ParamType):
    """A positive, finite number of seconds."""

    name = "seconds"

    def convert(self, value: Any, param: click.Parameter | None, ctx: click.Context | None
                ) -> float:
        try:
            seconds = float(value)
        except (TypeError, ValueError):
            self.fail(f"{value!r} is not a number of seconds", param, ctx)
        if not (math.isfinite(seconds) and seconds > 0):
            self.fail(f"must be a positive, finite number of seconds (got {value})", param, ctx)
        return seconds


def _scenario_reference(argument: str) -> str:
    """How a result file names its scenario: a bundled name as such, a file by absolute path."""
    if not FilePath(argument).exists() and argument in bundled_scenarios():
        return argument
    return str(FilePath(argument).resolve())


def _print_json(data: Any) -> None:
    click.echo(json.dumps(data, indent=1, allow_nan=False))


def _format_value(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.4f}"
    return "-" if value is None else str(value)


def _print_metrics(metrics: dict[str, Any]) -> None:
    for key, value in metrics.items():
        click.echo(f"{key:>22}  {_format_value(value)}")


@contextmanager
def _progress(label: str, enabled: bool = True
              ) -> Iterator[Callable[[int, int], None] | None]:
    """A progress bar on stderr when it is a terminal: yields ``advance(done, total)``, or
    None when there is no bar."""
    if not (enabled and sys.stderr.isatty()):
        yield None
        return
    with click.progressbar(length=1, file=sys.stderr, label=label, show_eta=True,
                           show_pos=True) as bar:
        def advance(done: int, total: int) -> None:
            bar.length = max(total, 1)
            bar.update(max(0, done - bar.pos))

        yield advance


@click.group(context_settings={"help_option_names": ["-h", "--help"]},
             epilog="Planners: " + ", ".join(planner_names()))
@click.version_option(package_name="uavplan")
def cli() -> None:
    """Plan UAV paths through static and moving threats (ACO, ACO + APF, exact optima)."""


@cli.command()
@click.argument("scenario")
def validate(scenario: str) -> int:
    """Check a scenario file (or a bundled scenario's name); print 'ok: NAME' or one error
    line."""
    loaded = load_scenario(scenario_path(scenario))
    click.echo(f"ok: {loaded.name}")
    return EXIT_OK


@cli.command()
def schema() -> int:
    """Print the JSON Schema of scenario files."""
    _print_json(scenario_json_schema())
    return EXIT_OK


@cli.command("evaluate")
@click.argument("scenario")
@click.argument("path", type=click.Path(path_type=FilePath))
@click.option("--json", "as_json", is_flag=True, help="Print the metrics as JSON.")
def evaluate_command(scenario: str, path: FilePath, as_json: bool) -> int:
    """Score any path (JSON or CSV) with the paper's cost: threat cost, fuel cost, total,
    length, turns, clearances and feasibility.

    SCENARIO is a file or the name of a bundled scenario. Exits 0 when the path is feasible and
    1 when it is not.
    """
    loaded = load_scenario(scenario_path(scenario))
    waypoints, times = read_path(path)
    try:
        metrics = evaluate(loaded, waypoints, times)
    except PathError as exc:
        raise PathError(str(path), exc.field, exc.problem, exc.value) from None
    if as_json:
        _print_json({"scenario": loaded.name, "path": str(path), "metrics": metrics.to_dict()})
    else:
        _print_metrics(metrics.to_dict())
    return EXIT_OK if metrics.feasible else EXIT_NO_PATH


def _parse_settings(settings: tuple[str, ...]) -> dict[str, Any]:
    """``KEY=VALUE`` pairs, each value read as YAML (``3``, ``0.5``, ``die``, ``[1, 2]``)."""
    params: dict[str, Any] = {}
    for item in settings:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise ScenarioError("--set", key or item, "expected KEY=VALUE", item)
        try:
            params[key.strip()] = yaml.safe_load(value)
        except yaml.YAMLError:
            raise ScenarioError("--set", key, "value is not readable", value) from None
    return params


@cli.command()
@click.argument("scenario")
@click.option("--planner", "planner_name", required=True, metavar="NAME", help=PLANNERS_HELP)
@click.option("--seed", type=SEED, default=None,
              help="Random seed; without it one is drawn and recorded in the result.")
@click.option("--ants", type=int, default=None, help="Ants per iteration (colony planners).")
@click.option("--iterations", type=int, default=None, help="Iterations.")
@click.option("--set", "settings", multiple=True, metavar="KEY=VALUE",
              help="Any planner parameter, repeatable.")
@click.option("--time-limit", type=_Seconds(), default=None, help="Seconds before stopping.")
@click.option("--out", type=click.Path(path_type=FilePath), default=None,
              help="Folder for result.json, path.csv, plot.png and threat.png.")
@click.option("--smooth", is_flag=True,
              help="Shortcut and spline-smooth the path, keeping every step that stays "
                   "feasible and no costlier.")
@click.option("--json", "as_json", is_flag=True, help="Print the result as JSON.")
def plan(scenario: str, planner_name: str, seed: int | None, ants: int | None,
         iterations: int | None, settings: tuple[str, ...], time_limit: float | None,
         out: FilePath | None, smooth: bool, as_json: bool) -> int:
    """Plan a path for SCENARIO (a file or a bundled name) with one planner.

    Exits 0 on success and 1 when the planner found no valid path (the status says why).
    """
    from uavplan.report import write_run_outputs

    loaded = load_scenario(scenario_path(scenario))
    params = _parse_settings(settings)
    for key, value in (("ants", ants), ("iterations", iterations)):
        if value is not None:
            params[key] = value
    planner = planner_from_settings(planner_name, params)
    seed = secrets.randbits(32) if seed is None else seed
    total = getattr(planner.params, "iterations", 0)
    with _progress("planning", not as_json and total > 0) as advance:
        def callback(info: IterationInfo) -> None:
            advance(info.iteration, total)

        result = planner.plan(loaded, seed=seed, time_limit=time_limit,
                              callback=None if advance is None else callback)
    interrupts.check()
    if smooth:
        from uavplan.smoothing import smooth_result

        result = smooth_result(loaded, result)
    document = result.to_dict() | {"scenario_file": _scenario_reference(scenario)}
    if out is not None:
        write_run_outputs(result, loaded, document, out)
    if as_json:
        _print_json(document)
    else:
        click.echo(f"{result.planner} on {result.scenario}: {result.status.value}"
                   + (f" ({result.message})" if result.message else "") + f", seed {seed}")
        if result.metrics is not None:
            _print_metrics(result.metrics.to_dict())
        if result.stats.plan_time_s is not None:
            click.echo(f"{'plan_time_s':>22}  {result.stats.plan_time_s:.3f}")
    return EXIT_OK if result.ok else EXIT_NO_PATH


def _planner_names(planners: str) -> list[str]:
    names = [n.strip() for n in planners.split(",") if n.strip()]
    if not names:
        raise ScenarioError("--planners", "", "give at least one planner", planners)
    return names


def _planner_settings(names: list[str], settings: tuple[str, ...]) -> list[tuple[str, dict]]:
    """``--set NAME.KEY=VALUE`` for one planner, ``--set KEY=VALUE`` for every listed planner
    whose parameters have KEY; each planner validated before anything runs."""
    chosen: dict[str, dict[str, Any]] = {name: {} for name in names}
    for key, value in _parse_settings(settings).items():
        name, dot, field = key.rpartition(".")
        if dot and name not in chosen:
            raise ScenarioError("--set", key, f"{name} is not among --planners")
        targets = [name] if dot else [n for n in names
                                      if field in type(get_planner(n).params).model_fields]
        if not targets:
            raise ScenarioError("--set", key, "no listed planner has this parameter")
        for target in targets:
            chosen[target][field] = value
    for name, params in chosen.items():
        planner_from_settings(name, params)
    return list(chosen.items())


def _all_succeeded(rows: list[dict[str, Any]]) -> int:
    """The exit code of a batch: 0 when every run succeeded; each distinct reason a run could
    not run is told on stderr, one line each."""
    reasons = dict.fromkeys(f"{r['planner']} on {r['scenario']}: {r['message']}"
                            for r in rows if r["status"] == "error")
    for reason in reasons:
        click.echo(f"uavplan: could not run {reason}", err=True)
    return EXIT_OK if rows and all(r["status"] == "success" for r in rows) else EXIT_NO_PATH


def _report_interrupt(rows: list[dict[str, Any]], where: str) -> None:
    click.echo(f"uavplan: interrupted; {len(rows)} finished rows {where}", err=True)


@cli.command("compare")
@click.argument("scenarios", nargs=-1, required=True)
@click.option("--planners", required=True, metavar="A,B,...",
              help="Comma-separated planner names, " + PLANNERS_HELP + ".")
@click.option("--seeds", type=click.IntRange(min=1), default=10, show_default=True,
              help="Seeds 0 … N−1 per scenario and planner.")
@click.option("--set", "settings", multiple=True, metavar="[PLANNER.]KEY=VALUE",
              help="Planner parameter, repeatable; PLANNER.KEY for one planner only.")
@click.option("--workers", type=click.IntRange(min=1), default=None,
              help="Processes (default: every core).")
@click.option("--out", type=click.Path(path_type=FilePath), default=None,
              help="Folder for table.md, table.csv and rows.jsonl.")
@click.option("--json", "as_json", is_flag=True, help="Print the list of result objects.")
def compare_command(scenarios: tuple[str, ...], planners: str, seeds: int,
                    settings: tuple[str, ...], workers: int | None, out: FilePath | None,
                    as_json: bool) -> int:
    """Every SCENARIO × planner × seed: a table of mean ± std like the paper's Table 1, the
    gap to the optimum when 'optimal' is listed, and Wilcoxon p-values for planner pairs.

    A run that cannot run is a row with status 'error' and the reason; the exit code is 0
    when every run succeeded and 1 otherwise.
    """
    from uavplan.experiments import compare, paired_tests, summarize, table_markdown
    from uavplan.report import write_table_outputs

    files = [str(scenario_path(s)) for s in scenarios]
    for file in files:
        load_scenario(file)
    chosen = _planner_settings(_planner_names(planners), settings)
    rows: list[dict[str, Any]] = []

    def report() -> None:
        if out is not None:
            write_table_outputs(rows, out)
        if as_json:
            _print_json(rows)
        else:
            click.echo(table_markdown(summarize(rows), paired_tests(rows)), nl=False)

    try:
        with _progress("runs") as advance:
            compare(files, chosen, range(seeds), workers, rows, advance)
    except KeyboardInterrupt:
        report()
        _report_interrupt(rows, "reported" if out is None else f"written to {out}")
        raise
    report()
    return _all_succeeded(rows)


@cli.command("reproduce")
@click.option("--quick", is_flag=True, help="Fewer seeds: every table and figure quickly.")
@click.option("--seeds", type=click.IntRange(min=1), default=None,
              help="Seeds per case (default 30, or 6 with --quick).")
@click.option("--iterations", type=click.IntRange(min=1), default=None,
              help="Colony iterations (default 400).")
@click.option("--workers", type=click.IntRange(min=1), default=None,
              help="Processes (default: every core).")
@click.option("--out", type=click.Path(path_type=FilePath), default=FilePath("out/reproduce"),
              show_default=True, help="Folder for the tables and figures.")
@click.option("--planners", default="aco,aco-apf", show_default=True, metavar="A,B,...",
              help="Planners beside the optimum (the paper's two, and any other).")
@click.option("--json", "as_json", is_flag=True, help="Print the list of every run's result.")
def reproduce_command(quick: bool, seeds: int | None, iterations: int | None,
                      workers: int | None, out: FilePath, planners: str, as_json: bool) -> int:
    """The paper's experiments on the six bundled scenarios: Table 1 beside the paper's
    numbers and the optimum, convergence curves (Figs. 6–7) and path panels (Figs. 8–15)."""
    from dataclasses import replace

    from uavplan.reproduce import ReproduceConfig, reproduce

    config = ReproduceConfig.quick() if quick else ReproduceConfig()
    names = tuple(_planner_names(planners))
    for name in names:
        get_planner(name)
    changes = {k: v for k, v in (("seeds", seeds), ("iterations", iterations),
                                 ("workers", workers), ("planners", names)) if v is not None}
    try:
        with _progress("runs") as advance:
            rows = reproduce(out, replace(config, **changes), advance)
    except KeyboardInterrupt:
        click.echo(f"uavplan: interrupted; the finished rows and their tables are in {out}/",
                   err=True)
        raise
    if as_json:
        _print_json(rows)
    else:
        click.echo((out / "table1.md").read_text(), nl=False)
        click.echo(f"tables and figures written to {out}/")
    return _all_succeeded(rows)


def _written(output: FilePath) -> None:
    if str(output) != STDOUT:
        click.echo(f"wrote {output}", err=False)


@cli.command("export")
@click.argument("result", type=click.Path(path_type=FilePath))
@click.option("--format", "fmt", default=None,
              type=click.Choice(["plan", "wpl", "geojson", "kml", "csv"]),
              help="Default: from the output's suffix (.plan, .waypoints, .wpl, .geojson, "
                   ".kml, .csv).")
@click.option("--altitude", type=float, default=30.0, show_default=True,
              help="Cruise altitude above home (m), above 0 and at most 10000.")
@click.option("--autopilot", type=click.Choice(["px4", "ardupilot"]), default="px4",
              show_default=True, help="Mission rules to follow (plan and wpl).")
@click.option("--vehicle", type=click.Choice(["multirotor", "fixed-wing", "vtol"]),
              default="multirotor", show_default=True,
              help="Takeoff and landing commands and the smallest acceptance radius.")
@click.option("--acceptance-radius", type=float, default=None,
              help="Waypoint acceptance radius (m); default: the largest the path allows.")
@click.option("--departure-utc", default=None, metavar="HH:MM:SS",
              help="Leave the start at this time of day (ArduPilot: NAV_DELAY after takeoff).")
@click.option("--scenario", default=None, help="Scenario file (default: the result's own).")
@click.option("-o", "--output", type=click.Path(path_type=FilePath), required=True,
              help="The file to write, or - for standard output.")
def export_command(result: FilePath, fmt: str | None, altitude: float, autopilot: str,
                   vehicle: str, acceptance_radius: float | None, departure_utc: str | None,
                   scenario: str | None, output: FilePath) -> int:
    """Write RESULT's path as a flyable mission (QGroundControl .plan or MAVLink WPL: takeoff,
    planned speed, merged waypoints, landing or return; beside it OUTPUT.schedule.json with the
    planned time of every waypoint), or as GeoJSON, KML or CSV. Map x = east, y = north,
    placed at the scenario's geo_origin; altitudes above home. RESULT is the result.json or
    --json output of plan or simulate."""
    from uavplan.export import export_mission, export_path, format_of
    from uavplan.mission import build_mission
    from uavplan.report import read_result

    if fmt is None and str(output) == STDOUT:
        raise click.UsageError("writing to standard output: give --format")
    fmt = fmt or format_of(str(output))
    loaded, path, planner = read_result(result, scenario)
    if fmt not in ("plan", "wpl"):
        write_text(output, export_path(loaded, path, fmt, altitude, planner), f"{fmt} file")
        _written(output)
        return EXIT_OK
    mission = build_mission(loaded, path, autopilot=autopilot, vehicle=vehicle,
                            altitude=altitude, acceptance_radius=acceptance_radius,
                            departure_utc=departure_utc)
    write_text(output, export_mission(loaded, mission, fmt), f"{fmt} file")
    _written(output)
    if str(output) != STDOUT:
        schedule = output.with_name(output.name + ".schedule.json")
        write_text(schedule, json.dumps(mission.schedule(), indent=1) + "\n", "schedule")
        _written(schedule)
    return EXIT_OK


@cli.command("animate")
@click.argument("result", type=click.Path(path_type=FilePath))
@click.option("-o", "--output", type=click.Path(path_type=FilePath), default=None,
              help="A .gif, or an .mp4 with ffmpeg (default: RESULT with .gif).")
@click.option("--frames", type=click.IntRange(min=2, max=1000), default=80, show_default=True)
@click.option("--fps", type=click.IntRange(min=1, max=60), default=10, show_default=True)
@click.option("--scenario", default=None, help="Scenario file (default: the result's own).")
def animate_command(result: FilePath, output: FilePath | None, frames: int, fps: int,
                    scenario: str | None) -> int:
    """The UAV and the mobile threats moving together, with the path flown so far."""
    from uavplan.animate import animate
    from uavplan.report import read_result

    loaded, path, planner = read_result(result, scenario)
    target = output or result.with_suffix(".gif")
    animate(loaded, path, target, planner, frames, fps)
    _written(target)
    return EXIT_OK


@cli.command("view")
@click.argument("result", type=click.Path(path_type=FilePath))
@click.option("-o", "--output", type=click.Path(path_type=FilePath), default=None,
              help="HTML file, or - for standard output (default: RESULT with .html).")
@click.option("--scenario", default=None, help="Scenario file (default: the result's own).")
def view_command(result: FilePath, output: FilePath | None, scenario: str | None) -> int:
    """One self-contained HTML page: threats and UAV at time t, a slider and a play button."""
    from uavplan.animate import write_viewer
    from uavplan.report import read_result

    loaded, path, planner = read_result(result, scenario)
    target = output or result.with_suffix(".html")
    write_viewer(loaded, path, target, planner)
    _written(target)
    return EXIT_OK


@cli.command("simulate")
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
@click.option("--out", type=click.Path(path_type=FilePath), default=None,
              help="Folder for flown.csv, result.json, plot.png and flight.gif.")
@click.option("--json", "as_json", is_flag=True, help="Print the result as JSON.")
def simulate_command(belief: str, truth: str, planner_name: str, seed: int | None,
                     sensing_range: float, replan_every: float, deviation: float,
                     warm_start: bool, settings: tuple[str, ...], out: FilePath | None,
                     as_json: bool) -> int:
    """Fly the plan for BELIEF through TRUTH, sensing and replanning. Exits 0 when the UAV
    arrives and 1 otherwise (collided, stuck, timeout). The JSON (and --out's result.json) is
    a result file: export, animate and view read it."""
    from uavplan.report import write_flight_outputs
    from uavplan.simulate import simulate

    believed = load_scenario(scenario_path(belief))
    real = load_scenario(scenario_path(truth))
    planner = planner_from_settings(planner_name, _parse_settings(settings))
    seed = secrets.randbits(32) if seed is None else seed
    with _progress("flying") as advance:
        flight = simulate(believed, real, planner, seed=seed, sensing_range=sensing_range,
                          replan_every=replan_every, deviation=deviation,
                          warm_start=warm_start,
                          progress=None if advance is None else
                          lambda fraction: advance(round(100 * fraction), 100))
    interrupts.check()
    document = flight.to_dict() | {"planner": planner_name, "seed": seed,
                                   "scenario_file": _scenario_reference(truth)}
    if out is not None:
        write_flight_outputs(flight, real, document, out)
    if as_json:
        _print_json(document)
    else:
        click.echo(f"{planner_name}: {flight.status} after {flight.replans} replans"
                   + (f" at t = {', '.join(f'{t:.1f}' for t in flight.replan_times)} s"
                      if flight.replans else "")
                   + (f" ({flight.message})" if flight.message else "") + f", seed {seed}")
        if flight.metrics is not None:
            _print_metrics(flight.metrics.to_dict())
    return EXIT_OK if flight.status == "arrived" else EXIT_NO_PATH


@contextmanager
def _warnings_as_lines() -> Iterator[None]:
    """Show the warnings raised inside the block as one line each on stderr."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", UserWarning)
        try:
            yield
        finally:
            for warning in caught:
                click.echo(f"uavplan: warning: {warning.message}", err=True)


@cli.command("generate")
@click.option("--count", type=click.IntRange(min=1, max=100_000),
              help="How many random scenarios.")
@click.option("--seed", type=SEED, default=0, show_default=True)
@click.option("--size", type=click.FloatRange(min=0, min_open=True), default=20.0,
              show_default=True, help="Map side (m).")
@click.option("--n-static", type=click.IntRange(min=0), default=6, show_default=True)
@click.option("--n-mobile", type=click.IntRange(min=0), default=2, show_default=True)
@click.option("--suite", type=click.Choice(["scale"]),
              help="Write a fixed suite instead: 'scale' is the scaling benchmarks' problems.")
@click.option("--movingai", type=click.Path(path_type=FilePath, file_okay=False, exists=True),
              help="With --suite scale: a folder with Boston_0_256.map and den520d.map (and "
                   "their .scen files) to add the two city-map cases.")
@click.option("--out", type=click.Path(path_type=FilePath), default=None,
              help="Folder for the scenario files.")
@click.option("-o", "--output", "old_out", type=click.Path(path_type=FilePath), default=None,
              hidden=True)
def generate_command(count: int | None, seed: int, size: float, n_static: int, n_mobile: int,
                     suite: str | None, movingai: FilePath | None, out: FilePath | None,
                     old_out: FilePath | None) -> int:
    """Random scenarios: non-overlapping static threats, mobile threats crossing the
    start–destination corridor when the UAV passes, free start and goal; reproducible.
    With --suite scale, the scale suite (20–160 m maps at 0.5 m, 9–200 static and 2–20
    mobile threats with cores; with --movingai, two city maps with 10 moving threats)."""
    from uavplan.generate import generate_scenarios, scale_suite, write_scenarios

    folder = out or old_out
    if folder is None:
        raise click.UsageError("give --out FOLDER")
    if suite is None and count is None:
        raise click.UsageError("give --count (or --suite)")
    with _warnings_as_lines():
        scenarios = (scale_suite(movingai, seed) if suite == "scale"
                     else generate_scenarios(count, seed, size, n_static, n_mobile))
    with writing(folder, "scenarios"):
        files = write_scenarios(scenarios, folder)
    click.echo(f"wrote {len(files)} scenarios to {folder}")
    return EXIT_OK


class _BenchGroup(click.Group):
    """``bench CONFIG`` runs a batch (``bench run CONFIG``); ``bench summarize ROWS``."""

    def parse_args(self, ctx: click.Context, args: list[str]) -> list[str]:
        if args and args[0] not in self.commands and args[0] not in ("-h", "--help"):
            args = ["run", *args]
        return super().parse_args(ctx, args)


@cli.group("bench", cls=_BenchGroup)
def bench_group() -> None:
    """Batch experiments on dask.distributed: 'bench CONFIG' (or 'bench run CONFIG') runs
    every scenario × planner × seed of CONFIG; 'bench summarize ROWS.jsonl' makes compare's
    tables from the rows."""


@bench_group.command("run")
@click.argument("config", type=click.Path(path_type=FilePath))
@click.option("--scheduler", default="local", show_default=True,
              help="'local' (a cluster of one process per core on this machine) or the "
                   "address of a dask scheduler, such as tcp://host:8786.")
@click.option("-o", "--output", type=click.Path(path_type=FilePath),
              default=FilePath("rows.jsonl"), show_default=True,
              help="The rows file: each finished row is appended at once, and a rerun runs "
                   "only the tasks missing from it.")
def bench_run(config: FilePath, scheduler: str, output: FilePath) -> int:
    """Run every scenario × planner × seed of CONFIG. A task that fails writes an error row
    (status 'error' and why) and the batch goes on."""
    from uavplan.bench import load_config, run_bench

    if str(output) == STDOUT:
        raise click.UsageError("bench appends rows to a file: give -o FILE")
    with _warnings_as_lines():
        loaded, files = load_config(config)
    progress = {"done": 0}
    try:
        with _progress("bench") as advance:
            def track(done: int, total: int) -> None:
                progress["done"] = done
                if advance is not None:
                    advance(done, total)

            written, skipped = run_bench(loaded, files, output, scheduler, track)
    except KeyboardInterrupt:
        click.echo(f"uavplan: interrupted; {progress['done']} rows written to {output} "
                   "(run the same command again to finish)", err=True)
        raise
    click.echo(f"{written} rows written to {output}, {skipped} already there")
    return EXIT_OK


@cli.command("upload")
@click.argument("mission", type=click.Path(path_type=FilePath))
@click.option("--connect", required=True, metavar="ADDRESS",
              help="pymavlink address of the vehicle, e.g. udpout:127.0.0.1:14550 (SITL) or "
                   "/dev/ttyACM0.")
@click.option("--autopilot", type=click.Choice(["px4", "ardupilot"]), default=None,
              help="Whose numbering to use (default: the .plan's firmware; ArduPilot for WPL).")
@click.option("--timeout", type=click.FloatRange(min=0, min_open=True), default=1.5,
              show_default=True, help="Seconds to wait for each answer before sending again.")
@click.option("--retries", type=click.IntRange(min=0, max=100), default=5, show_default=True)
@click.option("--wait", type=click.FloatRange(min=0, min_open=True), default=10.0,
              show_default=True, help="Seconds to wait for the vehicle's first heartbeat.")
def upload_command(mission: FilePath, connect: str, autopilot: str | None, timeout: float,
                   retries: int, wait: float) -> int:
    """Upload a mission file written by ``export`` (.plan or WPL) to a vehicle over MAVLink."""
    from uavplan.link import LinkError, read_mission_file, upload_mission

    items, chosen = read_mission_file(mission, autopilot)
    try:
        count = upload_mission(items, connect, timeout=timeout, retries=retries,
                               heartbeat_timeout=wait)
    except LinkError as exc:
        raise click.ClickException(str(exc)) from None
    click.echo(f"uploaded {count} items ({chosen} numbering) to {connect}")
    return EXIT_OK


@cli.command("download")
@click.option("--connect", required=True, metavar="ADDRESS", help="As for upload.")
@click.option("--timeout", type=click.FloatRange(min=0, min_open=True), default=1.5,
              show_default=True)
@click.option("--retries", type=click.IntRange(min=0, max=100), default=5, show_default=True)
@click.option("--wait", type=click.FloatRange(min=0, min_open=True), default=10.0,
              show_default=True, help="Seconds to wait for the vehicle's first heartbeat.")
@click.option("-o", "--output", type=click.Path(path_type=FilePath), required=True,
              help="QGC WPL 110 file to write.")
def download_command(connect: str, timeout: float, retries: int, wait: float,
                     output: FilePath) -> int:
    """Download the vehicle's mission over MAVLink into a QGC WPL 110 file."""
    from uavplan.link import LinkError, download_mission
    from uavplan.mission import wpl_text

    try:
        items = download_mission(connect, timeout=timeout, retries=retries,
                                 heartbeat_timeout=wait)
    except LinkError as exc:
        raise click.ClickException(str(exc)) from None
    write_text(output, wpl_text(items), "mission file")
    click.echo(f"downloaded {len(items)} items to {output}")
    return EXIT_OK


@bench_group.command("summarize")
@click.argument("rows_file", metavar="ROWS.jsonl", type=click.Path(path_type=FilePath))
def bench_summarize(rows_file: FilePath) -> int:
    """The tables of compare from the rows of bench: one line per scenario, planner with its
    parameters, and lattice."""
    from uavplan.bench import read_rows
    from uavplan.experiments import paired_tests, summarize, table_markdown

    rows = list(read_rows(rows_file))
    click.echo(table_markdown(summarize(rows), paired_tests(rows)), nl=False)
    return EXIT_OK


def _exit_code_of(exc: BaseException) -> int:
    """The exit code of an interrupt: 143 for SIGTERM, 130 for Ctrl-C."""
    return getattr(exc, "code", None) or interrupts.requested() or 130


def main(argv: list[str] | None = None) -> None:
    """Entry point: run the CLI; every bad input is one line and exit code 2, an interrupt
    exits 130 (143 for SIGTERM) with the worker processes stopped."""
    interrupts.install()
    try:
        code = cli.main(args=argv, prog_name="uavplan", standalone_mode=False)
    except ScenarioError as exc:
        click.echo(str(exc), err=True)
        sys.exit(EXIT_BAD_INPUT)
    except OSError as exc:
        where = f"{exc.filename}: " if exc.filename else ""
        click.echo(f"uavplan: {where}{exc.strerror or exc}", err=True)
        sys.exit(EXIT_BAD_INPUT)
    except (KeyboardInterrupt, click.exceptions.Abort) as exc:
        cause = exc.__cause__ if isinstance(exc, click.exceptions.Abort) else exc
        interrupts.exit_now(_exit_code_of(cause or exc))
    except click.ClickException as exc:
        click.echo(f"uavplan: {exc.format_message()}", err=True)
        sys.exit(EXIT_BAD_INPUT)
    finally:
        interrupts.restore()
    sys.exit(code if isinstance(code, int) else EXIT_OK)


if __name__ == "__main__":
    main()
