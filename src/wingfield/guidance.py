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

The near boost (``near_boost``, ``near_reach``). The Cauchy force of a body peaks at about
``1.1 k_rep0 / b`` on its minor axis, barely above the bounded attraction (1 with the
paper's ``k_rep0 = 30`` and ``b = 30 m``), so that in a crowd a UAV converging slowly on
another, or trailing it, is held off only by a repulsion that just balances its pull to
the goal. Near a body its repulsion is multiplied by
``1 + near_boost clip((R^2 - r^2) / (R^2 - 1), 0, 1)``, ``r = |rel_pos| / b``,
``R = near_reach``: ``1 + near_boost`` within ``b``, falling to 1 at ``R b``, the paper's
field beyond. The factor depends on the distance alone, so the pair force stays odd
(``F(-p, -v) = -F(p, v)``) and far away nothing changes (the compiled engine's cutoff
lies about 53 b out). Measured on random traffic of 1000 UAVs, see the performance notes.

Jitter suppression (``jitter_suppression``, on by default; the paper's stated limit). In
dense traffic the raw law chatters between the bank limits, step after step, and weaves in
small S-turns. Three causes, and one stage for each, all applied per UAV to quantities of
the current step (``e = wrap(psi_cmd - psi)``, the net force ``F`` and the attraction
``F_att`` at the UAV) and to one low-passed quantity:

* the net force points behind the UAV, where ``wrap`` jumps from ``+pi`` to ``-pi`` and the
  command flips between full left and full right bank (a sliding mode that a finer time
  step only makes faster). The bank is multiplied by the taper
  ``clip((pi - |e_h|) / reversal_taper, 0, 1)`` and takes the sign of ``e_h``, so that it
  is continuous in the error. Ahead of a quarter turn (``|e| <= pi/2``) ``e_h = e``; behind
  it, ``e_h = wrap(e - sigma h)``, with ``h = reversal_hysteresis`` and ``sigma`` the sign
  of the last command (of ``e`` when there is none, or it was zero): the taper's zero lies
  ``h`` past half a turn, on the far side of the turn the UAV is making. A UAV whose force
  swings across its tail keeps turning the way it was, with ``h / w`` of the bank at
  exactly half a turn, and reverses only once the force lies ``h`` past the tail;
* the repulsion cancels the attraction (a UAV trailing a slower body, a saddle of the
  field): ``F`` is short and its direction swings from one step to the next. The heading
  error is multiplied by the confidence
  ``s = max(min(1, |F| / (force_confidence |F_att|)), clip((m - m_0) / (1 - m_0), 0, 1))``
  (the first term 1 where the attraction is zero), so that a weak net force commands a
  weak turn, unless its direction is steady: ``m`` is the length of the unit vector along
  ``F`` low-passed with time constant ``direction_filter_time`` (two floats of memory per
  UAV), ``m_0 = steady_direction``. A body closing in head-on also cancels the attraction,
  but turns ``F`` steadily, and that turn is never weakened;
* small, slow swings of the course command (distant bodies, a field that is discontinuous
  where a relative velocity passes through zero): the error first loses a dead zone,
  ``e_d = sign(e) max(|e| - course_dead_zone, 0)``, and the bank a second one before the
  taper.

So the bank command is (``w = reversal_taper``, ``d = bank_dead_zone``,
``M = max_bank``)

    phi_0 = clip(atan(V k_psi s e_d / g), -M, M)
    phi   = sign(e_h) max(|phi_0| - d, 0) M / (M - d) clip((pi - |e_h|) / w, 0, 1)

The bank dead zone is stretched so that the largest bank is still ``max_bank``: the
default arrival radius is the turn radius at ``max_bank``, and a UAV that could bank only
``max_bank - d`` could circle its goal just outside it for ever (measured: two of 1000
UAVs of random traffic did, with a variant of this law). The taper comes last so that
the bank is zero only at one error near half a turn, an unstable point that a UAV leaves
(were the dead zone last, the taper would bring the bank into it over a band of errors
near half a turn, and a UAV flying straight away from its goal would stay in that band).

Every stage is continuous in the error and the force for a given last command, so none
adds a discontinuity for the loop to chatter on; only the hysteresis has memory, and it
moves the taper's zero by ``h`` at most. Why a shift and not a hold: with the plain taper
a UAV catching up with another on a converging course (its force 150-178 degrees off its
course, from the body ahead) is left 1-12 degrees of bank and flies nearly straight into
it. Holding the last turn direction at full bank wherever ``|e| > pi - w`` halves the
violations in random traffic but (measured with the law before the hysteresis) raises the
bank reversals in dense traffic from 5.8 to 9.4 per minute (a force swinging across the
tail flips the held full bank); holding it
over a band of ``pi / 2`` makes UAVs loop (eight times the violations, flights 21 %
longer). The shift keeps the taper's continuity and gives back part of the follower's
bank, not all of it (what is left in random traffic is measured in the performance
notes). An optional first-order lag of time constant ``command_filter_time`` (off by
default: its phase lag makes a UAV weave) can follow. The last command (which the
hysteresis and the lag read) and the low-passed force direction are the only state of
the guidance law, a
:class:`GuidanceMemory` (three floats per UAV) that the simulator carries from step to
step (:func:`guidance_step`).

Everything here is a pure function of arrays: agents along axis ``-2`` of positions
``(..., N, 2)``, bodies along the axis before the vector of ``(..., N, K, 2)`` pair arrays.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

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
    "near_lift",
    "repulsive_force",
    "right_of_way_position",
    "track_force_direction",
    "turn_confidence",
]

#: Standard gravity [m/s^2].
GRAVITY = 9.80665
#: Repulsion laws: the paper's Cauchy field, Khatib's classic field, or none (unmitigated).
METHODS: tuple[str, ...] = ("cauchy", "khatib", "none")
#: Contours of the Cauchy field: the paper's velocity-adaptive ellipse, or circles of its
#: semi-minor axis (a = b) or of its semi-major axis (b = a).
CONTOURS: tuple[str, ...] = ("ellipse", "circular", "circular-major")
#: The largest ``near_reach`` (in units of ``b``): the boost stays well inside the
#: compiled engine's cutoff (about 53 b with the defaults), which bounds the far field.
MAX_NEAR_REACH = 10.0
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
        Suppress chatter and weaving of the bank command (see the module docstring); off
        gives the paper's law exactly.
    reversal_taper : float
        [rad] Width ``w`` of the taper of the bank to zero near half a turn (0: none).
    reversal_hysteresis : float
        [rad] ``h``: where the net force points behind the UAV, the taper's zero lies
        ``h`` past half a turn, on the far side of the last command's turn, so that a
        force that swings across the tail does not level the wings (0: at half a turn).
        ``h + w`` must not exceed ``pi / 2``.
    course_dead_zone : float
        [rad] Dead zone taken off the heading error before the heading-to-bank law.
    force_confidence : float
        The net force, as a fraction of the attraction, below which the heading error is
        scaled down in proportion (0: no scaling).
    direction_filter_time : float
        [s] Time constant of the low-pass on the direction of the net force.
    steady_direction : float
        Steadiness (length of that low-passed unit vector) from which the heading error
        is never scaled down; 1: always scaled by the force alone.
    bank_dead_zone : float
        [rad] Dead zone taken off the bank command before the taper, the rest stretched
        so that the largest bank is still ``max_bank``.
    command_filter_time : float
        [s] Time constant of the optional lag on the bank command (0: none).
    near_boost : float
        Extra factor on a body's repulsion near it (Cauchy method): the force is
        multiplied by ``1 + near_boost`` within ``b`` of the body, by a factor that
        falls linearly in the squared distance to 1 at ``near_reach * b``, and is
        unchanged beyond (0: the paper's field everywhere). See the module docstring.
    near_reach : float
        Where the near boost ends, in units of ``b``; in ``(1, 10]``.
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
    reversal_taper: float = 0.6
    reversal_hysteresis: float = 0.3
    course_dead_zone: float = math.radians(2.5)
    force_confidence: float = 0.7
    direction_filter_time: float = 0.5
    steady_direction: float = 0.99
    bank_dead_zone: float = math.radians(2.0)
    command_filter_time: float = 0.0
    near_boost: float = 4.0
    near_reach: float = 3.0

    def __post_init__(self) -> None:
        require_choice("method", self.method, METHODS)
        require_choice("form", self.form, FORCE_FORMS)
        require_choice("contours", self.contours, CONTOURS)
        require_choice("attraction", self.attraction, ATTRACTIONS)
        for name in ("k_att", "max_attraction", "gamma", "heading_gain", "khatib_gain"):
            require_positive(name, getattr(self, name))
        for name in (
            "k_rep0",
            "tie_break_band",
            "reference_radius",
            "command_filter_time",
            "force_confidence",
            "near_boost",
        ):
            require_non_negative(name, getattr(self, name))
        if not 1.0 < self.near_reach <= MAX_NEAR_REACH:
            raise ValueError(
                f"near_reach must lie in (1, {MAX_NEAR_REACH:g}], got {self.near_reach!r}"
            )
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
        require_positive("direction_filter_time", self.direction_filter_time)
        if not 0.0 <= self.steady_direction <= 1.0:
            raise ValueError(f"steady_direction must lie in [0, 1], got {self.steady_direction!r}")
        if not 0.0 <= self.reversal_taper <= math.pi:
            raise ValueError(
                f"reversal_taper must lie in [0, pi] rad, got {self.reversal_taper!r}"
            )
        if not 0.0 <= self.reversal_hysteresis <= 0.5 * math.pi - self.reversal_taper:
            raise ValueError(
                "reversal_hysteresis must lie in [0, pi/2 - reversal_taper] rad, got "
                f"{self.reversal_hysteresis!r}"
            )
        if not 0.0 <= self.course_dead_zone < 0.5 * math.pi:
            raise ValueError(
                f"course_dead_zone must lie in [0, pi/2) rad, got {self.course_dead_zone!r}"
            )
        require_non_negative("bank_dead_zone", self.bank_dead_zone)
        if self.jitter_suppression and self.bank_dead_zone >= self.max_bank:
            raise ValueError(
                f"bank_dead_zone must lie below max_bank ({self.max_bank!r} rad) with "
                f"jitter_suppression, got {self.bank_dead_zone!r}"
            )


@dataclass(frozen=True)
class GuidanceMemory:
    """What the guidance law remembers from one step to the next.

    Parameters
    ----------
    bank_command : ndarray, shape (..., N)
        The last bank command each UAV was given [rad]; NaN before the first (the lag then
        starts at the first raw command, so a run does not begin with a transient).
    force_east, force_north : ndarray, shape (..., N)
        The low-passed unit vector along each UAV's net force (see
        :func:`track_force_direction`); NaN before the first step.
    """

    bank_command: FloatArray
    force_east: FloatArray
    force_north: FloatArray

    def select(self, index: np.ndarray) -> GuidanceMemory:
        """The memory of some UAVs (an index into the last axis)."""
        return type(self)(
            *(np.asarray(getattr(self, item.name))[..., index] for item in fields(self))
        )

    def replaced(self, index: np.ndarray, other: GuidanceMemory) -> GuidanceMemory:
        """A copy with the UAVs at ``index`` (last axis) holding ``other``'s memory."""
        values = []
        for item in fields(self):
            value = np.array(getattr(self, item.name), dtype=np.float64)
            value[..., index] = getattr(other, item.name)
            values.append(value)
        return type(self)(*values)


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
    return GuidanceMemory(np.full(shape, np.nan), np.full(shape, np.nan), np.full(shape, np.nan))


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


def near_lift(rel_pos: ArrayLike, b: ArrayLike, params: GuidanceParams) -> FloatArray:
    """The factor on a body's repulsion near it (``near_boost``).

    Parameters
    ----------
    rel_pos : array_like, shape (..., 2)
        ``p_uav - p_body`` [m] (before the head-on tie-break).
    b : array_like, shape (...)
        The body's protected radius [m].
    params : GuidanceParams

    Returns
    -------
    ndarray, shape (...)
        ``1 + near_boost clip((R^2 - r^2) / (R^2 - 1), 0, 1)`` with ``r = |rel_pos| / b``
        and ``R = near_reach``: ``1 + near_boost`` within ``b``, falling to 1 at
        ``R b`` and 1 beyond.

    Examples
    --------
    >>> p = GuidanceParams(near_boost=1.0, near_reach=2.0)
    >>> near_lift([[15.0, 0.0], [45.0, 0.0], [90.0, 0.0]], 30.0, p).tolist()
    [2.0, 1.5833333333333335, 1.0]
    """
    pos = as_vectors(rel_pos, "rel_pos")
    radius = np.asarray(b, dtype=np.float64)
    shape = np.broadcast_shapes(pos.shape[:-1], radius.shape)
    if params.near_boost == 0.0:
        return np.ones(shape)
    scaled = pos / radius[..., None]
    squared = np.sum(scaled * scaled, axis=-1)
    reach = params.near_reach * params.near_reach
    near = np.clip((reach - squared) / (reach - 1.0), 0.0, 1.0)
    result: FloatArray = np.broadcast_to(1.0 + params.near_boost * near, shape)
    return np.array(result)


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
        lift = near_lift(pos, radius, params)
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
        forces = forces * lift[..., None]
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


def track_force_direction(
    force: ArrayLike, memory: GuidanceMemory, params: GuidanceParams, dt: float
) -> tuple[FloatArray, GuidanceMemory]:
    """How steady the direction of the net force has been: a low-pass of its unit vector.

    Parameters
    ----------
    force : array_like, shape (..., N, 2)
        This step's net force on each UAV.
    memory : GuidanceMemory
        Last step's low-passed unit vector (NaN: none yet, it starts at this one).
    params : GuidanceParams
        ``direction_filter_time`` is the time constant of the low-pass.
    dt : float
        [s] The step.

    Returns
    -------
    steadiness : ndarray, shape (..., N)
        The length of the low-passed unit vector, in [0, 1]: 1 for a force that keeps its
        direction, less for one that swings (0 where the force is zero throughout).
    memory : GuidanceMemory
        Holding the new low-passed vector.

    Examples
    --------
    A force that flips back and forth has no steady direction:

    >>> p = GuidanceParams(direction_filter_time=0.5)
    >>> memory = initial_guidance_memory(1)
    >>> for sign in (1.0, -1.0) * 20:
    ...     steadiness, memory = track_force_direction([[sign, 0.0]], memory, p, 0.05)
    >>> round(float(steadiness[0]), 2)
    0.03
    """
    net = as_vectors(force, "force")
    size = norm(net)
    with np.errstate(divide="ignore", invalid="ignore"):
        unit = np.where(size[..., None] > 0.0, net / size[..., None], 0.0)
    weight = -math.expm1(-dt / params.direction_filter_time)
    previous_east = np.broadcast_to(memory.force_east, size.shape)
    previous_north = np.broadcast_to(memory.force_north, size.shape)
    east = np.where(
        np.isnan(previous_east),
        unit[..., 0],
        previous_east + weight * (unit[..., 0] - previous_east),
    )
    north = np.where(
        np.isnan(previous_north),
        unit[..., 1],
        previous_north + weight * (unit[..., 1] - previous_north),
    )
    steadiness: FloatArray = np.minimum(np.hypot(east, north), 1.0)
    return steadiness, replace(memory, force_east=east, force_north=north)


def turn_confidence(
    force: ArrayLike,
    attraction: ArrayLike,
    steadiness: ArrayLike,
    params: GuidanceParams,
) -> FloatArray:
    """How far to trust the direction of the net force: the factor on the heading error.

    Parameters
    ----------
    force : array_like, shape (..., 2)
        Net force on each UAV.
    attraction : array_like, shape (..., 2)
        The attraction part of it.
    steadiness : array_like, shape (...)
        From :func:`track_force_direction`.
    params : GuidanceParams

    Returns
    -------
    ndarray, shape (...)
        ``max(min(1, |F| / (force_confidence |F_att|)),
        clip((steadiness - steady_direction) / (1 - steady_direction), 0, 1))``: 1 where
        the net force is at least ``force_confidence`` times the attraction, where the
        attraction is zero, where the force has kept its direction (a body closing in
        turns it steadily: that turn is never weakened), without ``jitter_suppression``
        and with ``force_confidence = 0``; less where the repulsion cancels the attraction
        and the direction swings.

    Examples
    --------
    >>> p = GuidanceParams(force_confidence=0.7)
    >>> float(turn_confidence([0.35, 0.0], [1.0, 0.0], 0.5, p))
    0.5
    >>> float(turn_confidence([0.35, 0.0], [1.0, 0.0], 1.0, p))
    1.0
    """
    net = norm(as_vectors(force, "force"))
    pull = norm(as_vectors(attraction, "attraction"))
    steady = np.asarray(steadiness, dtype=np.float64)
    shape = np.broadcast_shapes(net.shape, pull.shape, steady.shape)
    if not params.jitter_suppression or params.force_confidence == 0.0:
        return np.ones(shape)
    reference = params.force_confidence * pull
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(reference > 0.0, net / reference, 1.0)
    if params.steady_direction < 1.0:
        trusted = np.clip(
            (steady - params.steady_direction) / (1.0 - params.steady_direction), 0.0, 1.0
        )
    else:
        trusted = np.zeros(shape)
    result: FloatArray = np.broadcast_to(np.maximum(np.minimum(1.0, ratio), trusted), shape)
    return np.array(result)


def bank_command(
    course_cmd: ArrayLike,
    course: ArrayLike,
    airspeed: ArrayLike,
    params: GuidanceParams,
    *,
    confidence: ArrayLike = 1.0,
    previous: ArrayLike = np.nan,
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
    confidence : array_like, shape (...)
        Factor on the heading error with ``jitter_suppression`` (see
        :func:`turn_confidence`); ignored without.
    previous : array_like, shape (...)
        The last bank command [rad] (NaN: none yet): its sign says on which side of half
        a turn the taper's zero lies (``reversal_hysteresis``); ignored without
        ``jitter_suppression``.
    gravity : float
        [m/s^2]

    Returns
    -------
    ndarray, shape (...)
        Bank command [rad]; positive turns counter-clockwise. With ``jitter_suppression``
        it is the law of the module docstring: the error loses ``course_dead_zone`` and is
        multiplied by ``confidence``, the bank loses ``bank_dead_zone`` (stretched back to
        ``max_bank``) and is tapered to zero over ``reversal_taper`` radians of heading
        error on either side of a zero that lies ``reversal_hysteresis`` past half a
        turn, on the far side of the ``previous`` command's turn (the optional lag of
        :func:`filter_bank_command` comes after).

    Examples
    --------
    Without jitter suppression, a course error of exactly half a turn is resolved as a
    right turn; with it, the command is continuous there, and zero ``h`` past half a turn
    on the far side of the last command's turn (here a left one); and zero for a course
    error within the dead zone:

    >>> paper = GuidanceParams(jitter_suppression=False)
    >>> float(bank_command(np.pi, 0.0, 15.0, paper)) == -paper.max_bank
    True
    >>> p = GuidanceParams()
    >>> float(bank_command(-np.pi + p.reversal_hysteresis, 0.0, 15.0, p, previous=0.1))
    0.0
    >>> float(bank_command(np.radians(3.0), 0.0, 15.0, GuidanceParams()))
    0.0
    """
    error = wrap_angle(
        np.asarray(course_cmd, dtype=np.float64) - np.asarray(course, dtype=np.float64)
    )
    speed = np.asarray(airspeed, dtype=np.float64)
    if not params.jitter_suppression:
        bank = np.arctan(speed * params.heading_gain * error / gravity)
        paper: FloatArray = np.clip(bank, -params.max_bank, params.max_bank)
        return paper
    size = np.abs(error)
    effective = (
        np.sign(error)
        * np.maximum(size - params.course_dead_zone, 0.0)
        * np.asarray(confidence, dtype=np.float64)
    )
    bank = np.clip(
        np.arctan(speed * params.heading_gain * effective / gravity),
        -params.max_bank,
        params.max_bank,
    )
    # the dead zone before the taper: the other way round, the taper brings the bank
    # into the dead zone near half a turn, and a UAV flying straight away from its goal
    # would stay there; stretched so that the bank limit stays where it is, or a UAV
    # turns wider than the arrival radius assumes and can circle its goal for ever
    stretch = params.max_bank / (params.max_bank - params.bank_dead_zone)
    bank = np.sign(bank) * np.maximum(np.abs(bank) - params.bank_dead_zone, 0.0) * stretch
    if params.reversal_taper > 0.0:
        width = params.reversal_taper
        shifted = error
        if params.reversal_hysteresis > 0.0:
            # behind the UAV the taper is centred past half a turn, on the far side of
            # the last command's turn: the error as seen from there
            last = np.asarray(previous, dtype=np.float64)
            held = np.where(np.isnan(last), 0.0, last)
            side = np.where(held != 0.0, np.sign(held), np.where(error > 0.0, 1.0, -1.0))
            behind = size > 0.5 * np.pi
            shifted = np.where(
                behind, wrap_angle(error - side * params.reversal_hysteresis), error
            )
        factor = np.clip((np.pi - np.abs(shifted)) / width, 0.0, 1.0)
        bank = np.sign(shifted) * np.abs(bank) * factor
    result: FloatArray = bank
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
        Holding ``command`` (the rest as given).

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
    return command, replace(memory, bank_command=command)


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

    :func:`guidance_commands`, then :func:`track_force_direction`, :func:`turn_confidence`
    and :func:`bank_command`, then :func:`filter_bank_command`.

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
    force, course_cmd = guidance_commands(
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
    steadiness, memory = track_force_direction(force, memory, params, dt)
    confidence = turn_confidence(
        force, attractive_force(position, goal, path_start, params), steadiness, params
    )
    raw = bank_command(
        course_cmd,
        course,
        airspeed,
        params,
        confidence=confidence,
        previous=memory.bank_command,
        gravity=gravity,
    )
    return filter_bank_command(raw, memory, params, dt)
