"""The coordinated-turn model: exact roll loop, turn geometry, dt convergence, batching."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wingfield.models import (
    FixedWingParams,
    coordinated_turn_step,
    initial_state,
    minimum_turn_radius,
    roll_transition_matrix,
)

PARAMS = FixedWingParams()


def _runge_kutta_roll(
    bank: float, rate: float, command: float, duration: float
) -> tuple[float, float]:
    """The roll loop integrated with RK4 at a step far below its time constant."""

    def derivative(state: np.ndarray) -> np.ndarray:
        return np.array(
            [
                state[1],
                PARAMS.roll_stiffness * (command - state[0]) - PARAMS.roll_damping * state[1],
            ]
        )

    state = np.array([bank, rate])
    steps = 20000
    h = duration / steps
    for _ in range(steps):
        k1 = derivative(state)
        k2 = derivative(state + 0.5 * h * k1)
        k3 = derivative(state + 0.5 * h * k2)
        k4 = derivative(state + h * k3)
        state = state + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    return float(state[0]), float(state[1])


def test_roll_transition_matrix_matches_fine_runge_kutta_integration() -> None:
    duration = 0.04
    matrix = roll_transition_matrix(PARAMS, duration)
    bank, rate, command = 0.1, -0.5, 0.6
    exact = matrix @ np.array([bank - command, rate])
    reference_bank, reference_rate = _runge_kutta_roll(bank, rate, command, duration)
    assert exact[0] + command == pytest.approx(reference_bank, abs=1e-10)
    assert exact[1] == pytest.approx(reference_rate, abs=1e-8)


def test_roll_loop_is_critically_damped_and_settles_without_overshoot() -> None:
    state = initial_state([[0.0, 0.0]], [0.0], [15.0])
    command = math.radians(30.0)
    banks = []
    for _ in range(40):
        state = coordinated_turn_step(state, [command], PARAMS, 0.01)
        banks.append(float(state.bank[0]))
    assert max(banks) <= command * (1 + 1e-6)
    assert banks[-1] == pytest.approx(command, rel=1e-4)
    # about 58 rad/s: well on the way after one time constant (17 ms)
    assert banks[1] > 0.3 * command


def test_steady_turn_flies_a_circle_of_the_coordinated_turn_radius() -> None:
    bank = math.radians(30.0)
    airspeed = 15.0
    state = initial_state([[0.0, 0.0]], [0.0], [airspeed])
    for _ in range(20):  # settle the roll
        state = coordinated_turn_step(state, [bank], PARAMS, 0.05)
    points = []
    for _ in range(400):
        state = coordinated_turn_step(state, [bank], PARAMS, 0.05)
        points.append(state.position[0].copy())
    path = np.array(points)
    radius = float(minimum_turn_radius(airspeed, bank, PARAMS.gravity))
    # the centre lies one radius to the left of the velocity
    heading = float(state.course[0])
    centre = state.position[0] + radius * np.array([-math.sin(heading), math.cos(heading)])
    distance = np.hypot(*(path - centre).T)
    assert np.max(np.abs(distance - radius)) < 1e-3
    assert radius == pytest.approx(airspeed**2 / (PARAMS.gravity * math.tan(bank)))


def test_positive_bank_turns_counter_clockwise() -> None:
    state = initial_state([[0.0, 0.0]], [0.0], [15.0])
    for _ in range(40):
        state = coordinated_turn_step(state, [math.radians(20.0)], PARAMS, 0.05)
    assert state.course[0] > 0.0
    assert state.position[0, 1] > 0.0


def _fly(commands: np.ndarray, hold: float, dt: float) -> np.ndarray:
    state = initial_state([[0.0, 0.0]], [0.3], [18.0])
    per_hold = round(hold / dt)
    for command in commands:
        for _ in range(per_hold):
            state = coordinated_turn_step(state, [command], PARAMS, dt)
    return state.position[0]


def test_halving_dt_with_the_same_held_commands_does_not_change_the_track() -> None:
    rng = np.random.default_rng(3)
    commands = rng.uniform(-0.6, 0.6, size=100)  # a new command every 0.2 s for 20 s
    coarse = _fly(commands, 0.2, 0.2)
    fine = _fly(commands, 0.2, 0.1)
    finer = _fly(commands, 0.2, 0.05)
    assert np.max(np.abs(coarse - fine)) < 1e-6
    assert np.max(np.abs(fine - finer)) < 1e-6


def test_smaller_substeps_converge_at_second_order() -> None:
    rng = np.random.default_rng(4)
    commands = rng.uniform(-0.6, 0.6, size=50)

    def fly(substep: float) -> np.ndarray:
        params = FixedWingParams(max_substep=substep)
        state = initial_state([[0.0, 0.0]], [0.0], [15.0])
        for command in commands:
            state = coordinated_turn_step(state, [command], params, 0.1)
        return state.position[0]

    reference = fly(0.000625)
    error_coarse = np.max(np.abs(fly(0.01) - reference))
    error_fine = np.max(np.abs(fly(0.005) - reference))
    assert error_fine < error_coarse / 3.0
    assert error_fine < 0.05


def test_large_step_stays_stable_and_finite() -> None:
    state = initial_state([[0.0, 0.0]], [0.0], [20.0])
    for _ in range(50):
        state = coordinated_turn_step(state, [math.radians(40.0)], PARAMS, 2.0)
    assert np.all(np.isfinite(state.position))
    assert state.bank[0] == pytest.approx(math.radians(40.0), rel=1e-9)
    assert -math.pi <= state.course[0] < math.pi


def test_step_broadcasts_over_batch_axes_like_a_loop() -> None:
    rng = np.random.default_rng(5)
    position = rng.uniform(-100, 100, size=(3, 4, 2))
    course = rng.uniform(-math.pi, math.pi, size=(3, 4))
    airspeed = rng.uniform(12, 25, size=(3, 4))
    command = rng.uniform(-0.5, 0.5, size=(3, 4))
    batched = coordinated_turn_step(
        initial_state(position, course, airspeed), command, PARAMS, 0.05
    )
    for i in range(3):
        for j in range(4):
            single = coordinated_turn_step(
                initial_state(position[i, j], course[i, j], airspeed[i, j]),
                command[i, j],
                PARAMS,
                0.05,
            )
            np.testing.assert_allclose(batched.position[i, j], single.position, rtol=0, atol=1e-12)
            assert batched.course[i, j] == pytest.approx(float(single.course), abs=1e-12)


def test_step_does_not_modify_its_input_state() -> None:
    state = initial_state([[1.0, 2.0]], [0.0], [15.0])
    before = state.position.copy()
    coordinated_turn_step(state, [0.3], PARAMS, 0.05)
    np.testing.assert_array_equal(state.position, before)


@pytest.mark.parametrize("field", ["roll_stiffness", "roll_damping", "gravity", "max_substep"])
def test_params_reject_non_positive_values(field: str) -> None:
    with pytest.raises(ValueError, match=field):
        FixedWingParams(**{field: 0.0})


def test_step_rejects_non_positive_dt() -> None:
    with pytest.raises(ValueError, match="dt"):
        coordinated_turn_step(initial_state([[0.0, 0.0]], [0.0], [15.0]), [0.0], PARAMS, 0.0)
