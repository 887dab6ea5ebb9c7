"""A Path holds one finite time per waypoint, never decreasing."""

from __future__ import annotations

import re

import numpy as np
import pytest

from uavplan.evaluation.evaluate import PathError
from uavplan.result import Path

WAYPOINTS = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]])


@pytest.mark.parametrize(("times", "expected"), [
    ([0.0, 1.0], "times: need one time per waypoint (3)"),
    ([0.0, np.nan, 2.0], "times[1]: must be a finite number of seconds"),
    ([0.0, 1.0, np.inf], "times[2]: must be a finite number of seconds"),
    ([0.0, 2.0, 1.0], "times[2]: is before times[1] = 2"),
    (["a", "b", "c"], "times: must be numbers of seconds"),
])
def test_bad_times_are_refused_naming_the_first_bad_one(times, expected) -> None:
    with pytest.raises(PathError, match=re.escape(expected)):
        Path(WAYPOINTS, np.array(times))


def test_equal_times_are_allowed() -> None:
    path = Path(WAYPOINTS, np.array([0.0, 1.0, 1.0]))
    assert path.to_dict()["times"] == [0.0, 1.0, 1.0]


def test_paths_and_results_compare_by_value() -> None:
    """``==`` on a Path compares its arrays value for value (it raised 'truth value of an
    array is ambiguous'), so a Result read back from its JSON equals the one written."""
    from uavplan import bundled_scenario
    from uavplan.errors import ScenarioError
    from uavplan.model.scenario import load_scenario
    from uavplan.planners import get_planner
    from uavplan.result import Result
    from uavplan.world.core import Problem

    path = Path(np.array([[0.0, 0.0], [1.0, 0.0]]), np.array([0.0, 1.0]))
    assert path == Path(path.waypoints.copy(), path.times.copy())
    assert path != Path(path.waypoints, np.array([0.0, 2.0]))
    assert path != Path(np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 0.0]]), np.zeros(3))
    with pytest.raises(TypeError, match="unhashable"):
        hash(path)
    result = get_planner("astar").plan(Problem.from_scenario(
        load_scenario(bundled_scenario("paper-set1-mixed"))))
    again = Result.from_dict(result.to_dict())
    assert again == result and again.path == result.path
    row = {**result.to_dict(), "status": "error"}
    with pytest.raises(ScenarioError, match=r"^result: status: must be one of success, .*a row "
                                            r"with status error records a run that raised"):
        Result.from_dict(row)
