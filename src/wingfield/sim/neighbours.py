"""Neighbour search for the numpy engine: the bodies within a cutoff, from a k-d tree.

:class:`TreeNeighbours` lets each flying UAV consider only the bodies within ``cutoff``
of it (scipy's ``cKDTree``), as the compiled engine does with its cell grid and neighbour
ranges; the law is the same, evaluated on fewer bodies. It is the numpy engine the
benchmarks compare the compiled one with.
"""

from __future__ import annotations

import numpy as np

from wingfield.geometry import BoolArray, FloatArray
from wingfield.sim.world import IntArray

__all__ = ["TreeNeighbours"]


class TreeNeighbours:
    """The bodies within ``cutoff`` [m] of each UAV (every run searched on its own).

    Parameters
    ----------
    cutoff : float
        [m], positive.
    """

    def __init__(self, cutoff: float) -> None:
        if not (np.isfinite(cutoff) and cutoff > 0.0):
            raise ValueError(f"cutoff must be positive and finite, got {cutoff!r}")
        self.cutoff = float(cutoff)

    def __call__(
        self, body_position: FloatArray, rows: IntArray, columns: IntArray
    ) -> tuple[IntArray, BoolArray]:
        """Indices ``(n, L)`` into each UAV's run of bodies, and which hold one."""
        from scipy.spatial import cKDTree

        found: list[list[int]] = [[] for _ in range(rows.size)]
        for run in np.unique(rows).tolist():
            mine = np.flatnonzero(rows == run)
            tree = cKDTree(body_position[run])
            near = tree.query_ball_point(
                body_position[run, columns[mine]], self.cutoff, return_sorted=True
            )
            for slot, bodies in zip(mine.tolist(), near, strict=True):
                found[slot] = bodies
        width = max((len(bodies) for bodies in found), default=0)
        indices = np.zeros((rows.size, max(width, 1)), dtype=np.int64)
        valid = np.zeros(indices.shape, dtype=bool)
        for slot, bodies in enumerate(found):
            indices[slot, : len(bodies)] = bodies
            valid[slot, : len(bodies)] = True
        return indices, valid
