"""How the hot compiled functions are compiled and cached.

Every module of the package compiles with this module's :func:`njit` (or
:func:`step_kernel`), so that importing it first registers :class:`SourceTreeLocator`: numba's
on-disk cache (``cache=True``) invalidates a function only when the file that defines it
changes, not when a function it inlines from another module does, and after an update that
touched only the callee's file it would run the old code. The package's functions are cached
instead in one folder per state of the whole source tree (:func:`numba_cache_dir`).

numba's runtime counts references to every array a compiled function is handed, with atomic
increments and decrements on each call; for a function called once per ant-step with a
walk's worth of arrays (a lattice, a threat table, a threat index) that bookkeeping costs
more than the step itself (about 150 ns per call on the colony's walk). A function that
allocates nothing, and only reads and writes arrays its caller owns, needs none of it:
:func:`step_kernel` compiles it without the runtime.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from numba import njit
from numba.core import caching

__all__ = ["SourceTreeLocator", "cache_root", "njit", "numba_cache_dir", "remove_stale_caches",
           "step_kernel"]

#: The package's folder: the functions defined under it are cached by the tree's state.
PACKAGE = Path(__file__).resolve().parent


def cache_root(package: Path) -> Path:
    """Where the cache folders of ``package``'s states go: its ``__pycache__``, or the folder
    ``package``'s name in the one the user chose (``NUMBA_CACHE_DIR``)."""
    chosen = os.environ.get("NUMBA_CACHE_DIR")
    return Path(chosen) / package.name if chosen else package / "__pycache__"


def numba_cache_dir(package: Path) -> Path:
    """The folder the compiled functions of ``package``'s modules are cached in: one per
    state of its modules (their names, sizes and modification times; dot files and files that
    vanish while they are read are skipped), under :func:`cache_root`."""
    stamp = hashlib.blake2b(digest_size=8)
    for file in sorted(package.rglob("*.py")):
        if any(part.startswith(".") for part in file.relative_to(package).parts):
            continue
        try:
            info = file.lstat()
        except OSError:
            continue
        stamp.update(f"{file.relative_to(package)}:{info.st_size}:{info.st_mtime_ns};".encode())
    return cache_root(package) / f"numba-{stamp.hexdigest()}"


#: A cache folder of another state of the tree unchanged this long (s) is stale.
STALE_AFTER_S = 86_400.0


def remove_stale_caches(package: Path, keep: Path, now: float | None = None) -> list[Path]:
    """Remove the cache folders of ``package``'s earlier states of the tree (every
    ``numba-*`` folder beside ``keep`` in which nothing changed for :data:`STALE_AFTER_S`,
    so that a process still compiling into an older state's keeps it), and return them.
    Each edit of the sources starts a new folder; without this they would pile up."""
    now = time.time() if now is None else now
    removed = []
    for folder in sorted(cache_root(package).glob("numba-*")):
        try:
            stale = folder != keep and folder.is_dir() and now - _newest_change(folder) > (
                STALE_AFTER_S)
        except OSError:
            continue
        if stale:
            shutil.rmtree(folder, ignore_errors=True)
            removed.append(folder)
    return removed


def _newest_change(folder: Path) -> float:
    """The latest modification time of ``folder`` and everything in it."""
    return max([folder.stat().st_mtime,
                *(item.stat().st_mtime for item in folder.rglob("*"))])


class SourceTreeLocator(caching.UserProvidedCacheLocator):
    """numba's cache locator for the package's own functions (and only those): the cache of
    :func:`numba_cache_dir`, inside the folder the user chose (``NUMBA_CACHE_DIR``) if any,
    unless it cannot be written (then numba's next locators decide, as for any module). In
    the user's folder numba's own locator would again run a function against the stale copy
    of one it inlines from another file."""

    _tree = numba_cache_dir(PACKAGE)

    def __init__(self, py_func: Callable[..., Any], py_file: str) -> None:
        self._py_file = py_file
        self._lineno = py_func.__code__.co_firstlineno
        self._cache_path = str(self._tree / self.get_suitable_cache_subpath(py_file))

    @classmethod
    def from_function(cls, py_func: Callable[..., Any], py_file: str) -> Any:
        """This locator for a function defined under the package, else None."""
        if not Path(py_file).resolve().is_relative_to(PACKAGE):
            return None
        return caching._SourceFileBackedLocatorMixin.from_function.__func__(cls, py_func,
                                                                             py_file)


if SourceTreeLocator not in caching.CacheImpl._locator_classes:
    caching.CacheImpl._locator_classes.insert(0, SourceTreeLocator)


def step_kernel(function: Callable[..., Any] | None = None, *, inline: str = "never"
                ) -> Any:
    """``@njit`` (cached, GIL released) without numba's reference counting, for functions
    that allocate no array; ``inline="always"`` inlines it into its callers' IR."""
    decorate = njit(cache=True, nogil=True, inline=inline, _nrt=False)
    return decorate if function is None else decorate(function)
