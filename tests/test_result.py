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
