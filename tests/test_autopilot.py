"""The heading-to-bank autopilot: saturation, the jitter shaping (taper, hysteresis, dead
zones, authority), the lag, and its parameters."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from wingfield.geometry import GRAVITY, REVERSAL_TIE
from wingfield.guidance import Observation, build_law
from wingfield.models import CoordinatedTurn, HeadingAutopilot, level_flight
from wingfield.validation import FieldError

DEFAULT = HeadingAutopilot()
#: The default autopilot with the taper centred at half a turn (no hysteresis).
TAPERED = HeadingAutopilot(reversal_hysteresis=0.0)
#: The paper's heading-to-bank law, without any shaping.
PAPER = HeadingAutopilot(jitter_suppression=False)


def _suppressed_law(error: np.ndarray, speed: float, autopilot: HeadingAutopilot) -> np.ndarray:
    """The law of the autopilot module docstring with the taper, written out independently."""
    shrunk = np.sign(error) * np.maximum(np.abs(error) - autopilot.course_dead_zone, 0.0)
    bank = np.clip(
        np.arctan(speed * autopilot.heading_gain * shrunk / 9.80665),
        -autopilot.max_bank,
        autopilot.max_bank,
    )
    stretch = autopilot.max_bank / (autopilot.max_bank - autopilot.bank_dead_zone)
    bank = np.sign(bank) * np.maximum(np.abs(bank) - autopilot.bank_dead_zone, 0.0) * stretch
    result: np.ndarray = bank * np.clip((math.pi - np.abs(error)) / autopilot.reversal_taper, 0, 1)
    return result


def test_bank_command_saturates_at_the_bank_limit() -> None:
    paper = HeadingAutopilot(max_bank=math.radians(30.0), jitter_suppression=False)
    commands = paper.bank_command([1.0, -1.0, 1.5], 0.0, 25.0)
    np.testing.assert_allclose(np.abs(commands), math.radians(30.0))
    assert commands[0] > 0 > commands[1]
    # with jitter suppression too: the bank dead zone is stretched to end at the limit
    suppressed = replace(paper, jitter_suppression=True).bank_command([1.0, -1.0, 1.5], 0.0, 25.0)
    np.testing.assert_allclose(np.abs(suppressed), math.radians(30.0), rtol=1e-12)
    assert suppressed[0] > 0 > suppressed[1]


def test_jitter_suppression_makes_the_bank_command_continuous_at_half_a_turn_with_the_taper() -> (
    None
):
    just_left = math.pi - 1e-9
    raw = PAPER.bank_command([just_left, -just_left], 0.0, 15.0)
    assert raw[0] == pytest.approx(PAPER.max_bank) and raw[1] == pytest.approx(-PAPER.max_bank)
    tapered = TAPERED.bank_command([just_left, -just_left], 0.0, 15.0)
    np.testing.assert_allclose(tapered, 0.0, atol=1e-8)
    # the same turn direction as the paper's law, the written-out law, and no jump anywhere
    errors = np.linspace(-math.pi, math.pi, 2001)
    suppressed = TAPERED.bank_command(errors, 0.0, 15.0)
    plain = PAPER.bank_command(errors, 0.0, 15.0)
    assert np.all(np.sign(suppressed) * np.sign(plain) >= 0.0)
    assert np.all(np.abs(suppressed) <= np.abs(plain))
    np.testing.assert_allclose(suppressed, _suppressed_law(errors, 15.0, TAPERED), atol=1e-15)
    assert np.max(np.abs(np.diff(suppressed))) < 0.01
    # the command is zero within both dead zones and leaves them continuously
    inside = np.abs(errors) <= TAPERED.course_dead_zone
    np.testing.assert_array_equal(suppressed[inside], 0.0)
    assert np.count_nonzero(suppressed) > 0.9 * errors.size
    # near half a turn it is zero only at half a turn: a UAV flying away from its goal
    # turns back (the dead zone comes before the taper)
    near_half_turn = np.linspace(math.pi - 0.3, math.pi - 1e-6, 500)
    assert np.all(TAPERED.bank_command(near_half_turn, 0.0, 15.0) > 0.0)
    assert np.all(TAPERED.bank_command(-near_half_turn, 0.0, 15.0) < 0.0)


def test_reversal_hysteresis_moves_the_taper_past_half_a_turn_on_the_far_side() -> None:
    width, shift = DEFAULT.reversal_taper, DEFAULT.reversal_hysteresis
    errors = np.linspace(-math.pi, math.pi - 1e-9, 4001)
    left = DEFAULT.bank_command(errors, 0.0, 15.0, previous=0.1)
    right = DEFAULT.bank_command(errors, 0.0, 15.0, previous=-0.2)
    tapered = TAPERED.bank_command(errors, 0.0, 15.0)
    # turning left, the bank stays left through half a turn and reverses only `shift`
    # past it (a force slightly right of the tail); turning right, the mirror image
    behind = np.abs(errors) > math.pi - 0.5 * shift
    assert np.all(left[behind] > 0.0) and np.all(right[behind] < 0.0)
    mirrored = DEFAULT.bank_command(-errors[1:], 0.0, 15.0, previous=-0.2)
    np.testing.assert_allclose(mirrored, -left[1:], atol=1e-12)
    # the same law, seen from a point `shift` past half a turn: the taper's written-out
    # law at the shifted error, in magnitude; no jump anywhere
    shifted = np.angle(np.exp(1j * (errors - shift)))
    far = np.abs(errors) > 0.5 * math.pi
    expected = np.abs(replace(DEFAULT, reversal_taper=0.0).bank_command(errors, 0.0, 15.0))
    factor = np.clip((math.pi - np.abs(shifted)) / width, 0.0, 1.0)
    np.testing.assert_allclose(np.abs(left[far]), (expected * factor)[far], atol=1e-12)
    assert np.max(np.abs(np.diff(left))) < 0.01
    # at exactly half a turn the held side keeps a share `shift / width` of the bank
    full = DEFAULT.max_bank
    half_turn = float(DEFAULT.bank_command(math.pi, 0.0, 15.0, previous=0.1))
    assert half_turn == pytest.approx(full * shift / width, rel=1e-9)
    # ahead of a quarter turn the last command does not matter
    ahead = np.abs(errors) <= 0.5 * math.pi
    np.testing.assert_array_equal(left[ahead], tapered[ahead])
    np.testing.assert_array_equal(right[ahead], tapered[ahead])
    # no last command (or a level one): the side of the error; half a turn is to the right
    for previous in (math.nan, 0.0):
        first = DEFAULT.bank_command(errors, 0.0, 15.0, previous=previous)
        np.testing.assert_array_equal(np.sign(first[behind]), np.where(errors[behind] > 0, 1, -1))
    # the paper's law ignores the last command
    np.testing.assert_array_equal(
        PAPER.bank_command(errors, 0.0, 15.0, previous=0.3),
        PAPER.bank_command(errors, 0.0, 15.0),
    )


def test_vehicle_step_keeps_the_turn_of_its_last_command_when_the_course_points_behind() -> None:
    # a UAV flying east, its goal behind it and a little to its right: a right turn by
    # the error, but it was turning left (the last command, in the vehicle's state), and
    # keeps turning left
    position = np.array([[0.0, 0.0]])
    observation = Observation(
        position=position,
        velocity=np.array([[15.0, 0.0]]),
        goal=np.array([[-2000.0, -50.0]]),
        path_start=position,
        body_position=np.zeros((1, 0, 2)),
        body_velocity=np.zeros((1, 0, 2)),
        body_radius=np.zeros((1, 0)),
        body_mask=np.zeros((1, 0), dtype=bool),
    )
    law = build_law()
    command, _ = law.command(observation, law.initial_memory((1,)), 0.05)
    vehicle = CoordinatedTurn(autopilot=DEFAULT)
    fresh_state = level_flight(position, [0.0], [15.0])
    turning_left = fresh_state._replace(bank_command=np.array([0.4]))
    held = vehicle.step(turning_left, command, 0.05)
    fresh = vehicle.step(fresh_state, command, 0.05)
    tapered = CoordinatedTurn(autopilot=TAPERED).step(turning_left, command, 0.05)
    assert float(held.bank_command[0]) > 0.2
    assert float(fresh.bank_command[0]) < -0.2
    assert -0.1 < float(tapered.bank_command[0]) < 0.0
    # the step holds exactly the autopilot's command, and the state carries it on
    expected = DEFAULT.command(command.course, command.authority, 0.0, 15.0, [0.4], 0.05)
    assert float(held.bank_command[0]) == float(expected[0])


def test_the_bank_dead_zone_leaves_the_bank_limit_in_place() -> None:
    # the tightest turn is the one the arrival radius assumes
    errors = np.linspace(-2.0, 2.0, 801)
    bank = DEFAULT.bank_command(errors, 0.0, 15.0)
    assert float(np.max(np.abs(bank))) == pytest.approx(DEFAULT.max_bank, rel=1e-12)
    plain = replace(DEFAULT, bank_dead_zone=0.0).bank_command(errors, 0.0, 15.0)
    inside = np.abs(plain) <= DEFAULT.bank_dead_zone
    np.testing.assert_array_equal(bank[inside], 0.0)
    assert np.all(np.abs(bank) <= np.abs(plain) + 1e-15)


def test_authority_scales_the_heading_error_with_jitter_suppression_only() -> None:
    # half the authority halves the error the bank is computed from (below saturation)
    error = math.radians(10.0)
    half = DEFAULT.bank_command(error, 0.0, 15.0, authority=0.5)
    expected = _suppressed_law(
        np.array(0.5 * error + 0.5 * DEFAULT.course_dead_zone), 15.0, DEFAULT
    )
    assert float(half) == pytest.approx(float(expected), rel=1e-12)
    assert float(DEFAULT.bank_command(error, 0.0, 15.0, authority=0.0)) == 0.0
    ignored = PAPER.bank_command(error, 0.0, 15.0, authority=0.0)
    assert float(ignored) == pytest.approx(
        math.atan(15.0 * DEFAULT.heading_gain * error / 9.80665)
    )


@settings(max_examples=60, deadline=None)
@given(
    st.floats(-10.0, 10.0),
    st.floats(-math.pi, math.pi),
    st.floats(5.0, 40.0),
    st.floats(0.0, 1.0),
)
# an error of pi less an ulp (within the reversal tie: a right turn) and one just outside
# the tie (a left turn)
@example(0.0, -3.1415926535897927, 5.0, 0.0)
@example(0.0, -math.pi + 2.0 * REVERSAL_TIE, 5.0, 0.0)
def test_without_jitter_suppression_the_bank_command_is_the_paper_law(
    course_cmd: float, course: float, speed: float, authority: float
) -> None:
    error = math.remainder(course_cmd - course, 2.0 * math.pi)
    if abs(error) > math.pi - REVERSAL_TIE:
        error = -math.pi  # half a turn, to within the tie, is resolved as a right turn
    expected = max(-PAPER.max_bank, min(PAPER.max_bank, math.atan(speed * 0.8 * error / 9.80665)))
    command = PAPER.bank_command(course_cmd, course, speed, authority=authority)
    assert float(command) == pytest.approx(expected, abs=1e-12)


@pytest.mark.parametrize(
    ("overrides", "field"),
    [
        ({"course_dead_zone": -0.1}, "course_dead_zone"),
        ({"course_dead_zone": 2.0}, "course_dead_zone"),
        ({"bank_dead_zone": -0.01}, "bank_dead_zone"),
        ({"bank_dead_zone": 0.7}, "bank_dead_zone"),
        # the default bank dead zone (2 degrees) is not below a 1-degree bank limit
        ({"max_bank": math.radians(1.0)}, "bank_dead_zone"),
        ({"reversal_hysteresis": 1.2}, "reversal_hysteresis"),
        ({"reversal_taper": 4.0}, "reversal_taper"),
        ({"command_filter_time": -0.1}, "command_filter_time"),
        ({"max_bank": math.radians(95.0)}, "max_bank"),
        ({"max_bank": 0.0}, "max_bank"),
        ({"heading_gain": 0.0}, "heading_gain"),
        ({"heading_gain": float("nan")}, "heading_gain"),
    ],
)
def test_autopilot_parameters_are_validated(overrides: dict[str, float], field: str) -> None:
    with pytest.raises(FieldError, match=field) as caught:
        HeadingAutopilot(**overrides)
    assert caught.value.field == field


def test_a_tiny_bank_limit_is_fine_without_jitter_suppression() -> None:
    autopilot = HeadingAutopilot(max_bank=math.radians(1.0), jitter_suppression=False)
    assert autopilot.max_bank == pytest.approx(math.radians(1.0))


def test_bank_command_filter_is_the_exact_first_order_lag_of_a_held_command() -> None:
    lagged = HeadingAutopilot(command_filter_time=0.4)
    first = lagged.filtered([0.2, -0.3], [math.nan, math.nan], 0.05)
    np.testing.assert_array_equal(first, [0.2, -0.3])  # no start-up transient
    held = first
    for _ in range(20):
        held = lagged.filtered([0.5, 0.5], held, 0.05)
    expected = 0.5 + (np.array([0.2, -0.3]) - 0.5) * math.exp(-20 * 0.05 / 0.4)
    np.testing.assert_allclose(held, expected, rtol=1e-12)
    off = HeadingAutopilot(jitter_suppression=False, command_filter_time=0.4)
    np.testing.assert_array_equal(off.filtered([0.5, 0.5], held, 0.05), [0.5, 0.5])
    # no lag by default
    np.testing.assert_array_equal(DEFAULT.filtered([0.5, 0.5], held, 0.05), [0.5, 0.5])


def test_command_is_the_bank_command_then_the_lag() -> None:
    lagged = HeadingAutopilot(command_filter_time=0.4)
    course_cmd, course = np.array([0.8, -2.9]), np.array([0.0, 0.3])
    previous = np.array([0.1, -0.2])
    raw = lagged.bank_command(course_cmd, course, 15.0, authority=0.7, previous=previous)
    combined = lagged.command(course_cmd, 0.7, course, 15.0, previous, 0.05)
    np.testing.assert_array_equal(combined, lagged.filtered(raw, previous, 0.05))
    assert np.all(combined != raw)


def test_bank_command_follows_the_heading_law_below_saturation() -> None:
    error = math.radians(5.0)
    expected = math.atan(15.0 * DEFAULT.heading_gain * error / 9.80665)
    assert float(PAPER.bank_command(error, 0.0, 15.0)) == pytest.approx(expected)
    shrunk = math.atan(15.0 * DEFAULT.heading_gain * (error - DEFAULT.course_dead_zone) / 9.80665)
    suppressed = float(DEFAULT.bank_command(error, 0.0, 15.0))
    stretch = DEFAULT.max_bank / (DEFAULT.max_bank - DEFAULT.bank_dead_zone)
    assert suppressed == pytest.approx((shrunk - DEFAULT.bank_dead_zone) * stretch)
    # gravity enters the law: a weaker one banks more for the same error
    lighter = float(PAPER.bank_command(error, 0.0, 15.0, gravity=0.5 * GRAVITY))
    assert lighter == pytest.approx(
        math.atan(15.0 * DEFAULT.heading_gain * error / (0.5 * GRAVITY))
    )


def test_bank_command_wraps_the_course_error() -> None:
    # 350 degrees to the left is 10 degrees to the right
    command = DEFAULT.bank_command(math.radians(350.0), 0.0, 15.0)
    assert float(command) < 0.0


def test_turn_radius_is_the_coordinated_turn_radius_at_the_bank_limit() -> None:
    autopilot = HeadingAutopilot(max_bank=math.radians(30.0))
    radius = autopilot.turn_radius([15.0, 30.0])
    expected = np.array([15.0, 30.0]) ** 2 / (GRAVITY * math.tan(math.radians(30.0)))
    np.testing.assert_allclose(radius, expected, rtol=1e-14)
    assert float(autopilot.turn_radius(15.0, 2.0 * GRAVITY)) == pytest.approx(0.5 * expected[0])
