"""What the lattice planners' compiled searches share (the colony's walk and the exact
searches): the core margin, and the altitudes of nodes and points."""

from __future__ import annotations

import numpy as np

from uavplan.jit import step_kernel

__all__ = ["CORE_MARGIN", "node_height", "point_height"]

#: Planners keep this far clear of a core, so the evaluator accepts every move they allow.
CORE_MARGIN = 1e-9


@step_kernel(inline="always")
def node_height(node_z: np.ndarray, node: int) -> float:
    """Altitude of lattice ``node``: ``node_z[node]``, or 0 on a 2-D lattice (``node_z``
    empty)."""
    return node_z[node] if node_z.shape[0] else 0.0


@step_kernel(inline="always")
def point_height(point: np.ndarray) -> float:
    """z of a point [x, y] (0) or [x, y, z]."""
    return point[2] if point.shape[0] > 2 else 0.0
