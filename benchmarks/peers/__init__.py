"""Peer planners run side by side with uavplan's in the benchmarks (each with its licence)."""
