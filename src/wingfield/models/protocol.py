"""What a vehicle model is: how a UAV moves under a guidance law's course command.

A model owns everything between the law and the motion: for a fixed-wing UAV the
heading-to-bank autopilot (:mod:`wingfield.models.autopilot`), the roll dynamics and the
turn. The simulator only calls :meth:`VehicleModel.step` and reads positions and
velocities, so a new model touches nothing in :mod:`wingfield.sim`.

Every model of the package is a fixed-wing model, and its state is a
:class:`FixedWingState` (named arrays with any batch shape), which the simulator records
into trajectories. :func:`check_vehicle_model` is the conformance check every model of the
package passes.
"""

from __future__ import annotations

import math
from typing import NamedTuple, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike

from wingfield.geometry import FloatArray, stack
from wingfield.guidance.protocol import GuidanceCommand

__all__ = ["FixedWingState", "VehicleModel", "check_vehicle_model"]


class FixedWingState(NamedTuple):
    """State of fixed-wing UAVs (any batch shape ``(...)``).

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
        [m/s], positive.
    bank_command : ndarray, shape (...)
        The bank command held over the last step [rad]; NaN before the first.
    """

    position: FloatArray
    course: FloatArray
    bank: FloatArray
    roll_rate: FloatArray
    airspeed: FloatArray
    bank_command: FloatArray

    @property
    def velocity(self) -> FloatArray:
        """Velocity ``(..., 2)`` [m/s] (constant airspeed along the course, no wind)."""
        return self.airspeed[..., None] * stack(np.cos(self.course), np.sin(self.course))


@runtime_checkable
class VehicleModel(Protocol):
    """The protocol of every vehicle model: an immutable, hashable value."""

    @property
    def name(self) -> str:
        """The registered name (``"kinematic"``)."""
        ...  # pragma: no cover

    @property
    def max_bank(self) -> float:
        """The bank limit [rad] (the metrics count the time spent at it)."""
        ...  # pragma: no cover

    def turn_radius(self, airspeed: ArrayLike) -> FloatArray:
        """Radius of the tightest turn at ``airspeed`` [m] (the default arrival radius)."""
        ...  # pragma: no cover

    def initial_state(
        self, position: ArrayLike, course: ArrayLike, airspeed: ArrayLike
    ) -> FixedWingState:
        """Trimmed, wings-level flight at the given positions, courses and airspeeds."""
        ...  # pragma: no cover

    def step(self, state: FixedWingState, command: GuidanceCommand, dt: float) -> FixedWingState:
        """The state ``dt`` later, flying ``command``; the input is not modified."""
        ...  # pragma: no cover


def _fly(model: VehicleModel, state: FixedWingState, dt: float, duration: float) -> FloatArray:
    """Positions after ``duration`` flying a course command that sweeps round."""
    steps = round(duration / dt)
    for index in range(steps):
        time = index * dt
        course = 1.2 * math.sin(0.25 * time) + 2.0 * np.arange(state.course.size).reshape(
            state.course.shape
        )
        command = GuidanceCommand(
            np.asarray(course, dtype=np.float64), np.ones(state.course.shape)
        )
        state = model.step(state, command, dt)
    return state.position


def check_vehicle_model(model: VehicleModel, *, dt: float = 0.05) -> None:
    """Run a model through the checks every model must pass; raise ``AssertionError`` if not.

    - the initial state is finite, wings level, with the given shapes;
    - a step does not modify its input and returns finite values of the same shapes,
      also for commands half a turn away and with no authority;
    - batch axes are batch axes: UAVs stepped in a ``(2, 3)`` batch fly as they do alone;
    - halving ``dt`` converges: over 20 s of a sweeping course command, the positions at
      ``dt / 2`` and ``dt / 4`` differ by less than 0.6 times (and at most 2 m) what those
      at ``dt`` and ``dt / 2`` do.

    Parameters
    ----------
    model : VehicleModel
    dt : float
        [s] The coarsest step of the convergence check.
    """
    position = np.array(
        [[[0.0, 0.0], [100.0, 0.0], [0.0, 100.0]], [[5.0, 5.0], [-50.0, 20.0], [9.0, -30.0]]]
    )
    course = np.array([[0.0, 1.0, -2.0], [3.0, -3.1, 0.5]])
    airspeed = np.array([[15.0, 20.0, 12.0], [25.0, 15.0, 18.0]])
    state = model.initial_state(position, course, airspeed)
    assert isinstance(state, FixedWingState), f"{model.name}: state must be a FixedWingState"
    assert state.position.shape == (2, 3, 2), f"{model.name}: position shape"
    assert all(np.shape(value) == (2, 3) for value in state[1:]), f"{model.name}: state shapes"
    assert np.all(state.bank == 0.0), f"{model.name}: the initial state must be wings level"
    assert np.all(np.isfinite(state.position)) and np.all(np.isfinite(state.course))
    before = [np.array(value, copy=True) for value in state]
    for course_cmd, authority in ((course + math.pi, 1.0), (course - 0.5, 0.0), (course, 1.0)):
        command = GuidanceCommand(course_cmd, np.full((2, 3), authority))
        moved = model.step(state, command, dt)
        assert all(
            np.array_equal(a, b, equal_nan=True) for a, b in zip(before, state, strict=True)
        ), f"{model.name}: step modified its input state"
        assert all(np.all(np.isfinite(value)) for value in moved), f"{model.name}: not finite"
        assert moved.position.shape == (2, 3, 2), f"{model.name}: step changed shapes"
        for row in range(2):
            for column in range(3):
                alone = model.step(
                    FixedWingState(*(np.asarray(value)[row, column] for value in state)),
                    GuidanceCommand(
                        np.asarray(course_cmd[row, column]), np.asarray(float(authority))
                    ),
                    dt,
                )
                assert all(
                    np.allclose(mine, theirs[row, column], atol=1e-9, equal_nan=True)
                    for mine, theirs in zip(alone, moved, strict=True)
                ), f"{model.name}: a UAV flies differently alone than in a batch"
    start = model.initial_state(position[0], course[0], airspeed[0])
    coarse = _fly(model, start, dt, 20.0)
    middle = _fly(model, start, dt / 2.0, 20.0)
    fine = _fly(model, start, dt / 4.0, 20.0)
    first = float(np.max(np.hypot(*(coarse - middle).T)))
    second = float(np.max(np.hypot(*(middle - fine).T)))
    assert second <= max(0.6 * first, 1e-6) and second < 2.0, (
        f"{model.name}: halving dt does not converge ({first:.3g} m, then {second:.3g} m)"
    )
