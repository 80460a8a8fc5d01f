"""Neighbour search for large swarms: a uniform cell grid, built and queried in numba.

Points are sorted into square cells of side at least the search radius (a counting
sort: ``O(N)`` to build), so every neighbour within the radius lies in the 3 x 3 block
of cells around a point. The grid is rebuilt every step. When the points are spread
far apart the cells are enlarged so that there are never more than about ``4 N`` of
them (memory stays ``O(N)`` whatever the spread).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import prange
from numpy.typing import ArrayLike, NDArray

from wingfield.geometry import FloatArray, as_vectors
from wingfield.kernels.arithmetic import kernel

__all__ = [
    "CellGrid",
    "NeighbourRanges",
    "build_cell_grid",
    "build_neighbour_ranges",
    "neighbour_pairs",
]

IntArray = NDArray[np.int64]


class CellGrid(NamedTuple):
    """Points sorted into square cells: the points of cell ``c`` are
    ``order[cell_start[c]:cell_start[c + 1]]``; the grid's lower-left corner
    ``(origin_x, origin_y)`` [m], its cell side ``cell_size`` [m], ``columns`` and ``rows``."""

    cell_start: IntArray
    order: IntArray
    origin_x: float
    origin_y: float
    cell_size: float
    columns: int
    rows: int


#: ``(order, ranges, row_start)``.
NeighbourRanges = tuple[IntArray, IntArray, IntArray]
#: Grid rows searched per point by :func:`build_neighbour_ranges`.
RANGE_ROWS = 3


@kernel()
def build_cell_grid(
    x: FloatArray, y: FloatArray, include: NDArray[np.bool_], cell_size: float
) -> CellGrid:
    """Sort the included points into cells of side at least ``cell_size``.

    Parameters
    ----------
    x, y : ndarray, shape (N,)
        Coordinates [m], finite.
    include : ndarray of bool, shape (N,)
        Which points go into the grid.
    cell_size : float
        Smallest cell side [m], positive: the largest radius the grid can answer.

    Returns
    -------
    cell_start : ndarray of int64, shape (cells + 1,)
        The points of cell ``c`` are ``order[cell_start[c]:cell_start[c + 1]]``.
    order : ndarray of int64, shape (included,)
    origin_x, origin_y, cell_size : float
        Lower-left corner of the grid and the cell side used [m].
    columns, rows : int
    """
    count = x.shape[0]
    low_x = np.inf
    low_y = np.inf
    high_x = -np.inf
    high_y = -np.inf
    included = 0
    for index in range(count):
        if include[index]:
            included += 1
            low_x = min(low_x, x[index])
            low_y = min(low_y, y[index])
            high_x = max(high_x, x[index])
            high_y = max(high_y, y[index])
    if included == 0:
        low_x = low_y = high_x = high_y = 0.0
    size = cell_size
    columns = int((high_x - low_x) / size) + 1
    rows = int((high_y - low_y) / size) + 1
    limit = 4 * included + 16
    while columns * rows > limit:
        size = size * max(1.01, math.sqrt(columns * rows / limit))
        columns = int((high_x - low_x) / size) + 1
        rows = int((high_y - low_y) / size) + 1
    cells = columns * rows
    cell_of = np.empty(count, dtype=np.int64)
    cell_start = np.zeros(cells + 1, dtype=np.int64)
    for index in range(count):
        if include[index]:
            column = min(columns - 1, int((x[index] - low_x) / size))
            row = min(rows - 1, int((y[index] - low_y) / size))
            cell = row * columns + column
            cell_of[index] = cell
            cell_start[cell + 1] += 1
    for cell in range(cells):
        cell_start[cell + 1] += cell_start[cell]
    fill = cell_start[:-1].copy()
    order = np.empty(included, dtype=np.int64)
    for index in range(count):
        if include[index]:
            cell = cell_of[index]
            order[fill[cell]] = index
            fill[cell] += 1
    return CellGrid(cell_start, order, low_x, low_y, size, columns, rows)


#: Cells with at most this many points are sorted by insertion (no allocation).
_INSERTION_SORT_UP_TO = 64


@kernel(inline=True)
def _first_slot(
    sorted_values: FloatArray, low: int, high: int, value: float, after_equal: bool
) -> int:
    """The first slot of ``low:high`` whose value is at least ``value`` (above it, with
    ``after_equal``): ``numpy.searchsorted`` ``left`` (``right``) plus ``low``, without the
    slice, and with selects instead of branches (the comparisons are unpredictable)."""
    base = low
    remaining = high - low
    if remaining <= 0:
        return low
    # the answer lies in base:base + remaining + 1 throughout
    while remaining > 1:
        half = remaining // 2
        probe = sorted_values[base + half - 1]
        below = probe <= value if after_equal else probe < value
        base = base + half if below else base
        remaining -= half
    probe = sorted_values[base]
    below = probe <= value if after_equal else probe < value
    return base + 1 if below else base


@kernel(parallel=True)
def build_neighbour_ranges(
    x: FloatArray, y: FloatArray, include: NDArray[np.bool_], radius: float
) -> NeighbourRanges:
    """For each included point, the sorted slots that can hold its neighbours.

    Parameters
    ----------
    x, y : ndarray, shape (N,)
        Coordinates [m], finite.
    include : ndarray of bool, shape (N,)
        Which points take part (as owners of ranges and as neighbours).
    radius : float
        Search radius [m], positive.

    Returns
    -------
    order : ndarray of int64, shape (included,)
        The included points in grid order (rows of cells, each row's cells from west to
        east), each cell's points sorted by ``x``: every grid row is sorted by ``x``.
    ranges : ndarray of int64, shape (N, RANGE_ROWS, 2)
        For point ``i`` and each grid row ``k`` around it, ``order[first:last]`` with
        ``(first, last) = ranges[i, k]`` holds every included point of that row within
        ``radius`` of point ``i`` (and ``i`` itself, if it lies there); empty slices for
        the rows beyond the grid and for points not included. Row ``k = 1`` is the
        point's own grid row, ``k = 2`` the one north of it.
    row_start : ndarray of int64, shape (grid rows + 1,)
        Grid row ``r`` holds the slots ``row_start[r]:row_start[r + 1]`` of ``order``.
    """
    count = x.shape[0]
    cell_start, order, origin_x, origin_y, size, columns, rows = build_cell_grid(
        x, y, include, radius
    )
    cells = columns * rows
    sorted_x = np.empty(order.shape[0])
    for slot in range(order.shape[0]):
        sorted_x[slot] = x[order[slot]]
    for cell in range(cells):
        first = cell_start[cell]
        last = cell_start[cell + 1]
        if last - first > _INSERTION_SORT_UP_TO:
            members = order[first:last].copy()
            arranged = np.argsort(sorted_x[first:last], kind="mergesort")
            for slot in range(last - first):
                order[first + slot] = members[arranged[slot]]
                sorted_x[first + slot] = x[order[first + slot]]
        else:
            # stable, like the merge sort, so both give the same order
            for slot in range(first + 1, last):
                point = order[slot]
                key = sorted_x[slot]
                place = slot
                while place > first and sorted_x[place - 1] > key:
                    order[place] = order[place - 1]
                    sorted_x[place] = sorted_x[place - 1]
                    place -= 1
                order[place] = point
                sorted_x[place] = key
    ranges = np.zeros((count, RANGE_ROWS, 2), dtype=np.int64)
    # each point's ranges on their own: in parallel
    for index in prange(count):
        if not include[index]:
            continue
        column = min(columns - 1, int((x[index] - origin_x) / size))
        row = min(rows - 1, int((y[index] - origin_y) / size))
        for offset in range(RANGE_ROWS):
            near_row = row - 1 + offset
            if near_row < 0 or near_row >= rows:
                continue
            low = cell_start[near_row * columns + max(0, column - 1)]
            high = cell_start[near_row * columns + min(columns, column + 2)]
            # the chord of the search circle across this row of cells
            bottom = origin_y + near_row * size
            gap = max(0.0, bottom - y[index], y[index] - (bottom + size))
            if gap > radius:
                continue
            half_width = math.sqrt(radius * radius - gap * gap)
            first = _first_slot(sorted_x, low, high, x[index] - half_width, False)
            last = _first_slot(sorted_x, low, high, x[index] + half_width, True)
            ranges[index, offset, 0] = first
            ranges[index, offset, 1] = last
    row_start = np.empty(rows + 1, dtype=np.int64)
    for row in range(rows + 1):
        row_start[row] = cell_start[row * columns]
    return order, ranges, row_start


@kernel()
def _pairs(x: FloatArray, y: FloatArray, radius: float) -> tuple[IntArray, IntArray]:
    count = x.shape[0]
    include = np.ones(count, dtype=np.bool_)
    cell_start, order, origin_x, origin_y, size, columns, rows = build_cell_grid(
        x, y, include, radius
    )
    firsts = []
    seconds = []
    limit = radius * radius
    for index in range(count):
        column = min(columns - 1, int((x[index] - origin_x) / size))
        row = min(rows - 1, int((y[index] - origin_y) / size))
        for near_row in range(max(0, row - 1), min(rows, row + 2)):
            for near_column in range(max(0, column - 1), min(columns, column + 2)):
                cell = near_row * columns + near_column
                for slot in range(cell_start[cell], cell_start[cell + 1]):
                    other = order[slot]
                    if other <= index:
                        continue
                    dx = x[index] - x[other]
                    dy = y[index] - y[other]
                    if dx * dx + dy * dy <= limit:
                        firsts.append(index)
                        seconds.append(other)
    first = np.empty(len(firsts), dtype=np.int64)
    second = np.empty(len(seconds), dtype=np.int64)
    for slot in range(len(firsts)):
        first[slot] = firsts[slot]
        second[slot] = seconds[slot]
    return first, second


def neighbour_pairs(points: ArrayLike, radius: float) -> IntArray:
    """Every pair of points no farther apart than ``radius``.

    Parameters
    ----------
    points : array_like, shape (N, 2)
        [m], finite.
    radius : float
        [m], positive.

    Returns
    -------
    ndarray of int64, shape (P, 2)
        Index pairs ``(i, j)`` with ``i < j``, sorted.
    """
    array = as_vectors(points, "points")
    if array.ndim != 2:
        raise ValueError(f"points must have shape (N, 2), got {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ValueError("points must be finite")
    if not (math.isfinite(radius) and radius > 0.0):
        raise ValueError(f"radius must be positive and finite, got {radius!r}")
    first, second = _pairs(
        np.ascontiguousarray(array[:, 0]), np.ascontiguousarray(array[:, 1]), float(radius)
    )
    pairs = np.stack((first, second), axis=1)
    order = np.lexsort((pairs[:, 1], pairs[:, 0]))
    result: IntArray = pairs[order]
    return result
