"""Heightmaps: bilinear heights by hand, the exact ground under a move against dense sampling,
loading and its one-line errors, and the bundled valley."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from uavplan import ScenarioError, bundled_scenario, load_scenario
from uavplan.model.heightfile import MAX_TERRAIN_HEIGHT, npy_summary
from uavplan.model.terrain import Heightmap, load_heightmap, synthetic_valley
from uavplan.world.validity.ground import max_height_under, segment_ground_gap

GRID = np.array([[0.0, 1.0, 2.0], [3.0, 4.0, 5.0], [6.0, 7.0, 9.0]])


def test_bilinear_height_matches_hand_values() -> None:
    ground = Heightmap(GRID, 2.0, (10.0, 20.0))
    # cell centres are (10 + (col + ½)·2, 20 + (row + ½)·2); row 0 is the south
    assert ground.height_at(11.0, 21.0) == 0.0
    assert ground.height_at(13.0, 21.0) == 1.0
    assert ground.height_at(11.0, 23.0) == 3.0
    assert ground.height_at(12.0, 22.0) == pytest.approx(2.0)   # mean of 0, 1, 3, 4
    assert ground.height_at(14.0, 24.0) == pytest.approx(6.25)  # mean of 4, 5, 7, 9
    assert ground.height_at(12.0, 21.0) == pytest.approx(0.5)
    # held at the edge values in the half-cell border and beyond
    assert ground.height_at(10.0, 20.0) == 0.0
    assert ground.height_at(16.0, 26.0) == 9.0
    assert ground.height_at(16.0, 21.0) == 2.0
    np.testing.assert_allclose(ground.height_at([11.0, 12.0], [21.0, 22.0]), [0.0, 2.0])


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(-3, 25), min_size=6, max_size=6),
       st.integers(0, 2**31 - 1))
def test_exact_ground_gap_is_never_above_dense_sampling(coords, seed) -> None:
    heights = np.random.default_rng(seed).uniform(0, 10, (6, 7))
    ground = Heightmap(heights, 3.0, (0.0, 0.0))
    a, b = np.array(coords[:3]), np.array(coords[3:])
    t = np.linspace(0.0, 1.0, 4001)[:, None]
    p = a + t * (b - a)
    sampled_gap = (p[:, 2] - ground.height_at(p[:, 0], p[:, 1])).min()
    sampled_top = ground.height_at(p[:, 0], p[:, 1]).max()
    exact_gap = segment_ground_gap(ground, a, b)[0]
    exact_top = max_height_under(ground, a, b)[0]
    assert exact_gap <= sampled_gap + 1e-9
    assert exact_top >= sampled_top - 1e-9
    # and close to it: the exact value is attained on the move
    step = np.linalg.norm(b - a) / 4000
    assert exact_gap >= sampled_gap - 10 * step - 1e-9


def test_a_peak_between_samples_is_found() -> None:
    heights = np.zeros((3, 3))
    heights[1, 1] = 100.0
    ground = Heightmap(heights, 10.0, (0.0, 0.0))
    # a move passing exactly over the centre post sees its full height
    assert max_height_under(ground, [0.0, 15.0, 0.0], [30.0, 15.0, 0.0])[0] == pytest.approx(100.0)


def test_loading_errors_are_one_line(tmp_path) -> None:
    with pytest.raises(ScenarioError, match=r"terrain\.file: heightmap not found"):
        load_heightmap(tmp_path / "none.npy")
    np.save(tmp_path / "flat.npy", np.zeros(5))
    with pytest.raises(ScenarioError, match="must be 2-D with at least 2 rows"):
        load_heightmap(tmp_path / "flat.npy")
    bad = np.zeros((3, 3))
    bad[1, 1] = np.nan
    np.save(tmp_path / "nan.npy", bad)
    with pytest.raises(ScenarioError, match="heights must be finite"):
        load_heightmap(tmp_path / "nan.npy")
    (tmp_path / "h.png").write_bytes(b"x")
    with pytest.raises(ScenarioError, match=r"a heightmap is a \.npy or a GeoTIFF"):
        load_heightmap(tmp_path / "h.png")


NATIVE_TYPES = ("<f8", "<f4", "<i2", "<i4", "<i8", "<u1", "<u2", "<u4", "<u8", "|i1")
SPECIAL = (np.nan, np.inf, -np.inf, MAX_TERRAIN_HEIGHT, -MAX_TERRAIN_HEIGHT,
           np.nextafter(MAX_TERRAIN_HEIGHT, np.inf), 1e308, -1e308, 65536.0, 131072.0,
           float(np.nextafter(np.float32(1e5), np.float32(np.inf))), -99999.99, 1e-40)


@settings(max_examples=150, deadline=None)
@given(st.sampled_from((*NATIVE_TYPES, ">f8", ">i4", "<f2")), st.integers(2, 6),
       st.integers(2, 6), st.booleans(), st.integers(0, 2**31 - 1),
       st.lists(st.sampled_from(SPECIAL), max_size=4))
def test_the_header_reader_agrees_with_numpy(tmp_path_factory, dtype, rows, cols, fortran,
                                             seed, specials) -> None:
    """``npy_summary`` (no numpy) gives numpy's shape and the same finite-and-in-range
    verdict on any native type; another byte order or float16 is left to numpy (None)."""
    heights = np.random.default_rng(seed).uniform(-9e4, 9e4, rows * cols)  # in range
    # the specials put a cell out of range, at the limit or beyond what a type holds
    heights[rng_positions(seed, len(specials), heights.size)] = specials
    heights = heights.reshape(rows, cols)
    with np.errstate(invalid="ignore", over="ignore"):
        stored = heights.astype(dtype)
    if fortran:
        stored = np.asfortranarray(stored)
    path = tmp_path_factory.mktemp("npy") / "h.npy"
    np.save(path, stored)
    summary = npy_summary(path, "s.yaml")
    if dtype[0] == ">" or dtype == "<f2":
        assert summary is None
        return
    as_float = stored.astype(np.float64)
    expected = bool(np.isfinite(as_float).all()
                    and np.abs(as_float).max() <= MAX_TERRAIN_HEIGHT)
    assert summary is not None and summary.shape == (rows, cols)
    assert summary.heights_ok == expected


def rng_positions(seed: int, count: int, size: int) -> np.ndarray:
    """``count`` distinct cell positions among ``size`` drawn from ``seed``."""
    return np.random.default_rng(seed + 1).choice(size, count, replace=False)


@pytest.mark.parametrize(("content", "message"), [
    (b"PK\x03\x04 not numpy", "not a .npy file"),
    (b"\x93NUMPY\x09\x00\x10\x00{}              ", "format version 9"),
    (b"\x93NUMPY\x01\x00\x10\x00[1, 2]          ", "the header is not a dictionary"),
    (b"\x93NUMPY\x01\x00\x10\x00{'shape': (2,  ", "the header is not a dictionary"),
    (b"\x93NUMPY\x01\x00\x10\x00{'shape': (2,)}", "the header lacks descr"),
])
def test_a_broken_npy_is_one_line_at_validation(tmp_path, content, message) -> None:
    """Validation reads the header itself, so a broken file is one line naming the field."""
    (tmp_path / "h.npy").write_bytes(content)
    with pytest.raises(ScenarioError, match=rf"terrain\.file: cannot read \.npy: {message}"):
        _validate_with_heightmap(tmp_path)


def test_a_short_npy_and_a_record_type_are_refused_at_validation(tmp_path) -> None:
    np.save(tmp_path / "h.npy", np.zeros((4, 4)))
    data = (tmp_path / "h.npy").read_bytes()
    (tmp_path / "h.npy").write_bytes(data[:-8])
    with pytest.raises(ScenarioError, match="holds fewer than the 16 values"):
        _validate_with_heightmap(tmp_path)
    np.save(tmp_path / "h.npy", np.zeros((4, 4), dtype=[("z", "<f8"), ("w", "<i4")]))
    with pytest.raises(ScenarioError, match=r"h\.npy: a heightmap must hold numbers"):
        _validate_with_heightmap(tmp_path)
    np.save(tmp_path / "h.npy", np.zeros((4, 4, 2)))
    with pytest.raises(ScenarioError, match=r"h\.npy: a heightmap must be 2-D"):
        _validate_with_heightmap(tmp_path)
    bad = np.zeros((4, 4))
    bad[2, 3] = -np.inf
    np.save(tmp_path / "h.npy", bad)
    with pytest.raises(ScenarioError, match="heights must be finite"):
        _validate_with_heightmap(tmp_path)


def test_a_big_endian_heightmap_is_validated_by_numpy(tmp_path) -> None:
    bad = np.zeros((4, 4), dtype=">f8")
    bad[0, 0] = 2e5
    np.save(tmp_path / "h.npy", bad)
    with pytest.raises(ScenarioError, match="heights must be finite"):
        _validate_with_heightmap(tmp_path)
    np.save(tmp_path / "h.npy", np.ones((4, 4), dtype=">f8"))
    assert _validate_with_heightmap(tmp_path).terrain is not None


def _validate_with_heightmap(folder) -> object:
    """Load a 3-D scenario over 3 m × 3 m whose terrain is ``folder/h.npy``."""
    scenario = folder / "s.yaml"
    scenario.write_text("name: t\nmap: {xmin: 0, xmax: 3, ymin: 0, ymax: 3}\n"
                        "altitude: {min: 0, max: 5, resolution: 1}\nstart: [0.5, 0.5, 2]\n"
                        "goal: [2.5, 2.5, 2]\nterrain: {file: h.npy}\n")
    return load_scenario(scenario)


def test_geotiff_is_read_with_its_geotransform(tmp_path) -> None:
    rasterio = pytest.importorskip("rasterio")
    from affine import Affine

    heights = np.arange(12, dtype=np.float32).reshape(3, 4)  # row 0 is the north
    file = tmp_path / "dem.tif"
    with rasterio.open(file, "w", driver="GTiff", height=3, width=4, count=1,
                       dtype="float32", crs="EPSG:32632",
                       transform=Affine(10.0, 0.0, 500000.0, 0.0, -10.0, 5000030.0)) as out:
        out.write(heights, 1)
    ground = load_heightmap(file, origin=(0.0, 0.0))
    assert ground.cell_size == 10.0
    np.testing.assert_array_equal(ground.heights, heights[::-1])
    assert ground.height_at(5.0, 25.0) == 0.0  # the north-west pixel is at the top
    with pytest.raises(ScenarioError, match="disagrees with the GeoTIFF's pixel size"):
        load_heightmap(file, cell_size=5.0)


def _write_geotiff(file, heights, crs: str, **profile) -> None:
    import rasterio
    from affine import Affine

    with rasterio.open(file, "w", driver="GTiff", height=heights.shape[0],
                       width=heights.shape[1], count=1, dtype=heights.dtype.name, crs=crs,
                       transform=Affine(10.0, 0.0, 500000.0, 0.0, -10.0, 5000030.0)) as out:
        out.write(heights, 1)
        for name, value in profile.items():
            setattr(out, name, value)


def test_a_geotiff_s_scale_and_offset_make_its_heights(tmp_path) -> None:
    """Stored values v of a band with scale s and offset o are heights s·v + o (as GDAL
    reads them): decimetres stored as integers are read in metres."""
    pytest.importorskip("rasterio")
    stored = np.array([[1000, 1005], [1010, 1020]], dtype=np.int16)
    file = tmp_path / "dem.tif"
    _write_geotiff(file, stored, "EPSG:32632", scales=(0.1,), offsets=(-50.0,))
    ground = load_heightmap(file, origin=(0.0, 0.0))
    np.testing.assert_allclose(ground.heights, [[51.0, 52.0], [50.0, 50.5]])


def test_a_geotiff_in_feet_is_refused(tmp_path) -> None:
    """A projected CRS in US survey feet has 10 ft pixels, not 10 m: refused, named."""
    pytest.importorskip("rasterio")
    file = tmp_path / "dem.tif"
    _write_geotiff(file, np.zeros((3, 4), dtype=np.float32), "EPSG:2229")
    with pytest.raises(ScenarioError, match="in metres, not US survey foot") as info:
        load_heightmap(file)
    assert "\n" not in str(info.value)


def test_a_geotiff_in_a_local_metre_crs_is_read(tmp_path) -> None:
    """A CRS neither geographic nor projected (a local one in metres) has no linear units
    factor to ask for: it is read, as before the check for feet."""
    pytest.importorskip("rasterio")
    file = tmp_path / "dem.tif"
    local = ('LOCAL_CS["arbitrary",LOCAL_DATUM["x",0],UNIT["metre",1],AXIS["X",EAST],'
             'AXIS["Y",NORTH]]')
    _write_geotiff(file, np.full((3, 4), 7.0, dtype=np.float32), local)
    assert load_heightmap(file).heights.max() == 7.0


def test_missing_rasterio_is_one_clear_line(tmp_path, monkeypatch) -> None:
    import builtins

    real_import = builtins.__import__

    def no_rasterio(name, *args, **kwargs):
        if name == "rasterio":
            raise ImportError(name)
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_rasterio)
    (tmp_path / "dem.tif").write_bytes(b"II*\x00")
    with pytest.raises(ScenarioError, match=r"GeoTIFF terrain needs rasterio: pip install "
                                            r"'uavplan\[geo\]'") as info:
        load_heightmap(tmp_path / "dem.tif")
    assert "\n" not in str(info.value)


def test_the_bundled_valley_is_the_generator_output() -> None:
    bundled = np.load(bundled_scenario("terrain-valley-3d").parent / "terrain-valley.npy")
    np.testing.assert_array_equal(bundled, synthetic_valley((40, 64), 50.0, seed=7))
    assert not np.array_equal(synthetic_valley((40, 64), 50.0, seed=8), bundled)
