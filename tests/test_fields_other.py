"""Tests of the attractive fields, Khatib's baseline, the path-following vector fields,
``wingfield.geometry.wrap_angle`` and ``wingfield.geometry.turn_error``."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from wingfield.fields import (
    bounded_attraction,
    khatib_force,
    khatib_potential,
    linear_attraction,
    linear_attraction_potential,
    orbit_course,
    straight_line_course,
)
from wingfield.fields.vector_field import DEFAULT_COURSE_AT_INFINITY, cross_track_error
from wingfield.geometry import REVERSAL_TIE, turn_error, wrap_angle

EXAMPLES = settings(max_examples=200, deadline=None)
_coordinate = st.floats(-1e4, 1e4, allow_subnormal=False)
_points = st.tuples(_coordinate, _coordinate)
_angles = st.floats(-math.pi, math.pi)


def _central_difference_gradient(function, points, step):
    columns = []
    for axis in range(2):
        offset = np.zeros_like(points)
        offset[..., axis] = step
        columns.append((function(points + offset) - function(points - offset)) / (2.0 * step))
    return np.stack(columns, axis=-1)


def _unit(angle):
    return np.stack([np.cos(angle), np.sin(angle)], axis=-1)


# --------------------------------------------------------------------- attraction


def test_linear_attraction_equals_minus_fd_gradient_of_its_potential():
    rng = np.random.default_rng(1)
    position = rng.uniform(-2000.0, 2000.0, (300, 2))
    goal = rng.uniform(-2000.0, 2000.0, (300, 2))
    k_att = 0.008
    gradient = _central_difference_gradient(
        lambda p: linear_attraction_potential(p, goal, k_att=k_att), position, 1e-2
    )
    force = linear_attraction(position, goal, k_att=k_att)
    np.testing.assert_allclose(force, -gradient, rtol=1e-7, atol=1e-9)


@EXAMPLES
@given(position=_points, goal=_points, k_att=st.floats(1e-4, 1.0))
def test_linear_attraction_is_twice_gain_times_offset_to_goal(position, goal, k_att):
    force = linear_attraction(position, goal, k_att=k_att)
    expected = 2.0 * k_att * (np.array(goal) - np.array(position))
    np.testing.assert_allclose(force, expected, rtol=1e-12, atol=1e-12)
    potential = linear_attraction_potential(position, goal, k_att=k_att)
    distance = math.dist(position, goal)
    assert float(potential) == pytest.approx(k_att * distance**2, rel=1e-9, abs=1e-12)


@EXAMPLES
@given(
    position=_points,
    goal=_points,
    k_att=st.floats(1e-4, 1.0),
    max_force=st.floats(1e-3, 1e3),
)
def test_bounded_attraction_has_size_min_of_cap_and_linear_pull_toward_goal(
    position, goal, k_att, max_force
):
    force = bounded_attraction(position, goal, k_att=k_att, max_force=max_force)
    offset = np.array(goal) - np.array(position)
    distance = float(np.hypot(*offset))
    size = float(np.hypot(*force))
    assert size == pytest.approx(min(max_force, 2.0 * k_att * distance), rel=1e-12, abs=1e-300)
    if distance > 0.0:
        assert size > 0.0
        cosine = np.dot(force / size, offset / distance)
        assert cosine == pytest.approx(1.0, abs=1e-12)
    else:
        np.testing.assert_array_equal(force, [0.0, 0.0])


@pytest.mark.parametrize("goal", [(0.0, 0.0), (350.0, -20.0), (-1e5, 3e4)])
def test_bounded_attraction_is_zero_at_goal(goal):
    force = bounded_attraction(goal, goal)
    np.testing.assert_array_equal(force, [0.0, 0.0])


def test_bounded_attraction_equals_linear_pull_within_cap_radius():
    k_att, max_force = 0.008, 1.0
    radius = max_force / (2.0 * k_att)  # 62.5 m
    bearing = np.linspace(-np.pi, np.pi, 25)
    goal = np.array([100.0, -40.0])
    inside = goal - 0.99 * radius * _unit(bearing)
    outside = goal - 5.0 * radius * _unit(bearing)
    np.testing.assert_allclose(
        bounded_attraction(inside, goal, k_att=k_att, max_force=max_force),
        linear_attraction(inside, goal, k_att=k_att),
        rtol=1e-14,
    )
    far = bounded_attraction(outside, goal, k_att=k_att, max_force=max_force)
    np.testing.assert_allclose(far, max_force * _unit(bearing), atol=1e-12)


def test_attraction_broadcasts_one_goal_over_many_positions():
    position = np.arange(24.0).reshape(3, 4, 2) * 40.0
    goal = np.array([500.0, -100.0])
    bounded = bounded_attraction(position, goal)
    linear = linear_attraction(position, goal)
    assert bounded.shape == linear.shape == (3, 4, 2)
    assert linear_attraction_potential(position, goal).shape == (3, 4)
    for index in np.ndindex(3, 4):
        np.testing.assert_array_equal(bounded[index], bounded_attraction(position[index], goal))


@pytest.mark.parametrize("bad", [1.0, [1.0, 2.0, 3.0], np.zeros((4, 1))])
def test_attraction_rejects_trailing_axis_not_two(bad):
    with pytest.raises(ValueError, match="trailing axis"):
        linear_attraction(bad, [0.0, 0.0])
    with pytest.raises(ValueError, match="trailing axis"):
        bounded_attraction([0.0, 0.0], bad)
    with pytest.raises(ValueError, match="trailing axis"):
        linear_attraction_potential(bad, [0.0, 0.0])


# ------------------------------------------------------------------------- Khatib


def _khatib_samples(seed, low, high, n=300):
    rng = np.random.default_rng(seed)
    rho0 = 10.0 ** rng.uniform(0.0, 3.0, n)
    rho = rho0 * rng.uniform(low, high, n)
    bearing = rng.uniform(-np.pi, np.pi, n)
    return rho[:, None] * _unit(bearing), rho0, rho


def test_khatib_force_equals_minus_fd_gradient_of_potential_inside_influence():
    rel_pos, rho0, rho = _khatib_samples(seed=2, low=0.05, high=0.95)
    gain = 1000.0
    gradient = _central_difference_gradient(
        lambda p: khatib_potential(p, rho0, gain=gain), rel_pos, 1e-6 * rho
    )
    force = khatib_force(rel_pos, rho0, gain=gain)
    error = np.linalg.norm(force + gradient, axis=-1)
    assert np.all(error <= 1e-6 * np.linalg.norm(force, axis=-1) + 1e-10 * gain / rho0**3)


def test_khatib_force_has_closed_form_size_and_points_away():
    rel_pos, rho0, rho = _khatib_samples(seed=3, low=1e-5, high=1.0)
    gain = 250.0
    force = khatib_force(rel_pos, rho0, gain=gain)
    size = gain * (1.0 / rho - 1.0 / rho0) / rho**2
    np.testing.assert_allclose(np.linalg.norm(force, axis=-1), size, rtol=1e-12)
    np.testing.assert_allclose(force / size[:, None], rel_pos / rho[:, None], atol=1e-12)
    potential = khatib_potential(rel_pos, rho0, gain=gain)
    np.testing.assert_allclose(potential, 0.5 * gain * (1.0 / rho - 1.0 / rho0) ** 2, rtol=1e-12)


@pytest.mark.parametrize(("low", "high"), [(1.0 + 1e-12, 1.1), (1.1, 3.0), (3.0, 1e6)])
def test_khatib_field_is_zero_beyond_influence_distance(low, high):
    rel_pos, rho0, _ = _khatib_samples(seed=4, low=low, high=high)
    np.testing.assert_array_equal(khatib_force(rel_pos, rho0, gain=1e4), 0.0)
    np.testing.assert_array_equal(khatib_potential(rel_pos, rho0, gain=1e4), 0.0)


def test_khatib_field_vanishes_continuously_at_influence_distance():
    rho0 = 20.0
    for rho in (rho0, rho0 * (1.0 - 1e-9)):
        force = khatib_force([0.0, rho], rho0, gain=1000.0)
        assert np.linalg.norm(force) <= 1e-6
        assert float(khatib_potential([rho, 0.0], rho0, gain=1000.0)) <= 1e-12


@pytest.mark.parametrize("rel_pos", [(0.0, 0.0), (-0.0, 0.0), (-0.0, -0.0)])
def test_khatib_at_coincident_bodies_gives_zero_force_and_finite_potential(rel_pos):
    rho0, gain = 20.0, 1000.0
    np.testing.assert_array_equal(khatib_force(rel_pos, rho0, gain=gain), [0.0, 0.0])
    potential = float(khatib_potential(rel_pos, rho0, gain=gain))
    rho_min = 1e-6 * rho0
    assert math.isfinite(potential)
    assert potential == pytest.approx(0.5 * gain * (1.0 / rho_min - 1.0 / rho0) ** 2, rel=1e-12)


@pytest.mark.parametrize("distance", [5e-324, 1e-300, 1e-12, 1e-7, 1e-5])
def test_khatib_force_near_centre_is_finite_capped_and_away(distance):
    rho0, gain = 20.0, 1000.0
    rho_min = 1e-6 * rho0
    rel_pos = np.array([distance, 0.0])
    force = khatib_force(rel_pos, rho0, gain=gain)
    assert np.all(np.isfinite(force))
    assert np.isfinite(khatib_potential(rel_pos, rho0, gain=gain))
    cap = gain * (1.0 / rho_min - 1.0 / rho0) / rho_min**2
    assert force[0] > 0.0
    assert force[1] == 0.0
    assert force[0] <= cap * (1.0 + 1e-12)


def test_khatib_broadcasts_influence_distance_over_leading_axes():
    rel_pos = np.array([[[3.0, 4.0]], [[6.0, 8.0]]])  # (2, 1, 2)
    rho0 = np.array([4.0, 8.0, 12.0])  # (3,)
    force = khatib_force(rel_pos, rho0, gain=10.0)
    assert force.shape == (2, 3, 2)
    for i, j in np.ndindex(2, 3):
        np.testing.assert_array_equal(force[i, j], khatib_force(rel_pos[i, 0], rho0[j], gain=10.0))


@pytest.mark.parametrize("rho0", [0.0, -5.0, math.nan, math.inf])
def test_khatib_rejects_invalid_influence_distance(rho0):
    with pytest.raises(ValueError, match="influence_distance"):
        khatib_force([1.0, 0.0], rho0, gain=1.0)
    with pytest.raises(ValueError, match="influence_distance"):
        khatib_potential([1.0, 0.0], rho0, gain=1.0)


# ------------------------------------------------------------------ vector fields


@EXAMPLES
@given(
    origin=_points,
    line_course=_angles,
    along=st.floats(-1e4, 1e4),
    chi_inf=st.floats(0.1, math.pi / 2.0),
    k_path=st.floats(1e-3, 0.1),
)
def test_straight_line_course_on_the_line_is_the_line_course(
    origin, line_course, along, chi_inf, k_path
):
    position = np.array(origin) + along * _unit(line_course)
    course = straight_line_course(
        position, origin, line_course, course_at_infinity=chi_inf, k_path=k_path
    )
    # |e| is only rounding here (up to ~1e-12 m); the command follows the line.
    assert abs(float(cross_track_error(position, origin, line_course))) < 1e-8
    difference = float(np.angle(np.exp(1j * (course - line_course))))
    assert abs(difference) < 1e-9


@EXAMPLES
@given(
    origin=_points,
    line_course=_angles,
    along=st.floats(-1e4, 1e4),
    error=st.floats(-1e5, 1e5).filter(lambda e: abs(e) >= 1e-3),
    chi_inf=st.floats(0.1, math.pi / 2.0),
    k_path=st.floats(1e-3, 0.1),
)
def test_straight_line_course_points_toward_the_line_from_either_side(
    origin, line_course, along, error, chi_inf, k_path
):
    left = np.array([-math.sin(line_course), math.cos(line_course)])
    position = np.array(origin) + along * _unit(line_course) + error * left
    course = float(
        straight_line_course(
            position, origin, line_course, course_at_infinity=chi_inf, k_path=k_path
        )
    )
    assert -math.pi <= course < math.pi
    heading = _unit(course)
    # closes on the line: the velocity's component along the left normal opposes e ...
    assert np.dot(heading, left) * error < 0.0
    # ... without turning back against the line's direction (|chi_c - chi_q| < chi_inf)
    assert np.dot(heading, _unit(line_course)) >= math.cos(chi_inf) - 1e-9


@pytest.mark.parametrize("line_course", [0.0, 1.0, -2.5, math.pi / 2.0, -math.pi])
def test_straight_line_course_far_away_tends_to_line_course_minus_or_plus_chi_inf(line_course):
    chi_inf = DEFAULT_COURSE_AT_INFINITY
    left = np.array([-math.sin(line_course), math.cos(line_course)])
    far_left = straight_line_course(1e7 * left, [0.0, 0.0], line_course)
    far_right = straight_line_course(-1e7 * left, [0.0, 0.0], line_course)
    to_left = float(np.angle(np.exp(1j * (far_left - (line_course - chi_inf)))))
    to_right = float(np.angle(np.exp(1j * (far_right - (line_course + chi_inf)))))
    assert abs(to_left) < 1e-5
    assert abs(to_right) < 1e-5


@pytest.mark.parametrize("k_path", [0.005, 0.02, 0.05])
@pytest.mark.parametrize("side", [1.0, -1.0])
def test_straight_line_course_turns_half_of_chi_inf_at_error_one_over_k_path(k_path, side):
    # atan(1) = pi/4, so chi_c = chi_q -/+ chi_inf / 2 at |e| = 1 / k_path
    chi_inf, line_course = math.radians(60.0), 0.3
    left = np.array([-math.sin(line_course), math.cos(line_course)])
    position = side / k_path * left
    course = straight_line_course(
        position, [0.0, 0.0], line_course, course_at_infinity=chi_inf, k_path=k_path
    )
    assert float(course) == pytest.approx(line_course - side * chi_inf / 2.0, abs=1e-12)


def test_straight_line_course_approach_angle_grows_with_distance_from_line():
    errors = np.linspace(0.0, 2000.0, 401)
    course = straight_line_course(np.stack([np.zeros_like(errors), errors], -1), [0.0, 0.0], 0.0)
    assert np.all(np.diff(course) < 0.0)  # left of an eastbound line: turning ever more right
    assert course[0] == 0.0
    assert course[-1] > -DEFAULT_COURSE_AT_INFINITY


@pytest.mark.parametrize("start_error", [-300.0, -40.0, 25.0, 500.0])
def test_straight_line_course_flown_at_constant_speed_converges_onto_the_line(start_error):
    line_origin, line_course = np.array([100.0, -50.0]), 0.6
    left = np.array([-math.sin(line_course), math.cos(line_course)])
    position = line_origin + start_error * left
    speed, dt = 15.0, 0.1
    for _ in range(3000):  # 300 s
        course = straight_line_course(position, line_origin, line_course)
        position = position + speed * dt * _unit(course)
    assert abs(float(cross_track_error(position, line_origin, line_course))) < 0.01
    # and it travels along the line, not back
    assert np.dot(position - line_origin, _unit(line_course)) > 0.9 * speed * 300.0


@EXAMPLES
@given(
    centre=_points,
    radius=st.floats(1.0, 1e4),
    bearing=_angles,
    direction=st.sampled_from([1.0, -1.0]),
    k_orbit=st.floats(0.1, 10.0),
)
def test_orbit_course_on_the_circle_is_tangent_in_orbit_direction(
    centre, radius, bearing, direction, k_orbit
):
    position = np.array(centre) + radius * _unit(bearing)
    course = orbit_course(position, centre, radius, direction=direction, k_orbit=k_orbit)
    expected = math.atan2(position[1] - centre[1], position[0] - centre[0]) + direction * (
        math.pi / 2.0
    )
    assert abs(float(np.angle(np.exp(1j * (course - expected))))) < 1e-6


@EXAMPLES
@given(
    centre=_points,
    radius=st.floats(1.0, 1e4),
    bearing=_angles,
    ratio=st.floats(0.0, 1e4),
    direction=st.sampled_from([1.0, -1.0]),
)
def test_orbit_course_points_toward_the_circle_from_inside_and_outside(
    centre, radius, bearing, ratio, direction
):
    assume(abs(ratio - 1.0) > 1e-3 and ratio > 1e-3)
    offset = ratio * radius * _unit(bearing)
    position = np.array(centre) + offset
    course = float(orbit_course(position, centre, radius, direction=direction))
    assert -math.pi <= course < math.pi
    heading = _unit(course)
    outward = np.dot(heading, offset) / np.linalg.norm(offset)
    assert outward * (ratio - 1.0) < 0.0
    # circulates in the chosen direction (cross product sign), unless heading straight in
    circulation = offset[0] * heading[1] - offset[1] * heading[0]
    assert circulation * direction >= -1e-9 * np.linalg.norm(offset)


@pytest.mark.parametrize("direction", [1.0, -1.0])
def test_orbit_course_far_outside_points_almost_straight_at_centre(direction):
    centre, radius = np.array([300.0, -200.0]), 100.0
    bearing = np.linspace(-np.pi, np.pi, 19)
    offset = 1e6 * radius * _unit(bearing)
    course = orbit_course(centre + offset, centre, radius, direction=direction)
    inward = -np.sum(_unit(course) * _unit(bearing), axis=-1)
    assert np.all(inward > 0.999)


def test_orbit_course_known_values_and_at_centre():
    # counter-clockwise: east of the centre fly north; clockwise: fly south
    assert float(orbit_course([100.0, 0.0], [0.0, 0.0], 100.0)) == pytest.approx(math.pi / 2)
    course = float(orbit_course([100.0, 0.0], [0.0, 0.0], 100.0, direction=-1.0))
    assert course == pytest.approx(-math.pi / 2)
    at_centre = orbit_course([5.0, 5.0], [5.0, 5.0], 100.0, k_orbit=2.0)
    assert float(at_centre) == pytest.approx(math.pi / 2 - math.atan(2.0))


@pytest.mark.parametrize("direction", [1.0, -1.0])
@pytest.mark.parametrize("start", [(0.0, 20.0), (350.0, 0.0), (-600.0, 500.0)])
def test_orbit_course_flown_at_constant_speed_converges_onto_the_circle(direction, start):
    centre, radius = np.array([0.0, 0.0]), 150.0
    position = np.array(start)
    speed, dt = 15.0, 0.05
    for _ in range(6000):  # 300 s
        position = position + speed * dt * _unit(
            orbit_course(position, centre, radius, direction=direction)
        )
    assert abs(float(np.hypot(*position)) - radius) < 0.01 * radius


def test_vector_fields_broadcast_over_leading_axes():
    position = np.arange(24.0).reshape(3, 4, 2) * 17.0
    line_course = np.array([0.0, 0.5, 1.0, -2.0])
    course = straight_line_course(position, [1.0, 2.0], line_course)
    assert course.shape == (3, 4)
    for i, j in np.ndindex(3, 4):
        single = straight_line_course(position[i, j], [1.0, 2.0], line_course[j])
        assert float(course[i, j]) == pytest.approx(float(single), abs=1e-15)
    radius = np.array([50.0, 100.0, 150.0, 200.0])
    orbit = orbit_course(position, [10.0, 10.0], radius, direction=-1.0)
    assert orbit.shape == (3, 4)
    for i, j in np.ndindex(3, 4):
        single = orbit_course(position[i, j], [10.0, 10.0], radius[j], direction=-1.0)
        assert float(orbit[i, j]) == pytest.approx(float(single), abs=1e-15)


def test_cross_track_error_is_positive_to_the_left_of_the_line():
    assert float(cross_track_error([5.0, 2.0], [0.0, 0.0], 0.0)) == pytest.approx(2.0)
    assert float(cross_track_error([5.0, -2.0], [0.0, 0.0], 0.0)) == pytest.approx(-2.0)
    northbound = math.pi / 2.0
    assert float(cross_track_error([-3.0, 7.0], [0.0, 0.0], northbound)) == pytest.approx(3.0)


# --------------------------------------------------------------------- wrap_angle


@EXAMPLES
@given(angle=st.floats(-1e6, 1e6))
def test_wrap_angle_lands_in_half_open_interval_and_keeps_the_direction(angle):
    wrapped = float(wrap_angle(angle))
    assert -math.pi <= wrapped < math.pi
    turns = (angle - wrapped) / (2.0 * math.pi)
    assert abs(turns - round(turns)) < 1e-9


@EXAMPLES
@given(angle=st.floats(-math.pi, math.pi, exclude_max=True))
def test_wrap_angle_leaves_angles_inside_the_interval_unchanged(angle):
    # exactly: pi less an ulp stays (it used to round to -pi, flipping a half turn)
    assert float(wrap_angle(angle)) == angle


def test_wrap_angle_equals_the_compiled_wrap_bit_for_bit():
    arithmetic = pytest.importorskip("wingfield.kernels.arithmetic")
    numba = pytest.importorskip("numba")
    wrap_one = numba.njit(lambda angle: arithmetic.wrap_scalar(angle))
    rng = np.random.default_rng(12)
    below_pi = np.nextafter(math.pi, 0.0)
    angles = np.concatenate(
        [
            rng.uniform(-30.0, 30.0, 3000),
            rng.uniform(-1e7, 1e7, 300),
            [below_pi, -below_pi, math.pi, -math.pi, 3.0 * math.pi, below_pi + 2 * math.pi],
            [np.nextafter(3.0 * math.pi, 0.0), -3.0 * math.pi, 0.0, -0.0, 1e300, -1e300],
        ]
    )
    compiled = np.array([wrap_one(angle) for angle in angles])
    np.testing.assert_array_equal(wrap_angle(angles), compiled)


@pytest.mark.parametrize(
    ("angle", "expected"),
    [
        (math.pi, -math.pi),
        (-math.pi, -math.pi),
        (3.0 * math.pi, -math.pi),
        (-3.0 * math.pi, -math.pi),
        (2.0 * math.pi, 0.0),
        (3.0 * math.pi / 2.0, -math.pi / 2.0),
        (-3.0 * math.pi / 2.0, math.pi / 2.0),
        (0.0, 0.0),
        (-0.0, 0.0),
    ],
)
def test_wrap_angle_known_values(angle, expected):
    assert float(wrap_angle(angle)) == pytest.approx(expected, abs=1e-12)


def test_wrap_angle_maps_pi_exactly_to_minus_pi():
    assert float(wrap_angle(math.pi)) == -math.pi
    assert float(wrap_angle(np.float64(np.pi))) == -np.pi


@pytest.mark.parametrize(
    "angle",
    [
        np.nextafter(-math.pi, -math.inf),
        np.nextafter(math.pi, math.inf),
        np.nextafter(math.pi, 0.0),
        -1e-300,
        -5e-324,
        np.nextafter(-3.0 * math.pi, -math.inf),
    ],
)
def test_wrap_angle_values_next_to_the_interval_ends_stay_inside(angle):
    wrapped = float(wrap_angle(angle))
    assert -math.pi <= wrapped < math.pi


def test_wrap_angle_keeps_array_shape():
    angles = np.linspace(-20.0, 20.0, 24).reshape(2, 3, 4)
    wrapped = wrap_angle(angles)
    assert wrapped.shape == (2, 3, 4)
    assert np.all((wrapped >= -np.pi) & (wrapped < np.pi))
    np.testing.assert_allclose(np.cos(wrapped), np.cos(angles), atol=1e-13)
    np.testing.assert_allclose(np.sin(wrapped), np.sin(angles), atol=1e-13)


# --------------------------------------------------------------------- turn_error
@pytest.mark.parametrize(
    ("command", "course", "expected"),
    [
        (0.5, 0.25, 0.25),
        (-3.0, 3.0, 2.0 * math.pi - 6.0),
        (math.pi, 0.0, -math.pi),
        (math.pi - 1e-12, 0.0, -math.pi),
        (-math.pi + 1e-12, 0.0, -math.pi),
        (0.0, math.pi - 2e-15, -math.pi),
        (math.pi - 1e-6, 0.0, math.pi - 1e-6),
        (-math.pi + 1e-6, 0.0, -math.pi + 1e-6),
    ],
)
def test_turn_error_wraps_and_resolves_a_reversal_as_a_right_turn(command, course, expected):
    assert float(turn_error(command, course)) == pytest.approx(expected, abs=1e-15)


def test_turn_error_resolves_mirror_image_reversals_alike():
    # two UAVs flying at each other, each commanded straight back, with the rounding of
    # their commands on opposite sides of half a turn: both turn right
    course = np.array([math.pi / 4.0, -3.0 * math.pi / 4.0])
    command = np.array([-2.3561944901923426, 0.7853981633974444])
    errors = wrap_angle(command - course)
    assert errors[0] < 0.0 < errors[1]
    np.testing.assert_array_equal(turn_error(command, course), [-math.pi, -math.pi])


def test_turn_error_equals_the_compiled_turn_error_bit_for_bit():
    arithmetic = pytest.importorskip("wingfield.kernels.arithmetic")
    numba = pytest.importorskip("numba")
    error_one = numba.njit(lambda command, course: arithmetic.turn_error_scalar(command, course))
    rng = np.random.default_rng(13)
    commands = np.concatenate(
        [
            rng.uniform(-10.0, 10.0, 2000),
            math.pi + rng.uniform(-3.0, 3.0, 200) * REVERSAL_TIE,
            -math.pi + rng.uniform(-3.0, 3.0, 200) * REVERSAL_TIE,
        ]
    )
    courses = np.concatenate([rng.uniform(-math.pi, math.pi, 2000), np.zeros(400)])
    compiled = np.array([error_one(a, b) for a, b in zip(commands, courses, strict=True)])
    np.testing.assert_array_equal(turn_error(commands, courses), compiled)
