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
    "binned_violation_rates",
    "fault_risk_ratios",
    "plot_fault_risk_ratios",
    "plot_separation_histogram",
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
    index = np.clip(np.searchsorted(edges, values, side="right") - 1, 0, edges.size - 2)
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
        low, high = float(np.min(values)), float(np.max(values))
        edges = np.linspace(low, high if high > low else low + 1.0, bins + 1)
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
