"""Compiled pieces of one simulator step: guidance for one agent, the model, arrival.

Each function mirrors the numpy code it replaces in :mod:`wingfield.guidance`,
:mod:`wingfield.models.fixed_wing` and :mod:`wingfield.sim.simulate`, on scalars.
The per-agent guidance parameters travel as rows of a float array; the column indices
are the ``P_*`` constants below.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

from wingfield.fields._vectors import FloatArray
from wingfield.kernels._pair import guided_pair, wrap_scalar

IntArray = NDArray[np.int64]
BoolArray = NDArray[np.bool_]

# columns of the parameter rows
P_LINEAR = 0  # 1: linear attraction, 0: bounded
P_K_ATT = 1
P_MAX_ATTRACTION = 2
P_K_REP0 = 3
P_GAMMA = 4
P_GRADIENT = 5  # 1: gradient form, 0: paper form
P_BAND = 6  # tie-break band (0: off)
P_REFERENCE_RADIUS = 7
P_HEADING_GAIN = 8
P_MAX_BANK = 9
P_REPEL = 10  # 1: Cauchy repulsion, 0: none
P_TAPER = 11  # jitter suppression: width of the taper before half a turn (0: off)
P_FILTER_WEIGHT = 12  # jitter suppression: 1 - exp(-dt / tau) of the lag (-1: off)
P_COURSE_DEAD_ZONE = 13  # jitter suppression: dead zone on the heading error [rad] (0: off)
P_FORCE_CONFIDENCE = 14  # jitter suppression: force_confidence (0: no confidence factor)
P_DIRECTION_WEIGHT = 15  # 1 - exp(-dt / direction_filter_time) of the force-direction low-pass
P_STEADY_DIRECTION = 16  # jitter suppression: steady_direction
P_BANK_DEAD_ZONE = 17  # jitter suppression: dead zone on the bank command [rad] (0: off)
P_REVERSAL_HYSTERESIS = 18  # jitter suppression: shift of the taper's zero past half a turn
P_NEAR_BOOST = 19  # the repulsion's extra factor within b (0: none)
P_NEAR_REACH_SQUARED = 20  # (near_reach)^2: where the boost has fallen to 0, in units of b^2
P_NEAR_SLOPE = 21  # near_boost / (near_reach^2 - 1) (0: no boost)
PARAMETER_COLUMNS = 22

# columns of the per-agent guidance memory (NaN before the first command)
M_BANK = 0  # the last bank command [rad]
M_FORCE_EAST = 1  # the low-passed unit vector along the net force, east part
M_FORCE_NORTH = 2  # and north part
MEMORY_COLUMNS = 3


#: Squared lengths between these are safe from underflow and overflow in ``x^2 + y^2``.
_SQUARED_LOW = 1e-300
_SQUARED_HIGH = 1e300


@njit(cache=True, inline="always")
def vector_length(x: float, y: float) -> float:
    """``hypot(x, y)``: ``sqrt(x^2 + y^2)`` (an ulp from it) unless that would underflow or
    overflow, where the library's ``hypot`` (several times slower) is called."""
    squared = x * x + y * y
    if _SQUARED_LOW <= squared <= _SQUARED_HIGH:
        return math.sqrt(squared)
    return math.hypot(x, y)


#: The parameter columns of the guided pair, in :func:`pair_parameters`' order.
PAIR_COLUMNS = (
    P_K_REP0,
    P_GAMMA,
    P_GRADIENT,
    P_BAND,
    P_REFERENCE_RADIUS,
    P_NEAR_BOOST,
    P_NEAR_REACH_SQUARED,
    P_NEAR_SLOPE,
)


@njit(cache=True, inline="always")
def pair_parameters(
    row: FloatArray,
) -> tuple[float, float, bool, float, float, float, float, float]:
    """The guided pair's parameters from a parameter row (``PAIR_COLUMNS``), in the order
    :func:`~wingfield.kernels._pair.guided_pair` takes them after ``b``: ``k_rep0``,
    ``gamma``, ``gradient`` (a bool), ``band``, ``reference_radius``, ``near_boost``,
    ``near_reach_squared``, ``near_slope``."""
    return (
        row[P_K_REP0],
        row[P_GAMMA],
        row[P_GRADIENT] != 0.0,
        row[P_BAND],
        row[P_REFERENCE_RADIUS],
        row[P_NEAR_BOOST],
        row[P_NEAR_REACH_SQUARED],
        row[P_NEAR_SLOPE],
    )


@njit(cache=True, inline="always")
def repulsion_range(
    own_x: float,
    own_y: float,
    own_vx: float,
    own_vy: float,
    first: int,
    last: int,
    body_x: FloatArray,
    body_y: FloatArray,
    body_vx: FloatArray,
    body_vy: FloatArray,
    body_radius: FloatArray,
    body_cutoff_squared: FloatArray,
    row: FloatArray,
) -> tuple[float, float]:
    """Sum of the guided repulsion of the bodies in slots ``first:last`` on one agent
    (within their cutoff), with the agent's parameter row.

    One loop without branches, which the compiler vectorises. It indexes the whole
    arrays with unsigned integers: no array views (each would cost an atomic reference
    count, shared by the threads) and no negative-index wraparound, so the loads stay
    contiguous.
    """
    (k_rep0, gamma, gradient, band, reference, near_boost, near_reach_squared,
     near_slope) = pair_parameters(row)  # fmt: skip
    push_x = 0.0
    push_y = 0.0
    for index in range(max(0, last - first)):
        other = np.uint64(first + index)
        dx = own_x - body_x[other]
        dy = own_y - body_y[other]
        fx, fy = guided_pair(
            dx, dy, own_vx - body_vx[other], own_vy - body_vy[other], body_radius[other],
            k_rep0, gamma, gradient, band, reference, near_boost, near_reach_squared,
            near_slope,
        )  # fmt: skip
        near = dx * dx + dy * dy <= body_cutoff_squared[other]
        push_x += fx if near else 0.0
        push_y += fy if near else 0.0
    return push_x, push_y


@njit(cache=True, inline="always")
def attraction_force(
    own_x: float, own_y: float, goal_x: float, goal_y: float, row: FloatArray
) -> tuple[float, float]:
    """The attraction on one agent, as :func:`attractive_force` (bounded or linear)."""
    pull_x = 2.0 * row[P_K_ATT] * (goal_x - own_x)
    pull_y = 2.0 * row[P_K_ATT] * (goal_y - own_y)
    if row[P_LINEAR] == 0.0:
        size = vector_length(pull_x, pull_y)
        if size > row[P_MAX_ATTRACTION]:
            scale = row[P_MAX_ATTRACTION] / size
            pull_x *= scale
            pull_y *= scale
    return pull_x, pull_y


@njit(cache=True, inline="always")
def agent_force(
    own_x: float,
    own_y: float,
    own_vx: float,
    own_vy: float,
    goal_x: float,
    goal_y: float,
    row: FloatArray,
    body_x: FloatArray,
    body_y: FloatArray,
    body_vx: FloatArray,
    body_vy: FloatArray,
    body_radius: FloatArray,
    body_cutoff_squared: FloatArray,
    obstacle_position: FloatArray,
    obstacle_velocity: FloatArray,
    obstacle_radius: FloatArray,
    obstacle_cutoff_squared: FloatArray,
    use_grid: bool,
    cell_start: IntArray,
    origin_x: float,
    origin_y: float,
    cell_size: float,
    columns: int,
    rows: int,
) -> tuple[float, float]:
    """Net force (attraction plus repulsion) on one agent, as :func:`guidance_commands`.

    ``body_*`` are the flying agents (the agent itself may be among them: it adds
    exactly zero), in the order of the cell grid when ``use_grid``; then only the 3 x 3
    cells around the agent are visited, and bodies beyond their cutoff are skipped.
    """
    pull_x, pull_y = attraction_force(own_x, own_y, goal_x, goal_y, row)
    push_x = 0.0
    push_y = 0.0
    if row[P_REPEL] != 0.0:
        if use_grid:
            column = min(columns - 1, max(0, int((own_x - origin_x) / cell_size)))
            cell_row = min(rows - 1, max(0, int((own_y - origin_y) / cell_size)))
            for near_row in range(max(0, cell_row - 1), min(rows, cell_row + 2)):
                low = near_row * columns + max(0, column - 1)
                high = near_row * columns + min(columns, column + 2)
                # the cells of one grid row are contiguous in the sorted bodies
                fx, fy = repulsion_range(
                    own_x, own_y, own_vx, own_vy, cell_start[low], cell_start[high],
                    body_x, body_y, body_vx, body_vy, body_radius, body_cutoff_squared, row,
                )  # fmt: skip
                push_x += fx
                push_y += fy
        else:
            push_x, push_y = repulsion_range(
                own_x, own_y, own_vx, own_vy, 0, body_x.shape[0], body_x, body_y, body_vx,
                body_vy, body_radius, body_cutoff_squared, row,
            )  # fmt: skip
        fx, fy = obstacle_repulsion(
            own_x, own_y, own_vx, own_vy, obstacle_position, obstacle_velocity,
            obstacle_radius, obstacle_cutoff_squared, row,
        )  # fmt: skip
        push_x += fx
        push_y += fy
    return pull_x + push_x, pull_y + push_y


@njit(cache=True, inline="always")
def obstacle_repulsion(
    own_x: float,
    own_y: float,
    own_vx: float,
    own_vy: float,
    obstacle_position: FloatArray,
    obstacle_velocity: FloatArray,
    obstacle_radius: FloatArray,
    obstacle_cutoff_squared: FloatArray,
    row: FloatArray,
) -> tuple[float, float]:
    """The guided repulsion of the obstacles (within their cutoff) on one agent."""
    (k_rep0, gamma, gradient, band, reference, near_boost, near_reach_squared,
     near_slope) = pair_parameters(row)  # fmt: skip
    push_x = 0.0
    push_y = 0.0
    for obstacle in range(obstacle_position.shape[0]):
        dx = own_x - obstacle_position[obstacle, 0]
        dy = own_y - obstacle_position[obstacle, 1]
        fx, fy = guided_pair(
            dx, dy, own_vx - obstacle_velocity[obstacle, 0],
            own_vy - obstacle_velocity[obstacle, 1], obstacle_radius[obstacle],
            k_rep0, gamma, gradient, band, reference, near_boost, near_reach_squared,
            near_slope,
        )  # fmt: skip
        near = dx * dx + dy * dy <= obstacle_cutoff_squared[obstacle]
        push_x += fx if near else 0.0
        push_y += fy if near else 0.0
    return push_x, push_y


@njit(cache=True, inline="always")
def _sign(value: float) -> float:
    """``numpy.sign`` of a float (0 at 0)."""
    return 1.0 if value > 0.0 else (-1.0 if value < 0.0 else 0.0)


@njit(cache=True, inline="always")
def bank_from_force(
    force_x: float,
    force_y: float,
    attraction_x: float,
    attraction_y: float,
    vx: float,
    vy: float,
    course: float,
    airspeed: float,
    row: FloatArray,
    previous_bank: float,
    previous_east: float,
    previous_north: float,
    gravity: float,
) -> tuple[float, float, float]:
    """The heading-to-bank stage of :func:`guidance_step` for one agent.

    :func:`course_command`, :func:`track_force_direction`, :func:`turn_confidence`,
    :func:`bank_command` and :func:`filter_bank_command`, on scalars.

    Parameters
    ----------
    force_x, force_y : float
        The net force on the agent (attraction plus repulsion).
    attraction_x, attraction_y : float
        The attraction part of it (:func:`attraction_force`).
    vx, vy : float
        The agent's velocity [m/s]; its direction is the course command where the net
        force is exactly zero.
    course, airspeed : float
        [rad], [m/s]
    row : ndarray, shape (PARAMETER_COLUMNS,)
        From :func:`~wingfield.kernels.stepper.guidance_parameter_row` for the step
        ``dt``, which enters only through the two filter weights of the row.
    previous_bank, previous_east, previous_north : float
        The agent's guidance memory (columns ``M_*``): the last command and the
        low-passed unit vector along the net force; NaN before the first step.
    gravity : float
        [m/s^2]

    Returns
    -------
    command, east, north : float
        The command to hold over the step [rad] and the new low-passed unit vector; the
        new memory is ``(command, east, north)``.
    """
    size = vector_length(force_x, force_y)
    course_command = math.atan2(force_y, force_x)
    if not size > 0.0:
        course_command = math.atan2(vy, vx)
    # the low-pass of the unit vector along the force (kept without jitter suppression)
    unit_x = force_x / size if size > 0.0 else 0.0
    unit_y = force_y / size if size > 0.0 else 0.0
    weight = row[P_DIRECTION_WEIGHT]
    east = unit_x
    if not math.isnan(previous_east):
        east = previous_east + weight * (unit_x - previous_east)
    north = unit_y
    if not math.isnan(previous_north):
        north = previous_north + weight * (unit_y - previous_north)
    # the confidence in the force's direction (1 without jitter suppression)
    confidence = 1.0
    fraction = row[P_FORCE_CONFIDENCE]
    if fraction != 0.0:
        reference = fraction * vector_length(attraction_x, attraction_y)
        ratio = size / reference if reference > 0.0 else 1.0
        steady = row[P_STEADY_DIRECTION]
        trusted = 0.0
        if steady < 1.0:
            steadiness = min(vector_length(east, north), 1.0)
            trusted = min(1.0, max(0.0, (steadiness - steady) / (1.0 - steady)))
        confidence = max(min(1.0, ratio), trusted)
    error = wrap_scalar(course_command - course)
    magnitude = abs(error)
    effective = _sign(error) * max(magnitude - row[P_COURSE_DEAD_ZONE], 0.0) * confidence
    max_bank = row[P_MAX_BANK]
    bank = math.atan(airspeed * row[P_HEADING_GAIN] * effective / gravity)
    bank = min(max_bank, max(-max_bank, bank))
    dead_zone = row[P_BANK_DEAD_ZONE]
    stretch = max_bank / (max_bank - dead_zone)
    bank = _sign(bank) * max(abs(bank) - dead_zone, 0.0) * stretch
    taper = row[P_TAPER]
    if taper > 0.0:
        shifted = error
        hysteresis = row[P_REVERSAL_HYSTERESIS]
        if hysteresis > 0.0 and magnitude > 0.5 * math.pi:
            held = previous_bank if not math.isnan(previous_bank) else 0.0
            side = _sign(held) if held != 0.0 else (1.0 if error > 0.0 else -1.0)
            shifted = wrap_scalar(error - side * hysteresis)
        factor = min(1.0, max(0.0, (math.pi - abs(shifted)) / taper))
        bank = _sign(shifted) * abs(bank) * factor
    lag = row[P_FILTER_WEIGHT]
    if lag >= 0.0 and not math.isnan(previous_bank):
        bank = previous_bank + lag * (bank - previous_bank)
    return float(bank), float(east), float(north)


@njit(cache=True, inline="always")
def advance_agent(
    agent: int,
    position: FloatArray,
    course: FloatArray,
    bank: FloatArray,
    roll_rate: FloatArray,
    airspeed: FloatArray,
    command: float,
    transition: FloatArray,
    substeps: int,
    substep: float,
    gravity: float,
) -> None:
    """:func:`coordinated_turn_step` for one agent, in place."""
    m00 = transition[0]
    m01 = transition[1]
    m10 = transition[2]
    m11 = transition[3]
    speed = airspeed[agent]
    turn_rate_scale = gravity / speed
    x = position[agent, 0]
    y = position[agent, 1]
    heading = course[agent]
    phi = bank[agent]
    rate = roll_rate[agent]
    tan_bank = math.tan(phi)
    for _ in range(substeps):
        error = phi - command
        new_error = m00 * error + m01 * rate
        rate = m10 * error + m11 * rate
        phi = command + new_error
        new_tan_bank = math.tan(phi)
        turn = 0.5 * (tan_bank + new_tan_bank) * turn_rate_scale * substep
        half_turn = 0.5 * turn
        # numpy.sinc(half_turn / pi) = sin(half_turn) / half_turn
        scaled = math.pi * (half_turn / math.pi)
        sinc = math.sin(scaled) / scaled if scaled != 0.0 else 1.0
        chord = speed * substep * sinc
        direction = heading + half_turn
        x += chord * math.cos(direction)
        y += chord * math.sin(direction)
        heading = heading + turn
        tan_bank = new_tan_bank
    position[agent, 0] = x
    position[agent, 1] = y
    course[agent] = wrap_scalar(heading)
    bank[agent] = phi
    roll_rate[agent] = rate


@njit(cache=True, inline="always")
def arrival(
    old_x: float,
    old_y: float,
    new_x: float,
    new_y: float,
    goal_x: float,
    goal_y: float,
    radius: float,
) -> tuple[bool, float]:
    """Whether the step's track comes within ``radius`` of the goal, and the entry fraction.

    :func:`closest_point_on_segment` and ``_entry_fraction`` of the simulator.
    """
    start_x = old_x - goal_x
    start_y = old_y - goal_y
    motion_x = (new_x - goal_x) - start_x
    motion_y = (new_y - goal_y) - start_y
    length_squared = motion_x * motion_x + motion_y * motion_y
    fraction = 0.0
    if length_squared > 0.0:
        fraction = -(start_x * motion_x + start_y * motion_y) / length_squared
    fraction = min(1.0, max(0.0, fraction))
    closest = vector_length(start_x + fraction * motion_x, start_y + fraction * motion_y)
    arrived = closest <= radius
    move_x = new_x - old_x
    move_y = new_y - old_y
    a = move_x * move_x + move_y * move_y
    b = start_x * move_x + start_y * move_y
    c = start_x * start_x + start_y * start_y - radius * radius
    discriminant = max(b * b - a * c, 0.0)
    root = (-b - math.sqrt(discriminant)) / a if a > 0.0 else 0.0
    entry = 0.0 if c <= 0.0 else min(1.0, max(0.0, root))
    return arrived, entry


@njit(cache=True, inline="always")
def segment_distance(start_x: float, start_y: float, end_x: float, end_y: float) -> float:
    """Closest approach to the origin of a point moving linearly from start to end [m]."""
    motion_x = end_x - start_x
    motion_y = end_y - start_y
    length_squared = motion_x * motion_x + motion_y * motion_y
    fraction = 0.0
    if length_squared > 0.0:
        fraction = -(start_x * motion_x + start_y * motion_y) / length_squared
    fraction = min(1.0, max(0.0, fraction))
    return vector_length(start_x + fraction * motion_x, start_y + fraction * motion_y)
