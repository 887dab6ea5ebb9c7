"""Stopping cleanly on Ctrl-C or SIGTERM.

The first SIGINT or SIGTERM raises :class:`Interrupted` in the main thread and ignores every
later one, so a second Ctrl-C cannot break the shutdown; a watchdog ends the process if the
shutdown itself takes longer than ``SHUTDOWN_GRACE_S``. Worker processes are started with
SIGINT ignored (they inherit it), so a Ctrl-C at a terminal, which reaches the whole process
group, is handled by the parent alone, which stops them.

The planners turn an interrupt into a ``cancelled`` result; :func:`check` raises again after
such a run, so a serial batch stops as a whole, not only its current run.
"""

from __future__ import annotations

import os
import signal
import sys
import threading
from collections.abc import Iterator
from contextlib import contextmanager, suppress
from types import FrameType
from typing import Any

__all__ = ["SHUTDOWN_GRACE_S", "Interrupted", "check", "children_ignore_interrupts",
           "exit_now", "install", "quiet_resource_tracker", "requested", "restore",
           "stop_children"]

#: Seconds the shutdown after an interrupt may take before the process is ended outright.
SHUTDOWN_GRACE_S = 4.0
_EXIT_CODES = {signal.SIGINT: 130, signal.SIGTERM: 143}
_received: list[int] = []
_previous: dict[int, Any] = {}


class Interrupted(KeyboardInterrupt):
    """Raised on SIGINT (exit code 130) or SIGTERM (143)."""

    def __init__(self, code: int = 130) -> None:
        super().__init__(code)
        self.code = code


def _handle(signum: int, frame: FrameType | None) -> None:
    for sig in _EXIT_CODES:
        signal.signal(sig, signal.SIG_IGN)
    code = _EXIT_CODES[signal.Signals(signum)]
    _received.append(code)
    watchdog = threading.Timer(SHUTDOWN_GRACE_S, os._exit, (code,))
    watchdog.daemon = True
    watchdog.start()
    raise Interrupted(code)


def install() -> None:
    """Handle SIGINT and SIGTERM as described above, until :func:`restore`."""
    _received.clear()
    if threading.current_thread() is threading.main_thread():
        for sig in _EXIT_CODES:
            _previous[sig] = signal.signal(sig, _handle)


def restore() -> None:
    """Put back the handlers :func:`install` replaced."""
    while _previous:
        sig, handler = _previous.popitem()
        signal.signal(sig, handler)


def requested() -> int | None:
    """The exit code of the interrupt received, or None."""
    return _received[0] if _received else None


def check() -> None:
    """Raise :class:`Interrupted` if an interrupt arrived (a planner may have absorbed it)."""
    code = requested()
    if code is not None:
        raise Interrupted(code)


@contextmanager
def children_ignore_interrupts() -> Iterator[None]:
    """Processes started inside this block ignore SIGINT (a disposition they inherit)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
        check()


def stop_children(timeout: float = 1.0) -> None:
    """Terminate this process's multiprocessing children, killing any that linger."""
    import multiprocessing

    children = multiprocessing.active_children()
    for child in children:
        child.terminate()
    for child in children:
        child.join(timeout)
        if child.is_alive():
            child.kill()
            child.join(timeout)


def quiet_resource_tracker() -> None:
    """Start multiprocessing's resource tracker without its leak warning: when workers are
    stopped in the middle of a task it frees what they held, correctly, but says so at exit."""
    from multiprocessing import resource_tracker

    option = "ignore::UserWarning:multiprocessing.resource_tracker"
    if option not in sys.warnoptions:
        sys.warnoptions.append(option)  # the tracker process is started with these options
    resource_tracker.ensure_running()


def exit_now(code: int) -> None:
    """End the process after an interrupt: flush the output, stop the children, and skip the
    interpreter's own shutdown, which can wait on library threads the interrupt cut short.

    From here on, cleanup that fails unraisably (in a finalizer) is not reported: a pool's
    thread can drop its queues while the resource tracker frees their semaphores, and their
    own finalizer then finds them gone, which printed a traceback after a clean stop."""
    for stream in (sys.stdout, sys.stderr):
        with suppress(OSError, ValueError):
            stream.flush()
    sys.unraisablehook = _ignore_unraisable
    stop_children()
    _stop_resource_tracker()
    os._exit(code)


def _ignore_unraisable(unraisable: Any) -> None:
    """An unraisable-exception hook that reports nothing (:func:`exit_now`)."""


def _stop_resource_tracker() -> None:
    """Close multiprocessing's resource tracker and wait for it to free what the stopped
    workers held, so that it does not outlive this process. (Python has no public call for
    this; the one ``multiprocessing`` itself uses is private.)"""
    from multiprocessing import resource_tracker

    stop = getattr(resource_tracker._resource_tracker, "_stop", None)
    if stop is not None:
        with suppress(OSError, ChildProcessError):
            stop()
