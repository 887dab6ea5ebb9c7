"""Library calls leave the process as they found it: no matplotlib backend or pyplot figure,
no numba thread count beyond the call, and the command line's help imports no planner."""

from __future__ import annotations

import subprocess
import sys

import numba
import yaml

from conftest import base_dict
from uavplan import load_scenario
from uavplan.planners import get_planner
from uavplan.world.core import Problem


def _run(script: str) -> str:
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          check=True, timeout=300)
    return done.stdout.strip()


def test_plotting_chooses_no_backend_and_keeps_no_pyplot_state(tmp_path) -> None:
    script = f"""
import sys
import matplotlib
from uavplan import bundled_scenario, load_scenario
from uavplan.viz.plot import plot_scenario, save_figure
from uavplan.world.core import World
before = matplotlib.rcParams._get("backend")
save_figure(plot_scenario(World.from_scenario(load_scenario(bundled_scenario("paper-set1-mixed")))),
            {str(tmp_path / "map.png")!r})
print("matplotlib.pyplot" in sys.modules, matplotlib.rcParams._get("backend") == before)
"""
    assert _run(script) == "False True"
    assert (tmp_path / "map.png").stat().st_size > 10_000


def test_the_help_imports_no_planner() -> None:
    script = """
import sys
from uavplan.cli.main import main
try:
    main(["--help"])
except SystemExit:
    pass
planners = ("uavplan.planners.base", "uavplan.planners.colony", "uavplan.planners.exact",
            "uavplan.planners.population")
print(any(name.split(".")[0] == "pymoo" or name.startswith(planners) for name in sys.modules))
"""
    assert _run(script).splitlines()[-1] == "False"


def test_a_planners_thread_count_holds_for_its_run_only(tmp_path) -> None:
    file = tmp_path / "tiny.yaml"
    file.write_text(yaml.safe_dump(base_dict()))
    scenario = load_scenario(file)
    during: list[int] = []
    before = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        get_planner("aco", iterations=2, ants=4, threads=0).plan(
            Problem.from_scenario(scenario), seed=0,
            callback=lambda info: during.append(numba.get_num_threads()))
        assert during and set(during) == {numba.config.NUMBA_NUM_THREADS}
        assert numba.get_num_threads() == 1
    finally:
        numba.set_num_threads(before)
