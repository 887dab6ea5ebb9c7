"""Experiments: aggregation and statistics on hand-made rows, compare and reproduce end to end."""

from __future__ import annotations

import json
import math
import os

import pytest

from conftest import make_scenario
from uavplan.experiments.compare import compare, gap
from uavplan.experiments.reproduce import ReproduceConfig, reproduce
from uavplan.experiments.runs import ERROR, RunSpec, run_many, run_one
from uavplan.experiments.statistics import paired_tests, summarize
from uavplan.experiments.tables import table_csv, table_markdown


def _row(planner: str, seed: int, threat: float, fuel: float, scenario: str = "s",
         status: str = "success", gap: float | None = None) -> dict:
    return {"planner": planner, "seed": seed, "scenario": scenario, "status": status,
            "metrics": {"threat_cost": threat, "fuel_cost": fuel, "total_cost": threat + fuel,
                        "total_turn_deg": 90.0},
            "stats": {"frame": "aligned", "plan_time_s": 0.5}, "gap_to_optimal": gap}


def test_summary_mean_and_sample_std_by_hand() -> None:
    rows = [_row("a", 0, 1.0, 10.0, gap=0.10), _row("a", 1, 2.0, 11.0, gap=0.30),
            _row("a", 2, 3.0, 12.0, gap=0.20), _row("a", 3, 9.0, 9.0, status="not_found")]
    (summary,) = summarize(rows)
    assert (summary.runs, summary.successes) == (4, 3)
    # threat costs 1, 2, 3: mean 2, sample std √(((1−2)² + 0 + (3−2)²) / 2) = 1
    assert summary.mean["threat_cost"] == 2.0 and summary.std["threat_cost"] == 1.0
    assert summary.mean["total_cost"] == 13.0 and summary.std["total_cost"] == 2.0
    assert summary.median_gap == pytest.approx(0.20)
    text = table_markdown([summary], [])
    assert "2.000 ± 1.000" in text and "20.00%" in text
    assert table_csv([summary]).splitlines()[1].startswith("s,a,aligned,4,3,2.0,1.0")
    assert summary.mean["total_turn_deg"] == 90.0 and summary.std["total_turn_deg"] == 0.0


def test_wilcoxon_on_paired_seeds_by_hand() -> None:
    # b is worse on all six paired seeds: the exact two-sided p is 2 / 2⁶ = 0.03125.
    rows = [_row("a", s, 1.0, 10.0 + s) for s in range(6)]
    rows += [_row("b", s, 2.0 + 0.1 * s, 10.0 + s) for s in range(6)]
    rows += [_row("b", 9, 0.0, 0.0)]  # unpaired seed: left out
    (test,) = paired_tests(rows)
    assert (test.first, test.second, test.pairs) == ("a", "b", 6)
    assert test.p_value == pytest.approx(0.03125)
    assert test.median_difference == pytest.approx(-1.25)


def test_a_setting_on_two_frames_is_two_settings_in_the_tests() -> None:
    """``a`` on the map lattice and on the aligned one are two rows of the summary and two
    names in the tests (they were one, each seed's value overwriting the other's); ``b`` on
    one frame keeps its plain name."""
    on_map = [_row("a", s, 1.0, 10.0 + s) | {"params": {"frame": "map"},
                                                 "stats": {"frame": "map"}} for s in range(6)]
    aligned = [_row("a", s, 2.0 + 0.1 * s, 10.0 + s) for s in range(6)]
    other = [_row("b", s, 2.0 + 0.1 * s, 10.0 + s) for s in range(6)]
    assert len(summarize(on_map + aligned + other)) == 3
    tests = {(t.first, t.second): t for t in paired_tests(on_map + aligned + other)}
    assert set(tests) == {("a [aligned]", "a [map]"), ("a [aligned]", "b"), ("a [map]", "b")}
    assert tests[("a [map]", "b")].median_difference == pytest.approx(-1.25)
    assert tests[("a [map]", "b")].p_value == pytest.approx(0.03125)
    assert tests[("a [aligned]", "b")].p_value == 1.0


def test_a_frame_set_to_the_planners_own_is_its_own_setting_in_the_tests() -> None:
    """``a`` with no parameters and ``a`` with frame aligned plan one lattice but are two
    summary rows: two names in the tests too."""
    plain = [_row("a", s, 1.0, 10.0 + s) for s in range(6)]
    framed = [_row("a", s, 2.0 + 0.1 * s, 10.0 + s) | {"params": {"frame": "aligned"}}
              for s in range(6)]
    assert len(summarize(plain + framed)) == 2
    (test,) = paired_tests(plain + framed)
    assert (test.first, test.second, test.pairs) == (
        'a [aligned, {"frame": "aligned"}]', "a [aligned, {}]", 6)
    assert test.p_value == pytest.approx(0.03125)


def test_identical_planners_have_p_one() -> None:
    rows = [_row(p, s, 1.0, 2.0) for p in ("a", "b") for s in range(5)]
    assert paired_tests(rows)[0].p_value == 1.0


def test_compare_gives_each_run_its_gap_to_the_optimum(tmp_path) -> None:
    path = tmp_path / "s.json"
    data = make_scenario().model_dump(mode="json", exclude_none=True)
    path.write_text(json.dumps(data))
    rows = compare([str(path)], [("aco-apf", {"iterations": 30, "ants": 10}), ("optimal", {})],
                   range(3), workers=2)
    optimum = [r for r in rows if r["planner"] == "optimal"]
    colony = [r for r in rows if r["planner"] == "aco-apf"]
    assert len(optimum) == 1 and len(colony) == 3
    best = optimum[0]["metrics"]["total_cost"]
    for row in colony:
        assert row["gap_to_optimal"] == pytest.approx(row["metrics"]["total_cost"] / best - 1)
        assert row["gap_to_optimal"] >= -1e-12
    assert [r["seed"] for r in colony] == [0, 1, 2]


def test_reproduce_end_to_end_with_a_tiny_budget(tmp_path) -> None:
    config = ReproduceConfig(seeds=2, iterations=20, snapshots=(10, 20), workers=2)
    rows = reproduce(tmp_path, config)
    names = {p.name for p in tmp_path.iterdir()}
    assert {"table1.md", "table1.csv", "table.md", "table.csv", "rows.jsonl"} <= names
    assert {f"convergence-set{i}.png" for i in (1, 2, 3)} <= names
    assert {f"paths-set{i}-{k}-{a}.png" for i in (1, 2, 3) for k in ("mixed", "mobile")
            for a in ("aco", "aco-apf")} <= names
    assert len(rows) == 6 * 2 * 2 + 12  # colony runs, then one optimum per scenario and frame
    table = (tmp_path / "table1.md").read_text()
    assert table.count("| ACO + APF |") == 6 and "30.02" in table  # the paper's value beside
    assert sum(1 for _ in (tmp_path / "rows.jsonl").open()) == len(rows)
    assert all(not math.isnan(r["metrics"]["total_cost"]) for r in rows if r["metrics"])


def _scenario_file(tmp_path, name: str = "s.json", **changes) -> str:
    path = tmp_path / name
    path.write_text(json.dumps(make_scenario(**changes).model_dump(mode="json",
                                                                   exclude_none=True)))
    return str(path)


def test_a_guard_trip_inside_compare_keeps_the_other_rows(tmp_path) -> None:
    # the optimum's own state cap stops it inside a worker process: its row says so (with the
    # bound it proved), and the colony rows (and their table) survive
    file = _scenario_file(tmp_path)
    rows = compare([file], [("aco-apf", {"iterations": 20, "ants": 8}),
                            ("optimal", {"max_states": 10})], range(2), workers=2)
    colony = [r for r in rows if r["planner"] == "aco-apf"]
    (optimum,) = [r for r in rows if r["planner"] == "optimal"]
    assert [r["status"] for r in colony] == ["success", "success"]
    assert optimum["status"] == "memory_limit" and "max_states" in optimum["message"]
    assert optimum["stats"]["bound"] > 0
    assert optimum["params"]["max_states"] == 10  # the per-planner setting reached it
    assert all(r["gap_to_optimal"] is None for r in rows)
    assert "| aco-apf |" in table_markdown(summarize(rows), paired_tests(rows))


def test_optimal_alone_and_its_own_parameters(tmp_path) -> None:
    file = _scenario_file(tmp_path)
    (alone,) = compare([file], [("optimal", {"frame": "map"})], range(3), workers=1)
    assert alone["status"] == "success" and alone["stats"]["frame"] == "map"
    assert alone["gap_to_optimal"] == 0.0
    rows = compare([file], [("aco-apf", {"iterations": 10, "ants": 6}),
                            ("optimal", {"time_resolution": 0.05})], range(1), workers=1)
    (optimum,) = [r for r in rows if r["planner"] == "optimal"]
    assert optimum["params"]["time_resolution"] == 0.05  # not the frame alone
    assert optimum["stats"]["frame"] == rows[0]["stats"]["frame"]


def test_gap_by_hand_including_a_zero_cost_optimum() -> None:
    assert gap(3.0, 2.0) == pytest.approx(0.5)
    assert gap(0.0, 0.0) == 0.0
    assert gap(1.0, 0.0) is None


def test_zero_fuel_weight_comparison_has_defined_gaps(tmp_path) -> None:
    # no threats and w_F = 0: every path costs 0, so every successful run's gap is 0
    file = _scenario_file(tmp_path, costs={"fuel_weight": 0.0}, static_threats=[],
                          mobile_threats=[])
    rows = compare([file], [("astar", {}), ("optimal", {})], range(1), workers=1)
    assert [r["status"] for r in rows] == ["success", "success"]
    assert [r["gap_to_optimal"] for r in rows] == [0.0, 0.0]


def _crash_on_seed_one(spec: RunSpec) -> dict:
    """A task whose process dies on seed 1 (as one killed by the kernel would)."""
    if spec.seed == 1:
        os._exit(3)
    return run_one(spec)


def test_a_worker_that_dies_costs_only_its_own_row(tmp_path) -> None:
    file = _scenario_file(tmp_path)
    specs = [RunSpec(file, "astar", (), seed) for seed in range(4)]
    rows = run_many(specs, workers=2, task=_crash_on_seed_one)
    assert [r["seed"] for r in rows] == [0, 1, 2, 3]
    assert [r["status"] for r in rows] == ["success", ERROR, "success", "success"]
    assert "died" in rows[1]["message"]


def test_rows_are_grouped_by_file_and_by_parameters(tmp_path) -> None:
    rows = [_row("aco", s, 1.0, 10.0) | {"params": {"elitist": 0}, "scenario_file": "a.yaml"}
            for s in range(3)]
    rows += [_row("aco", s, 2.0, 10.0) | {"params": {"elitist": 1}, "scenario_file": "a.yaml"}
             for s in range(3)]
    rows += [_row("aco", s, 5.0, 10.0) | {"params": {"elitist": 0}, "scenario_file": "b.yaml"}
             for s in range(3)]
    summaries = summarize(rows)
    assert [(s.scenario_label, s.label, s.runs) for s in summaries] == [
        ("s (a.yaml)", "aco (elitist=0)", 3), ("s (a.yaml)", "aco (elitist=1)", 3),
        ("s (b.yaml)", "aco (elitist=0)", 3)]
    assert [s.mean["threat_cost"] for s in summaries] == [1.0, 2.0, 5.0]
    (test,) = paired_tests(rows)
    assert (test.scenario, test.first, test.second) == ("s (a.yaml)", "aco (elitist=0)",
                                                        "aco (elitist=1)")


def test_files_that_share_a_name_are_kept_apart(tmp_path) -> None:
    first = _scenario_file(tmp_path, "a.json")
    second = _scenario_file(tmp_path, "b.json", goal=[9.0, 2.0])  # same name, another goal
    rows = compare([first, second], [("astar", {}), ("optimal", {})], range(1), workers=1)
    optimum = {r["scenario_file"]: r["metrics"]["total_cost"] for r in rows
               if r["planner"] == "optimal"}
    assert len(optimum) == 2 and optimum[first] != optimum[second]
    for row in (r for r in rows if r["planner"] == "astar"):
        assert row["gap_to_optimal"] == pytest.approx(
            row["metrics"]["total_cost"] / optimum[row["scenario_file"]] - 1)
    labels = [s.scenario_label for s in summarize(rows)]
    assert sorted(labels) == sorted([f"tiny ({first})", f"tiny ({second})"] * 2)
