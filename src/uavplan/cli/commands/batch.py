"""Many runs: compare, reproduce and bench (run, summarize)."""

from __future__ import annotations

from pathlib import Path as FilePath
from typing import Any

import click

from uavplan import scenario_path
from uavplan.cli.commands.common import (
    EXIT_OK,
    FILE,
    PLANNERS_HELP,
    Seconds,
    batch_exit,
    confine_paths_option,
    echo,
    echo_json,
)
from uavplan.cli.settings import planner_list
from uavplan.cli.terminal import progress, warnings_as_lines
from uavplan.errors import count_text
from uavplan.model.files import STDOUT

__all__ = ["bench_group", "compare_command", "reproduce_command"]


@click.command("compare")
@click.argument("scenarios", nargs=-1, required=True)
@click.option("--planners", required=True, metavar="A,B,...",
              help="Comma-separated planner names, " + PLANNERS_HELP + ".")
@click.option("--seeds", type=click.IntRange(min=1), default=10, show_default=True,
              help="Seeds 0 … N−1 per scenario and planner.")
@click.option("--set", "settings", multiple=True, metavar="[PLANNER.]KEY=VALUE",
              help="Planner parameter, repeatable; PLANNER.KEY for one planner only.")
@click.option("--time-limit", type=Seconds(), default=None,
              help="Seconds before stopping each run (the optimum's too), as for plan.")
@click.option("--workers", type=click.IntRange(min=1), default=None,
              help="Processes (default: every core). At most one per core and one per 256 MiB "
                   "of available memory: more is capped, with a note.")
@click.option("--out", type=FILE, default=None,
              help="Folder for table.md, table.csv and rows.jsonl.")
@click.option("--json", "as_json", is_flag=True, help="Print the list of result objects.")
@confine_paths_option
def compare_command(scenarios: tuple[str, ...], planners: str, seeds: int,
                    settings: tuple[str, ...], time_limit: float | None, workers: int | None,
                    out: FilePath | None, as_json: bool) -> int:
    """Every SCENARIO × planner × seed: a table of mean ± std like the paper's Table 1, the
    gap to the optimum when 'optimal' is listed, and Wilcoxon p-values for planner pairs.

    A run that cannot run is a row with status 'error' and the reason; the exit code is 0
    when every run succeeded and 1 otherwise.
    """
    from uavplan.cli.settings import settings_per_planner
    from uavplan.experiments.compare import compare
    from uavplan.experiments.runs import worker_limit
    from uavplan.model.scenario import load_scenario
    from uavplan.outputs.report import (
        comparison_table,
        json_text,
        row_appender,
        write_table_outputs,
    )

    if workers is not None and workers > (limit := worker_limit()):
        click.echo(f"uavplan: --workers {workers} capped at {limit} (one per core and per "
                   "256 MiB of available memory)", err=True)
        workers = limit

    # a scenario named twice (by any name) runs once: its seeds are the samples, as a
    # planner listed twice runs once
    named: dict[FilePath, str] = {}
    for scenario in scenarios:
        file = scenario_path(scenario)
        named.setdefault(file.resolve(), str(file))
    files = list(named.values())
    with warnings_as_lines():
        for file in files:
            load_scenario(file)
    chosen = settings_per_planner(planner_list(planners), settings)
    rows: list[dict[str, Any]] = []
    on_row = None if out is None else row_appender(out / "rows.jsonl")

    def report() -> None:
        if out is not None:
            write_table_outputs(rows, out)
        echo(json_text(rows) if as_json else comparison_table(rows), nl=False)

    try:
        with progress("runs") as advance:
            compare(files, chosen, range(seeds), workers, rows, advance, on_row, time_limit)
    except KeyboardInterrupt:
        report()
        echo(f"uavplan: interrupted; {count_text(len(rows), 'finished row')} "
                   + ("reported" if out is None else f"written to {out}"), err=True)
        raise
    report()
    return batch_exit(rows)


@click.command("reproduce")
@click.option("--quick", is_flag=True, help="Fewer seeds: every table and figure quickly.")
@click.option("--seeds", type=click.IntRange(min=1), default=None,
              help="Seeds per case (default 30, or 6 with --quick).")
@click.option("--iterations", type=click.IntRange(min=1), default=None,
              help="Colony iterations (default 400).")
@click.option("--workers", type=click.IntRange(min=1), default=None,
              help="Processes (default: every core).")
@click.option("--out", type=FILE, default=FilePath("out/reproduce"),
              show_default=True, help="Folder for the tables and figures.")
@click.option("--planners", default="aco,aco-apf", show_default=True, metavar="A,B,...",
              help="Planners beside the optimum (the paper's two, and any other).")
@click.option("--json", "as_json", is_flag=True, help="Print the list of every run's result.")
def reproduce_command(quick: bool, seeds: int | None, iterations: int | None,
                      workers: int | None, out: FilePath, planners: str, as_json: bool) -> int:
    """The paper's experiments on the six bundled scenarios: Table 1 beside the paper's
    numbers and the optimum, convergence curves (Figs. 6–7) and path panels (Figs. 8–15)."""
    from dataclasses import replace

    from uavplan.cli.settings import settings_per_planner
    from uavplan.experiments.reproduce import ReproduceConfig, reproduce

    config = ReproduceConfig.quick() if quick else ReproduceConfig()
    names = tuple(planner_list(planners))
    settings_per_planner(list(names), ())
    changes = {k: v for k, v in (("seeds", seeds), ("iterations", iterations),
                                 ("workers", workers)) if v is not None}
    try:
        with progress("runs") as advance:
            rows = reproduce(out, replace(config, planners=names, **changes), advance)
    except KeyboardInterrupt:
        echo(f"uavplan: interrupted; the finished rows and their tables are in {out}/",
                   err=True)
        raise
    if as_json:
        echo_json(rows)
    else:
        echo((out / "table1.md").read_text(), nl=False)
        echo(f"tables and figures written to {out}/")
    return batch_exit(rows)


class _BenchGroup(click.Group):
    """``bench CONFIG`` runs a batch (``bench run CONFIG``); ``bench summarize ROWS``."""

    def parse_args(self, ctx: click.Context, args: list[str]) -> list[str]:
        if args and args[0] not in self.commands and args[0] not in ("-h", "--help"):
            args = ["run", *args]
        return super().parse_args(ctx, args)


@click.group("bench", cls=_BenchGroup)
def bench_group() -> None:
    """Batch experiments on dask.distributed: 'bench CONFIG' (or 'bench run CONFIG') runs
    every scenario × planner × seed of CONFIG; 'bench summarize ROWS.jsonl' makes compare's
    tables from the rows."""


@bench_group.command("run")
@click.argument("config", type=FILE)
@click.option("--scheduler", default="local", show_default=True,
              help="'local' (a cluster of one process per core on this machine) or the "
                   "address of a dask scheduler, such as tcp://host:8786.")
@click.option("-o", "--output", type=FILE,
              default=FilePath("rows.jsonl"), show_default=True,
              help="The rows file: each finished row is appended at once, and a rerun runs "
                   "only the tasks missing from it.")
@confine_paths_option
def bench_run(config: FilePath, scheduler: str, output: FilePath) -> int:
    """Run every scenario × planner × seed of CONFIG. A task that fails writes an error row
    (status 'error' and why) and the batch goes on. Exits 0 when every row of the file is a
    success, as compare does."""
    from uavplan.errors import import_extra
    from uavplan.experiments.bench import load_config, read_rows, run_bench

    import_extra("dask.distributed", "bench", "bench")
    if str(output) == STDOUT:
        raise click.UsageError("bench appends rows to a file: give -o FILE")
    with warnings_as_lines():
        loaded, files = load_config(config)
    finished = {"done": 0}
    try:
        with progress("bench") as advance:
            def track(done: int, total: int) -> None:
                finished["done"] = done
                if advance is not None:
                    advance(done, total)

            with warnings_as_lines():
                written, skipped = run_bench(loaded, files, output, scheduler, track)
    except KeyboardInterrupt:
        echo(f"uavplan: interrupted; {count_text(finished['done'], 'row')} written to {output} "
                   "(run the same command again to finish)", err=True)
        raise
    echo(f"{count_text(written, 'row')} written to {output}, {skipped} already there")
    return batch_exit(list(read_rows(output)))


@bench_group.command("summarize")
@click.argument("rows_file", metavar="ROWS.jsonl", type=FILE)
def bench_summarize(rows_file: FilePath) -> int:
    """The tables of compare from the rows of bench: one line per scenario, planner with its
    parameters, and lattice."""
    from uavplan.experiments.bench import read_rows
    from uavplan.outputs.report import comparison_table

    with warnings_as_lines():
        rows = list(read_rows(rows_file))
    echo(comparison_table(rows), nl=False)
    return EXIT_OK
