"""The static world a scenario describes: frames (:mod:`.geometry`), threat motion
(:mod:`.threats`), the potential field (:mod:`.potential`), the planning lattices
(:mod:`.lattice`), what is free (:mod:`.validity`), the :class:`World` that builds them
once and hands them down, and the :class:`Problem` of one :class:`Query` in it
(:mod:`.core`)."""

from uavplan.world.core import Problem, Query, World

__all__ = ["Problem", "Query", "World"]
