"""The constant-airspeed coordinated-turn model of a fixed-wing UAV, with a roll loop.

The lateral part of MATLAB's fixed-wing guidance model, which the paper flew (eq. 1),
without wind and at constant altitude and airspeed:

.. code-block:: text

    x'   = V cos(psi)
    y'   = V sin(psi)
    psi' = (g / V) tan(phi)
    phi'' = P (phi_c - phi) - D phi'        [P, D] = [3402.97, 116.67]

The roll loop is a critically damped second-order system with a natural frequency of
about 58 rad/s (a time constant of 17 ms), far stiffer than any useful guidance step.
It is integrated exactly for the bank command held over a sub-step (its 2x2 transition
matrix), and the course and position follow with the trapezoidal rule for the turn rate
and the exact chord of a constant-rate turn. Each step of ``dt`` is split into sub-steps
of at most ``max_substep``, so that results do not depend on ``dt`` beyond the rate at
which commands are held (tested: halving ``dt`` moves trajectories by centimetres).

Positive bank turns counter-clockwise (``psi`` grows), as ``psi' = (g/V) tan(phi)`` says.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import ArrayLike
from scipy.linalg import expm

from wingfield._validation import require_positive
from wingfield.angles import wrap_angle
from wingfield.fields._vectors import FloatArray, as_vectors, stack

__all__ = [
    "FixedWingParams",
    "FixedWingState",
    "coordinated_turn_step",
    "initial_state",
    "minimum_turn_radius",
    "roll_transition_matrix",
]


@dataclass(frozen=True, kw_only=True)
class FixedWingParams:
    """Parameters of the coordinated-turn model.

    Parameters
    ----------
    roll_stiffness : float
        ``P`` of the roll loop [1/s^2] (MATLAB's 3402.97).
    roll_damping : float
        ``D`` of the roll loop [1/s] (MATLAB's 116.67).
    gravity : float
        [m/s^2]
    max_substep : float
        Longest integration sub-step [s].
    """

    roll_stiffness: float = 3402.97
    roll_damping: float = 116.67
    gravity: float = 9.80665
    max_substep: float = 0.005

    def __post_init__(self) -> None:
        for name in ("roll_stiffness", "roll_damping", "gravity", "max_substep"):
            require_positive(name, getattr(self, name))


@dataclass(frozen=True)
class FixedWingState:
    """State of N fixed-wing UAVs (any leading batch axes).

    Attributes
    ----------
    position : ndarray, shape (..., 2)
        ENU position [m].
    course : ndarray, shape (...)
        Course from east, counter-clockwise, in [-pi, pi) [rad].
    bank : ndarray, shape (...)
        Bank angle [rad], positive for a counter-clockwise turn.
    roll_rate : ndarray, shape (...)
        [rad/s]
    airspeed : ndarray, shape (...)
        [m/s], positive and constant.
    """

    position: FloatArray
    course: FloatArray
    bank: FloatArray
    roll_rate: FloatArray
    airspeed: FloatArray

    @property
    def velocity(self) -> FloatArray:
        """Velocity ``(..., 2)`` [m/s]."""
        return self.airspeed[..., None] * stack(np.cos(self.course), np.sin(self.course))


def initial_state(position: ArrayLike, course: ArrayLike, airspeed: ArrayLike) -> FixedWingState:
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
    return FixedWingState(pos, heading, zeros, zeros.copy(), speed)


def minimum_turn_radius(
    airspeed: ArrayLike, max_bank: float, gravity: float = 9.80665
) -> FloatArray:
    """Radius of the tightest coordinated turn, ``V^2 / (g tan(max_bank))`` [m].

    Examples
    --------
    >>> round(float(minimum_turn_radius(15.0, math.radians(35.0))), 2)
    32.77
    """
    result: FloatArray = np.asarray(airspeed, dtype=np.float64) ** 2 / (
        gravity * math.tan(max_bank)
    )
    return result


@lru_cache(maxsize=64)
def _transition(
    stiffness: float, damping: float, substep: float
) -> tuple[float, float, float, float]:
    system = np.array([[0.0, 1.0], [-stiffness, -damping]])
    matrix = expm(system * substep)
    return (float(matrix[0, 0]), float(matrix[0, 1]), float(matrix[1, 0]), float(matrix[1, 1]))


def roll_transition_matrix(params: FixedWingParams, substep: float) -> FloatArray:
    """Exact transition matrix of the roll loop over ``substep`` for a held command.

    It maps ``(phi - phi_c, phi')`` at the start of the sub-step to their values at its end.

    Returns
    -------
    ndarray, shape (2, 2)
    """
    return np.array(_transition(params.roll_stiffness, params.roll_damping, substep)).reshape(2, 2)


def coordinated_turn_step(
    state: FixedWingState, bank_command: ArrayLike, params: FixedWingParams, dt: float
) -> FixedWingState:
    """Advance the UAVs by ``dt`` with the bank command held (zero-order hold).

    Parameters
    ----------
    state : FixedWingState
    bank_command : array_like, shape (...)
        [rad]
    params : FixedWingParams
    dt : float
        [s], positive.

    Returns
    -------
    FixedWingState
        A new state; the input is not modified.
    """
    require_positive("dt", dt)
    substeps = max(1, math.ceil(dt / params.max_substep - 1e-9))
    substep = dt / substeps
    m00, m01, m10, m11 = _transition(params.roll_stiffness, params.roll_damping, substep)
    command = np.asarray(bank_command, dtype=np.float64)
    turn_rate_scale = params.gravity / state.airspeed
    position = state.position.copy()
    course = state.course
    bank = state.bank
    roll_rate = state.roll_rate
    tan_bank = np.tan(bank)
    for _ in range(substeps):
        error = bank - command
        new_error = m00 * error + m01 * roll_rate
        roll_rate = m10 * error + m11 * roll_rate
        bank = command + new_error
        new_tan_bank = np.tan(bank)
        turn = 0.5 * (tan_bank + new_tan_bank) * turn_rate_scale * substep
        half_turn = 0.5 * turn
        chord = state.airspeed * substep * np.sinc(half_turn / np.pi)
        direction = course + half_turn
        position[..., 0] += chord * np.cos(direction)
        position[..., 1] += chord * np.sin(direction)
        course = course + turn
        tan_bank = new_tan_bank
    return FixedWingState(position, wrap_angle(course), bank, roll_rate, state.airspeed)
