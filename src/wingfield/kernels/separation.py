"""Separation in large swarms: the closest approach within a step, searched on a cell grid.

The compiled twin of the metrics' separation (:func:`wingfield.metrics.step_separation`)
where a swarm is too large for every pair: each UAV is checked against the later UAVs
within its 3 x 3 cells of a grid of the step's start positions (cells wide enough that
every approach closer than ``CLOSEST_EXACT`` protected radii is found) and against every
obstacle. Pairs closer than their protected radius are recorded (``partners``), and each
UAV's closest ratio (distance over the pair's protected radius).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import prange
from numpy.typing import NDArray

from wingfield.geometry import FloatArray
from wingfield.kernels.arithmetic import kernel
from wingfield.kernels.geometry import segment_distance

__all__ = [
    "CLOSEST_EXACT",
    "PARTNERS",
    "SeparationCheck",
    "separation_block",
    "separation_only",
]

IntArray = NDArray[np.int64]
BoolArray = NDArray[np.bool_]

#: Partners recorded per UAV per step (more are counted).
PARTNERS = 8
#: The closest ratio is exact below this many protected radii.
CLOSEST_EXACT = 1.5
#: UAVs per block of the separation check's parallel loop.
SCAN_BLOCK = 256


class SeparationCheck(NamedTuple):
    """The separation check of one step, from ``previous`` to ``current``.

    Attributes
    ----------
    enabled : bool
        Whether to check at all.
    previous_position, current_position : ndarray, shape (U, 2)
        The UAVs at the step's start and end [m].
    previous_active : ndarray of bool, shape (U,)
        Those that flew the step.
    previous_obstacles, current_obstacles : ndarray, shape (M, 2)
        The obstacles at its start and end [m].
    cell_start, order, origin_x, origin_y, cell_size, columns, rows
        The :class:`~wingfield.kernels.neighbours.CellGrid` of the previous positions.
    partners : ndarray of int64, shape (U, PARTNERS)
        Filled with the bodies (UAVs first, then obstacles) closer than the pair's radius.
    partner_count : ndarray of int64, shape (U,)
        How many there were.
    closest_ratio : ndarray, shape (U,)
        Each UAV's closest approach over the pair's radius (inf: nothing near enough).
    """

    enabled: bool
    previous_position: FloatArray
    current_position: FloatArray
    previous_active: BoolArray
    previous_obstacles: FloatArray
    current_obstacles: FloatArray
    cell_start: IntArray
    order: IntArray
    origin_x: float
    origin_y: float
    cell_size: float
    columns: int
    rows: int
    partners: IntArray
    partner_count: IntArray
    closest_ratio: FloatArray


@kernel()
def separation_block(
    block: tuple[int, int],
    check: SeparationCheck,
    agent_radius: FloatArray,
    obstacle_radius: FloatArray,
) -> None:
    """For each UAV of ``block = (first, last)`` that flew the step: its closest
    approach, within the step, to every later UAV in its cells and every obstacle; pairs
    closer than their protected radius go to ``check.partners``. (The arrays are taken out
    of ``check`` once: a tuple of arrays taken apart in the loop costs atomic reference
    counts, shared by the threads.)"""
    previous = check.previous_position
    current = check.current_position
    previous_active = check.previous_active
    previous_obstacles = check.previous_obstacles
    current_obstacles = check.current_obstacles
    cell_start = check.cell_start
    order = check.order
    partners = check.partners
    partner_count = check.partner_count
    closest_ratio = check.closest_ratio
    columns = check.columns
    rows = check.rows
    count = previous.shape[0]
    for agent in range(block[0], block[1]):
        partner_count[agent] = 0
        closest_ratio[agent] = np.inf
        if not previous_active[agent]:
            continue
        found = 0
        best = np.inf
        start_x = previous[agent, 0]
        start_y = previous[agent, 1]
        end_x = current[agent, 0]
        end_y = current[agent, 1]
        column = min(columns - 1, max(0, int((start_x - check.origin_x) / check.cell_size)))
        row = min(rows - 1, max(0, int((start_y - check.origin_y) / check.cell_size)))
        for near_row in range(max(0, row - 1), min(rows, row + 2)):
            low = near_row * columns + max(0, column - 1)
            high = near_row * columns + min(columns, column + 2)
            for slot in range(cell_start[low], cell_start[high]):
                other = order[slot]
                if other <= agent:
                    continue
                distance = segment_distance(
                    start_x - previous[other, 0],
                    start_y - previous[other, 1],
                    end_x - current[other, 0],
                    end_y - current[other, 1],
                )
                radius = max(agent_radius[agent], agent_radius[other])
                best = min(best, distance / radius)
                if distance < radius:
                    if found < partners.shape[1]:
                        partners[agent, found] = other
                    found += 1
        for obstacle in range(previous_obstacles.shape[0]):
            distance = segment_distance(
                start_x - previous_obstacles[obstacle, 0],
                start_y - previous_obstacles[obstacle, 1],
                end_x - current_obstacles[obstacle, 0],
                end_y - current_obstacles[obstacle, 1],
            )
            best = min(best, distance / obstacle_radius[obstacle])
            if distance < obstacle_radius[obstacle]:
                if found < partners.shape[1]:
                    partners[agent, found] = count + obstacle
                found += 1
        partner_count[agent] = found
        closest_ratio[agent] = best


@kernel(parallel=True)
def separation_only(
    check: SeparationCheck, agent_radius: FloatArray, obstacle_radius: FloatArray
) -> None:
    """:func:`separation_block` of every UAV that flew the step, in parallel."""
    count = check.previous_position.shape[0]
    blocks = (count + SCAN_BLOCK - 1) // SCAN_BLOCK
    for block in prange(blocks):
        first = block * SCAN_BLOCK
        separation_block(
            (first, min(count, first + SCAN_BLOCK)), check, agent_radius, obstacle_radius
        )
