"""The coordinated-turn model: exact roll loop, turn geometry, dt convergence, batching, the
conformance check and the registry of vehicle models."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pytest

from wingfield.geometry import GRAVITY
from wingfield.guidance import GuidanceCommand
from wingfield.models import (
    DEFAULT_VEHICLE,
    VEHICLES,
    CoordinatedTurn,
    FixedWingState,
    HeadingAutopilot,
    VehicleModel,
    build_vehicle,
    check_vehicle_model,
    level_flight,
    roll_transition,
    substeps,
    vehicle_entry,
    vehicle_values,
    vehicle_with_changes,
)

MODEL = CoordinatedTurn()


def _runge_kutta_roll(
    bank: float, rate: float, command: float, duration: float
) -> tuple[float, float]:
    """The roll loop integrated with RK4 at a step far below its time constant."""

    def derivative(state: np.ndarray) -> np.ndarray:
        return np.array(
            [
                state[1],
                MODEL.roll_stiffness * (command - state[0]) - MODEL.roll_damping * state[1],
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
    matrix = roll_transition(MODEL.roll_stiffness, MODEL.roll_damping, duration)
    assert matrix.shape == (2, 2)
    bank, rate, command = 0.1, -0.5, 0.6
    exact = matrix @ np.array([bank - command, rate])
    reference_bank, reference_rate = _runge_kutta_roll(bank, rate, command, duration)
    assert exact[0] + command == pytest.approx(reference_bank, abs=1e-10)
    assert exact[1] == pytest.approx(reference_rate, abs=1e-8)


def test_roll_loop_is_critically_damped_and_settles_without_overshoot() -> None:
    state = MODEL.initial_state([[0.0, 0.0]], [0.0], [15.0])
    command = math.radians(30.0)
    banks = []
    for _ in range(40):
        state = MODEL.integrate(state, [command], 0.01)
        banks.append(float(state.bank[0]))
    assert max(banks) <= command * (1 + 1e-6)
    assert banks[-1] == pytest.approx(command, rel=1e-4)
    # about 58 rad/s: well on the way after one time constant (17 ms)
    assert banks[1] > 0.3 * command


def test_steady_turn_flies_a_circle_of_the_coordinated_turn_radius() -> None:
    bank = math.radians(30.0)
    airspeed = 15.0
    state = MODEL.initial_state([[0.0, 0.0]], [0.0], [airspeed])
    for _ in range(20):  # settle the roll
        state = MODEL.integrate(state, [bank], 0.05)
    points = []
    for _ in range(400):
        state = MODEL.integrate(state, [bank], 0.05)
        points.append(state.position[0].copy())
    path = np.array(points)
    # the model's tightest turn, with its bank limit at this bank
    limited = CoordinatedTurn(autopilot=HeadingAutopilot(max_bank=bank))
    radius = float(limited.turn_radius(airspeed))
    # the centre lies one radius to the left of the velocity
    heading = float(state.course[0])
    centre = state.position[0] + radius * np.array([-math.sin(heading), math.cos(heading)])
    distance = np.hypot(*(path - centre).T)
    assert np.max(np.abs(distance - radius)) < 1e-3
    assert radius == pytest.approx(airspeed**2 / (MODEL.gravity * math.tan(bank)))


def test_turn_radius_and_bank_limit_come_from_the_autopilot_and_the_model_gravity() -> None:
    autopilot = HeadingAutopilot(max_bank=math.radians(40.0))
    model = CoordinatedTurn(autopilot=autopilot, gravity=2.0 * GRAVITY)
    assert model.max_bank == autopilot.max_bank
    assert float(model.turn_radius(15.0)) == pytest.approx(
        0.5 * float(autopilot.turn_radius(15.0)), rel=1e-14
    )
    assert float(MODEL.turn_radius(15.0)) == pytest.approx(32.77, abs=0.005)


def test_positive_bank_turns_counter_clockwise() -> None:
    state = MODEL.initial_state([[0.0, 0.0]], [0.0], [15.0])
    for _ in range(40):
        state = MODEL.integrate(state, [math.radians(20.0)], 0.05)
    assert state.course[0] > 0.0
    assert state.position[0, 1] > 0.0


def _fly(commands: np.ndarray, hold: float, dt: float) -> np.ndarray:
    state = MODEL.initial_state([[0.0, 0.0]], [0.3], [18.0])
    per_hold = round(hold / dt)
    for command in commands:
        for _ in range(per_hold):
            state = MODEL.integrate(state, [command], dt)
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
        model = CoordinatedTurn(max_substep=substep)
        state = model.initial_state([[0.0, 0.0]], [0.0], [15.0])
        for command in commands:
            state = model.integrate(state, [command], 0.1)
        return state.position[0]

    reference = fly(0.000625)
    error_coarse = np.max(np.abs(fly(0.01) - reference))
    error_fine = np.max(np.abs(fly(0.005) - reference))
    assert error_fine < error_coarse / 3.0
    assert error_fine < 0.05


def test_substeps_split_a_step_into_equal_parts_no_longer_than_the_limit() -> None:
    assert substeps(0.05, 0.005) == (10, pytest.approx(0.005))
    assert substeps(0.051, 0.005) == (11, pytest.approx(0.051 / 11))
    assert substeps(0.001, 0.005) == (1, 0.001)


def test_large_step_stays_stable_and_finite() -> None:
    state = MODEL.initial_state([[0.0, 0.0]], [0.0], [20.0])
    for _ in range(50):
        state = MODEL.integrate(state, [math.radians(40.0)], 2.0)
    assert np.all(np.isfinite(state.position))
    assert state.bank[0] == pytest.approx(math.radians(40.0), rel=1e-9)
    assert -math.pi <= state.course[0] < math.pi


def test_step_broadcasts_over_batch_axes_like_a_loop() -> None:
    rng = np.random.default_rng(5)
    position = rng.uniform(-100, 100, size=(3, 4, 2))
    course = rng.uniform(-math.pi, math.pi, size=(3, 4))
    airspeed = rng.uniform(12, 25, size=(3, 4))
    command = rng.uniform(-0.5, 0.5, size=(3, 4))
    batched = MODEL.integrate(MODEL.initial_state(position, course, airspeed), command, 0.05)
    for i in range(3):
        for j in range(4):
            single = MODEL.integrate(
                MODEL.initial_state(position[i, j], course[i, j], airspeed[i, j]),
                command[i, j],
                0.05,
            )
            np.testing.assert_allclose(batched.position[i, j], single.position, rtol=0, atol=1e-12)
            assert batched.course[i, j] == pytest.approx(float(single.course), abs=1e-12)


def test_step_does_not_modify_its_input_state() -> None:
    state = MODEL.initial_state([[1.0, 2.0]], [0.0], [15.0])
    before = [np.array(value, copy=True) for value in state]
    moved = MODEL.integrate(state, [0.3], 0.05)
    stepped = MODEL.step(state, GuidanceCommand(np.array([1.0]), np.array([1.0])), 0.05)
    for value, copy in zip(state, before, strict=True):
        np.testing.assert_array_equal(value, copy)
    assert not np.array_equal(moved.position, state.position)
    assert not np.array_equal(stepped.position, state.position)


def test_initial_state_is_level_flight_with_no_command_held() -> None:
    state = MODEL.initial_state([[1.0, 2.0], [3.0, 4.0]], [0.5, 4.0], 15.0)
    assert isinstance(state, FixedWingState)
    np.testing.assert_array_equal(state.bank, 0.0)
    np.testing.assert_array_equal(state.roll_rate, 0.0)
    np.testing.assert_array_equal(state.airspeed, [15.0, 15.0])
    assert np.all(np.isnan(state.bank_command))
    np.testing.assert_allclose(state.course, [0.5, 4.0 - 2.0 * math.pi])
    np.testing.assert_allclose(
        state.velocity,
        15.0 * np.array([[math.cos(0.5), math.sin(0.5)], [math.cos(4.0), math.sin(4.0)]]),
    )
    for value, other in zip(
        state, level_flight([[1.0, 2.0], [3.0, 4.0]], [0.5, 4.0], 15.0), strict=True
    ):
        np.testing.assert_array_equal(value, other)


def test_step_flies_the_autopilot_bank_command_and_holds_it_in_the_state() -> None:
    autopilot = HeadingAutopilot(command_filter_time=0.3)
    model = CoordinatedTurn(autopilot=autopilot)
    state = model.initial_state([[0.0, 0.0], [50.0, 0.0]], [0.0, 1.0], [15.0, 20.0])
    command = GuidanceCommand(np.array([0.8, -2.0]), np.array([1.0, 0.6]))
    for index in range(3):
        expected_command = autopilot.command(
            command.course,
            command.authority,
            state.course,
            state.airspeed,
            state.bank_command,
            0.05,
            model.gravity,
        )
        raw = autopilot.bank_command(
            command.course,
            state.course,
            state.airspeed,
            authority=command.authority,
            previous=state.bank_command,
        )
        stepped = model.step(state, command, 0.05)
        integrated = model.integrate(state, expected_command, 0.05)
        for value, other in zip(stepped, integrated, strict=True):
            np.testing.assert_array_equal(value, other)
        np.testing.assert_array_equal(stepped.bank_command, expected_command)
        # the lag starts at the first command and then reads the one the state holds
        # (the second UAV's command is not saturated)
        if index == 0:
            np.testing.assert_array_equal(stepped.bank_command, raw)
        else:
            assert stepped.bank_command[1] != raw[1]
        state = stepped


@pytest.mark.parametrize("name", ["roll_stiffness", "roll_damping", "gravity", "max_substep"])
def test_model_rejects_non_positive_values(name: str) -> None:
    with pytest.raises(ValueError, match=name):
        CoordinatedTurn(**{name: 0.0})


def test_step_rejects_non_positive_dt() -> None:
    state = MODEL.initial_state([[0.0, 0.0]], [0.0], [15.0])
    with pytest.raises(ValueError, match="dt"):
        MODEL.integrate(state, [0.0], 0.0)
    with pytest.raises(ValueError, match="dt"):
        MODEL.step(state, GuidanceCommand(np.array([0.0]), np.array([1.0])), -0.05)


# --- the conformance check --------------------------------------------------------------


@pytest.mark.parametrize("name", sorted(VEHICLES))
def test_every_registered_vehicle_model_passes_the_conformance_check(name: str) -> None:
    model = build_vehicle(name)
    assert isinstance(model, VehicleModel)
    check_vehicle_model(model)


@dataclass(frozen=True)
class _Delegating:
    """A model that flies as the coordinated turn does, to be broken by its subclasses."""

    inner: CoordinatedTurn = field(default_factory=CoordinatedTurn)
    name: str = "delegating"

    @property
    def max_bank(self) -> float:
        return self.inner.max_bank

    def turn_radius(self, airspeed: Any) -> Any:
        return self.inner.turn_radius(airspeed)

    def initial_state(self, position: Any, course: Any, airspeed: Any) -> FixedWingState:
        return self.inner.initial_state(position, course, airspeed)

    def step(self, state: FixedWingState, command: GuidanceCommand, dt: float) -> FixedWingState:
        return self.inner.step(state, command, dt)


@dataclass(frozen=True)
class _Mutating(_Delegating):
    """Moves the input state's positions in place before stepping."""

    name: str = "mutating"

    def step(self, state: FixedWingState, command: GuidanceCommand, dt: float) -> FixedWingState:
        state.position[...] += state.velocity * dt
        return self.inner.step(state, command, dt)


@dataclass(frozen=True)
class _DriftsEachStep(_Delegating):
    """Slides 0.1 m east on every step, however long: the track depends on the number of
    steps, and halving dt doubles the drift instead of converging."""

    name: str = "drifts-each-step"

    def step(self, state: FixedWingState, command: GuidanceCommand, dt: float) -> FixedWingState:
        moved = self.inner.step(state, command, dt)
        return moved._replace(position=moved.position + np.array([0.1, 0.0]))


@dataclass(frozen=True)
class _Banked(_Delegating):
    """Starts every UAV banked."""

    name: str = "banked"

    def initial_state(self, position: Any, course: Any, airspeed: Any) -> FixedWingState:
        state = self.inner.initial_state(position, course, airspeed)
        return state._replace(bank=np.full_like(state.bank, 0.1))


@dataclass(frozen=True)
class _Coupled(_Delegating):
    """Flies each UAV at the mean command of its batch: ignores the batch axes."""

    name: str = "coupled"

    def step(self, state: FixedWingState, command: GuidanceCommand, dt: float) -> FixedWingState:
        mean = np.full_like(np.asarray(command.course, dtype=float), np.mean(command.course))
        return self.inner.step(state, command._replace(course=mean), dt)


@pytest.mark.parametrize(
    ("model", "message"),
    [
        (_Mutating(), "modified its input state"),
        (_DriftsEachStep(), "halving dt does not converge"),
        (_Banked(), "wings level"),
        (_Coupled(), "differently alone than in a batch"),
    ],
    ids=lambda item: item if isinstance(item, str) else item.name,
)
def test_a_broken_vehicle_model_fails_the_conformance_check(model: Any, message: str) -> None:
    with pytest.raises(AssertionError, match=message):
        check_vehicle_model(model)


# --- the registry -----------------------------------------------------------------------


def test_the_registry_builds_the_default_model() -> None:
    assert DEFAULT_VEHICLE in VEHICLES and next(iter(VEHICLES)) == DEFAULT_VEHICLE
    assert build_vehicle() == CoordinatedTurn()
    assert build_vehicle().name == DEFAULT_VEHICLE == vehicle_entry(DEFAULT_VEHICLE).name


@pytest.mark.parametrize(
    ("model", "values", "message"),
    [
        ("rotorcraft", None, "model must be one of"),
        ("kinematic", {"k_rep0": 30.0}, "k_rep0"),
    ],
)
def test_build_vehicle_rejects_an_unknown_model_or_parameter(
    model: str, values: dict[str, Any] | None, message: str
) -> None:
    with pytest.raises(ValueError, match=message):
        build_vehicle(model, values)


def test_build_vehicle_hands_the_autopilot_its_values_and_round_trips() -> None:
    values = {"max_bank": 0.5, "roll_damping": 100.0, "jitter_suppression": False}
    model = build_vehicle("kinematic", values)
    assert model.roll_damping == 100.0
    assert model.autopilot == HeadingAutopilot(max_bank=0.5, jitter_suppression=False)
    flat = vehicle_values(model)
    assert set(flat) == set(vehicle_entry("kinematic").field_names())
    assert {key: flat[key] for key in values} == values
    assert build_vehicle("kinematic", flat) == model
    changed = vehicle_with_changes(model, {"heading_gain": 1.2})
    assert changed.autopilot.heading_gain == 1.2
    assert changed.autopilot.max_bank == 0.5 and changed.roll_damping == 100.0
