"""The ground a scenario's validation reads: a heightmap's extent and the ground under given
points, from a ``.npy`` file without numpy where :func:`~uavplan.model.heightfile.npy_summary`
can read it, and by :func:`uavplan.model.terrain.load_heightmap` otherwise (a GeoTIFF, another
byte order), imported only then."""

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from uavplan.model.files import regular_file
from uavplan.model.heightfile import (
    NPY_CELL_SIZE,
    bilinear_height,
    check_heights,
    heightmap_extent,
    npy_summary,
)

__all__ = ["checked_heightmap_extent", "ground_heights"]


def checked_heightmap_extent(path: Path, cell_size: float | None, origin: tuple[float, float],
                             source: str) -> tuple[tuple[float, float, float, float], float]:
    """The extent and cell size of the heightmap file at ``path``, once its shape and heights
    pass the rules."""
    ground = _ground_file(path, cell_size, origin, source)
    return ground.extent, ground.cell_size


def ground_heights(path: Path, cell_size: float | None, origin: tuple[float, float],
                   points: Sequence[tuple[float, float]], source: str) -> list[float]:
    """The bilinear ground height under each (x, y) of ``points``, from the heightmap file
    at ``path`` once it passes the rules."""
    ground = _ground_file(path, cell_size, origin, source)
    return [ground.height_at(x, y) for x, y in points]


@dataclass(frozen=True)
class _GroundFile:
    """A checked heightmap file as validation needs it: where it lies and its ground."""

    extent: tuple[float, float, float, float]
    cell_size: float
    height_at: Callable[[float, float], float]


def _ground_file(path: Path, cell_size: float | None, origin: tuple[float, float],
                 source: str) -> _GroundFile:
    """The heightmap file at ``path``, its shape and heights checked: a ``.npy`` file without
    numpy where :func:`npy_summary` can read it, any other by
    :func:`uavplan.model.terrain.load_heightmap`."""
    file = regular_file(path, "heightmap", source, "terrain.file")
    summary = npy_summary(file, source) if file.suffix.lower() == ".npy" else None
    if summary is None:
        from uavplan.model.terrain import load_heightmap

        loaded = load_heightmap(file, cell_size, origin, 0.0, source)
        return _GroundFile(loaded.extent, loaded.cell_size,
                           lambda x, y: float(loaded.height_at(x, y)))
    check_heights(summary.heights_ok, source, file)
    size = NPY_CELL_SIZE if cell_size is None else cell_size
    return _GroundFile(heightmap_extent(summary.shape, size, origin), size,
                       lambda x, y: bilinear_height(summary.at, summary.shape, size, origin,
                                                    x, y))
