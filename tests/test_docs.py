"""Every ``uavplan`` command line of the README and docs runs as written, and every name of
uavplan code in docs/*.md exists.

The lines run in order (later ones read what earlier ones wrote; a line repeated in another
document runs once), in this process, in an empty folder with a copy of the repository's
``examples/``. Lines that set a budget (seeds, iterations, frames) get a tiny
one appended — a repeated option takes its last value — so the suite stays quick; lines with a
placeholder for a cluster address or a vehicle's link cannot run without one and are left out.
"""

from __future__ import annotations

import builtins
import importlib
import inspect
import pkgutil
import re
import shlex
import shutil
import subprocess
import sys
import textwrap
import typing
from pathlib import Path
from types import ModuleType
from typing import Any

import pytest

import uavplan
from uavplan.cli.main import main
from uavplan.model.scenario import Scenario

ROOT = Path(__file__).resolve().parents[1]
DOCUMENTS = ("README.md", "docs/bench.md", "docs/results.md", "docs/model.md",
             "docs/geographic.md", "docs/missions.md")
#: Lines that name a machine only a cluster or a vehicle has.
PLACEHOLDERS = ("SCHEDULER", "<address>", "<the six scenarios>", "--connect")
#: Tiny budgets appended per subcommand.
BUDGETS = {
    "plan": "--iterations 20",
    "compare": "--seeds 1 --set iterations=10 --workers 1",
    "reproduce": "--seeds 1 --iterations 5 --workers 1",
    "simulate": "--set iterations=30",
    "animate": "--frames 4",
}
#: Exit 1 is a documented outcome of these (some run did not succeed on a tiny budget).
MAY_FAIL_RUNS = ("compare", "reproduce")


def _code_lines(text: str) -> list[str]:
    """The lines of the bash blocks, continuations joined and comments dropped, and every
    inline span that is a ``uavplan`` command with arguments (not a mere mention of one)."""
    lines = []
    for block in re.findall(r"```bash\n(.*?)```", text, flags=re.S):
        for line in block.replace("\\\n", " ").splitlines():
            command = re.sub(r"\s+#.*$", "", line).strip()
            if command and not command.startswith("#"):
                lines.append(command)
    spans = (" ".join(span.split()) for span in re.findall(r"`(uavplan [^`]+)`", text))
    return lines + [span for span in spans if len(span.split()) > 2]


def documented_commands() -> list[str]:
    """Each ``uavplan`` invocation of the documents, in their order (``&&`` chains split)."""
    commands = []
    for document in DOCUMENTS:
        for line in _code_lines((ROOT / document).read_text()):
            for part in line.split("&&"):
                command = part.strip().replace(".venv/bin/uavplan", "uavplan")
                if command.startswith("uavplan ") and not any(p in command
                                                               for p in PLACEHOLDERS):
                    commands.append(command)
    return commands


#: The population of the waypoint-encoding planners, when a compare lists one.
WAYPOINT_BUDGET = "--set pop_size=6"


def _with_budget(command: str) -> str:
    subcommand = command.split()[1]
    if subcommand not in BUDGETS or (subcommand in ("plan", "simulate") and (
            "--iterations" in command or re.search(r"--planner (optimal|astar)\b", command))):
        return command
    budget = BUDGETS[subcommand]
    if subcommand == "compare" and re.search(r"\b(pso|ga|de|fa|cmaes)\b", command):
        budget += " " + WAYPOINT_BUDGET
    return f"{command} {budget}"


def test_the_documents_have_the_commands_users_copy() -> None:
    commands = documented_commands()
    subcommands = {c.split()[1] for c in commands}
    assert {"validate", "plan", "evaluate", "compare", "reproduce", "schema", "export",
            "animate", "view", "simulate", "generate", "bench"} <= subcommands
    assert "uavplan bench summarize rows.jsonl" in commands


def _run(command: str, capsys) -> tuple[int, str]:
    """Run one command line in this process (the shell's ``>`` honoured); (exit code, stderr)."""
    arguments, _, target = command.partition(" > ")
    with pytest.raises(SystemExit) as info:
        main(shlex.split(arguments)[1:])
    out, err = capsys.readouterr()
    if target:
        Path(target.strip()).write_text(out)
    return info.value.code, err


def test_every_documented_command_runs_as_written(tmp_path, monkeypatch, capsys) -> None:
    shutil.copytree(ROOT / "examples", tmp_path / "examples")  # what they write stays here
    monkeypatch.chdir(tmp_path)
    for command in dict.fromkeys(_with_budget(c) for c in documented_commands()):
        code, err = _run(command, capsys)
        allowed = (0, 1) if command.split()[1] in MAY_FAIL_RUNS else (0,)
        assert code in allowed, f"{command}: {err[-800:]}"
    assert (tmp_path / "scenario.schema.json").read_text().startswith("{")
    assert (tmp_path / "sim" / "flown.kml").is_file()


@pytest.mark.parametrize("document", DOCUMENTS)
def test_documents_name_only_shipped_example_files(document) -> None:
    for path in re.findall(r"examples/[\w./-]*[\w]", (ROOT / document).read_text()):
        assert (ROOT / path).exists(), f"{document} names {path}"


#: Suffixes that make a dotted name a file name (``evaluate.py``, ``rows.jsonl``), not code.
FILE_SUFFIXES = {"py", "md", "csv", "json", "jsonl", "yaml", "toml", "png", "gif", "mp4",
                 "html", "map", "scen", "plan", "waypoints", "wpl", "geojson", "kml", "npy"}


def _package_modules() -> dict[str, ModuleType]:
    """Every uavplan module by each of its dotted tails: ``uavplan.planners.aco`` is also
    ``planners.aco`` and ``aco``, as the documents name it."""
    names = [info.name for info in pkgutil.walk_packages(uavplan.__path__, "uavplan.")]
    found: dict[str, ModuleType] = {}
    for full in sorted(names, key=lambda n: n.count(".")):
        parts = full.split(".")
        for k in range(len(parts)):
            found.setdefault(".".join(parts[k:]), importlib.import_module(full))
    return found


MODULES = _package_modules()
CLASSES = {name: obj for module in MODULES.values() for name, obj in vars(module).items()
           if inspect.isclass(obj) and obj.__module__.startswith("uavplan")}


def _has(owner: Any, name: str) -> bool:
    """``owner.name`` exists: an attribute, or a field of a class (dataclass, pydantic model,
    named tuple or annotated attribute) that only its instances carry."""
    if hasattr(owner, name):
        return True
    return inspect.isclass(owner) and any(
        name in getattr(klass, "__annotations__", {}) or name in getattr(klass, "model_fields", {})
        for klass in owner.__mro__)


def _field_type(model: Any, name: str) -> Any:
    """The pydantic model type of ``model``'s field ``name`` (through ``X | None``), or None."""
    field = getattr(model, "model_fields", {}).get(name)
    if field is None:
        return None
    kinds = [field.annotation, *typing.get_args(field.annotation)]
    return next((k for k in kinds if inspect.isclass(k) and hasattr(k, "model_fields")), model)


def _resolves(dotted: str) -> bool:
    """``dotted`` names code that exists: the longest known module prefix (or a class of the
    package), then attributes; or a scenario-file field such as ``grid.frame``."""
    parts = dotted.removeprefix("uavplan.").split(".")
    owner: Any = None
    for k in range(len(parts), 0, -1):
        if ".".join(parts[:k]) in MODULES:
            owner, rest = MODULES[".".join(parts[:k])], parts[k:]
            break
    else:
        owner, rest = CLASSES[parts[0]], parts[1:]
    for name in rest:
        if not _has(owner, name):
            return _is_scenario_field(dotted)
        owner = getattr(owner, name, None)
    return True


def _is_scenario_field(dotted: str) -> bool:
    model: Any = Scenario
    for name in dotted.split("."):
        model = _field_type(model, name)
        if model is None:
            return False
    return True


def _exists_anywhere(name: str) -> bool:
    """A bare name of a private function or a called ``name()``: defined in some module or
    class of the package (or a builtin)."""
    owners = [*MODULES.values(), *CLASSES.values()]
    return hasattr(builtins, name) or any(_has(owner, name) for owner in owners)


def _looks_like_code(name: str, called: bool) -> bool:
    parts = name.split(".")
    if len(parts) == 1:
        return name.startswith("_") or called
    return parts[-1] not in FILE_SUFFIXES and (parts[0] in MODULES or parts[0] in CLASSES
                                               or parts[0] == "uavplan")


def code_names(text: str) -> list[str]:
    """The backticked spans of ``text`` that name uavplan code: a dotted name that starts
    with a uavplan module or class (not a file name such as ``evaluate.py``), a private
    ``_name``, or a call ``name()``. Plain words (``iterations``, ``geo_origin``) are
    parameters and fields as often as functions, so they are not taken."""
    spans = (re.fullmatch(r"([A-Za-z_]\w*(?:\.[A-Za-z_]\w*)*)(\(\))?", span.strip())
             for span in re.findall(r"`([^`\n]+)`", text))
    return [m.group(1) for m in spans if m and _looks_like_code(m.group(1), bool(m.group(2)))]


def test_code_names_picks_code_and_leaves_words_and_files() -> None:
    text = ("`evaluate.evaluate`, `grid.py`, `rows.jsonl`, `iterations`, `_fly`, `setup()`, "
            "`uavplan plan x`, `geo_origin.alt`, `Scenario.start_time`")
    assert code_names(text) == ["evaluate.evaluate", "_fly", "setup", "Scenario.start_time"]
    assert not _resolves("evaluate.no_such_function") and not _exists_anywhere("_no_such")
    assert _resolves("grid.frame") and _resolves("kernels.WalkSpec.t_origin")


@pytest.mark.parametrize("document", sorted(p.name for p in (ROOT / "docs").glob("*.md")))
def test_documents_name_only_code_that_exists(document) -> None:
    names = code_names((ROOT / "docs" / document).read_text())
    missing = [n for n in names if not (_resolves(n) if "." in n else _exists_anywhere(n))]
    assert not missing, f"docs/{document} names code that does not exist: {missing}"


def test_the_example_planner_runs_and_passes_the_contract() -> None:
    """docs/architecture.md's planner, registered in a fresh process, passes every check of
    the public contract suite."""
    text = (ROOT / "docs" / "architecture.md").read_text()
    example = re.search(r"## Adding a planner.*?```python\n(.*?)```", text, flags=re.S)
    assert example is not None
    program = example.group(1) + textwrap.dedent("""
        from uavplan.planners import planner_class
        from uavplan.planners.checks import check_planner
        check_planner(planner_class("straight"))
        print("contract ok")
        """)
    done = subprocess.run([sys.executable, "-c", program], capture_output=True, text=True,
                          cwd=ROOT / "tests", timeout=300)
    assert done.returncode == 0 and "contract ok" in done.stdout, done.stderr


#: Where the generated tables live: the benchmarks' results and the commands' output folders.
GENERATED_TABLES = ("benchmarks/results/*.md", "docs/*/**/*.md")


def markdown_tables(text: str) -> list[tuple[list[str], list[list[str]]]]:
    """(header cells, row cells) of each pipe table of ``text``, its rule line left out."""
    tables: list[tuple[list[str], list[list[str]]]] = []
    in_table = False
    for line in text.splitlines():
        if not line.startswith("|"):
            in_table = False
            continue
        cells = [cell.strip() for cell in line.strip().strip("|").split("|")]
        if not in_table:
            tables.append((cells, []))
            in_table = True
        elif not set("".join(cells)) <= set("-: "):
            tables[-1][1].append(cells)
    return tables


def _projected(header: list[str], source: tuple[list[str], list[list[str]]]
               ) -> list[list[str]]:
    """The rows of ``source`` cut down to the columns named in ``header``, in its order."""
    columns = [source[0].index(name) for name in header]
    return [[row[c] if c < len(row) else "" for c in columns] for row in source[1]]


def test_every_copied_table_equals_its_generated_source() -> None:
    """A table of docs/results.md whose columns are all columns of a generated table is a
    copy of one: each of its rows is that table's row, the same in every copied cell."""
    sources = [table for pattern in GENERATED_TABLES for path in sorted(ROOT.glob(pattern))
               for table in markdown_tables(path.read_text())]
    copies = 0
    for header, rows in markdown_tables((ROOT / "docs" / "results.md").read_text()):
        candidates = [_projected(header, s) for s in sources
                      if len(header) >= 3 and set(header) <= set(s[0])]
        if not candidates:
            continue
        copies += 1
        stale = min(([row for row in rows if row not in projected] for projected in candidates),
                    key=len)
        assert not stale, f"docs/results.md table {header[:3]} differs from its source: {stale}"
    assert copies >= 15
