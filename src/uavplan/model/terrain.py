"""Ground heights under the map: heightmaps from ``.npy`` or GeoTIFF, bilinear heights, the
exact highest ground under a straight move (:mod:`uavplan.world.validity.ground`, compiled), and a
synthetic valley for the bundled terrain scenario (docs/model.md, "3-D").

A heightmap is ``heights[row, col]`` (float64) with row 0 at the south: value (col, row) is the
ground height at the centre ((col + ½) s, (row + ½) s) + origin of its cell. Between centres the
ground is the bilinear interpolation of the four around; in the half-cell border outside the
centres it is held at the edge value (the nearest centre's row or column). Along a straight
move the interpolated ground is a quadratic in the move's parameter within each cell, so the
highest ground and the lowest clearance under a move are computed exactly, cell by cell (no
sampling can miss a peak).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from uavplan.errors import ScenarioError
from uavplan.model.files import npy_problem, regular_file
from uavplan.model.heightfile import (
    MAX_TERRAIN_CELLS,
    MAX_TERRAIN_HEIGHT,
    NPY_CELL_SIZE,
    check_heightmap_shape,
    check_heights,
    heightmap_extent,
)

__all__ = ["MAX_TERRAIN_CELLS", "Heightmap", "band_z_span", "load_heightmap",
           "synthetic_valley", "terrain_from_scenario"]


@dataclass(frozen=True)
class Heightmap:
    """Ground heights on a regular grid of square cells (row 0 at the south)."""

    heights: np.ndarray
    cell_size: float
    origin: tuple[float, float]
    clearance: float = 0.0

    @property
    def extent(self) -> tuple[float, float, float, float]:
        """(xmin, xmax, ymin, ymax) covered by the cells."""
        return heightmap_extent(self.heights.shape, self.cell_size, self.origin)

    def height_at(self, x: np.ndarray | float, y: np.ndarray | float) -> np.ndarray:
        """Bilinear ground height at (x, y) (any matching shapes; vectorised)."""
        x = np.asarray(x, dtype=float)
        y = np.asarray(y, dtype=float)
        rows, cols = self.heights.shape
        u = np.clip((x - self.origin[0]) / self.cell_size - 0.5, 0.0, cols - 1.0)
        v = np.clip((y - self.origin[1]) / self.cell_size - 0.5, 0.0, rows - 1.0)
        i = np.minimum(np.floor(u).astype(np.int64), cols - 2)
        j = np.minimum(np.floor(v).astype(np.int64), rows - 2)
        fu, fv = u - i, v - j
        h = self.heights
        return ((1 - fu) * (1 - fv) * h[j, i] + fu * (1 - fv) * h[j, i + 1]
                + (1 - fu) * fv * h[j + 1, i] + fu * fv * h[j + 1, i + 1])


def _read_npy(path: Path, source: str) -> np.ndarray:
    try:
        array = np.load(path, allow_pickle=False, mmap_mode="r")
    except FileNotFoundError:
        raise ScenarioError(source, "terrain.file", "heightmap not found", str(path)) from None
    except (OSError, ValueError) as exc:
        raise ScenarioError(source, "terrain.file", npy_problem(exc), str(path)) from None
    check_heightmap_shape(array.shape, array.dtype.kind, source, path)
    return np.array(array, dtype=np.float64)


def _read_geotiff(path: Path, source: str) -> tuple[np.ndarray, float]:
    """Band 1 of a north-up GeoTIFF in a projected (metre) CRS, rows flipped so that row 0 is
    the south, as heights (its values times the band's scale plus its offset, as GDAL reads
    them), and its pixel size."""
    try:
        import rasterio
    except ImportError:
        raise ScenarioError(source, "terrain.file", "GeoTIFF terrain needs rasterio: pip "
                            "install 'uavplan[geo]' (or give a .npy heightmap)") from None
    try:
        with rasterio.open(path) as dataset:
            check_heightmap_shape((dataset.height, dataset.width), "f", source, path)
            transform = dataset.transform
            if transform.b != 0 or transform.d != 0:
                raise ScenarioError(source, "terrain.file", "the GeoTIFF must be north-up "
                                    "(no rotation in its geotransform)", str(path))
            if dataset.crs is not None and dataset.crs.is_geographic:
                raise ScenarioError(source, "terrain.file", "the GeoTIFF must be in a projected "
                                    "CRS in metres, not degrees", str(dataset.crs))
            if (dataset.crs is not None and dataset.crs.is_projected
                    and dataset.crs.linear_units_factor[1] != 1.0):
                raise ScenarioError(source, "terrain.file", "the GeoTIFF must be in a projected "
                                    f"CRS in metres, not {dataset.crs.linear_units}",
                                    str(dataset.crs))
            scale, offset = float(dataset.scales[0]), float(dataset.offsets[0])
            dx, dy = float(transform.a), float(-transform.e)
            if not (dx > 0 and dy > 0 and math.isclose(dx, dy, rel_tol=1e-9)):
                raise ScenarioError(source, "terrain.file", "the GeoTIFF's pixels must be "
                                    "square and north-up", [dx, -dy])
            band = dataset.read(1, masked=True)
    except ScenarioError:
        raise
    except Exception as exc:  # rasterio raises its own error types for every bad file
        raise ScenarioError(source, "terrain.file", f"cannot read GeoTIFF: "
                            f"{' '.join(str(exc).split())}", str(path)) from None
    if band.dtype.kind not in "iuf":  # a complex band would lose its imaginary part
        raise ScenarioError(source, "terrain.file", "a heightmap must hold real numbers",
                            str(band.dtype))
    if np.ma.is_masked(band) and band.mask.any():
        raise ScenarioError(source, "terrain.file", "the GeoTIFF has no-data cells: fill them "
                            "first", int(band.mask.sum()))
    with np.errstate(over="ignore", invalid="ignore"):  # the heights' check names either
        return np.asarray(band, dtype=np.float64)[::-1] * scale + offset, dx


@functools.lru_cache(maxsize=8)
def _load_cached(path: str, stamp: tuple[int, int], cell_size: float | None,
                 source: str) -> tuple[np.ndarray, float]:
    """The file's read-only heights and cell size, read once while the file is unchanged (a
    world planned relative to its map shares them with the map's own)."""
    file = Path(path)
    suffix = file.suffix.lower()
    if suffix == ".npy":
        heights = _read_npy(file, source)
        if cell_size is None:
            cell_size = NPY_CELL_SIZE
    elif suffix in (".tif", ".tiff"):
        heights, pixel = _read_geotiff(file, source)
        if cell_size is not None and not math.isclose(cell_size, pixel, rel_tol=1e-9):
            raise ScenarioError(source, "terrain.cell_size", f"disagrees with the GeoTIFF's "
                                f"pixel size {pixel:g} m (leave it out)", cell_size)
        cell_size = pixel
    else:
        raise ScenarioError(source, "terrain.file", "a heightmap is a .npy or a GeoTIFF "
                            "(.tif, .tiff)", suffix or file.name)
    check_heights(bool(np.isfinite(heights).all()
                       and np.abs(heights).max() <= MAX_TERRAIN_HEIGHT), source, file)
    heights.setflags(write=False)
    return heights, float(cell_size)


def load_heightmap(path: str | Path, cell_size: float | None = None,
                   origin: tuple[float, float] = (0.0, 0.0), clearance: float = 0.0,
                   source: str = "<scenario>") -> Heightmap:
    """Read a ``.npy`` or GeoTIFF heightmap (cached while the file is unchanged)."""
    file = regular_file(path, "heightmap", source, "terrain.file")
    info = file.stat()
    heights, size = _load_cached(str(file), (info.st_mtime_ns, info.st_size), cell_size, source)
    return Heightmap(heights, size, (float(origin[0]), float(origin[1])), float(clearance))


def band_z_span(scenario: object) -> tuple[float, float]:
    """The lowest and highest z a 3-D scenario's altitude band allows anywhere: the band
    itself, or for a band above the ground (``altitude.above: ground``) its bottom over the
    lowest ground and its top over the highest."""
    band = getattr(scenario, "altitude", None)
    if band is None:
        raise ValueError("a 2-D scenario has no altitude band")
    ground = terrain_from_scenario(scenario) if band.above == "ground" else None
    if ground is None:
        return band.min, band.max
    return float(ground.heights.min()) + band.min, float(ground.heights.max()) + band.max


def terrain_from_scenario(scenario: object) -> Heightmap | None:
    """The scenario's heightmap, or None without a ``terrain`` block."""
    spec = getattr(scenario, "terrain", None)
    if spec is None:
        return None
    return load_heightmap(spec.file, spec.cell_size, spec.origin, spec.clearance,
                          getattr(scenario, "name", "<scenario>"))


def synthetic_valley(shape: tuple[int, int] = (64, 64), cell_size: float = 50.0,
                     seed: int = 0, depth: float = 300.0, ridges: int = 3,
                     ridge_height: float = 180.0) -> np.ndarray:
    """A deterministic valley with ridges across it (row 0 at the south), in metres.

    The valley runs west to east, meandering, with walls rising ``depth`` metres to the north
    and south; ``ridges`` ridges cross it at random positions and heights, each with a saddle
    (a pass) at a random place; a few smooth random undulations roughen the whole.
    The same arguments give the same array on every machine (``numpy.random.default_rng``).
    """
    rng = np.random.default_rng(seed)
    rows, cols = shape
    x = (np.arange(cols) + 0.5) * cell_size
    y = (np.arange(rows) + 0.5) * cell_size
    X, Y = np.meshgrid(x, y)
    width, height = cols * cell_size, rows * cell_size
    phase = rng.uniform(0, 2 * np.pi)
    centre = height * (0.5 + 0.12 * np.sin(2 * np.pi * X / width + phase))
    half = 0.22 * height
    ground = depth * np.clip(np.abs(Y - centre) / half, 0.0, 1.6) ** 2
    for _ in range(ridges):
        position = rng.uniform(0.2, 0.8) * width
        spread = rng.uniform(0.03, 0.06) * width
        peak = ridge_height * rng.uniform(0.6, 1.0)
        saddle_y = rng.uniform(0.3, 0.7) * height
        saddle = 1.0 - 0.7 * np.exp(-(((Y - saddle_y) / (0.12 * height)) ** 2))
        ground += peak * saddle * np.exp(-(((X - position) / spread) ** 2))
    for _ in range(4):
        kx, ky = rng.uniform(1.0, 4.0, size=2)
        amp = rng.uniform(5.0, 15.0)
        shift = rng.uniform(0, 2 * np.pi, size=2)
        ground += amp * np.sin(2 * np.pi * kx * X / width + shift[0]) * np.sin(
            2 * np.pi * ky * Y / height + shift[1])
    return np.round(ground - ground.min(), 3)
