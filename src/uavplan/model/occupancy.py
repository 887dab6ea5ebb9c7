"""Occupancy-grid obstacles and the Moving AI benchmark files (Sturtevant 2012).

A grid is a boolean array ``blocked[row, col]``, row 0 being the file's first grid line.
Cell (col, row) covers ``[col, col+1] × [row, row+1]`` times the cell size.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from uavplan.errors import ScenarioError, glimpse
from uavplan.model.files import npy_problem, read_text, regular_file

__all__ = ["MOVINGAI_BLOCKED", "MovingAIQuery", "load_occupancy", "read_movingai_map",
           "read_movingai_scen"]

MOVINGAI_BLOCKED = frozenset("@OTW")
#: Every terrain character of the format: ``.`` ``G`` ground and ``S`` swamp are free.
MOVINGAI_TERRAIN = MOVINGAI_BLOCKED | frozenset(".GS")
#: Most cells of an occupancy grid (16384², a quarter GiB as bytes): refused before reading.
MAX_CELLS = 2**28


def read_movingai_map(path: str | Path) -> np.ndarray:
    """Parse a Moving AI ``.map`` file into ``blocked[row, col]`` (``@ O T W`` are blocked)."""
    source = str(path)
    lines = read_text(Path(path), "map file").splitlines()
    header: dict[str, str] = {}
    index = 0
    while index < len(lines) and lines[index].strip().lower() != "map":
        parts = lines[index].split()
        if len(parts) == 2:
            header[parts[0].lower()] = parts[1]
        index += 1
    if not all(header.get(key, "").isascii() and header.get(key, "").isdigit()
               for key in ("height", "width")):
        raise ScenarioError(source, "header", "needs integer 'height' and 'width' lines")
    height, width = int(header["height"]), int(header["width"])
    _check_shape((height, width), source)
    body = [line.rstrip("\r\n") for line in lines[index + 1:]]
    while body and not body[-1].strip():
        body.pop()
    if len(body) != height or any(len(row) != width for row in body):
        raise ScenarioError(source, "map", f"expected {height} rows of {width} cells, as the "
                            "header says", f"{len(body)} rows of "
                            f"{sorted({len(row) for row in body})} cells")
    chars = np.array([list(row) for row in body])
    unknown = sorted(set(np.unique(chars)) - MOVINGAI_TERRAIN)
    if unknown:
        raise ScenarioError(source, "map", "cells are one of . G S (free) and @ O T W "
                            "(blocked)", "".join(unknown[:5]))
    return np.isin(chars, list(MOVINGAI_BLOCKED))


def _check_shape(shape: tuple[int, ...], source: str) -> None:
    """An occupancy grid is 2-D, with at least one and at most MAX_CELLS cells."""
    if len(shape) != 2 or min(shape) < 1:
        raise ScenarioError(source, "", "an occupancy grid must be 2-D with at least one row "
                            "and one column", list(shape))
    if shape[0] * shape[1] > MAX_CELLS:
        raise ScenarioError(source, "", f"an occupancy grid may have at most {MAX_CELLS:,} "
                            "cells", list(shape))


def _read_npy(path: Path) -> np.ndarray:
    try:
        array = np.load(path, allow_pickle=False, mmap_mode="r")
    except (OSError, ValueError, EOFError) as exc:
        raise ScenarioError(str(path), "", npy_problem(exc)) from None
    _check_shape(array.shape, str(path))
    if array.dtype.kind not in "biuf":
        raise ScenarioError(str(path), "", "an occupancy array must hold booleans or numbers",
                            str(array.dtype))
    if array.dtype.kind == "f" and not np.isfinite(array).all():
        raise ScenarioError(str(path), "", "an occupancy array must hold finite numbers "
                            "(0 free, anything else blocked), not NaN or inf")
    return np.asarray(array != 0)


#: Image modes an occupancy image may have, each with the value from which a pixel is free:
#: half its range, so that dark is blocked and light is free at any bit depth (Pillow's
#: ``convert("L")`` clips a 16-bit grey at 255, so a 30 % grey wall read as free).
_IMAGE_MIDDLE = {"1": 128, "L": 128, "LA": 128, "P": 128, "RGB": 128, "RGBA": 128,
                 "I;16": 32768, "I;16B": 32768, "I;16L": 32768}


def _read_png(path: Path) -> np.ndarray:
    from PIL import Image, UnidentifiedImageError

    try:
        with Image.open(path) as image:
            _check_shape((image.height, image.width), str(path))
            middle = _IMAGE_MIDDLE.get(image.mode)
            if middle == 128:  # 8-bit modes, read as 8-bit grey
                gray = np.asarray(image.convert("L"))
            else:
                gray = np.asarray(image)
                if image.mode == "I" and gray.size and gray.min() >= 0 and gray.max() <= 65535:
                    middle = 32768  # Pillow 10.2 opens a 16-bit grey PNG as 32-bit "I"
            if middle is None:
                raise ScenarioError(str(path), "", "an occupancy image must be black and white, "
                                    "8-bit or 16-bit grey, palette or RGB(A) (dark is "
                                    "blocked); save other grids as .npy", image.mode)
    except (OSError, UnidentifiedImageError, Image.DecompressionBombError) as exc:
        raise ScenarioError(str(path), "", f"cannot read PNG: {exc}") from None
    return gray < middle


@functools.lru_cache(maxsize=16)
def _load_cached(path: str, fmt: str, _mtime: float) -> np.ndarray:
    readers = {"movingai": read_movingai_map, "npy": _read_npy, "png": _read_png}
    blocked = readers[fmt](Path(path))
    blocked.setflags(write=False)
    return blocked


def load_occupancy(path: str | Path, fmt: str, source: str = "") -> np.ndarray:
    """Load an occupancy grid as a read-only ``blocked[row, col]`` array (cached by mtime)."""
    path = regular_file(path, "file", source or str(path), "occupancy.file")
    return _load_cached(str(path), fmt, path.stat().st_mtime)


@dataclass(frozen=True)
class MovingAIQuery:
    """One line of a Moving AI ``.scen`` file (its number ``line``): a start, a goal and the
    optimal octile length."""

    bucket: int
    map_name: str
    width: int
    height: int
    start: tuple[int, int]
    goal: tuple[int, int]
    optimal_length: float
    printed_decimals: int
    line: int

    @property
    def tolerance(self) -> float:
        """How far a length may differ from ``optimal_length``: 1e-6 relative, or half a unit
        of the last printed digit where the file prints fewer digits than that."""
        return max(1e-6 * self.optimal_length, 0.5 * 10.0 ** -self.printed_decimals)

    def points(self, cell_size: float = 1.0) -> tuple[tuple[float, float], tuple[float, float]]:
        """Start and goal as map points: cell centres ((x + 0.5) s, (y + 0.5) s)."""
        return (((self.start[0] + 0.5) * cell_size, (self.start[1] + 0.5) * cell_size),
                ((self.goal[0] + 0.5) * cell_size, (self.goal[1] + 0.5) * cell_size))


def read_movingai_scen(path: str | Path) -> list[MovingAIQuery]:
    """Parse a Moving AI ``.scen`` file (version 1); coordinates are (col, row) cells."""
    source = str(path)
    queries = []
    for number, line in enumerate(read_text(Path(path), "scenario list").splitlines(), 1):
        parts = line.split()
        if not parts or parts[0].lower() == "version":
            continue
        if len(parts) != 9:
            raise ScenarioError(f"{source}:{number}", "", "expected 9 tab-separated fields",
                                glimpse(line))
        try:
            cells = [int(parts[i]) for i in (0, 2, 3, 4, 5, 6, 7)]
            optimal = float(parts[8])
        except ValueError:
            raise ScenarioError(f"{source}:{number}", "", "fields 1 and 3-8 are whole numbers "
                                "and field 9 a length", glimpse(line)) from None
        if min(cells) < 0 or not math.isfinite(optimal) or optimal < 0:
            raise ScenarioError(f"{source}:{number}", "", "cells and the optimal length are "
                                "never negative", glimpse(line))
        bucket, width, height, sx, sy, gx, gy = cells
        decimals = len(parts[8].partition(".")[2])
        queries.append(MovingAIQuery(bucket, parts[1], width, height, (sx, sy), (gx, gy),
                                     optimal, decimals, number))
    if not queries:
        raise ScenarioError(source, "", "holds no query")
    return queries
