"""The lattice memory model (grid.NODE_BYTES per node) against measured peak RSS.

Each planner runs at its defaults (one iteration for the colonies) in a fresh process on
square map-frame lattices of increasing size; the peak RSS beyond the warmed-up interpreter,
per lattice node, is set beside the model's bytes per node.

    .venv/bin/python benchmarks/bench_memory_model.py [--sides 1000 1500 2000]

Writes benchmarks/results/memory_model.md.
"""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

from _machine import bench_parser, machine_description
from uavplan.world.lattice.grid import NODE_BYTES

RESULTS = Path(__file__).parent / "results" / "memory_model.md"

_CHILD = textwrap.dedent("""
    import sys
    from uavplan.world.lattice import build_lattice
    from uavplan.world.lattice.grid import goal_distance_field
    from uavplan.planners import get_planner
    from uavplan.model.scenario import scenario_from_dict
    from uavplan.world.core import Problem

    def scenario(side):
        return scenario_from_dict({
            "name": "m", "map": {"xmin": 0, "xmax": side, "ymin": 0, "ymax": side},
            "start": [1.0, 1.0], "goal": [side - 1.0, side - 1.5],
            "grid": {"resolution": 1.0, "frame": "map"},
            "static_threats": [{"center": [side / 2, side / 2], "radius": side / 10}]})

    what, side = sys.argv[1], int(sys.argv[2])
    if what == "lattice + field":
        def run(s):
            goal_distance_field(build_lattice(s))
    else:
        params = {"iterations": 1, "frame": "map"} if what.startswith("aco") else {}
        planner = get_planner(what, **params)
        def run(s):
            planner.plan(Problem.from_scenario(s), seed=1)
    def status(field):
        with open("/proc/self/status") as lines:
            return next(int(line.split()[1]) * 1024 for line in lines if line.startswith(field))

    run(scenario(20))
    with open("/proc/self/clear_refs", "w") as refs:  # reset the peak (VmHWM) set by compiling
        refs.write("5")
    base = status("VmRSS:")
    run(scenario(side))
    print((status("VmHWM:") - base) / side**2)
""")

SUBJECTS = ("lattice + field", "aco", "aco-apf", "astar")


def measure(what: str, side: int) -> float:
    """Peak RSS growth per lattice node of one run in a fresh process."""
    done = subprocess.run([sys.executable, "-c", _CHILD, what, str(side)], capture_output=True,
                          text=True, check=True)
    return float(done.stdout)


def main() -> None:
    parser = bench_parser(__doc__)
    parser.add_argument("--sides", type=int, nargs="+", default=[1000, 1500, 2000])
    args = parser.parse_args()
    rows = []
    for side in args.sides:
        for what in SUBJECTS:
            per_node = measure(what, side)
            rows.append(f"| {what} | {side}² = {side * side:,} | {per_node:.0f} | "
                        f"{NODE_BYTES / per_node:.2f} |")
            print(rows[-1], flush=True)
    load = ", ".join(f"{x:.2f}" for x in os.getloadavg())
    RESULTS.write_text("\n".join([
        "# Memory model of the lattice planners",
        "",
        f"Machine: {machine_description()}. Load average before writing: {load}.",
        "",
        f"The guard in `grid.py` refuses a lattice whose nodes × NODE_BYTES ({NODE_BYTES} "
        "bytes) exceed the memory budget. Measured: peak RSS growth of one run (the colonies "
        "at their defaults for one iteration, on the map frame) beyond a warmed-up process, "
        "per lattice node. The model should be within 1.5× of the colony (the test "
        "`tests/test_hostile.py` checks aco at 10⁶ nodes); for astar it is conservative.",
        "",
        "| run | nodes | measured bytes/node | model / measured |",
        "|---|---|---|---|",
        *rows,
        "",
    ]))


if __name__ == "__main__":
    main()
