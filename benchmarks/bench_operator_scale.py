"""Operator scale on real terrain: SPSO's Christmas terrain (1045 × 879 pixels) read at 5 m
pixels, a 5.2 km × 4.4 km map, with a band 100 m deep above its highest ground, planned by
`optimal` and `aco-apf` (defaults) with 6 threats (SPSO's six cylinders, scaled to metres) and
with 50 (40 cylinders and 10 mobile threats with cores crossing the route).

    .venv/bin/python benchmarks/bench_operator_scale.py

Each (case, planner) runs in a fresh process after its kernels are loaded; *seconds* is the
`plan` call, *peak RSS* the process's whole peak resident memory (interpreter, libraries and
compiled kernels included). Goal (the issue): each plans in at most 30 s with at most 2 GiB.
Writes benchmarks/results/operator_scale.md.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

from _machine import bench_parser, write_results

ROOT = Path(__file__).resolve().parents[1]
RESULTS = Path(__file__).parent / "results" / "operator_scale.md"
TERRAIN = ROOT / "examples" / "spso" / "chrismas-terrain.npy"
PIXEL_M = 5.0
BAND = (310.0, 410.0)
GOAL_S, GOAL_GIB = 30.0, 2.0

_CHILD = textwrap.dedent("""
    import json, resource, sys, time
    import numpy as np
    from uavplan.model.scenario import scenario_from_dict
    from uavplan.planners import get_planner
    from uavplan.planners.base import prepare_planners
    from uavplan.world.core import Problem

    document, planner = json.loads(sys.argv[1]), sys.argv[2]
    prepare_planners([planner])
    problem = Problem.from_scenario(scenario_from_dict(document))
    tick = time.perf_counter()
    result = get_planner(planner).plan(problem, seed=1)
    seconds = time.perf_counter() - tick
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    lattice = result.stats.lattice
    print(json.dumps({"status": result.status.value, "seconds": seconds, "peak": peak,
                      "cost": None if result.metrics is None else result.metrics.total_cost,
                      "nodes": int(np.prod(lattice)) if lattice else None,
                      "message": result.message}))
""")

#: SPSO's six cylinders (CreateModel.m, in pixels) in its order.
SPSO_CYLINDERS = ((400, 500, 80), (600, 200, 70), (500, 350, 80), (350, 200, 70),
                  (700, 550, 70), (650, 750, 80))


def _base(name: str) -> dict:
    """The map, terrain, band and endpoints shared by both cases (z absolute, metres)."""
    return {
        "schema_version": 1, "name": name,
        "map": {"xmin": 0.0, "xmax": 1045 * PIXEL_M, "ymin": 0.0, "ymax": 879 * PIXEL_M},
        "start": [1000.0, 500.0, BAND[0] + 10.0], "goal": [4000.0, 4000.0, BAND[0] + 10.0],
        "uav": {"speed": 15.0, "radius": 5.0},
        "grid": {"resolution": 25.0, "frame": "aligned"},
        "altitude": {"min": BAND[0], "max": BAND[1], "resolution": 10.0},
        "terrain": {"file": str(TERRAIN), "cell_size": PIXEL_M, "clearance": 10.0},
    }


def six_threats() -> dict:
    """SPSO's six cylinders, scaled from pixels to metres."""
    document = _base("christmas-5m-6-threats")
    document["static_threats"] = [{"center": [x * PIXEL_M, y * PIXEL_M], "radius": r * PIXEL_M}
                                  for x, y, r in SPSO_CYLINDERS]
    return document


def fifty_threats() -> dict:
    """40 cylinders placed at random away from the endpoints and from each other, and 10
    mobile threats with cores crossing the straight route when the UAV passes."""
    import numpy as np

    rng = np.random.default_rng(5)
    document = _base("christmas-5m-50-threats")
    start, goal = np.array(document["start"][:2]), np.array(document["goal"][:2])
    statics: list[dict] = []
    while len(statics) < 40:
        center = rng.uniform([0.0, 0.0], [1045 * PIXEL_M, 879 * PIXEL_M])
        radius = float(rng.uniform(80.0, 250.0))
        clear = all(np.linalg.norm(center - p) > radius + 150.0 for p in (start, goal))
        apart = all(np.hypot(*(center - s["center"])) > radius + s["radius"] + 50.0
                    for s in statics)
        if clear and apart:
            statics.append({"center": center.round(1).tolist(), "radius": round(radius, 1)})
    document["static_threats"] = statics
    length = float(np.linalg.norm(goal - start))
    mobiles = []
    for k in range(10):
        s = (k + 1) / 11
        meet = start + s * (goal - start)
        t_meet = s * length / document["uav"]["speed"]
        direction = np.array([-(goal - start)[1], (goal - start)[0]]) / length
        speed = float(rng.uniform(5.0, 12.0)) * (1 if k % 2 else -1)
        mobiles.append({"center": (meet - direction * speed * t_meet).round(1).tolist(),
                        "velocity": (direction * speed).round(3).tolist(),
                        "radius": 300.0, "core_radius": 100.0})
    document["mobile_threats"] = mobiles
    return document


def main() -> None:
    bench_parser(__doc__).parse_args()
    environment = os.environ | {"PYTHONPATH": str(ROOT / "src")}
    rows = []
    for document in (six_threats(), fifty_threats()):
        for planner in ("optimal", "aco-apf"):
            done = subprocess.run([sys.executable, "-c", _CHILD, json.dumps(document), planner],
                                  capture_output=True, text=True, env=environment, check=True)
            run = json.loads(done.stdout.strip().splitlines()[-1])
            met = (run["status"] == "success" and run["seconds"] <= GOAL_S
                   and run["peak"] <= GOAL_GIB * 2**30)
            cost = "–" if run["cost"] is None else f"{run['cost']:.1f}"
            rows.append(f"| {document['name']} | {planner} | {run['nodes']:,} | {run['status']} | "
                        f"{cost} | {run['seconds']:.1f} | {run['peak'] / 2**30:.2f} | "
                        f"{'yes' if met else 'no'} |")
    write_results(RESULTS, "Operator scale on real terrain", [
        "`benchmarks/bench_operator_scale.py`: SPSO's Christmas terrain at 5 m pixels "
        f"(5225 m × 4395 m), band {BAND[0]:g}–{BAND[1]:g} m (100 m deep, above the highest "
        "ground, 296 m, with 10 m of clearance), lattice 25 m × 10 m, UAV at 15 m/s; one run "
        f"per planner in a fresh process, seed 1. Goal: ≤ {GOAL_S:g} s and ≤ {GOAL_GIB:g} GiB.",
        "",
        "| case | planner | lattice nodes | status | cost | seconds | peak RSS (GiB) | goal met |",
        "|---|---|---|---|---|---|---|---|",
        *rows,
    ])


if __name__ == "__main__":
    main()
