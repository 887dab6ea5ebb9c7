"""The package's compiled functions are cached in one folder per state of its source tree
(``uavplan.jit``): numba itself invalidates a cached function only when its own file changes,
so a function that inlines one from a file updated since would run stale code."""

from __future__ import annotations

import importlib
import os
import pkgutil
import subprocess
import sys
from pathlib import Path

import pytest
from numba.core.registry import CPUDispatcher

import uavplan
from uavplan.jit import (
    PACKAGE,
    STALE_AFTER_S,
    SourceTreeLocator,
    numba_cache_dir,
    remove_stale_caches,
)


@pytest.fixture(autouse=True)
def _no_chosen_cache_folder(monkeypatch: pytest.MonkeyPatch) -> None:
    """The trees these tests build keep their caches in their own ``__pycache__``."""
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)


def _tree(root: Path) -> Path:
    package = root / "pkg"
    (package / "sub").mkdir(parents=True)
    (package / "a.py").write_text("A = 1\n")
    (package / "sub" / "b.py").write_text("B = 2\n")
    return package


def test_a_change_to_any_module_moves_the_cache(tmp_path: Path) -> None:
    package = _tree(tmp_path)
    first = numba_cache_dir(package)
    assert first == numba_cache_dir(package)  # the same tree, the same folder
    assert first.parent == package / "__pycache__" and first.name.startswith("numba-")
    stat = (package / "sub" / "b.py").stat()
    os.utime(package / "sub" / "b.py", ns=(stat.st_atime_ns, stat.st_mtime_ns + 1))
    touched = numba_cache_dir(package)
    (package / "a.py").write_text("A = 10\n")
    assert len({first, touched, numba_cache_dir(package)}) == 3


def test_editor_files_and_dangling_links_change_nothing(tmp_path: Path) -> None:
    package = _tree(tmp_path)
    before = numba_cache_dir(package)
    (package / ".#a.py").symlink_to(tmp_path / "gone")  # an editor's lock file
    (package / ".hidden").mkdir()
    (package / ".hidden" / "c.py").write_text("C = 3\n")
    assert numba_cache_dir(package) == before


def test_caches_of_earlier_trees_are_removed_once_a_day_old(tmp_path: Path) -> None:
    """Only folders of other states of the tree, unchanged for a day, go: the current one
    stays, and so does a recent one (a process may still run that state)."""
    package = _tree(tmp_path)
    current = numba_cache_dir(package)
    old, recent = (package / "__pycache__" / name for name in ("numba-0ld", "numba-recent"))
    for folder in (current, old, recent):
        (folder / "sub").mkdir(parents=True)
        (folder / "sub" / "index.nbi").write_text("x")
    (package / "__pycache__" / "a.cpython-311.pyc").write_text("not a cache folder")
    now = current.stat().st_mtime + 10.0
    for item in (old, old / "sub", old / "sub" / "index.nbi"):
        os.utime(item, (now - STALE_AFTER_S - 1, now - STALE_AFTER_S - 1))
    stale_but_touched = package / "__pycache__" / "numba-touched"
    (stale_but_touched / "sub").mkdir(parents=True)
    (stale_but_touched / "sub" / "index.nbi").write_text("x")
    os.utime(stale_but_touched, (now - STALE_AFTER_S - 1, now - STALE_AFTER_S - 1))
    assert remove_stale_caches(package, current, now=now) == [old]
    assert current.exists() and recent.exists() and not old.exists()
    assert stale_but_touched.exists()  # a file inside it changed within the day
    assert (package / "__pycache__" / "a.cpython-311.pyc").exists()


def _cached_dispatchers() -> list[CPUDispatcher]:
    found = []
    for info in pkgutil.walk_packages(uavplan.__path__, "uavplan."):
        module = importlib.import_module(info.name)
        found += [value for value in vars(module).values()
                  if isinstance(value, CPUDispatcher) and value._cache is not None
                  and getattr(value._cache, "_impl", None) is not None
                  and value.__module__ == module.__name__]
    return found


def test_every_cached_function_of_the_package_uses_the_tree_cache() -> None:
    dispatchers = _cached_dispatchers()
    assert len(dispatchers) > 30
    for dispatcher in dispatchers:
        locator = dispatcher._cache._impl._locator
        assert isinstance(locator, SourceTreeLocator), dispatcher
        assert Path(locator.get_cache_path()).is_relative_to(numba_cache_dir(PACKAGE))


def test_a_cache_folder_the_user_chose_holds_the_tree_cache(tmp_path: Path) -> None:
    """``NUMBA_CACHE_DIR`` moves the folders of the tree's states there; it does not hand the
    package back to numba's own locator, whose per-file check would run stale code."""
    program = ("import uavplan.world.threats as t; "
               "locator = t.first_core_entered._cache._impl._locator; "
               "print(type(locator).__name__); print(locator.get_cache_path())")
    chosen = subprocess.run([sys.executable, "-c", program], capture_output=True, text=True,
                            check=True, env=os.environ | {"NUMBA_CACHE_DIR": str(tmp_path)})
    name, path = chosen.stdout.split()
    assert name == "SourceTreeLocator"
    assert Path(path).relative_to(tmp_path).parts[:2] == (
        "uavplan", numba_cache_dir(PACKAGE).name)


def test_no_compiled_function_calls_a_parallel_one() -> None:
    """numba's cache reloads a compiled function that calls a cached ``parallel=True`` one as a
    crash (numba issue 8578: the first process that compiles the caller against the callee
    loaded from the cache writes an entry that segfaults every later process). So a parallel
    function is one Python calls, never one compiled code calls."""
    dispatchers = _cached_dispatchers()
    parallel = {d.py_func.__name__ for d in dispatchers if d.targetoptions.get("parallel")}
    assert "run_iterations" in parallel  # the colony's loop
    for dispatcher in dispatchers:
        called = parallel & set(dispatcher.py_func.__code__.co_names)
        assert not called, f"{dispatcher.py_func.__qualname__} calls {sorted(called)}"
