"""The optional extras: without ``[population]`` (pymoo), ``[bench]`` (dask) and
``[viz]`` (plotly) uavplan still plans with aco, aco-apf, astar and optimal, evaluates and
draws plot.png; a feature whose extra is missing is one line naming ``pip install
'uavplan[EXTRA]'`` and exit code 2, and the population planners stay registered. A missing
package is simulated by ``sys.modules[name] = None`` in a fresh interpreter, which makes every
import of it fail."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
EXTRAS = ("pymoo", "dask", "distributed", "plotly")
PROGRAM = """
import contextlib, io, json, sys
blocked, commands = json.loads(sys.argv[1])
for name in blocked:
    sys.modules[name] = None
from uavplan.cli.main import main
from uavplan.planners import planner_names
runs = []
for arguments in commands:
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            main(arguments)
        except SystemExit as exc:
            code = exc.code
    runs.append([code, err.getvalue()])
print(json.dumps({"runs": runs, "planners": planner_names()}))
"""


def _without(blocked: tuple[str, ...], *commands: list[str], cwd: Path) -> dict:
    """Run ``commands`` (uavplan argument lists) in one fresh interpreter where importing any
    of ``blocked`` fails; each run's exit code and stderr, and the registered planners."""
    done = subprocess.run([sys.executable, "-c", PROGRAM, json.dumps([blocked, commands])],
                          capture_output=True, text=True, cwd=cwd, timeout=600, check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def test_the_core_plans_evaluates_and_draws_without_any_extra(tmp_path) -> None:
    out = str(tmp_path / "run")
    commands = [["plan", "paper-set2-mixed", "--planner", name, "--seed", "1",
                 "--iterations", "5"] for name in ("aco", "aco-apf")]
    commands += [["plan", "paper-set2-mixed", "--planner", name] for name in ("astar",)]
    commands += [["plan", "paper-set2-mixed", "--planner", "optimal", "--out", out],
                 ["evaluate", "paper-set2-mixed", f"{out}/path.csv"]]
    report = _without(EXTRAS, *commands, cwd=tmp_path)
    assert [code for code, _ in report["runs"]] == [0] * len(commands), report["runs"]
    assert (tmp_path / "run" / "plot.png").is_file()
    assert {"pso", "ga", "de", "fa", "cmaes"} <= set(report["planners"])


def _one_line_naming(run: list, extra: str) -> None:
    code, stderr = run
    assert code == 2, run
    assert len(stderr.strip().splitlines()) == 1 and "Traceback" not in stderr, stderr
    assert f"pip install 'uavplan[{extra}]'" in stderr, stderr


def test_a_missing_extra_is_one_line_naming_it(tmp_path) -> None:
    out = str(tmp_path / "run3d")
    report = _without(EXTRAS,
                      ["plan", "paper-set2-mixed", "--planner", "pso", "--iterations", "2"],
                      ["compare", "paper-set2-mixed", "--planners", "aco,ga", "--seeds", "1"],
                      ["plan", "paper-set1-mixed-3d", "--planner", "astar", "--out", out],
                      ["view", f"{out}/result.json", "-o", str(tmp_path / "view.html")],
                      ["bench", str(ROOT / "examples" / "batch.yaml"), "-o",
                       str(tmp_path / "rows.jsonl")],
                      cwd=tmp_path)
    pso, compare, plan3d, view, bench = report["runs"]
    _one_line_naming(pso, "population")
    _one_line_naming(compare, "population")
    assert plan3d[0] == 0
    _one_line_naming(view, "viz")
    _one_line_naming(bench, "bench")


def test_an_extra_that_does_not_import_is_one_line_naming_it(tmp_path) -> None:
    """A package of an extra that is there but does not have what uavplan imports (a pymoo
    older than the extra's pin, a dask without distributed: here empty packages first on the
    path) is refused as a missing one is, saying that its import failed."""
    for package in ("pymoo", "dask"):
        (tmp_path / package).mkdir()
        (tmp_path / package / "__init__.py").write_text("")
    report = _without((), ["plan", "paper-set2-mixed", "--planner", "pso", "--iterations", "2"],
                      ["bench", str(ROOT / "examples" / "batch.yaml"), "-o",
                       str(tmp_path / "rows.jsonl")], cwd=tmp_path)
    pso, bench = report["runs"]
    _one_line_naming(pso, "population")
    assert "needs pymoo, whose import failed (No module named 'pymoo." in pso[1], pso
    _one_line_naming(bench, "bench")
    assert "needs dask, whose import failed (No module named 'dask.distributed')" in bench[1]


def test_cmaes_names_the_extra_without_pymoo(tmp_path) -> None:
    report = _without(("pymoo",), ["plan", "paper-set2-mixed", "--planner", "cmaes"],
                      cwd=tmp_path)
    _one_line_naming(report["runs"][0], "population")


def test_prepare_skips_the_planners_of_a_missing_extra(tmp_path) -> None:
    report = _without(("pymoo",), ["prepare"], cwd=tmp_path)
    code, stderr = report["runs"][0]
    assert code == 0
    skipped = [line for line in stderr.splitlines() if "uavplan[population]" in line]
    assert len(skipped) == 5 and all(line.endswith("skipped") for line in skipped), stderr
