"""Tests of the velocity-adaptive Cauchy repulsive field, ``wingfield.fields.cauchy``.

The vectorised implementation is held against an independent scalar reference
(``reference_cauchy``, written from design.md with ``math`` only), against finite
differences of its own potential, and against the symmetries of the scene.
"""

from __future__ import annotations

import itertools
import math
import warnings

import numpy as np
import pytest
import reference_cauchy as ref
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from wingfield.fields import (
    FORCE_FORMS,
    adaptive_gains,
    cauchy_force,
    cauchy_potential,
    closing_cosine,
    ellipse_force,
    ellipse_potential,
    relative_velocity_angle,
)
from wingfield.fields.cauchy import DEFAULT_K_REP0, MAJOR_AXIS_OFFSET

GAMMAS = (0.34, 1.0 / 3.0, 1.0)
RTOL = 1e-9
#: Absolute floors, as fractions of the field's scale at the same point (see
#: ``reference_cauchy.force_bound``): where ``k_rep`` nearly vanishes the relative error
#: of ``1 + sin(pi xi / 2)`` is large, yet the force there is negligible.
FLOOR_FRACTION = 1e-12
EXAMPLES = settings(max_examples=200, deadline=None)


# --------------------------------------------------------------------------- helpers


def _rotation(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s], [s, c]])


def _random_scenes(seed: int, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Relative positions from 0.01 b to 1000 b in every direction, speeds 0-60 m/s."""
    rng = np.random.default_rng(seed)
    b = 10.0 ** rng.uniform(-1.0, 3.0, n)
    distance = b * 10.0 ** rng.uniform(-2.0, 3.0, n)
    bearing = rng.uniform(-np.pi, np.pi, n)
    speed = rng.uniform(0.0, 60.0, n)
    course = rng.uniform(-np.pi, np.pi, n)
    rel_pos = np.stack([distance * np.cos(bearing), distance * np.sin(bearing)], axis=-1)
    rel_vel = np.stack([speed * np.cos(course), speed * np.sin(course)], axis=-1)
    return rel_pos, rel_vel, b


def _reference_forces(rel_pos, rel_vel, b, *, gamma, form, k_rep0=DEFAULT_K_REP0):
    forces, bounds = [], []
    for (dx, dy), (vx, vy), b_i in zip(rel_pos, rel_vel, b, strict=True):
        args = (float(dx), float(dy), float(vx), float(vy), float(b_i), k_rep0)
        forces.append(ref.force(*args, gamma=gamma, form=form))
        bounds.append(ref.force_bound(*args, gamma=gamma))
    return np.array(forces), np.array(bounds)


def _reference_potentials(rel_pos, rel_vel, b, *, k_rep0=DEFAULT_K_REP0):
    values, bounds = [], []
    for (dx, dy), (vx, vy), b_i in zip(rel_pos, rel_vel, b, strict=True):
        args = (float(dx), float(dy), float(vx), float(vy), float(b_i), k_rep0)
        values.append(ref.potential(*args))
        bounds.append(ref.potential_bound(*args))
    return np.array(values), np.array(bounds)


def _assert_vectors_close(actual, expected, scale, *, rtol=RTOL, floor=FLOOR_FRACTION):
    """``|actual - expected| <= rtol |expected| + floor * scale + 1e-300``, vector-wise."""
    actual = np.asarray(actual, dtype=float)
    expected = np.asarray(expected, dtype=float)
    error = np.linalg.norm(np.atleast_2d(actual - expected), axis=-1)
    allowed = rtol * np.linalg.norm(np.atleast_2d(expected), axis=-1) + floor * scale + 1e-300
    worst = int(np.argmax(error - allowed))
    assert np.all(error <= allowed), (
        f"case {worst}: got {np.atleast_2d(actual)[worst]}, "
        f"expected {np.atleast_2d(expected)[worst]}"
    )


def _assert_scalars_close(actual, expected, scale, *, rtol=RTOL, floor=FLOOR_FRACTION):
    actual = np.asarray(actual, dtype=float)
    expected = np.asarray(expected, dtype=float)
    allowed = rtol * np.abs(expected) + floor * np.asarray(scale) + 1e-300
    assert np.all(np.abs(actual - expected) <= allowed), (actual, expected)


def _angle_difference(first, second):
    return np.abs(np.angle(np.exp(1j * (np.asarray(first) - np.asarray(second)))))


# Hypothesis strategies. Subnormal floats are left to the finiteness tests: there the
# vectorised closing cosine loses accuracy (``np.hypot(5e-324, 5e-324)`` rounds to
# ``5e-324``, so the "unit" vector has length sqrt(2)); the reference does not.
_moderate = st.floats(-1e5, 1e5, allow_nan=False, allow_subnormal=False)
_with_zeros = st.one_of(st.just(0.0), st.just(-0.0), _moderate)
_vectors = st.tuples(_with_zeros, _with_zeros)
_semi_minor = st.floats(1e-2, 1e4)
_gammas = st.sampled_from(GAMMAS)
_forms = st.sampled_from(FORCE_FORMS)
_angles = st.floats(-math.pi, math.pi)


# ----------------------------------------------------- agreement with the reference


@pytest.mark.parametrize("form", FORCE_FORMS)
@pytest.mark.parametrize("gamma", GAMMAS)
def test_cauchy_force_random_cases_match_reference(form, gamma):
    rel_pos, rel_vel, b = _random_scenes(seed=20240611, n=300)
    expected, scale = _reference_forces(rel_pos, rel_vel, b, gamma=gamma, form=form)
    actual = cauchy_force(rel_pos, rel_vel, b, gamma=gamma, form=form)
    assert actual.shape == (300, 2)
    _assert_vectors_close(actual, expected, scale)


def test_cauchy_force_random_cases_with_custom_k_rep0_match_reference():
    rel_pos, rel_vel, b = _random_scenes(seed=7, n=200)
    expected, scale = _reference_forces(
        rel_pos, rel_vel, b, gamma=0.34, form="gradient", k_rep0=55.5
    )
    actual = cauchy_force(rel_pos, rel_vel, b, k_rep0=55.5)
    _assert_vectors_close(actual, expected, scale)


def test_cauchy_potential_random_cases_match_reference():
    rel_pos, rel_vel, b = _random_scenes(seed=20240612, n=300)
    expected, scale = _reference_potentials(rel_pos, rel_vel, b)
    _assert_scalars_close(cauchy_potential(rel_pos, rel_vel, b), expected, scale)


def test_frame_angle_and_closing_cosine_random_cases_match_reference():
    rel_pos, rel_vel, _ = _random_scenes(seed=20240613, n=300)
    theta_ref = [ref.theta(*p, *v) for p, v in zip(rel_pos, rel_vel, strict=True)]
    xi_ref = [ref.xi(*p, *v) for p, v in zip(rel_pos, rel_vel, strict=True)]
    assert np.all(_angle_difference(relative_velocity_angle(rel_pos, rel_vel), theta_ref) < 1e-12)
    np.testing.assert_allclose(closing_cosine(rel_pos, rel_vel), xi_ref, rtol=0, atol=1e-12)


def test_adaptive_gains_random_cases_match_reference():
    rng = np.random.default_rng(20240614)
    xi = np.concatenate([rng.uniform(-1.0, 1.0, 300), [-1.0, -0.5, 0.0, 0.5, 1.0]])
    b = 10.0 ** rng.uniform(-3.0, 5.0, xi.size)
    k_rep, a = adaptive_gains(xi, b, k_rep0=42.0)
    k_ref = np.array([ref.k_rep(float(x), 42.0) for x in xi])
    a_ref = np.array(
        [ref.semi_major_axis(float(x), float(b_i)) for x, b_i in zip(xi, b, strict=True)]
    )
    # k_rep cancels toward xi = -1; its error is absolute, a fraction of 2 k_rep0.
    _assert_scalars_close(k_rep, k_ref, 2.0 * 42.0)
    _assert_scalars_close(a, a_ref, 0.0)


@EXAMPLES
@given(rel_pos=_vectors, rel_vel=_vectors, b=_semi_minor, gamma=_gammas, form=_forms)
def test_cauchy_force_generated_cases_match_reference(rel_pos, rel_vel, b, gamma, form):
    expected = ref.force(*rel_pos, *rel_vel, b, gamma=gamma, form=form)
    scale = ref.force_bound(*rel_pos, *rel_vel, b, gamma=gamma)
    actual = cauchy_force(rel_pos, rel_vel, b, gamma=gamma, form=form)
    _assert_vectors_close(actual, expected, scale)


@EXAMPLES
@given(rel_pos=_vectors, rel_vel=_vectors, b=_semi_minor)
def test_cauchy_potential_generated_cases_match_reference(rel_pos, rel_vel, b):
    expected = ref.potential(*rel_pos, *rel_vel, b)
    scale = ref.potential_bound(*rel_pos, *rel_vel, b)
    _assert_scalars_close(cauchy_potential(rel_pos, rel_vel, b), expected, scale)


@EXAMPLES
@given(
    xi=st.floats(-1.0, 1.0),
    b=st.floats(1e-3, 1e5),
    k_rep0=st.floats(1e-3, 1e3),
)
def test_adaptive_gains_generated_cases_match_reference(xi, b, k_rep0):
    k_rep, a = adaptive_gains(xi, b, k_rep0=k_rep0)
    _assert_scalars_close(k_rep, ref.k_rep(xi, k_rep0), 2.0 * k_rep0)
    _assert_scalars_close(a, ref.semi_major_axis(xi, b), 0.0)


DEGENERATE_SCENES = [
    pytest.param((-120.0, 40.0), (0.0, 0.0), id="zero-rel-vel"),
    pytest.param((5.0, 0.0), (-0.0, 0.0), id="zero-rel-vel-signed-zero"),
    pytest.param((0.0, 0.0), (15.0, -3.0), id="zero-rel-pos"),
    pytest.param((-0.0, 0.0), (15.0, 0.0), id="zero-rel-pos-signed-zero"),
    pytest.param((0.0, 0.0), (0.0, 0.0), id="both-zero"),
    pytest.param((-0.0, -0.0), (-0.0, -0.0), id="both-negative-zero"),
    pytest.param((-100.0, 0.0), (15.0, 0.0), id="head-on-along-x"),
    pytest.param((0.0, 250.0), (0.0, -20.0), id="head-on-along-y"),
    pytest.param((100.0, 0.0), (15.0, 0.0), id="flying-straight-away"),
    pytest.param((30.0, 0.0), (0.0, 15.0), id="abeam"),
    pytest.param((-60.0, -60.0), (20.0, 20.0), id="head-on-diagonal"),
]


@pytest.mark.parametrize(("rel_pos", "rel_vel"), DEGENERATE_SCENES)
@pytest.mark.parametrize("form", FORCE_FORMS)
@pytest.mark.parametrize("gamma", GAMMAS)
def test_cauchy_force_degenerate_cases_match_reference(rel_pos, rel_vel, form, gamma):
    b = 30.0
    expected = ref.force(*rel_pos, *rel_vel, b, gamma=gamma, form=form)
    scale = ref.force_bound(*rel_pos, *rel_vel, b, gamma=gamma)
    actual = cauchy_force(rel_pos, rel_vel, b, gamma=gamma, form=form)
    assert np.all(np.isfinite(actual))
    _assert_vectors_close(actual, expected, scale)


@pytest.mark.parametrize(("rel_pos", "rel_vel"), DEGENERATE_SCENES)
def test_cauchy_potential_and_frame_degenerate_cases_match_reference(rel_pos, rel_vel):
    b = 30.0
    expected = ref.potential(*rel_pos, *rel_vel, b)
    scale = ref.potential_bound(*rel_pos, *rel_vel, b)
    _assert_scalars_close(cauchy_potential(rel_pos, rel_vel, b), expected, scale)
    assert (
        _angle_difference(relative_velocity_angle(rel_pos, rel_vel), ref.theta(*rel_pos, *rel_vel))
        < 1e-12
    )
    assert abs(float(closing_cosine(rel_pos, rel_vel)) - ref.xi(*rel_pos, *rel_vel)) < 1e-12


# ------------------------------------------------------------------ always finite

_wide_position = st.one_of(st.just(0.0), st.just(-0.0), st.floats(-1e7, 1e7))
_wide_velocity = st.one_of(st.just(0.0), st.just(-0.0), st.floats(-1e4, 1e4))


@EXAMPLES
@given(
    rel_pos=st.tuples(_wide_position, _wide_position),
    rel_vel=st.tuples(_wide_velocity, _wide_velocity),
    b=st.floats(1e-3, 1e5),
    gamma=_gammas,
    form=_forms,
)
def test_cauchy_field_wide_finite_inputs_give_finite_bounded_outputs(
    rel_pos, rel_vel, b, gamma, form
):
    force = cauchy_force(rel_pos, rel_vel, b, gamma=gamma, form=form)
    potential = cauchy_potential(rel_pos, rel_vel, b)
    theta = relative_velocity_angle(rel_pos, rel_vel)
    xi = closing_cosine(rel_pos, rel_vel)
    assert force.shape == (2,)
    assert np.all(np.isfinite(force))
    assert np.isfinite(potential)
    assert 0.0 <= potential <= 2.0 * DEFAULT_K_REP0
    assert -math.pi <= theta <= math.pi
    assert -1.0 <= xi <= 1.0


EXTREME_COMPONENTS = (1e300, -1e300, 1e-300, 5e-324, -5e-324, 0.0, -0.0, 1.0, -37.5)
EXTREME_B = (5e-324, 1e-3, 1.0, 1e5, 1e300)


@pytest.mark.parametrize("form", FORCE_FORMS)
@pytest.mark.parametrize("gamma", GAMMAS)
def test_cauchy_field_extreme_inputs_give_finite_outputs_without_warnings(form, gamma):
    vectors = np.array(list(itertools.product(EXTREME_COMPONENTS, repeat=2)))
    rel_pos = vectors[:, None, None, :]
    rel_vel = vectors[None, :, None, :]
    b = np.array(EXTREME_B)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        force = cauchy_force(rel_pos, rel_vel, b, gamma=gamma, form=form)
        potential = cauchy_potential(rel_pos, rel_vel, b)
        theta = relative_velocity_angle(rel_pos, rel_vel)
        xi = closing_cosine(rel_pos, rel_vel)
    n = len(vectors)
    assert force.shape == (n, n, len(EXTREME_B), 2)
    assert potential.shape == (n, n, len(EXTREME_B))
    assert np.all(np.isfinite(force))
    assert np.all(np.isfinite(potential))
    assert np.all((potential >= 0.0) & (potential <= 2.0 * DEFAULT_K_REP0))
    assert np.all(np.isfinite(theta))
    assert np.all(np.abs(xi) <= 1.0)


# ---------------------------------------------------- finite-difference gradients


def _ellipse_samples(seed: int, n: int = 200):
    """Positions within a few b, random frames and gains."""
    rng = np.random.default_rng(seed)
    b = 10.0 ** rng.uniform(0.0, 2.0, n)
    rel_pos = rng.uniform(-5.0, 5.0, (n, 2)) * b[:, None]
    theta = rng.uniform(-np.pi, np.pi, n)
    xi = rng.uniform(-1.0, 1.0, n)
    a = b * (MAJOR_AXIS_OFFSET + xi)
    k_rep = rng.uniform(1.0, 60.0, n)
    return rel_pos, theta, a, b, k_rep


def _central_difference_gradient(function, rel_pos, step):
    """Central differences of ``function(rel_pos)`` over the trailing axis."""
    columns = []
    for axis in range(2):
        offset = np.zeros_like(rel_pos)
        offset[..., axis] = step
        columns.append((function(rel_pos + offset) - function(rel_pos - offset)) / (2.0 * step))
    return np.stack(columns, axis=-1)


def _ellipse_gradient_and_q(rel_pos, theta, a, b, k_rep):
    gradient = _central_difference_gradient(
        lambda p: ellipse_potential(p, theta, a, b, k_rep), rel_pos, 1e-5 * b
    )
    X = rel_pos[:, 0] * np.cos(theta) + rel_pos[:, 1] * np.sin(theta)
    Y = rel_pos[:, 0] * np.sin(theta) - rel_pos[:, 1] * np.cos(theta)
    q = (X / a) ** 2 + (Y / b) ** 2
    return gradient, q


def test_ellipse_force_gradient_form_with_unit_gamma_equals_minus_fd_gradient():
    rel_pos, theta, a, b, k_rep = _ellipse_samples(seed=11)
    gradient, _ = _ellipse_gradient_and_q(rel_pos, theta, a, b, k_rep)
    force = ellipse_force(rel_pos, theta, a, b, k_rep, gamma=1.0, form="gradient")
    _assert_vectors_close(force, -gradient, k_rep / b, rtol=1e-6, floor=1e-9)


@pytest.mark.parametrize("gamma", [0.34, 1.0 / 3.0, 0.1, 0.5, 2.0])
def test_ellipse_force_gradient_form_is_rescaled_fd_gradient_for_any_gamma(gamma):
    # -grad U = 2 k (1 + q)^-2 (grad q / 2) while the force is 2 k (1 + Gamma q)^-2 (grad q / 2),
    # so force = ((1 + q) / (1 + Gamma q))^2 (-grad U) with the frame and gains held fixed.
    rel_pos, theta, a, b, k_rep = _ellipse_samples(seed=12)
    gradient, q = _ellipse_gradient_and_q(rel_pos, theta, a, b, k_rep)
    factor = ((1.0 + q) / (1.0 + gamma * q)) ** 2
    force = ellipse_force(rel_pos, theta, a, b, k_rep, gamma=gamma, form="gradient")
    _assert_vectors_close(force, -factor[:, None] * gradient, k_rep / b, rtol=1e-6, floor=1e-9)


def test_ellipse_force_paper_form_x_term_is_plus_fd_gradient_with_unit_gamma():
    # The module docstring: the printed x term is +dU/dx (the gradient form's is -dU/dx).
    rel_pos, theta, a, b, k_rep = _ellipse_samples(seed=13)
    gradient, _ = _ellipse_gradient_and_q(rel_pos, theta, a, b, k_rep)
    force = ellipse_force(rel_pos, theta, a, b, k_rep, gamma=1.0, form="paper")
    np.testing.assert_allclose(
        force[:, 0], gradient[:, 0], rtol=1e-6, atol=1e-9 * np.max(k_rep / b)
    )


# ----------------------------------------------------------------------- symmetry


def _assert_force_close(actual, expected, scale):
    _assert_vectors_close(actual, expected, scale, rtol=1e-9, floor=FLOOR_FRACTION)


@EXAMPLES
@given(
    rel_pos=_vectors,
    rel_vel=_vectors,
    b=_semi_minor,
    gamma=_gammas,
    angle=_angles,
)
def test_cauchy_force_gradient_form_rotates_with_the_scene(rel_pos, rel_vel, b, gamma, angle):
    rotation = _rotation(angle)
    force = cauchy_force(rel_pos, rel_vel, b, gamma=gamma)
    rotated = cauchy_force(rotation @ rel_pos, rotation @ rel_vel, b, gamma=gamma)
    scale = ref.force_bound(*rel_pos, *rel_vel, b, gamma=gamma)
    _assert_force_close(rotated, rotation @ force, scale)


@EXAMPLES
@given(rel_pos=_vectors, rel_vel=_vectors, b=_semi_minor, gamma=_gammas, form=_forms)
def test_cauchy_force_mirrors_with_the_scene(rel_pos, rel_vel, b, gamma, form):
    # Both forms are equivariant under y -> -y (the paper form fails only for rotations).
    mirror = np.array([1.0, -1.0])
    force = cauchy_force(rel_pos, rel_vel, b, gamma=gamma, form=form)
    mirrored = cauchy_force(mirror * rel_pos, mirror * rel_vel, b, gamma=gamma, form=form)
    scale = ref.force_bound(*rel_pos, *rel_vel, b, gamma=gamma)
    _assert_force_close(mirrored, mirror * force, scale)


@EXAMPLES
@given(
    p_uav=st.tuples(st.floats(-1e3, 1e3), st.floats(-1e3, 1e3)),
    p_obs=st.tuples(st.floats(-1e3, 1e3), st.floats(-1e3, 1e3)),
    shift=st.tuples(st.floats(-1e4, 1e4), st.floats(-1e4, 1e4)),
    rel_vel=_vectors,
    b=st.floats(1.0, 1e3),
)
def test_cauchy_force_is_unchanged_by_translating_the_scene(p_uav, p_obs, shift, rel_vel, b):
    p_uav, p_obs, shift = np.array(p_uav), np.array(p_obs), np.array(shift)
    rel_pos = p_uav - p_obs
    assume(np.hypot(*rel_pos) >= 1.0)  # keep the rounding of the shift small against rel_pos
    force = cauchy_force(p_uav - p_obs, rel_vel, b)
    shifted = cauchy_force((p_uav + shift) - (p_obs + shift), rel_vel, b)
    scale = ref.force_bound(*map(float, rel_pos), *rel_vel, b)
    _assert_vectors_close(shifted, force, scale, rtol=1e-6, floor=1e-9)


def test_cauchy_force_paper_form_is_not_rotation_equivariant():
    # A UAV east of a static obstacle flying north, and the same scene turned by 90 deg.
    rel_pos, rel_vel, b = np.array([30.0, 0.0]), np.array([0.0, 15.0]), 30.0
    rotation = _rotation(math.pi / 2.0)
    force = cauchy_force(rel_pos, rel_vel, b, form="paper")
    rotated = cauchy_force(rotation @ rel_pos, rotation @ rel_vel, b, form="paper")
    size = np.linalg.norm(force)
    assert size > 1.0
    # The turned scene's force is the turned force reversed: the difference is 2 |F|.
    assert np.linalg.norm(rotated - rotation @ force) > 1.9 * size
    # In one scene the paper form pushes the UAV toward the obstacle, in the other away.
    assert np.dot(force, rel_pos) < 0.0 < np.dot(rotated, rotation @ rel_pos)
    # The gradient form, on the same two scenes, is equivariant.
    gradient = cauchy_force(rel_pos, rel_vel, b)
    np.testing.assert_allclose(
        cauchy_force(rotation @ rel_pos, rotation @ rel_vel, b), rotation @ gradient, atol=1e-12
    )


# --------------------------------------------------------------------- properties


@EXAMPLES
@given(rel_pos=_vectors, rel_vel=_vectors, b=_semi_minor, gamma=_gammas)
def test_cauchy_force_gradient_form_never_pulls_toward_obstacle(rel_pos, rel_vel, b, gamma):
    force = cauchy_force(rel_pos, rel_vel, b, gamma=gamma)
    projection = float(np.dot(force, rel_pos))
    assert projection >= -1e-12 * np.linalg.norm(force) * np.hypot(*rel_pos)


def test_cauchy_force_gradient_form_points_away_on_random_scenes():
    rel_pos, rel_vel, b = _random_scenes(seed=99, n=2000)
    force = cauchy_force(rel_pos, rel_vel, b)
    projection = np.sum(force * rel_pos, axis=-1)
    limit = 1e-12 * np.linalg.norm(force, axis=-1) * np.linalg.norm(rel_pos, axis=-1)
    assert np.all(projection >= -limit)
    assert np.mean(projection > 0.0) > 0.99


@pytest.mark.parametrize("side", [1.0, -1.0])
@pytest.mark.parametrize(
    ("gamma", "peak_over_b"),
    [(1.0 / 3.0, 1.0), (0.34, 1.0 / math.sqrt(1.02)), (1.0, 1.0 / math.sqrt(3.0))],
)
def test_cauchy_force_on_minor_axis_peaks_at_b_over_sqrt_three_gamma(side, gamma, peak_over_b):
    # |F| = 2 k (r / b^2) / (1 + Gamma r^2 / b^2)^2 on the minor axis, maximal at
    # r = b / sqrt(3 Gamma): exactly b for Gamma = 1/3.
    b = 30.0
    distance = np.linspace(0.01 * b, 5.0 * b, 49_901)  # spacing 0.003 m
    rel_pos = np.stack([np.zeros_like(distance), side * distance], axis=-1)
    force = cauchy_force(rel_pos, [15.0, 0.0], b, gamma=gamma)
    magnitude = np.linalg.norm(force, axis=-1)
    spacing = distance[1] - distance[0]
    assert abs(distance[np.argmax(magnitude)] - peak_over_b * b) <= spacing
    # and the force there is purely lateral, away from the obstacle
    assert np.all(np.abs(force[:, 0]) <= 1e-12 * magnitude)
    assert np.all(side * force[:, 1] > 0.0)


def test_adaptive_gains_k_rep_spans_zero_to_twice_k_rep0():
    k_rep0 = 30.0
    xi = np.linspace(-1.0, 1.0, 2001)
    k_rep, _ = adaptive_gains(xi, 10.0, k_rep0=k_rep0)
    assert float(k_rep[0]) == pytest.approx(0.0, abs=1e-12)
    assert float(k_rep[1000]) == pytest.approx(k_rep0, rel=1e-15)
    assert float(k_rep[-1]) == pytest.approx(2.0 * k_rep0, rel=1e-15)
    assert np.all(np.diff(k_rep) > 0.0)
    assert np.all((k_rep >= 0.0) & (k_rep <= 2.0 * k_rep0))


@EXAMPLES
@given(xi=st.floats(-1e6, 1e6), k_rep0=st.floats(1e-3, 1e3))
def test_adaptive_gains_k_rep_stays_within_zero_and_twice_k_rep0(xi, k_rep0):
    k_rep, a = adaptive_gains(xi, 30.0, k_rep0=k_rep0)
    assert 0.0 <= k_rep <= 2.0 * k_rep0
    assert a > 0.0


@pytest.mark.parametrize("xi", [-1.0, -0.3, 0.0, 0.25, 1.0])
@pytest.mark.parametrize("b", [1e-3, 0.5, 30.0, 1e5])
def test_adaptive_gains_semi_major_axis_is_b_times_offset_plus_xi(xi, b):
    _, a = adaptive_gains(xi, b)
    assert float(a) == pytest.approx(b * (1.734 + xi), rel=1e-15)


def test_cauchy_field_broadcasts_over_leading_axes_like_a_loop():
    rng = np.random.default_rng(5)
    rel_pos = rng.normal(0.0, 80.0, (3, 4, 2))
    rel_vel = rng.normal(0.0, 15.0, (3, 4, 2))
    rel_vel[0, 0] = 0.0  # a degenerate entry among the rest
    rel_pos[1, 2] = 0.0
    b = np.array([5.0, 20.0, 30.0, 100.0])
    for form in FORCE_FORMS:
        force = cauchy_force(rel_pos, rel_vel, b, form=form)
        assert force.shape == (3, 4, 2)
        for i, j in itertools.product(range(3), range(4)):
            single = cauchy_force(rel_pos[i, j], rel_vel[i, j], b[j], form=form)
            np.testing.assert_allclose(force[i, j], single, rtol=1e-14, atol=1e-300)
    potential = cauchy_potential(rel_pos, rel_vel, b)
    assert potential.shape == (3, 4)
    for i, j in itertools.product(range(3), range(4)):
        single = cauchy_potential(rel_pos[i, j], rel_vel[i, j], b[j])
        assert potential[i, j] == pytest.approx(float(single), rel=1e-14)


def test_cauchy_force_broadcasts_one_velocity_over_many_positions():
    rel_pos = np.array([[-100.0, 0.0], [0.0, 50.0], [30.0, -30.0]])
    together = cauchy_force(rel_pos, [15.0, 0.0], 30.0)
    one_by_one = np.array([cauchy_force(p, [15.0, 0.0], 30.0) for p in rel_pos])
    np.testing.assert_allclose(together, one_by_one, rtol=1e-14)


@pytest.mark.parametrize("b", [0.0, -0.0, -1.0, math.nan, math.inf, -math.inf, [30.0, 0.0]])
def test_cauchy_functions_reject_invalid_semi_minor_axis(b):
    with pytest.raises(ValueError, match="b"):
        cauchy_force([10.0, 0.0], [1.0, 0.0], b)
    with pytest.raises(ValueError, match="b"):
        cauchy_potential([10.0, 0.0], [1.0, 0.0], b)
    with pytest.raises(ValueError, match="b"):
        adaptive_gains(0.5, b)


@pytest.mark.parametrize("form", ["Gradient", "printed", "", "grad"])
def test_cauchy_force_rejects_unknown_form(form):
    with pytest.raises(ValueError, match="form"):
        cauchy_force([10.0, 0.0], [1.0, 0.0], 30.0, form=form)
    with pytest.raises(ValueError, match="form"):
        ellipse_force([10.0, 0.0], 0.0, 50.0, 30.0, 30.0, form=form)


@pytest.mark.parametrize("bad", [5.0, [1.0, 2.0, 3.0], [[1.0], [2.0]], np.zeros((2, 3))])
def test_cauchy_functions_reject_trailing_axis_not_two(bad):
    good = [1.0, 2.0]
    for call in (
        lambda: cauchy_force(bad, good, 30.0),
        lambda: cauchy_force(good, bad, 30.0),
        lambda: cauchy_potential(bad, good, 30.0),
        lambda: cauchy_potential(good, bad, 30.0),
        lambda: relative_velocity_angle(bad, good),
        lambda: closing_cosine(good, bad),
        lambda: ellipse_force(bad, 0.0, 50.0, 30.0, 30.0),
        lambda: ellipse_potential(bad, 0.0, 50.0, 30.0, 30.0),
    ):
        with pytest.raises(ValueError, match="trailing axis"):
            call()


def test_closing_cosine_is_plus_one_head_on_and_minus_one_flying_away():
    assert float(closing_cosine([-100.0, 0.0], [15.0, 0.0])) == pytest.approx(1.0)
    assert float(closing_cosine([100.0, 0.0], [15.0, 0.0])) == pytest.approx(-1.0)
    assert float(closing_cosine([0.0, 100.0], [15.0, 0.0])) == pytest.approx(0.0, abs=1e-15)


# -------------------------------------------------------------------- degenerate


@pytest.mark.parametrize("bearing", np.linspace(-np.pi, np.pi, 13))
@pytest.mark.parametrize("gamma", GAMMAS)
def test_cauchy_force_with_zero_relative_velocity_points_straight_away(bearing, gamma):
    rel_pos = 45.0 * np.array([math.cos(bearing), math.sin(bearing)])
    force = cauchy_force(rel_pos, [0.0, 0.0], 30.0, gamma=gamma)
    assert np.all(np.isfinite(force))
    size = np.linalg.norm(force)
    assert size > 0.0
    np.testing.assert_allclose(force / size, rel_pos / 45.0, atol=1e-12)
    # xi = 0: neutral gains, the major axis a = 1.734 b along the line of centres
    a = MAJOR_AXIS_OFFSET * 30.0
    expected = 2.0 * DEFAULT_K_REP0 * (45.0 / a**2) / (1.0 + gamma * (45.0 / a) ** 2) ** 2
    assert size == pytest.approx(expected, rel=1e-12)
    assert float(cauchy_potential(rel_pos, [0.0, 0.0], 30.0)) == pytest.approx(
        DEFAULT_K_REP0 / (1.0 + (45.0 / a) ** 2), rel=1e-12
    )


@pytest.mark.parametrize("bearing", np.linspace(-np.pi, np.pi, 13))
def test_cauchy_force_paper_form_with_zero_relative_velocity_lies_on_line_of_centres(bearing):
    rel_pos = 45.0 * np.array([math.cos(bearing), math.sin(bearing)])
    force = cauchy_force(rel_pos, [0.0, 0.0], 30.0, form="paper")
    assert np.all(np.isfinite(force))
    cross = force[0] * rel_pos[1] - force[1] * rel_pos[0]
    assert abs(cross) <= 1e-12 * np.linalg.norm(force) * 45.0
    assert np.linalg.norm(force) > 0.0


@pytest.mark.parametrize("rel_vel", [(0.0, 0.0), (15.0, 0.0), (-3.0, 7.0), (-0.0, -0.0)])
@pytest.mark.parametrize("form", FORCE_FORMS)
@pytest.mark.parametrize("k_rep0", [30.0, 12.5])
def test_cauchy_field_at_coincident_bodies_is_zero_force_and_peak_potential(rel_vel, form, k_rep0):
    for rel_pos in ([0.0, 0.0], [-0.0, 0.0], [-0.0, -0.0]):
        force = cauchy_force(rel_pos, rel_vel, 30.0, form=form, k_rep0=k_rep0)
        np.testing.assert_array_equal(force, [0.0, 0.0])
        assert float(cauchy_potential(rel_pos, rel_vel, 30.0, k_rep0=k_rep0)) == k_rep0
        assert float(closing_cosine(rel_pos, rel_vel)) == 0.0


def test_cauchy_frame_with_both_vectors_zero_has_zero_angle():
    assert float(relative_velocity_angle([0.0, 0.0], [0.0, 0.0])) == 0.0
    assert float(relative_velocity_angle([-0.0, -0.0], [-0.0, -0.0])) == 0.0
    assert float(closing_cosine([0.0, 0.0], [0.0, 0.0])) == 0.0


@pytest.mark.parametrize("form", FORCE_FORMS)
def test_cauchy_force_exact_head_on_along_axis_has_no_lateral_component(form):
    force = cauchy_force([-100.0, 0.0], [15.0, 0.0], 30.0, form=form)
    assert force[1] == 0.0
    assert force[0] != 0.0
    force = cauchy_force([0.0, 100.0], [0.0, -15.0], 30.0, form=form)
    assert abs(force[0]) <= 1e-15 * abs(force[1])
    assert force[1] != 0.0


@pytest.mark.parametrize("course", np.linspace(-np.pi, np.pi, 17))
@pytest.mark.parametrize("form", FORCE_FORMS)
def test_cauchy_force_head_on_in_any_direction_has_no_lateral_component(course, form):
    direction = np.array([math.cos(course), math.sin(course)])
    lateral = np.array([-direction[1], direction[0]])
    for distance in (10.0, 30.0, 90.0, 400.0):
        force = cauchy_force(-distance * direction, 20.0 * direction, 30.0, form=form)
        size = np.linalg.norm(force)
        assert size > 0.0
        assert abs(np.dot(force, lateral)) <= 1e-12 * size
        if form == "gradient":  # straight back, away from the obstacle
            assert np.dot(force, direction) < 0.0
