"""Guidance: compose the fields into a course command and a bank command.

One guidance call turns a snapshot of the world into commands (eqs. 2-3 of the paper):

1. the net force ``F = F_att + sum_i F_rep,i`` on each UAV, from the attraction toward its
   goal and the repulsion of every other body (other UAVs are moving obstacles);
2. the course command ``psi_cmd = atan2(F_y, F_x)``; the airspeed stays constant;
3. the bank command ``phi_cmd = atan(V k_psi wrap(psi_cmd - psi) / g)``, saturated at
   ``max_bank``.

Signs: course is measured from east, counter-clockwise, and ``psi' = (g/V) tan(phi)``, so
a positive bank turns the UAV counter-clockwise (to its left) and a negative bank to its
right. A heading error of exactly half a turn wraps to ``-pi``: a right turn.

The head-on tie-break (the rules of the air, ICAO Annex 2: when two aircraft approach
head-on, each alters its heading to the right). In an exactly head-on encounter the
repulsion has no lateral part by symmetry and the UAV would fly straight in. With
``head_on_tie_break`` on, a UAV that is closing on a body (``xi > 0``) and lies within
``tie_break_band * b`` of the line through the body along the relative velocity is treated
as if it were on the right-hand edge of that band, so that it passes with the body on its
left. Two UAVs that both run the law make the same choice, and so turn apart. Outside
the band the field is the paper's.

Jitter suppression (``jitter_suppression``, on by default; the paper's stated limit). In
dense traffic the raw law chatters between the two bank limits, step after step, for two
reasons that the measurements of ``docs/reproduction.md`` separate:

* when the net force points behind the UAV, the heading error sits near half a turn, where
  ``wrap`` jumps from ``+pi`` to ``-pi``: the command flips between full left and full right
  bank (a sliding mode that a finer time step only makes faster);
* close to small, moving bodies the field turns quickly with position, and the command
  follows it from one step to the next.

Two stages remove it. The bank command is tapered to zero over the last
``reversal_taper`` radians before half a turn, so that it is continuous where the wrap is
not (the same turn direction as before away from that region; a UAV exactly facing away
keeps its wings level until the error leaves the region, which it does because straight
flight there is unstable). Then the command passes through a first-order lag of time
constant ``command_filter_time``, discretised exactly for a command held over each step.
The lag is the only state of the guidance law: a :class:`GuidanceMemory` that the
simulator carries from step to step (:func:`guidance_step`).

Everything here is a pure function of arrays: agents along axis ``-2`` of positions
``(..., N, 2)``, bodies along the axis before the vector of ``(..., N, K, 2)`` pair arrays.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from wingfield._validation import require_choice, require_non_negative, require_positive
from wingfield.angles import wrap_angle
from wingfield.fields._vectors import FloatArray, as_vectors, norm, stack
from wingfield.fields.attraction import bounded_attraction, linear_attraction
from wingfield.fields.cauchy import (
    DEFAULT_GAMMA,
    DEFAULT_K_REP0,
    FORCE_FORMS,
    adaptive_gains,
    cauchy_force,
    closing_cosine,
    ellipse_force,
    relative_velocity_angle,
)
from wingfield.fields.khatib import khatib_force
from wingfield.fields.vector_field import (
    DEFAULT_COURSE_AT_INFINITY,
    DEFAULT_K_PATH,
    straight_line_course,
)

__all__ = [
    "ATTRACTIONS",
    "CONTOURS",
    "GRAVITY",
    "METHODS",
    "GuidanceMemory",
    "GuidanceParams",
    "attractive_force",
    "bank_command",
    "course_command",
    "filter_bank_command",
    "guidance_commands",
    "guidance_step",
    "initial_guidance_memory",
    "repulsive_force",
    "right_of_way_position",
]

#: Standard gravity [m/s^2].
GRAVITY = 9.80665
#: Repulsion laws: the paper's Cauchy field, Khatib's classic field, or none (unmitigated).
METHODS: tuple[str, ...] = ("cauchy", "khatib", "none")
#: Contours of the Cauchy field: the paper's velocity-adaptive ellipse, or circles of its
#: semi-minor axis (a = b) or of its semi-major axis (b = a).
CONTOURS: tuple[str, ...] = ("ellipse", "circular", "circular-major")
#: Attraction laws: the linear pull capped in size, the literal linear pull of eq. 5, or
#: Nelson's straight-line vector field from the start to the goal.
ATTRACTIONS: tuple[str, ...] = ("bounded", "linear", "path")


@dataclass(frozen=True, kw_only=True)
class GuidanceParams:
    """Parameters of one guidance law, validated at construction.

    Parameters
    ----------
    method : {"cauchy", "khatib", "none"}
        Repulsion law. ``"none"`` flies to the goal ignoring everything (unmitigated).
    form : {"gradient", "paper"}
        Cauchy force form (see :func:`wingfield.fields.cauchy_force`).
    contours : {"ellipse", "circular", "circular-major"}
        ``"ellipse"``: the paper's adaptive ellipse (``a = b (1.734 + xi)``).
        ``"circular"``: the same adaptive amplitude on circles of radius ``b``;
        ``"circular-major"``: on circles of radius ``a`` (the ellipse's reach ahead, all
        round). The comparisons of the paper's main claim (a smaller deviation from the
        path with the ellipse).
    attraction : {"bounded", "linear", "path"}
        Attraction law (see :data:`ATTRACTIONS`).
    k_att : float
        Attraction gain of eq. 4 [1/m] (the paper's 0.008).
    max_attraction : float
        Cap on the attraction's size for ``"bounded"``, and its size for ``"path"``.
    k_rep0 : float
        Base amplitude of the Cauchy field (the paper's 30).
    gamma : float
        ``Gamma`` of eq. 9 (the paper's 0.34).
    max_bank : float
        Bank limit [rad] (default 35 degrees).
    heading_gain : float
        ``k_psi`` of the heading-to-bank law [1/s].
    head_on_tie_break : bool
        Apply the rules-of-the-air tie-break (see the module docstring).
    tie_break_band : float
        Half-width of the tie-break band, as a fraction of the body's ``b``.
    khatib_gain : float
        Khatib's ``eta`` in units of ``b^3``: the force at distance ``b`` is
        ``khatib_gain (1 - b / rho0)``.
    khatib_influence : float
        Khatib's ``rho0`` in units of ``b``.
    course_at_infinity : float
        ``chi_inf`` of the straight-line vector field [rad].
    k_path : float
        ``k_path`` of the straight-line vector field [1/m].
    jitter_suppression : bool
        Taper the bank command near a half-turn heading error and pass it through a
        first-order lag (see the module docstring); off gives the paper's law exactly.
    reversal_taper : float
        [rad] Width of the taper before a half-turn heading error.
    command_filter_time : float
        [s] Time constant of the lag on the bank command.
    reference_radius : float
        [m] The repulsion of a body whose ``b`` exceeds this is multiplied by
        ``b / reference_radius``, so that its peak on the minor axis is never weaker than
        that of a body of this size. The Cauchy force peaks at about ``1.125 k_rep / b``;
        the paper tuned ``k_rep0 = 30`` for ``b = 30 m``, and without the scaling a large
        body's peak falls below the attraction (for ``b = 100 m`` it is 0.68 against 1)
        and a fast intruder breaks through. The shape of the field is unchanged. 0 turns
        the scaling off (the paper's literal balance).
    """

    method: str = "cauchy"
    form: str = "gradient"
    contours: str = "ellipse"
    attraction: str = "bounded"
    k_att: float = 0.008
    max_attraction: float = 1.0
    k_rep0: float = DEFAULT_K_REP0
    gamma: float = DEFAULT_GAMMA
    max_bank: float = math.radians(35.0)
    heading_gain: float = 0.8
    head_on_tie_break: bool = True
    tie_break_band: float = 0.1
    khatib_gain: float = 3.0
    khatib_influence: float = 3.0
    course_at_infinity: float = DEFAULT_COURSE_AT_INFINITY
    k_path: float = DEFAULT_K_PATH
    reference_radius: float = 30.0
    jitter_suppression: bool = True
    reversal_taper: float = 1.5
    command_filter_time: float = 0.3

    def __post_init__(self) -> None:
        require_choice("method", self.method, METHODS)
        require_choice("form", self.form, FORCE_FORMS)
        require_choice("contours", self.contours, CONTOURS)
        require_choice("attraction", self.attraction, ATTRACTIONS)
        for name in ("k_att", "max_attraction", "gamma", "heading_gain", "khatib_gain"):
            require_positive(name, getattr(self, name))
        for name in ("k_rep0", "tie_break_band", "reference_radius", "command_filter_time"):
            require_non_negative(name, getattr(self, name))
        if self.khatib_influence <= 1.0 or not math.isfinite(self.khatib_influence):
            raise ValueError(
                f"khatib_influence must be finite and above 1, got {self.khatib_influence!r}"
            )
        if not 0.0 < self.max_bank < 0.5 * math.pi:
            raise ValueError(f"max_bank must lie in (0, pi/2) rad, got {self.max_bank!r}")
        if not 0.0 < self.course_at_infinity <= 0.5 * math.pi:
            raise ValueError(
                f"course_at_infinity must lie in (0, pi/2] rad, got {self.course_at_infinity!r}"
            )
        require_positive("k_path", self.k_path)
        if not 0.0 <= self.reversal_taper <= math.pi:
            raise ValueError(
                f"reversal_taper must lie in [0, pi] rad, got {self.reversal_taper!r}"
            )


@dataclass(frozen=True)
class GuidanceMemory:
    """What the guidance law remembers from one step to the next.

    Parameters
    ----------
    bank_command : ndarray, shape (..., N)
        The last bank command each UAV was given [rad]; NaN before the first (the lag then
        starts at the first raw command, so a run does not begin with a transient).
    """

    bank_command: FloatArray


def initial_guidance_memory(shape: int | tuple[int, ...]) -> GuidanceMemory:
    """The memory of UAVs that have not been commanded yet.

    Parameters
    ----------
    shape : int or tuple of int
        The batch shape of the UAVs, ``(..., N)``.

    Returns
    -------
    GuidanceMemory
    """
    return GuidanceMemory(np.full(shape, np.nan))


def right_of_way_position(
    rel_pos: ArrayLike, rel_vel: ArrayLike, b: ArrayLike, band: float
) -> FloatArray:
    """Apply the head-on tie-break to relative positions.

    Parameters
    ----------
    rel_pos : array_like, shape (..., 2)
        ``p_uav - p_obs`` [m].
    rel_vel : array_like, shape (..., 2)
        ``v_uav - v_obs`` [m/s].
    b : array_like, shape (...)
        The body's semi-minor axis [m].
    band : float
        Half-width of the band as a fraction of ``b``.

    Returns
    -------
    ndarray, shape (..., 2)
        ``rel_pos``, except where the UAV is closing (``xi > 0``) and within ``band * b``
        of the line along the relative velocity: there it is moved across that line to
        the right-hand edge of the band (lateral coordinate ``Y = band * b``).

    Examples
    --------
    Exactly head-on, flying east at a body 200 m ahead: the UAV is seen 3 m to the right
    (south) of the line, so the field pushes it further right.

    >>> right_of_way_position([-200.0, 0.0], [15.0, 0.0], 30.0, 0.1) + 0.0
    array([-200.,   -3.])
    """
    pos = as_vectors(rel_pos, "rel_pos")
    vel = as_vectors(rel_vel, "rel_vel")
    pos, vel = np.broadcast_arrays(pos, vel)
    theta = relative_velocity_angle(pos, vel)
    xi = closing_cosine(pos, vel)
    right_normal = stack(np.sin(theta), -np.cos(theta))
    lateral = np.sum(pos * right_normal, axis=-1)
    edge = band * np.asarray(b, dtype=np.float64)
    inside = (xi > 0.0) & (np.abs(lateral) < edge) & (norm(vel) > 0.0)
    shift = np.where(inside, edge - lateral, 0.0)
    result: FloatArray = pos + shift[..., None] * right_normal
    return result


def repulsive_force(
    rel_pos: ArrayLike,
    rel_vel: ArrayLike,
    b: ArrayLike,
    mask: ArrayLike,
    params: GuidanceParams,
) -> FloatArray:
    """Sum of the repulsive forces of all bodies on each UAV.

    Parameters
    ----------
    rel_pos : array_like, shape (..., K, 2)
        ``p_uav - p_body`` for each of K bodies [m].
    rel_vel : array_like, shape (..., K, 2)
        ``v_uav - v_body`` [m/s].
    b : array_like, shape (..., K)
        Each body's protected radius [m], positive.
    mask : array_like of bool, shape (..., K)
        Which bodies count (false: the UAV itself, bodies no longer simulated).
    params : GuidanceParams

    Returns
    -------
    ndarray, shape (..., 2)
    """
    pos = as_vectors(rel_pos, "rel_pos")
    vel = as_vectors(rel_vel, "rel_vel")
    radius = np.asarray(b, dtype=np.float64)
    counted = np.asarray(mask, dtype=bool)
    if params.method == "none":
        return np.zeros((*np.broadcast_shapes(pos.shape, vel.shape)[:-2], 2))
    if params.method == "khatib":
        forces = khatib_force(
            pos,
            params.khatib_influence * radius,
            gain=params.khatib_gain * radius**3,
        )
    else:
        if params.head_on_tie_break and params.tie_break_band > 0.0:
            pos = right_of_way_position(pos, vel, radius, params.tie_break_band)
        if params.contours != "ellipse":
            k_rep, a = adaptive_gains(closing_cosine(pos, vel), radius, k_rep0=params.k_rep0)
            circle = radius if params.contours == "circular" else a
            forces = ellipse_force(
                pos,
                relative_velocity_angle(pos, vel),
                circle,
                circle,
                k_rep,
                gamma=params.gamma,
                form=params.form,  # type: ignore[arg-type]
            )
        else:
            forces = cauchy_force(
                pos,
                vel,
                radius,
                k_rep0=params.k_rep0,
                gamma=params.gamma,
                form=params.form,  # type: ignore[arg-type]
            )
    if params.reference_radius > 0.0:
        forces = forces * np.maximum(1.0, radius / params.reference_radius)[..., None]
    result: FloatArray = np.sum(np.where(counted[..., None], forces, 0.0), axis=-2)
    return result


def attractive_force(
    position: ArrayLike,
    goal: ArrayLike,
    path_start: ArrayLike,
    params: GuidanceParams,
) -> FloatArray:
    """The attraction toward each UAV's goal.

    Parameters
    ----------
    position, goal, path_start : array_like, shape (..., 2)
        ENU positions [m]; ``path_start`` is where the desired straight path begins
        (used by ``attraction="path"``).
    params : GuidanceParams

    Returns
    -------
    ndarray, shape (..., 2)
    """
    if params.attraction == "linear":
        return linear_attraction(position, goal, k_att=params.k_att)
    if params.attraction == "bounded":
        return bounded_attraction(
            position, goal, k_att=params.k_att, max_force=params.max_attraction
        )
    start = as_vectors(path_start, "path_start")
    offset = as_vectors(goal, "goal") - start
    line_course = np.arctan2(offset[..., 1], offset[..., 0])
    course = straight_line_course(
        position,
        start,
        line_course,
        course_at_infinity=params.course_at_infinity,
        k_path=params.k_path,
    )
    return params.max_attraction * stack(np.cos(course), np.sin(course))


def course_command(force: ArrayLike, course: ArrayLike) -> FloatArray:
    """The course along the net force, eq. 3.

    Parameters
    ----------
    force : array_like, shape (..., 2)
        Net force.
    course : array_like, shape (...)
        Current course [rad]; kept where the net force is exactly zero.

    Returns
    -------
    ndarray, shape (...)
        ``atan2(F_y, F_x)`` [rad].
    """
    net = as_vectors(force, "force")
    along = np.arctan2(net[..., 1], net[..., 0])
    return np.where(norm(net) > 0.0, along, np.asarray(course, dtype=np.float64))


def bank_command(
    course_cmd: ArrayLike,
    course: ArrayLike,
    airspeed: ArrayLike,
    params: GuidanceParams,
    *,
    gravity: float = GRAVITY,
) -> FloatArray:
    """Heading to bank: ``atan(V k_psi wrap(psi_cmd - psi) / g)``, saturated at ``max_bank``.

    Parameters
    ----------
    course_cmd, course : array_like, shape (...)
        Commanded and current course [rad].
    airspeed : array_like, shape (...)
        [m/s]
    params : GuidanceParams
    gravity : float
        [m/s^2]

    Returns
    -------
    ndarray, shape (...)
        Bank command [rad]; positive turns counter-clockwise. With ``jitter_suppression``
        it is tapered linearly to zero over the last ``reversal_taper`` radians of heading
        error before half a turn (the lag of :func:`filter_bank_command` comes after).

    Examples
    --------
    Without jitter suppression, a course error of exactly half a turn is resolved as a
    right turn; with it, the command is continuous there, and zero:

    >>> paper = GuidanceParams(jitter_suppression=False)
    >>> float(bank_command(np.pi, 0.0, 15.0, paper)) == -paper.max_bank
    True
    >>> float(bank_command(np.pi, 0.0, 15.0, GuidanceParams()))
    0.0
    """
    error = wrap_angle(
        np.asarray(course_cmd, dtype=np.float64) - np.asarray(course, dtype=np.float64)
    )
    bank = np.arctan(
        np.asarray(airspeed, dtype=np.float64) * params.heading_gain * error / gravity
    )
    result: FloatArray = np.clip(bank, -params.max_bank, params.max_bank)
    if params.jitter_suppression and params.reversal_taper > 0.0:
        result = result * np.clip((np.pi - np.abs(error)) / params.reversal_taper, 0.0, 1.0)
    return result


def filter_bank_command(
    bank_cmd: ArrayLike, memory: GuidanceMemory, params: GuidanceParams, dt: float
) -> tuple[FloatArray, GuidanceMemory]:
    """The first-order lag of jitter suppression on the bank command.

    Parameters
    ----------
    bank_cmd : array_like, shape (..., N)
        This step's command from :func:`bank_command` [rad].
    memory : GuidanceMemory
        Last step's commands (NaN: none yet, the raw command passes).
    params : GuidanceParams
        Without ``jitter_suppression`` or with ``command_filter_time = 0`` the command
        passes unchanged.
    dt : float
        [s] How long the command is held.

    Returns
    -------
    command : ndarray, shape (..., N)
        ``c_prev + (1 - exp(-dt / tau)) (bank_cmd - c_prev)`` [rad]: the lag's output for
        a command held over the step.
    memory : GuidanceMemory
        Holding ``command``.

    Examples
    --------
    >>> p = GuidanceParams(command_filter_time=0.3)
    >>> first, memory = filter_bank_command([0.5], initial_guidance_memory(1), p, 0.05)
    >>> second, _ = filter_bank_command([-0.5], memory, p, 0.05)
    >>> first.tolist(), round(float(second[0]), 4)
    ([0.5], 0.3465)
    """
    raw = np.asarray(bank_cmd, dtype=np.float64)
    previous = np.broadcast_to(memory.bank_command, raw.shape)
    if not params.jitter_suppression or params.command_filter_time == 0.0:
        command = raw
    else:
        weight = -math.expm1(-dt / params.command_filter_time)
        command = np.where(np.isnan(previous), raw, previous + weight * (raw - previous))
    return command, GuidanceMemory(command)


def guidance_commands(
    position: ArrayLike,
    velocity: ArrayLike,
    goal: ArrayLike,
    path_start: ArrayLike,
    body_position: ArrayLike,
    body_velocity: ArrayLike,
    body_radius: ArrayLike,
    body_mask: ArrayLike,
    params: GuidanceParams,
) -> tuple[FloatArray, FloatArray]:
    """Net force and course command for N UAVs among K bodies, from one snapshot.

    Parameters
    ----------
    position, velocity : array_like, shape (..., N, 2)
        The UAVs' positions [m] and velocities [m/s].
    goal, path_start : array_like, shape (..., N, 2)
        Their goals and the starts of their desired paths [m].
    body_position, body_velocity : array_like, shape (..., K, 2)
        Every body that repels (other UAVs, static and moving obstacles).
    body_radius : array_like, shape (..., K)
        The bodies' protected radii [m].
    body_mask : array_like of bool, shape (..., N, K)
        Which body counts for which UAV (false on the UAV itself).
    params : GuidanceParams

    Returns
    -------
    force : ndarray, shape (..., N, 2)
    course_cmd : ndarray, shape (..., N)
        [rad]
    """
    pos = as_vectors(position, "position")
    vel = as_vectors(velocity, "velocity")
    bodies = as_vectors(body_position, "body_position")
    body_vel = as_vectors(body_velocity, "body_velocity")
    rel_pos = pos[..., :, None, :] - bodies[..., None, :, :]
    rel_vel = vel[..., :, None, :] - body_vel[..., None, :, :]
    radius = np.broadcast_to(
        np.asarray(body_radius, dtype=np.float64)[..., None, :], rel_pos.shape[:-1]
    )
    force = attractive_force(pos, goal, path_start, params) + repulsive_force(
        rel_pos, rel_vel, radius, body_mask, params
    )
    course = np.arctan2(vel[..., 1], vel[..., 0])
    return force, course_command(force, course)


def guidance_step(
    position: ArrayLike,
    velocity: ArrayLike,
    course: ArrayLike,
    airspeed: ArrayLike,
    goal: ArrayLike,
    path_start: ArrayLike,
    body_position: ArrayLike,
    body_velocity: ArrayLike,
    body_radius: ArrayLike,
    body_mask: ArrayLike,
    params: GuidanceParams,
    memory: GuidanceMemory,
    dt: float,
    *,
    gravity: float = GRAVITY,
) -> tuple[FloatArray, GuidanceMemory]:
    """One guidance call of the simulator: the bank commands and the next memory.

    :func:`guidance_commands`, then :func:`bank_command`, then
    :func:`filter_bank_command`.

    Parameters
    ----------
    position, velocity, goal, path_start, body_position, body_velocity, body_radius,
    body_mask, params
        As for :func:`guidance_commands`.
    course : array_like, shape (..., N)
        The UAVs' courses [rad].
    airspeed : array_like, shape (..., N)
        [m/s]
    memory : GuidanceMemory
        From the previous call (or :func:`initial_guidance_memory`).
    dt : float
        [s] How long the commands will be held.
    gravity : float
        [m/s^2]

    Returns
    -------
    bank_cmd : ndarray, shape (..., N)
        [rad]
    memory : GuidanceMemory
    """
    _, course_cmd = guidance_commands(
        position,
        velocity,
        goal,
        path_start,
        body_position,
        body_velocity,
        body_radius,
        body_mask,
        params,
    )
    raw = bank_command(course_cmd, course, airspeed, params, gravity=gravity)
    return filter_bank_command(raw, memory, params, dt)
