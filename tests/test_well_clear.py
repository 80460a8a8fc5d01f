"""The alerting and well-clear figures against hand-computed straight-line encounters."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from wingfield.io.scenario_file import load_scenario
from wingfield.metrics import pair_metrics
from wingfield.metrics.well_clear import (
    WellClearVolume,
    alerting_figures,
    first_loss_of_well_clear,
    loses_well_clear,
)
from wingfield.sim import simulate


def _one(position, velocity, dmod=120.0, lookahead=60.0):
    figures = alerting_figures([position], [velocity], dmod, lookahead)
    return {name: float(value[0]) for name, value in figures._asdict().items()}


def test_a_head_on_pair_offset_40_m_meets_in_20_s_at_40_m():
    figures = _one((-600.0, 40.0), (30.0, 0.0))
    assert figures["range"] == pytest.approx(math.hypot(600.0, 40.0))
    assert figures["time_to_cpa"] == pytest.approx(20.0)
    assert figures["distance_at_cpa"] == pytest.approx(40.0)
    assert figures["horizontal_miss_distance"] == pytest.approx(40.0)
    assert figures["closure_rate"] == pytest.approx(30.0)
    # (DMOD^2 - r^2) / (s.v) = (14400 - 361600) / -18000
    assert figures["tau_mod"] == pytest.approx(347200.0 / 18000.0)


def test_the_miss_distance_stops_at_the_look_ahead():
    # 10 s of the 20 s to the CPA: still 300 m short of it
    figures = _one((-600.0, 40.0), (30.0, 0.0), lookahead=10.0)
    assert figures["horizontal_miss_distance"] == pytest.approx(math.hypot(300.0, 40.0))
    assert figures["distance_at_cpa"] == pytest.approx(40.0)


def test_a_right_angle_crossing_on_a_collision_course():
    # own from the south flying north, the other from the west flying east, both 15 m/s
    own_position, own_velocity = np.array([0.0, -300.0]), np.array([0.0, 15.0])
    other_position, other_velocity = np.array([-300.0, 0.0]), np.array([15.0, 0.0])
    figures = _one(own_position - other_position, own_velocity - other_velocity)
    assert figures["time_to_cpa"] == pytest.approx(20.0)
    assert figures["distance_at_cpa"] == pytest.approx(0.0, abs=1e-9)
    assert figures["closure_rate"] == pytest.approx(15.0 * math.sqrt(2.0))


@pytest.mark.parametrize(
    ("position", "velocity"),
    [((100.0, 0.0), (10.0, 0.0)), ((0.0, 250.0), (3.0, 0.0)), ((80.0, -5.0), (0.0, 0.0))],
)
def test_past_or_without_closing_the_cpa_is_now_and_tau_is_infinite(position, velocity):
    figures = _one(position, velocity)
    assert figures["time_to_cpa"] == 0.0
    assert figures["distance_at_cpa"] == pytest.approx(math.hypot(*position))
    assert figures["horizontal_miss_distance"] == pytest.approx(math.hypot(*position))
    assert figures["tau_mod"] == math.inf


def test_within_dmod_closing_tau_is_zero():
    assert _one((-100.0, 0.0), (20.0, 0.0))["tau_mod"] == 0.0


def test_coincident_bodies_are_finite_and_not_well_clear():
    figures = _one((0.0, 0.0), (5.0, -3.0))
    assert figures["range"] == 0.0 and figures["time_to_cpa"] == 0.0
    assert figures["distance_at_cpa"] == 0.0
    assert loses_well_clear([0.0, 0.0], [0.0, 0.0], WellClearVolume(50.0))


def test_figures_broadcast_over_leading_axes():
    figures = alerting_figures(np.full((4, 3, 2), [-600.0, 0.0]), [30.0, 0.0], 120.0)
    assert figures.time_to_cpa.shape == (4, 3)
    np.testing.assert_allclose(figures.time_to_cpa, 20.0)


def test_loss_of_well_clear_by_distance_and_by_modified_tau():
    volume = WellClearVolume(distance=120.0, tau_mod=10.0)
    # 400 m out: closing at 40 m/s tau_mod is 9.1 s (lost), at 20 m/s 18.2 s (clear)
    lost = loses_well_clear([[-400.0, 0.0], [-400.0, 0.0]], [[40.0, 0.0], [20.0, 0.0]], volume)
    np.testing.assert_array_equal(lost, [True, False])
    # a quick closure whose CPA passes outside DMOD stays well clear
    assert not loses_well_clear([-400.0, 130.0], [40.0, 0.0], volume)
    assert loses_well_clear([-100.0, 50.0], [-40.0, 0.0], volume)  # inside DMOD


def test_first_loss_of_well_clear_on_a_straight_line():
    time = np.arange(0.0, 30.0, 0.5)
    position = np.stack((-600.0 + 30.0 * time, np.zeros_like(time)), axis=-1)
    velocity = np.broadcast_to([30.0, 0.0], position.shape)
    # the cylinder: within 120 m at t = 16 s
    assert first_loss_of_well_clear(time, position, velocity, WellClearVolume(120.0)) == 16.0
    # with tau_mod* = 10 s: (d^2 - 120^2) / (30 d) <= 10 from d = 342.1 m, t = 8.6 s
    by_time = first_loss_of_well_clear(time, position, velocity, WellClearVolume(120.0, 10.0))
    assert by_time == 9.0
    offset = position + np.array([0.0, 500.0])
    never = first_loss_of_well_clear(time, offset, velocity, WellClearVolume(120.0))
    assert math.isnan(never)


@pytest.mark.parametrize(
    ("distance", "tau", "named"),
    [(0.0, 0.0, "distance"), (math.nan, 0.0, "distance"), (50.0, -1.0, "tau_mod"),
     (50.0, math.inf, "tau_mod")],
)  # fmt: skip
def test_a_well_clear_volume_refuses_meaningless_thresholds(distance, tau, named):
    with pytest.raises(ValueError, match=named):
        WellClearVolume(distance, tau)


def test_run_pairs_carry_the_start_figures_and_the_first_loss_of_well_clear():
    scenario = load_scenario("head-on-intruder")
    trajectory = simulate(scenario, engine="numpy")
    (pair,) = pair_metrics(trajectory)
    own, intruder = scenario.agents[0], scenario.obstacles[0]
    relative = np.subtract(own.start, intruder.position)
    heading = float(trajectory.course[0, 0])
    own_velocity = own.airspeed * np.array([math.cos(heading), math.sin(heading)])
    expected = alerting_figures(relative, own_velocity - np.asarray(intruder.velocity), 120.0)
    for got, wanted in zip(pair.at_start, expected, strict=True):
        assert float(got) == pytest.approx(float(wanted))
    assert pair.well_clear == WellClearVolume(4.0 * pair.protected_radius)
    # the pair comes within 4 b of each other before its closest approach
    assert pair.min_distance < 4.0 * pair.protected_radius
    assert 0.0 < pair.first_loss_of_well_clear < pair.time_of_min_distance
    wider = pair_metrics(trajectory, WellClearVolume(8.0 * pair.protected_radius))[0]
    assert wider.first_loss_of_well_clear < pair.first_loss_of_well_clear


def test_campaign_rows_start_from_the_sampled_encounter_geometry():
    from wingfield.campaign.runs import alerting_at_start
    from wingfield.campaign.sampling import sample_batch
    from wingfield.io.campaign_file import load_campaign

    root = Path(__file__).resolve().parents[1]
    spec = load_campaign(root / "examples" / "campaigns" / "pairwise-nacp.toml")
    setup = sample_batch(spec, np.arange(200, dtype=np.int64))
    figures = alerting_at_start(setup.world)
    sampled = setup.parameters
    np.testing.assert_allclose(
        figures["at_start_time_to_cpa_s"], sampled["time_to_cpa_s"], atol=1e-9
    )
    np.testing.assert_allclose(
        figures["at_start_distance_at_cpa_m"], sampled["miss_distance_m"], atol=1e-9
    )
    own, other = sampled["own_airspeed_mps"], sampled["intruder_airspeed_mps"]
    crossing = np.radians(sampled["crossing_angle_deg"])
    closure = np.sqrt(own**2 + other**2 - 2.0 * own * other * np.cos(crossing))
    np.testing.assert_allclose(figures["at_start_closure_rate_mps"], closure, rtol=1e-9)
    # tau_mod is 0 exactly where the start lies within DMOD (slow overtaking starts close)
    start_range = np.hypot(sampled["miss_distance_m"], closure * sampled["time_to_cpa_s"])
    dmod = 4.0 * np.max(setup.world.radius[:, :2], axis=1)
    tau = figures["at_start_tau_mod_s"]
    np.testing.assert_array_equal(tau == 0.0, start_range <= dmod)
    assert np.all(tau >= 0.0) and np.any(tau == 0.0) and np.any(tau > 0.0)
    miss = figures["at_start_horizontal_miss_distance_m"]
    assert np.all(miss >= sampled["miss_distance_m"] - 1e-9)
