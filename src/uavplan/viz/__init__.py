"""Figures, animations and viewers of a world and a path (:mod:`.plot`, :mod:`.animate`,
:mod:`.view3d`), each read from a result and never re-planned."""

from __future__ import annotations

import importlib
from pathlib import Path as FilePath
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from collections.abc import Sequence

    from uavplan.viz.flights import Flight
    from uavplan.world.core import World

__all__ = ["VIEWERS", "write_view"]

#: The self-contained HTML viewer of a path of each dimension: the animated plan view in 2-D,
#: the plotly scene (the ``[viz]`` extra) in 3-D.
VIEWERS = {2: "uavplan.viz.animate:write_viewer", 3: "uavplan.viz.view3d:write_viewer3d"}
#: The viewer's file suffixes (``-``, standard output, takes any).
VIEW_SUFFIXES = (".html", ".htm")


def write_view(world: World, flights: Sequence[Flight], file: FilePath, title: str = ""
               ) -> FilePath:
    """Write the viewer :data:`VIEWERS` names for the flights' dimension to ``file``: an
    HTML page, so a file of another suffix is refused."""
    from uavplan.errors import OutputError
    from uavplan.model.files import STDOUT

    if str(file) != STDOUT and file.suffix.lower() not in VIEW_SUFFIXES:
        raise OutputError(str(file), "", "the viewer is an HTML page: give a file ending in "
                          ".html, or - for standard output", file.suffix or file.name)
    module, name = VIEWERS[flights[0].path.dims].split(":")
    return getattr(importlib.import_module(module), name)(world, flights, file, title)
