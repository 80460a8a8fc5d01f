"""Animations of a flight: the encounter as it unfolds, as a GIF (and an MP4 with ffmpeg).

:func:`animate_trajectory` builds a :class:`FlightAnimation` of a flown scenario (its
:meth:`~FlightAnimation.to_matplotlib` is a :class:`matplotlib.animation.FuncAnimation`,
for a notebook or a window), top-down in the ENU frame and to scale:

- each UAV as an aircraft glyph pointing along its course, its protected radius ``b`` as a
  circle and a trail of the last seconds of its path, fading with age;
- each static obstacle and each intruder with its protected radius (intruders as grey
  glyphs along their velocity), goals and desired paths faintly;
- the flight time and the playback speed-up;
- each UAV's bank as a small gauge beside the map (wings tilted by the bank, the bank
  limit marked), for up to :data:`MAX_GAUGES` UAVs;
- the closest pair (smallest distance over the pair's protected radius, the ratio of
  :mod:`wingfield.metrics.scenario`, among the bodies flying) joined by a line and named,
  whenever it is within 2 ``b``.

Every artist is made once and then only updated (positions, segments, colours, text).
Frames are taken every ``speed_up / fps`` seconds of flight. :func:`save_animation`
writes them with matplotlib's animation writers, a GIF with Pillow or an MP4 with ffmpeg
(the one on the ``PATH``, or the one ``imageio-ffmpeg`` ships: ``pip install
'wingfield[video]'``), blitting: the axes, grid and labels are drawn once, and each frame
only redraws the moving artists over them.
matplotlib is imported only when a function runs.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from wingfield.geometry import FloatArray
from wingfield.sim.trajectory import Trajectory
from wingfield.viz.backend import new_figure, require_matplotlib

if TYPE_CHECKING:
    from matplotlib.animation import FuncAnimation
    from matplotlib.artist import Artist
    from matplotlib.figure import Figure

__all__ = [
    "DEFAULT_FPS",
    "DEFAULT_SPEED_UP",
    "HIGHLIGHT_RATIO",
    "MAX_FPS",
    "MAX_FRAMES",
    "MAX_GAUGES",
    "AnimationOptions",
    "FlightAnimation",
    "animate_trajectory",
    "ffmpeg_path",
    "frame_samples",
    "save_animation",
    "write_animations",
]

#: Playback speed-up: seconds of flight per second of animation.
DEFAULT_SPEED_UP = 10.0
#: Frames per second of animation.
DEFAULT_FPS = 15
#: The largest frame rate: GIF frame delays are whole hundredths of a second.
MAX_FPS = 50
#: The most frames an animation may have (about 4 minutes at 15 frames per second).
MAX_FRAMES = 4000
#: UAVs with a bank gauge (the first ones; more would not fit beside the map).
MAX_GAUGES = 8
#: The closest pair is highlighted while its distance is within this many ``b``.
HIGHLIGHT_RATIO = 2.0
#: An aircraft seen from above, nose along +x, half a unit of span either side.
_AIRCRAFT = np.array(
    [
        (1.0, 0.0),
        (0.55, 0.09),
        (0.2, 0.1),
        (0.05, 0.95),
        (-0.2, 0.95),
        (-0.15, 0.1),
        (-0.65, 0.08),
        (-0.8, 0.38),
        (-0.98, 0.38),
        (-0.9, 0.0),
    ]
)
_GLYPH = np.concatenate((_AIRCRAFT, _AIRCRAFT[-2:0:-1] * np.array([1.0, -1.0])))
_OBSTACLE_COLOUR = "0.35"
_HIGHLIGHT_COLOUR = "tab:red"
#: Segments of each trail at most (older samples are thinned).
_TRAIL_SEGMENTS = 25


@dataclass(frozen=True)
class AnimationOptions:
    """How an animation is timed and drawn.

    Parameters
    ----------
    speed_up : float
        Seconds of flight per second of playback (positive).
    fps : int
        Frames per second of playback, from 1 to :data:`MAX_FPS`.
    trail : float
        Length of each UAV's trail [s of flight] (0: none).
    dpi : float
        Resolution [dots per inch] of the 8 x 6 inch frames.
    """

    speed_up: float = DEFAULT_SPEED_UP
    fps: int = DEFAULT_FPS
    trail: float = 20.0
    dpi: float = 80.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.speed_up) and self.speed_up > 0.0):
            raise ValueError(f"speed_up must be a positive number, got {self.speed_up!r}")
        if not (isinstance(self.fps, int) and 1 <= self.fps <= MAX_FPS):
            raise ValueError(f"fps must be a whole number from 1 to {MAX_FPS}, got {self.fps!r}")
        if not (math.isfinite(self.trail) and self.trail >= 0.0):
            raise ValueError(f"trail must be a non-negative number, got {self.trail!r}")
        if not (math.isfinite(self.dpi) and self.dpi > 0.0):
            raise ValueError(f"dpi must be positive, got {self.dpi!r}")

    def frame_count(self, duration: float) -> int:
        """Frames of a flight of ``duration`` [s]: one every ``speed_up / fps`` seconds of
        flight, from 0 to the end inclusive."""
        return math.floor(duration * self.fps / self.speed_up + 1e-9) + 1


def frame_samples(trajectory: Trajectory, options: AnimationOptions) -> np.ndarray:
    """The sample index shown in each frame: the sample nearest each frame's time, and
    the last sample in the last frame.

    Returns
    -------
    ndarray of int, shape (F,)
    """
    end = float(trajectory.time[-1])
    count = options.frame_count(end)
    times = np.arange(count) * (options.speed_up / options.fps)
    samples = np.clip(np.rint(times / trajectory.dt).astype(np.int64), 0, trajectory.time.size - 1)
    samples[-1] = trajectory.time.size - 1
    return samples


@dataclass(frozen=True)
class FlightAnimation:
    """The frames of an animation: a figure whose moving artists ``update`` sets.

    Attributes
    ----------
    figure : matplotlib.figure.Figure
        8 x 6 inches at ``options.dpi``. Gids: the UAVs' glyphs ``"aircraft"`` (one
        polygon per UAV, nose first), the closest pair's label ``"closest"``, each gauge's
        axes ``"gauge:<id>"`` and its wings-and-fin line ``"bank"``.
    update : callable
        ``update(frame)`` sets the artists to frame ``frame`` (0 to F - 1) and returns them.
    artists : tuple of matplotlib.artist.Artist
        The moving artists (everything else is drawn once).
    frame_samples : ndarray of int, shape (F,)
        The trajectory sample shown in each frame (:func:`frame_samples`).
    options : AnimationOptions
    """

    figure: Figure
    update: Callable[[int], list[Artist]]
    artists: tuple[Artist, ...]
    frame_samples: np.ndarray
    options: AnimationOptions

    @property
    def n_frames(self) -> int:
        """Number of frames F."""
        return int(self.frame_samples.size)

    def to_matplotlib(self) -> FuncAnimation:
        """The animation as a :class:`matplotlib.animation.FuncAnimation` (blitting), to
        show in a window or a notebook."""
        from matplotlib.animation import FuncAnimation

        return FuncAnimation(
            self.figure,
            self.update,
            frames=self.n_frames,
            init_func=lambda: self.update(0),
            blit=True,
            interval=1000.0 / self.options.fps,
            repeat=False,
            cache_frame_data=False,
        )


def _glyphs(position: FloatArray, course: FloatArray, length: FloatArray) -> FloatArray:
    """Aircraft outlines ``(K, V, 2)`` at ``position (K, 2)`` along ``course (K,)`` [rad],
    half as long as ``length (K,)`` [m] from centre to nose."""
    cos, sin = np.cos(course)[:, None], np.sin(course)[:, None]
    x = _GLYPH[None, :, 0] * length[:, None]
    y = _GLYPH[None, :, 1] * length[:, None]
    result: FloatArray = np.stack(
        (position[:, None, 0] + x * cos - y * sin, position[:, None, 1] + x * sin + y * cos),
        axis=-1,
    )
    return result


def _view(trajectory: Trajectory) -> tuple[FloatArray, FloatArray]:
    """Lower-left and upper-right corners of the map: agents, goals, obstacles within
    reach of them."""
    scenario = trajectory.scenario
    points = [trajectory.position.reshape(-1, 2)]
    points.extend(
        np.array([agent.goal, agent.start], dtype=np.float64) for agent in scenario.agents
    )
    low = np.min(np.concatenate(points), axis=0)
    high = np.max(np.concatenate(points), axis=0)
    span = float(np.max(high - low))
    margin = 0.08 * span + max((a.protected_radius for a in scenario.agents), default=0.0)
    if trajectory.n_obstacles:
        centre = 0.5 * (low + high)
        # obstacles near the agents' region widen the view a little, far ones do not
        static = trajectory.obstacle_position[0]
        radii = np.array([o.protected_radius for o in scenario.obstacles])
        near = np.all(np.abs(static - centre) <= 0.5 * span + 2.0 * margin, axis=1)
        if np.any(near):
            low = np.minimum(low, np.min(static[near] - radii[near, None], axis=0))
            high = np.maximum(high, np.max(static[near] + radii[near, None], axis=0))
    return low - margin, high + margin


def _pair_radii(trajectory: Trajectory) -> FloatArray:
    """Protected radius of each agent-body pair ``(N, N + M)``: the larger ``b`` of two
    agents, the obstacle's for an agent and an obstacle (as the metrics define them)."""
    radii = np.asarray(trajectory.scenario.body_radii(), dtype=np.float64)
    n = trajectory.n_agents
    result = np.broadcast_to(radii[None, :], (n, radii.size)).copy()
    result[:, :n] = np.maximum(radii[:n, None], radii[None, :n])
    return result


def animate_trajectory(
    trajectory: Trajectory,
    options: AnimationOptions | None = None,
    *,
    title: str | None = None,
) -> FlightAnimation:
    """An animation of a flown scenario (see the module's description).

    Parameters
    ----------
    trajectory : Trajectory
    options : AnimationOptions, optional
        Timing and drawing (default :class:`AnimationOptions`).
    title : str, optional
        Default: the scenario's name.

    Returns
    -------
    FlightAnimation
        Save it with :func:`save_animation`.

    Raises
    ------
    ValueError
        If the animation would have more than :data:`MAX_FRAMES` frames.
    """
    require_matplotlib()
    from matplotlib.collections import EllipseCollection, LineCollection, PolyCollection
    from matplotlib.colors import to_rgba

    from wingfield.viz.plots import agent_colours

    options = options or AnimationOptions()
    samples = frame_samples(trajectory, options)
    if samples.size > MAX_FRAMES:
        raise ValueError(
            f"the animation would have {samples.size} frames (at most {MAX_FRAMES}): "
            "raise the speed-up or lower the frame rate"
        )
    scenario = trajectory.scenario
    n_agents, n_obstacles = trajectory.n_agents, trajectory.n_obstacles
    gauges = min(n_agents, MAX_GAUGES)
    figure = new_figure(figsize=(8.0, 6.0), dpi=options.dpi)
    map_ax = figure.add_axes((0.09, 0.08, 0.70 if gauges else 0.88, 0.84))
    low, high = _view(trajectory)
    # widen the shorter side so that the equal-aspect map fills its box
    box = np.array([0.70 * 8.0 if gauges else 0.88 * 8.0, 0.84 * 6.0])
    centre, half = 0.5 * (low + high), 0.5 * (high - low)
    scale = max(half[0] / box[0], half[1] / box[1])
    low, high = centre - scale * box, centre + scale * box
    map_ax.set_xlim(low[0], high[0])
    map_ax.set_ylim(low[1], high[1])
    map_ax.set_aspect("equal", adjustable="box")
    map_ax.set_xlabel("east x [m]", fontsize=8)
    map_ax.set_ylabel("north y [m]", fontsize=8)
    map_ax.tick_params(labelsize=7)
    map_ax.grid(True, linewidth=0.4, alpha=0.4)
    map_ax.set_title(title if title is not None else scenario.name, fontsize=10)
    colours = [to_rgba(colour) for colour in agent_colours(n_agents)]
    span = float(np.max(high - low))
    agent_radii = np.array([agent.protected_radius for agent in scenario.agents])
    agent_length = np.maximum(0.8 * agent_radii, 0.015 * span)

    # what does not move: desired paths, goals
    for index, agent in enumerate(scenario.agents):
        start, goal = np.asarray(agent.start), np.asarray(agent.goal)
        map_ax.plot(*np.stack((start, goal)).T, "--", color=colours[index], alpha=0.3, lw=0.8)
        map_ax.plot(*goal, marker="*", color=colours[index], markersize=9, markeredgecolor="k")

    # obstacles: circles, and glyphs for the moving ones
    moving = np.array([not o.static for o in scenario.obstacles], dtype=bool)
    obstacle_radii = np.array([o.protected_radius for o in scenario.obstacles], dtype=float)
    # (T, M): an intruder replaying a recorded track turns with it
    obstacle_velocity = trajectory.body_velocity[:, len(scenario.agents) :]
    obstacle_course = np.arctan2(obstacle_velocity[..., 1], obstacle_velocity[..., 0])
    obstacle_circles = EllipseCollection(
        2.0 * obstacle_radii,
        2.0 * obstacle_radii,
        np.zeros(n_obstacles),
        units="xy",
        offsets=trajectory.obstacle_position[0].reshape(-1, 2),
        offset_transform=map_ax.transData,
        facecolors=to_rgba(_OBSTACLE_COLOUR, 0.2),
        edgecolors=to_rgba(_OBSTACLE_COLOUR, 0.6),
        linewidths=0.6,
    )
    map_ax.add_collection(obstacle_circles)
    intruder_length = np.maximum(0.5 * obstacle_radii[moving], 0.012 * span)
    intruders = PolyCollection(
        [],
        facecolors=to_rgba(_OBSTACLE_COLOUR, 0.9),
        edgecolors="none",
    )
    map_ax.add_collection(intruders)

    # agents: circles, trails, glyphs
    agent_circles = EllipseCollection(
        2.0 * agent_radii,
        2.0 * agent_radii,
        np.zeros(n_agents),
        units="xy",
        offsets=trajectory.position[0],
        offset_transform=map_ax.transData,
        facecolors=[(*colour[:3], 0.08) for colour in colours],
        edgecolors=[(*colour[:3], 0.7) for colour in colours],
        linewidths=0.8,
    )
    map_ax.add_collection(agent_circles)
    trails = [LineCollection([], linewidths=1.6) for _ in range(n_agents)]
    for trail in trails:
        map_ax.add_collection(trail)
    glyphs = PolyCollection(
        [], facecolors=colours, edgecolors="black", linewidths=0.5, zorder=5, gid="aircraft"
    )
    map_ax.add_collection(glyphs)
    (closest_line,) = map_ax.plot([], [], color=_HIGHLIGHT_COLOUR, linewidth=1.4, zorder=6)
    closest_text = map_ax.text(
        0.02,
        0.02,
        "",
        transform=map_ax.transAxes,
        fontsize=8,
        color=_HIGHLIGHT_COLOUR,
        gid="closest",
    )
    clock = map_ax.text(
        0.02,
        0.97,
        "",
        transform=map_ax.transAxes,
        fontsize=9,
        va="top",
        family="monospace",
        bbox={"facecolor": "white", "alpha": 0.7, "edgecolor": "none"},
    )

    # bank gauges, seen from behind: wings and fin tilted by the bank over a scale of
    # the bank limit
    needles = []
    readings = []
    height = 0.84 / max(gauges, 1)
    for index in range(gauges):
        agent = scenario.agents[index]
        ax = figure.add_axes(
            (0.81, 0.92 - (index + 1) * height + 0.005, 0.18, height - 0.01),
            gid=f"gauge:{agent.id}",
        )
        ax.set_xlim(-1.3, 1.3)
        ax.set_ylim(-0.75, 1.35)
        ax.set_aspect("equal")
        ax.axis("off")
        limit = agent.vehicle.max_bank
        arc = np.linspace(math.pi / 2 - limit, math.pi / 2 + limit, 30)
        ax.plot(np.cos(arc), np.sin(arc), color="0.55", linewidth=1.0)
        for angle in (math.pi / 2 - limit, math.pi / 2, math.pi / 2 + limit):
            colour = "0.55" if angle == math.pi / 2 else _HIGHLIGHT_COLOUR
            ax.plot(
                [0.88 * math.cos(angle), 1.1 * math.cos(angle)],
                [0.88 * math.sin(angle), 1.1 * math.sin(angle)],
                color=colour,
                linewidth=1.0,
            )
        (needle,) = ax.plot(
            [], [], color=colours[index], linewidth=2.2, solid_capstyle="round", gid="bank"
        )
        needles.append(needle)
        # the id is drawn once; only the number changes
        ax.text(-0.1, -0.55, agent.id, ha="right", va="center", fontsize=7, color=colours[index])
        readings.append(
            ax.text(0.0, -0.55, "", ha="left", va="center", fontsize=7, color=colours[index])
        )

    pair_radii = _pair_radii(trajectory)
    eye = np.eye(n_agents, n_agents + n_obstacles, dtype=bool)
    ids = scenario.body_ids
    times = trajectory.time
    base_colours = np.array(colours)
    trail_samples = round(options.trail / trajectory.dt)
    artists = [obstacle_circles, intruders, agent_circles, *trails, glyphs, closest_line]
    artists.extend([closest_text, clock, *needles, *readings])

    def update(frame: int) -> list[Any]:
        sample = int(samples[frame])
        position = trajectory.position[sample]
        obstacles = trajectory.obstacle_position[sample]
        if n_obstacles:
            obstacle_circles.set_offsets(obstacles)
            if np.any(moving):
                intruders.set_verts(
                    list(
                        _glyphs(
                            obstacles[moving], obstacle_course[sample][moving], intruder_length
                        )
                    )
                )
        agent_circles.set_offsets(position)
        glyphs.set_verts(list(_glyphs(position, trajectory.course[sample], agent_length)))
        for index, trail in enumerate(trails):
            first = max(0, sample - trail_samples)
            stride = max(1, (sample - first) // _TRAIL_SEGMENTS)
            rows = np.arange(first, sample + 1, stride)
            if rows[-1] != sample:
                rows = np.append(rows, sample)
            path = trajectory.position[rows, index]
            segments = np.stack((path[:-1], path[1:]), axis=1)
            age = (times[sample] - times[rows[1:]]) / max(options.trail, 1e-9)
            colour = np.repeat(base_colours[index][None], len(segments), axis=0)
            colour[:, 3] = np.clip(1.0 - age, 0.05, 1.0)
            trail.set_segments(list(segments))
            trail.set_color(list(map(tuple, colour)))
        # the closest pair among the bodies flying
        # flying at this sample, or arriving at it
        flying = trajectory.active[sample] | trajectory.active[max(sample - 1, 0)]
        bodies = np.concatenate((position, obstacles), axis=0)
        offset = position[:, None, :] - bodies[None, :, :]
        ratio = np.hypot(offset[..., 0], offset[..., 1]) / pair_radii
        counted = flying[:, None] & np.concatenate((flying, np.ones(n_obstacles, bool)))[None]
        ratio = np.where(counted & ~eye, ratio, np.inf)
        edge = np.array([(*c[:3], 0.7) for c in colours])
        if ratio.size and np.isfinite(np.min(ratio)) and np.min(ratio) < HIGHLIGHT_RATIO:
            first, second = (int(i) for i in np.unravel_index(int(np.argmin(ratio)), ratio.shape))
            closest_line.set_data(
                [position[first, 0], bodies[second, 0]], [position[first, 1], bodies[second, 1]]
            )
            closest_text.set_text(
                f"closest: {ids[first]}\u2013{ids[second]} {ratio[first, second]:.2f} b"
            )
            edge[first] = to_rgba(_HIGHLIGHT_COLOUR)
            if second < n_agents:
                edge[second] = to_rgba(_HIGHLIGHT_COLOUR)
        else:
            closest_line.set_data([], [])
            closest_text.set_text("")
        agent_circles.set_edgecolor(list(map(tuple, edge)))
        clock.set_text(f"t = {times[sample]:6.1f} s  (\u00d7{options.speed_up:g})")
        for index, (needle, reading) in enumerate(zip(needles, readings, strict=True)):
            bank = float(trajectory.bank[sample, index])
            # a left (positive) bank lowers the left wing: wings and fin turn
            # counter-clockwise
            cos, sin = math.cos(bank), math.sin(bank)
            wings_x, wings_y = 0.75 * cos, 0.75 * sin
            fin_x, fin_y = -0.95 * sin, 0.95 * cos
            needle.set_data([-wings_x, wings_x, 0.0, fin_x], [-wings_y, wings_y, 0.0, fin_y])
            reading.set_text(f"{round(math.degrees(bank)) + 0:+d}\u00b0")
        return artists

    for artist in artists:
        artist.set_animated(True)
    return FlightAnimation(
        figure=figure,
        update=update,
        artists=tuple(artists),
        frame_samples=samples,
        options=options,
    )


def ffmpeg_path() -> str | None:
    """The ffmpeg to write MP4 with: matplotlib's (``animation.ffmpeg_path``, else
    ``ffmpeg`` on the ``PATH``), else the one ``imageio-ffmpeg`` ships; ``None`` if none."""
    import shutil

    matplotlib = require_matplotlib()
    configured = str(matplotlib.rcParams["animation.ffmpeg_path"])
    found = shutil.which(configured)
    if found:
        return found
    try:
        import imageio_ffmpeg
    except ImportError:
        return None
    try:
        return str(imageio_ffmpeg.get_ffmpeg_exe())
    except RuntimeError:  # pragma: no cover - a broken install
        return None


def _gif_writer(fps: int) -> Any:
    """A matplotlib movie writer of GIFs that takes each frame from the canvas as it
    stands (drawn by blitting), rather than drawing the whole figure again."""
    from matplotlib.animation import AbstractMovieWriter
    from PIL import Image

    class CanvasGifWriter(AbstractMovieWriter):
        def setup(self, fig: Figure, outfile: str | Path, dpi: float | None = None) -> None:
            super().setup(fig, outfile, dpi)
            self.frames: list[Any] = []

        def grab_frame(self, **savefig_kwargs: Any) -> None:
            canvas: Any = self.fig.canvas
            width, height = canvas.get_width_height(physical=True)
            frame = Image.frombuffer("RGBA", (width, height), canvas.buffer_rgba())
            # an adaptive palette per frame, made here in C: the encoder only compresses
            self.frames.append(frame.convert("RGB").quantize(colors=128, method=2))

        def finish(self) -> None:
            self.frames[0].save(
                self.outfile,
                format="GIF",
                save_all=True,
                append_images=self.frames[1:],
                duration=round(1000.0 / self.fps),
                loop=0,
            )

    return CanvasGifWriter(fps=fps)


def save_animation(animation: FlightAnimation, path: str | os.PathLike[str]) -> Path:
    """Write an animation atomically, a GIF or an MP4.

    A GIF is drawn by blitting: the figure without its moving artists is drawn once, and
    each frame restores it and draws the moving artists over it. An MP4 goes through
    matplotlib's :class:`~matplotlib.animation.FFMpegWriter`, which draws each frame
    whole.

    Parameters
    ----------
    animation : FlightAnimation
    path : path-like
        ``.gif`` (Pillow) or ``.mp4`` (H.264, with the ffmpeg of :func:`ffmpeg_path`).

    Returns
    -------
    Path

    Raises
    ------
    ValueError
        Another suffix.
    RuntimeError
        An MP4 without an ffmpeg.
    """
    matplotlib = require_matplotlib()
    from matplotlib.animation import FFMpegWriter

    from wingfield.atomic import atomic_path

    target = Path(path)
    options = animation.options
    figure = animation.figure
    canvas: Any = figure.canvas  # an Agg canvas (new_figure)
    suffix = target.suffix.lower()
    if suffix == ".gif":
        writer = _gif_writer(options.fps)
        with atomic_path(target, keep_suffix=True) as temporary:
            canvas.draw()  # everything but the moving artists
            background = canvas.copy_from_bbox(figure.bbox)
            with writer.saving(figure, str(temporary), options.dpi):
                for frame in range(animation.n_frames):
                    canvas.restore_region(background)
                    for artist in animation.update(frame):
                        figure.draw_artist(artist)
                    writer.grab_frame()
        return target
    if suffix != ".mp4":
        raise ValueError(f"cannot save an animation as {suffix!r} ({target}); use .gif or .mp4")
    executable = ffmpeg_path()
    if executable is None:
        raise RuntimeError("an MP4 needs ffmpeg: pip install 'wingfield[video]'")
    for artist in animation.artists:
        artist.set_animated(False)  # drawn with the rest of each frame
    try:
        with (
            matplotlib.rc_context({"animation.ffmpeg_path": executable}),
            atomic_path(target, keep_suffix=True) as temporary,
        ):
            writer = FFMpegWriter(
                fps=options.fps, codec="h264", extra_args=["-pix_fmt", "yuv420p"]
            )
            with writer.saving(figure, str(temporary), options.dpi):
                for frame in range(animation.n_frames):
                    animation.update(frame)
                    writer.grab_frame()
    finally:
        for artist in animation.artists:
            artist.set_animated(True)
    return target


def write_animations(
    trajectory: Trajectory,
    path: str | os.PathLike[str],
    options: AnimationOptions | None = None,
    *,
    video: bool | None = None,
    title: str | None = None,
) -> list[Path]:
    """Animate a flight and write it as ``PATH.gif``, and as ``PATH.mp4`` with ffmpeg.

    Parameters
    ----------
    trajectory : Trajectory
    path : path-like
        The files' path without a suffix.
    options : AnimationOptions, optional
    video : bool, optional
        Write the MP4: ``None`` (default) when :func:`ffmpeg_path` finds an ffmpeg.
    title : str, optional
        Default: the scenario's name.

    Returns
    -------
    list of Path
        The GIF, then the MP4 if written.
    """
    animation = animate_trajectory(trajectory, options, title=title)
    stem = Path(path)
    written = [save_animation(animation, stem.with_name(stem.name + ".gif"))]
    if video or (video is None and ffmpeg_path() is not None):
        written.append(save_animation(animation, stem.with_name(stem.name + ".mp4")))
    return written
