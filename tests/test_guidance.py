"""Guidance: forces to course and bank commands, the tie-break, invariants, degenerate cases."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from wingfield.fields import cauchy_force
from wingfield.guidance import (
    GuidanceParams,
    attractive_force,
    bank_command,
    course_command,
    filter_bank_command,
    guidance_commands,
    guidance_step,
    initial_guidance_memory,
    near_lift,
    repulsive_force,
    right_of_way_position,
    track_force_direction,
    turn_confidence,
)
from wingfield.sim import AgentSpec, ObstacleSpec, Scenario, simulate

DEFAULT = GuidanceParams()
#: The default law with the taper centred at half a turn (no hysteresis).
TAPERED = GuidanceParams(reversal_hysteresis=0.0)


def _rotation(angle: float) -> np.ndarray:
    return np.array([[math.cos(angle), -math.sin(angle)], [math.sin(angle), math.cos(angle)]])


def _scene(
    rng: np.random.Generator, n_agents: int = 3, n_obstacles: int = 4
) -> dict[str, np.ndarray]:
    position = rng.uniform(-300, 300, size=(n_agents, 2))
    course = rng.uniform(-math.pi, math.pi, size=n_agents)
    velocity = rng.uniform(12, 25, size=(n_agents, 1)) * np.stack(
        (np.cos(course), np.sin(course)), 1
    )
    obstacles = rng.uniform(-300, 300, size=(n_obstacles, 2))
    obstacle_velocity = rng.uniform(-10, 10, size=(n_obstacles, 2))
    mask = np.ones((n_agents, n_agents + n_obstacles), dtype=bool)
    mask[np.arange(n_agents), np.arange(n_agents)] = False
    return {
        "position": position,
        "velocity": velocity,
        "goal": rng.uniform(-800, 800, size=(n_agents, 2)),
        "path_start": rng.uniform(-800, 800, size=(n_agents, 2)),
        "body_position": np.concatenate((position, obstacles)),
        "body_velocity": np.concatenate((velocity, obstacle_velocity)),
        "body_radius": rng.uniform(5, 60, size=n_agents + n_obstacles),
        "body_mask": mask,
    }


def _transformed(
    scene: dict[str, np.ndarray], matrix: np.ndarray, shift: np.ndarray
) -> dict[str, np.ndarray]:
    moved = dict(scene)
    for key in ("position", "goal", "path_start", "body_position"):
        moved[key] = scene[key] @ matrix.T + shift
    for key in ("velocity", "body_velocity"):
        moved[key] = scene[key] @ matrix.T
    return moved


def test_bank_command_saturates_at_the_bank_limit() -> None:
    paper = GuidanceParams(max_bank=math.radians(30.0), jitter_suppression=False)
    commands = bank_command([1.0, -1.0, 1.5], 0.0, 25.0, paper)
    np.testing.assert_allclose(np.abs(commands), math.radians(30.0))
    assert commands[0] > 0 > commands[1]
    # with jitter suppression too: the bank dead zone is stretched to end at the limit
    params = replace(paper, jitter_suppression=True)
    suppressed = bank_command([1.0, -1.0, 1.5], 0.0, 25.0, params)
    np.testing.assert_allclose(np.abs(suppressed), math.radians(30.0), rtol=1e-12)
    assert suppressed[0] > 0 > suppressed[1]


def _suppressed_law(error: np.ndarray, speed: float, params: GuidanceParams) -> np.ndarray:
    """The law of the guidance module docstring with the taper, written out independently."""
    shrunk = np.sign(error) * np.maximum(np.abs(error) - params.course_dead_zone, 0.0)
    bank = np.clip(
        np.arctan(speed * params.heading_gain * shrunk / 9.80665),
        -params.max_bank,
        params.max_bank,
    )
    stretch = params.max_bank / (params.max_bank - params.bank_dead_zone)
    bank = np.sign(bank) * np.maximum(np.abs(bank) - params.bank_dead_zone, 0.0) * stretch
    result: np.ndarray = bank * np.clip((math.pi - np.abs(error)) / params.reversal_taper, 0, 1)
    return result


def test_jitter_suppression_makes_the_bank_command_continuous_at_half_a_turn_with_the_taper() -> (
    None
):
    just_left = math.pi - 1e-9
    paper = GuidanceParams(jitter_suppression=False)
    raw = bank_command([just_left, -just_left], 0.0, 15.0, paper)
    assert raw[0] == pytest.approx(paper.max_bank) and raw[1] == pytest.approx(-paper.max_bank)
    tapered = bank_command([just_left, -just_left], 0.0, 15.0, TAPERED)
    np.testing.assert_allclose(tapered, 0.0, atol=1e-8)
    # the same turn direction as the paper's law, the written-out law, and no jump anywhere
    errors = np.linspace(-math.pi, math.pi, 2001)
    suppressed = bank_command(errors, 0.0, 15.0, TAPERED)
    plain = bank_command(errors, 0.0, 15.0, paper)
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
    assert np.all(bank_command(near_half_turn, 0.0, 15.0, TAPERED) > 0.0)
    assert np.all(bank_command(-near_half_turn, 0.0, 15.0, TAPERED) < 0.0)


def test_reversal_hysteresis_moves_the_taper_past_half_a_turn_on_the_far_side() -> None:
    width, shift = DEFAULT.reversal_taper, DEFAULT.reversal_hysteresis
    errors = np.linspace(-math.pi, math.pi - 1e-9, 4001)
    left = bank_command(errors, 0.0, 15.0, DEFAULT, previous=0.1)
    right = bank_command(errors, 0.0, 15.0, DEFAULT, previous=-0.2)
    tapered = bank_command(errors, 0.0, 15.0, TAPERED)
    # turning left, the bank stays left through half a turn and reverses only `shift`
    # past it (a force slightly right of the tail); turning right, the mirror image
    behind = np.abs(errors) > math.pi - 0.5 * shift
    assert np.all(left[behind] > 0.0) and np.all(right[behind] < 0.0)
    mirrored = bank_command(-errors[1:], 0.0, 15.0, DEFAULT, previous=-0.2)
    np.testing.assert_allclose(mirrored, -left[1:], atol=1e-12)
    # the same law, seen from a point `shift` past half a turn: the taper's written-out
    # law at the shifted error, in magnitude; no jump anywhere
    shifted = np.angle(np.exp(1j * (errors - shift)))
    far = np.abs(errors) > 0.5 * math.pi
    expected = np.abs(bank_command(errors, 0.0, 15.0, replace(DEFAULT, reversal_taper=0.0)))
    factor = np.clip((math.pi - np.abs(shifted)) / width, 0.0, 1.0)
    np.testing.assert_allclose(np.abs(left[far]), (expected * factor)[far], atol=1e-12)
    assert np.max(np.abs(np.diff(left))) < 0.01
    # at exactly half a turn the held side keeps a share `shift / width` of the bank
    full = DEFAULT.max_bank
    half_turn = float(bank_command(math.pi, 0.0, 15.0, DEFAULT, previous=0.1))
    assert half_turn == pytest.approx(full * shift / width, rel=1e-9)
    # ahead of a quarter turn the last command does not matter
    ahead = np.abs(errors) <= 0.5 * math.pi
    np.testing.assert_array_equal(left[ahead], tapered[ahead])
    np.testing.assert_array_equal(right[ahead], tapered[ahead])
    # no last command (or a level one): the side of the error; half a turn is to the right
    for previous in (math.nan, 0.0):
        first = bank_command(errors, 0.0, 15.0, DEFAULT, previous=previous)
        np.testing.assert_array_equal(np.sign(first[behind]), np.where(errors[behind] > 0, 1, -1))
    # the paper's law ignores the last command
    paper = GuidanceParams(jitter_suppression=False)
    np.testing.assert_array_equal(
        bank_command(errors, 0.0, 15.0, paper, previous=0.3),
        bank_command(errors, 0.0, 15.0, paper),
    )


def test_guidance_step_keeps_the_turn_of_its_memory_when_the_force_points_behind() -> None:
    # a UAV flying east, its goal behind it and a little to its right: a right turn by
    # the error, but it was turning left, and keeps turning left
    position = np.array([[0.0, 0.0]])
    velocity = np.array([[15.0, 0.0]])
    goal = np.array([[-2000.0, -50.0]])
    arguments = (position, velocity, [0.0], [15.0], goal, position)
    bodies = (np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0), np.zeros((1, 0), dtype=bool))
    turning_left = replace(initial_guidance_memory(1), bank_command=np.array([0.4]))
    held, memory = guidance_step(*arguments, *bodies, DEFAULT, turning_left, 0.05)
    fresh, _ = guidance_step(*arguments, *bodies, DEFAULT, initial_guidance_memory(1), 0.05)
    tapered, _ = guidance_step(*arguments, *bodies, TAPERED, turning_left, 0.05)
    assert float(held[0]) > 0.2
    assert float(fresh[0]) < -0.2
    assert -0.1 < float(tapered[0]) < 0.0
    assert float(memory.bank_command[0]) == float(held[0])


def test_the_bank_dead_zone_leaves_the_bank_limit_in_place() -> None:
    # the tightest turn is the one the arrival radius assumes
    errors = np.linspace(-2.0, 2.0, 801)
    bank = bank_command(errors, 0.0, 15.0, DEFAULT)
    assert float(np.max(np.abs(bank))) == pytest.approx(DEFAULT.max_bank, rel=1e-12)
    plain = bank_command(errors, 0.0, 15.0, replace(DEFAULT, bank_dead_zone=0.0))
    inside = np.abs(plain) <= DEFAULT.bank_dead_zone
    np.testing.assert_array_equal(bank[inside], 0.0)
    assert np.all(np.abs(bank) <= np.abs(plain) + 1e-15)


def test_turn_confidence_scales_the_turn_where_the_repulsion_cancels_the_attraction() -> None:
    params = GuidanceParams(force_confidence=0.5)
    pull = np.array([[1.0, 0.0], [1.0, 0.0], [0.4, 0.0], [0.0, 0.0]])
    net = np.array([[1.0, 0.0], [0.1, 0.2], [0.0, 0.1], [0.0, 0.0]])
    confidence = turn_confidence(net, pull, 0.0, params)
    np.testing.assert_allclose(confidence, [1.0, math.hypot(0.1, 0.2) / 0.5, 0.5, 1.0])
    # a steady direction is trusted whatever the size of the force, and partly steady partly
    steady = turn_confidence(net, pull, 1.0, params)
    np.testing.assert_array_equal(steady, 1.0)
    halfway = 0.5 * (1.0 + params.steady_direction)
    partly = turn_confidence(net, pull, halfway, params)
    np.testing.assert_allclose(partly, np.maximum(confidence, 0.5))
    never = turn_confidence(net, pull, 1.0, replace(params, steady_direction=1.0))
    np.testing.assert_allclose(never, confidence)
    off = turn_confidence(net, pull, 0.0, GuidanceParams(jitter_suppression=False))
    none = turn_confidence(net, pull, 0.0, GuidanceParams(force_confidence=0.0))
    np.testing.assert_array_equal(off, 1.0)
    np.testing.assert_array_equal(none, 1.0)
    # half the confidence halves the error the bank is computed from (below saturation)
    error = math.radians(10.0)
    half = bank_command(error, 0.0, 15.0, DEFAULT, confidence=0.5)
    expected = _suppressed_law(
        np.array(0.5 * error + 0.5 * DEFAULT.course_dead_zone), 15.0, DEFAULT
    )
    assert float(half) == pytest.approx(float(expected), rel=1e-12)
    ignored = bank_command(
        error, 0.0, 15.0, replace(DEFAULT, jitter_suppression=False), confidence=0.0
    )
    assert float(ignored) == pytest.approx(
        math.atan(15.0 * DEFAULT.heading_gain * error / 9.80665)
    )


def test_track_force_direction_measures_how_steady_the_force_is() -> None:
    params = GuidanceParams(direction_filter_time=0.5)
    memory = initial_guidance_memory(3)
    forces = np.array([[2.0, 0.0], [0.0, 3.0], [0.0, 0.0]])
    first, memory = track_force_direction(forces, memory, params, 0.05)
    np.testing.assert_allclose(first, [1.0, 1.0, 0.0])  # starts at the current direction
    np.testing.assert_allclose(memory.force_east, [1.0, 0.0, 0.0])
    np.testing.assert_allclose(memory.force_north, [0.0, 1.0, 0.0])
    flips = np.array([1.0, 1.0, 0.0])
    for step in range(60):
        sign = -1.0 if step % 2 == 0 else 1.0
        turning = np.array([[2.0, 0.0], sign * np.array([0.0, 3.0]), [0.0, 0.0]])
        steadiness, memory = track_force_direction(turning, memory, params, 0.05)
        flips = steadiness
    assert flips[0] == pytest.approx(1.0)
    assert flips[1] < 0.1  # a force that flips every step has no steady direction
    assert flips[2] == 0.0
    assert np.isnan(memory.bank_command).all()  # the rest of the memory is left alone


def test_guidance_step_turns_gently_where_a_swinging_weak_force_points_off_course() -> None:
    # a UAV flying east toward its goal, a slower body ahead and a little to its left:
    # the net force is short and points well off the course
    position = np.array([[0.0, 0.0]])
    velocity = np.array([[15.0, 0.0]])
    goal = np.array([[2000.0, 0.0]])
    body_position = np.array([[0.0, 0.0], [100.0, 5.0]])
    body_velocity = np.array([[15.0, 0.0], [8.0, 0.0]])
    radius = np.array([30.0, 10.0])
    mask = np.array([[False, True]])
    arguments = (
        position,
        velocity,
        [0.0],
        [15.0],
        goal,
        position,
        body_position,
        body_velocity,
        radius,
        mask,
    )
    force, course_cmd = guidance_commands(
        position, velocity, goal, position, body_position, body_velocity, radius, mask, DEFAULT
    )
    pull = attractive_force(position, goal, position, DEFAULT)
    confidence = turn_confidence(force, pull, 0.0, DEFAULT)
    assert 0.0 < float(confidence[0]) < 1.0
    # a history in which the force swung: its low-passed direction has averaged out
    swinging = replace(initial_guidance_memory(1), force_east=[0.0], force_north=[0.0])
    suppressed, memory = guidance_step(*arguments, DEFAULT, swinging, 0.05)
    full, _ = guidance_step(*arguments, replace(DEFAULT, force_confidence=0.0), swinging, 0.05)
    assert 0.0 < abs(float(suppressed[0])) < abs(float(full[0]))
    assert np.sign(suppressed[0]) == np.sign(full[0]) == np.sign(course_cmd[0])
    assert float(memory.force_north[0]) < 0.0 < float(memory.force_east[0])
    # the first step (or a steady force) is trusted: the turn is not weakened
    fresh, _ = guidance_step(*arguments, DEFAULT, initial_guidance_memory(1), 0.05)
    assert float(fresh[0]) == pytest.approx(float(full[0]), rel=1e-12)


@settings(max_examples=60, deadline=None)
@given(
    st.floats(-10.0, 10.0),
    st.floats(-math.pi, math.pi),
    st.floats(5.0, 40.0),
    st.floats(0.0, 1.0),
)
# an error of pi less an ulp: once wrapped to -pi by rounding (the bank flipped sign)
@example(0.0, -3.1415926535897927, 5.0, 0.0)
def test_without_jitter_suppression_the_bank_command_is_the_paper_law(
    course_cmd: float, course: float, speed: float, confidence: float
) -> None:
    paper = GuidanceParams(jitter_suppression=False)
    error = math.remainder(course_cmd - course, 2.0 * math.pi)
    if error >= math.pi:
        error -= 2.0 * math.pi  # half a turn is resolved as a right turn (wrap_angle)
    expected = max(-paper.max_bank, min(paper.max_bank, math.atan(speed * 0.8 * error / 9.80665)))
    command = bank_command(course_cmd, course, speed, paper, confidence=confidence)
    assert float(command) == pytest.approx(expected, abs=1e-12)


@pytest.mark.parametrize(
    "overrides",
    [
        {"course_dead_zone": -0.1},
        {"course_dead_zone": 2.0},
        {"force_confidence": -1.0},
        {"bank_dead_zone": -0.01},
        {"bank_dead_zone": 0.7},
        {"max_bank": math.radians(1.0)},
        {"direction_filter_time": 0.0},
        {"steady_direction": 1.5},
    ],
)
def test_jitter_suppression_parameters_are_validated(overrides: dict[str, float]) -> None:
    with pytest.raises(ValueError):
        GuidanceParams(**overrides)


def test_a_tiny_bank_limit_is_fine_without_jitter_suppression() -> None:
    params = GuidanceParams(max_bank=math.radians(1.0), jitter_suppression=False)
    assert params.max_bank == pytest.approx(math.radians(1.0))


def test_bank_command_filter_is_the_exact_first_order_lag_of_a_held_command() -> None:
    params = GuidanceParams(command_filter_time=0.4)
    memory = initial_guidance_memory(2)
    first, memory = filter_bank_command([0.2, -0.3], memory, params, 0.05)
    np.testing.assert_array_equal(first, [0.2, -0.3])  # no start-up transient
    held = first
    for _ in range(20):
        held, memory = filter_bank_command([0.5, 0.5], memory, params, 0.05)
    expected = 0.5 + (np.array([0.2, -0.3]) - 0.5) * math.exp(-20 * 0.05 / 0.4)
    np.testing.assert_allclose(held, expected, rtol=1e-12)
    off, _ = filter_bank_command(
        [0.5, 0.5], memory, GuidanceParams(jitter_suppression=False), 0.05
    )
    np.testing.assert_array_equal(off, [0.5, 0.5])


def test_bank_command_follows_the_heading_law_below_saturation() -> None:
    error = math.radians(5.0)
    expected = math.atan(15.0 * DEFAULT.heading_gain * error / 9.80665)
    paper = GuidanceParams(jitter_suppression=False)
    assert float(bank_command(error, 0.0, 15.0, paper)) == pytest.approx(expected)
    shrunk = math.atan(15.0 * DEFAULT.heading_gain * (error - DEFAULT.course_dead_zone) / 9.80665)
    suppressed = float(bank_command(error, 0.0, 15.0, DEFAULT))
    stretch = DEFAULT.max_bank / (DEFAULT.max_bank - DEFAULT.bank_dead_zone)
    assert suppressed == pytest.approx((shrunk - DEFAULT.bank_dead_zone) * stretch)


def test_bank_command_wraps_the_course_error() -> None:
    # 350 degrees to the left is 10 degrees to the right
    command = bank_command(math.radians(350.0), 0.0, 15.0, DEFAULT)
    assert float(command) < 0.0


def test_course_command_keeps_the_course_when_the_net_force_is_zero() -> None:
    assert float(course_command([0.0, 0.0], 1.25)) == 1.25
    assert float(course_command([0.0, 2.0], 1.25)) == pytest.approx(math.pi / 2)


def test_right_of_way_moves_a_closing_uav_inside_the_band_to_its_right_edge() -> None:
    shifted = right_of_way_position([-200.0, 1.0], [15.0, 0.0], 30.0, 0.1)
    np.testing.assert_allclose(shifted, [-200.0, -3.0])


def test_right_of_way_leaves_receding_or_distant_geometry_alone() -> None:
    receding = right_of_way_position([200.0, 1.0], [15.0, 0.0], 30.0, 0.1)
    outside = right_of_way_position([-200.0, 5.0], [15.0, 0.0], 30.0, 0.1)
    np.testing.assert_array_equal(receding, [200.0, 1.0])
    np.testing.assert_array_equal(outside, [-200.0, 5.0])


def test_right_of_way_pushes_two_head_on_uavs_to_opposite_sides() -> None:
    first, second = np.array([0.0, 0.0]), np.array([400.0, 0.0])
    first_velocity, second_velocity = np.array([15.0, 0.0]), np.array([-15.0, 0.0])
    params = replace(DEFAULT, method="cauchy")
    force_on_first = repulsive_force(
        (first - second)[None], (first_velocity - second_velocity)[None], [30.0], [True], params
    )
    force_on_second = repulsive_force(
        (second - first)[None], (second_velocity - first_velocity)[None], [30.0], [True], params
    )
    # each is pushed to its own right: the eastbound one south, the westbound one north
    assert force_on_first[1] < 0.0 < force_on_second[1]


def test_head_on_lone_uav_turns_right_and_passes_with_the_obstacle_on_its_left() -> None:
    agent = AgentSpec(
        id="uav", start=(0.0, 0.0), goal=(1000.0, 0.0), airspeed=15.0, protected_radius=30.0
    )
    obstacle = ObstacleSpec(id="tower", position=(500.0, 0.0), protected_radius=30.0)
    trajectory = simulate(
        Scenario(name="h", duration=150.0, agents=(agent,), obstacles=(obstacle,))
    )
    passing = np.argmin(np.abs(trajectory.position[:, 0, 0] - 500.0))
    assert trajectory.position[passing, 0, 1] < -30.0
    assert trajectory.reached[0]


def test_head_on_without_tie_break_flies_into_the_obstacle() -> None:
    # the paper's field alone (the near boost holds this UAV 32 m off, but head-on still)
    params = GuidanceParams(head_on_tie_break=False, near_boost=0.0)
    agent = AgentSpec(
        id="uav",
        start=(0.0, 0.0),
        goal=(1000.0, 0.0),
        airspeed=15.0,
        protected_radius=30.0,
        guidance=params,
    )
    obstacle = ObstacleSpec(id="tower", position=(500.0, 0.0), protected_radius=30.0)
    trajectory = simulate(
        Scenario(name="h", duration=150.0, agents=(agent,), obstacles=(obstacle,))
    )
    distance = np.hypot(*(trajectory.position[:, 0] - [500.0, 0.0]).T)
    assert distance.min() < 30.0


def test_two_head_on_uavs_both_turn_right() -> None:
    agents = (
        AgentSpec(
            id="east", start=(0.0, 0.0), goal=(1000.0, 0.0), airspeed=15.0, protected_radius=30.0
        ),
        AgentSpec(
            id="west", start=(1000.0, 0.0), goal=(0.0, 0.0), airspeed=15.0, protected_radius=30.0
        ),
    )
    trajectory = simulate(Scenario(name="h", duration=150.0, agents=agents))
    middle = np.argmin(np.abs(trajectory.position[:, 0, 0] - trajectory.position[:, 1, 0]))
    assert trajectory.position[middle, 0, 1] < 0.0 < trajectory.position[middle, 1, 1]
    gap = np.hypot(*(trajectory.position[:, 0] - trajectory.position[:, 1]).T)
    assert gap.min() > 30.0


@settings(max_examples=60, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    angle=st.floats(-math.pi, math.pi),
    shift=st.tuples(st.floats(-1e4, 1e4), st.floats(-1e4, 1e4)),
)
def test_rotating_and_translating_the_scene_rotates_the_commands(
    seed: int, angle: float, shift: tuple[float, float]
) -> None:
    scene = _scene(np.random.default_rng(seed))
    matrix = _rotation(angle)
    force, course = guidance_commands(**scene, params=DEFAULT)
    moved_force, moved_course = guidance_commands(
        **_transformed(scene, matrix, np.array(shift)), params=DEFAULT
    )
    scale = np.max(np.abs(force)) + 1.0
    np.testing.assert_allclose(moved_force, force @ matrix.T, rtol=0, atol=1e-7 * scale)
    difference = np.angle(np.exp(1j * (moved_course - course - angle)))
    strong = np.hypot(*force.T) > 1e-6
    assert np.all(np.abs(difference[strong]) < 1e-6)


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**31 - 1))
def test_mirroring_the_scene_mirrors_the_commands_without_the_tie_break(seed: int) -> None:
    params = GuidanceParams(head_on_tie_break=False)
    scene = _scene(np.random.default_rng(seed))
    mirror = np.diag([1.0, -1.0])
    force, _ = guidance_commands(**scene, params=params)
    mirrored, _ = guidance_commands(**_transformed(scene, mirror, np.zeros(2)), params=params)
    np.testing.assert_allclose(
        mirrored, force @ mirror, rtol=0, atol=1e-9 * (np.max(np.abs(force)) + 1)
    )


def test_the_tie_break_is_chiral_so_mirroring_an_exact_head_on_does_not_mirror() -> None:
    rel_pos, rel_vel = np.array([[-200.0, 0.0]]), np.array([[15.0, 0.0]])
    force = repulsive_force(rel_pos, rel_vel, [30.0], [True], DEFAULT)
    mirrored = repulsive_force(rel_pos * [1, -1], rel_vel * [1, -1], [30.0], [True], DEFAULT)
    # both pushed to the right of the motion: the same side, not mirrored
    assert force[1] < 0 and mirrored[1] < 0


def test_repulsion_of_large_bodies_is_scaled_by_the_reference_radius() -> None:
    rel_pos, rel_vel = np.array([[-150.0, 20.0]]), np.array([[15.0, 0.0]])
    raw = cauchy_force(rel_pos, rel_vel, 60.0)[0]
    # the scaling alone: without the near boost, whose reach covers this distance
    plain = replace(DEFAULT, head_on_tie_break=False, near_boost=0.0)
    scaled = repulsive_force(rel_pos, rel_vel, [60.0], [True], plain)
    unscaled = repulsive_force(
        rel_pos, rel_vel, [60.0], [True], replace(plain, reference_radius=0.0)
    )
    np.testing.assert_allclose(scaled, 2.0 * raw)
    np.testing.assert_allclose(unscaled, raw)
    small = repulsive_force(rel_pos, rel_vel, [20.0], [True], plain)
    np.testing.assert_allclose(small, cauchy_force(rel_pos, rel_vel, 20.0)[0])


def test_masked_bodies_and_method_none_exert_no_force() -> None:
    rel_pos, rel_vel = np.array([[-50.0, 5.0]]), np.array([[15.0, 0.0]])
    np.testing.assert_array_equal(
        repulsive_force(rel_pos, rel_vel, [30.0], [False], DEFAULT), [0.0, 0.0]
    )
    none = replace(DEFAULT, method="none")
    np.testing.assert_array_equal(
        repulsive_force(rel_pos, rel_vel, [30.0], [True], none), [0.0, 0.0]
    )


def test_near_boost_multiplies_the_repulsion_near_a_body_and_nothing_beyond() -> None:
    boosted = replace(DEFAULT, near_boost=4.0, near_reach=2.0)
    plain = replace(DEFAULT, near_boost=0.0)
    rng = np.random.default_rng(11)
    distance = np.array([0.5, 1.0, 1.5, 1.99, 2.01, 2.5, 10.0]) * 30.0
    bearing = rng.uniform(-np.pi, np.pi, distance.size)
    rel_pos = distance[:, None] * np.stack((np.cos(bearing), np.sin(bearing)), axis=-1)
    rel_vel = rng.normal(0.0, 15.0, rel_pos.shape)
    ones = np.ones(distance.size, dtype=bool)
    radius = np.full(distance.size, 30.0)
    # one body for each UAV: the pair axis of length 1
    with_boost = repulsive_force(
        rel_pos[:, None], rel_vel[:, None], radius[:, None], ones[:, None], boosted
    )
    without = repulsive_force(
        rel_pos[:, None], rel_vel[:, None], radius[:, None], ones[:, None], plain
    )
    lift = near_lift(rel_pos, radius, boosted)
    # within b the full factor, linear in the squared distance to 1 at near_reach b
    np.testing.assert_allclose(lift[:2], 5.0)
    np.testing.assert_allclose(lift[2], 1.0 + 4.0 * (4.0 - 2.25) / 3.0)
    assert 1.0 < lift[3] < 1.06
    np.testing.assert_array_equal(lift[4:], 1.0)
    np.testing.assert_allclose(with_boost, without * lift[:, None], rtol=1e-13)
    np.testing.assert_array_equal(with_boost[4:], without[4:])
    # the factor depends on the distance alone: the pair force stays odd
    np.testing.assert_allclose(
        repulsive_force(-rel_pos, -rel_vel, radius, ones, boosted),
        -repulsive_force(rel_pos, rel_vel, radius, ones, boosted),
        rtol=1e-13,
        atol=1e-15,
    )
    # no boost, and the Khatib method, leave the factor at 1
    np.testing.assert_array_equal(near_lift(rel_pos, radius, plain), 1.0)
    khatib = replace(boosted, method="khatib")
    np.testing.assert_array_equal(
        repulsive_force(rel_pos, rel_vel, radius, ones, khatib),
        repulsive_force(rel_pos, rel_vel, radius, ones, replace(khatib, near_boost=0.0)),
    )


def test_khatib_method_repels_only_within_its_influence_distance() -> None:
    params = replace(DEFAULT, method="khatib")
    near = repulsive_force(
        np.array([[-50.0, 0.0]]), np.array([[15.0, 0.0]]), [30.0], [True], params
    )
    far = repulsive_force(
        np.array([[-95.0, 0.0]]), np.array([[15.0, 0.0]]), [30.0], [True], params
    )
    assert near[0] < 0.0
    np.testing.assert_array_equal(far, [0.0, 0.0])


def test_guidance_is_finite_for_coincident_bodies_and_zero_relative_velocity() -> None:
    scene = {
        "position": np.array([[0.0, 0.0], [0.0, 0.0]]),
        "velocity": np.array([[15.0, 0.0], [15.0, 0.0]]),
        "goal": np.array([[0.0, 0.0], [100.0, 0.0]]),
        "path_start": np.array([[0.0, 0.0], [0.0, 0.0]]),
        "body_position": np.array([[0.0, 0.0], [0.0, 0.0], [0.0, 0.0]]),
        "body_velocity": np.array([[15.0, 0.0], [15.0, 0.0], [0.0, 0.0]]),
        "body_radius": np.array([30.0, 30.0, 10.0]),
        "body_mask": np.array([[False, True, True], [True, False, True]]),
    }
    for method in ("cauchy", "khatib", "none"):
        for attraction in ("bounded", "linear", "path"):
            params = GuidanceParams(method=method, attraction=attraction)
            force, course = guidance_commands(**scene, params=params)
            assert np.all(np.isfinite(force)) and np.all(np.isfinite(course))


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("method", "potential"),
        ("form", "printed"),
        ("attraction", "spring"),
        ("k_att", 0.0),
        ("max_attraction", -1.0),
        ("gamma", float("nan")),
        ("max_bank", math.radians(95.0)),
        ("heading_gain", 0.0),
        ("tie_break_band", -0.1),
        ("khatib_influence", 1.0),
        ("reference_radius", float("inf")),
        ("near_boost", -1.0),
        ("near_boost", float("nan")),
        ("near_reach", 1.0),
        ("near_reach", 11.0),
    ],
)
def test_guidance_params_reject_bad_values(field: str, value: object) -> None:
    with pytest.raises(ValueError, match=field):
        GuidanceParams(**{field: value})  # type: ignore[arg-type]


def test_path_attraction_steers_back_onto_the_desired_line() -> None:
    params = GuidanceParams(attraction="path", method="none")
    scene = {
        "position": np.array([[300.0, 80.0]]),
        "velocity": np.array([[15.0, 0.0]]),
        "goal": np.array([[1000.0, 0.0]]),
        "path_start": np.array([[0.0, 0.0]]),
        "body_position": np.zeros((1, 2)),
        "body_velocity": np.zeros((1, 2)),
        "body_radius": np.ones(1),
        "body_mask": np.zeros((1, 1), dtype=bool),
    }
    _, course = guidance_commands(**scene, params=params)
    assert -math.pi / 2 < course[0] < 0.0
