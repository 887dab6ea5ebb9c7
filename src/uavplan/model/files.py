"""Reading input and writing output files: every operating-system error becomes one line
naming the path, a ScenarioError when reading and an OutputError when writing.

Folders are created as needed; ``-`` as a file name means standard output where the output is
text.
"""

from __future__ import annotations

import csv
import io
import json
import os
import re
import stat
import sys
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any, TextIO

from uavplan.errors import OutputError, ScenarioError, short_repr

__all__ = ["CONFINE_ENV", "LARGEST_NUMBER", "MAX_TEXT_BYTES", "STDOUT", "NumberTooLargeError",
           "confined_by_default", "csv_number", "csv_rows", "float_sized_int", "make_folder",
           "npy_problem", "parse_json", "read_bytes", "read_text", "refuse_input", "regular_file",
           "resolve_reference", "standard_output", "write_text", "writing"]

#: Largest text file of any other kind (path, map, rows) read.
MAX_TEXT_BYTES = 256 * 2**20
#: The file name that means standard output.
STDOUT = "-"
#: The environment variable that, set to anything but ``0``, confines the files every scenario
#: names to its own folder (the command line's ``--confine-paths`` sets it, so that worker
#: processes inherit it).
CONFINE_ENV = "UAVPLAN_CONFINE_PATHS"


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
    blocking = next((p for p in (folder, *folder.parents) if p.exists() and not p.is_dir()),
                    None)
    if blocking is not None:
        raise OutputError(str(folder), "", f"cannot write folder: {blocking} is a file, not a "
                          "folder")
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


def regular_file(path: Path | str, what: str = "file", source: str = "", field: str = ""
                 ) -> Path:
    """``path`` when it names a regular file (or a link to one), else one ScenarioError.

    A FIFO, device or socket would block a reader forever or never end, so every input file
    is checked here before a reader opens it. ``source`` and ``field`` name where the path was
    given (a scenario and its field); without them the error names the path itself.
    """
    path = Path(path)
    where, quoted = (source, str(path)) if source else (str(path), None)
    try:
        info = path.stat()
    except FileNotFoundError:
        raise ScenarioError(where, field, f"{what} not found", quoted) from None
    except OSError as exc:
        raise ScenarioError(where, field, f"cannot read {what}: {exc.strerror or exc}",
                            quoted) from None
    if stat.S_ISDIR(info.st_mode):
        raise ScenarioError(where, field, f"{what} is a directory", quoted)
    if not stat.S_ISREG(info.st_mode):
        raise ScenarioError(where, field, f"{what} is not a regular file (a FIFO, device or "
                            "socket is refused)", quoted)
    return path


def confined_by_default() -> bool:
    """True when :data:`CONFINE_ENV` asks every scenario load to confine its files."""
    return os.environ.get(CONFINE_ENV, "") not in ("", "0")


def resolve_reference(file: Any, base_dir: Path | None, source: str, field: str,
                      confine: bool = False) -> Path:
    """The path a scenario's ``field`` names: relative to ``base_dir`` (the scenario's folder)
    unless absolute. With ``confine``, one that leads outside ``base_dir`` (an absolute path,
    ``..``, a symbolic link out) is refused: for services that load scenarios from others."""
    if not isinstance(file, str) or not file or "\0" in file:
        raise ScenarioError(source, field, "must be a file name", file)
    path = Path(file)
    if not path.is_absolute() and base_dir is not None:
        path = base_dir / path
    if confine:
        root = (base_dir if base_dir is not None else Path.cwd()).resolve()
        if not path.resolve().is_relative_to(root):
            raise ScenarioError(source, field, "names a file outside the scenario's folder, "
                                "and paths are confined to it", file)
    return path


def read_bytes(path: Path, what: str = "file", max_bytes: int = MAX_TEXT_BYTES) -> bytes:
    """The bytes of a regular file of at most ``max_bytes``, turning every OS error into a
    ScenarioError (a larger file, and anything but a regular file, is refused without reading
    it)."""
    source = str(path)
    regular_file(path, what)
    try:
        # O_NONBLOCK: should a FIFO replace the file after the check, opening it cannot hang
        descriptor = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
        with os.fdopen(descriptor, "rb") as handle:
            if not stat.S_ISREG(os.fstat(handle.fileno()).st_mode):
                raise ScenarioError(source, "", f"{what} is not a regular file")
            raw = handle.read(max_bytes + 1)
    except OSError as exc:
        raise ScenarioError(source, "", f"cannot read {what}: {exc.strerror or exc}") from None
    if len(raw) > max_bytes:
        raise ScenarioError(source, "", f"{what} is over the limit of {max_bytes // 2**20} MiB")
    return raw


def npy_problem(exc: OSError | ValueError | EOFError) -> str:
    """Why numpy could not read a ``.npy`` file, for an error line: a file numpy did not
    write as an array (another format, bytes numpy takes for pickled objects) is said to be
    no array, without numpy's advice to load it unsafely; an empty file is said to be empty."""
    if isinstance(exc, EOFError):
        return "cannot read .npy: the file is empty"
    if "pickle" in str(exc):
        return "not a .npy array (numpy.save of an array of numbers); pickled data is never loaded"
    return f"cannot read .npy: {exc}"


def read_text(path: Path, what: str = "file", max_bytes: int = MAX_TEXT_BYTES) -> str:
    """Read a UTF-8 text file with :func:`read_bytes`, refusing text that is not UTF-8 or is
    empty, in one ScenarioError."""
    raw = read_bytes(path, what, max_bytes)
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ScenarioError(str(path), "", f"not UTF-8 text (byte {exc.start})") from None
    if not text.strip():
        raise ScenarioError(str(path), "", f"{what} is empty")
    return text


#: The largest integer a document's number may be: beyond it no float holds the value.
LARGEST_NUMBER = int(sys.float_info.max)


class NumberTooLargeError(ValueError):
    """An integer in a document that no float can hold (``literal``: as written)."""

    def __init__(self, literal: str) -> None:
        super().__init__(f"an integer of {len(literal.strip().lstrip('+-'))} digits is larger "
                         "than any number (about 1.8e308)")
        self.literal = literal


class _ConstantError(ValueError):
    """NaN or ±Infinity in a JSON document that refuses them (``literal``: as written)."""

    def __init__(self, literal: str) -> None:
        super().__init__(f"{literal} is not a number")
        self.literal = literal


def _json_position(text: str, literal: str) -> str:
    """``:line:column`` of the first token ``literal`` outside the strings of JSON ``text``
    (json reports no position for a value its hooks refuse), or '' if none is found."""
    token = re.compile(r'"(?:[^"\\]|\\.)*"|(?<![\w.+-])' + re.escape(literal) + r"(?![\w.])")
    for match in token.finditer(text):
        if not match.group().startswith('"'):
            line = text.count("\n", 0, match.start()) + 1
            return f":{line}:{match.start() - text.rfind(chr(10), 0, match.start())}"
    return ""


def float_sized_int(text: str) -> int:
    """A JSON or YAML integer, refused (:class:`NumberTooLargeError`) beyond
    :data:`LARGEST_NUMBER`: every number field is a float, and 10**400 would pass the parser
    only to fail its conversion later."""
    value = int(text)
    if abs(value) > LARGEST_NUMBER:
        raise NumberTooLargeError(text)
    return value


def _refuse_constant(name: str) -> float:
    raise _ConstantError(name)


def _refuse_duplicate_keys(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    mapping: dict[str, Any] = {}
    for key, value in pairs:
        if key in mapping:
            raise ValueError(f"duplicate key {key!r}")
        mapping[key] = value
    return mapping


def parse_json(text: str, source: str, allow_nan: bool = False, unique_keys: bool = False,
               too_deep: str = "JSON nested too deep", any_integer: bool = False) -> Any:
    """Parse JSON text read from ``source`` into one ScenarioError on any problem: syntax
    (with line:column), nesting too deep for the parser (``too_deep`` says so), a bad value.
    NaN and Infinity are refused unless ``allow_nan`` (for a reader that names the field that
    holds one), an integer beyond any float (:func:`float_sized_int`) unless ``any_integer``
    (for a reader that bounds every number itself and names its field: a path file), and a
    key repeated in one object with ``unique_keys`` (a scenario document)."""
    try:
        return json.loads(text, parse_constant=None if allow_nan else _refuse_constant,
                          parse_int=int if any_integer else float_sized_int,
                          object_pairs_hook=_refuse_duplicate_keys if unique_keys else None)
    except json.JSONDecodeError as exc:
        raise ScenarioError(f"{source}:{exc.lineno}:{exc.colno}", "", f"JSON syntax: {exc.msg}"
                            ) from None
    except RecursionError:
        raise ScenarioError(source, "", too_deep) from None
    except (NumberTooLargeError, _ConstantError) as exc:
        where = _json_position(text, exc.literal)
        raise ScenarioError(f"{source}{where}", "", f"JSON: {exc}") from None
    except ValueError as exc:  # CPython's limit on an integer's digits
        problem = ("a number has more digits than the 4,300 an integer may have"
                   if "digits" in str(exc) else short_repr(str(exc), 80))
        raise ScenarioError(source, "", f"JSON: {problem}") from None


#: A number as CSV writes one: ASCII decimal digits with an optional sign, point and exponent,
#: or nan / inf (refused later as not finite, naming the field), spaces around it allowed.
_CSV_NUMBER = re.compile(r"\s*[+-]?(([0-9]+\.?[0-9]*|\.[0-9]+)([eE][+-]?[0-9]+)?|nan|inf"
                         r"|infinity)\s*", re.IGNORECASE)


def csv_number(cell: str) -> float:
    """The number in a CSV cell; ValueError for any other text, including what ``float`` alone
    would read as a number: digit separators (``1_000``) and digits of other scripts."""
    if not _CSV_NUMBER.fullmatch(cell):
        raise ValueError(f"not a number: {cell!r}")
    return float(cell)


def csv_rows(text: str, source: str) -> list[list[str]]:
    """The rows of CSV text read from ``source``; a UTF-8 byte-order mark (spreadsheets write
    one) is dropped, and a field past the csv module's limit or a quote left open or followed
    by more than a delimiter (the reader would take the rest of the file, or glue the text
    after it on) is one ScenarioError."""
    try:
        return list(csv.reader(io.StringIO(text.removeprefix("\ufeff")), strict=True))
    except csv.Error as exc:
        raise ScenarioError(source, "", f"not CSV: {' '.join(str(exc).split())[:80]}") from None
