"""Figures of the reproduction report that the general plots do not cover.

- :func:`plot_gain_curve`: the adaptive amplitude ``k_rep`` and semi-major axis ``a``
  against the angle ``eta`` between the relative position and velocity (the paper's
  Fig. 3);
- :func:`plot_compared_tracks`: the same scenario flown by several guidance laws, on one
  map (Figs. 4a-b: classic APF against the Cauchy field);
- :func:`plot_compared_bank`: bank commands of one agent under several variants (the
  jitter figure).

Each returns a new :class:`matplotlib.figure.Figure` on an Agg canvas and saves nothing.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from wingfield.fields.cauchy import DEFAULT_K_REP0, adaptive_gains
from wingfield.sim.trajectory import Trajectory
from wingfield.viz.backend import new_figure

if TYPE_CHECKING:
    from matplotlib.figure import Figure
    from matplotlib.patches import Circle

__all__ = ["plot_compared_bank", "plot_compared_tracks", "plot_gain_curve"]

_STYLES = ("-", "--", ":", "-.")


def plot_gain_curve(k_rep0: float = DEFAULT_K_REP0, b: float = 30.0) -> Figure:
    """``k_rep`` and ``a`` of eq. 10 against ``eta`` from ``-pi`` to ``pi``.

    Parameters
    ----------
    k_rep0 : float
        Base amplitude.
    b : float
        Semi-minor axis [m].

    Returns
    -------
    matplotlib.figure.Figure
        One axes for ``k_rep`` (left scale) and a twin for ``a`` (right scale).
    """
    if not (math.isfinite(k_rep0) and k_rep0 > 0.0 and math.isfinite(b) and b > 0.0):
        raise ValueError(f"k_rep0 and b must be positive and finite, got {k_rep0!r}, {b!r}")
    eta = np.linspace(-math.pi, math.pi, 721)
    k_rep, a = adaptive_gains(np.cos(eta), b, k_rep0=k_rep0)
    figure = new_figure(figsize=(7.5, 4.2), layout="constrained")
    ax = figure.add_subplot(1, 1, 1)
    ax.plot(
        np.degrees(eta), k_rep, color="tab:blue", label="k_rep = k_rep0 (sin(\u03c0\u03be/2) + 1)"
    )
    ax.set_xlabel("\u03b7: angle between relative position and relative velocity [deg]")
    ax.set_ylabel("k_rep", color="tab:blue")
    ax.set_xlim(-180.0, 180.0)
    ax.set_xticks(np.arange(-180.0, 181.0, 45.0))
    ax.grid(True, linewidth=0.5, alpha=0.4)
    twin = ax.twinx()
    twin.plot(
        np.degrees(eta), a, color="tab:orange", linestyle="--", label="a = b (1.734 + \u03be)"
    )
    twin.set_ylabel(f"a [m] (b = {b:g} m)", color="tab:orange")
    lines = ax.get_lines() + twin.get_lines()
    ax.legend(lines, [str(line.get_label()) for line in lines], loc="lower center", fontsize=8)
    ax.set_title(
        f"Adaptive gains, \u03be = cos \u03b7 (eq. 10): k_rep0 = {k_rep0:g}; "
        "\u03b7 = 0 is closing head-on",
        fontsize=10,
    )
    return figure


def _flown(trajectory: Trajectory, index: int) -> np.ndarray:
    last = trajectory.last_flown_sample(index)
    return trajectory.position[: last + 1, index]


def plot_compared_tracks(
    trajectories: Sequence[Trajectory], labels: Sequence[str], *, title: str
) -> Figure:
    """Tracks of the same scenario flown by several guidance variants.

    Parameters
    ----------
    trajectories : sequence of Trajectory
        Flights of one scenario (same agents and obstacles).
    labels : sequence of str
        One per trajectory.
    title : str

    Returns
    -------
    matplotlib.figure.Figure
        One map: each variant's tracks in its own colour, static obstacles and their
        protected radius, moving obstacles' tracks, starts and goals.
    """
    if len(trajectories) != len(labels) or not trajectories:
        raise ValueError("give one label per trajectory, and at least one trajectory")
    figure = new_figure(figsize=(7.5, 6.2), layout="constrained")
    ax = figure.add_subplot(1, 1, 1)
    first = trajectories[0]
    scenario = first.scenario
    for index, obstacle in enumerate(scenario.obstacles):
        track = first.obstacle_position[:, index]
        moving = bool(np.any(np.asarray(obstacle.velocity) != 0.0))
        if moving:
            ax.plot(track[:, 0], track[:, 1], color="0.45", linewidth=1.0, linestyle=":")
        centre = track[0]
        ax.add_patch(
            _circle(
                centre, obstacle.protected_radius, hatch=not moving, label="obstacle, radius b"
            )
        )
    colours = ("tab:red", "tab:blue", "tab:green", "tab:purple")
    for number, (trajectory, label) in enumerate(zip(trajectories, labels, strict=True)):
        colour = colours[number % len(colours)]
        for index in range(len(scenario.agents)):
            path = _flown(trajectory, index)
            ax.plot(
                path[:, 0],
                path[:, 1],
                color=colour,
                linestyle=_STYLES[number % len(_STYLES)],
                linewidth=1.6,
                label=label if index == 0 else None,
            )
            ax.plot(*path[-1], marker="x", color=colour, markersize=7)
    for agent in scenario.agents:
        ax.plot(*agent.start, marker="o", color="black", markersize=5)
        ax.plot(*agent.goal, marker="*", color="black", markersize=10)
    handles, names = ax.get_legend_handles_labels()
    unique = dict(zip(names, handles, strict=True))
    ax.legend(unique.values(), unique.keys(), loc="best", fontsize=8)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("east [m]")
    ax.set_ylabel("north [m]")
    ax.grid(True, linewidth=0.5, alpha=0.4)
    ax.set_title(title, fontsize=10)
    return figure


def _circle(centre: np.ndarray, radius: float, *, hatch: bool, label: str) -> Circle:
    from matplotlib.patches import Circle

    return Circle(
        (float(centre[0]), float(centre[1])),
        radius,
        facecolor="0.85" if hatch else "none",
        edgecolor="0.25",
        linewidth=1.0,
        label=label,
    )


def plot_compared_bank(
    trajectories: Sequence[Trajectory],
    labels: Sequence[str],
    *,
    agent: int,
    title: str,
) -> Figure:
    """Bank commands of one agent under several variants, one panel each.

    Parameters
    ----------
    trajectories : sequence of Trajectory
    labels : sequence of str
        One per trajectory (panel titles).
    agent : int
        Index of the agent.
    title : str

    Returns
    -------
    matplotlib.figure.Figure
        One axes per variant, sharing the time and bank scales.
    """
    if len(trajectories) != len(labels) or not trajectories:
        raise ValueError("give one label per trajectory, and at least one trajectory")
    figure = new_figure(figsize=(9.0, 2.4 * len(trajectories) + 0.6), layout="constrained")
    axes = figure.subplots(len(trajectories), 1, sharex=True, sharey=True, squeeze=False)
    for ax, trajectory, label in zip(axes[:, 0], trajectories, labels, strict=True):
        last = trajectory.last_flown_sample(agent)
        time = trajectory.time[: last + 1]
        ax.plot(time, np.degrees(trajectory.bank_command[: last + 1, agent]), linewidth=0.8)
        ax.set_ylabel("bank cmd [deg]")
        ax.set_title(label, fontsize=9)
        ax.grid(True, linewidth=0.5, alpha=0.4)
    axes[-1, 0].set_xlabel("time [s]")
    figure.suptitle(title, fontsize=11)
    return figure
