"""The ant colony: one engine (:mod:`.engine`), the paper's two planners on it (:mod:`.aco`:
``aco`` and ``aco-apf``) and their compiled kernels (:mod:`.kernels`, private to the colony)."""

from uavplan.planners.colony.aco import ACO, ACOAPF, ACOAPFParams
from uavplan.planners.colony.engine import (
    PAPER_PRESET,
    ACOParams,
    PheromoneMap,
    transfer_pheromone,
)

__all__ = ["ACO", "ACOAPF", "PAPER_PRESET", "ACOAPFParams", "ACOParams", "PheromoneMap",
           "transfer_pheromone"]
