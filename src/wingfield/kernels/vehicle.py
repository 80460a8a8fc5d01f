"""The compiled twin of the coordinated-turn model (:mod:`wingfield.models.fixed_wing`).

:func:`airframe` compiles a :class:`~wingfield.models.CoordinatedTurn` for a step ``dt``
into an :class:`Airframe` (the roll loop's exact transition matrix over a sub-step, the
sub-steps, gravity); :func:`advance_block` moves a block of UAVs over one step with their
bank commands held, and tells which arrived within it. Two paths, bit for bit the
arithmetic of :meth:`~wingfield.models.CoordinatedTurn.integrate` to a few ulps:

- UAVs that hold their wings level (bank, roll rate and command exactly zero) fly the
  same chord along the same heading at every sub-step, with no trigonometry;
- the others turn: with polynomial sine, cosine and tangent
  (:func:`~wingfield.kernels.arithmetic.small_sin_cos_sinc`,
  :func:`~wingfield.kernels.arithmetic.bank_tangent`), sub-steps outside and UAVs inside so
  that the loop vectorises across UAVs, where they hold for the UAV
  (:func:`polynomial_holds`), or with the library's functions one UAV at a time.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from wingfield.geometry import FloatArray
from wingfield.kernels.arithmetic import bank_tangent, kernel, small_sin_cos_sinc, wrap_scalar
from wingfield.kernels.geometry import arrival
from wingfield.models.fixed_wing import CoordinatedTurn, roll_transition, substeps
from wingfield.models.protocol import VehicleModel

__all__ = [
    "Airframe",
    "VehicleArrays",
    "advance_agent",
    "advance_block",
    "airframe",
    "polynomial_holds",
]

BoolArray = NDArray[np.bool_]

# rows of the turning UAVs' scratch state in advance_block: one array, so that the
# compiler knows the rows do not overlap and vectorises the loop across UAVs
_X, _Y, _HEADING, _PHI, _RATE, _HELD, _STEP_LENGTH, _TURN_SCALE, _COS, _SIN, _TAN = range(11)
_SCRATCH_ROWS = 11


class Airframe(NamedTuple):
    """A coordinated-turn model compiled for one step.

    ``transition``: the roll loop's transition matrix over a sub-step, row by row
    ``(4,)``; ``substeps`` and ``substep`` [s]: how the step is split; ``gravity``
    [m/s^2].
    """

    transition: FloatArray
    substeps: int
    substep: float
    gravity: float


class VehicleArrays(NamedTuple):
    """The state of U UAVs, flattened over runs: ``position`` ``(U, 2)`` [m], ``course``,
    ``bank``, ``roll_rate`` ``(U,)`` [rad], [rad/s], ``velocity`` ``(U, 2)`` [m/s],
    ``airspeed`` ``(U,)`` [m/s], ``bank_command`` ``(U,)``: the command held over the last
    step (NaN before the first), and ``polynomial`` ``(U,)``: whether the UAV's step may
    use polynomial trigonometry."""

    position: FloatArray
    course: FloatArray
    bank: FloatArray
    roll_rate: FloatArray
    velocity: FloatArray
    airspeed: FloatArray
    bank_command: FloatArray
    polynomial: BoolArray


def airframe(model: VehicleModel, dt: float) -> Airframe:
    """The airframe of a coordinated-turn model for steps of ``dt`` [s].

    Raises
    ------
    ValueError
        For another model (the compiled engine has no twin of it).
    """
    if not isinstance(model, CoordinatedTurn):
        raise ValueError(f"the vehicle model {model.name!r} has no compiled twin")
    count, substep = substeps(dt, model.max_substep)
    matrix = roll_transition(model.roll_stiffness, model.roll_damping, substep)
    return Airframe(np.ascontiguousarray(matrix.reshape(4)), count, substep, model.gravity)


def polynomial_holds(airspeed: float, max_bank: float, frame: Airframe) -> bool:
    """Whether the step of a UAV may use the polynomial sine, cosine and tangent.

    They hold for a bank up to 1.3 rad and half a sub-step's turn up to 0.5 rad; the
    roll loop follows commands within the bank limit with little overshoot, so the
    bank limit plus 0.25 rad must stay below 1.3 rad, and half the turn at that bank
    below 0.5 rad. Otherwise the step calls the library functions (slower).
    """
    bank = max_bank + 0.25
    if bank > 1.3:
        return False
    half_turn = 0.5 * math.tan(bank) * frame.gravity / airspeed * frame.substep
    return half_turn < 0.5


@kernel()
def advance_agent(agent: int, vehicles: VehicleArrays, command: float, frame: Airframe) -> None:
    """:meth:`~wingfield.models.CoordinatedTurn.integrate` for one UAV, in place, with the
    library's trigonometry."""
    transition = frame.transition
    m00 = transition[0]
    m01 = transition[1]
    m10 = transition[2]
    m11 = transition[3]
    substep = frame.substep
    speed = vehicles.airspeed[agent]
    turn_rate_scale = frame.gravity / speed
    x = vehicles.position[agent, 0]
    y = vehicles.position[agent, 1]
    heading = vehicles.course[agent]
    phi = vehicles.bank[agent]
    rate = vehicles.roll_rate[agent]
    tan_bank = math.tan(phi)
    for _ in range(frame.substeps):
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
    vehicles.position[agent, 0] = x
    vehicles.position[agent, 1] = y
    vehicles.course[agent] = wrap_scalar(heading)
    vehicles.bank[agent] = phi
    vehicles.roll_rate[agent] = rate
    vehicles.velocity[agent, 0] = speed * math.cos(vehicles.course[agent])
    vehicles.velocity[agent, 1] = speed * math.sin(vehicles.course[agent])


@kernel(inline=True)
def advance_block(
    block: tuple[int, int],
    vehicles: VehicleArrays,
    goals: tuple[FloatArray, FloatArray],
    frame: Airframe,
    arrivals: tuple[BoolArray, BoolArray, FloatArray],
) -> None:
    """Move the UAVs ``block = (first, last)`` that are moving over one step, each holding
    its ``vehicles.bank_command``, and record their arrivals (the others stay where they
    are, and do not arrive).

    ``goals``: every UAV's goal ``(U, 2)`` and goal radius ``(U,)`` [m]; ``arrivals``:
    which UAVs move ``(U,)``, and the outputs, which arrived ``(U,)`` and where in the
    step (the fraction, ``(U,)``).

    Inlined into the step's block loop: compiled as a function of its own, its sub-step
    loop over the turning UAVs ran scalar, about twice as slow in a step.
    """
    first, last = block
    goal, goal_radius = goals
    moving, arrived, entry = arrivals
    transition = frame.transition
    m00 = transition[0]
    m01 = transition[1]
    m10 = transition[2]
    m11 = transition[3]
    substep = frame.substep
    gravity = frame.gravity
    position = vehicles.position
    course = vehicles.course
    bank = vehicles.bank
    roll_rate = vehicles.roll_rate
    velocity = vehicles.velocity
    airspeed = vehicles.airspeed
    command = vehicles.bank_command
    size = last - first
    old_x = position[first:last, 0].copy()
    old_y = position[first:last, 1].copy()
    # the slots of the UAVs that bank, or roll, or are commanded to (with polynomial
    # trigonometry, or with the library's), and of the others
    turning = np.empty(size, dtype=np.int64)
    library = np.empty(size, dtype=np.int64)
    level = np.empty(size, dtype=np.int64)
    count = 0
    library_count = 0
    level_count = 0
    for slot in range(size):
        agent = first + slot
        if moving[agent]:
            if bank[agent] == 0.0 and roll_rate[agent] == 0.0 and command[agent] == 0.0:
                level[level_count] = slot
                level_count += 1
            elif vehicles.polynomial[agent]:
                turning[count] = slot
                count += 1
            else:
                library[library_count] = slot
                library_count += 1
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
    for _ in range(frame.substeps):
        for index in range(level_count):
            track[0, index] += track[2, index]
            track[1, index] += track[3, index]
    for index in range(level_count):
        agent = first + level[index]
        position[agent, 0] = track[0, index]
        position[agent, 1] = track[1, index]
    for index in range(library_count):
        agent = first + library[index]
        advance_agent(agent, vehicles, command[agent], frame)
    # substeps outside, UAVs inside: the inner loop vectorises across UAVs
    state = np.empty((_SCRATCH_ROWS, count))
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
    for _ in range(frame.substeps):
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
        if moving[agent]:
            reached, fraction = arrival(
                old_x[slot], old_y[slot], position[agent, 0], position[agent, 1],
                goal[agent, 0], goal[agent, 1], goal_radius[agent],
            )  # fmt: skip
            arrived[agent] = reached
            entry[agent] = fraction
