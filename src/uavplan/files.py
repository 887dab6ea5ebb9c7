"""Writing output files: every operating-system error becomes one ScenarioError naming the path.

Folders are created as needed; ``-`` as a file name means standard output where the output is
text.
"""

from __future__ import annotations

import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from uavplan.scenario import ScenarioError

__all__ = ["STDOUT", "make_folder", "write_text", "writing"]

#: The file name that means standard output.
STDOUT = "-"


@contextmanager
def writing(path: Path | str, what: str = "output") -> Iterator[None]:
    """Turn an OSError raised inside the block into ``PATH: cannot write OUTPUT: REASON``."""
    try:
        yield
    except OSError as exc:
        reason = exc.strerror or str(exc) or type(exc).__name__
        raise ScenarioError(str(path), "", f"cannot write {what}: {reason}") from None


def make_folder(folder: Path) -> Path:
    """Create ``folder`` and its parents (nothing when it exists); return it."""
    with writing(folder, "folder"):
        folder.mkdir(parents=True, exist_ok=True)
    return folder


def write_text(path: Path, text: str, what: str = "output") -> None:
    """Write ``text`` to ``path`` (its folder created), or to standard output for ``-``."""
    if str(path) == STDOUT:
        sys.stdout.write(text)
        sys.stdout.flush()
        return
    if path.is_dir():
        raise ScenarioError(str(path), "", f"is a folder: give a file name for the {what}")
    make_folder(path.parent)
    with writing(path, what), path.open("w") as handle:
        handle.write(text)
