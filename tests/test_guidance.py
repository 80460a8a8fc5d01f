"""Guidance: the stages of the potential-field laws, the whole law, the tie-break,
invariants, degenerate cases, the conformance check and the registry of laws."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from wingfield.fields import cauchy_force
from wingfield.guidance import (
    ATTRACTIONS,
    DEFAULT_METHOD,
    LAWS,
    METHODS,
    Attraction,
    CauchyRepulsion,
    ForceDirection,
    GuidanceCommand,
    GuidanceLaw,
    KhatibRepulsion,
    NoRepulsion,
    Observation,
    PotentialFieldLaw,
    TurnConfidence,
    build_law,
    check_guidance_law,
    course_command,
    law_entry,
    law_values,
    near_lift,
    right_of_way_position,
    with_changes,
)
from wingfield.models import HeadingAutopilot
from wingfield.sim import AgentSpec, ObstacleSpec, Scenario, simulate
from wingfield.validation import FieldError

DEFAULT = build_law()
#: The registered laws built as potential fields (attraction, repulsion, confidence).
POTENTIAL_FIELDS = ("cauchy", "khatib", "none")


def _rotation(angle: float) -> np.ndarray:
    return np.array([[math.cos(angle), -math.sin(angle)], [math.sin(angle), math.cos(angle)]])


def _scene(rng: np.random.Generator, n_agents: int = 3, n_obstacles: int = 4) -> Observation:
    """N UAVs among the N UAVs and K obstacles, one shared snapshot of the bodies."""
    position = rng.uniform(-300, 300, size=(n_agents, 2))
    course = rng.uniform(-math.pi, math.pi, size=n_agents)
    velocity = rng.uniform(12, 25, size=(n_agents, 1)) * np.stack(
        (np.cos(course), np.sin(course)), 1
    )
    obstacles = rng.uniform(-300, 300, size=(n_obstacles, 2))
    obstacle_velocity = rng.uniform(-10, 10, size=(n_obstacles, 2))
    mask = np.ones((n_agents, n_agents + n_obstacles), dtype=bool)
    mask[np.arange(n_agents), np.arange(n_agents)] = False
    return Observation(
        position=position,
        velocity=velocity,
        goal=rng.uniform(-800, 800, size=(n_agents, 2)),
        path_start=rng.uniform(-800, 800, size=(n_agents, 2)),
        body_position=np.concatenate((position, obstacles))[None],
        body_velocity=np.concatenate((velocity, obstacle_velocity))[None],
        body_radius=rng.uniform(5, 60, size=(1, n_agents + n_obstacles)),
        body_mask=mask,
    )


def _transformed(scene: Observation, matrix: np.ndarray, shift: np.ndarray) -> Observation:
    return scene._replace(
        position=scene.position @ matrix.T + shift,
        goal=scene.goal @ matrix.T + shift,
        path_start=scene.path_start @ matrix.T + shift,
        body_position=scene.body_position @ matrix.T + shift,
        velocity=scene.velocity @ matrix.T,
        body_velocity=scene.body_velocity @ matrix.T,
    )


def _course(law: PotentialFieldLaw, observation: Observation) -> np.ndarray:
    """The course command of a first step (fresh memory)."""
    command, _ = law.command(
        observation, law.initial_memory(observation.position.shape[:-1]), 0.05
    )
    return command.course


# --- the turn-confidence stage ---------------------------------------------------------


def test_turn_confidence_scales_the_turn_where_the_repulsion_cancels_the_attraction() -> None:
    stage = TurnConfidence(force_confidence=0.5)
    pull = np.array([[1.0, 0.0], [1.0, 0.0], [0.4, 0.0], [0.0, 0.0]])
    net = np.array([[1.0, 0.0], [0.1, 0.2], [0.0, 0.1], [0.0, 0.0]])
    confidence = stage.authority(net, pull, 0.0)
    np.testing.assert_allclose(confidence, [1.0, math.hypot(0.1, 0.2) / 0.5, 0.5, 1.0])
    # a steady direction is trusted whatever the size of the force, and partly steady partly
    steady = stage.authority(net, pull, 1.0)
    np.testing.assert_array_equal(steady, 1.0)
    halfway = 0.5 * (1.0 + stage.steady_direction)
    partly = stage.authority(net, pull, halfway)
    np.testing.assert_allclose(partly, np.maximum(confidence, 0.5))
    never = replace(stage, steady_direction=1.0).authority(net, pull, 1.0)
    np.testing.assert_allclose(never, confidence)
    off = TurnConfidence(jitter_suppression=False).authority(net, pull, 0.0)
    none = TurnConfidence(force_confidence=0.0).authority(net, pull, 0.0)
    np.testing.assert_array_equal(off, 1.0)
    np.testing.assert_array_equal(none, 1.0)
    assert off.shape == none.shape == (4,)


def test_track_force_direction_measures_how_steady_the_force_is() -> None:
    stage = TurnConfidence(direction_filter_time=0.5)
    memory = ForceDirection.empty((3,))
    forces = np.array([[2.0, 0.0], [0.0, 3.0], [0.0, 0.0]])
    first, memory = stage.track(forces, memory, 0.05)
    np.testing.assert_allclose(first, [1.0, 1.0, 0.0])  # starts at the current direction
    np.testing.assert_allclose(memory.force_east, [1.0, 0.0, 0.0])
    np.testing.assert_allclose(memory.force_north, [0.0, 1.0, 0.0])
    flips = np.array([1.0, 1.0, 0.0])
    for step in range(60):
        sign = -1.0 if step % 2 == 0 else 1.0
        turning = np.array([[2.0, 0.0], sign * np.array([0.0, 3.0]), [0.0, 0.0]])
        given_memory = memory
        before = ForceDirection(memory.force_east.copy(), memory.force_north.copy())
        flips, memory = stage.track(turning, memory, 0.05)
    assert flips[0] == pytest.approx(1.0)
    assert flips[1] < 0.1  # a force that flips every step has no steady direction
    assert flips[2] == 0.0
    # the stage returns a new memory and leaves the one it was given alone
    assert not np.array_equal(before.force_north, memory.force_north)
    np.testing.assert_array_equal(given_memory.force_east, before.force_east)
    np.testing.assert_array_equal(given_memory.force_north, before.force_north)


def test_law_turns_gently_where_a_swinging_weak_force_points_off_course() -> None:
    # a UAV flying east toward its goal, a slower body ahead and a little to its left:
    # the net force is short and points well off the course
    position = np.array([[0.0, 0.0]])
    observation = Observation(
        position=position,
        velocity=np.array([[15.0, 0.0]]),
        goal=np.array([[2000.0, 0.0]]),
        path_start=position,
        body_position=np.array([[[0.0, 0.0], [100.0, 5.0]]]),
        body_velocity=np.array([[[15.0, 0.0], [8.0, 0.0]]]),
        body_radius=np.array([[30.0, 10.0]]),
        body_mask=np.array([[False, True]]),
    )
    force, pull = DEFAULT.forces(observation)
    np.testing.assert_allclose(pull, DEFAULT.attraction.force(position, [[2000.0, 0.0]], position))
    confidence = DEFAULT.confidence.authority(force, pull, 0.0)
    assert 0.0 < float(confidence[0]) < 1.0
    course_cmd = course_command(force, [0.0])
    # a history in which the force swung: its low-passed direction has averaged out
    swinging = ForceDirection(np.array([0.0]), np.array([0.0]))
    suppressed, memory = DEFAULT.command(observation, swinging, 0.05)
    trusting = with_changes(DEFAULT, {"force_confidence": 0.0})
    full, _ = trusting.command(observation, swinging, 0.05)
    assert 0.0 < float(suppressed.authority[0]) < 1.0 == float(full.authority[0])
    np.testing.assert_array_equal(suppressed.course, course_cmd)
    np.testing.assert_array_equal(full.course, course_cmd)
    # the vehicle's autopilot turns less on the weakened command, the same way
    autopilot = HeadingAutopilot()
    weak = autopilot.bank_command(suppressed.course, 0.0, 15.0, authority=suppressed.authority)
    strong = autopilot.bank_command(full.course, 0.0, 15.0, authority=full.authority)
    assert 0.0 < abs(float(weak[0])) < abs(float(strong[0]))
    assert np.sign(weak[0]) == np.sign(strong[0]) == np.sign(course_cmd[0])
    assert float(memory.force_north[0]) < 0.0 < float(memory.force_east[0])
    # the first step (or a steady force) is trusted: the turn is not weakened
    fresh, _ = DEFAULT.command(observation, DEFAULT.initial_memory((1,)), 0.05)
    assert float(fresh.authority[0]) == 1.0
    np.testing.assert_array_equal(fresh.course, full.course)


@pytest.mark.parametrize(
    ("stage", "overrides"),
    [
        (TurnConfidence, {"force_confidence": -1.0}),
        (TurnConfidence, {"direction_filter_time": 0.0}),
        (TurnConfidence, {"steady_direction": 1.5}),
        (Attraction, {"course_at_infinity": 2.0}),
        (Attraction, {"k_path": 0.0}),
    ],
)
def test_stage_parameters_are_validated(stage: type, overrides: dict[str, float]) -> None:
    (name,) = overrides
    with pytest.raises(FieldError, match=name) as caught:
        stage(**overrides)
    assert caught.value.field == name


# --- course command and the head-on tie-break -------------------------------------------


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
    repulsion = CauchyRepulsion()
    force_on_first = repulsion.force(
        (first - second)[None], (first_velocity - second_velocity)[None], [30.0], [True]
    )
    force_on_second = repulsion.force(
        (second - first)[None], (second_velocity - first_velocity)[None], [30.0], [True]
    )
    # each is pushed to its own right: the eastbound one south, the westbound one north
    assert force_on_first[1] < 0.0 < force_on_second[1]


def test_tie_break_band_is_zero_without_the_tie_break() -> None:
    assert CauchyRepulsion(tie_break_band=0.2).band == 0.2
    assert CauchyRepulsion(tie_break_band=0.2, head_on_tie_break=False).band == 0.0


def _head_on(guidance: PotentialFieldLaw) -> Any:
    agent = AgentSpec(
        id="uav",
        start=(0.0, 0.0),
        goal=(1000.0, 0.0),
        airspeed=15.0,
        protected_radius=30.0,
        guidance=guidance,
    )
    obstacle = ObstacleSpec(id="tower", position=(500.0, 0.0), protected_radius=30.0)
    scenario = Scenario(name="h", duration=100.0, agents=(agent,), obstacles=(obstacle,))
    return simulate(scenario, engine="numpy")


def test_head_on_lone_uav_turns_right_and_passes_with_the_obstacle_on_its_left() -> None:
    trajectory = _head_on(DEFAULT)
    passing = np.argmin(np.abs(trajectory.position[:, 0, 0] - 500.0))
    assert trajectory.position[passing, 0, 1] < -30.0
    assert trajectory.reached[0]


def test_head_on_without_tie_break_flies_into_the_obstacle() -> None:
    # the paper's field alone (the near boost holds this UAV 32 m off, but head-on still)
    trajectory = _head_on(build_law("cauchy", {"head_on_tie_break": False, "near_boost": 0.0}))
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
    trajectory = simulate(Scenario(name="h", duration=100.0, agents=agents), engine="numpy")
    middle = np.argmin(np.abs(trajectory.position[:, 0, 0] - trajectory.position[:, 1, 0]))
    assert trajectory.position[middle, 0, 1] < 0.0 < trajectory.position[middle, 1, 1]
    gap = np.hypot(*(trajectory.position[:, 0] - trajectory.position[:, 1]).T)
    assert gap.min() > 30.0


# --- invariants of the whole law --------------------------------------------------------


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
    moved_scene = _transformed(scene, matrix, np.array(shift))
    force, _ = DEFAULT.forces(scene)
    moved_force, _ = DEFAULT.forces(moved_scene)
    scale = np.max(np.abs(force)) + 1.0
    np.testing.assert_allclose(moved_force, force @ matrix.T, rtol=0, atol=1e-7 * scale)
    difference = np.angle(
        np.exp(1j * (_course(DEFAULT, moved_scene) - _course(DEFAULT, scene) - angle))
    )
    strong = np.hypot(*force.T) > 1e-6
    assert np.all(np.abs(difference[strong]) < 1e-6)


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**31 - 1))
def test_mirroring_the_scene_mirrors_the_commands_without_the_tie_break(seed: int) -> None:
    law = build_law("cauchy", {"head_on_tie_break": False})
    scene = _scene(np.random.default_rng(seed))
    mirror = np.diag([1.0, -1.0])
    force, _ = law.forces(scene)
    mirrored, _ = law.forces(_transformed(scene, mirror, np.zeros(2)))
    np.testing.assert_allclose(
        mirrored, force @ mirror, rtol=0, atol=1e-9 * (np.max(np.abs(force)) + 1)
    )


def test_the_tie_break_is_chiral_so_mirroring_an_exact_head_on_does_not_mirror() -> None:
    rel_pos, rel_vel = np.array([[-200.0, 0.0]]), np.array([[15.0, 0.0]])
    repulsion = CauchyRepulsion()
    force = repulsion.force(rel_pos, rel_vel, [30.0], [True])
    mirrored = repulsion.force(rel_pos * [1, -1], rel_vel * [1, -1], [30.0], [True])
    # both pushed to the right of the motion: the same side, not mirrored
    assert force[1] < 0 and mirrored[1] < 0


def test_net_force_is_the_attraction_plus_the_summed_repulsion() -> None:
    scene = _scene(np.random.default_rng(7))
    force, pull = DEFAULT.forces(scene)
    rel_pos = scene.position[:, None, :] - scene.body_position
    rel_vel = scene.velocity[:, None, :] - scene.body_velocity
    radius = np.broadcast_to(scene.body_radius, rel_pos.shape[:-1])
    push = DEFAULT.repulsion.force(rel_pos, rel_vel, radius, scene.body_mask)
    np.testing.assert_allclose(
        pull, DEFAULT.attraction.force(scene.position, scene.goal, scene.path_start)
    )
    np.testing.assert_allclose(force, pull + push, rtol=1e-14)
    assert np.all(np.hypot(*push.T) > 0.0)


# --- the repulsion stages ---------------------------------------------------------------


def test_repulsion_of_large_bodies_is_scaled_by_the_reference_radius() -> None:
    rel_pos, rel_vel = np.array([[-150.0, 20.0]]), np.array([[15.0, 0.0]])
    raw = cauchy_force(rel_pos, rel_vel, 60.0)[0]
    # the scaling alone: without the near boost, whose reach covers this distance
    plain = CauchyRepulsion(head_on_tie_break=False, near_boost=0.0)
    scaled = plain.force(rel_pos, rel_vel, [60.0], [True])
    unscaled = replace(plain, reference_radius=0.0).force(rel_pos, rel_vel, [60.0], [True])
    np.testing.assert_allclose(scaled, 2.0 * raw)
    np.testing.assert_allclose(unscaled, raw)
    small = plain.force(rel_pos, rel_vel, [20.0], [True])
    np.testing.assert_allclose(small, cauchy_force(rel_pos, rel_vel, 20.0)[0])


def test_masked_bodies_and_method_none_exert_no_force() -> None:
    rel_pos, rel_vel = np.array([[-50.0, 5.0]]), np.array([[15.0, 0.0]])
    assert np.any(CauchyRepulsion().force(rel_pos, rel_vel, [30.0], [True]) != 0.0)
    np.testing.assert_array_equal(
        CauchyRepulsion().force(rel_pos, rel_vel, [30.0], [False]), [0.0, 0.0]
    )
    np.testing.assert_array_equal(
        NoRepulsion().force(rel_pos, rel_vel, [30.0], [True]), [0.0, 0.0]
    )
    assert isinstance(build_law("none").repulsion, NoRepulsion)


def test_near_boost_multiplies_the_repulsion_near_a_body_and_nothing_beyond() -> None:
    boosted = CauchyRepulsion(near_boost=4.0, near_reach=2.0)
    plain = CauchyRepulsion(near_boost=0.0)
    rng = np.random.default_rng(11)
    distance = np.array([0.5, 1.0, 1.5, 1.99, 2.01, 2.5, 10.0]) * 30.0
    bearing = rng.uniform(-np.pi, np.pi, distance.size)
    rel_pos = distance[:, None] * np.stack((np.cos(bearing), np.sin(bearing)), axis=-1)
    rel_vel = rng.normal(0.0, 15.0, rel_pos.shape)
    ones = np.ones(distance.size, dtype=bool)
    radius = np.full(distance.size, 30.0)
    # one body for each UAV: the pair axis of length 1
    with_boost = boosted.force(rel_pos[:, None], rel_vel[:, None], radius[:, None], ones[:, None])
    without = plain.force(rel_pos[:, None], rel_vel[:, None], radius[:, None], ones[:, None])
    lift = near_lift(rel_pos, radius, boosted.near_boost, boosted.near_reach)
    # within b the full factor, linear in the squared distance to 1 at near_reach b
    np.testing.assert_allclose(lift[:2], 5.0)
    np.testing.assert_allclose(lift[2], 1.0 + 4.0 * (4.0 - 2.25) / 3.0)
    assert 1.0 < lift[3] < 1.06
    np.testing.assert_array_equal(lift[4:], 1.0)
    np.testing.assert_allclose(with_boost, without * lift[:, None], rtol=1e-13)
    np.testing.assert_array_equal(with_boost[4:], without[4:])
    # the factor depends on the distance alone: the pair force stays odd
    np.testing.assert_allclose(
        boosted.force(-rel_pos, -rel_vel, radius, ones),
        -boosted.force(rel_pos, rel_vel, radius, ones),
        rtol=1e-13,
        atol=1e-15,
    )
    # no boost leaves the factor at 1
    np.testing.assert_array_equal(near_lift(rel_pos, radius, plain.near_boost, 2.0), 1.0)
    # the Khatib law has no near boost: switching a boosted law to it drops the boost
    with pytest.raises(ValueError, match="near_boost"):
        build_law("khatib", {"near_boost": 4.0})
    khatib = with_changes(build_law("cauchy", {"near_boost": 4.0}), {"method": "khatib"})
    np.testing.assert_array_equal(
        khatib.repulsion.force(rel_pos, rel_vel, radius, ones),
        KhatibRepulsion().force(rel_pos, rel_vel, radius, ones),
    )


def test_khatib_method_repels_only_within_its_influence_distance() -> None:
    repulsion = KhatibRepulsion()
    near = repulsion.force(np.array([[-50.0, 0.0]]), np.array([[15.0, 0.0]]), [30.0], [True])
    far = repulsion.force(np.array([[-95.0, 0.0]]), np.array([[15.0, 0.0]]), [30.0], [True])
    assert near[0] < 0.0
    np.testing.assert_array_equal(far, [0.0, 0.0])


def test_guidance_is_finite_for_coincident_bodies_and_zero_relative_velocity() -> None:
    scene = Observation(
        position=np.array([[0.0, 0.0], [0.0, 0.0]]),
        velocity=np.array([[15.0, 0.0], [15.0, 0.0]]),
        goal=np.array([[0.0, 0.0], [100.0, 0.0]]),
        path_start=np.array([[0.0, 0.0], [0.0, 0.0]]),
        body_position=np.array([[[0.0, 0.0], [0.0, 0.0], [0.0, 0.0]]]),
        body_velocity=np.array([[[15.0, 0.0], [15.0, 0.0], [0.0, 0.0]]]),
        body_radius=np.array([[30.0, 30.0, 10.0]]),
        body_mask=np.array([[False, True, True], [True, False, True]]),
    )
    for method in POTENTIAL_FIELDS:
        for attraction in ATTRACTIONS:
            law = build_law(method, {"attraction": attraction})
            force, pull = law.forces(scene)
            command, memory = law.command(scene, law.initial_memory((2,)), 0.05)
            assert np.all(np.isfinite(force)) and np.all(np.isfinite(pull))
            assert np.all(np.isfinite(command.course)) and np.all(np.isfinite(command.authority))
            assert np.all(np.isfinite(memory.force_east)) and np.all(
                np.isfinite(memory.force_north)
            )
    obstacle_law = build_law("velocity-obstacle")
    command, _ = obstacle_law.command(scene, obstacle_law.initial_memory((2,)), 0.05)
    assert np.all(np.isfinite(command.course)) and np.all(command.authority == 1.0)


@pytest.mark.parametrize(
    ("method", "field", "value"),
    [
        ("cauchy", "form", "printed"),
        ("cauchy", "contours", "square"),
        ("cauchy", "attraction", "spring"),
        ("cauchy", "k_att", 0.0),
        ("cauchy", "max_attraction", -1.0),
        ("cauchy", "gamma", float("nan")),
        ("cauchy", "tie_break_band", -0.1),
        ("khatib", "khatib_influence", 1.0),
        ("khatib", "khatib_gain", 0.0),
        ("cauchy", "reference_radius", float("inf")),
        ("cauchy", "near_boost", -1.0),
        ("cauchy", "near_boost", float("nan")),
        ("cauchy", "near_reach", 1.0),
        ("cauchy", "near_reach", 11.0),
    ],
)
def test_laws_reject_bad_values(method: str, field: str, value: object) -> None:
    with pytest.raises(FieldError, match=field) as caught:
        build_law(method, {field: value})
    assert caught.value.field == field


def test_path_attraction_steers_back_onto_the_desired_line() -> None:
    law = build_law("none", {"attraction": "path"})
    scene = Observation(
        position=np.array([[300.0, 80.0]]),
        velocity=np.array([[15.0, 0.0]]),
        goal=np.array([[1000.0, 0.0]]),
        path_start=np.array([[0.0, 0.0]]),
        body_position=np.zeros((1, 1, 2)),
        body_velocity=np.zeros((1, 1, 2)),
        body_radius=np.ones((1, 1)),
        body_mask=np.zeros((1, 1), dtype=bool),
    )
    course = _course(law, scene)
    assert -math.pi / 2 < course[0] < 0.0


# --- the conformance check --------------------------------------------------------------


@pytest.mark.parametrize("method", sorted(LAWS))
def test_every_registered_law_passes_the_conformance_check(method: str) -> None:
    law = build_law(method)
    assert isinstance(law, GuidanceLaw)
    check_guidance_law(law)


@pytest.mark.parametrize(
    ("method", "values"),
    [
        ("cauchy", {"attraction": "path"}),
        ("cauchy", {"attraction": "linear", "contours": "circular"}),
        ("cauchy", {"contours": "circular-major", "jitter_suppression": False}),
        ("khatib", {"attraction": "path"}),
    ],
)
def test_law_variants_pass_the_conformance_check(method: str, values: dict[str, Any]) -> None:
    check_guidance_law(build_law(method, values), seed=3)


def test_the_paper_force_form_passes_the_check_but_is_not_equivariant() -> None:
    paper = build_law("cauchy", {"form": "paper"})
    check_guidance_law(paper, equivariant=False)
    with pytest.raises(AssertionError, match="rotating the scene"):
        check_guidance_law(paper)


@dataclass(frozen=True)
class _NaNCourse:
    """Commands NaN courses where a UAV is west of its goal."""

    law: PotentialFieldLaw = field(default_factory=build_law)
    name: str = "nan-course"

    def initial_memory(self, shape: tuple[int, ...]) -> ForceDirection:
        return self.law.initial_memory(shape)

    def command(
        self, observation: Observation, memory: ForceDirection, dt: float
    ) -> tuple[GuidanceCommand, ForceDirection]:
        command, memory = self.law.command(observation, memory, dt)
        west = observation.position[..., 0] < observation.goal[..., 0]
        return command._replace(course=np.where(west, np.nan, command.course)), memory


@dataclass(frozen=True)
class _FollowsTheFirst(_NaNCourse):
    """Commands every UAV of a batch the course of the first: ignores its batch axis."""

    name: str = "follows-the-first"

    def command(
        self, observation: Observation, memory: ForceDirection, dt: float
    ) -> tuple[GuidanceCommand, ForceDirection]:
        command, memory = self.law.command(observation, memory, dt)
        first = np.asarray(command.course).reshape(-1)[0]
        return command._replace(course=np.full_like(command.course, first)), memory


@dataclass(frozen=True)
class _WideMemory(_NaNCourse):
    """Keeps a memory with an extra axis."""

    name: str = "wide-memory"

    def initial_memory(self, shape: tuple[int, ...]) -> ForceDirection:
        return ForceDirection.empty((*shape, 2))


@dataclass(frozen=True)
class _ShrinkingMemory(_NaNCourse):
    """Starts with a memory of the batch shape, but returns a scalar one."""

    name: str = "shrinking-memory"

    def command(
        self, observation: Observation, memory: ForceDirection, dt: float
    ) -> tuple[GuidanceCommand, ForceDirection]:
        command, _ = self.law.command(observation, memory, dt)
        return command, ForceDirection(np.array(0.0), np.array(0.0))


@dataclass(frozen=True)
class _OverfullAuthority(_NaNCourse):
    """Claims more than full authority."""

    name: str = "overfull-authority"

    def command(
        self, observation: Observation, memory: ForceDirection, dt: float
    ) -> tuple[GuidanceCommand, ForceDirection]:
        command, memory = self.law.command(observation, memory, dt)
        return command._replace(authority=command.authority + 0.5), memory


@dataclass(frozen=True)
class _FixedCourse(_NaNCourse):
    """Always flies north: a course tied to the frame, not to the scene."""

    name: str = "always-north"

    def command(
        self, observation: Observation, memory: ForceDirection, dt: float
    ) -> tuple[GuidanceCommand, ForceDirection]:
        command, memory = self.law.command(observation, memory, dt)
        return command._replace(course=np.full_like(command.course, 0.5 * math.pi)), memory


@pytest.mark.parametrize(
    ("law", "message"),
    [
        (_NaNCourse(), "course not finite"),
        (_FollowsTheFirst(), "commanded differently alone"),
        (_WideMemory(), "initial memory of shape"),
        (_ShrinkingMemory(), "memory of shape"),
        (_OverfullAuthority(), r"authority outside \[0, 1\]"),
        (_FixedCourse(), "does not rotate the course"),
    ],
    ids=lambda item: item if isinstance(item, str) else item.name,
)
def test_a_broken_law_fails_the_conformance_check(law: Any, message: str) -> None:
    with pytest.raises(AssertionError, match=message):
        check_guidance_law(law)


def test_a_frame_bound_law_passes_the_check_without_equivariance() -> None:
    # the check's equivariance is what catches the law above, nothing else
    check_guidance_law(_FixedCourse(), equivariant=False)


# --- the registry -----------------------------------------------------------------------


def test_the_registry_lists_the_laws_with_the_default_first() -> None:
    assert METHODS == tuple(LAWS) == ("cauchy", "khatib", "none", "velocity-obstacle")
    assert METHODS[0] == DEFAULT_METHOD
    assert build_law() == build_law(DEFAULT_METHOD) == PotentialFieldLaw()
    for method in METHODS:
        law = build_law(method)
        assert law.name == method == law_entry(method).name


@pytest.mark.parametrize(
    ("method", "values", "message"),
    [
        ("potential", None, "method must be one of"),
        ("cauchy", {"khatib_gain": 3.0}, "khatib_gain"),
        ("khatib", {"k_rep0": 20.0}, "k_rep0"),
        ("none", {"form": "paper"}, "form"),
        # the heading-to-bank stage is the vehicle's now, not the law's
        ("cauchy", {"max_bank": 0.5}, "max_bank"),
        ("cauchy", {"max_bank_deg": 30.0}, "max_bank_deg"),
    ],
)
def test_build_law_rejects_an_unknown_method_or_parameter(
    method: str, values: dict[str, Any] | None, message: str
) -> None:
    with pytest.raises(ValueError, match=message):
        build_law(method, values)


def test_build_law_hands_each_stage_its_own_values() -> None:
    law = build_law(
        "cauchy",
        {"form": "paper", "k_rep0": 20.0, "k_att": 0.01, "jitter_suppression": False},
    )
    assert law.repulsion == CauchyRepulsion(form="paper", k_rep0=20.0)
    assert law.attraction == Attraction(k_att=0.01)
    assert law.confidence == TurnConfidence(jitter_suppression=False)


def test_with_changes_to_khatib_keeps_the_attraction_and_shared_parameters() -> None:
    cauchy = build_law(
        "cauchy",
        {
            "attraction": "linear",
            "k_att": 0.01,
            "max_attraction": 2.0,
            "course_at_infinity": 1.0,
            "k_path": 0.05,
            "reference_radius": 40.0,
            "force_confidence": 0.4,
            "k_rep0": 20.0,
        },
    )
    khatib = with_changes(cauchy, {"method": "khatib", "khatib_gain": 5.0})
    assert khatib.name == "khatib"
    assert khatib.attraction == cauchy.attraction
    assert khatib.confidence == cauchy.confidence
    assert khatib.repulsion == KhatibRepulsion(khatib_gain=5.0, reference_radius=40.0)
    # and back: the Cauchy-only parameters are gone, the rest kept
    back = with_changes(khatib, {"method": "cauchy"})
    assert back.attraction == cauchy.attraction
    assert back.repulsion == CauchyRepulsion(reference_radius=40.0)
    # a change of the same law
    assert with_changes(cauchy, {"k_att": 0.02}).attraction.k_att == 0.02
    with pytest.raises(ValueError, match="k_rep0"):
        with_changes(cauchy, {"method": "khatib", "k_rep0": 10.0})


@pytest.mark.parametrize(
    ("method", "values"),
    [
        ("cauchy", {}),
        ("cauchy", {"form": "paper", "contours": "circular", "near_boost": 0.0, "k_att": 0.01}),
        ("khatib", {"khatib_influence": 2.0, "attraction": "path"}),
        ("none", {"max_attraction": 3.0, "steady_direction": 1.0}),
    ],
)
def test_law_values_round_trip_through_build_law(method: str, values: dict[str, Any]) -> None:
    law = build_law(method, values)
    flat = law_values(law)
    assert set(flat) == set(law_entry(method).field_names())
    assert {key: flat[key] for key in values} == values
    assert build_law(method, flat) == law
    assert "method" not in flat
