"""The machine a benchmark ran on, for its results file."""

from __future__ import annotations

import os
import platform
from importlib.metadata import version


def machine_description() -> str:
    """One line: CPU model, cores, OS, Python and the key library versions."""
    cpu = platform.processor() or "unknown CPU"
    try:
        with open("/proc/cpuinfo") as handle:
            for line in handle:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    libs = ", ".join(f"{name} {version(name)}" for name in ("numpy", "numba", "scipy"))
    return (f"{cpu}; {os.cpu_count()} cores; {platform.system()} {platform.release()}; "
            f"Python {platform.python_version()}; {libs}")
