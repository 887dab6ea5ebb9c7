"""The bounds of scenario generation, kept apart from the generators so that the command
line's options can state them without importing numpy or the scenario models."""

__all__ = ["MAX_COUNT", "MAX_GENERATED_MOBILE", "MAX_GENERATED_STATIC", "MAX_SIZE", "MIN_SIZE"]

#: Most random scenarios in one call, static and mobile threats asked of each, and the largest
#: map side (m): the bounds of ``uavplan generate`` and of a bench config's ``generate``. At
#: most a few dozen static threats fit on a map without overlap, and placing each costs 50
#: tries, so a larger count is only unbounded work.
MAX_COUNT = 100_000
MAX_GENERATED_STATIC = 1_000
MAX_GENERATED_MOBILE = 1_000
MAX_SIZE = 1e6
#: The smallest map side (m): the generators write coordinates and radii to 0.1 mm, so on a
#: smaller map the smallest threats (4 % of the side) would round to nothing.
MIN_SIZE = 0.01
