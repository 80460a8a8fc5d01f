"""Static figures of results: trajectory maps, bank-angle histories, the Cauchy field.

Every function takes results (a :class:`~wingfield.sim.Trajectory`, metrics, field
parameters) and returns a new :class:`matplotlib.figure.Figure`; none of them shows or
saves anything. Save with :func:`save_figure`. matplotlib is imported only when a
function runs.
"""

from __future__ import annotations

import math
import os
import secrets
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from wingfield.fields.cauchy import (
    DEFAULT_GAMMA,
    DEFAULT_K_REP0,
    FORCE_FORMS,
    ForceForm,
    ellipse_force,
    ellipse_potential,
)
from wingfield.geometry import FloatArray
from wingfield.metrics import (
    PairMetrics,
    ScenarioMetrics,
    extreme_pairs,
    pair_metrics,
    separation_ratio,
)
from wingfield.sim.trajectory import Trajectory
from wingfield.viz.backend import new_figure, require_matplotlib

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = [
    "agent_colours",
    "plot_field",
    "plot_roll",
    "plot_trajectories",
    "save_figure",
    "separation_summary",
]

#: With more obstacles than this, tracks are drawn thin and obstacles are not labelled.
_DENSE_OBSTACLES = 20
#: With more agents than this, agents get no legend entries.
_MAX_LABELLED_AGENTS = 12
#: Fraction of the plotted span added around the region of interest.
_MARGIN = 0.06
_OBSTACLE_COLOUR = "0.25"
_VIOLATION_COLOUR = "tab:red"
_DEFAULT_DPI = 120


# --------------------------------------------------------------------------- helpers


def agent_colours(count: int) -> list[Any]:
    """One colour per agent: tab10 up to 10 agents, spread over turbo beyond."""
    matplotlib = require_matplotlib()
    if count <= 10:
        cycle = matplotlib.colormaps["tab10"]
        return [cycle(i) for i in range(count)]
    spread = matplotlib.colormaps["turbo"]
    return [spread(x) for x in np.linspace(0.05, 0.95, count)]


def _interpolate(time: FloatArray, values: FloatArray, at: float) -> FloatArray:
    """Linear interpolation of ``values (T, 2)`` at time ``at`` [s]."""
    return np.array([np.interp(at, time, values[:, 0]), np.interp(at, time, values[:, 1])])


def _obstacle_position(trajectory: Trajectory, index: int, at: float) -> FloatArray:
    result: FloatArray = trajectory.scenario.obstacles[index].position_at(np.array(at))
    return result


def _body_position(trajectory: Trajectory, body_id: str, at: float) -> FloatArray:
    """Where a body (agent or obstacle) was at time ``at`` [s]."""
    ids = trajectory.scenario.body_ids
    index = ids.index(body_id)
    if index < trajectory.n_agents:
        return _interpolate(trajectory.time, trajectory.position[:, index], at)
    return _obstacle_position(trajectory, index - trajectory.n_agents, at)


def _closest_approach_times(
    trajectory: Trajectory, pairs: Sequence[PairMetrics]
) -> dict[str, float]:
    """For each obstacle id, the time of its closest approach to any agent [s]."""
    obstacle_ids = {obstacle.id for obstacle in trajectory.scenario.obstacles}
    best: dict[str, tuple[float, float]] = {}
    for pair in pairs:
        if pair.second not in obstacle_ids or not math.isfinite(pair.time_of_min_distance):
            continue
        if pair.second not in best or pair.min_distance < best[pair.second][0]:
            best[pair.second] = (pair.min_distance, pair.time_of_min_distance)
    return {name: when for name, (_, when) in best.items()}


def separation_summary(pairs: Sequence[PairMetrics]) -> str:
    """The map's second title line: the minimum separation and the minimum separation
    ratio, each with its own pair (:func:`wingfield.metrics.extreme_pairs`), and the
    violations; the same figures, to the same digits, as the summary table."""
    closest, tightest = extreme_pairs(pairs)
    if closest is None or tightest is None:
        return "no pairs"
    violations = sum(pair.violated for pair in pairs)
    return (
        f"min sep {closest.min_distance:.1f} m ({closest.first}\u2013{closest.second})"
        f" \u00b7 min sep / b {separation_ratio(tightest):.2f} "
        f"({tightest.first}\u2013{tightest.second}) \u00b7 violations: {violations}"
    )


def _include(bounds: list[FloatArray], points: FloatArray, radius: float = 0.0) -> None:
    array = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    array = array[np.all(np.isfinite(array), axis=1)]
    if array.size:
        bounds.append(np.concatenate((array - radius, array + radius)))


def _set_limits(ax: Axes, bounds: list[FloatArray]) -> float:
    """Fit the view to ``bounds`` with a margin; return its aspect ratio height / width.

    The data limits are replaced by ``bounds`` (so that long obstacle tracks do not set
    the view) and the view is autoscaled: with an equal aspect the axes then widen one of
    the two ranges to fill their box, instead of ignoring fixed limits.
    """
    if not bounds:
        return 1.0
    points = np.concatenate(bounds)
    low = points.min(axis=0)
    high = points.max(axis=0)
    span = np.maximum(high - low, 1e-3 * max(float(np.max(high - low)), 1.0))
    pad = _MARGIN * float(np.max(span))
    centre = 0.5 * (low + high)
    half = 0.5 * span + pad
    ax.dataLim.set_points(np.array([centre - half, centre + half]))
    ax.margins(0.0)
    ax.autoscale_view()
    return float(half[1] / half[0])


def _map_size(aspect: float, legend_width: float) -> tuple[float, float]:
    """Figure size [in] for an equal-aspect map of ``aspect`` = height / width."""
    longest, shortest = 7.0, 3.0
    if aspect <= 1.0:
        width, height = longest, max(longest * aspect, shortest)
    else:
        width, height = max(longest / aspect, shortest), longest
    return width + legend_width + 0.9, height + 1.1


# ------------------------------------------------------------------ trajectory map


def plot_trajectories(
    trajectory: Trajectory,
    *,
    title: str | None = None,
    metrics: ScenarioMetrics | None = None,
) -> Figure:
    """Top-down map of a flown scenario in the local ENU frame.

    Draws, to scale (equal aspect, x east and y north in metres):

    - each agent's flown path (a coloured line up to its arrival), a start marker (o), a
      goal marker (*), the desired straight path from start to goal (dashed, faint) and
      the goal radius (faint circle);
    - each static obstacle as a dot with its protected radius ``b`` as a circle;
    - each moving obstacle's track (dashed) with its protected-radius circle where it was
      at its closest approach to any agent;
    - a red X at the agent's position at the closest approach of every violated pair,
      joined to the other body by a thin red line.

    With more than 20 obstacles (dense traffic) tracks are thin, obstacles are not
    labelled and the view is fitted to the agents and the obstacles' circles.

    Parameters
    ----------
    trajectory : Trajectory
    title : str, optional
        Default: the scenario's name.
    metrics : ScenarioMetrics, optional
        Metrics of this trajectory; its ``pairs`` place the circles and markers. Computed
        with :func:`wingfield.metrics.pair_metrics` when not given.

    Returns
    -------
    matplotlib.figure.Figure
        One axes. Obstacle circles carry the gid ``"obstacle:<id>"``, goal circles
        ``"goal:<id>"`` and the violation markers ``"violation"``.
    """
    require_matplotlib()
    from matplotlib.lines import Line2D
    from matplotlib.patches import Circle

    scenario = trajectory.scenario
    pairs = metrics.pairs if metrics is not None else pair_metrics(trajectory)
    dense = trajectory.n_obstacles > _DENSE_OBSTACLES
    label_agents = trajectory.n_agents <= _MAX_LABELLED_AGENTS

    figure = new_figure(figsize=(9.0, 7.0), layout="constrained")
    ax = figure.add_subplot()
    colours = agent_colours(trajectory.n_agents)
    bounds: list[FloatArray] = []
    handles: list[Any] = []

    # obstacles first, so that the agents' paths are drawn over them
    approach = _closest_approach_times(trajectory, pairs)
    track_width = 0.6 if dense else 1.2
    has_static = has_moving = False
    for index, obstacle in enumerate(scenario.obstacles):
        moving = bool(np.any(np.asarray(obstacle.velocity) != 0.0))
        radius = obstacle.protected_radius
        if moving:
            has_moving = True
            track = trajectory.obstacle_position[:, index]
            ax.plot(
                track[:, 0],
                track[:, 1],
                linestyle="--",
                linewidth=track_width,
                color=_OBSTACLE_COLOUR,
                alpha=0.3 if dense else 0.8,
                zorder=1,
            )
            centre = _obstacle_position(trajectory, index, approach.get(obstacle.id, 0.0))
            if not dense:
                _include(bounds, track)
                ax.plot(
                    *track[0],
                    marker="o",
                    markersize=4,
                    markerfacecolor="white",
                    color=_OBSTACLE_COLOUR,
                    zorder=2,
                )
                if len(track) > 1 and np.any(track[-1] != track[-2]):
                    ax.annotate(
                        "",
                        xy=tuple(track[-1]),
                        xytext=tuple(track[-2]),
                        arrowprops={"arrowstyle": "-|>", "color": _OBSTACLE_COLOUR, "lw": 1.0},
                        zorder=2,
                    )
        else:
            has_static = True
            centre = np.asarray(obstacle.position, dtype=np.float64)
        ax.add_patch(
            Circle(
                (float(centre[0]), float(centre[1])),
                radius,
                facecolor=_OBSTACLE_COLOUR,
                edgecolor=_OBSTACLE_COLOUR,
                alpha=0.18 if moving else 0.25,
                linewidth=0.8,
                gid=f"obstacle:{obstacle.id}",
                zorder=1,
            )
        )
        ax.plot(
            *centre, marker="o", markersize=2.5 if dense else 4, color=_OBSTACLE_COLOUR, zorder=2
        )
        _include(bounds, centre, radius)
        if not dense:
            ax.annotate(
                obstacle.id,
                xy=(float(centre[0]), float(centre[1])),
                xytext=(4, 4),
                textcoords="offset points",
                fontsize=8,
                color="0.2",
            )

    for index, agent in enumerate(scenario.agents):
        colour = colours[index]
        last = trajectory.last_flown_sample(index)
        path = trajectory.position[: last + 1, index]
        start = np.asarray(agent.start, dtype=np.float64)
        goal = np.asarray(agent.goal, dtype=np.float64)
        goal_radius = agent.resolved_goal_radius()
        ax.plot(
            [start[0], goal[0]],
            [start[1], goal[1]],
            linestyle="--",
            linewidth=1.0,
            color=colour,
            alpha=0.35,
            zorder=3,
        )
        ax.add_patch(
            Circle(
                (float(goal[0]), float(goal[1])),
                goal_radius,
                fill=False,
                edgecolor=colour,
                linestyle=":",
                linewidth=1.0,
                alpha=0.6,
                gid=f"goal:{agent.id}",
                zorder=3,
            )
        )
        (line,) = ax.plot(
            path[:, 0],
            path[:, 1],
            color=colour,
            linewidth=1.8,
            label=agent.id if label_agents else None,
            gid=f"path:{agent.id}",
            zorder=4,
        )
        ax.plot(
            *start,
            marker="o",
            markersize=6,
            color=colour,
            markeredgecolor="black",
            markeredgewidth=0.6,
            linestyle="none",
            zorder=5,
        )
        ax.plot(
            *goal,
            marker="*",
            markersize=11,
            color=colour,
            markeredgecolor="black",
            markeredgewidth=0.6,
            linestyle="none",
            zorder=5,
        )
        if label_agents:
            handles.append(line)
        _include(bounds, path)
        _include(bounds, start)
        _include(bounds, goal, goal_radius)

    violated = [pair for pair in pairs if pair.violated]
    if violated:
        marks = np.array(
            [
                _body_position(trajectory, pair.first, pair.time_of_min_distance)
                for pair in violated
            ]
        )
        others = np.array(
            [
                _body_position(trajectory, pair.second, pair.time_of_min_distance)
                for pair in violated
            ]
        )
        for mark, other in zip(marks, others, strict=True):
            ax.plot(
                [mark[0], other[0]],
                [mark[1], other[1]],
                color=_VIOLATION_COLOUR,
                linewidth=0.8,
                zorder=6,
            )
        ax.plot(
            marks[:, 0],
            marks[:, 1],
            linestyle="none",
            marker="X",
            markersize=9,
            color=_VIOLATION_COLOUR,
            markeredgecolor="white",
            markeredgewidth=0.6,
            gid="violation",
            zorder=7,
        )

    grey = "0.35"
    handles.append(Line2D([], [], marker="o", color=grey, linestyle="none", label="start"))
    handles.append(
        Line2D(
            [],
            [],
            marker="*",
            markersize=10,
            color=grey,
            linestyle="none",
            label="goal (circle: arrival radius)",
        )
    )
    handles.append(Line2D([], [], linestyle="--", color=grey, alpha=0.5, label="desired path"))
    if has_static:
        handles.append(
            Line2D(
                [],
                [],
                marker="o",
                markersize=9,
                color=_OBSTACLE_COLOUR,
                alpha=0.4,
                linestyle="none",
                label="static obstacle, radius b",
            )
        )
    if has_moving:
        count = sum(np.any(np.asarray(o.velocity) != 0.0) for o in scenario.obstacles)
        handles.append(
            Line2D(
                [],
                [],
                linestyle="--",
                color=_OBSTACLE_COLOUR,
                label=f"moving obstacle{'s' if count > 1 else ''} ({count}):\n"
                "track, b at closest approach",
            )
        )
    if violated:
        handles.append(
            Line2D(
                [],
                [],
                marker="X",
                markersize=9,
                color=_VIOLATION_COLOUR,
                linestyle="none",
                label=f"violation ({len(violated)})",
            )
        )
    figure.legend(handles=handles, loc="outside right upper", fontsize=8, frameon=False)

    ax.set_aspect("equal", adjustable="datalim")
    figure.set_size_inches(_map_size(_set_limits(ax, bounds), legend_width=3.0))
    ax.set_xlabel("east x [m]")
    ax.set_ylabel("north y [m]")
    ax.grid(True, linewidth=0.5, alpha=0.5)
    ax.set_title(
        f"{title if title is not None else scenario.name}\n{separation_summary(pairs)}",
        fontsize=11,
    )
    return figure


# --------------------------------------------------------------------- bank angle


def plot_roll(trajectory: Trajectory, *, title: str | None = None) -> Figure:
    """Bank angle and bank command of every agent against time.

    Each agent's bank (solid) and the command it was given (thin, dashed, same colour,
    drawn as held over each step) while it was flying, up to and including its arrival
    sample; dashed grey lines at +- the bank limit of each distinct vehicle.

    Parameters
    ----------
    trajectory : Trajectory
    title : str, optional
        Default: ``"<scenario name>: bank angle"``.

    Returns
    -------
    matplotlib.figure.Figure
        One axes; bank lines carry the gid ``"bank:<id>"``, commands ``"bank_command:<id>"``.
    """
    require_matplotlib()
    from matplotlib.lines import Line2D

    scenario = trajectory.scenario
    label_agents = trajectory.n_agents <= _MAX_LABELLED_AGENTS
    figure = new_figure(figsize=(9.0, 4.5), layout="constrained")
    ax = figure.add_subplot()
    colours = agent_colours(trajectory.n_agents)
    handles: list[Any] = []
    for index, agent in enumerate(scenario.agents):
        last = trajectory.last_flown_sample(index)
        time = trajectory.time[: last + 1]
        (line,) = ax.plot(
            time,
            np.degrees(trajectory.bank[: last + 1, index]),
            color=colours[index],
            linewidth=1.6,
            label=agent.id if label_agents else None,
            gid=f"bank:{agent.id}",
        )
        ax.plot(
            time,
            np.degrees(trajectory.bank_command[: last + 1, index]),
            color=colours[index],
            linewidth=0.8,
            linestyle="--",
            drawstyle="steps-post",
            gid=f"bank_command:{agent.id}",
        )
        if label_agents:
            handles.append(line)

    limits = sorted({agent.vehicle.max_bank for agent in scenario.agents})
    for limit in limits:
        for sign in (1.0, -1.0):
            ax.axhline(
                sign * math.degrees(limit),
                color="0.15",
                linestyle="-.",
                linewidth=0.9,
                gid="bank_limit",
            )
    limit_text = ", ".join(f"{math.degrees(limit):g}" for limit in limits)
    handles.append(Line2D([], [], color="0.3", linewidth=0.8, linestyle="--", label="command"))
    handles.append(
        Line2D(
            [],
            [],
            color="0.15",
            linestyle="-.",
            linewidth=0.9,
            label=f"bank limit \u00b1{limit_text}\u00b0",
        )
    )
    figure.legend(handles=handles, loc="outside right upper", fontsize=8, frameon=False)
    widest = math.degrees(max(limits))
    ax.set_ylim(-1.15 * widest, 1.15 * widest)
    if trajectory.time.size > 1:
        ax.set_xlim(0.0, float(trajectory.time[-1]))
    ax.set_xlabel("time [s]")
    ax.set_ylabel("bank angle \u03c6 [deg]  (+: left turn)")
    ax.grid(True, linewidth=0.5, alpha=0.5)
    ax.set_title(title if title is not None else f"{scenario.name}: bank angle", fontsize=11)
    return figure


# ------------------------------------------------------------------------- field


def plot_field(
    a: float,
    b: float,
    *,
    theta: float = 0.0,
    k_rep: float = DEFAULT_K_REP0,
    gamma: float = DEFAULT_GAMMA,
    form: ForceForm = "gradient",
    extent: float | None = None,
    resolution: int = 201,
    panels: str = "both",
) -> Figure:
    """The Cauchy potential and force of one obstacle at the origin (the paper's Figs. 1-2).

    The ellipse is held fixed (no velocity adaptation): half-axis ``a`` along angle
    ``theta``, ``b`` across it (the paper calls them semi-major and semi-minor, though its
    Figs. 1-2 draw ``a < b``; the dashed line marks the ``a`` axis either way). Left: a
    3-D surface of :func:`~wingfield.fields.ellipse_potential`; right: its contour lines,
    arrows of the direction of :func:`~wingfield.fields.ellipse_force` on a 21 x 21 grid
    coloured by the force's size, the obstacle and the ellipse ``(X/a)^2 + (Y/b)^2 = 1``.

    Parameters
    ----------
    a, b : float
        Half-axes along and across ``theta`` [m], positive.
    theta : float
        Direction of the ``a`` axis (the relative velocity's) [rad].
    k_rep : float
        Amplitude of the potential.
    gamma : float
        ``Gamma`` of eq. 9.
    form : {"gradient", "paper"}
        The force form (see :mod:`wingfield.fields.cauchy`).
    extent : float, optional
        Half-width of the square plotted [m]; default ``3 max(a, b)``.
    resolution : int
        Grid points per side of the potential's grid (at least 3).
    panels : {"both", "surface", "map"}
        Both panels, or only the surface (the paper's Fig. 1a) or only the map (Fig. 1b).

    Returns
    -------
    matplotlib.figure.Figure
        Two axes: the 3-D surface, then the map (one of them with ``panels``).
    """
    if panels not in ("both", "surface", "map"):
        raise ValueError(f"panels must be 'both', 'surface' or 'map', got {panels!r}")
    for name, value in (("a", a), ("b", b), ("k_rep", k_rep), ("gamma", gamma)):
        if not (math.isfinite(value) and value > 0.0):
            raise ValueError(f"{name} must be positive and finite, got {value!r}")
    if not math.isfinite(theta):
        raise ValueError(f"theta must be finite, got {theta!r}")
    if form not in FORCE_FORMS:
        raise ValueError(f"form must be one of {FORCE_FORMS}, got {form!r}")
    if resolution < 3:
        raise ValueError(f"resolution must be at least 3, got {resolution!r}")
    half = 3.0 * max(a, b) if extent is None else float(extent)
    if not (math.isfinite(half) and half > 0.0):
        raise ValueError(f"extent must be positive and finite, got {extent!r}")
    require_matplotlib()

    axis = np.linspace(-half, half, resolution)
    grid_x, grid_y = np.meshgrid(axis, axis)
    potential = ellipse_potential(np.stack((grid_x, grid_y), axis=-1), theta, a, b, k_rep)

    coarse = np.linspace(-half, half, 21)
    arrow_x, arrow_y = np.meshgrid(coarse, coarse)
    force = ellipse_force(
        np.stack((arrow_x, arrow_y), axis=-1), theta, a, b, k_rep, gamma=gamma, form=form
    )
    magnitude = np.hypot(force[..., 0], force[..., 1])
    with np.errstate(invalid="ignore", divide="ignore"):
        direction = np.where(magnitude[..., None] > 0.0, force / magnitude[..., None], 0.0)

    # the ellipse X^2/a^2 + Y^2/b^2 = 1, on which U = k_rep / 2
    t = np.linspace(0.0, 2.0 * np.pi, 241)
    major = np.array([math.cos(theta), math.sin(theta)])
    minor = np.array([-math.sin(theta), math.cos(theta)])
    ellipse = a * np.cos(t)[:, None] * major + b * np.sin(t)[:, None] * minor

    columns = 2 if panels == "both" else 1
    figure = new_figure(figsize=(6.5 * columns, 5.8), layout="constrained")

    if panels != "map":
        surface_ax = figure.add_subplot(1, columns, 1, projection="3d")
        count = min(resolution, 120)
        surface_ax.plot_surface(
            grid_x,
            grid_y,
            potential,
            cmap="viridis",
            rcount=count,
            ccount=count,
            linewidth=0.0,
            antialiased=True,
            alpha=0.95,
        )
        surface_ax.plot(
            ellipse[:, 0],
            ellipse[:, 1],
            np.full(t.shape, 0.5 * k_rep),
            color="tab:red",
            linewidth=1.5,
            zorder=10,
        )
        surface_ax.set_xlabel("x [m]")
        surface_ax.set_ylabel("y [m]")
        surface_ax.set_zlabel("potential U")
        surface_ax.set_zlim(0.0, 1.05 * k_rep)
        surface_ax.set_title("potential U (eq. 7)", fontsize=10)
        surface_ax.view_init(elev=28.0, azim=-60.0)

    if panels != "surface":
        map_ax = figure.add_subplot(1, columns, columns)
        levels = k_rep * np.array([0.05, 0.1, 0.15, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9])
        contours = map_ax.contour(
            grid_x, grid_y, potential, levels=levels, cmap="viridis", linewidths=0.9
        )
        map_ax.clabel(contours, fontsize=7, fmt="%.3g", inline=True)
        arrows = map_ax.quiver(
            arrow_x,
            arrow_y,
            direction[..., 0],
            direction[..., 1],
            magnitude,
            cmap="plasma",
            pivot="mid",
            angles="xy",
            scale_units="xy",
            scale=1.0 / (0.8 * (coarse[1] - coarse[0])),
            width=0.004,
        )
        map_ax.plot(
            ellipse[:, 0],
            ellipse[:, 1],
            color="tab:red",
            linewidth=1.5,
            label="(X/a)\u00b2 + (Y/b)\u00b2 = 1",
        )
        map_ax.plot(
            0.0, 0.0, marker="o", markersize=7, color="black", linestyle="none", label="obstacle"
        )
        tip = 0.9 * half * major
        map_ax.plot(
            [0.0, tip[0]],
            [0.0, tip[1]],
            color="0.3",
            linestyle="--",
            linewidth=1.0,
            label="a axis, \u03b8 (relative velocity)",
        )
        map_ax.annotate(
            "",
            xy=(float(tip[0]), float(tip[1])),
            xytext=(float(0.8 * tip[0]), float(0.8 * tip[1])),
            arrowprops={"arrowstyle": "-|>", "color": "0.3", "lw": 1.0},
        )
        map_ax.set_aspect("equal")
        map_ax.set_xlim(-half, half)
        map_ax.set_ylim(-half, half)
        map_ax.set_xlabel("x [m]  (UAV position relative to the obstacle)")
        map_ax.set_ylabel("y [m]")
        map_ax.grid(True, linewidth=0.5, alpha=0.4)
        map_ax.legend(loc="lower left", fontsize=8, framealpha=0.85)
        map_ax.set_title(f"contours of U and direction of the {form!r} force (eq. 8)", fontsize=10)
        # an inset colour bar keeps the figure at two axes
        bar_ax = map_ax.inset_axes((1.03, 0.0, 0.035, 1.0))
        figure.colorbar(arrows, cax=bar_ax, label="|F|")

    figure.suptitle(
        f"Cauchy field, fixed ellipse: a = {a:g} m, b = {b:g} m, "
        f"\u03b8 = {math.degrees(theta):g}\u00b0, k_rep = {k_rep:g}, \u0393 = {gamma:g}",
        fontsize=12,
    )
    return figure


# -------------------------------------------------------------------------- saving


def save_figure(
    figure: Figure, path: str | os.PathLike[str], *, dpi: float = _DEFAULT_DPI
) -> Path:
    """Write a figure to a file atomically, then close it.

    The format follows the suffix (PNG when there is none); parent folders are created.
    The figure is written to a temporary file in the same folder and moved into place
    with :func:`os.replace`, so a reader never sees a half-written file.

    Parameters
    ----------
    figure : matplotlib.figure.Figure
    path : str or path-like
    dpi : float
        Resolution of raster formats [dots per inch].

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    target = Path(path)
    suffix = target.suffix.lower().lstrip(".")
    file_format = suffix or "png"
    supported = figure.canvas.get_supported_filetypes()
    if file_format not in supported:
        raise ValueError(
            f"cannot save a figure as {file_format!r} ({target}); "
            f"use one of: {', '.join(sorted(supported))}"
        )
    target.parent.mkdir(parents=True, exist_ok=True)
    # created like any new file (mode 0o666 less the umask), unlike tempfile's 0o600
    temporary = target.with_name(f".{target.name}.{os.getpid()}.{secrets.token_hex(4)}.tmp")
    handle = os.open(temporary, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
    try:
        with os.fdopen(handle, "wb") as stream:
            figure.savefig(stream, format=file_format, dpi=dpi)
        os.replace(temporary, target)
    except BaseException:
        temporary.unlink(missing_ok=True)
        raise
    _close(figure)
    return target


def _close(figure: Figure) -> None:
    """Close a figure. Ours never enter pyplot; one that pyplot manages is closed there."""
    pyplot = sys.modules.get("matplotlib.pyplot")
    if pyplot is not None:
        pyplot.close(figure)
