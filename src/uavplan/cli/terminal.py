"""What the commands show on the terminal while they work: a progress bar on stderr, and
warnings as one line each."""

from __future__ import annotations

import sys
import warnings
from collections.abc import Callable, Iterator
from contextlib import contextmanager

import click

from uavplan.errors import printable
from uavplan.model.files import standard_output

__all__ = ["Advance", "echo", "progress", "warnings_as_lines"]

def echo(text: str, err: bool = False, nl: bool = True) -> None:
    """Print ``text`` (which may hold names from input files) with its control characters
    but newlines escaped, so that no input can send escape sequences to the terminal."""
    click.echo(printable(text, keep="\n"), None if err else standard_output(), nl, err)


#: ``advance(done, total)``: move a progress bar to ``done`` of ``total``.
Advance = Callable[[int, int], None]


@contextmanager
def progress(label: str, enabled: bool = True) -> Iterator[Advance | None]:
    """A progress bar on stderr when it is a terminal: yields ``advance(done, total)``, or
    None when there is no bar (stderr redirected, or ``enabled`` false), so that logs and
    pipes get no control characters."""
    if not (enabled and sys.stderr.isatty()):
        yield None
        return
    with click.progressbar(length=1, file=sys.stderr, label=label, show_eta=True,
                           show_pos=True) as bar:
        def advance(done: int, total: int) -> None:
            bar.length = max(total, 1)
            bar.update(max(0, done - bar.pos))

        yield advance


@contextmanager
def warnings_as_lines() -> Iterator[None]:
    """Show the warnings raised inside the block as one line each on stderr, without the
    source line Python would print."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", UserWarning)
        try:
            yield
        finally:
            for warning in caught:
                echo(f"uavplan: warning: {warning.message}", err=True)
