"""The compiled backend against the numpy library: each compiled twin held equal to it.

- the field kernels (:mod:`wingfield.kernels.field`) and the scalar pair
  (:mod:`wingfield.kernels.pair`) against :func:`wingfield.fields.cauchy_force` and
  :meth:`wingfield.guidance.CauchyRepulsion.force`;
- the compiled law (:mod:`wingfield.kernels.law`) against
  :class:`wingfield.guidance.PotentialFieldLaw`, the compiled autopilot against
  :class:`wingfield.models.HeadingAutopilot`, the compiled model step against
  :meth:`wingfield.models.CoordinatedTurn.integrate`, the onboard call against the law
  and the autopilot together;
- the compiled engine (:class:`wingfield.sim.compiled.CompiledFlight`) against the numpy
  engine (:class:`wingfield.sim.NumpyFlight`), its metrics against
  :class:`wingfield.metrics.RunningMetrics`, and its search modes against each other.

Tolerances. The kernels evaluate the same formulas in the same order on scalars; they
differ from numpy only by rounding (frame trigonometry from the velocity instead of
``cos(atan2(...))``, ``sqrt`` instead of ``hypot``, a polynomial ``sin(pi xi / 2)``,
reordered sums over bodies, polynomial sin/cos/tan in the model step). Field values
agree to 1e-12 relative. One step from the same state agrees to 1e-9 m (measured:
about 1e-13 m), and whole flights of a few agents to 1e-9 m (measured: 1e-12 m).

Whole flights of dense crowds are not compared to 1e-9 m, on purpose: the law has
thresholds (the edges of the head-on band, the bank limit, the course wrap at half a
turn), and where many UAVs converge the flight is chaotic, so ulp-level differences
grow (measured: 1e-13 m becomes 1e-10 m after 14 s in a 12-UAV crowd, and a different
side of a threshold later). For those the tests restart every step from the numpy
flight's state and compare that one step, which checks the same arithmetic without the
chaos.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
import pytest

from wingfield.fields.cauchy import cauchy_force
from wingfield.geometry import GRAVITY, closest_approach, entry_fraction, wrap_angle
from wingfield.guidance import (
    Attraction,
    CauchyRepulsion,
    ForceDirection,
    Observation,
    PotentialFieldLaw,
    TurnConfidence,
    build_law,
    course_command,
    right_of_way_position,
)
from wingfield.io import load_scenario
from wingfield.metrics import RunningMetrics, scenario_metrics
from wingfield.models import CoordinatedTurn, FixedWingState, HeadingAutopilot, build_vehicle
from wingfield.models.fixed_wing import roll_transition
from wingfield.sim import (
    AgentSpec,
    EngineError,
    NumpyFlight,
    ObstacleSpec,
    Scenario,
    World,
    simulate,
)
from wingfield.sim.scenario import default_goal_radius

numba = pytest.importorskip("numba")
arithmetic = pytest.importorskip("wingfield.kernels.arithmetic")
kernel_field = pytest.importorskip("wingfield.kernels.field")
kernel_pair = pytest.importorskip("wingfield.kernels.pair")
kernel_law = pytest.importorskip("wingfield.kernels.law")
kernel_autopilot = pytest.importorskip("wingfield.kernels.autopilot")
kernel_vehicle = pytest.importorskip("wingfield.kernels.vehicle")
kernel_onboard = pytest.importorskip("wingfield.kernels.onboard")
kernel_step = pytest.importorskip("wingfield.kernels.step")
separation = pytest.importorskip("wingfield.kernels.separation")
compiled = pytest.importorskip("wingfield.sim.compiled")
CompiledFlight = compiled.CompiledFlight
SearchMode = kernel_step.SearchMode

TRAJECTORY_TOLERANCE = 1e-9  # [m]


# ------------------------------------------------------------------------ field kernels


def _random_pairs(rng: np.random.Generator, count: int) -> tuple[np.ndarray, ...]:
    rel_pos = rng.normal(0.0, 80.0, (count, 2))
    rel_vel = rng.normal(0.0, 15.0, (count, 2))
    b = rng.uniform(5.0, 120.0, count)
    # degenerate geometry: relative velocity zero, coincident, both, far away
    rel_vel[:5] = 0.0
    rel_pos[5:10] = 0.0
    rel_pos[10], rel_vel[10] = 0.0, 0.0
    rel_pos[11] = [1e200, -3e199]
    rel_pos[12] = [-1e-300, 0.0]
    return rel_pos, rel_vel, b


@pytest.mark.parametrize("form", ["gradient", "paper"])
def test_cauchy_force_kernel_equals_numpy_to_1e9(form: str) -> None:
    rel_pos, rel_vel, b = _random_pairs(np.random.default_rng(4), 4000)
    expected = cauchy_force(rel_pos, rel_vel, b, form=form)  # type: ignore[arg-type]
    got = kernel_field.cauchy_force_kernel(rel_pos, rel_vel, b, form=form)
    assert np.all(np.isfinite(got))
    scale = np.maximum(1.0, np.abs(expected))
    assert np.max(np.abs(got - expected) / scale) < 1e-9


def test_cauchy_force_kernel_broadcasts_like_numpy() -> None:
    rel_pos = np.random.default_rng(5).normal(0.0, 50.0, (3, 4, 2))
    expected = cauchy_force(rel_pos, [15.0, 0.0], 30.0, k_rep0=20.0, gamma=0.5)
    got = kernel_field.cauchy_force_kernel(rel_pos, [15.0, 0.0], 30.0, k_rep0=20.0, gamma=0.5)
    assert got.shape == (3, 4, 2)
    np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("bad", [0.0, -1.0, math.nan, math.inf])
def test_kernels_reject_bad_semi_minor_axis(bad: float) -> None:
    with pytest.raises(ValueError, match="semi-minor axis"):
        kernel_field.cauchy_force_kernel([1.0, 0.0], [1.0, 0.0], bad)
    with pytest.raises(ValueError, match="semi-minor axis"):
        kernel_field.all_pairs_force(np.zeros((3, 2)), np.zeros((3, 2)), bad)


def test_kernels_reject_unknown_form() -> None:
    with pytest.raises(ValueError, match="form"):
        kernel_field.cauchy_force_kernel([1.0, 0.0], [1.0, 0.0], 30.0, form="other")


def _guidance_repulsion(
    position: np.ndarray, velocity: np.ndarray, radius: np.ndarray, repulsion: CauchyRepulsion
) -> np.ndarray:
    n = position.shape[-2]
    rel_pos = position[..., :, None, :] - position[..., None, :, :]
    rel_vel = velocity[..., :, None, :] - velocity[..., None, :, :]
    b = np.broadcast_to(radius[..., None, :], rel_pos.shape[:-1])
    mask = np.broadcast_to(~np.eye(n, dtype=bool), rel_pos.shape[:-1])
    return repulsion.force(rel_pos, rel_vel, b, mask)


@pytest.mark.parametrize("tie_break", [False, True])
def test_all_pairs_force_equals_the_guidance_repulsion(tie_break: bool) -> None:
    rng = np.random.default_rng(6)
    position = rng.uniform(-300.0, 300.0, (3, 40, 2))
    velocity = rng.normal(0.0, 15.0, (3, 40, 2))
    radius = rng.uniform(10.0, 90.0, (3, 40))
    # an exactly head-on pair and a coincident pair inside the batch
    position[0, 1] = position[0, 0] + [200.0, 0.0]
    velocity[0, 0], velocity[0, 1] = [15.0, 0.0], [-15.0, 0.0]
    position[1, 3] = position[1, 2]
    # all_pairs_force is the field with the tie-break and the scaling, not the near boost
    repulsion = CauchyRepulsion(head_on_tie_break=tie_break, near_boost=0.0)
    expected = _guidance_repulsion(position, velocity, radius, repulsion)
    got = kernel_field.all_pairs_force(
        position,
        velocity,
        radius,
        tie_break_band=repulsion.band,
        reference_radius=repulsion.reference_radius,
    )
    np.testing.assert_allclose(got, expected, rtol=1e-10, atol=1e-12)
    single = kernel_field.all_pairs_force(position[2], velocity[2], radius[2])
    plain = cauchy_force(
        position[2][:, None] - position[2][None], velocity[2][:, None] - velocity[2][None],
        radius[2][None, :],
    ).sum(axis=1)  # fmt: skip
    np.testing.assert_allclose(single, plain, rtol=1e-10, atol=1e-12)


def test_cauchy_force_kernel_over_wide_magnitudes() -> None:
    # distances from micrometres to 1e5 km, speeds from 1e-8 to 1e6 m/s, b from 1 cm to 10 km
    rng = np.random.default_rng(12)
    count = 20000
    rel_pos = rng.normal(0.0, 1.0, (count, 2)) * 10.0 ** rng.uniform(-6.0, 8.0, (count, 1))
    rel_vel = rng.normal(0.0, 1.0, (count, 2)) * 10.0 ** rng.uniform(-8.0, 6.0, (count, 1))
    b = 10.0 ** rng.uniform(-2.0, 4.0, count)
    for form in ("gradient", "paper"):
        expected = cauchy_force(rel_pos, rel_vel, b, form=form)  # type: ignore[arg-type]
        got = kernel_field.cauchy_force_kernel(rel_pos, rel_vel, b, form=form)
        assert np.all(np.isfinite(got))
        assert np.max(np.abs(got - expected) / np.maximum(1.0, np.abs(expected))) < 1e-9


def test_cauchy_force_kernel_degenerate_cases_exactly() -> None:
    rel_pos = np.array([[0.0, 0.0], [0.0, 0.0], [40.0, -30.0], [-50.0, 0.0], [3e200, 1e200]])
    rel_vel = np.array([[0.0, 0.0], [12.0, -5.0], [0.0, 0.0], [-15.0, 0.0], [15.0, 0.0]])
    got = kernel_field.cauchy_force_kernel(rel_pos, rel_vel, 30.0)
    # both zero and coincident: exactly zero; far away: zero, as the numpy field
    assert np.all(got[[0, 1, 4]] == 0.0)
    # rel_vel = 0: straight away from the body (along rel_pos), with xi = 0 (k_rep = k_rep0)
    expected = cauchy_force(rel_pos[2], rel_vel[2], 30.0)
    np.testing.assert_allclose(got[2], expected, rtol=1e-13)
    assert abs(got[2, 0] * rel_pos[2, 1] - got[2, 1] * rel_pos[2, 0]) < 1e-12
    assert got[2] @ rel_pos[2] > 0.0
    # flying straight away (xi = -1): k_rep = 0 up to the polynomial's rounding
    assert np.max(np.abs(got[3])) < 1e-13


def _degenerate_swarm() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(13)
    position = rng.uniform(-200.0, 200.0, (12, 2))
    velocity = rng.normal(0.0, 15.0, (12, 2))
    radius = rng.uniform(10.0, 90.0, 12)
    position[1], velocity[1] = position[0], velocity[0]  # a duplicate: both zero
    position[2] = position[0]  # coincident, different velocity
    velocity[3] = velocity[0]  # same velocity: rel_vel = 0
    position[4] = [3e200, -1e200]  # far away: overflow
    position[5] = position[6] + 80.0 * velocity[6] / np.linalg.norm(velocity[6])
    velocity[5] = 2.0 * velocity[6]  # 5 flies straight away from 6 (xi = -1)
    return position, velocity, radius


@pytest.mark.parametrize("form", ["gradient", "paper"])
@pytest.mark.parametrize("tie_break", [False, True])
def test_all_pairs_force_degenerate_swarm(form: str, tie_break: bool) -> None:
    position, velocity, radius = _degenerate_swarm()
    repulsion = CauchyRepulsion(head_on_tie_break=tie_break, form=form, near_boost=0.0)
    expected = _guidance_repulsion(position, velocity, radius, repulsion)
    got = kernel_field.all_pairs_force(
        position,
        velocity,
        radius,
        form=form,
        tie_break_band=repulsion.band,
        reference_radius=repulsion.reference_radius,
    )
    assert np.all(np.isfinite(got))
    assert np.max(np.abs(got - expected) / np.maximum(1.0, np.abs(expected))) < 1e-9
    assert np.all(got[4] == 0.0)  # nothing reaches the far body
    # a duplicate body adds exactly nothing to its twin's sum
    twins = kernel_field.all_pairs_force(position[:2], velocity[:2], radius[:2], form=form)
    assert np.all(twins == 0.0)


@pytest.mark.parametrize(("gamma", "smallest_b"), [(0.0, 10.0), (1e-12, 10.0), (0.34, 2.5e-308)])
def test_all_pairs_force_with_extreme_parameters(gamma: float, smallest_b: float) -> None:
    # gamma near 0 (the field grows with distance), or a body of b = 2.5e-308 m with
    # another as far from it (its force overflows, as in the numpy field): the loop that
    # checks every pair for overflow; the results are the numpy field's
    position, velocity, radius = _degenerate_swarm()
    position[4] = [900.0, -400.0]
    radius[7] = smallest_b
    position[7], position[8] = [0.0, 0.0], [smallest_b, 0.0]
    expected = cauchy_force(
        position[:, None] - position[None], velocity[:, None] - velocity[None],
        radius[None, :], gamma=gamma,
    ).sum(axis=1)  # fmt: skip
    got = kernel_field.all_pairs_force(position, velocity, radius, gamma=gamma)
    assert np.all(np.isfinite(got))
    assert np.max(np.abs(got - expected) / np.maximum(1.0, np.abs(expected))) < 1e-9


def test_compute_bound_probe_returns_a_finite_checksum() -> None:
    first = kernel_field.compute_bound_probe(20, 30)
    assert math.isfinite(first) and first != 0.0
    assert kernel_field.compute_bound_probe(20, 30) == first


# ---------------------------------------------------------------------------- arithmetic


def test_closing_sine_is_within_1e15_of_the_sine_plain_and_fused() -> None:
    xi = np.linspace(-1.0, 1.0, 20001)
    for fused in (False, True):
        got = np.array([arithmetic.closing_sine(value, fused) for value in xi])
        assert np.max(np.abs(got - np.sin(0.5 * np.pi * xi))) < 1e-15
        assert got[0] == -got[-1]
    assert arithmetic.closing_sine(0.0) == 0.0
    # the Taylor polynomial of the model step: as close
    taylor = np.array([arithmetic.half_pi_sine(value) for value in xi[::10]])
    assert np.max(np.abs(taylor - np.sin(0.5 * np.pi * xi[::10]))) < 1e-15


def test_model_step_polynomials_hold_on_their_intervals() -> None:
    # sin, cos and sinc within half a sub-step's turn (0.5 rad), tan within 1.3 rad of bank
    half_turn = np.linspace(-0.5, 0.5, 2001)
    values = np.array([arithmetic.small_sin_cos_sinc(value) for value in half_turn])
    assert np.max(np.abs(values[:, 0] - np.sin(half_turn))) < 1e-16
    assert np.max(np.abs(values[:, 1] - np.cos(half_turn))) < 2e-16
    nonzero = half_turn[half_turn != 0.0]
    sinc = values[half_turn != 0.0, 2]
    assert np.max(np.abs(sinc - np.sin(nonzero) / nonzero)) < 3e-16
    assert tuple(values[half_turn == 0.0][0]) == (0.0, 1.0, 1.0)
    bank = np.linspace(-1.3, 1.3, 2001)
    tangent = np.array([arithmetic.bank_tangent(value) for value in bank])
    assert np.max(np.abs(tangent - np.tan(bank)) / np.maximum(1.0, np.abs(np.tan(bank)))) < 1e-14


def test_wrap_scalar_wraps_bit_for_bit_as_wrap_angle() -> None:
    rng = np.random.default_rng(14)
    angles = np.concatenate(
        (
            rng.uniform(-40.0, 40.0, 500),
            rng.uniform(-4.0, 4.0, 500),
            [math.pi, -math.pi, np.nextafter(math.pi, 0.0), 3.0 * math.pi, -3.0 * math.pi],
            [1e6, -1e6, 0.0, -0.0],
        )
    )
    got = np.array([arithmetic.wrap_scalar(value) for value in angles])
    np.testing.assert_array_equal(got, wrap_angle(angles))
    assert np.all((got >= -math.pi) & (got < math.pi))


def test_vector_length_is_hypot_without_underflow_or_overflow() -> None:
    rng = np.random.default_rng(15)
    x, y = rng.normal(0.0, 1.0, (2, 300)) * 10.0 ** rng.uniform(-200.0, 200.0, (2, 300))
    got = np.array([arithmetic.vector_length(a, b) for a, b in zip(x, y, strict=True)])
    expected = np.hypot(x, y)
    assert np.all(np.isfinite(got)) and np.all(got > 0.0)
    assert np.max(np.abs(got - expected) / expected) < 4e-16
    assert arithmetic.vector_length(0.0, 0.0) == 0.0
    assert arithmetic.vector_length(3e300, 4e300) == np.hypot(3e300, 4e300)
    assert arithmetic.finite_or_zero(math.inf) == 0.0
    assert arithmetic.finite_or_zero(math.nan) == 0.0
    assert arithmetic.finite_or_zero(-2.5) == -2.5
    assert [arithmetic.sign(value) for value in (-3.0, 0.0, 2.0)] == [-1.0, 0.0, 1.0]


# ----------------------------------------------------------------------------- the pair


def _pair_of(repulsion: CauchyRepulsion) -> Any:
    """The guided pair's constants of a repulsion stage, as the docstring defines them."""
    reach_squared = repulsion.near_reach * repulsion.near_reach
    return kernel_pair.PairParameters(
        repulsion.k_rep0,
        repulsion.gamma,
        repulsion.form == "gradient",
        repulsion.band,
        repulsion.reference_radius,
        repulsion.near_boost,
        reach_squared,
        repulsion.near_boost / (reach_squared - 1.0),
    )


def _pair_samples(seed: int, count: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Random pairs (many within the near boost's reach), the degenerate ones, and pairs
    closing head-on inside and just outside the tie-break band."""
    rel_pos, rel_vel, b = _random_pairs(np.random.default_rng(seed), count)
    rng = np.random.default_rng(seed + 1)
    closing = slice(20, 40)
    distance = rng.uniform(40.0, 400.0, 20)
    offset = rng.uniform(-0.2, 0.2, 20) * b[closing]
    rel_pos[closing] = np.stack((-distance, offset), axis=1)
    rel_vel[closing] = np.stack((rng.uniform(5.0, 40.0, 20), np.zeros(20)), axis=1)
    rel_pos[40] = [-200.0, 0.0]  # exactly head-on
    rel_vel[40] = [30.0, 0.0]
    return rel_pos, rel_vel, b


#: Repulsion stages the pair is held equal to the numpy repulsion under.
REPULSIONS = {
    "default": {},
    "paper": {"form": "paper"},
    "no-tie-break": {"head_on_tie_break": False},
    "no-near-boost": {"near_boost": 0.0},
    "wide-boost": {"near_boost": 8.0, "near_reach": 4.0},
    "no-reference-radius": {"reference_radius": 0.0},
    "strong-wide-band": {"k_rep0": 45.0, "gamma": 0.5, "tie_break_band": 0.3},
}


def test_cauchy_pair_equals_the_numpy_field_degenerate_cases_included() -> None:
    rel_pos, rel_vel, b = _pair_samples(30, 400)
    for form in ("gradient", "paper"):
        expected = cauchy_force(rel_pos, rel_vel, b, k_rep0=25.0, gamma=0.4, form=form)  # type: ignore[arg-type]
        got = np.array(
            [
                kernel_pair.cauchy_pair(*p, *v, radius, 25.0, 0.4, form == "gradient")
                for p, v, radius in zip(rel_pos, rel_vel, b, strict=True)
            ]
        )
        assert np.max(np.abs(got - expected) / np.maximum(1.0, np.abs(expected))) < 1e-12
        # coincident (with or without relative velocity) and far away: exactly zero
        assert np.all(got[5:12] == 0.0)


@pytest.mark.filterwarnings("ignore:overflow encountered:RuntimeWarning")
@pytest.mark.parametrize("variant", sorted(REPULSIONS))
def test_guided_pair_equals_the_numpy_repulsion_of_one_body(variant: str) -> None:
    repulsion = CauchyRepulsion(**REPULSIONS[variant])
    parameters = _pair_of(repulsion)
    rel_pos, rel_vel, b = _pair_samples(31, 300)
    count = b.size
    expected = repulsion.force(
        rel_pos[:, None, :], rel_vel[:, None, :], b[:, None], np.ones((count, 1), dtype=bool)
    )
    for fused in (False, True):
        got = np.array(
            [
                kernel_pair.guided_pair(*p, *v, radius, parameters, fused)
                for p, v, radius in zip(rel_pos, rel_vel, b, strict=True)
            ]
        )
        assert np.all(np.isfinite(got))
        assert np.max(np.abs(got - expected) / np.maximum(1.0, np.abs(expected))) < 1e-12
        assert np.all(got[5:12] == 0.0)
    # the samples meet the tie-break, the boost and the scaling, where each is on

    def changed(**changes: float) -> bool:
        other = parameters._replace(**changes)
        return any(
            kernel_pair.guided_pair(*p, *v, radius, parameters)
            != kernel_pair.guided_pair(*p, *v, radius, other)
            for p, v, radius in zip(rel_pos, rel_vel, b, strict=True)
        )

    assert changed(band=0.0) is (repulsion.band > 0.0)
    assert changed(near_boost=0.0, near_slope=0.0) is (repulsion.near_boost > 0.0)
    assert changed(reference_radius=0.0) is (repulsion.reference_radius > 0.0)


def test_guided_pair_is_odd_and_zero_for_a_body_and_itself() -> None:
    parameters = _pair_of(CauchyRepulsion(near_boost=6.0, tie_break_band=0.2))
    rel_pos, rel_vel, b = _pair_samples(32, 200)
    for p, v, radius in zip(rel_pos, rel_vel, b, strict=True):
        forward = kernel_pair.guided_pair(*p, *v, radius, parameters)
        backward = kernel_pair.guided_pair(*(-p), *(-v), radius, parameters)
        assert backward == (-forward[0], -forward[1])
    assert kernel_pair.guided_pair(0.0, 0.0, 0.0, 0.0, 30.0, parameters) == (0.0, 0.0)


def test_tie_break_position_equals_the_right_of_way_position() -> None:
    rel_pos, rel_vel, b = _pair_samples(33, 200)
    band = 0.15
    expected = right_of_way_position(rel_pos, rel_vel, b, band)
    got = np.array(
        [
            kernel_pair.tie_break_position(*p, *v, band * radius)
            for p, v, radius in zip(rel_pos, rel_vel, b, strict=True)
        ]
    )
    finite = np.all(np.abs(rel_pos) < 1e100, axis=1)
    np.testing.assert_allclose(got[finite], expected[finite], rtol=0.0, atol=1e-12)
    moved = np.any(got[finite] != rel_pos[finite], axis=1)
    assert np.count_nonzero(moved) >= 5
    # edge 0: nothing moves
    for p, v in zip(rel_pos[finite], rel_vel[finite], strict=True):
        assert kernel_pair.tie_break_position(*p, *v, 0.0) == tuple(p)


# ------------------------------------------------------------------------------ the law


def test_law_record_holds_the_laws_constants() -> None:
    dt = 0.05
    law = build_law("cauchy", {"near_boost": 6.0, "near_reach": 2.5, "force_confidence": 0.6})
    record = kernel_law.law_record(law, dt)
    repulsion = law.repulsion
    assert not record["linear"] and record["repel"]
    assert record["k_att"] == law.attraction.k_att
    assert record["max_attraction"] == law.attraction.max_attraction
    assert record["force_confidence"] == 0.6
    assert record["direction_weight"] == pytest.approx(
        1.0 - math.exp(-dt / law.confidence.direction_filter_time), rel=1e-15
    )
    assert record["steady_direction"] == law.confidence.steady_direction
    assert kernel_law.pair_parameters(record) == _pair_of(repulsion)
    assert record["near_slope"] == pytest.approx(6.0 / (2.5**2 - 1.0), rel=1e-15)
    linear = kernel_law.law_record(build_law("cauchy", {"attraction": "linear"}), dt)
    assert linear["linear"]
    # without jitter suppression the confidence factor is off; "none" repels nothing
    plain = kernel_law.law_record(build_law("cauchy", {"jitter_suppression": False}), dt)
    assert plain["force_confidence"] == 0.0
    assert not kernel_law.law_record(build_law("none"), dt)["repel"]
    untied = kernel_law.law_record(build_law("cauchy", {"head_on_tie_break": False}), dt)
    assert untied["band"] == 0.0


@dataclass(frozen=True)
class _OtherLaw:
    """A law of another kind (no compiled twin)."""

    name: str = "other"


#: Laws without a compiled twin: the changes that make them, and what the refusal names.
UNSUPPORTED = {
    "khatib": ({"method": "khatib"}, "khatib"),
    "path-attraction": ({"attraction": "path"}, "attraction"),
    "circular-contours": ({"contours": "circular"}, "contours"),
    "circular-major-contours": ({"contours": "circular-major"}, "contours"),
}


@pytest.mark.parametrize("case", sorted(UNSUPPORTED))
def test_compiled_engine_refuses_laws_without_a_compiled_twin(case: str) -> None:
    changes, named = UNSUPPORTED[case]
    values = {key: value for key, value in changes.items() if key != "method"}
    law = build_law(str(changes.get("method", "cauchy")), values)
    with pytest.raises(kernel_law.UnsupportedError, match=named):
        kernel_law.law_record(law, 0.05)
    scenario = _crowd(8, 2, 0, changes, duration=5.0)
    world = World.from_scenario(scenario)
    reason = compiled.unsupported(world)
    assert reason is not None and named in reason
    with pytest.raises(EngineError, match=f"compiled engine cannot fly this: .*{named}"):
        simulate(scenario, engine="compiled")
    with pytest.raises(EngineError, match=named):
        CompiledFlight(world)
    # the numpy engine flies it
    assert simulate(scenario, engine="numpy").time.size == scenario.n_steps + 1


def test_unsupported_says_why_or_nothing() -> None:
    scenario = load_scenario("four-uav-crossing", ["duration_s=5"])
    world = World.from_scenario(scenario)
    assert compiled.unsupported(world) is None
    with pytest.raises(kernel_law.UnsupportedError, match="'other' has no compiled twin"):
        kernel_law.law_record(_OtherLaw(), 0.05)  # type: ignore[arg-type]
    other = world.with_law(_OtherLaw())  # type: ignore[arg-type]
    assert "'other' has no compiled twin" in str(compiled.unsupported(other))
    # autopilots may differ per UAV, the airframe may not
    agents = list(scenario.agents)
    agents[0] = agents[0].with_guidance({"max_bank": 0.5, "heading_gain": 1.1})
    assert (
        compiled.unsupported(World.from_scenario(replace(scenario, agents=tuple(agents)))) is None
    )
    agents[1] = replace(agents[1], vehicle=build_vehicle("kinematic", {"roll_damping": 90.0}))
    stiff = World.from_scenario(replace(scenario, agents=tuple(agents)))
    assert "different airframes" in str(compiled.unsupported(stiff))
    with pytest.raises(ValueError, match="no compiled twin"):
        kernel_vehicle.airframe(_OtherLaw(), 0.05)  # type: ignore[arg-type]


@pytest.mark.parametrize("attraction", ["bounded", "linear"])
def test_attraction_force_equals_the_attraction_stage(attraction: str) -> None:
    rng = np.random.default_rng(16)
    stage = Attraction(attraction=attraction, k_att=0.011, max_attraction=1.7)
    record = kernel_law.law_record(
        PotentialFieldLaw(attraction=stage, repulsion=CauchyRepulsion()), 0.05
    )
    position = rng.normal(0.0, 1.0, (200, 2)) * 10.0 ** rng.uniform(0.0, 4.0, (200, 1))
    goal = rng.uniform(-100.0, 100.0, (200, 2))
    goal[0] = position[0]  # at the goal: no pull
    expected = stage.force(position, goal, np.zeros((200, 2)))
    got = np.array(
        [
            kernel_law.attraction_force(kernel_law.Motion(*p, 15.0, 0.0), *g, record)
            for p, g in zip(position, goal, strict=True)
        ]
    )
    np.testing.assert_allclose(got, expected, rtol=1e-14, atol=0.0)
    assert tuple(got[0]) == (0.0, 0.0)
    size = np.hypot(got[:, 0], got[:, 1])
    assert np.any(size >= 1.7 - 1e-12)
    assert bool(np.any(size > 1.71)) is (attraction == "linear")


#: The turn-confidence stages the compiled law is held equal to.
CONFIDENCES = {
    "default": {},
    "off": {"jitter_suppression": False},
    "no-force-confidence": {"force_confidence": 0.0},
    "confidence-by-force-alone": {"steady_direction": 1.0},
    "always-steady": {"steady_direction": 0.0},
    "slow-direction-filter": {"direction_filter_time": 3.0},
}


@pytest.mark.parametrize("variant", sorted(CONFIDENCES))
def test_guidance_command_equals_the_course_and_confidence_stages(variant: str) -> None:
    dt = 0.05
    confidence = TurnConfidence(**CONFIDENCES[variant])
    law = PotentialFieldLaw(confidence=confidence)
    record = kernel_law.law_record(law, dt)
    rng = np.random.default_rng(17)
    count = 300
    force = rng.normal(0.0, 1.0, (count, 2)) * rng.choice([0.01, 0.3, 1.0, 5.0], (count, 1))
    pull = rng.normal(0.0, 1.0, (count, 2))
    force[:5] = 0.0  # no net force: the course stays
    pull[5:10] = 0.0  # no attraction (at the goal)
    velocity = rng.normal(0.0, 15.0, (count, 2))
    east = rng.uniform(-1.0, 1.0, count)
    north = rng.uniform(-1.0, 1.0, count)
    east[::3] = np.nan  # no memory yet
    north[::3] = np.nan
    course = np.arctan2(velocity[:, 1], velocity[:, 0])
    expected_course = course_command(force, course)
    steadiness, memory = confidence.track(force, ForceDirection(east, north), dt)
    expected_authority = confidence.authority(force, pull, steadiness)
    got = np.array(
        [
            kernel_law.guidance_command(
                (force[i, 0], force[i, 1]), (pull[i, 0], pull[i, 1]),
                kernel_law.Motion(0.0, 0.0, velocity[i, 0], velocity[i, 1]), record,
                (east[i], north[i]),
            )
            for i in range(count)
        ]
    )  # fmt: skip
    np.testing.assert_allclose(got[:, 0], expected_course, rtol=0.0, atol=1e-15)
    # (the steadiness enters over 1 - steady_direction: 100 times its rounding)
    np.testing.assert_allclose(got[:, 1], expected_authority, rtol=0.0, atol=1e-13)
    np.testing.assert_allclose(got[:, 2], memory.force_east, rtol=0.0, atol=1e-15)
    np.testing.assert_allclose(got[:, 3], memory.force_north, rtol=0.0, atol=1e-15)
    # the stage matters: somewhere the authority is below 1, unless it is off
    if variant in ("off", "no-force-confidence"):
        assert np.all(got[:, 1] == 1.0)
    else:
        assert np.any(got[:, 1] < 0.99)


@pytest.mark.parametrize("variant", ["default", "paper-linear", "none"])
def test_compiled_law_of_one_uav_equals_the_numpy_law_command(variant: str) -> None:
    # the law's attraction, the repulsion of bodies (within their cutoffs) and the command
    dt = 0.05
    changes = {
        "default": ("cauchy", {}),
        "paper-linear": ("cauchy", {"form": "paper", "attraction": "linear", "near_boost": 7.0}),
        "none": ("none", {}),
    }[variant]
    law = build_law(*changes)
    record = kernel_law.law_record(law, dt)
    rng = np.random.default_rng(18)
    bodies = rng.uniform(-300.0, 300.0, (60, 2))
    body_velocity = rng.normal(0.0, 10.0, (60, 2))
    radius = rng.uniform(10.0, 80.0, 60)
    cutoff_squared = np.where(rng.uniform(size=60) < 0.3, 150.0**2, np.inf)
    goal = np.array([1500.0, 400.0])
    memory = ForceDirection(np.array([0.3]), np.array([-0.8]))
    for course in (-2.5, 0.1, 1.7, 3.1):
        position = rng.uniform(-50.0, 50.0, 2)
        velocity = 17.0 * np.array([math.cos(course), math.sin(course)])
        near = np.sum((position - bodies) ** 2, axis=1) <= cutoff_squared
        observation = Observation(
            position=position[None], velocity=velocity[None], goal=goal[None],
            path_start=position[None], body_position=bodies[None],
            body_velocity=body_velocity[None], body_radius=radius[None], body_mask=near[None],
        )  # fmt: skip
        command, expected_memory = law.command(observation, memory, dt)
        own = kernel_law.Motion(*position, *velocity)
        pull = kernel_law.attraction_force(own, *goal, record)
        force = pull
        if record["repel"]:
            push = kernel_law.obstacle_repulsion(
                own, 0, 60, bodies, body_velocity, radius, cutoff_squared,
                kernel_law.pair_parameters(record),
            )  # fmt: skip
            x, y = np.ascontiguousarray(bodies.T)
            vx, vy = np.ascontiguousarray(body_velocity.T)
            ranged = kernel_law.repulsion_range(
                own, 0, 60, x, y, vx, vy, radius, cutoff_squared,
                kernel_law.pair_parameters(record),
            )  # fmt: skip
            np.testing.assert_allclose(ranged, push, rtol=1e-13, atol=1e-15)
            force = (pull[0] + push[0], pull[1] + push[1])
        got = kernel_law.guidance_command(force, pull, own, record, tuple(m[0] for m in memory))
        assert got[0] == pytest.approx(float(command.course[0]), abs=1e-12)
        assert got[1] == pytest.approx(float(command.authority[0]), abs=1e-12)
        assert got[2] == pytest.approx(float(expected_memory.force_east[0]), abs=1e-12)
        assert got[3] == pytest.approx(float(expected_memory.force_north[0]), abs=1e-12)


# ------------------------------------------------------------------------ the autopilot


#: Each stage of jitter suppression turned off in turn (the lag, off by default, on), as
#: changes to an agent's law and autopilot (``AgentSpec.with_guidance``).
WITHOUT_EACH_STAGE: dict[str, dict[str, Any]] = {
    "no-course-dead-zone": {"course_dead_zone": 0.0},
    "no-force-confidence": {"force_confidence": 0.0},
    "confidence-by-force-alone": {"steady_direction": 1.0},
    "always-steady": {"steady_direction": 0.0},
    "slow-direction-filter": {"direction_filter_time": 3.0},
    "no-taper": {"reversal_taper": 0.0},
    "no-reversal-hysteresis": {"reversal_hysteresis": 0.0},
    "no-bank-dead-zone": {"bank_dead_zone": 0.0},
    "with-lag": {"command_filter_time": 0.3},
    "off": {"jitter_suppression": False},
}

#: Autopilots the compiled one is held equal to.
AUTOPILOTS = {
    "default": {},
    "off": {"jitter_suppression": False},
    "with-lag": {"command_filter_time": 0.3},
    "no-taper": {"reversal_taper": 0.0},
    "no-reversal-hysteresis": {"reversal_hysteresis": 0.0},
    "no-dead-zones": {"course_dead_zone": 0.0, "bank_dead_zone": 0.0},
    "wide": {"max_bank": 0.9, "heading_gain": 1.4, "reversal_taper": 1.0, "bank_dead_zone": 0.1},
}


def _autopilot_cases(seed: int, count: int) -> tuple[np.ndarray, ...]:
    rng = np.random.default_rng(seed)
    course_cmd = rng.uniform(-4.0, 4.0, count)
    course = rng.uniform(-math.pi, math.pi, count)
    # errors at and around half a turn, and within the dead zone
    course_cmd[:20] = course[:20] + math.pi + rng.normal(0.0, 0.3, 20)
    course_cmd[20:30] = course[20:30] + rng.uniform(-0.05, 0.05, 10)
    course_cmd[30] = course[30] + math.pi
    airspeed = rng.uniform(10.0, 25.0, count)
    authority = rng.choice([1.0, 0.0, 0.5], count) * rng.uniform(0.5, 1.0, count)
    previous = rng.choice([math.nan, 0.0, 1.0, -1.0], count) * rng.uniform(0.0, 0.6, count)
    return course_cmd, course, airspeed, authority, previous


@pytest.mark.parametrize("variant", sorted(AUTOPILOTS))
def test_bank_command_equals_the_heading_autopilot(variant: str) -> None:
    dt = 0.05
    autopilot = HeadingAutopilot(**AUTOPILOTS[variant])
    record = kernel_autopilot.autopilot_record(autopilot, dt)
    course_cmd, course, airspeed, authority, previous = _autopilot_cases(19, 400)
    if not autopilot.jitter_suppression:
        # without jitter suppression the law's authority is 1 (see the next test)
        authority = np.ones_like(authority)
    gravity = 9.7
    expected = autopilot.command(course_cmd, authority, course, airspeed, previous, dt, gravity)
    got = np.array(
        [
            kernel_autopilot.bank_command(
                (course_cmd[i], authority[i]), course[i], airspeed[i], record, previous[i],
                gravity,
            )
            for i in range(course.size)
        ]
    )  # fmt: skip
    np.testing.assert_allclose(got, expected, rtol=0.0, atol=1e-14)
    # the cases reach the bank limit, and never pass it
    assert 0.9 * autopilot.max_bank <= np.max(np.abs(got)) <= autopilot.max_bank + 1e-15


def test_bank_command_without_jitter_suppression_ignores_the_authority() -> None:
    # a law with jitter suppression on an autopilot without it: the numpy autopilot
    # ignores the law's authority; so must its compiled twin
    autopilot = HeadingAutopilot(jitter_suppression=False)
    record = kernel_autopilot.autopilot_record(autopilot, 0.05)
    course_cmd, course, airspeed, authority, previous = _autopilot_cases(20, 200)
    expected = autopilot.command(course_cmd, authority, course, airspeed, previous, 0.05)
    got = np.array(
        [
            kernel_autopilot.bank_command(
                (course_cmd[i], authority[i]), course[i], airspeed[i], record, previous[i],
                GRAVITY,
            )
            for i in range(course.size)
        ]
    )  # fmt: skip
    np.testing.assert_allclose(got, expected, rtol=0.0, atol=1e-14)


def test_autopilot_record_turns_the_shaping_off_with_jitter_suppression() -> None:
    dt = 0.05
    lagged = kernel_autopilot.autopilot_record(HeadingAutopilot(command_filter_time=0.3), dt)
    assert lagged["filter_weight"] == pytest.approx(1.0 - math.exp(-dt / 0.3), rel=1e-15)
    default = HeadingAutopilot()
    record = kernel_autopilot.autopilot_record(default, dt)
    assert record["filter_weight"] == -1.0
    assert record["taper"] == default.reversal_taper
    assert record["hysteresis"] == default.reversal_hysteresis
    assert record["course_dead_zone"] == default.course_dead_zone
    off = kernel_autopilot.autopilot_record(
        HeadingAutopilot(jitter_suppression=False, command_filter_time=0.3), dt
    )
    assert [off[name] for name in ("course_dead_zone", "bank_dead_zone", "taper")] == [0.0] * 3
    assert off["hysteresis"] == 0.0 and off["filter_weight"] == -1.0
    assert off["max_bank"] == default.max_bank and off["heading_gain"] == default.heading_gain


# ------------------------------------------------------------------------ the model step


class _Fleet(NamedTuple):
    state: FixedWingState
    command: np.ndarray


def _fleet(seed: int, count: int) -> _Fleet:
    """UAVs banking, rolling and commanded every way; some wings level (bank, roll rate
    and command exactly zero), one level but commanded, one rolling with no command."""
    rng = np.random.default_rng(seed)
    position = rng.uniform(-1000.0, 1000.0, (count, 2))
    course = rng.uniform(-math.pi, math.pi, count)
    course[0] = np.nextafter(math.pi, 0.0)  # turning across the wrap
    bank = rng.uniform(-0.6, 0.6, count)
    roll_rate = rng.normal(0.0, 0.5, count)
    airspeed = rng.uniform(10.0, 25.0, count)
    command = rng.uniform(-0.61, 0.61, count)
    bank[1:5] = roll_rate[1:5] = command[1:5] = 0.0
    bank[5] = roll_rate[5] = 0.0
    command[6] = 0.0
    state = FixedWingState(position, course, bank, roll_rate, airspeed, np.full(count, np.nan))
    return _Fleet(state, command)


def _vehicle_arrays(fleet: _Fleet, polynomial: np.ndarray) -> Any:
    state = fleet.state
    return kernel_vehicle.VehicleArrays(
        state.position.copy(), state.course.copy(), state.bank.copy(), state.roll_rate.copy(),
        np.ascontiguousarray(state.velocity), state.airspeed.copy(), fleet.command.copy(),
        polynomial,
    )  # fmt: skip


def _assert_integrated(vehicles: Any, expected: FixedWingState) -> None:
    assert np.max(np.abs(vehicles.position - expected.position)) < 1e-10
    assert np.max(np.abs(wrap_angle(vehicles.course - expected.course))) < 1e-13
    np.testing.assert_allclose(vehicles.bank, expected.bank, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(vehicles.roll_rate, expected.roll_rate, rtol=1e-11, atol=1e-13)
    assert np.all((vehicles.course >= -math.pi) & (vehicles.course < math.pi))
    np.testing.assert_allclose(vehicles.velocity, expected.velocity, rtol=0.0, atol=1e-12)


@pytest.mark.parametrize("trigonometry", ["polynomial", "library"])
@pytest.mark.parametrize("dt", [0.05, 0.1])
def test_advance_block_equals_the_coordinated_turn(trigonometry: str, dt: float) -> None:
    model = CoordinatedTurn()
    fleet = _fleet(21, 60)
    frame = kernel_vehicle.airframe(model, dt)
    assert frame.substeps == round(dt / model.max_substep)
    polynomial = np.array(
        [
            kernel_vehicle.polynomial_holds(float(speed), model.max_bank, frame)
            for speed in fleet.state.airspeed
        ]
    )
    assert polynomial.all()
    if trigonometry == "library":
        polynomial[:] = False
    vehicles = _vehicle_arrays(fleet, polynomial)
    count = fleet.command.size
    # some UAVs do not fly the step; some have their goal on the step's track
    moving = np.ones(count, dtype=bool)
    moving[[7, 8]] = False
    expected = model.integrate(fleet.state, fleet.command, dt)
    goal = fleet.state.position + 1e4
    goal[10:20] = expected.position[10:20] + np.array([0.0, 20.0])
    goal_radius = np.full(count, 25.0)
    arrived = np.zeros(count, dtype=bool)
    entry = np.zeros(count)
    kernel_vehicle.advance_block(
        (0, count), vehicles, (goal, goal_radius), frame, (moving, arrived, entry)
    )
    flying = np.flatnonzero(moving)
    _assert_integrated(
        kernel_vehicle.VehicleArrays(*(np.asarray(value)[flying] for value in vehicles)),
        FixedWingState(*(value[flying] for value in expected)),
    )
    # those that did not fly stay exactly where they were
    for before, after in zip(_vehicle_arrays(fleet, polynomial), vehicles, strict=True):
        np.testing.assert_array_equal(np.asarray(after)[[7, 8]], np.asarray(before)[[7, 8]])
    # arrivals: where the track within the step comes within the goal radius
    offset = fleet.state.position - goal
    distance, _ = closest_approach(offset, expected.position - goal)
    np.testing.assert_array_equal(arrived, moving & (distance <= goal_radius))
    assert arrived[10:20].all() and np.count_nonzero(arrived) == 10
    fraction = entry_fraction(offset, expected.position - fleet.state.position, goal_radius)
    np.testing.assert_allclose(entry[arrived], fraction[arrived], rtol=0.0, atol=1e-9)
    assert np.all(entry[~moving] == 0.0) and np.all((entry >= 0.0) & (entry <= 1.0))


def test_wings_level_uavs_fly_straight_without_trigonometry() -> None:
    model = CoordinatedTurn()
    dt = 0.1
    fleet = _fleet(22, 12)
    frame = kernel_vehicle.airframe(model, dt)
    vehicles = _vehicle_arrays(fleet, np.ones(12, dtype=bool))
    course_before = vehicles.course.copy()
    velocity_before = vehicles.velocity.copy()
    kernel_vehicle.advance_block(
        (0, 12), vehicles, (fleet.state.position + 1e5, np.full(12, 30.0)), frame,
        (np.ones(12, dtype=bool), np.zeros(12, dtype=bool), np.zeros(12)),
    )  # fmt: skip
    expected = model.integrate(fleet.state, fleet.command, dt)
    _assert_integrated(vehicles, expected)
    level = slice(1, 5)
    # exactly on course, wings level, along the same velocity
    np.testing.assert_array_equal(vehicles.course[level], course_before[level])
    np.testing.assert_array_equal(vehicles.bank[level], 0.0)
    np.testing.assert_array_equal(vehicles.roll_rate[level], 0.0)
    np.testing.assert_array_equal(vehicles.velocity[level], velocity_before[level])
    chord = fleet.state.position[level] + dt * velocity_before[level]
    np.testing.assert_allclose(vehicles.position[level], chord, rtol=0.0, atol=1e-10)
    # level but commanded, and rolling without a command: they leave wings level
    assert vehicles.bank[5] != 0.0 and vehicles.bank[6] != 0.0


def test_advance_agent_equals_the_coordinated_turn_one_uav_at_a_time() -> None:
    model = CoordinatedTurn(roll_stiffness=2000.0, roll_damping=80.0, max_substep=0.01)
    dt = 0.05
    fleet = _fleet(23, 20)
    frame = kernel_vehicle.airframe(model, dt)
    np.testing.assert_array_equal(
        frame.transition, roll_transition(2000.0, 80.0, dt / 5).reshape(4)
    )
    vehicles = _vehicle_arrays(fleet, np.zeros(20, dtype=bool))
    for agent in range(20):
        kernel_vehicle.advance_agent(agent, vehicles, fleet.command[agent], frame)
    _assert_integrated(vehicles, model.integrate(fleet.state, fleet.command, dt))


def test_polynomial_trigonometry_holds_only_within_its_intervals() -> None:
    frame = kernel_vehicle.airframe(CoordinatedTurn(), 0.05)
    assert kernel_vehicle.polynomial_holds(15.0, math.radians(35.0), frame)
    # a bank limit past 1.05 rad (1.3 with the roll loop's overshoot), or a very slow UAV
    assert not kernel_vehicle.polynomial_holds(15.0, 1.1, frame)
    assert not kernel_vehicle.polynomial_holds(0.05, math.radians(35.0), frame)
    coarse = kernel_vehicle.airframe(CoordinatedTurn(max_substep=0.5), 1.0)
    assert not kernel_vehicle.polynomial_holds(3.0, math.radians(35.0), coarse)


def test_a_steeply_banking_uav_flies_the_library_trigonometry_as_the_numpy_engine() -> None:
    # a bank limit of 1.2 rad is beyond the polynomials: that UAV's steps call the
    # library's functions, beside a slow UAV on the polynomial path; both turn hard
    agents = (
        AgentSpec(id="slow", start=(0.0, 0.0), goal=(-100.0, 50.0), airspeed=6.0,
                  protected_radius=20.0, course=0.0),
        AgentSpec(id="steep", start=(300.0, 0.0), goal=(0.0, 300.0), airspeed=15.0,
                  protected_radius=20.0, course=0.0),
    )  # fmt: skip
    agents = (agents[0], agents[1].with_guidance({"max_bank": 1.2}))
    scenario = Scenario(name="steep", duration=20.0, dt=0.1, agents=agents)
    flight = CompiledFlight(World.from_scenario(scenario))
    np.testing.assert_array_equal(flight._vehicles.polynomial, [True, False])
    expected = _assert_same_flight(scenario)
    assert np.max(np.abs(expected.bank[:, 1])) > 1.1
    assert np.max(np.abs(expected.bank[:, 0])) > 0.5


# ------------------------------------------------------------------------- onboard call


def _onboard_case(stage: str, dt: float) -> tuple[PotentialFieldLaw, HeadingAutopilot, Any, float]:
    agent = AgentSpec(id="a", start=(0.0, 0.0), goal=(1.0, 0.0))
    agent = agent.with_guidance(WITHOUT_EACH_STAGE.get(stage, {}))
    law = agent.guidance
    model = agent.vehicle
    autopilot = model.autopilot  # type: ignore[attr-defined]
    records = kernel_onboard.onboard_records(law, autopilot, dt)
    return law, autopilot, records, model.gravity  # type: ignore[attr-defined]


def _numpy_onboard(
    law: PotentialFieldLaw,
    autopilot: HeadingAutopilot,
    own: tuple[np.ndarray, float, float, np.ndarray],
    bodies: tuple[np.ndarray, np.ndarray, np.ndarray],
    memory: tuple[float, float, float],
    dt: float,
) -> tuple[float, float, float]:
    """The numpy law and autopilot of one UAV: (bank command, force east, force north)."""
    position, course, airspeed, goal = own
    velocity = airspeed * np.array([[math.cos(course), math.sin(course)]])
    observation = Observation(
        position=position[None], velocity=velocity, goal=goal[None], path_start=position[None],
        body_position=bodies[0][None], body_velocity=bodies[1][None],
        body_radius=bodies[2][None], body_mask=np.ones((1, bodies[2].size), dtype=bool),
    )  # fmt: skip
    previous, east, north = memory
    command, direction = law.command(
        observation, ForceDirection(np.array([east]), np.array([north])), dt
    )
    bank = autopilot.command(
        command.course, command.authority, [course], [airspeed], [previous], dt
    )
    return float(bank[0]), float(direction.force_east[0]), float(direction.force_north[0])


@pytest.mark.parametrize(
    "remembered", [(math.nan, math.nan, math.nan), (0.2, 0.6, -0.3), (-0.1, -0.05, 0.02)]
)
@pytest.mark.parametrize(
    "stage", ["default", "with-lag", "confidence-by-force-alone", "no-reversal-hysteresis", "off"]
)
def test_onboard_command_equals_the_numpy_law_and_autopilot(
    remembered: tuple[float, float, float], stage: str
) -> None:
    dt = 0.02
    rng = np.random.default_rng(11)
    obstacles = rng.uniform(-400.0, 400.0, (200, 2))
    velocities = rng.normal(0.0, 5.0, (200, 2))
    radii = rng.uniform(10.0, 80.0, 200)
    law, autopilot, records, gravity = _onboard_case(stage, dt)
    bodies = (obstacles, velocities, radii)
    goal = np.array([2000.0, -300.0])
    for course in (-2.0, 0.3, 3.0):
        position = rng.uniform(-100.0, 100.0, 2)
        expected = _numpy_onboard(
            law, autopilot, (position, course, 15.0, goal), (obstacles, velocities, radii),
            remembered, dt,
        )  # fmt: skip
        own = (*position, course, 15.0)
        got = kernel_onboard.onboard_command(
            own, tuple(goal), *bodies, records, remembered, gravity
        )
        assert len(got) == 3
        np.testing.assert_allclose(got, expected, rtol=0.0, atol=1e-12)
        # a pure function of its arguments
        again = kernel_onboard.onboard_command(
            own, tuple(goal), *bodies, records, remembered, gravity
        )
        assert again == got


@pytest.mark.parametrize("stage", ["default", "with-lag", "slow-direction-filter"])
def test_onboard_memory_carries_from_call_to_call_like_the_numpy_memory(stage: str) -> None:
    # a UAV flying past two bodies, commanded at each of a few steps from its memory
    dt = 0.05
    law, autopilot, records, gravity = _onboard_case(stage, dt)
    obstacles = np.array([[120.0, 8.0], [200.0, -30.0]])
    velocities = np.array([[-10.0, 0.0], [0.0, 4.0]])
    radii = np.array([30.0, 45.0])
    goal = np.array([3000.0, 0.0])
    numpy_memory = (math.nan, math.nan, math.nan)
    memory = kernel_onboard.NO_MEMORY
    assert all(math.isnan(value) for value in memory)
    commands = []
    for step in range(6):
        position = np.array([15.0 * dt * step, 0.0])
        course = 0.05 * step
        numpy_memory = _numpy_onboard(
            law, autopilot, (position, course, 15.0, goal), (obstacles, velocities, radii),
            numpy_memory, dt,
        )  # fmt: skip
        memory = kernel_onboard.onboard_command(
            (*position, course, 15.0), tuple(goal), obstacles, velocities, radii, records,
            memory, gravity,
        )  # fmt: skip
        np.testing.assert_allclose(memory, numpy_memory, rtol=0.0, atol=1e-12)
        commands.append(memory[0])
    assert len(set(commands)) > 1


def test_onboard_command_near_a_cancelling_body_weakens_the_turn_like_numpy() -> None:
    # the attraction east, a body ahead pushing back: the net force is short and points
    # off to the side; a swinging remembered direction makes the turn weaker
    dt = 0.1
    law, autopilot, records, gravity = _onboard_case("default", dt)
    body = np.array([[100.0, 5.0]])
    still = np.zeros((1, 2))
    radius = np.array([30.0])
    goal = np.array([3000.0, 0.0])
    results = []
    for east, north in ((math.nan, math.nan), (0.0, 0.0)):
        expected = _numpy_onboard(
            law, autopilot, (np.zeros(2), 0.0, 15.0, goal), (body, still, radius),
            (math.nan, east, north), dt,
        )  # fmt: skip
        bank, _, _ = kernel_onboard.onboard_command(
            (0.0, 0.0, 0.0, 15.0), tuple(goal), body, still, radius, records,
            (math.nan, east, north), gravity,
        )  # fmt: skip
        assert bank == pytest.approx(expected[0], abs=1e-12)
        results.append(bank)
    assert 0.0 < abs(results[1]) < abs(results[0])


def test_onboard_command_without_bodies_or_repulsion_flies_to_the_goal() -> None:
    dt = 0.05
    nothing = (np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0))
    body = (np.array([[60.0, 2.0]]), np.zeros((1, 2)), np.array([30.0]))
    own = (0.0, 0.0, 0.4, 15.0)
    goal = (900.0, 0.0)
    law, autopilot, records, gravity = _onboard_case("default", dt)
    memory = kernel_onboard.NO_MEMORY
    alone = kernel_onboard.onboard_command(own, goal, *nothing, records, memory, gravity)
    expected = _numpy_onboard(
        law, autopilot, (np.zeros(2), 0.4, 15.0, np.array(goal)), nothing, memory, dt
    )
    np.testing.assert_allclose(alone, expected, rtol=0.0, atol=1e-12)
    assert alone[0] < 0.0  # turns right, toward the goal
    # the unmitigated law ignores the body; the Cauchy law does not
    none_records = kernel_onboard.onboard_records(build_law("none"), autopilot, dt)
    ignored = kernel_onboard.onboard_command(own, goal, *body, none_records, memory, gravity)
    assert ignored == alone
    avoided = kernel_onboard.onboard_command(own, goal, *body, records, memory, gravity)
    assert avoided[0] != alone[0]


# ------------------------------------------------------------------- the compiled engine


class _Flown(NamedTuple):
    """A flight recorded step by step: samples ``(T, N, ...)``, commands ``(T - 1, N)``."""

    position: np.ndarray
    bank: np.ndarray
    bank_command: np.ndarray
    active: np.ndarray
    reached: np.ndarray
    time_to_goal: np.ndarray


def _fly(flight: Any, steps: int) -> _Flown:
    """Fly one run up to ``steps`` steps (or until every UAV arrived), recording it."""
    position = [flight.state.position[0].copy()]
    bank = [flight.state.bank[0].copy()]
    active = [flight.active[0].copy()]
    commands = []
    for _ in range(steps):
        record = flight.step()
        commands.append(record.bank_command[0])
        position.append(flight.state.position[0].copy())
        bank.append(flight.state.bank[0].copy())
        active.append(flight.active[0].copy())
        if not flight.active.any():
            break
    return _Flown(
        np.array(position), np.array(bank), np.array(commands), np.array(active),
        flight.reached[0].copy(), flight.time_to_goal[0].copy(),
    )  # fmt: skip


def _assert_same_flight(scenario: Scenario, **options: float | None) -> Any:
    """Fly ``scenario`` on both engines (the compiled one with ``options``), compare the
    flights; returns the numpy engine's trajectory."""
    expected = simulate(scenario, engine="numpy")
    if options:
        got = _fly(CompiledFlight(World.from_scenario(scenario), **options), scenario.n_steps)
        got_commands = got.bank_command
    else:
        trajectory = simulate(scenario, engine="compiled")
        got = _Flown(
            trajectory.position, trajectory.bank, trajectory.bank_command, trajectory.active,
            trajectory.reached, trajectory.time_to_goal,
        )  # fmt: skip
        got_commands = trajectory.bank_command[:-1]
        np.testing.assert_allclose(
            trajectory.obstacle_position, expected.obstacle_position, rtol=0.0, atol=1e-9
        )
    assert got.position.shape == expected.position.shape
    assert np.max(np.abs(got.position - expected.position)) < TRAJECTORY_TOLERANCE
    assert np.max(np.abs(got.bank - expected.bank)) < 1e-9
    assert np.max(np.abs(got_commands - expected.bank_command[:-1])) < 1e-9
    np.testing.assert_array_equal(got.active, expected.active)
    np.testing.assert_array_equal(got.reached, expected.reached)
    np.testing.assert_allclose(got.time_to_goal, expected.time_to_goal, atol=1e-9)
    return expected


@pytest.mark.parametrize(
    "name", ["head-on-uavs", "four-uav-crossing", "narrow-gap", "dense-traffic"]
)
def test_compiled_simulation_equals_the_numpy_engine_on_built_in_scenarios(name: str) -> None:
    _assert_same_flight(load_scenario(name, ["duration_s=40"]))


def test_mirror_image_uavs_reversing_into_each_other_fly_alike_on_both_engines() -> None:
    # the paper's printed law flies the four crossing UAVs into each other; two of them
    # are then commanded straight back within rounding of half a turn, on opposite sides
    # of it on each engine: both engines turn them the same way, the whole flight through
    expected = _assert_same_flight(load_scenario("four-uav-crossing", ["guidance.form=paper"]))
    reversing = np.flatnonzero(np.abs(np.diff(np.sign(expected.bank[:, 0]))) > 0)[0] + 1
    assert expected.bank[reversing, 0] == pytest.approx(expected.bank[reversing, 2])


def test_a_short_scenario_whose_uavs_all_arrive_ends_alike_on_both_engines() -> None:
    scenario = load_scenario("head-on-uavs")
    expected = _assert_same_flight(scenario)
    assert expected.reached.all() and expected.time.size < scenario.n_steps + 1


def test_wings_level_agents_fly_a_straight_line_and_the_others_still_turn() -> None:
    # two UAVs far apart with their goals straight ahead hold wings level; the third
    # has its goal behind it and turns; all as the numpy engine flies them
    agents = (
        AgentSpec(
            id="a", start=(0.0, 0.0), goal=(3000.0, 0.0), airspeed=15.0, protected_radius=30.0
        ),
        AgentSpec(
            id="b",
            start=(0.0, 20000.0),
            goal=(0.0, 23000.0),
            airspeed=18.0,
            protected_radius=30.0,
        ),
        AgentSpec(
            id="c",
            start=(20000.0, 0.0),
            goal=(19000.0, 0.0),
            airspeed=15.0,
            protected_radius=30.0,
            course=0.0,
        ),
    )
    scenario = Scenario(name="level", duration=30.0, dt=0.1, agents=agents)
    _assert_same_flight(scenario)
    flight = CompiledFlight(World.from_scenario(scenario), cutoff_tolerance=1e-3)
    start = flight.state.position[0].copy()
    course = flight.state.course[0].copy()
    velocity = flight.state.velocity[0].copy()
    flight.advance(50)
    state = flight.state
    np.testing.assert_array_equal(state.bank[0, :2], 0.0)
    np.testing.assert_array_equal(state.course[0, :2], course[:2])
    np.testing.assert_allclose(state.position[0, :2], start[:2] + 5.0 * velocity[:2], atol=1e-9)
    assert abs(state.bank[0, 2]) > 0.1


def _crowd(
    seed: int,
    n_agents: int,
    n_obstacles: int,
    changes: dict[str, Any] | None = None,
    smallest_obstacle: float = 10.0,
    duration: float = 60.0,
) -> Scenario:
    """Agents spread round a 500 m circle to near their antipodes, obstacles near the centre.

    With ``smallest_obstacle`` >= 25 m every body stays within the 1e-3 cutoff of every
    agent (at least 53 x 25 m) throughout. ``changes`` go to every agent's law and
    autopilot.
    """
    rng = np.random.default_rng(seed)
    # a random turn of the circle, each agent within 30 % of its own share of it
    share = 2.0 * math.pi / n_agents
    angle = rng.uniform(-math.pi, math.pi) + share * (
        np.arange(n_agents) + rng.uniform(-0.3, 0.3, n_agents)
    )
    agents = tuple(
        AgentSpec(
            id=f"a{index}",
            start=(500.0 * math.cos(a), 500.0 * math.sin(a)),
            goal=(
                -500.0 * math.cos(a) + rng.normal(0, 30.0),
                -500.0 * math.sin(a) + rng.normal(0, 30.0),
            ),
            airspeed=float(rng.uniform(12.0, 20.0)),
            protected_radius=float(rng.uniform(15.0, 40.0)),
        ).with_guidance(changes or {})
        for index, a in enumerate(angle)
    )
    obstacles = tuple(
        ObstacleSpec(
            id=f"o{index}",
            position=(float(rng.uniform(-200, 200)), float(rng.uniform(-200, 200))),
            velocity=(float(rng.normal(0, 3)), float(rng.normal(0, 3))),
            protected_radius=float(rng.uniform(smallest_obstacle, 60.0)),
        )
        for index in range(n_obstacles)
    )
    return Scenario(name="crowd", duration=duration, dt=0.1, agents=agents, obstacles=obstacles)


@pytest.mark.parametrize(
    ("seed", "n_agents", "n_obstacles", "changes"),
    [
        (1, 2, 1, {}),
        # without the near boost: with it this crowd is chaotic (ulps grow to metres over
        # the flight); the step-by-step test flies it with the boost
        (
            4,
            6,
            2,
            {
                "form": "paper",
                "attraction": "linear",
                "head_on_tie_break": False,
                "near_boost": 0.0,
            },
        ),
        (5, 5, 2, {"method": "none"}),
        (7, 4, 1, {"jitter_suppression": False}),
        (8, 4, 2, {"command_filter_time": 0.0, "reversal_taper": 0.5}),
    ],
)
def test_compiled_simulation_equals_the_numpy_engine_with_and_without_cutoff(
    seed: int, n_agents: int, n_obstacles: int, changes: dict[str, Any]
) -> None:
    scenario = _crowd(seed, n_agents, n_obstacles, changes, smallest_obstacle=25.0)
    _assert_same_flight(scenario)
    # every body lies within the cutoff throughout: the grid search finds them all
    _assert_same_flight(scenario, cutoff_tolerance=1e-3)


def _restart(flight: Any, reference: NumpyFlight) -> None:
    """Put the compiled flight where the numpy flight is: every UAV's state, its law's
    memory (the low-passed force direction), and which UAVs fly."""
    world = reference.world
    mine = flight.state
    for name in ("position", "course", "bank", "roll_rate", "bank_command"):
        getattr(mine, name)[...] = getattr(reference.state, name)
    # (the kernel keeps each velocity beside the course; the numpy state derives it)
    flight._vehicles.velocity[...] = reference.state.velocity.reshape(-1, 2)
    east = flight._memory.east.reshape(world.n_runs, world.n_agents)
    north = flight._memory.north.reshape(world.n_runs, world.n_agents)
    for (_, members), memory in zip(world.laws, reference.memories, strict=True):
        east[:, members] = memory.force_east
        north[:, members] = memory.force_north
    flight.active[...] = reference.active
    flight.reached[...] = reference.reached
    flight.time_to_goal[...] = reference.time_to_goal
    flight.steps_done = reference.steps_done


def _assert_every_step_equal(scenario: Scenario, tolerance: float | None = None) -> np.ndarray:
    """Restart the compiled flight from every state of the numpy flight; compare one
    step. Returns the numpy flight's bank commands ``(steps, N)``."""
    world = World.from_scenario(scenario)
    reference = NumpyFlight(world)
    flight = CompiledFlight(world, cutoff_tolerance=tolerance)
    worst = 0.0
    commands = []
    while reference.steps_done < scenario.n_steps and reference.active.any():
        _restart(flight, reference)
        expected = reference.step()
        got = flight.step()
        assert got.step == expected.step
        np.testing.assert_array_equal(got.alive, expected.alive)
        np.testing.assert_array_equal(got.arrived, expected.arrived)
        np.testing.assert_array_equal(flight.active, reference.active)
        assert np.max(np.abs(got.bank_command - expected.bank_command)) < 1e-9
        worst = max(worst, float(np.max(np.abs(got.after - expected.after))))
        commands.append(expected.bank_command[0])
    assert worst < TRAJECTORY_TOLERANCE
    return np.array(commands)


@pytest.mark.parametrize(
    ("seed", "n_agents", "n_obstacles", "changes", "tolerance"),
    [
        (2, 7, 3, {}, None),
        (3, 12, 4, {}, None),
        (3, 12, 4, {}, 1e-3),
        (6, 6, 3, {"reference_radius": 0.0, "k_rep0": 45.0, "gamma": 0.5}, 1e-3),
        # the near boost with the paper form, and a wider boost
        (4, 6, 2, {"form": "paper", "attraction": "linear", "head_on_tie_break": False}, None),
        (5, 6, 2, {"near_boost": 8.0, "near_reach": 4.0}, 1e-3),
    ],
)
def test_every_compiled_step_equals_the_numpy_step_in_dense_crowds(
    seed: int,
    n_agents: int,
    n_obstacles: int,
    changes: dict[str, Any],
    tolerance: float | None,
) -> None:
    scenario = _crowd(seed, n_agents, n_obstacles, changes, smallest_obstacle=25.0, duration=45.0)
    _assert_every_step_equal(scenario, tolerance)


@functools.cache
def _default_crowd_commands() -> np.ndarray:
    return simulate(_crowd(17, 5, 2, duration=50.0), engine="numpy").bank_command[:-1]


@pytest.mark.parametrize("stage", sorted(WITHOUT_EACH_STAGE))
def test_compiled_simulation_equals_the_numpy_engine_with_each_jitter_stage_changed(
    stage: str,
) -> None:
    scenario = _crowd(17, 5, 2, WITHOUT_EACH_STAGE[stage], duration=50.0)
    # a crowd: compared step by step (see the module docstring), and whole for 20 s
    commands = _assert_every_step_equal(scenario)
    _assert_same_flight(replace(scenario, duration=20.0))
    # the change matters: the flight differs from the one of the default law
    default = _default_crowd_commands()
    steps = min(default.shape[0], commands.shape[0])
    assert np.max(np.abs(default[:steps] - commands[:steps])) > 1e-6


def test_compiled_simulation_with_mixed_laws_follows_each_agents_own_law() -> None:
    scenario = _crowd(7, 4, 1)
    agents = list(scenario.agents)
    agents[1] = agents[1].with_guidance({"form": "paper", "heading_gain": 1.2})
    agents[2] = agents[2].with_guidance({"method": "none"})
    mixed = replace(scenario, agents=tuple(agents))
    assert len(World.from_scenario(mixed).laws) == 3
    _assert_same_flight(mixed)


def test_cutoff_ignores_bodies_beyond_it() -> None:
    # one UAV flies east; a static obstacle 3 km north cannot reach it within the cutoff
    # (the paper's law: the dead zones of jitter suppression would swallow its pull)
    agent = AgentSpec(
        id="a", start=(0.0, 0.0), goal=(600.0, 0.0), airspeed=15.0, protected_radius=30.0
    ).with_guidance({"jitter_suppression": False})
    far = ObstacleSpec(id="far", position=(300.0, 3000.0), protected_radius=30.0)
    with_far = Scenario(name="far", duration=20.0, dt=0.1, agents=(agent,), obstacles=(far,))
    alone = Scenario(name="alone", duration=20.0, dt=0.1, agents=(agent,))
    cut = _fly(CompiledFlight(World.from_scenario(with_far), cutoff_tolerance=1e-3), 200)
    exact = simulate(with_far, engine="compiled")
    np.testing.assert_array_equal(cut.position, simulate(alone, engine="compiled").position)
    assert np.max(np.abs(exact.position - cut.position)) > 0.0


def test_compiled_results_are_deterministic() -> None:
    world = World.from_scenario(_crowd(12, 10, 2))
    first = _fly(CompiledFlight(world, cutoff_tolerance=1e-3), 600)
    second = _fly(CompiledFlight(world, cutoff_tolerance=1e-3), 600)
    np.testing.assert_array_equal(first.position, second.position)
    np.testing.assert_array_equal(first.bank_command, second.bank_command)


def test_compiled_memory_starts_unset_and_freezes_when_an_agent_arrives() -> None:
    scenario = load_scenario("head-on-uavs")
    flight = CompiledFlight(World.from_scenario(scenario))
    memory = flight._memory
    assert np.all(np.isnan(flight.state.bank_command))
    assert np.all(np.isnan(memory.east)) and np.all(np.isnan(memory.north))
    flight.step()
    assert np.all(np.isfinite(flight.state.bank_command))
    # the first step has no history: the low-passed direction is the force's own
    np.testing.assert_allclose(np.hypot(memory.east, memory.north), 1.0)
    frozen: dict[int, np.ndarray] = {}
    while flight.active.any() and flight.steps_done < scenario.n_steps:
        flight.step()
        for agent in np.flatnonzero(~flight.active[0]):
            held = np.array([memory.east[agent], memory.north[agent]])
            held = np.append(held, flight.state.bank_command[0, agent])
            remembered = frozen.setdefault(int(agent), held.copy())
            np.testing.assert_array_equal(held, remembered)
    assert len(frozen) == len(scenario.agents)


def test_compiled_flight_rejects_what_it_cannot_do() -> None:
    world = World.from_scenario(load_scenario("head-on-uavs", ["duration_s=5"]))
    with pytest.raises(EngineError, match="count_violations needs a cutoff_tolerance"):
        CompiledFlight(world, count_violations=True)
    batch = _encounter_world(2, 100)
    with pytest.raises(EngineError, match="a cutoff needs a world of one run"):
        CompiledFlight(batch, cutoff_tolerance=1e-3)
    flight = CompiledFlight(world)
    with pytest.raises(ValueError, match="steps must be at least 0, got -1"):
        flight.advance(-1)


def test_compiled_swarm_counts_violations_like_the_metrics() -> None:
    # unmitigated crossing traffic: violations happen; the counts must agree (the cutoff
    # changes nothing: the law looks at no body)
    scenario = _crowd(9, 8, 2, {"method": "none"})
    trajectory = simulate(scenario, engine="numpy")
    expected = scenario_metrics(trajectory)
    flight = CompiledFlight(
        World.from_scenario(scenario), cutoff_tolerance=1e-3, count_violations=True
    )
    while flight.steps_done < trajectory.time.size - 1:
        flight.step()
    flight.finish()
    assert expected.violations > 0
    assert flight.violations == expected.violations
    assert flight.min_separation_ratio == pytest.approx(expected.min_separation_ratio, rel=1e-9)
    # each agent's closest approach: to every later agent and every obstacle
    order = {agent.id: index for index, agent in enumerate(scenario.agents)}
    closest = np.full(len(order), np.inf)
    for pair in expected.pairs:
        first = order[pair.first]
        if order.get(pair.second, len(order)) > first:
            ratio = pair.min_distance / pair.protected_radius
            closest[first] = min(closest[first], ratio)
    np.testing.assert_allclose(flight.closest_ratio, closest, rtol=1e-9)
    assert np.min(flight.closest_ratio) == flight.min_separation_ratio


def test_closest_ratio_is_exact_out_to_one_and_a_half_protected_radii() -> None:
    # three UAVs in line abreast, flying straight east: 32 m and 42 m apart (1.07 b and
    # 1.4 b); the second pair lies two cells of the violation search apart
    agents = tuple(
        AgentSpec(
            id=f"a{index}",
            start=(0.0, north),
            goal=(3000.0, north),
            airspeed=15.0,
            protected_radius=30.0,
        ).with_guidance({"method": "none"})
        for index, north in enumerate((0.0, 32.0, 74.0))
    )
    scenario = Scenario(name="abreast", duration=20.0, dt=0.1, agents=agents, obstacles=())
    flight = CompiledFlight(
        World.from_scenario(scenario), cutoff_tolerance=1e-3, count_violations=True
    )
    assert flight.min_separation_ratio == math.inf  # nothing checked yet
    flight.advance(50)
    flight.finish()
    np.testing.assert_allclose(flight.closest_ratio[:2], [32.0 / 30.0, 42.0 / 30.0], rtol=1e-9)
    assert flight.closest_ratio[2] == np.inf  # no higher-numbered body
    assert flight.violations == 0
    assert separation.CLOSEST_EXACT > 42.0 / 30.0


def test_advance_counts_violations_as_step_does() -> None:
    world = World.from_scenario(_crowd(9, 8, 2, {"method": "none"}))
    stepped = CompiledFlight(world, cutoff_tolerance=1e-3, count_violations=True)
    advanced = CompiledFlight(world, cutoff_tolerance=1e-3, count_violations=True)
    for _ in range(300):
        stepped.step()
    advanced.advance(300)
    stepped.finish()
    advanced.finish()
    assert stepped.violations > 0
    assert advanced.violated_pairs == stepped.violated_pairs
    assert advanced.min_separation_ratio == stepped.min_separation_ratio
    np.testing.assert_array_equal(advanced.state.position, stepped.state.position)


# ------------------------------------------------------------- batches of runs (campaigns)


def _encounter_world(count: int, max_steps: int = 10_000) -> World:
    from wingfield.bench.cases import encounter_world

    return encounter_world(count, max_steps)


def _batch_world() -> World:
    """Three runs of three UAVs and a moving obstacle, each run of its own length."""
    runs = []
    for seed, duration in ((31, 40.0), (32, 25.0), (33, 90.0)):
        runs.append(World.from_scenario(_crowd(seed, 3, 1, duration=duration)))
    every = np.arange(3, dtype=np.int64)
    arrays = ("start", "goal", "course", "airspeed", "goal_radius", "radius")
    arrays += ("obstacle_start", "obstacle_velocity", "n_steps")
    stacked = {name: np.concatenate([getattr(run, name) for run in runs]) for name in arrays}
    return World(
        **stacked, dt=0.1, laws=((build_law(), every),), vehicles=((build_vehicle(), every),)
    )


def _fly_with_metrics(flight: Any, world: World, compiled_kernel: bool) -> RunningMetrics:
    metrics = RunningMetrics.empty(world.n_runs, world.n_agents, world.n_obstacles)
    if compiled_kernel:
        flight.track_metrics(metrics)
        flight.advance(int(world.n_steps.max()))
    else:
        while flight.steps_done < world.n_steps.max() and flight.active.any():
            metrics.update(flight.step())
    return metrics


def test_batch_flight_and_its_metrics_equal_the_numpy_engine_run_by_run() -> None:
    world = _batch_world()
    reference = NumpyFlight(world)
    expected = _fly_with_metrics(reference, world, False)
    flight = CompiledFlight(world)
    got = _fly_with_metrics(flight, world, True)
    np.testing.assert_array_equal(flight.steps_flown, reference.steps_flown)
    assert flight.steps_flown[1] == world.n_steps[1]  # the short run ended first
    assert np.any(flight.reached)
    assert np.max(np.abs(flight.state.position - reference.state.position)) < 1e-9
    np.testing.assert_array_equal(flight.reached, reference.reached)
    np.testing.assert_allclose(flight.time_to_goal, reference.time_to_goal, atol=1e-9)
    assert got.pairs == expected.pairs
    assert np.all(np.isfinite(got.separation))
    np.testing.assert_allclose(got.separation, expected.separation, rtol=0.0, atol=1e-9)
    np.testing.assert_allclose(got.path_length, expected.path_length, rtol=1e-12)
    np.testing.assert_allclose(got.max_bank, expected.max_bank, rtol=0.0, atol=1e-12)
    np.testing.assert_array_equal(got.reversals, expected.reversals)
    np.testing.assert_array_equal(got.last_sign, expected.last_sign)
    assert np.any(got.reversals > 0)


def test_encounter_batch_equals_each_encounter_flown_alone() -> None:
    # the campaigns' batch of two-UAV encounters: each run as its scenario flies alone
    world = _encounter_world(3)
    flight = CompiledFlight(world)
    metrics = _fly_with_metrics(flight, world, True)
    assert flight.reached.all()
    for index in range(world.n_runs):
        start, goal = world.start[index], world.goal[index]
        scenario = Scenario(
            name="pair",
            duration=float(world.n_steps[index]) * world.dt,
            dt=world.dt,
            agents=tuple(
                AgentSpec(
                    id=f"u{k}",
                    start=tuple(start[k]),
                    goal=tuple(goal[k]),
                    airspeed=float(world.airspeed[index, k]),
                    protected_radius=float(world.radius[index, k]),
                )
                for k in range(2)
            ),
        )
        # runs never interact: the scenario flown alone on the compiled engine, bit for bit
        trajectory = simulate(scenario, engine="compiled")
        assert flight.steps_flown[index] == trajectory.time.size - 1
        np.testing.assert_array_equal(trajectory.position[-1], flight.state.position[index])
        np.testing.assert_array_equal(flight.reached[index], trajectory.reached)
        np.testing.assert_array_equal(flight.time_to_goal[index], trajectory.time_to_goal)
        ratio = metrics.separation[index, 0] / world.radius[index, 0]
        assert ratio == pytest.approx(scenario_metrics(trajectory).min_separation_ratio, rel=1e-9)
        if index == 0:
            # and as the numpy engine flies it
            expected = simulate(scenario, engine="numpy")
            assert expected.time.size == trajectory.time.size
            assert np.max(np.abs(expected.position - trajectory.position)) < 1e-9
            np.testing.assert_allclose(expected.time_to_goal, trajectory.time_to_goal, atol=1e-9)


def test_selected_runs_fly_on_as_they_would_have_in_the_batch() -> None:
    world = _batch_world()
    whole = CompiledFlight(world)
    whole.advance(100)
    chosen = whole.select(np.array([2, 0]))
    assert chosen.steps_done == 100
    whole.advance(300)
    chosen.advance(300)
    np.testing.assert_array_equal(chosen.state.position, whole.state.position[[2, 0]])
    np.testing.assert_array_equal(chosen.reached, whole.reached[[2, 0]])
    np.testing.assert_array_equal(chosen.steps_flown, whole.steps_flown[[2, 0]])


# --------------------------------------------------------------------------- large swarms


def _large_swarm(seed: int, n_agents: int, *, mixed: bool = False, side: float = 5000.0) -> World:
    """Random traffic of ``n_agents`` (at least ``RANGES_FROM``) in a square (one run).

    A tenth of the UAVs have their goal 40 m ahead, so they arrive within a few steps
    and must then no longer be seen; ``mixed`` gives them different radii.
    """
    rng = np.random.default_rng(seed)
    start = rng.uniform(0.0, side, (n_agents, 2))
    goal = rng.uniform(0.0, side, (n_agents, 2))
    soon = rng.uniform(size=n_agents) < 0.1
    heading = np.arctan2(goal[:, 1] - start[:, 1], goal[:, 0] - start[:, 0])
    goal[soon] = start[soon] + 40.0 * np.stack((np.cos(heading), np.sin(heading)), axis=1)[soon]
    radius = rng.uniform(20.0, 40.0, n_agents) if mixed else np.full(n_agents, 30.0)
    vehicle = build_vehicle()
    every = np.arange(n_agents, dtype=np.int64)
    return World(
        start=start[None],
        goal=goal[None],
        course=heading[None],
        airspeed=np.full((1, n_agents), 15.0),
        goal_radius=np.full((1, n_agents), default_goal_radius(vehicle, 15.0)),
        radius=radius[None],
        obstacle_start=np.zeros((1, 0, 2)),
        obstacle_velocity=np.zeros((1, 0, 2)),
        n_steps=np.array([6000], dtype=np.int64),
        dt=0.1,
        laws=((build_law(), every),),
        vehicles=((vehicle, every),),
    )


def _fly_steps(flight: Any, steps: int) -> tuple[np.ndarray, np.ndarray]:
    commands = []
    for _ in range(steps):
        flight.step()
        commands.append(flight.last_command.copy())
    return flight.state.position.copy(), np.array(commands)


@pytest.fixture
def short_skin(monkeypatch: pytest.MonkeyPatch) -> None:
    """A skin of 5 m for UAVs of 15 m/s at 0.1 s: the ranges are rebuilt every few steps."""
    monkeypatch.setattr(compiled, "SKIN_STEPS", 5.0 / 1.5)


@pytest.mark.usefixtures("short_skin")
@pytest.mark.parametrize("mixed", [False, True])
def test_neighbour_ranges_give_the_same_steps_as_the_cell_grid(
    mixed: bool, monkeypatch: pytest.MonkeyPatch
) -> None:
    world = _large_swarm(4, compiled.RANGES_FROM + 88, mixed=mixed)
    ranged = CompiledFlight(world, cutoff_tolerance=1e-3)
    with monkeypatch.context() as patch:
        patch.setattr(compiled, "RANGES_FROM", 10**9)
        grid = CompiledFlight(world, cutoff_tolerance=1e-3)
    assert grid._search.mode == SearchMode.GRID
    assert ranged._search.mode == (SearchMode.RANGES if mixed else SearchMode.PAIRS)
    steps = 40
    grid_position, grid_commands = _fly_steps(grid, steps)
    ranged_position, ranged_commands = _fly_steps(ranged, steps)
    assert 5 < ranged.range_builds < steps
    assert grid.range_builds == 0
    assert 0 < int(ranged.reached.sum()) < world.n_agents
    np.testing.assert_array_equal(ranged.active, grid.active)
    # the same bodies, summed in another order: rounding only
    assert np.max(np.abs(ranged_commands - grid_commands)) < 1e-9
    assert np.max(np.abs(ranged_position - grid_position)) < TRAJECTORY_TOLERANCE


def test_each_pair_once_gives_the_same_steps_as_each_agent_its_own_pairs() -> None:
    world = _large_swarm(6, compiled.RANGES_FROM + 40)
    once = CompiledFlight(world, cutoff_tolerance=1e-3)
    twice = CompiledFlight(world, cutoff_tolerance=1e-3)
    assert once._search.mode == SearchMode.PAIRS
    # some pairs start within the near boost's reach: the boost is part of the odd pair
    law = world.laws[0][0]
    start = world.start[0]
    gap = np.linalg.norm(start[:, None] - start[None], axis=-1)
    reach = law.repulsion.near_reach * 30.0  # type: ignore[attr-defined]
    assert law.repulsion.near_boost > 0.0  # type: ignore[attr-defined]
    assert np.sum(gap[np.triu_indices(gap.shape[0], 1)] < reach) >= 5
    # (the search mode is chosen from the world; only a test turns the pair-once pass off)
    twice._search = twice._search._replace(mode=int(SearchMode.RANGES))
    once_position, once_commands = _fly_steps(once, 30)
    twice_position, twice_commands = _fly_steps(twice, 30)
    assert np.max(np.abs(once_commands - twice_commands)) < 1e-9
    assert np.max(np.abs(once_position - twice_position)) < TRAJECTORY_TOLERANCE
    assert np.any(once_commands != 0.0)


def test_cutoff_searches_fly_the_exact_law_where_every_body_lies_within_the_cutoff(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    # 520 UAVs in a 1 km square: every pair within the cutoff (1.6 km), so the neighbour
    # ranges (from RANGES_FROM UAVs) and the cell grid (below) find every body
    world = _large_swarm(3, compiled.RANGES_FROM + 8, side=1000.0)
    exact = CompiledFlight(world)
    ranged = CompiledFlight(world, cutoff_tolerance=1e-3)
    with monkeypatch.context() as patch:
        patch.setattr(compiled, "RANGES_FROM", 10**9)
        grid = CompiledFlight(world, cutoff_tolerance=1e-3)
    assert exact._search.mode == SearchMode.RUNS
    assert ranged._search.mode == SearchMode.PAIRS and grid._search.mode == SearchMode.GRID
    expected_position, expected_commands = _fly_steps(exact, 30)
    for flight in (ranged, grid):
        position, commands = _fly_steps(flight, 30)
        assert np.max(np.abs(commands - expected_commands)) < 1e-9
        assert np.max(np.abs(position - expected_position)) < TRAJECTORY_TOLERANCE
        np.testing.assert_array_equal(flight.reached, exact.reached)
    assert np.any(exact.reached)


def _flight_state(flight: Any, *, command: bool = True) -> list[object]:
    held = [flight.last_command] if command else []
    return [
        *held,
        *flight.state,
        flight._memory.east,
        flight._memory.north,
        flight.active,
        flight.reached,
        flight.time_to_goal,
        flight.steps_done,
        flight.steps_flown,
        flight.range_builds,
    ]


@pytest.mark.usefixtures("short_skin")
@pytest.mark.parametrize(
    ("n_agents", "tolerance"),
    [(compiled.RANGES_FROM + 30, 1e-3), (60, 1e-3), (40, None)],
    ids=["ranges", "grid", "exact"],
)
def test_advance_flies_the_same_steps_as_step_to_the_last_bit(
    n_agents: int, tolerance: float | None
) -> None:
    world = _large_swarm(8, n_agents)
    stepped = CompiledFlight(world, cutoff_tolerance=tolerance)
    advanced = CompiledFlight(world, cutoff_tolerance=tolerance)
    for _ in range(45):
        stepped.step()
    advanced.step()
    advanced.advance(0)
    advanced.advance(44)
    assert 0 < int(advanced.reached.sum()) < n_agents
    # a few metres of skin: the ranges are rebuilt inside the compiled steps
    ranges = n_agents >= compiled.RANGES_FROM
    assert (advanced.range_builds > 5) is ranges
    for expected, actual in zip(_flight_state(stepped), _flight_state(advanced), strict=True):
        np.testing.assert_array_equal(actual, expected)
    with pytest.raises(ValueError, match="steps must be at least 0, got -1"):
        advanced.advance(-1)


def test_advance_past_every_arrival_leaves_the_swarm_frozen() -> None:
    world = _large_swarm(9, 12)
    flight = CompiledFlight(world, cutoff_tolerance=1e-3)
    flight.advance(int(world.n_steps[0]))
    assert flight.reached.all() and not flight.active.any()
    # it stopped at the step after the last arrival
    last_arrival = float(np.max(flight.time_to_goal))
    assert (flight.steps_done - 1) * world.dt - 1e-9 <= last_arrival
    assert last_arrival <= flight.steps_done * world.dt + 1e-9
    assert flight.steps_done < world.n_steps[0]
    assert flight.steps_flown[0] == flight.steps_done
    frozen = [np.copy(value) for value in _flight_state(flight, command=False)]
    flight.advance(50)
    record = flight.step()
    assert not record.alive.any() and np.all(record.after == record.before)
    for before, after in zip(frozen, _flight_state(flight, command=False), strict=True):
        np.testing.assert_array_equal(after, before)
    # nothing flew the last steps: no command was held
    np.testing.assert_array_equal(flight.last_command, 0.0)
    assert np.all(np.isfinite(flight.time_to_goal))


@pytest.mark.skipif(
    numba.config.NUMBA_NUM_THREADS < 2, reason="needs at least two threads"
)  # fmt: skip
@pytest.mark.parametrize("case", ["pairs", "ranges", "runs"])
def test_flights_are_the_same_on_one_thread_and_two(case: str) -> None:
    if case == "runs":
        # a campaign batch of 300 encounters (600 UAV slots, in parallel over blocks),
        # each UAV starting off its course to its goal, so that it turns
        world = _encounter_world(300, 400)
        world = replace(world, course=world.course + 0.6)
        options: dict[str, Any] = {}
    else:
        world = _large_swarm(7, compiled.RANGES_FROM + 10, mixed=case == "ranges")
        options = {"cutoff_tolerance": 1e-3}
    results = [
        _fly_steps(CompiledFlight(world, threads=threads, **options), 25) for threads in (1, 2)
    ]
    np.testing.assert_array_equal(results[0][0], results[1][0])
    np.testing.assert_array_equal(results[0][1], results[1][1])
    assert np.any(results[0][1] != 0.0)


def test_the_thread_count_is_restored_after_each_step() -> None:
    before = numba.get_num_threads()
    world = World.from_scenario(load_scenario("four-uav-crossing", ["duration_s=2"]))
    flight = CompiledFlight(world, threads=1)
    flight.advance(5)
    assert numba.get_num_threads() == before


# ----------------------------------------------------------- threads, spin and the cache


@pytest.mark.parametrize(
    ("given", "policy"),
    [
        ({}, (None, "3000")),
        ({"OMP_WAIT_POLICY": "PASSIVE"}, ("PASSIVE", None)),
        ({"OMP_WAIT_POLICY": "ACTIVE"}, ("ACTIVE", None)),
        ({"GOMP_SPINCOUNT": "300000"}, (None, "300000")),
    ],
)
def test_kernels_spin_briefly_unless_the_environment_chooses(
    given: dict[str, str], policy: tuple[str | None, str | None]
) -> None:
    import os
    import subprocess
    import sys

    environment = {
        key: value
        for key, value in os.environ.items()
        if key not in ("OMP_WAIT_POLICY", "GOMP_SPINCOUNT")
    }
    environment.update(given)
    code = (
        "import os, wingfield.kernels; "
        "print(os.environ.get('OMP_WAIT_POLICY'), os.environ.get('GOMP_SPINCOUNT'))"
    )
    completed = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=environment, check=True
    )
    assert completed.stdout.split() == [str(value) for value in policy]


def test_a_fresh_compilation_and_the_cached_step_fly_the_same_flight(tmp_path: Path) -> None:
    # numba re-optimises parallel code it loads from its cache; the step must not let that
    # change a rounding (with fused multiply-adds it did, and a crowd flew another flight)
    import os

    from kernel_warmup import fly, warmed_flight

    warmed = warmed_flight()
    if warmed is not None and warmed[1] == 0:
        # the parallel run's warm-up compiled the step into the empty cache: fly it from there
        fresh, fresh_hits = warmed
        cached, cached_hits = fly(dict(os.environ))
    else:
        environment = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path))
        fresh, fresh_hits = fly(environment)
        cached, cached_hits = fly(environment)
    assert fresh_hits == 0 and cached_hits >= 1  # compiled, then loaded
    assert fresh == cached
