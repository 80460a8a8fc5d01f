"""A compiled simulator: the same two-phase step as :func:`wingfield.sim.simulate`.

:func:`simulate_compiled` flies a :class:`~wingfield.sim.Scenario` and returns the same
:class:`~wingfield.sim.Trajectory` as :func:`~wingfield.sim.simulate`: every agent's
command from one snapshot, the coordinated-turn model in sub-steps of at most
``max_substep`` (the roll loop's 2x2 transition matrix is computed once per ``dt`` in
Python and passed in), arrival on the step's track, arrived agents frozen and no longer
seen. Without a cutoff it agrees with ``simulate`` to rounding (tested: 1e-9 m on small
scenarios); with ``cutoff_tolerance`` each agent sees only the bodies within the cutoff
of :mod:`wingfield.kernels.cutoff`, found with the cell grid of
:mod:`wingfield.kernels.neighbours`, and the force of every ignored body is below that
fraction of its peak.

:class:`CompiledSwarm` is the engine underneath, usable without recording samples (for
thousands of agents); it also counts separation violations as :mod:`wingfield.metrics`
defines them. :func:`fly_encounters` flies a batch of independent small encounters in
parallel, each to its end.

Supported guidance: ``method`` ``"cauchy"`` or ``"none"``, ``attraction`` ``"bounded"`` or
``"linear"``; any other setting raises ``ValueError``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numba
import numpy as np
from numba import njit, prange
from numpy.typing import ArrayLike, NDArray

from wingfield.angles import wrap_angle
from wingfield.fields._vectors import FloatArray
from wingfield.guidance import GuidanceParams
from wingfield.kernels import _step
from wingfield.kernels._pair import bank_tangent, guided_pair, small_sin_cos_sinc, wrap_scalar
from wingfield.kernels._step import (
    M_BANK,
    M_FORCE_EAST,
    M_FORCE_NORTH,
    MEMORY_COLUMNS,
    PARAMETER_COLUMNS,
    advance_agent,
    agent_force,
    arrival,
    attraction_force,
    bank_from_force,
    obstacle_repulsion,
    pair_parameters,
    repulsion_range,
    segment_distance,
)
from wingfield.kernels.cutoff import cutoff_radius
from wingfield.kernels.neighbours import (
    RANGE_ROWS,
    CellGrid,
    NeighbourRanges,
    build_cell_grid,
    build_neighbour_ranges,
)
from wingfield.models.fixed_wing import FixedWingParams, roll_transition_matrix
from wingfield.sim.scenario import Scenario
from wingfield.sim.trajectory import Trajectory

__all__ = [
    "CompiledSwarm",
    "EncounterBatch",
    "fly_encounters",
    "guidance_parameter_row",
    "one_uav_command",
    "one_uav_step",
    "simulate_compiled",
]

#: Reassociation only, no fused multiply-adds (``contract``): with them, the code numba
#: compiles in a fresh process and the same code loaded from its on-disk cache rounded a
#: few bank commands differently (1 ulp, 2 of 1000 UAVs of random traffic on the third
#: step), and a chaotic crowd then flew another flight on the first run than on every
#: later one. Without them both agree bit for bit (3500 steps of that crowd); the
#: 5000-UAV circle is 11-13 % slower.
_REASSOCIATE = {"reassoc"}
BoolArray = NDArray[np.bool_]
IntArray = NDArray[np.int64]


def guidance_parameter_row(params: GuidanceParams, dt: float) -> FloatArray:
    """The kernel's row of parameters for one guidance law flown with step ``dt`` [s].

    Raises
    ------
    ValueError
        For a law the compiled engine does not implement.
    """
    if params.method not in ("cauchy", "none"):
        raise ValueError(
            f"the compiled engine supports method 'cauchy' or 'none', got {params.method!r}"
        )
    if params.attraction not in ("bounded", "linear"):
        raise ValueError(
            "the compiled engine supports attraction 'bounded' or 'linear', "
            f"got {params.attraction!r}"
        )
    if params.contours != "ellipse":
        raise ValueError(
            f"the compiled engine supports contours 'ellipse', got {params.contours!r}"
        )
    row = np.zeros(PARAMETER_COLUMNS)
    row[_step.P_LINEAR] = 1.0 if params.attraction == "linear" else 0.0
    row[_step.P_K_ATT] = params.k_att
    row[_step.P_MAX_ATTRACTION] = params.max_attraction
    row[_step.P_K_REP0] = params.k_rep0
    row[_step.P_GAMMA] = params.gamma
    row[_step.P_GRADIENT] = 1.0 if params.form == "gradient" else 0.0
    row[_step.P_BAND] = params.tie_break_band if params.head_on_tie_break else 0.0
    row[_step.P_REFERENCE_RADIUS] = params.reference_radius
    row[_step.P_HEADING_GAIN] = params.heading_gain
    row[_step.P_MAX_BANK] = params.max_bank
    row[_step.P_REPEL] = 1.0 if params.method == "cauchy" else 0.0
    jitter = params.jitter_suppression
    row[_step.P_TAPER] = params.reversal_taper if jitter else 0.0
    filtered = jitter and params.command_filter_time > 0.0
    row[_step.P_FILTER_WEIGHT] = (
        -math.expm1(-dt / params.command_filter_time) if filtered else -1.0
    )
    row[_step.P_COURSE_DEAD_ZONE] = params.course_dead_zone if jitter else 0.0
    row[_step.P_FORCE_CONFIDENCE] = params.force_confidence if jitter else 0.0
    row[_step.P_DIRECTION_WEIGHT] = -math.expm1(-dt / params.direction_filter_time)
    row[_step.P_STEADY_DIRECTION] = params.steady_direction
    row[_step.P_BANK_DEAD_ZONE] = params.bank_dead_zone if jitter else 0.0
    row[_step.P_REVERSAL_HYSTERESIS] = params.reversal_hysteresis if jitter else 0.0
    reach_squared = params.near_reach * params.near_reach
    row[_step.P_NEAR_BOOST] = params.near_boost
    row[_step.P_NEAR_REACH_SQUARED] = reach_squared
    row[_step.P_NEAR_SLOPE] = params.near_boost / (reach_squared - 1.0)
    return row


#: Agents per block of the parallel step (the model step vectorises across a block).
_BLOCK = 256
#: The parameter columns that enter the pair force.
_REPULSION_COLUMNS = [_step.P_REPEL, *_step.PAIR_COLUMNS]
#: Rows of the model step's state in ``_advance_block``.
_X, _Y, _HEADING, _PHI, _RATE, _HELD, _STEP_LENGTH, _TURN_SCALE, _COS, _SIN, _TAN = range(11)
_STATE_ROWS = 11
#: An empty cell table, for agent_force when it is given no bodies.
_NO_CELLS = np.zeros(2, dtype=np.int64)
#: The skin of the neighbour ranges, in steps of the fastest agent: they are rebuilt
#: once some agent has moved half of it, so about every ``_SKIN_STEPS / 2`` steps.
_SKIN_STEPS = 20


@njit(cache=True)
def _largest_displacement_squared(
    position: FloatArray, reference: FloatArray, active: BoolArray
) -> float:
    """``max |position - reference|^2`` over the active agents [m^2] (0 if none)."""
    largest = 0.0
    for agent in range(position.shape[0]):
        if active[agent]:
            dx = position[agent, 0] - reference[agent, 0]
            dy = position[agent, 1] - reference[agent, 1]
            largest = max(largest, dx * dx + dy * dy)
    return largest


#: Doubles per vector in the compiled loops (256-bit registers): the pair-once pass
#: runs its loops over whole vectors.
_LANES = 4


#: Partners recorded per agent per step by the separation check (more are counted).
_PARTNERS = 8
#: ``CompiledSwarm.closest_ratio`` is exact below this many protected radii.
CLOSEST_EXACT = 1.5


@njit(cache=True, inline="always")
def _advance_block(
    first: int,
    last: int,
    position: FloatArray,
    course: FloatArray,
    bank: FloatArray,
    roll_rate: FloatArray,
    velocity: FloatArray,
    airspeed: FloatArray,
    command: FloatArray,
    active: BoolArray,
    goal: FloatArray,
    goal_radius: FloatArray,
    transition: FloatArray,
    substeps: int,
    substep: float,
    gravity: float,
    arrived: BoolArray,
    entry: FloatArray,
    polynomial: bool,
) -> None:
    """:func:`coordinated_turn_step`, freezing and arrival for agents ``first:last``.

    An agent with its wings level, no roll rate and a level command (all exactly zero)
    flies a straight line over the step: every sub-step adds the same chord
    (``airspeed substep`` along the unchanged heading), with no trigonometry, and the
    agent keeps its course and velocity.
    """
    m00 = transition[0]
    m01 = transition[1]
    m10 = transition[2]
    m11 = transition[3]
    size = last - first
    old_x = position[first:last, 0].copy()
    old_y = position[first:last, 1].copy()
    # the slots of the agents that bank, or roll, or are commanded to, and of the others
    turning = np.empty(size, dtype=np.int64)
    level = np.empty(size, dtype=np.int64)
    count = 0
    level_count = 0
    for slot in range(size):
        agent = first + slot
        if active[agent]:
            if bank[agent] == 0.0 and roll_rate[agent] == 0.0 and command[agent] == 0.0:
                level[level_count] = slot
                level_count += 1
            else:
                turning[count] = slot
                count += 1
    # wings level: the same chord, along the same heading, at every sub-step (added one
    # sub-step at a time, as the sub-steps add it, so that the sums round alike)
    track = np.empty((4, level_count))
    for index in range(level_count):
        agent = first + level[index]
        chord = airspeed[agent] * substep
        track[0, index] = old_x[level[index]]
        track[1, index] = old_y[level[index]]
        track[2, index] = chord * (velocity[agent, 0] / airspeed[agent])
        track[3, index] = chord * (velocity[agent, 1] / airspeed[agent])
    for _ in range(substeps):
        for index in range(level_count):
            track[0, index] += track[2, index]
            track[1, index] += track[3, index]
    for index in range(level_count):
        agent = first + level[index]
        position[agent, 0] = track[0, index]
        position[agent, 1] = track[1, index]
    if not polynomial:
        for index in range(count):
            agent = first + turning[index]
            advance_agent(
                agent, position, course, bank, roll_rate, airspeed, command[agent],
                transition, substeps, substep, gravity,
            )  # fmt: skip
            velocity[agent, 0] = airspeed[agent] * math.cos(course[agent])
            velocity[agent, 1] = airspeed[agent] * math.sin(course[agent])
    else:
        # substeps outside, agents inside: the inner loop vectorises across agents. The
        # state lives in the rows of one array: with separate arrays the compiler cannot
        # rule out that they overlap, and leaves the loop scalar (7x slower)
        state = np.empty((_STATE_ROWS, count))
        for index in range(count):
            slot = turning[index]
            agent = first + slot
            state[_X, index] = old_x[slot]
            state[_Y, index] = old_y[slot]
            state[_HEADING, index] = course[agent]
            state[_PHI, index] = bank[agent]
            state[_RATE, index] = roll_rate[agent]
            state[_HELD, index] = command[agent]
            state[_STEP_LENGTH, index] = airspeed[agent] * substep
            state[_TURN_SCALE, index] = gravity / airspeed[agent] * substep
            state[_COS, index] = math.cos(course[agent])
            state[_SIN, index] = math.sin(course[agent])
            state[_TAN, index] = bank_tangent(bank[agent])
        for _ in range(substeps):
            for slot in range(count):
                phi = state[_PHI, slot]
                held = state[_HELD, slot]
                rate = state[_RATE, slot]
                error = phi - held
                new_error = m00 * error + m01 * rate
                state[_RATE, slot] = m10 * error + m11 * rate
                phi = held + new_error
                state[_PHI, slot] = phi
                new_tan = bank_tangent(phi)
                turn = 0.5 * (state[_TAN, slot] + new_tan) * state[_TURN_SCALE, slot]
                half_sin, half_cos, sinc = small_sin_cos_sinc(0.5 * turn)
                chord = state[_STEP_LENGTH, slot] * sinc
                # the chord runs along the heading plus half the turn; then it turns fully
                c = state[_COS, slot]
                s = state[_SIN, slot]
                direction_cos = c * half_cos - s * half_sin
                direction_sin = s * half_cos + c * half_sin
                state[_X, slot] += chord * direction_cos
                state[_Y, slot] += chord * direction_sin
                state[_COS, slot] = direction_cos * half_cos - direction_sin * half_sin
                state[_SIN, slot] = direction_sin * half_cos + direction_cos * half_sin
                state[_HEADING, slot] += turn
                state[_TAN, slot] = new_tan
        x = state[_X]
        y = state[_Y]
        heading = state[_HEADING]
        phi_row = state[_PHI]
        rate_row = state[_RATE]
        cos_heading = state[_COS]
        sin_heading = state[_SIN]
        for index in range(count):
            agent = first + turning[index]
            position[agent, 0] = x[index]
            position[agent, 1] = y[index]
            course[agent] = wrap_scalar(heading[index])
            bank[agent] = phi_row[index]
            roll_rate[agent] = rate_row[index]
            # the rotated heading's cosine and sine: cos(course) to a few ulps
            velocity[agent, 0] = airspeed[agent] * cos_heading[index]
            velocity[agent, 1] = airspeed[agent] * sin_heading[index]
    for slot in range(size):
        agent = first + slot
        arrived[agent] = False
        entry[agent] = 0.0
        if active[agent]:
            reached, fraction = arrival(
                old_x[slot], old_y[slot], position[agent, 0], position[agent, 1],
                goal[agent, 0], goal[agent, 1], goal_radius[agent],
            )  # fmt: skip
            arrived[agent] = reached
            entry[agent] = fraction


@njit(cache=True, inline="always")
def _separation_scan(
    agent: int,
    previous_position: FloatArray,
    previous_active: BoolArray,
    current_position: FloatArray,
    agent_radius: FloatArray,
    previous_obstacles: FloatArray,
    current_obstacles: FloatArray,
    obstacle_radius: FloatArray,
    cell_start: IntArray,
    order: IntArray,
    origin_x: float,
    origin_y: float,
    cell_size: float,
    columns: int,
    rows: int,
    partners: IntArray,
    partner_count: IntArray,
    closest_ratio: FloatArray,
) -> None:
    """Closest approach, within the step from ``previous`` to ``current``, of ``agent`` to
    every later agent and every obstacle (the metrics' definition); pairs closer than
    their protected radius go to ``partners[agent]``."""
    count = previous_position.shape[0]
    found = 0
    best = np.inf
    start_x = previous_position[agent, 0]
    start_y = previous_position[agent, 1]
    end_x = current_position[agent, 0]
    end_y = current_position[agent, 1]
    column = min(columns - 1, max(0, int((start_x - origin_x) / cell_size)))
    row = min(rows - 1, max(0, int((start_y - origin_y) / cell_size)))
    for near_row in range(max(0, row - 1), min(rows, row + 2)):
        low = near_row * columns + max(0, column - 1)
        high = near_row * columns + min(columns, column + 2)
        for slot in range(cell_start[low], cell_start[high]):
            other = order[slot]
            if other <= agent:
                continue
            distance = segment_distance(
                start_x - previous_position[other, 0],
                start_y - previous_position[other, 1],
                end_x - current_position[other, 0],
                end_y - current_position[other, 1],
            )
            radius = max(agent_radius[agent], agent_radius[other])
            best = min(best, distance / radius)
            if distance < radius:
                if found < partners.shape[1]:
                    partners[agent, found] = other
                found += 1
    for obstacle in range(previous_obstacles.shape[0]):
        distance = segment_distance(
            start_x - previous_obstacles[obstacle, 0],
            start_y - previous_obstacles[obstacle, 1],
            end_x - current_obstacles[obstacle, 0],
            end_y - current_obstacles[obstacle, 1],
        )
        best = min(best, distance / obstacle_radius[obstacle])
        if distance < obstacle_radius[obstacle]:
            if found < partners.shape[1]:
                partners[agent, found] = count + obstacle
            found += 1
    partner_count[agent] = found
    closest_ratio[agent] = best


@njit(cache=True, inline="always")
def _slot_pair(
    own_x: float,
    own_y: float,
    own_vx: float,
    own_vy: float,
    own_cutoff_squared: float,
    low: int,
    high: int,
    index: int,
    other_x: float,
    other_y: float,
    other_vx: float,
    other_vy: float,
    other_cutoff_squared: float,
    b: float,
    k_rep0: float,
    gamma: float,
    gradient: bool,
    band: float,
    reference: float,
    near_boost: float,
    near_reach_squared: float,
    near_slope: float,
) -> tuple[float, float]:
    """The guided pair force of a body on a UAV in the pair-once pass, or zero where the
    body lies beyond either's cutoff or its slot ``index`` outside ``low:high`` (the
    UAV's own range within the union the loop runs over)."""
    dx = own_x - other_x
    dy = own_y - other_y
    # fused: the pass waits on each pair's chain of operations more than on their number
    fx, fy = guided_pair(
        dx, dy, own_vx - other_vx, own_vy - other_vy, b, k_rep0, gamma, gradient, band,
        reference, near_boost, near_reach_squared, near_slope, True,
    )  # fmt: skip
    distance_squared = dx * dx + dy * dy
    near = (
        (distance_squared <= other_cutoff_squared)
        & (distance_squared <= own_cutoff_squared)
        & (index >= low)
        & (index < high)
    )
    return (fx if near else 0.0), (fy if near else 0.0)


def _swarm_step_source(
    position: FloatArray,
    course: FloatArray,
    bank: FloatArray,
    roll_rate: FloatArray,
    velocity: FloatArray,
    airspeed: FloatArray,
    goal: FloatArray,
    goal_radius: FloatArray,
    active: BoolArray,
    params: FloatArray,
    agent_radius: FloatArray,
    agent_cutoff_squared: FloatArray,
    obstacle_position: FloatArray,
    obstacle_velocity: FloatArray,
    obstacle_radius: FloatArray,
    obstacle_cutoff_squared: FloatArray,
    use_grid: bool,
    cell_start: IntArray,
    order: IntArray,
    origin_x: float,
    origin_y: float,
    cell_size: float,
    columns: int,
    rows: int,
    use_ranges: bool,
    ranges: IntArray,
    symmetric: bool,
    row_start: IntArray,
    bodies: FloatArray,
    pair_sums: FloatArray,
    transition: FloatArray,
    substeps: int,
    substep: float,
    polynomial: bool,
    gravity: float,
    command: FloatArray,
    memory: FloatArray,
    arrived: BoolArray,
    entry: FloatArray,
    check: bool,
    previous_position: FloatArray,
    previous_active: BoolArray,
    previous_obstacles: FloatArray,
    current_position: FloatArray,
    check_cell_start: IntArray,
    check_order: IntArray,
    check_origin_x: float,
    check_origin_y: float,
    check_cell_size: float,
    check_columns: int,
    check_rows: int,
    partners: IntArray,
    partner_count: IntArray,
    closest_ratio: FloatArray,
) -> None:
    """One whole step: every command from one snapshot, then every agent moves.

    The snapshot of the bodies ``order`` is gathered first, into ``bodies``: in the
    order of the cell grid (``use_grid``: each agent visits its 3 x 3 cells, contiguous
    row by row), or of :func:`~wingfield.kernels.neighbours.build_neighbour_ranges`
    (``use_ranges``: each agent visits the slots ``ranges[agent]``), or every flying
    agent (neither: the exact law). The commands follow in parallel over agents, then the
    model in parallel over blocks.

    With ``symmetric`` (ranges, and every agent with the same radius and repulsion
    parameters), each pair within the cutoff is evaluated once: the force on the body
    in the later slot is minus the force on the earlier one (the guided Cauchy pair is
    odd under swapping the two: ``rel_pos`` and ``rel_vel`` change sign, ``xi`` and the
    tie-break shift do not). The sums go to ``pair_sums`` (2, N) by slot, grid row by
    grid row: first the even rows, each with the pairs inside it and with the row north
    of it, then the odd rows. Rows of one phase write to disjoint slots, and each row is
    summed in slot order by one thread, so the result does not depend on the number of
    threads. With ``check``, the separation over the
    *previous* step (from ``previous_position`` to ``current_position``) is scanned in
    the same pass as the commands.
    """
    included = order.shape[0]
    # the snapshot goes into the caller's buffer (6, N): no allocation per step
    # (whole rows: contiguous arrays, which keeps the pair loops vectorised)
    body_x = bodies[0]
    body_y = bodies[1]
    body_vx = bodies[2]
    body_vy = bodies[3]
    body_radius = bodies[4]
    body_cutoff_squared = bodies[5]
    for slot in range(included):
        other = order[slot]
        body_x[slot] = position[other, 0]
        body_y[slot] = position[other, 1]
        body_vx[slot] = velocity[other, 0]
        body_vy[slot] = velocity[other, 1]
        body_radius[slot] = agent_radius[other]
        # agents that arrived since the ranges were built are no longer seen
        body_cutoff_squared[slot] = agent_cutoff_squared[other] if active[other] else -1.0
    count = position.shape[0]
    sum_x = pair_sums[0]
    sum_y = pair_sums[1]
    slot_of = np.empty(count if symmetric else 0, dtype=np.int64)
    # (the pairs are skipped altogether when the shared law has no repulsion)
    if symmetric and included > 0 and params[order[0], _step.P_REPEL] != 0.0:
        for slot in range(included):
            slot_of[order[slot]] = slot
            sum_x[slot] = 0.0
            sum_y[slot] = 0.0
        (k_rep0, gamma, gradient, band, reference, near_boost, near_reach_squared,
         near_slope) = pair_parameters(params[order[0]])  # fmt: skip
        # one radius for all: its reciprocal and scaling leave the pair loops
        shared_radius = agent_radius[order[0]]
        grid_rows = row_start.shape[0] - 1
        # a loop's slots lie in one grid row: its scratch need not be longer than that
        longest_row = 0
        for grid_row in range(grid_rows):
            longest_row = max(longest_row, row_start[grid_row + 1] - row_start[grid_row])
        for phase in range(2):
            for pair_of_rows in prange((grid_rows - phase + 1) // 2):
                grid_row = phase + 2 * pair_of_rows
                # two agents at a time (slots ``first_slot`` and the next one of the
                # row): each body is loaded once for both, and each loop has twice the
                # pairs to spread its fixed cost over. The pair forces on the two, then
                # subtracted from the bodies: two loops, because a loop that both sums
                # and scatters does not vectorise
                scratch_x = np.empty(longest_row + _LANES - 1)
                scratch_y = np.empty(longest_row + _LANES - 1)
                row_first = row_start[grid_row]
                row_last = row_start[grid_row + 1]
                for first_slot in range(row_first, row_last, 2):
                    # a row of odd length ends with a lone agent: the second one is the
                    # same, with nothing in its ranges
                    lone = first_slot + 1 == row_last
                    second_slot = first_slot if lone else first_slot + 1
                    agent_a = order[first_slot]
                    agent_b = order[second_slot]
                    a_x = body_x[first_slot]
                    a_y = body_y[first_slot]
                    a_vx = body_vx[first_slot]
                    a_vy = body_vy[first_slot]
                    a_cutoff_squared = body_cutoff_squared[first_slot]
                    b_x = body_x[second_slot]
                    b_y = body_y[second_slot]
                    b_vx = body_vx[second_slot]
                    b_vy = body_vy[second_slot]
                    b_cutoff_squared = body_cutoff_squared[second_slot]
                    push_ax = 0.0
                    push_ay = 0.0
                    push_bx = 0.0
                    push_by = 0.0
                    # the later slots of the own row, then the row to the north
                    for near_row in range(1, 3):
                        a_first = ranges[agent_a, near_row, 0]
                        a_last = ranges[agent_a, near_row, 1]
                        b_first = ranges[agent_b, near_row, 0]
                        b_last = ranges[agent_b, near_row, 1]
                        if near_row == 1:
                            a_first = max(a_first, first_slot + 1)
                            b_first = max(b_first, second_slot + 1)
                        if lone:
                            b_last = b_first
                        a_last = max(a_last, a_first)
                        b_last = max(b_last, b_first)
                        # the union of the two ranges (an empty one adds nothing)
                        first = min(a_first, b_first)
                        last = max(a_last, b_last)
                        if a_first == a_last:
                            first = b_first
                            last = b_last
                        if b_first == b_last:
                            first = a_first
                            last = a_last
                        a_low = a_first - first
                        a_high = a_last - first
                        b_low = b_first - first
                        b_high = b_last - first
                        span = max(0, last - first)
                        # whole vectors only: the slots past the union are masked
                        # (``index >= high``), and cheaper than a scalar remainder
                        padded = (span + _LANES - 1) // _LANES * _LANES
                        # indices into the whole arrays: slices would cost a reference
                        # count each (atomic, and shared by the threads)
                        for index in range(padded):
                            # unsigned: no negative-index wraparound, so the loads stay
                            # contiguous vector loads
                            other = np.uint64(first + index)
                            other_x = body_x[other]
                            other_y = body_y[other]
                            other_vx = body_vx[other]
                            other_vy = body_vy[other]
                            other_cutoff_squared = body_cutoff_squared[other]
                            ax, ay = _slot_pair(
                                a_x, a_y, a_vx, a_vy, a_cutoff_squared, a_low, a_high,
                                index, other_x, other_y, other_vx, other_vy,
                                other_cutoff_squared, shared_radius, k_rep0, gamma,
                                gradient, band, reference, near_boost, near_reach_squared,
                                near_slope,
                            )  # fmt: skip
                            bx, by = _slot_pair(
                                b_x, b_y, b_vx, b_vy, b_cutoff_squared, b_low, b_high,
                                index, other_x, other_y, other_vx, other_vy,
                                other_cutoff_squared, shared_radius, k_rep0, gamma,
                                gradient, band, reference, near_boost, near_reach_squared,
                                near_slope,
                            )  # fmt: skip
                            push_ax += ax
                            push_ay += ay
                            push_bx += bx
                            push_by += by
                            scratch_x[index] = ax + bx
                            scratch_y[index] = ay + by
                        for index in range(span):
                            sum_x[first + index] -= scratch_x[index]
                            sum_y[first + index] -= scratch_y[index]
                    sum_x[first_slot] += push_ax
                    sum_y[first_slot] += push_ay
                    if not lone:
                        sum_x[second_slot] += push_bx
                        sum_y[second_slot] += push_by
    # each block of agents: the commands, then the model. A block reads only its own
    # agents' state and the snapshot, so it can move before the others have theirs
    blocks = (count + _BLOCK - 1) // _BLOCK
    for block in prange(blocks):
        first = block * _BLOCK
        last = min(count, first + _BLOCK)
        for agent in range(first, last):
            command[agent] = 0.0
            if check:
                partner_count[agent] = 0
                closest_ratio[agent] = np.inf
                if previous_active[agent]:
                    _separation_scan(
                        agent, previous_position, previous_active, current_position,
                        agent_radius, previous_obstacles, obstacle_position, obstacle_radius,
                        check_cell_start, check_order, check_origin_x, check_origin_y,
                        check_cell_size, check_columns, check_rows, partners, partner_count,
                        closest_ratio,
                    )  # fmt: skip
            if active[agent]:
                row = params[agent]
                own_x = position[agent, 0]
                own_y = position[agent, 1]
                own_vx = velocity[agent, 0]
                own_vy = velocity[agent, 1]
                pull_x, pull_y = attraction_force(
                    own_x, own_y, goal[agent, 0], goal[agent, 1], row
                )
                if use_ranges:
                    # the bodies come from the ranges (or the pair pass); no array views here:
                    # each would cost an atomic reference count, shared by the threads
                    force_x = pull_x
                    force_y = pull_y
                    if row[_step.P_REPEL] != 0.0:
                        push_x, push_y = obstacle_repulsion(
                            own_x, own_y, own_vx, own_vy, obstacle_position, obstacle_velocity,
                            obstacle_radius, obstacle_cutoff_squared, row,
                        )  # fmt: skip
                        force_x += push_x
                        force_y += push_y
                        if symmetric:
                            force_x += sum_x[slot_of[agent]]
                            force_y += sum_y[slot_of[agent]]
                        else:
                            for near_row in range(ranges.shape[1]):
                                push_x, push_y = repulsion_range(
                                    own_x, own_y, own_vx, own_vy, ranges[agent, near_row, 0],
                                    ranges[agent, near_row, 1], body_x, body_y, body_vx,
                                    body_vy, body_radius, body_cutoff_squared, row,
                                )  # fmt: skip
                                force_x += push_x
                                force_y += push_y
                else:
                    force_x, force_y = agent_force(
                        own_x, own_y, own_vx, own_vy, goal[agent, 0], goal[agent, 1], row,
                        body_x[:included], body_y[:included], body_vx[:included],
                        body_vy[:included], body_radius[:included],
                        body_cutoff_squared[:included], obstacle_position, obstacle_velocity,
                        obstacle_radius, obstacle_cutoff_squared, use_grid, cell_start,
                        origin_x, origin_y, cell_size, columns, rows,
                    )  # fmt: skip
                command[agent], east, north = bank_from_force(
                    force_x, force_y, pull_x, pull_y, velocity[agent, 0], velocity[agent, 1],
                    course[agent], airspeed[agent], row, memory[agent, M_BANK],
                    memory[agent, M_FORCE_EAST], memory[agent, M_FORCE_NORTH], gravity,
                )  # fmt: skip
                memory[agent, M_BANK] = command[agent]
                memory[agent, M_FORCE_EAST] = east
                memory[agent, M_FORCE_NORTH] = north
        _advance_block(
            first, last, position, course, bank, roll_rate, velocity, airspeed, command,
            active, goal, goal_radius, transition, substeps, substep, gravity, arrived,
            entry, polynomial,
        )  # fmt: skip


#: One step in parallel over agents. (Small swarms run it on one thread, through
#: ``numba.set_num_threads``, rather than through a second compilation without
#: ``parallel``: two compilations of one function share numba's on-disk cache entry, so
#: whichever was cached first served both, and the large swarms ran without threads.)
_swarm_step_parallel = njit(cache=True, parallel=True, fastmath=_REASSOCIATE)(_swarm_step_source)
#: Swarms smaller than this step on one thread.
PARALLEL_FROM = 2 * _BLOCK
#: Swarms from this size on search neighbour ranges rather than the grid every step.
RANGES_FROM = PARALLEL_FROM
#: Placeholders: no ranges, and no grid.
_NO_RANGES = np.zeros((0, RANGE_ROWS, 2), dtype=np.int64)
_NO_ROWS = np.zeros(1, dtype=np.int64)
_NO_GRID: CellGrid = (_NO_CELLS, np.zeros(0, dtype=np.int64), 0.0, 0.0, 1.0, 1, 1)


@njit(cache=True)
def _obstacle_positions(
    start: FloatArray, velocity: FloatArray, step: int, dt: float
) -> FloatArray:
    """The obstacles' positions ``(M, 2)`` [m] at the start of ``step``: straight lines
    from ``start`` at ``velocity``."""
    return start + velocity * (step * dt)


@njit(cache=True)
def _fly_steps(
    steps: int,
    first_step: int,
    dt: float,
    use_grid: bool,
    use_ranges: bool,
    built: bool,
    order: IntArray,
    ranges: IntArray,
    row_start: IntArray,
    range_reference: FloatArray,
    range_skin: float,
    range_radius: float,
    cell_size: float,
    position: FloatArray,
    course: FloatArray,
    bank: FloatArray,
    roll_rate: FloatArray,
    velocity: FloatArray,
    airspeed: FloatArray,
    goal: FloatArray,
    goal_radius: FloatArray,
    active: BoolArray,
    reached: BoolArray,
    time_to_goal: FloatArray,
    params: FloatArray,
    agent_radius: FloatArray,
    agent_cutoff_squared: FloatArray,
    obstacle_start: FloatArray,
    obstacle_velocity: FloatArray,
    obstacle_radius: FloatArray,
    obstacle_cutoff_squared: FloatArray,
    uniform: bool,
    bodies: FloatArray,
    pair_sums: FloatArray,
    transition: FloatArray,
    substeps: int,
    substep: float,
    polynomial: bool,
    gravity: float,
    command: FloatArray,
    memory: FloatArray,
    arrived: BoolArray,
    entry: FloatArray,
    check: bool,
    previous_position: FloatArray,
    previous_active: BoolArray,
    previous_obstacles: FloatArray,
    current_position: FloatArray,
    check_cell_start: IntArray,
    check_order: IntArray,
    check_origin_x: float,
    check_origin_y: float,
    check_cell_size: float,
    check_columns: int,
    check_rows: int,
    partners: IntArray,
    partner_count: IntArray,
    closest_ratio: FloatArray,
) -> tuple[IntArray, IntArray, IntArray, int]:
    """``steps`` whole steps from step ``first_step``: the bodies' order, then the step
    kernel, then the arrivals (the agents that reached their goal stop flying).

    With ``use_ranges``, the neighbour ranges ``(order, ranges, row_start)`` (radius
    ``range_radius``: the cutoff plus the skin) are rebuilt before a step when they were
    not ``built`` yet or some flying agent has moved half of ``range_skin`` from
    ``range_reference``, which is then reset; otherwise the cell grid of side
    ``cell_size`` is built every step. ``check`` (the separation over the step before
    ``first_step``) requires ``steps == 1``. Returns the ranges and how many builds there
    were.
    """
    count = position.shape[0]
    builds = 0
    no_cells = np.zeros(2, dtype=np.int64)
    # (numba cannot type a conditional expression among a call's arguments)
    search_grid = use_grid and not use_ranges
    pairs_once = use_ranges and uniform
    for offset in range(steps):
        step = first_step + offset
        obstacles = _obstacle_positions(obstacle_start, obstacle_velocity, step, dt)
        if use_ranges:
            stale = not built or (
                4.0 * _largest_displacement_squared(position, range_reference, active)
                > range_skin * range_skin
            )
            if stale:
                order, ranges, row_start = build_neighbour_ranges(
                    np.ascontiguousarray(position[:, 0]),
                    np.ascontiguousarray(position[:, 1]),
                    active,
                    range_radius,
                )
                range_reference[:] = position
                built = True
                builds += 1
            cell_start = no_cells
            step_order = order
            origin_x, origin_y, size, columns, rows = 0.0, 0.0, 1.0, 1, 1
        else:
            cell_start, step_order, origin_x, origin_y, size, columns, rows = build_cell_grid(
                np.ascontiguousarray(position[:, 0]),
                np.ascontiguousarray(position[:, 1]),
                active,
                cell_size,
            )
        _swarm_step_parallel(
            position, course, bank, roll_rate, velocity, airspeed, goal, goal_radius, active,
            params, agent_radius, agent_cutoff_squared, obstacles, obstacle_velocity,
            obstacle_radius, obstacle_cutoff_squared, search_grid, cell_start,
            step_order, origin_x, origin_y, size, columns, rows, use_ranges, ranges,
            pairs_once, row_start, bodies, pair_sums, transition, substeps,
            substep, polynomial, gravity, command, memory, arrived, entry, check,
            previous_position, previous_active, previous_obstacles, current_position,
            check_cell_start, check_order, check_origin_x, check_origin_y, check_cell_size,
            check_columns, check_rows, partners, partner_count, closest_ratio,
        )  # fmt: skip
        for agent in range(count):
            if arrived[agent] and active[agent]:
                time_to_goal[agent] = step * dt + entry[agent] * dt
                reached[agent] = True
                active[agent] = False
    return order, ranges, row_start, builds


@njit(cache=True, parallel=True)
def _separation_only(
    previous_position: FloatArray,
    previous_active: BoolArray,
    current_position: FloatArray,
    agent_radius: FloatArray,
    previous_obstacles: FloatArray,
    current_obstacles: FloatArray,
    obstacle_radius: FloatArray,
    cell_start: IntArray,
    order: IntArray,
    origin_x: float,
    origin_y: float,
    cell_size: float,
    columns: int,
    rows: int,
    partners: IntArray,
    partner_count: IntArray,
    closest_ratio: FloatArray,
) -> None:
    for agent in prange(previous_position.shape[0]):
        partner_count[agent] = 0
        closest_ratio[agent] = np.inf
        if previous_active[agent]:
            _separation_scan(
                agent, previous_position, previous_active, current_position, agent_radius,
                previous_obstacles, current_obstacles, obstacle_radius, cell_start, order,
                origin_x, origin_y, cell_size, columns, rows, partners, partner_count,
                closest_ratio,
            )  # fmt: skip


def _transition(vehicle: FixedWingParams, dt: float) -> tuple[FloatArray, int, float]:
    substeps = max(1, math.ceil(dt / vehicle.max_substep - 1e-9))
    substep = dt / substeps
    matrix = roll_transition_matrix(vehicle, substep)
    return np.ascontiguousarray(matrix.reshape(4)), substeps, substep


def _polynomial_trigonometry_holds(
    airspeed: FloatArray, params: FloatArray, gravity: float, substep: float
) -> bool:
    """Whether the model step may use its polynomial sin, cos and tan.

    They hold for a bank up to 1.3 rad and half a sub-step's turn up to 0.5 rad; the
    roll loop follows commands within the bank limit with little overshoot, so the
    bank limit plus 0.25 rad must stay below 1.3 rad, and half the turn at that bank
    below 0.5 rad. Otherwise the step calls the library functions (slower).
    """
    if airspeed.size == 0:
        return True
    bank = float(np.max(params[:, _step.P_MAX_BANK])) + 0.25
    if bank > 1.3:
        return False
    half_turn = 0.5 * math.tan(bank) * gravity / float(np.min(airspeed)) * substep
    return half_turn < 0.5


class CompiledSwarm:
    """The state of a scenario in flight, advanced one compiled step at a time.

    Parameters
    ----------
    scenario : Scenario
    vehicle : FixedWingParams, optional
    cutoff_tolerance : float, optional
        Ignore bodies whose force is below this fraction of their peak everywhere
        beyond their distance (see :mod:`wingfield.kernels.cutoff`); ``None``: every
        body counts (the exact law).
    count_violations : bool
        Track the pairs that come closer than their protected radius
        (``violated_pairs``), the closest approach of all (``min_separation_ratio``) and
        each agent's (``closest_ratio``).
    """

    def __init__(
        self,
        scenario: Scenario,
        *,
        vehicle: FixedWingParams | None = None,
        cutoff_tolerance: float | None = None,
        count_violations: bool = False,
    ) -> None:
        self.scenario = scenario
        self.vehicle = vehicle = vehicle or FixedWingParams()
        agents = scenario.agents
        self.n_agents = n_agents = len(agents)
        self.n_obstacles = n_obstacles = len(scenario.obstacles)
        self.dt = dt = scenario.dt
        self.params = np.array([guidance_parameter_row(a.guidance, dt) for a in agents])
        self.start, self.goal, self.airspeed, self.goal_radius = scenario.agent_arrays(
            vehicle.gravity
        )
        self.position = self.start.copy()
        self.course = wrap_angle(np.array([a.initial_course() for a in agents]))
        self.bank = np.zeros(n_agents)
        self.roll_rate = np.zeros(n_agents)
        self.active = np.ones(n_agents, dtype=bool)
        self.reached = np.zeros(n_agents, dtype=bool)
        self.time_to_goal = np.full(n_agents, np.nan)
        radii = scenario.body_radii()
        self.agent_radius = np.ascontiguousarray(radii[:n_agents])
        self.obstacle_radius = np.ascontiguousarray(radii[n_agents:])
        self.obstacle_start, self.obstacle_velocity = scenario.obstacle_arrays()
        self.transition, self.substeps, self.substep = _transition(vehicle, dt)
        self.polynomial = _polynomial_trigonometry_holds(
            self.airspeed, self.params, vehicle.gravity, self.substep
        )
        self.use_grid = cutoff_tolerance is not None
        if cutoff_tolerance is not None:
            self.agent_cutoff = np.array(
                [self._cutoff(a.protected_radius, a.guidance, cutoff_tolerance) for a in agents]
            )
            self.obstacle_cutoff = np.array(
                [
                    max(
                        self._cutoff(o.protected_radius, a.guidance, cutoff_tolerance)
                        for a in agents
                    )
                    for o in scenario.obstacles
                ],
                dtype=np.float64,
            ).reshape(n_obstacles)
        else:
            self.agent_cutoff = np.full(n_agents, np.inf)
            self.obstacle_cutoff = np.full(n_obstacles, np.inf)
        if cutoff_tolerance is not None and n_agents > 1:
            # an agent's own law decides the cutoff of the bodies it sees; take the widest
            self.agent_cutoff = np.full(n_agents, float(np.max(self.agent_cutoff)))
        largest_radius = float(np.max(self.agent_radius))
        travel = 2.0 * float(np.max(self.airspeed)) * dt
        reach = largest_radius + travel
        self.violation_reach = reach
        #: The separation check's cells: wide enough that every approach closer than
        #: ``CLOSEST_EXACT`` protected radii is found (``closest_ratio``) [m].
        self._check_cell = CLOSEST_EXACT * largest_radius + travel
        self.cell_size = max(reach, float(np.max(self.agent_cutoff)) if self.use_grid else 0.0)
        #: With a cutoff and at least ``RANGES_FROM`` agents, each agent's candidates
        #: come from neighbour ranges built with the cutoff plus this skin [m], rebuilt
        #: once an agent has moved half of it; smaller swarms search the cell grid every
        #: step, which sums the forces in agent order, as :func:`simulate` does.
        self.use_ranges = self.use_grid and n_agents >= RANGES_FROM
        self.range_skin = _SKIN_STEPS * float(np.max(self.airspeed, initial=0.0)) * dt
        self.range_builds = 0
        self._ranges: NeighbourRanges | None = None
        # (zeros: the pair pass reads up to ``_LANES - 1`` slots past the last body)
        self._bodies_buffer = np.zeros((6, n_agents + _LANES - 1))
        self._pair_sums = np.empty((2, n_agents))
        #: Every agent has the same radius and repulsion parameters: with ranges, each
        #: pair is then evaluated once (the pair force is odd, see the step kernel).
        repulsion = self.params[:, _REPULSION_COLUMNS]
        self.uniform = bool(
            n_agents > 0
            and np.all(self.agent_radius == self.agent_radius[0])
            and np.all(repulsion == repulsion[0])
        )
        self._range_reference = self.position.copy()
        self.count_violations = count_violations
        self.violated_pairs: set[tuple[int, int]] = set()
        #: With ``count_violations``: each agent's closest approach so far to any
        #: higher-numbered agent or any obstacle, over the pair's protected radius;
        #: exact below ``CLOSEST_EXACT``, an upper bound above (inf: no body was near
        #: enough to be checked); its minimum is ``min_separation_ratio``.
        self.closest_ratio = np.full(n_agents, np.inf)
        self.steps_done = 0
        self._arrived = np.zeros(n_agents, dtype=bool)
        self._entry = np.zeros(n_agents)
        self._command = np.zeros(n_agents)
        #: The guidance memory ``(N, 3)``: each agent's last bank command and low-passed
        #: unit vector along its net force (columns ``M_BANK``, ``M_FORCE_EAST``,
        #: ``M_FORCE_NORTH`` of :mod:`wingfield.kernels._step`); NaN before the first
        #: step, frozen once the agent has arrived.
        self.memory = np.full((n_agents, MEMORY_COLUMNS), np.nan)
        self.last_command = np.zeros(n_agents)
        self.velocity = np.ascontiguousarray(
            self.airspeed[:, None] * np.stack((np.cos(self.course), np.sin(self.course)), axis=-1)
        )
        self.agent_cutoff_squared = self.agent_cutoff**2
        #: The widest cutoff [m]: the neighbour ranges reach it plus the skin.
        self._widest_cutoff = math.sqrt(float(np.max(self.agent_cutoff_squared)))
        self.obstacle_cutoff_squared = self.obstacle_cutoff**2
        self._previous: FloatArray | None = None
        self._previous_active: BoolArray | None = None
        self._pending = False
        self._partners = np.zeros((n_agents, _PARTNERS), dtype=np.int64)
        self._partner_count = np.zeros(n_agents, dtype=np.int64)
        self._closest_ratio = np.full(n_agents, np.inf)

    @staticmethod
    def _cutoff(b: float, params: GuidanceParams, tolerance: float) -> float:
        band = params.tie_break_band if params.head_on_tie_break else 0.0
        return cutoff_radius(b, tolerance=tolerance, gamma=params.gamma, tie_break_band=band)

    def obstacle_position(self, step: int) -> FloatArray:
        """Obstacle positions at the start of ``step`` ``(M, 2)`` [m]."""
        result: FloatArray = _obstacle_positions(
            self.obstacle_start, self.obstacle_velocity, step, self.dt
        )
        return result

    def _check_grid(self, position: FloatArray, active: BoolArray) -> CellGrid:
        return build_cell_grid(
            np.ascontiguousarray(position[:, 0]),
            np.ascontiguousarray(position[:, 1]),
            active,
            self._check_cell,
        )

    def _collect(self, previous_active: BoolArray) -> None:
        counts = self._partner_count
        for agent in np.flatnonzero(counts):
            if counts[agent] > self._partners.shape[1]:
                raise RuntimeError(
                    f"agent {agent} came within its protected radius of {counts[agent]} "
                    f"bodies in one step; only {self._partners.shape[1]} can be recorded"
                )
            for other in self._partners[agent, : counts[agent]]:
                self.violated_pairs.add((int(agent), int(other)))
        checked = np.where(previous_active, self._closest_ratio, np.inf)
        np.minimum(self.closest_ratio, checked, out=self.closest_ratio)

    def step(self) -> None:
        """Advance every flying agent by one ``dt``."""
        self._fly(1)

    def advance(self, steps: int) -> None:
        """Advance every flying agent by ``steps`` steps of ``dt``, as many calls of
        :meth:`step` would, to the last bit.

        The steps run in one compiled call (one per step with ``count_violations``, which
        collects the pairs in Python): no interpreter between steps, so the threads go
        from one step's parallel loops to the next without going to sleep. Agents that
        arrive stay frozen for the remaining steps.
        """
        if steps < 0:
            raise ValueError(f"steps must be at least 0, got {steps}")
        if self.count_violations:
            for _ in range(steps):
                self._fly(1)
        elif steps > 0:
            self._fly(steps)

    def _fly(self, steps: int) -> None:
        step = self.steps_done
        check = self.count_violations and self._previous is not None
        if check:
            assert self._previous is not None and self._previous_active is not None
            previous, previous_active = self._previous, self._previous_active
            check_grid = self._check_grid(previous, previous_active)
            previous_obstacles = np.ascontiguousarray(self.obstacle_position(step - 1))
        else:
            previous, previous_active = self.position, self.active
            check_grid = _NO_GRID
            previous_obstacles = self.obstacle_start
        # the positions and flags after this step, kept for the next step's check
        current = self.position.copy() if self.count_violations else self.position
        current_active = self.active.copy() if self.count_violations else self.active
        order, ranges, row_start = self._ranges or (_NO_CELLS[:0], _NO_RANGES, _NO_ROWS)
        range_radius = max(self._widest_cutoff + self.range_skin, self.violation_reach)
        threads = numba.get_num_threads()
        if self.n_agents < PARALLEL_FROM:
            # waking the threads would cost more than they save
            numba.set_num_threads(1)
        try:
            *built, builds = _fly_steps(
                steps,
                step,
                self.dt,
                self.use_grid,
                self.use_ranges,
                self._ranges is not None,
                order,
                ranges,
                row_start,
                self._range_reference,
                self.range_skin,
                range_radius,
                self.cell_size,
                self.position,
                self.course,
                self.bank,
                self.roll_rate,
                self.velocity,
                self.airspeed,
                self.goal,
                self.goal_radius,
                self.active,
                self.reached,
                self.time_to_goal,
                self.params,
                self.agent_radius,
                self.agent_cutoff_squared,
                self.obstacle_start,
                self.obstacle_velocity,
                self.obstacle_radius,
                self.obstacle_cutoff_squared,
                self.uniform,
                self._bodies_buffer,
                self._pair_sums,
                self.transition,
                self.substeps,
                self.substep,
                self.polynomial,
                self.vehicle.gravity,
                self._command,
                self.memory,
                self._arrived,
                self._entry,
                check,
                previous,
                previous_active,
                previous_obstacles,
                current,
                *check_grid,
                self._partners,
                self._partner_count,
                self._closest_ratio,
            )
        finally:
            numba.set_num_threads(threads)
        if self.use_ranges:
            self._ranges = (built[0], built[1], built[2])
            self.range_builds += builds
        if check:
            self._collect(previous_active)
        if self.count_violations:
            self._previous = current
            self._previous_active = current_active
            self._pending = True
        self.last_command = self._command.copy()
        self.steps_done = step + steps

    def finish(self) -> None:
        """Check the separation over the last step flown (``step`` checks the one before)."""
        if not (self.count_violations and self._pending and self._previous is not None):
            return
        assert self._previous_active is not None
        step = self.steps_done
        _separation_only(
            self._previous,
            self._previous_active,
            self.position,
            self.agent_radius,
            np.ascontiguousarray(self.obstacle_position(step - 1)),
            np.ascontiguousarray(self.obstacle_position(step)),
            self.obstacle_radius,
            *self._check_grid(self._previous, self._previous_active),
            self._partners,
            self._partner_count,
            self._closest_ratio,
        )
        self._collect(self._previous_active)
        self._pending = False

    @property
    def min_separation_ratio(self) -> float:
        """The closest approach of any pair so far, over its protected radius (with
        ``count_violations``; inf before any check): the least of ``closest_ratio``."""
        return float(np.min(self.closest_ratio, initial=np.inf))

    @property
    def violations(self) -> int:
        """Number of distinct pairs that have come closer than their protected radius."""
        return len(self.violated_pairs)


def simulate_compiled(
    scenario: Scenario,
    *,
    vehicle: FixedWingParams | None = None,
    cutoff_tolerance: float | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> Trajectory:
    """Fly a scenario with the compiled engine; the result of :func:`wingfield.sim.simulate`.

    Parameters
    ----------
    scenario : Scenario
    vehicle : FixedWingParams, optional
    cutoff_tolerance : float, optional
        See :class:`CompiledSwarm`; ``None`` (default) flies the exact law.
    progress : callable, optional
        ``progress(done, total)`` after each step.

    Returns
    -------
    Trajectory
    """
    swarm = CompiledSwarm(scenario, vehicle=vehicle, cutoff_tolerance=cutoff_tolerance)
    n_agents = swarm.n_agents
    n_steps = max(1, math.ceil(scenario.duration / scenario.dt - 1e-9))
    samples = n_steps + 1
    position = np.empty((samples, n_agents, 2))
    course = np.empty((samples, n_agents))
    bank = np.empty((samples, n_agents))
    roll_rate = np.empty((samples, n_agents))
    commands = np.zeros((samples, n_agents))
    active_history = np.zeros((samples, n_agents), dtype=bool)
    obstacle_position = np.empty((samples, swarm.n_obstacles, 2))

    def record(index: int) -> None:
        position[index] = swarm.position
        course[index] = swarm.course
        bank[index] = swarm.bank
        roll_rate[index] = swarm.roll_rate
        active_history[index] = swarm.active
        obstacle_position[index] = swarm.obstacle_position(index)

    record(0)
    last = n_steps
    for step in range(n_steps):
        swarm.step()
        commands[step] = swarm.last_command
        record(step + 1)
        if progress is not None:
            progress(step + 1, n_steps)
        if not swarm.active.any():
            last = step + 1
            break
    commands[last] = commands[last - 1]
    keep = slice(0, last + 1)
    return Trajectory(
        scenario=scenario,
        time=np.arange(last + 1, dtype=np.float64) * scenario.dt,
        position=position[keep],
        course=course[keep],
        bank=bank[keep],
        roll_rate=roll_rate[keep],
        bank_command=commands[keep],
        active=active_history[keep],
        obstacle_position=obstacle_position[keep],
        reached=swarm.reached.copy(),
        time_to_goal=swarm.time_to_goal.copy(),
    )


@njit(cache=True, parallel=True, fastmath=_REASSOCIATE)
def _fly_batch(
    start: FloatArray,
    course0: FloatArray,
    airspeed: FloatArray,
    goal: FloatArray,
    goal_radius: FloatArray,
    radius: FloatArray,
    params: FloatArray,
    transition: FloatArray,
    substeps: int,
    substep: float,
    gravity: float,
    max_steps: int,
) -> tuple[BoolArray, IntArray, FloatArray]:
    batches, agents = start.shape[0], start.shape[1]
    reached = np.zeros((batches, agents), dtype=np.bool_)
    steps_flown = np.zeros(batches, dtype=np.int64)
    closest_ratio = np.full(batches, np.inf)
    no_obstacles = np.empty((0, 2))
    no_radius = np.empty(0)
    no_index = np.zeros(1, dtype=np.int64)
    for batch in prange(batches):
        position = start[batch].copy()
        course = course0[batch].copy()
        bank = np.zeros(agents)
        roll_rate = np.zeros(agents)
        speed = airspeed[batch]
        own_goal = goal[batch]
        own_radius = radius[batch]
        own_params = params[batch]
        active = np.ones(agents, dtype=np.bool_)
        cutoff_squared = np.full(agents, np.inf)
        x = np.empty(agents)
        y = np.empty(agents)
        vx = np.empty(agents)
        vy = np.empty(agents)
        command = np.zeros(agents)
        memory = np.full((agents, MEMORY_COLUMNS), np.nan)
        old = np.empty((agents, 2))
        body_x = np.empty(agents)
        body_y = np.empty(agents)
        body_vx = np.empty(agents)
        body_vy = np.empty(agents)
        body_radius = np.empty(agents)
        step = 0
        while step < max_steps:
            for agent in range(agents):
                x[agent] = position[agent, 0]
                y[agent] = position[agent, 1]
                vx[agent] = speed[agent] * math.cos(course[agent])
                vy[agent] = speed[agent] * math.sin(course[agent])
            flying = 0
            for agent in range(agents):
                if active[agent]:
                    body_x[flying] = x[agent]
                    body_y[flying] = y[agent]
                    body_vx[flying] = vx[agent]
                    body_vy[flying] = vy[agent]
                    body_radius[flying] = own_radius[agent]
                    flying += 1
            for agent in range(agents):
                command[agent] = 0.0
                if not active[agent]:
                    continue
                force_x, force_y = agent_force(
                    x[agent], y[agent], vx[agent], vy[agent], own_goal[agent, 0],
                    own_goal[agent, 1], own_params[agent], body_x[:flying], body_y[:flying],
                    body_vx[:flying], body_vy[:flying], body_radius[:flying],
                    cutoff_squared[:flying], no_obstacles, no_obstacles, no_radius,
                    no_radius, False, no_index, 0.0, 0.0, 1.0, 1, 1,
                )  # fmt: skip
                pull_x, pull_y = attraction_force(
                    x[agent], y[agent], own_goal[agent, 0], own_goal[agent, 1],
                    own_params[agent],
                )  # fmt: skip
                command[agent], east, north = bank_from_force(
                    force_x, force_y, pull_x, pull_y, vx[agent], vy[agent], course[agent],
                    speed[agent], own_params[agent], memory[agent, M_BANK],
                    memory[agent, M_FORCE_EAST], memory[agent, M_FORCE_NORTH], gravity,
                )  # fmt: skip
                memory[agent, M_BANK] = command[agent]
                memory[agent, M_FORCE_EAST] = east
                memory[agent, M_FORCE_NORTH] = north
            old[:, :] = position
            for agent in range(agents):
                if active[agent]:
                    advance_agent(
                        agent,
                        position,
                        course,
                        bank,
                        roll_rate,
                        speed,
                        command[agent],
                        transition,
                        substeps,
                        substep,
                        gravity,
                    )
            for agent in range(agents):
                if not active[agent]:
                    continue
                for other in range(agent + 1, agents):
                    if not active[other]:
                        continue
                    distance = segment_distance(
                        old[agent, 0] - old[other, 0],
                        old[agent, 1] - old[other, 1],
                        position[agent, 0] - position[other, 0],
                        position[agent, 1] - position[other, 1],
                    )
                    ratio = distance / max(own_radius[agent], own_radius[other])
                    closest_ratio[batch] = min(closest_ratio[batch], ratio)
            still_flying = False
            for agent in range(agents):
                if not active[agent]:
                    continue
                arrived, _ = arrival(
                    old[agent, 0],
                    old[agent, 1],
                    position[agent, 0],
                    position[agent, 1],
                    own_goal[agent, 0],
                    own_goal[agent, 1],
                    goal_radius[batch, agent],
                )
                if arrived:
                    active[agent] = False
                    reached[batch, agent] = True
                else:
                    still_flying = True
            step += 1
            if not still_flying:
                break
        steps_flown[batch] = step
    return reached, steps_flown, closest_ratio


@dataclass(frozen=True)
class EncounterBatch:
    """Results of :func:`fly_encounters`.

    Attributes
    ----------
    reached : ndarray of bool, shape (B, N)
        Which agents arrived.
    steps : ndarray of int, shape (B,)
        Steps flown by each encounter (to its last arrival, or ``max_steps``).
    min_separation_ratio : ndarray, shape (B,)
        Smallest separation of any pair within steps over the pair's larger ``b``.
    """

    reached: NDArray[np.bool_]
    steps: NDArray[np.int64]
    min_separation_ratio: FloatArray


def fly_encounters(
    start: ArrayLike,
    goal: ArrayLike,
    airspeed: ArrayLike,
    protected_radius: ArrayLike,
    *,
    params: GuidanceParams | None = None,
    vehicle: FixedWingParams | None = None,
    dt: float = 0.05,
    max_steps: int = 10_000,
    goal_radius: float | None = None,
) -> EncounterBatch:
    """Fly B independent encounters of N agents each (no obstacles) in parallel.

    Every encounter is flown as :func:`wingfield.sim.simulate` would fly it (initial
    course toward the goal, one law for all agents), each to its own end.

    Parameters
    ----------
    start, goal : ndarray, shape (B, N, 2)
        [m]
    airspeed, protected_radius : ndarray, shape (B, N)
        [m/s] and [m], positive.
    params : GuidanceParams, optional
    vehicle : FixedWingParams, optional
    dt : float
        [s]
    max_steps : int
    goal_radius : float, optional
        [m]; ``None``: the default of :meth:`AgentSpec.resolved_goal_radius`.

    Returns
    -------
    EncounterBatch
    """
    params = params or GuidanceParams()
    vehicle = vehicle or FixedWingParams()
    start_array = np.ascontiguousarray(start, dtype=np.float64)
    goal_array = np.ascontiguousarray(goal, dtype=np.float64)
    if (
        start_array.ndim != 3
        or start_array.shape[-1] != 2
        or goal_array.shape != start_array.shape
    ):
        raise ValueError(
            "start and goal must both have shape (B, N, 2), got "
            f"{start_array.shape} and {goal_array.shape}"
        )
    shape = start_array.shape[:2]
    speed = np.ascontiguousarray(np.broadcast_to(np.asarray(airspeed, np.float64), shape))
    radius = np.ascontiguousarray(np.broadcast_to(np.asarray(protected_radius, np.float64), shape))
    for name, values in (("airspeed", speed), ("protected_radius", radius)):
        if not np.all(np.isfinite(values)) or np.any(values <= 0.0):
            raise ValueError(f"{name} must be positive and finite")
    if not (math.isfinite(dt) and dt > 0.0):
        raise ValueError(f"dt must be positive and finite, got {dt!r}")
    if goal_radius is None:
        turn = speed**2 / (vehicle.gravity * math.tan(params.max_bank))
        arrive = np.maximum(10.0, turn)
    else:
        arrive = np.full(shape, float(goal_radius))
    row = guidance_parameter_row(params, dt)
    rows = np.ascontiguousarray(np.broadcast_to(row, (*shape, row.size)))
    offset = goal_array - start_array
    course = wrap_angle(np.arctan2(offset[..., 1], offset[..., 0]))
    transition, substeps, substep = _transition(vehicle, dt)
    reached, steps, ratio = _fly_batch(
        start_array,
        np.ascontiguousarray(course),
        speed,
        goal_array,
        np.ascontiguousarray(arrive),
        radius,
        rows,
        transition,
        substeps,
        substep,
        vehicle.gravity,
        int(max_steps),
    )
    return EncounterBatch(reached, steps, ratio)


@njit(cache=True, fastmath=_REASSOCIATE)
def _one_step(
    state: FloatArray,
    goal: FloatArray,
    obstacle_position: FloatArray,
    obstacle_velocity: FloatArray,
    obstacle_radius: FloatArray,
    params: FloatArray,
    gravity: float,
) -> tuple[float, float, float]:
    # state: x, y, course, airspeed, last command, then optionally the low-passed force
    # direction east and north (NaN or absent: none)
    x = state[0:1]
    y = state[1:2]
    vx = np.empty(1)
    vy = np.empty(1)
    vx[0] = state[3] * math.cos(state[2])
    vy[0] = state[3] * math.sin(state[2])
    no_index = np.zeros(1, dtype=np.int64)
    cutoff = np.full(obstacle_radius.shape[0], np.inf)
    no_bodies = np.empty(0)
    force_x, force_y = agent_force(
        x[0], y[0], vx[0], vy[0], goal[0, 0], goal[0, 1], params[0], no_bodies, no_bodies,
        no_bodies, no_bodies, no_bodies, no_bodies, obstacle_position, obstacle_velocity,
        obstacle_radius, cutoff, False, no_index, 0.0, 0.0, 1.0, 1, 1,
    )  # fmt: skip
    pull_x, pull_y = attraction_force(x[0], y[0], goal[0, 0], goal[0, 1], params[0])
    east = state[5] if state.shape[0] > 5 else math.nan
    north = state[6] if state.shape[0] > 6 else math.nan
    return bank_from_force(
        force_x, force_y, pull_x, pull_y, vx[0], vy[0], state[2], state[3], params[0],
        state[4], east, north, gravity,
    )  # fmt: skip


@njit(cache=True, fastmath=_REASSOCIATE)
def _one_command(
    state: FloatArray,
    goal: FloatArray,
    obstacle_position: FloatArray,
    obstacle_velocity: FloatArray,
    obstacle_radius: FloatArray,
    params: FloatArray,
    gravity: float,
) -> float:
    # the command of _one_step alone
    command, _, _ = _one_step(
        state, goal, obstacle_position, obstacle_velocity, obstacle_radius, params, gravity
    )
    return command


def one_uav_step(
    position: FloatArray,
    course: float,
    airspeed: float,
    goal: FloatArray,
    obstacle_position: FloatArray,
    obstacle_velocity: FloatArray,
    obstacle_radius: FloatArray,
    params: GuidanceParams | None = None,
    *,
    previous_command: float = math.nan,
    previous_force_direction: tuple[float, float] = (math.nan, math.nan),
    dt: float = 0.02,
    gravity: float = 9.80665,
) -> tuple[float, float, float]:
    """One guidance call for one UAV among M bodies: the command and the new memory.

    :func:`wingfield.guidance.guidance_step` for one UAV (net force, course and bank
    command, jitter suppression), compiled and without threads. Pass the returned
    memory to the next call.

    Parameters
    ----------
    position, goal : ndarray, shape (2,)
        [m]
    course, airspeed : float
        [rad], [m/s]
    obstacle_position, obstacle_velocity : ndarray, shape (M, 2)
    obstacle_radius : ndarray, shape (M,)
    params : GuidanceParams, optional
    previous_command : float
        The last command returned [rad]; NaN for the first call.
    previous_force_direction : tuple of float
        The last low-passed unit vector along the net force (east, north) returned; NaN
        for the first call.
    dt : float
        [s] How long the command will be held (50 Hz: 0.02 s).
    gravity : float

    Returns
    -------
    command, force_east, force_north : float
        The bank command [rad] and the new low-passed force direction (the memory
        :class:`~wingfield.guidance.GuidanceMemory` holds, with the command).
    """
    row = guidance_parameter_row(params or GuidanceParams(), dt)[None, :]
    east, north = previous_force_direction
    state = np.array(
        [position[0], position[1], course, airspeed, previous_command, east, north],
        dtype=np.float64,
    )
    command, new_east, new_north = _one_step(
        state,
        np.ascontiguousarray(np.reshape(goal, (1, 2)), dtype=np.float64),
        np.ascontiguousarray(obstacle_position, dtype=np.float64),
        np.ascontiguousarray(obstacle_velocity, dtype=np.float64),
        np.ascontiguousarray(obstacle_radius, dtype=np.float64),
        row,
        gravity,
    )
    return float(command), float(new_east), float(new_north)


def one_uav_command(
    position: FloatArray,
    course: float,
    airspeed: float,
    goal: FloatArray,
    obstacle_position: FloatArray,
    obstacle_velocity: FloatArray,
    obstacle_radius: FloatArray,
    params: GuidanceParams | None = None,
    *,
    previous_command: float = math.nan,
    previous_force_direction: tuple[float, float] = (math.nan, math.nan),
    dt: float = 0.02,
    gravity: float = 9.80665,
) -> float:
    """The bank command of :func:`one_uav_step` alone [rad] (same parameters)."""
    command, _, _ = one_uav_step(
        position, course, airspeed, goal, obstacle_position, obstacle_velocity,
        obstacle_radius, params, previous_command=previous_command,
        previous_force_direction=previous_force_direction, dt=dt, gravity=gravity,
    )  # fmt: skip
    return command
