"""A heightmap file's rules, and a ``.npy`` heightmap checked with the standard library alone.

``uavplan validate`` must answer in a fraction of a second, and importing numpy costs about a
third of that budget. So a scenario's ``.npy`` heightmap is validated here by reading the file's
header (numpy's format, NEP 1, versions 1 to 3) and scanning its values: float32 ones by their
top bytes, others with ``math.fsum``, ``min`` and ``max`` over a ``memoryview``;
:mod:`uavplan.model.terrain` reads the same file with numpy when a world is built and applies
the same rules (:func:`check_heightmap_shape`, :func:`check_heights`). A file whose header or
values have no plain native layout here (another byte order, float16, long double, a record)
is left to numpy (:func:`npy_summary` returns None).
"""

import ast
import functools
import math
import re
import struct
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import BinaryIO

from uavplan.errors import ScenarioError

__all__ = ["MAX_TERRAIN_CELLS", "MAX_TERRAIN_HEIGHT", "NPY_CELL_SIZE", "NpySummary",
           "bilinear_height", "check_heightmap_shape", "check_heights", "extent_covers",
           "heightmap_extent", "npy_summary"]

#: Most cells of a heightmap (float64: 512 MiB), refused before the array is read.
MAX_TERRAIN_CELLS = 2**26
#: Heights beyond this magnitude (m) are refused: no ground on Earth comes near.
MAX_TERRAIN_HEIGHT = 1e5
#: The cell size (m) of a ``.npy`` heightmap whose scenario gives none.
NPY_CELL_SIZE = 1.0

_MAGIC = b"\x93NUMPY"
#: (numpy's type letter, bytes per value) → the ``memoryview`` format of a native value.
_NATIVE_FORMATS = {("f", 4): "f", ("f", 8): "d", ("i", 1): "b", ("i", 2): "h",
                   ("i", 4): "i", ("i", 8): "q", ("u", 1): "B", ("u", 2): "H",
                   ("u", 4): "I", ("u", 8): "Q"}
_NATIVE_ORDER = {"little": "<", "big": ">"}[sys.byteorder]
#: A plain numeric type as numpy writes it: byte order, type letter, bytes per value.
_DESCR = re.compile(r"(?P<order>[<>|=])(?P<kind>[a-zA-Z])(?P<size>[0-9]{1,2})", re.ASCII)


@dataclass(frozen=True)
class NpySummary:
    """What validation needs of a ``.npy`` heightmap: its shape, whether every value is
    finite and within ±:data:`MAX_TERRAIN_HEIGHT`, and the values (row-major as stored, or
    column-major when ``fortran``)."""

    shape: tuple[int, ...]
    heights_ok: bool
    values: memoryview
    fortran: bool = False

    def at(self, row: int, col: int) -> float:
        """The height of cell (row, col)."""
        rows, cols = self.shape
        return float(self.values[col * rows + row if self.fortran else row * cols + col])


def bilinear_height(value_at: Callable[[int, int], float], shape: tuple[int, ...],
                    cell_size: float, origin: tuple[float, float], x: float, y: float) -> float:
    """The bilinear ground height at (x, y) between cell centres, held at the edge values
    beyond them: :meth:`uavplan.model.terrain.Heightmap.height_at` operation for operation
    (so the same bits), on one point."""
    rows, cols = shape
    u = min(max((x - origin[0]) / cell_size - 0.5, 0.0), cols - 1.0)
    v = min(max((y - origin[1]) / cell_size - 0.5, 0.0), rows - 1.0)
    i, j = min(math.floor(u), cols - 2), min(math.floor(v), rows - 2)
    fu, fv = u - i, v - j
    return ((1 - fu) * (1 - fv) * value_at(j, i) + fu * (1 - fv) * value_at(j, i + 1)
            + (1 - fu) * fv * value_at(j + 1, i) + fu * fv * value_at(j + 1, i + 1))


def check_heightmap_shape(shape: tuple[int, ...], kind: str, source: str, path: Path) -> None:
    """Refuse a heightmap that is not 2-D with at least 2 × 2 cells, that has more than
    :data:`MAX_TERRAIN_CELLS` cells, or whose values are not numbers (numpy's type letter
    ``kind``), naming the heightmap file ``path`` (the scenario ``source`` names another)."""
    if len(shape) != 2 or min(shape) < 2:
        raise ScenarioError(source, "terrain.file", f"{path}: a heightmap must be 2-D with at "
                            "least 2 rows and 2 columns", list(shape))
    if shape[0] * shape[1] > MAX_TERRAIN_CELLS:
        raise ScenarioError(source, "terrain.file", f"{path}: a heightmap may have at most "
                            f"{MAX_TERRAIN_CELLS:,} cells", list(shape))
    if kind not in ("i", "u", "f"):
        raise ScenarioError(source, "terrain.file", f"{path}: a heightmap must hold numbers",
                            kind)


def check_heights(heights_ok: bool, source: str, path: Path) -> None:
    """Refuse a heightmap with a value that is not finite or beyond ±MAX_TERRAIN_HEIGHT."""
    if not heights_ok:
        raise ScenarioError(source, "terrain.file", f"heights must be finite and within "
                            f"±{MAX_TERRAIN_HEIGHT:g} m", str(path))


def heightmap_extent(shape: tuple[int, ...], cell_size: float, origin: tuple[float, float]
                     ) -> tuple[float, float, float, float]:
    """(xmin, xmax, ymin, ymax) covered by ``shape = (rows, cols)`` cells from ``origin``."""
    rows, cols = shape
    x0, y0 = origin
    return (x0, x0 + cols * cell_size, y0, y0 + rows * cell_size)


def extent_covers(extent: tuple[float, float, float, float], cell_size: float,
                  xmin: float, xmax: float, ymin: float, ymax: float) -> bool:
    """True when the cells spanning ``extent`` cover the rectangle (to a millionth of a
    cell)."""
    ex0, ex1, ey0, ey1 = extent
    tol = 1e-6 * cell_size
    return ex0 <= xmin + tol and ex1 >= xmax - tol and ey0 <= ymin + tol and ey1 >= ymax - tol


def _unreadable(source: str, path: Path, why: str) -> ScenarioError:
    return ScenarioError(source, "terrain.file", f"cannot read .npy: {why}", str(path))


#: numpy's own limit on a header's length (``max_header_size``): a longer one is left to it.
_MAX_HEADER_BYTES = 10_000
_HEADER_KEYS = {"descr", "fortran_order", "shape"}


def _header(handle: BinaryIO, source: str, path: Path) -> dict[str, object] | None:
    """The header dictionary of the ``.npy`` file open in ``handle``, which is left at its
    first value; None for a header numpy may read otherwise than this reader would (another
    minor version, more keys, a non-bool ``fortran_order``, or one longer than numpy's
    limit), which is then left to numpy."""
    lead = handle.read(8)
    if lead[:6] != _MAGIC or len(lead) < 8:
        raise _unreadable(source, path, "not a .npy file (no magic string)")
    major, minor = lead[6], lead[7]
    if major not in (1, 2, 3):
        raise _unreadable(source, path, f"format version {major} is not 1, 2 or 3")
    length = int.from_bytes(handle.read(2 if major == 1 else 4), "little")
    if minor != 0 or length > _MAX_HEADER_BYTES:
        return None
    text = handle.read(length)
    try:
        header = ast.literal_eval(text.decode("latin1" if major < 3 else "utf8"))
    except (ValueError, SyntaxError, UnicodeDecodeError, MemoryError, RecursionError):
        header = None
    if not isinstance(header, dict):
        raise _unreadable(source, path, "the header is not a dictionary literal")
    if not set(header) >= _HEADER_KEYS:
        raise _unreadable(source, path, "the header lacks descr, fortran_order or shape")
    if set(header) != _HEADER_KEYS or not isinstance(header["fortran_order"], bool):
        return None
    return header


def _shape(header: dict[str, object], source: str, path: Path) -> tuple[int, ...]:
    shape = header["shape"]
    if not (isinstance(shape, tuple)
            and all(isinstance(n, int) and not isinstance(n, bool) and n >= 0 for n in shape)):
        raise _unreadable(source, path, f"the shape {shape!r} is not a tuple of sizes")
    return shape


#: For the byte of a float32 that holds its sign and the top seven bits of its exponent: 1
#: where the value is at least 2¹⁷ in size, infinite or NaN (above MAX_TERRAIN_HEIGHT, 1e5, for
#: sure), and where it lies in [2¹⁶, 2¹⁷) (to be looked at); 0 below 2¹⁶.
_F32_BEYOND = bytes(1 if b & 0x7F > 0x47 else 0 for b in range(256))
_F32_NEAR = bytes(1 if b & 0x7F == 0x47 else 0 for b in range(256))


def _float32_heights_ok(data: bytes, order: str) -> bool:
    """:func:`_heights_ok` for float32 values, from their top bytes alone (a strided slice
    and a byte translation, at C speed: a 5 km DEM takes milliseconds, not a tenth of a
    second); only values in [2¹⁶, 2¹⁷) are read whole."""
    top = 0 if order == ">" or (order in "=|" and sys.byteorder == "big") else 3
    high = data[top::4]
    if 1 in high.translate(_F32_BEYOND):
        return False
    near = high.translate(_F32_NEAR)
    code = ">f" if top == 0 else "<f"
    index = near.find(1)
    while index >= 0:
        if abs(struct.unpack_from(code, data, 4 * index)[0]) > MAX_TERRAIN_HEIGHT:
            return False
        index = near.find(1, index + 1)
    return True


def _heights_ok(values: memoryview) -> bool:
    """Whether every value is finite and within ±MAX_TERRAIN_HEIGHT (exact: no rounding)."""
    try:
        finite = math.isfinite(math.fsum(values))
    except OverflowError:  # finite values too large to sum are beyond the bound anyway
        finite = True
    except ValueError:  # inf − inf
        finite = False
    return finite and min(values) >= -MAX_TERRAIN_HEIGHT and max(values) <= MAX_TERRAIN_HEIGHT


def npy_summary(path: Path, source: str) -> NpySummary | None:
    """The shape of the ``.npy`` heightmap at ``path`` and whether its heights pass
    :func:`check_heights`, its shape and type checked before its values are read; None when
    its header or its values' type or byte order are for numpy to read. Raises a one-line
    :class:`ScenarioError` for an unreadable file. Kept for the file's size and modification
    time, since loading a scenario asks for it more than once."""
    try:
        stat = path.stat()
    except FileNotFoundError:
        raise ScenarioError(source, "terrain.file", "heightmap not found", str(path)) from None
    except OSError as exc:
        raise _unreadable(source, path, exc.strerror or type(exc).__name__) from None
    return _summary_of(str(path), stat.st_size, stat.st_mtime_ns, source)


@functools.lru_cache(maxsize=2)
def _summary_of(name: str, size_bytes: int, mtime_ns: int, source: str) -> NpySummary | None:
    """:func:`npy_summary` of the file ``name`` as it is at that size and time."""
    path = Path(name)
    try:
        with path.open("rb") as handle:
            return _read_summary(handle, source, path)
    except OSError as exc:
        raise _unreadable(source, path, exc.strerror or type(exc).__name__) from None


def _read_summary(handle: BinaryIO, source: str, path: Path) -> NpySummary | None:
    header = _header(handle, source, path)
    if header is None:
        return None
    shape, descr = _shape(header, source, path), header["descr"]
    match = _DESCR.fullmatch(descr) if isinstance(descr, str) else None
    if match is None:
        return None  # a record, object or unusual type: numpy reads or refuses it
    order, kind, size = match["order"], match["kind"], int(match["size"])
    check_heightmap_shape(shape, kind, source, path)
    fmt = _NATIVE_FORMATS.get((kind, size))
    if fmt is None or (order not in ("|", "=", _NATIVE_ORDER) and size > 1):
        return None
    count = shape[0] * shape[1]
    data = handle.read(count * size)
    if len(data) < count * size:
        raise _unreadable(source, path, f"the file holds fewer than the {count:,} values of "
                          f"its shape {list(shape)}")
    values = memoryview(data).cast(fmt)
    heights_ok = _float32_heights_ok(data, order) if fmt == "f" else _heights_ok(values)
    return NpySummary(shape, heights_ok, values, header["fortran_order"] is True)
