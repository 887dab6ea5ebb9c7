"""How the hot compiled functions are compiled.

numba's runtime counts references to every array a compiled function is handed, with atomic
increments and decrements on each call; for a function called once per ant-step with a
walk's worth of arrays (a lattice, a threat table, a threat index) that bookkeeping costs
more than the step itself (about 150 ns per call on the colony's walk). A function that
allocates nothing, and only reads and writes arrays its caller owns, needs none of it:
:func:`step_kernel` compiles it without the runtime.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from numba import njit

__all__ = ["step_kernel"]


def step_kernel(function: Callable[..., Any] | None = None, *, inline: str = "never"
                ) -> Any:
    """``@njit`` (cached, GIL released) without numba's reference counting, for functions
    that allocate no array; ``inline="always"`` inlines it into its callers' IR."""
    decorate = njit(cache=True, nogil=True, inline=inline, _nrt=False)
    return decorate if function is None else decorate(function)
