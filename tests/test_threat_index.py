"""The threat index (planners/threat_index.py) that the colony's walk and the exact search
share: it lists every threat a move can meet, and leaving the others out changes no search."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import crowded_scenario
from uavplan.planners import get_planner
from uavplan.planners.exact import search as exact_search
from uavplan.planners.threat_index import build_threat_index, index_cell
from uavplan.world.core import Problem
from uavplan.world.lattice import build_lattice
from uavplan.world.threats import ThreatTable

#: Stats that hang on the clock (the search runs in chunks sized by its speed so far), which
#: differ between any two runs.
_TIMINGS = {"plan_time_s", "setup_time_s", "search_time_s", "compile_time_s",
            "peak_memory_mib", "chunks"}


def test_the_threat_index_lists_every_threat_within_reach() -> None:
    scenario = crowded_scenario()
    lattice = build_lattice(scenario)
    table = ThreatTable.from_scenario(scenario)
    step_dt = lattice.step_length
    index = build_threat_index(lattice.xy, lattice.step_length, step_dt, 0.0, 60.0, 0.1,
                               *table.arrays())
    assert index.slices > 1 and index.buckets > 1
    rng = np.random.default_rng(0)
    for node, clock in zip(rng.integers(0, lattice.size, 400), rng.uniform(0, 59, 400),
                           strict=True):
        lo, hi = index_cell(index.node_bucket, index.offsets, index.buckets, index.t0,
                            index.dt, index.slices, int(node), float(clock))
        listed = set(index.ids[lo:hi].tolist())
        # brute force: every threat that comes within its reach + one move of the node during
        # a move starting at `clock` (sampled finely) must be listed
        times = np.linspace(clock, clock + step_dt.max(), 20)
        reach = np.maximum(table.radii(times), table.params[:, 2] + 0.1)
        gap = np.linalg.norm(table.positions(times) - lattice.xy[node], axis=-1)
        near = np.flatnonzero((gap <= reach + lattice.step_length.max()).any(axis=0))
        assert set(near.tolist()) <= listed


def test_a_clock_outside_the_slices_gets_every_threat() -> None:
    scenario = crowded_scenario()
    lattice = build_lattice(scenario)
    table = ThreatTable.from_scenario(scenario)
    index = build_threat_index(lattice.xy, lattice.step_length, lattice.step_length, 0.0,
                               60.0, 0.1, *table.arrays())
    for clock in (-1.0, 1e6):
        lo, hi = index_cell(index.node_bucket, index.offsets, index.buckets, index.t0,
                            index.dt, index.slices, 0, clock)
        assert index.ids[lo:hi].tolist() == list(range(table.count))


@pytest.mark.parametrize(("track_knots", "changes"), [
    (3, {}),
    (400, {}),
    (3, {"uav": {"radius": 0.1, "can_hover": True}}),
    (3, {"altitude": {"min": 0.0, "max": 2.0, "resolution": 1.0}}),
    (3, {"start_time": 3.7, "time_model": "step"}),
])
def test_the_threat_index_never_changes_the_exact_search(track_knots, changes,
                                                         monkeypatch) -> None:
    """The same labels expanded in the same order: the same path bits, cost, bound and counts
    with the index as when every expansion looks at every threat (a 400-knot track, waits
    in place, a 3-D band)."""
    monkeypatch.setattr(exact_search, "INDEXED_THREATS", 1)
    problem = Problem.from_scenario(crowded_scenario(track_knots, **changes))
    runs = [get_planner("optimal", threat_index=on).plan(problem) for on in (True, False)]
    assert runs[0].ok
    with_index, without = ({key: value for key, value in run.to_dict().items()
                            if key not in ("stats", "params")} for run in runs)
    assert with_index == without
    stats = [{key: value for key, value in run.to_dict()["stats"].items()
              if key not in _TIMINGS} for run in runs]
    assert stats[0] == stats[1]
    assert stats[0]["expanded"] > 500


def test_the_exact_search_indexes_only_many_threats() -> None:
    few = Problem.from_scenario(crowded_scenario())
    assert few.threats.count < exact_search.INDEXED_THREATS
    assert get_planner("optimal").space_time_problem(few).spec.threat_index.slices == 0
    many = Problem.from_scenario(crowded_scenario(
        mobile_threats=[{"center": [1.0 + i % 28, 5.0 + i // 28], "velocity": [0.1, 0.0],
                         "radius": 0.5} for i in range(exact_search.INDEXED_THREATS)]))
    assert get_planner("optimal").space_time_problem(many).spec.threat_index.slices > 1
