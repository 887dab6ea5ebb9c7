"""What the lattice planners' compiled searches share (the colony's walk and the exact
searches): the core margin."""

from __future__ import annotations

__all__ = ["CORE_MARGIN"]

#: Planners keep this far clear of a core, so the evaluator accepts every move they allow.
CORE_MARGIN = 1e-9
