"""The machine a benchmark ran on, for its results file."""

from __future__ import annotations

import os
import platform
from importlib.metadata import version
from pathlib import Path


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


def write_results(file: Path, title: str, body: list[str], note: str = "") -> None:
    """Write (and print) a results file: ``# title``, the machine and the load average at the
    end of the run (then ``note``, when given), and ``body``."""
    load = ", ".join(f"{x:.2f}" for x in os.getloadavg())
    lines = [f"# {title}", "",
             f"Machine: {machine_description()}. Load average (1, 5, 15 min) at the end: "
             f"{load}.{' ' + note if note else ''}", "", *body]
    file.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
