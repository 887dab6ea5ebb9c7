"""Thread counts for the compiled kernels, set for one call and no longer."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

__all__ = ["numba_threads"]


@contextmanager
def numba_threads(count: int) -> Iterator[int]:
    """Run the block with ``count`` numba threads (0: every thread numba has,
    NUMBA_NUM_THREADS) and restore the previous count after it, so that a planner's
    ``threads`` parameter holds for its own run and not for the rest of the process.
    Yields the count in force."""
    import numba

    previous = numba.get_num_threads()
    chosen = count or numba.config.NUMBA_NUM_THREADS
    numba.set_num_threads(chosen)
    try:
        yield chosen
    finally:
        numba.set_num_threads(previous)
