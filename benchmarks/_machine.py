"""The machine a benchmark ran on, for its results file, and the base revision a benchmark
compares this tree against."""

from __future__ import annotations

import argparse
import os
import platform
import subprocess
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from importlib.metadata import version
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def bench_parser(doc: str) -> argparse.ArgumentParser:
    """The command line of a benchmark: its docstring's first paragraph as the description and
    the rest (how to run it, what it writes) after the options, so that ``--help`` shows it
    and an option the benchmark does not take is refused before anything runs."""
    first, _, rest = doc.strip().partition("\n\n")
    return argparse.ArgumentParser(description=first, epilog=rest.strip(),
                                   formatter_class=argparse.RawDescriptionHelpFormatter)


def comparison_parser(doc: str) -> argparse.ArgumentParser:
    """:func:`bench_parser` with the ``--base REV`` of a benchmark that runs this tree beside a
    revision (:func:`compared_trees`)."""
    parser = bench_parser(doc)
    parser.add_argument("--base", required=True, help="git revision to compare against")
    return parser


def machine_description() -> str:
    """One line: CPU model, cores, OS, Python and the key library versions."""
    cpu = platform.processor() or "unknown CPU"
    try:
        with open("/proc/cpuinfo") as handle:
            for line in handle:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    libs = ", ".join(f"{name} {version(name)}" for name in ("numpy", "numba", "scipy"))
    return (f"{cpu}; {os.cpu_count()} cores; {platform.system()} {platform.release()}; "
            f"Python {platform.python_version()}; {libs}")


def write_results(file: Path, title: str, body: list[str], note: str = "") -> None:
    """Write (and print) a results file: ``# title``, the machine and the load average at the
    end of the run (then ``note``, when given), and ``body``."""
    load = ", ".join(f"{x:.2f}" for x in os.getloadavg())
    lines = [f"# {title}", "",
             f"Machine: {machine_description()}. Load average (1, 5, 15 min) at the end: "
             f"{load}.{' ' + note if note else ''}", "", *body]
    file.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


@contextmanager
def base_tree(revision: str) -> Iterator[tuple[str, Path]]:
    """A detached worktree of ``revision``, for a side-by-side run against this tree: its
    short hash and its ``src`` folder (for PYTHONPATH); removed afterwards."""
    short = subprocess.run(["git", "rev-parse", "--short", revision], cwd=ROOT, check=True,
                           capture_output=True, text=True).stdout.strip()
    with tempfile.TemporaryDirectory() as folder:
        tree = Path(folder) / "base"
        subprocess.run(["git", "worktree", "add", "--detach", "-q", str(tree), short], cwd=ROOT,
                       check=True)
        try:
            yield short, tree / "src"
        finally:
            subprocess.run(["git", "worktree", "remove", "--force", str(tree)], cwd=ROOT,
                           check=True)


@contextmanager
def compared_trees(revision: str) -> Iterator[tuple[str, dict[str, Path]]]:
    """The short hash of ``revision`` and the ``src`` folders to run side by side, labelled
    ``base`` (a worktree of it, :func:`base_tree`) and ``this tree``."""
    with base_tree(revision) as (short, src):
        yield short, {"base": src, "this tree": ROOT / "src"}
