"""Figures of campaign results: separation histograms, violation rates, risk ratios.

Each function takes the columns of a campaign's runs (as read by
:func:`wingfield.campaign.results.read_runs`) and returns a Figure on an Agg canvas.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from wingfield.campaign.summary import paired_risk_ratio
from wingfield.viz.backend import new_figure

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = [
    "binned_violation_grid",
    "binned_violation_rates",
    "fault_risk_ratios",
    "plot_fault_risk_ratios",
    "plot_separation_histogram",
    "plot_violation_heat_maps",
    "plot_violation_rates",
]

Columns = dict[str, NDArray[Any]]
_AVOID = "#1f77b4"
_PLAIN = "#d62728"
#: Fault columns and their axis labels.
FAULT_LABELS = {
    "position_noise_m": "position noise, 1-sigma per axis [m]",
    "latency_s": "latency [s]",
    "update_rate_hz": "update rate [Hz] (0: every step)",
    "dropout_probability": "dropout probability",
}


def plot_separation_histogram(
    runs: Columns, protected_radius: float, volumes: dict[str, float] | None = None
) -> Figure:
    """Histogram of each run's minimum separation, with and without avoidance."""
    figure = new_figure(figsize=(6.4, 3.4), layout="constrained")
    axes = figure.add_subplot()
    avoid = runs["min_separation_m"]
    plain = runs["unmitigated_min_separation_m"]
    top = float(np.quantile(np.concatenate((avoid, plain)), 0.99)) * 1.05 + 1.0
    bins = np.linspace(0.0, max(top, 2.0 * protected_radius), 61)
    axes.hist(
        np.minimum(plain, bins[-1]),
        bins=bins.tolist(),
        histtype="step",
        color=_PLAIN,
        linewidth=1.4,
        label="unmitigated",
    )
    axes.hist(
        np.minimum(avoid, bins[-1]),
        bins=bins.tolist(),
        histtype="step",
        color=_AVOID,
        linewidth=1.4,
        label="with avoidance",
    )
    axes.axvline(
        protected_radius,
        color="black",
        linestyle="--",
        linewidth=1.0,
        label=f"protected radius {protected_radius:g} m",
    )
    for name, radius in (volumes or {}).items():
        if radius <= bins[-1]:
            axes.axvline(radius, color="grey", linestyle=":", linewidth=1.0)
            axes.text(radius, axes.get_ylim()[1] * 0.95, f" {name}", fontsize=7, va="top")
    axes.set_xlabel("minimum separation [m] (last bin: and beyond)")
    axes.set_ylabel("runs")
    axes.legend(fontsize=8)
    return figure


def _bin_index(values: NDArray[np.float64], edges: NDArray[np.float64]) -> NDArray[np.intp]:
    """The bin of each value; values outside the edges fall in the first or last bin."""
    index: NDArray[np.intp] = np.clip(
        np.searchsorted(edges, values, side="right") - 1, 0, edges.size - 2
    )
    return index


def _edges(values: NDArray[np.float64], bins: int) -> NDArray[np.float64]:
    """``bins`` equal bins over the values' range (one of width 1 if they are all equal)."""
    low, high = float(np.min(values)), float(np.max(values))
    return np.linspace(low, high if high > low else low + 1.0, bins + 1)


def binned_violation_rates(
    values: NDArray[np.float64], violated: NDArray[np.bool_], edges: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.int64]]:
    """Violation rate in each bin of ``values``: (bin centres, rates, runs per bin).

    Empty bins have a NaN rate.

    Examples
    --------
    >>> centres, rates, counts = binned_violation_rates(
    ...     np.array([0.5, 1.5, 1.6]), np.array([True, False, True]), np.array([0.0, 1.0, 2.0]))
    >>> rates.tolist(), counts.tolist()
    ([1.0, 0.5], [1, 2])
    """
    index = _bin_index(values, edges)
    counts = np.bincount(index, minlength=edges.size - 1)
    hits = np.bincount(index, weights=violated.astype(np.float64), minlength=edges.size - 1)
    with np.errstate(invalid="ignore", divide="ignore"):
        rates = np.where(counts > 0, hits / np.maximum(counts, 1), np.nan)
    return 0.5 * (edges[:-1] + edges[1:]), rates, counts


def plot_violation_rates(runs: Columns) -> Figure:
    """Violation rate against crossing angle and against miss distance (pairwise runs)."""
    figure = new_figure(figsize=(7.2, 3.2), layout="constrained")
    panels = (
        ("crossing_angle_deg", "crossing angle [deg]", 12),
        ("miss_distance_m", "miss distance if nobody avoided [m]", 10),
    )
    for position, (column, label, bins) in enumerate(panels, start=1):
        axes = figure.add_subplot(1, 2, position)
        values = runs[column]
        edges = _edges(values, bins)
        for key, color, name in (
            ("unmitigated_violated", _PLAIN, "unmitigated"),
            ("violated", _AVOID, "with avoidance"),
        ):
            centres, rates, _ = binned_violation_rates(values, runs[key].astype(bool), edges)
            axes.plot(centres, rates, marker="o", markersize=3, color=color, label=name)
        axes.set_xlabel(label)
        axes.set_ylabel("violation rate")
        axes.set_ylim(bottom=0.0)
        axes.grid(alpha=0.3)
    figure.axes[0].legend(fontsize=8)
    return figure


def binned_violation_grid(
    values: tuple[NDArray[np.float64], NDArray[np.float64]],
    flags: tuple[NDArray[np.bool_], NDArray[np.bool_]],
    edges: tuple[NDArray[np.float64], NDArray[np.float64]],
) -> tuple[NDArray[np.float64], NDArray[np.int64], NDArray[np.int64], NDArray[np.int64]]:
    """Violations over a grid of two encounter parameters.

    Parameters
    ----------
    values : (ndarray, ndarray)
        Each run's ``x`` and ``y``, shape (R,).
    flags : (ndarray of bool, ndarray of bool)
        Each run's violation, and whether it was avoidable, shape (R,).
    edges : (ndarray, ndarray)
        Bin edges along ``x`` (``X + 1``) and ``y`` (``Y + 1``).

    Returns
    -------
    rates : ndarray, shape (Y, X)
        Violation rate per cell (NaN where empty).
    runs, violations, avoidable : ndarray of int64, shape (Y, X)
        Runs, violations and avoidable violations per cell.

    Examples
    --------
    >>> rates, runs, hits, avoidable = binned_violation_grid(
    ...     (np.array([0.5, 0.5, 1.5]), np.array([0.5, 0.5, 0.5])),
    ...     (np.array([True, False, True]), np.array([True, True, False])),
    ...     (np.array([0.0, 1.0, 2.0]), np.array([0.0, 1.0])))
    >>> rates.tolist(), runs.tolist(), avoidable.tolist()
    ([[0.5, 1.0]], [[2, 1]], [[1, 0]])
    """
    x_edges, y_edges = edges
    violated, avoidable = flags
    cells = (x_edges.size - 1) * (y_edges.size - 1)
    cell = _bin_index(values[1], y_edges) * (x_edges.size - 1) + _bin_index(values[0], x_edges)
    shape = (y_edges.size - 1, x_edges.size - 1)
    runs = np.bincount(cell, minlength=cells).reshape(shape)
    hits = np.bincount(cell, weights=violated.astype(np.float64), minlength=cells)
    saved = np.bincount(cell, weights=(violated & avoidable).astype(np.float64), minlength=cells)
    with np.errstate(invalid="ignore", divide="ignore"):
        rates = np.where(runs > 0, hits.reshape(shape) / np.maximum(runs, 1), np.nan)
    return (
        rates,
        runs.astype(np.int64),
        hits.reshape(shape).astype(np.int64),
        saved.reshape(shape).astype(np.int64),
    )


def plot_violation_heat_maps(runs: Columns) -> Figure:
    """Violation rate with avoidance over crossing angle x speed ratio and over miss
    distance x time to CPA (pairwise runs); each cell with violations says how many of
    them were avoidable (``a/k``) where the runs carry the ``avoidable`` column."""
    figure = new_figure(figsize=(9.0, 3.8), layout="constrained")
    ratio = runs["intruder_airspeed_mps"] / runs["own_airspeed_mps"]
    panels = (
        (runs["crossing_angle_deg"], ratio, "crossing angle [deg]", "intruder / own speed", 9, 6),
        (runs["miss_distance_m"], runs["time_to_cpa_s"], "miss distance if nobody avoided [m]",
         "time to CPA [s]", 6, 6),
    )  # fmt: skip
    violated = runs["violated"].astype(bool)
    marked = "avoidable" in runs
    avoidable = runs["avoidable"].astype(bool) if marked else np.zeros_like(violated)
    image = None
    for position, (x, y, x_label, y_label, x_bins, y_bins) in enumerate(panels, start=1):
        axes = figure.add_subplot(1, 2, position)
        x_edges, y_edges = _edges(x, x_bins), _edges(y, y_bins)
        rates, _, hits, saved = binned_violation_grid(
            (x, y), (violated, avoidable), (x_edges, y_edges)
        )
        top = max(float(np.nanmax(rates)) if np.isfinite(rates).any() else 0.0, 0.01)
        image = axes.pcolormesh(
            x_edges, y_edges, np.ma.masked_invalid(rates), cmap="Reds", vmin=0.0, vmax=top
        )
        if marked:
            for row, column in zip(*np.nonzero(hits), strict=True):
                axes.text(
                    0.5 * (x_edges[column] + x_edges[column + 1]),
                    0.5 * (y_edges[row] + y_edges[row + 1]),
                    f"{saved[row, column]}/{hits[row, column]}",
                    ha="center", va="center", fontsize=6,
                    color="white" if rates[row, column] > 0.6 * top else "black",
                )  # fmt: skip
        axes.set_xlabel(x_label)
        axes.set_ylabel(y_label)
    if image is not None:
        figure.colorbar(image, ax=figure.axes, label="violation rate with avoidance")
    title = "violation rate with avoidance"
    if marked:
        title += " (a/k: avoidable of the k violations in the cell)"
    figure.suptitle(title, fontsize=9)
    return figure


def fault_risk_ratios(runs: Columns, column: str, samples: int, seed: int) -> list[dict[str, Any]]:
    """Risk ratio (with its bootstrap interval) among the runs of each level of a fault."""
    rows = []
    for level in np.unique(runs[column]):
        chosen = runs[column] == level
        ratio = paired_risk_ratio(
            runs["violated"][chosen].astype(bool),
            runs["unmitigated_violated"][chosen].astype(bool),
            samples,
            seed,
        )
        rows.append(
            {
                "level": float(level),
                "runs": int(np.count_nonzero(chosen)),
                "violations": int(np.count_nonzero(runs["violated"][chosen])),
                "unmitigated_violations": int(
                    np.count_nonzero(runs["unmitigated_violated"][chosen])
                ),
                **ratio,
            }
        )
    return rows


def plot_fault_risk_ratios(tables: dict[str, list[dict[str, Any]]]) -> Figure:
    """Risk ratio against each swept fault's level, with 95% bootstrap intervals."""
    count = max(1, len(tables))
    figure = new_figure(figsize=(3.4 * count, 3.0), layout="constrained")
    for position, (column, rows) in enumerate(tables.items(), start=1):
        axes = figure.add_subplot(1, count, position)
        defined = [row for row in rows if row["risk_ratio"] is not None]
        levels = np.array([row["level"] for row in defined])
        ratios = np.array([row["risk_ratio"] for row in defined])
        low = np.array([row["risk_ratio_95"][0] for row in defined])
        high = np.array([row["risk_ratio_95"][1] for row in defined])
        if defined:
            axes.errorbar(
                levels,
                ratios,
                yerr=np.vstack((ratios - low, high - ratios)),
                marker="o",
                markersize=4,
                capsize=3,
                color=_AVOID,
            )
        axes.set_xlabel(FAULT_LABELS.get(column, column), fontsize=8)
        axes.set_ylabel("risk ratio")
        axes.set_ylim(bottom=0.0)
        axes.grid(alpha=0.3)
    return figure
