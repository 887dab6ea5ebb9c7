"""The compiled-function cache is one folder per state of the source tree
(``uavplan.numba_cache_dir``): numba itself invalidates a cached function only when its own
file changes, so a function that inlines one from a file updated since would run stale code."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from uavplan import numba_cache_dir


def _tree(root: Path) -> Path:
    package = root / "pkg"
    (package / "sub").mkdir(parents=True)
    (package / "a.py").write_text("A = 1\n")
    (package / "sub" / "b.py").write_text("B = 2\n")
    return package


def test_a_change_to_any_module_moves_the_cache(tmp_path: Path) -> None:
    package = _tree(tmp_path)
    first = numba_cache_dir(package)
    assert first == numba_cache_dir(package)  # the same tree, the same folder
    assert first.parent == package / "__pycache__" and first.name.startswith("numba-")
    stat = (package / "sub" / "b.py").stat()
    os.utime(package / "sub" / "b.py", ns=(stat.st_atime_ns, stat.st_mtime_ns + 1))
    touched = numba_cache_dir(package)
    (package / "a.py").write_text("A = 10\n")
    assert len({first, touched, numba_cache_dir(package)}) == 3


def test_importing_uavplan_sets_the_cache_unless_the_user_chose_one(tmp_path: Path) -> None:
    program = "import os, uavplan; print(os.environ['NUMBA_CACHE_DIR'])"
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    chosen = subprocess.run([sys.executable, "-c", program], env=env, capture_output=True,
                            text=True, check=True).stdout.strip()
    import uavplan

    assert chosen == str(numba_cache_dir(Path(uavplan.__file__).parent))
    mine = subprocess.run([sys.executable, "-c", program],
                          env=env | {"NUMBA_CACHE_DIR": str(tmp_path)}, capture_output=True,
                          text=True, check=True).stdout.strip()
    assert mine == str(tmp_path)
