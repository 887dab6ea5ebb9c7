"""The package's import graph: no cycles, counting the imports inside functions too (a cycle
through a deferred import is still a cycle), and every module importable on its own."""

from __future__ import annotations

import ast
import pkgutil
import re
import subprocess
import sys
from pathlib import Path

import uavplan

PACKAGE = Path(uavplan.__file__).parent


def _modules() -> dict[str, Path]:
    found = {"uavplan": PACKAGE / "__init__.py"}
    for info in pkgutil.walk_packages(uavplan.__path__, "uavplan."):
        relative = info.name.split(".")[1:]
        path = PACKAGE.joinpath(*relative)
        found[info.name] = path / "__init__.py" if info.ispkg else path.with_suffix(".py")
    return found


def _imports(path: Path, modules: dict[str, Path]) -> set[str]:
    """The package modules that ``path`` imports anywhere in its body."""
    names: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
            names.update(f"{node.module}.{alias.name}" for alias in node.names)
    return {name for name in names if name in modules}


def _cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One cycle of ``graph`` (as a list of modules), or None."""
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        stack.append(node)
        for nxt in sorted(graph[node]):
            if state.get(nxt) == 1:
                return [*stack[stack.index(nxt):], nxt]
            if nxt not in state and (found := visit(nxt)):
                return found
        stack.pop()
        state[node] = 2
        return None

    for start in sorted(graph):
        if start not in state and (found := visit(start)):
            return found
    return None


def test_the_cycle_finder_finds_a_cycle() -> None:
    assert _cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert _cycle({"a": {"b"}, "b": set()}) is None


def test_the_package_has_no_import_cycle() -> None:
    modules = _modules()
    graph = {name: _imports(path, modules) - {name} for name, path in modules.items()}
    # a package's __init__ is what importing any module of it runs first, so it is not an edge
    # back into the package
    for name in graph:
        graph[name].discard("uavplan")
    assert len(graph) > 25 and _cycle(graph) is None, _cycle(graph)


def test_each_module_imports_alone() -> None:
    names = sorted(_modules())
    script = ("import importlib, sys\n"
              "for name in sys.argv[1:]:\n"
              "    for m in [m for m in sys.modules if m.split('.')[0] == 'uavplan']:\n"
              "        del sys.modules[m]\n"
              "    importlib.import_module(name)\n")
    subprocess.run([sys.executable, "-c", script, *names], check=True, timeout=300)


#: Code that hard-wires the 2-D lattice's 8 moves instead of reading the move table
#: (``grid.OFFSETS``, ``grid.OPPOSITE``, a lattice's ``neighbors.shape[1]`` or
#: ``move_table``), and uses of the 2-D table outside the lattices that define their moves.
_MOVE_LITERALS = re.compile(r"range\(8\)|\(\w+, 8\)|np\.full\(8\b|\bd \+ 4\b|\bd & 1\b|\+ 8 >")
_TWO_D_TABLE = re.compile(r"\b(OFFSETS|OPPOSITE)\b")
_MOVE_TABLES = ("grid.py", "lattice3d.py")


def test_no_literal_move_count_outside_the_move_tables() -> None:
    offenders = [f"{path.relative_to(PACKAGE)}:{number}: {line.strip()}"
                 for path in PACKAGE.rglob("*.py")
                 for number, line in enumerate(path.read_text().splitlines(), 1)
                 if _MOVE_LITERALS.search(line)
                 or (path.name not in _MOVE_TABLES and _TWO_D_TABLE.search(line))]
    assert not offenders


def test_the_package_has_at_most_twelve_parts() -> None:
    """One folder a part (docs/architecture.md): at most twelve top-level modules and
    packages, the package data aside."""
    parts = [p.name for p in PACKAGE.iterdir()
             if (p.suffix == ".py" and p.name != "__init__.py")
             or (p.is_dir() and (p / "__init__.py").exists())]
    assert len(parts) <= 12, sorted(parts)


#: A fresh process where looking up the exact planners' package is slow (a cold disk): one
#: thread asks for ``sipp`` and, while that package loads, another for ``optimal``.
SLOW_PACKAGE_PROGRAM = """
import importlib.abc, sys, threading, time
class SlowLookup(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path, target=None):
        if name == "uavplan.planners.exact":
            time.sleep(0.3)
        return None
sys.meta_path.insert(0, SlowLookup())
import pydantic
from uavplan.planners import get_planner
errors = []
def ask(name):
    try:
        get_planner(name)
    except BaseException as error:
        errors.append(repr(error))
first = threading.Thread(target=ask, args=("sipp",))
second = threading.Thread(target=ask, args=("optimal",))
first.start(); time.sleep(0.1); second.start(); first.join(); second.join()
print(errors)
"""


def test_two_threads_asking_for_planners_of_one_package_both_get_them() -> None:
    """Without one import at a time each thread could hold the module lock the other waits
    for, and Python's import raises a deadlock error in one of them."""
    done = subprocess.run([sys.executable, "-c", SLOW_PACKAGE_PROGRAM], capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 0 and done.stdout.strip() == "[]", done.stdout + done.stderr
