"""Bad input reported as one line, and the bounded preview of the offending value it prints.

Three kinds, one format (``source: field: problem (got value)``) and one base,
:class:`UavplanError`, that the command line turns into one line on stderr and exit code 2:

- :class:`ScenarioError`: a scenario or other input file, one of its fields or values;
- :class:`ParameterError`: a planner parameter, a run argument (seed, time limit) or a
  command-line setting such as ``--set``;
- :class:`OutputError`: an output that cannot be made or written (an export the scenario or
  path does not allow, a mission option, a file or folder that cannot be written);

and :class:`MissingExtraError`, a feature used whose optional extra (``uavplan[viz]``,
``[bench]``, ``[population]``) is not installed, naming the ``pip install`` that adds it.

``ParameterError`` and ``OutputError`` subclass ``ScenarioError``, which every such error
was before they existed: code that catches ``ScenarioError`` still catches all three.
"""

from __future__ import annotations

import importlib
import itertools
import sys
from types import ModuleType
from typing import Any

__all__ = ["MissingExtraError", "OutputError", "ParameterError", "ScenarioError", "UavplanError",
           "count_text", "glimpse", "import_extra", "printable", "short_repr"]

#: Characters of a file's own text an error may quote: enough to recognise what was read,
#: too few to leak a line of a file that is not the expected kind (a password file).
GLIMPSE_CHARS = 12


class UavplanError(ValueError):
    """Bad input of any kind: where, what is wrong and a preview of the value, on one line."""

    def __init__(self, source: str, field: str, problem: str, value: Any = None) -> None:
        self.source = source
        self.field = field
        self.problem = problem
        self.value = value
        got = "" if value is None else f" (got {short_repr(value)})"
        where = f"{printable(field)}: " if field else ""
        super().__init__(f"{printable(source)}: {where}{printable(problem)}{got}")

    def with_source(self, source: str) -> UavplanError:
        """The same error reported from ``source`` (a scenario's file for its name)."""
        return type(self)(source, self.field, self.problem, self.value)


class ScenarioError(UavplanError):
    """A bad scenario or other input file (path, result, mission, config), field or value."""


class ParameterError(ScenarioError):
    """A bad planner parameter, run argument or command-line setting."""


class OutputError(ScenarioError):
    """An output that cannot be made from this input, or a file that cannot be written."""


class MissingExtraError(UavplanError):
    """A feature whose optional dependencies, an extra of the package, are not installed."""


def import_extra(module: str, extra: str, feature: str, package: str | None = None
                 ) -> ModuleType:
    """``module`` imported, or a :class:`MissingExtraError` saying that ``feature`` needs
    ``package`` (default: the module's top-level package) and which extra installs it:
    ``feature: needs pymoo, which is not installed: pip install 'uavplan[population]'``, or,
    for a package that is there but does not import (a release too old for the extra, a broken
    install), ``needs pymoo, whose import failed (No module named 'pymoo.core'): ...`` — the
    same pip command then upgrades it to the extra's pinned release."""
    top = module.split(".")[0]
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        absent = isinstance(exc, ModuleNotFoundError) and exc.name == top
        state = ("which is not installed" if absent
                 else f"whose import failed ({' '.join(str(exc).split())})")
        raise MissingExtraError(feature, "", f"needs {package or top}, {state}: pip install "
                                f"'uavplan[{extra}]'") from None


def short_repr(value: Any, limit: int = 60) -> str:
    """A one-line preview of ``value`` of at most ``limit`` characters, built from its first
    items only: its cost does not grow with the size of the value."""
    text = " ".join(_preview(value, limit + 1).split())
    return text if len(text) <= limit else text[: limit - 3] + "..."


def glimpse(text: Any, limit: int = GLIMPSE_CHARS) -> str:
    """The start of ``text`` read from a file (``...`` marks a cut), for quoting in an error;
    lists (a CSV header) are joined with commas first."""
    if isinstance(text, list | tuple):
        text = ",".join(str(part) for part in text[:limit])
    text = str(text)
    return text if len(text) <= limit else text[:limit] + "..."


def _preview(value: Any, budget: int) -> str:
    """Roughly the start of ``repr(value)``, stopping once ``budget`` characters are written."""
    if isinstance(value, str | bytes):
        return repr(value[:budget])
    numpy = sys.modules.get("numpy")  # not imported: the value cannot be an array
    if numpy is not None and isinstance(value, numpy.ndarray):
        return f"array of shape {list(value.shape)}"
    if isinstance(value, list | tuple | dict):
        items = value.items() if isinstance(value, dict) else value
        open_, close = ("{", "}") if isinstance(value, dict) else (
            ("[", "]") if isinstance(value, list) else ("(", ")"))
        parts: list[str] = []
        used = 1
        for item in itertools.islice(items, budget):
            if used >= budget:
                break
            part = (f"{_preview(item[0], budget - used)}: {_preview(item[1], budget - used)}"
                    if isinstance(value, dict) else _preview(item, budget - used))
            parts.append(part)
            used += len(part) + 2
        more = ", ..." if len(parts) < len(value) else ""
        single = "," if isinstance(value, tuple) and len(value) == 1 else ""
        return open_ + ", ".join(parts) + more + single + close
    if isinstance(value, bool | int | float | None):
        return repr(value)[:budget]
    return f"<{type(value).__name__}>"


def printable(text: str, keep: str = "") -> str:
    """``text`` with every control character but those in ``keep`` written as its escape
    (``\\x1b``, ``\\x00``): names from input files reach a terminal (ANSI and OSC sequences
    need ESC or C1 controls) or an XML file (XML 1.0 forbids most C0 controls) only as
    visible text, and so do format characters (a right-to-left override) and any other
    character that is not printable. Every printer of text that holds input goes through
    this one function."""
    if text.isprintable():
        return text
    return "".join(c if c in keep or c.isprintable() else repr(c)[1:-1] for c in text)


def count_text(n: int, noun: str) -> str:
    """``1 replan``, ``2 replans``: a count with its noun in the right number."""
    return f"{n} {noun}" + ("" if n == 1 else "s")
