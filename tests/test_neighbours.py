"""Neighbour search (the cell grid) and the cutoff radius derived from the field."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from wingfield.fields import cutoff
from wingfield.fields.cauchy import cauchy_force
from wingfield.guidance import CauchyRepulsion

neighbours = pytest.importorskip("wingfield.kernels.neighbours")


def _brute_force_pairs(points: np.ndarray, radius: float) -> np.ndarray:
    difference = points[:, None, :] - points[None, :, :]
    distance = np.hypot(difference[..., 0], difference[..., 1])
    first, second = np.nonzero(np.triu(distance <= radius, k=1))
    return np.stack((first, second), axis=1)


@pytest.mark.parametrize(
    "layout", ["uniform", "clustered", "duplicates", "line", "spread", "single"]
)
def test_cell_grid_finds_exactly_the_pairs_within_the_radius(layout: str) -> None:
    rng = np.random.default_rng(21)
    if layout == "uniform":
        points = rng.uniform(0.0, 1000.0, (600, 2))
    elif layout == "clustered":
        points = np.concatenate(
            [rng.normal(c, 5.0, (100, 2)) for c in ((0, 0), (40, 0), (900, 900))]
        )
    elif layout == "duplicates":
        points = np.repeat(rng.uniform(0.0, 100.0, (50, 2)), 3, axis=0)
    elif layout == "line":
        points = np.stack((np.linspace(-5e4, 5e4, 800), np.zeros(800)), axis=1)
    elif layout == "spread":
        # far apart clusters: the grid enlarges its cells instead of allocating millions
        points = np.concatenate([rng.normal(0.0, 10.0, (200, 2)), rng.normal(1e7, 10.0, (200, 2))])
    else:
        points = np.zeros((1, 2))
    radius = 30.0
    got = neighbours.neighbour_pairs(points, radius)
    expected = _brute_force_pairs(points, radius)
    np.testing.assert_array_equal(got, expected)


def test_cell_grid_stays_small_for_widely_spread_points() -> None:
    x = np.array([0.0, 1e9, 0.0, 1e9])
    y = np.array([0.0, 0.0, 1e9, 1e9])
    include = np.ones(4, dtype=bool)
    grid = neighbours.build_cell_grid(x, y, include, 1.0)
    assert grid.columns * grid.rows <= 4 * 4 + 16
    assert grid.cell_size >= 1.0
    assert sorted(grid.order.tolist()) == [0, 1, 2, 3]
    assert grid.cell_start[-1] == 4
    assert grid.cell_start.size == grid.columns * grid.rows + 1


def test_cell_grid_leaves_out_excluded_points() -> None:
    x = np.array([0.0, 1.0, 2.0])
    include = np.array([True, False, True])
    grid = neighbours.build_cell_grid(x, np.zeros(3), include, 5.0)
    assert sorted(grid.order.tolist()) == [0, 2]
    assert grid.cell_start[-1] == 2


@pytest.mark.parametrize(
    ("points", "radius", "message"),
    [
        (np.zeros((3, 3)), 1.0, "trailing axis"),
        (np.array([[0.0, math.nan]]), 1.0, "finite"),
        (np.zeros((3, 2)), 0.0, "radius"),
        (np.zeros((3, 2)), math.inf, "radius"),
    ],
)
def test_neighbour_pairs_rejects_bad_input(
    points: np.ndarray, radius: float, message: str
) -> None:
    with pytest.raises(ValueError, match=message):
        neighbours.neighbour_pairs(points, radius)


def test_peak_force_is_the_largest_force_anywhere() -> None:
    rng = np.random.default_rng(22)
    rel_pos = rng.normal(0.0, 2.0, (200_000, 2))
    rel_vel = rng.normal(0.0, 1.0, (200_000, 2))
    sizes = np.hypot(*cauchy_force(rel_pos, rel_vel, 1.0, k_rep0=1.0).T)
    peak = cutoff.peak_force()
    assert sizes.max() <= peak * (1.0 + 1e-6)
    assert sizes.max() > 0.98 * peak


@pytest.mark.parametrize("tolerance", [1e-3, 1e-2, 1e-4])
def test_ignored_force_beyond_the_cutoff_is_below_the_bound(tolerance: float) -> None:
    """Sample bodies beyond the cutoff with every relative velocity (any direction, any
    speed, or none) and the guidance's tie-break and reference scaling; the force each one
    would have exerted, over that body's own peak, must not exceed the tolerance."""
    rng = np.random.default_rng(23)
    repulsion = CauchyRepulsion()
    count = 100_000
    b = rng.uniform(5.0, 150.0, count)
    radius = np.array(
        [cutoff.cutoff_radius(value, tolerance=tolerance, tie_break_band=repulsion.band)
         for value in b[:1]]
    )  # fmt: skip
    scale = radius[0] / b[0]
    distance = scale * b * (1.0 + rng.exponential(0.05, count))
    distance[: count // 10] = scale * b[: count // 10] * (1.0 + 1e-9)  # right at the edge
    angle = rng.uniform(-math.pi, math.pi, count)
    rel_pos = distance[:, None] * np.stack((np.cos(angle), np.sin(angle)), axis=1)
    rel_vel = rng.normal(0.0, 30.0, (count, 2)) * rng.choice([0.0, 0.01, 1.0, 10.0], (count, 1))
    # closing head-on, inside the tie-break band: the case the band widens the cutoff for
    rel_vel[-1000:] = -rel_pos[-1000:] / distance[-1000:, None] * 15.0
    force = repulsion.force(
        rel_pos[:, None, :], rel_vel[:, None, :], b[:, None], np.ones((count, 1), bool)
    )
    body_scale = np.maximum(1.0, b / repulsion.reference_radius)
    peak = cutoff.peak_force(repulsion.gamma) * repulsion.k_rep0 / b * body_scale
    ratio = np.hypot(force[:, 0], force[:, 1]) / peak
    assert ratio.max() <= tolerance
    # and the bound is not loose: just inside the cutoff some force is nearly that large
    assert ratio.max() > 0.7 * tolerance


def test_cutoff_grows_as_the_tolerance_shrinks_and_with_b() -> None:
    loose = cutoff.cutoff_radius(30.0, tolerance=1e-2)
    default = cutoff.cutoff_radius(30.0)
    tight = cutoff.cutoff_radius(30.0, tolerance=1e-4)
    assert loose < default < tight
    # the far field decays as r^-3: ten times tighter is about 10^(1/3) farther
    assert tight / default == pytest.approx(10.0 ** (1.0 / 3.0), rel=0.05)
    assert cutoff.cutoff_radius(60.0) == pytest.approx(2.0 * default)
    banded = cutoff.cutoff_radius(30.0, tie_break_band=0.1)
    assert banded == pytest.approx(default + 6.0)


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        ({"b": 0.0}, "semi-minor axis"),
        ({"b": math.nan}, "semi-minor axis"),
        ({"b": 30.0, "tolerance": 0.0}, "tolerance"),
        ({"b": 30.0, "tolerance": 1.5}, "tolerance"),
        ({"b": 30.0, "gamma": -1.0}, "gamma"),
    ],
)
def test_cutoff_rejects_bad_input(arguments: dict[str, float], message: str) -> None:
    with pytest.raises(ValueError, match=message):
        cutoff.cutoff_radius(**arguments)


@pytest.mark.parametrize(
    "layout", ["uniform", "clustered", "duplicates", "line", "ring", "spread", "single"]
)
def test_neighbour_ranges_hold_every_neighbour_within_the_radius(layout: str) -> None:
    rng = np.random.default_rng(5)
    if layout == "uniform":
        points = rng.uniform(0.0, 2000.0, (700, 2))
    elif layout == "clustered":
        points = np.concatenate([rng.normal(c, 20.0, (150, 2)) for c in ((0, 0), (90, 0))])
    elif layout == "duplicates":
        # many equal coordinates: ties in the sort, in small cells and in large ones
        points = np.round(rng.uniform(0.0, 600.0, (500, 2)) / 40.0) * 40.0
    elif layout == "line":
        points = np.stack((np.zeros(400), np.linspace(-3e4, 3e4, 400)), axis=1)
    elif layout == "ring":
        angle = np.linspace(0.0, 2.0 * math.pi, 500, endpoint=False)
        points = 4000.0 * np.stack((np.cos(angle), np.sin(angle)), axis=1)
    elif layout == "spread":
        points = np.concatenate([rng.normal(0.0, 50.0, (100, 2)), rng.normal(1e7, 50.0, (100, 2))])
    else:
        points = np.zeros((1, 2))
    include = rng.uniform(size=len(points)) < 0.9
    radius = 150.0
    x = np.ascontiguousarray(points[:, 0])
    y = np.ascontiguousarray(points[:, 1])
    order, ranges, row_start = neighbours.build_neighbour_ranges(x, y, include, radius)
    assert sorted(order.tolist()) == np.flatnonzero(include).tolist()
    assert row_start[0] == 0 and row_start[-1] == order.size
    assert np.all(np.diff(row_start) >= 0)
    for first, last in itertools.pairwise(row_start):
        # each grid row is sorted by x, so that a chord of it is a contiguous slice;
        # stably: equal x keep the order of the points' indices
        row_x = x[order[first:last]]
        assert np.all(np.diff(row_x) >= 0.0)
        ties = np.diff(row_x) == 0.0
        assert np.all(np.diff(order[first:last])[ties] > 0)
    distance = np.hypot(*(points[:, None, :] - points[None, :, :]).transpose(2, 0, 1))
    for index in range(len(points)):
        slots = np.concatenate([np.arange(first, last) for first, last in ranges[index]])
        candidates = set(order[slots].tolist())
        if not include[index]:
            assert candidates == set()
            continue
        within = set(np.flatnonzero(include & (distance[index] <= radius)).tolist())
        assert within <= candidates, f"point {index} misses {sorted(within - candidates)[:5]}"
        # the three rows' slices do not overlap
        assert len(slots) == len(candidates)


def test_neighbour_ranges_are_tighter_than_the_three_by_three_cells() -> None:
    rng = np.random.default_rng(8)
    points = rng.uniform(0.0, 5000.0, (2000, 2))
    x, y = np.ascontiguousarray(points[:, 0]), np.ascontiguousarray(points[:, 1])
    include = np.ones(len(points), dtype=bool)
    radius = 400.0
    _, ranges, _ = neighbours.build_neighbour_ranges(x, y, include, radius)
    candidates = (ranges[:, :, 1] - ranges[:, :, 0]).sum(axis=1).mean()
    grid = neighbours.build_cell_grid(x, y, include, radius)
    column = np.minimum(grid.columns - 1, ((x - grid.origin_x) // grid.cell_size).astype(int))
    row = np.minimum(grid.rows - 1, ((y - grid.origin_y) // grid.cell_size).astype(int))
    cell_counts = np.diff(grid.cell_start).reshape(grid.rows, grid.columns)
    padded = np.pad(cell_counts, 1)
    block = sum(padded[row + 1 + dr, column + 1 + dc] for dr in (-1, 0, 1) for dc in (-1, 0, 1))
    within = np.hypot(*(points[:, None, :] - points[None, :, :]).transpose(2, 0, 1)) <= radius
    assert within.sum(axis=1).mean() <= candidates < 0.85 * block.mean()
