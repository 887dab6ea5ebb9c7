"""What the quick commands import: ``uavplan --help`` and ``uavplan validate`` never load the
compiler (numba), scipy, the optional extras (pymoo, dask, plotly) or matplotlib, and
neither loads numpy unless the scenario names a file that needs it (a GeoTIFF heightmap,
geographic input; a ``.npy`` heightmap is checked with the standard library); each is checked
in a fresh interpreter, where ``sys.modules`` holds only what the command pulled in. How long
they take is measured by benchmarks/bench_startup.py."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
HEAVY = ("numba", "llvmlite", "scipy", "pymoo", "dask", "distributed", "plotly", "matplotlib")
PROGRAM = """
import json, sys
from uavplan.cli.main import main
try:
    main(sys.argv[1:])
except SystemExit as exc:
    code = exc.code
print(json.dumps({"code": code, "modules": sorted({m.split(".")[0] for m in sys.modules})}))
"""


def _run(*arguments: str) -> tuple[int, set[str]]:
    """Exit code of ``uavplan ARGUMENTS`` in a fresh interpreter and the top-level packages it
    imported."""
    done = subprocess.run([sys.executable, "-c", PROGRAM, *arguments], capture_output=True,
                          text=True, cwd=ROOT, timeout=120, check=True)
    report = json.loads(done.stdout.strip().splitlines()[-1])
    return report["code"], set(report["modules"])


@pytest.mark.parametrize(("arguments", "heavy"), [
    (("--help",), (*HEAVY, "numpy", "pydantic")),
    (("validate", "paper-set1-mixed"), (*HEAVY, "numpy", "pymap3d")),
    (("validate", "paper-set1-mixed-3d"), (*HEAVY, "numpy", "pymap3d")),
    (("validate", "terrain-valley-3d"), (*HEAVY, "numpy")),
    (("validate", "examples/spso/spso-benchmark.yaml"), (*HEAVY, "numpy")),
    (("validate", "examples/airfield/airfield.yaml"), HEAVY),
])
def test_quick_commands_import_nothing_heavy(arguments: tuple[str, ...], heavy: tuple[str, ...]
                                             ) -> None:
    code, modules = _run(*arguments)
    assert code == 0
    assert not modules & set(heavy), sorted(modules & set(heavy))


def test_the_check_sees_a_heavy_import() -> None:
    """``plan`` does compile, so the same check run on it must report numba."""
    code, modules = _run("plan", "paper-set2-mixed", "--planner", "astar", "--json")
    assert code == 0 and "numba" in modules
