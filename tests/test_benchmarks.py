"""The benchmark scripts' command lines: ``--help`` shows how to run one and runs nothing."""

from __future__ import annotations

import hashlib
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SCRIPTS = sorted((ROOT / "benchmarks").glob("bench_*.py"))


def _results_digest() -> str:
    """One digest of every committed results file's name and bytes."""
    digest = hashlib.blake2b()
    for file in sorted((ROOT / "benchmarks" / "results").iterdir()):
        digest.update(file.name.encode() + file.read_bytes())
    return digest.hexdigest()


@pytest.mark.parametrize("script", SCRIPTS, ids=[s.stem for s in SCRIPTS])
def test_help_describes_the_benchmark_and_writes_no_results(script: Path) -> None:
    """A benchmark that ignored its arguments ran in full on ``--help`` (minutes) and
    overwrote its committed results file."""
    before = _results_digest()
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    done = subprocess.run([sys.executable, str(script), "--help"], capture_output=True,
                          text=True, env=env, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith(f"usage: {script.name}")
    assert "benchmarks/results/" in done.stdout  # the docstring says what it writes
    assert _results_digest() == before
