"""Reading input and writing output files: every operating-system error becomes one line
naming the path, a ScenarioError when reading and an OutputError when writing.

Folders are created as needed; ``-`` as a file name means standard output where the output is
text.
"""

from __future__ import annotations

import sys
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import TextIO

from uavplan.errors import OutputError, ScenarioError

__all__ = ["MAX_TEXT_BYTES", "STDOUT", "make_folder", "read_text", "refuse_input",
           "standard_output", "write_text", "writing"]

#: Largest text file of any other kind (path, map, rows) read.
MAX_TEXT_BYTES = 256 * 2**20
#: The file name that means standard output.
STDOUT = "-"


def standard_output() -> TextIO:
    """Standard output, refused in one line when it is closed (``>&-``; Python then holds
    None): what a command prints is its output, and it must not be lost with exit code 0."""
    if sys.stdout is None:
        raise OutputError("standard output", "", "is closed: nothing can be written to it")
    return sys.stdout


@contextmanager
def writing(path: Path | str, what: str = "output") -> Iterator[None]:
    """Turn an OSError raised inside the block into ``PATH: cannot write OUTPUT: REASON``."""
    try:
        yield
    except OSError as exc:
        reason = exc.strerror or str(exc) or type(exc).__name__
        raise OutputError(str(path), "", f"cannot write {what}: {reason}") from None


def refuse_input(output: Path, inputs: Sequence[Path]) -> None:
    """Refuse to write ``output`` when it is one of ``inputs`` (the same file, by any name):
    a command never overwrites what it reads."""
    target = output.resolve()
    for file in inputs:
        if file.resolve() == target or (output.exists() and file.exists()
                                        and output.samefile(file)):
            raise OutputError(str(output), "", f"is an input of this command ({file}): "
                              "choose another output file")


def make_folder(folder: Path) -> Path:
    """Create ``folder`` and its parents (nothing when it exists); return it."""
    with writing(folder, "folder"):
        folder.mkdir(parents=True, exist_ok=True)
    return folder


def write_text(path: Path, text: str, what: str = "output") -> None:
    """Write ``text`` to ``path`` (its folder created), or to standard output for ``-``."""
    if str(path) == STDOUT:
        stream = standard_output()
        stream.write(text)
        stream.flush()
        return
    if path.is_dir():
        raise OutputError(str(path), "", f"is a folder: give a file name for the {what}")
    make_folder(path.parent)
    with writing(path, what), path.open("w") as handle:
        handle.write(text)


def read_text(path: Path, what: str = "file", max_bytes: int = MAX_TEXT_BYTES) -> str:
    """Read a UTF-8 text file of at most ``max_bytes``, turning every OS and decoding error
    into a ScenarioError (a larger file is refused without reading it all)."""
    source = str(path)
    try:
        with path.open("rb") as handle:
            raw = handle.read(max_bytes + 1)
    except FileNotFoundError:
        raise ScenarioError(source, "", f"{what} not found") from None
    except IsADirectoryError:
        raise ScenarioError(source, "", f"{what} is a directory") from None
    except OSError as exc:
        raise ScenarioError(source, "", f"cannot read {what}: {exc.strerror or exc}") from None
    if len(raw) > max_bytes:
        raise ScenarioError(source, "", f"{what} is over the limit of {max_bytes // 2**20} MiB")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ScenarioError(source, "", f"not UTF-8 text (byte {exc.start})") from None
    if not text.strip():
        raise ScenarioError(source, "", f"{what} is empty")
    return text
