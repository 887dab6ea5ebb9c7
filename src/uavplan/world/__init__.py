"""The static world a scenario describes: frames (:mod:`.geometry`), threat motion
(:mod:`.threats`), the potential field (:mod:`.potential`), the planning lattices
(:mod:`.lattice`), what is free (:mod:`.validity`), and the :class:`World` that builds them
once and hands them down (:mod:`.core`)."""

from uavplan.world.core import World

__all__ = ["World"]
