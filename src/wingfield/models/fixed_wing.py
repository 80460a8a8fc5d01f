"""The constant-airspeed coordinated-turn model of a fixed-wing UAV, with a roll loop.

The lateral part of MATLAB's fixed-wing guidance model, which the paper flew (eq. 1),
without wind and at constant altitude and airspeed:

.. code-block:: text

    x'   = V cos(psi)
    y'   = V sin(psi)
    psi' = (g / V) tan(phi)
    phi'' = P (phi_c - phi) - D phi'        [P, D] = [3402.97, 116.67]

The bank command ``phi_c`` comes from the model's heading-to-bank autopilot
(:class:`~wingfield.models.autopilot.HeadingAutopilot`), held over each step. The roll
loop is a critically damped second-order system with a natural frequency of about
58 rad/s (a time constant of 17 ms), far stiffer than any useful guidance step. It is
integrated exactly for the command held over a sub-step (its 2x2 transition matrix),
and the course and position follow with the trapezoidal rule for the turn rate and the
exact chord of a constant-rate turn (:func:`turn_substep`, which the other fixed-wing
models share). Each step of ``dt`` is split into sub-steps of at most ``max_substep``,
so that results do not depend on ``dt`` beyond the rate at which commands are held
(tested: halving ``dt`` moves trajectories by centimetres).

Positive bank turns counter-clockwise (``psi`` grows), as ``psi' = (g/V) tan(phi)`` says.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np
from numpy.typing import ArrayLike
from scipy.linalg import expm

from wingfield.geometry import GRAVITY, FloatArray, as_vectors, wrap_angle
from wingfield.guidance.protocol import GuidanceCommand
from wingfield.models.autopilot import HeadingAutopilot
from wingfield.models.protocol import FixedWingState
from wingfield.validation import check_fields, quantity

#: The stiffest and the most damped roll loop a model may have: a natural frequency of
#: 1000 rad/s, far beyond any airframe, within what the loop's exact integration over a
#: sub-step can represent.
MAX_ROLL_STIFFNESS = 1e6
MAX_ROLL_DAMPING = 1e4

#: A roll response over one sub-step: ``(bank, roll_rate, command) -> (bank, roll_rate)``.
RollResponse = Callable[[FloatArray, FloatArray, FloatArray], tuple[FloatArray, FloatArray]]

__all__ = [
    "MAX_ROLL_DAMPING",
    "MAX_ROLL_STIFFNESS",
    "BankToTurnModel",
    "CoordinatedTurn",
    "RollResponse",
    "check_gravity",
    "level_flight",
    "roll_transition",
    "substeps",
    "turn_substep",
]


def level_flight(position: ArrayLike, course: ArrayLike, airspeed: ArrayLike) -> FixedWingState:
    """Wings-level state at the given positions, courses and airspeeds.

    Parameters
    ----------
    position : array_like, shape (..., 2)
        [m]
    course : array_like, shape (...)
        [rad]
    airspeed : array_like, shape (...)
        [m/s]
    """
    pos = as_vectors(position, "position").copy()
    heading = wrap_angle(course)
    speed = np.broadcast_to(np.asarray(airspeed, dtype=np.float64), heading.shape).copy()
    zeros = np.zeros_like(heading)
    return FixedWingState(pos, heading, zeros, zeros.copy(), speed, np.full(heading.shape, np.nan))


def substeps(dt: float, max_substep: float) -> tuple[int, float]:
    """How a step of ``dt`` [s] is split: the number of sub-steps, and their length [s]."""
    count = max(1, math.ceil(dt / max_substep - 1e-9))
    return count, dt / count


def turn_substep(
    position: FloatArray,
    course: FloatArray,
    airspeed: FloatArray,
    tan_bank: tuple[FloatArray, FloatArray],
    turn_rate_scale: FloatArray,
    substep: float,
) -> FloatArray:
    """Advance positions (in place) and courses over one sub-step of a coordinated turn.

    The turn rate ``(g / V) tan(phi)`` is integrated with the trapezoidal rule between the
    bank at the sub-step's start and end (``tan_bank``), and the position moves along the
    exact chord of a constant-rate turn of that angle.

    Parameters
    ----------
    position : ndarray, shape (..., 2)
        [m], updated in place.
    course : ndarray, shape (...)
        [rad] at the start of the sub-step (not wrapped).
    airspeed : ndarray, shape (...)
        [m/s]
    tan_bank : (ndarray, ndarray)
        ``tan(phi)`` at the start and at the end of the sub-step.
    turn_rate_scale : ndarray, shape (...)
        ``g / V`` [1/s].
    substep : float
        [s]

    Returns
    -------
    ndarray, shape (...)
        The course at the end of the sub-step [rad] (not wrapped).
    """
    turn = 0.5 * (tan_bank[0] + tan_bank[1]) * turn_rate_scale * substep
    half_turn = 0.5 * turn
    # sin(h) / h as numpy's sinc computes it, without its checks
    turns = half_turn / np.pi
    angle = np.pi * np.where(turns == 0.0, 1.0e-20, turns)
    chord = airspeed * substep * (np.sin(angle) / angle)
    direction = course + half_turn
    position[..., 0] += chord * np.cos(direction)
    position[..., 1] += chord * np.sin(direction)
    result: FloatArray = course + turn
    return result


@lru_cache(maxsize=64)
def _transition(
    stiffness: float, damping: float, substep: float
) -> tuple[float, float, float, float]:
    system = np.array([[0.0, 1.0], [-stiffness, -damping]])
    matrix = expm(system * substep)
    return (float(matrix[0, 0]), float(matrix[0, 1]), float(matrix[1, 0]), float(matrix[1, 1]))


def roll_transition(stiffness: float, damping: float, substep: float) -> FloatArray:
    """Exact transition matrix of the roll loop over ``substep`` for a held command.

    It maps ``(phi - phi_c, phi')`` at the start of the sub-step to their values at its end.

    Returns
    -------
    ndarray, shape (2, 2)
    """
    return np.array(_transition(stiffness, damping, substep)).reshape(2, 2)


class BankToTurnModel:
    """What every fixed-wing model of the package shares: a heading-to-bank autopilot
    (attribute ``autopilot``) whose bank command it holds over each step, gravity
    (attribute ``gravity``), and wings-level trimmed flight at the start.

    A model built on it is a frozen dataclass whose fields are checked on construction
    (their declared constraints, and gravity), and defines its ``name``, its longest
    sub-step (attribute ``max_substep``) and ``roll_response(substep)``: how the bank and
    the roll rate follow a command held over one sub-step. :meth:`integrate` does the
    rest, the same for every such model: the turn rate ``(g / V) tan(phi)`` and the
    position, sub-step by sub-step (:func:`turn_substep`).
    """

    autopilot: HeadingAutopilot
    gravity: float
    max_substep: float

    def __post_init__(self) -> None:
        check_fields(self)
        check_gravity(self.gravity)

    @property
    def max_bank(self) -> float:
        """The autopilot's bank limit [rad]."""
        return self.autopilot.max_bank

    def turn_radius(self, airspeed: ArrayLike) -> FloatArray:
        """``V^2 / (g tan(max_bank))`` [m]."""
        return self.autopilot.turn_radius(airspeed, self.gravity)

    def initial_state(
        self, position: ArrayLike, course: ArrayLike, airspeed: ArrayLike
    ) -> FixedWingState:
        """Wings level (:func:`level_flight`)."""
        return level_flight(position, course, airspeed)

    def step(self, state: FixedWingState, command: GuidanceCommand, dt: float) -> FixedWingState:
        """The autopilot's bank command for ``command``, then ``integrate`` over ``dt``."""
        bank_command = self.autopilot.command(
            command.course,
            command.authority,
            state.course,
            state.airspeed,
            state.bank_command,
            dt,
            self.gravity,
        )
        return self.integrate(state, bank_command, dt)

    def roll_response(self, substep: float) -> RollResponse:
        """``(bank, roll_rate, command) -> (bank, roll_rate)`` one sub-step of ``substep``
        [s] later, the command held [rad, rad/s]."""
        raise NotImplementedError  # pragma: no cover - each model defines it

    def integrate(
        self, state: FixedWingState, bank_command: ArrayLike, dt: float
    ) -> FixedWingState:
        """Advance the UAVs by ``dt`` [s] with ``bank_command`` [rad] held (zero-order hold).

        Returns a new state (the input is not modified) whose ``bank_command`` is the one
        held.
        """
        if not (math.isfinite(dt) and dt > 0.0):
            raise ValueError(f"dt must be positive and finite, got {dt!r}")
        count, substep = substeps(dt, self.max_substep)
        roll = self.roll_response(substep)
        command = np.asarray(bank_command, dtype=np.float64)
        turn_rate_scale = self.gravity / state.airspeed
        position = state.position.copy()
        course = state.course
        bank = state.bank
        roll_rate = state.roll_rate
        tan_bank = np.tan(bank)
        for _ in range(count):
            bank, roll_rate = roll(bank, roll_rate, command)
            new_tan_bank = np.tan(bank)
            course = turn_substep(
                position,
                course,
                state.airspeed,
                (tan_bank, new_tan_bank),
                turn_rate_scale,
                substep,
            )
            tan_bank = new_tan_bank
        held = np.broadcast_to(command, np.shape(bank)).copy()
        return FixedWingState(position, wrap_angle(course), bank, roll_rate, state.airspeed, held)


def check_gravity(gravity: float) -> None:
    """``ValueError`` unless ``gravity`` [m/s^2] is positive and finite."""
    if not (math.isfinite(gravity) and gravity > 0.0):
        raise ValueError(f"gravity must be positive and finite, got {gravity!r}")


@dataclass(frozen=True, kw_only=True)
class CoordinatedTurn(BankToTurnModel):
    """The coordinated-turn model with MATLAB's second-order roll loop.

    Parameters
    ----------
    roll_stiffness : float
        ``P`` of the roll loop [1/s^2] (MATLAB's 3402.97), at most
        :data:`MAX_ROLL_STIFFNESS`.
    roll_damping : float
        ``D`` of the roll loop [1/s] (MATLAB's 116.67), at most :data:`MAX_ROLL_DAMPING`.
    max_substep : float
        Longest integration sub-step [s].
    autopilot : HeadingAutopilot
        The heading-to-bank stage.
    gravity : float
        [m/s^2]
    """

    roll_stiffness: float = quantity(
        3402.97, unit="1/s^2", low=0.0, high=MAX_ROLL_STIFFNESS, low_open=True
    )
    roll_damping: float = quantity(
        116.67, unit="1/s", low=0.0, high=MAX_ROLL_DAMPING, low_open=True
    )
    max_substep: float = quantity(0.005, unit="s", low=0.0, low_open=True)
    autopilot: HeadingAutopilot = field(default_factory=HeadingAutopilot)
    gravity: float = GRAVITY

    @property
    def name(self) -> str:
        """``"kinematic"``."""
        return "kinematic"

    def roll_response(self, substep: float) -> RollResponse:
        """MATLAB's second-order roll loop over one sub-step, exactly (its transition
        matrix, :func:`roll_transition`)."""
        m00, m01, m10, m11 = _transition(self.roll_stiffness, self.roll_damping, substep)

        def advance(
            bank: FloatArray, roll_rate: FloatArray, command: FloatArray
        ) -> tuple[FloatArray, FloatArray]:
            error = bank - command
            new_error = m00 * error + m01 * roll_rate
            return command + new_error, m10 * error + m11 * roll_rate

        return advance
