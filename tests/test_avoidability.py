"""The avoidability search: a sound lower bound on whether an encounter can be avoided."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wingfield.campaign.runs import avoidability
from wingfield.campaign.sampling import sample_batch
from wingfield.campaign.spec import CampaignSpec, PairwiseEncounter
from wingfield.metrics.avoidability import (
    EscapeFamily,
    detection_time,
    search_escape,
)
from wingfield.models import build_vehicle

VEHICLE = build_vehicle()
RADIUS = float(VEHICLE.turn_radius(15.0))  # about 33 m at 35 deg


def _encounter(intruder_position, intruder_velocity, radius=30.0, horizon=90.0, **options):
    return search_escape(
        VEHICLE,
        ((0.0, 0.0), 0.0, 15.0),
        (1200.0, 0.0),
        (np.array([intruder_position]), np.array([intruder_velocity]), np.array([radius])),
        horizon,
        **options,
    )


def test_a_head_on_intruder_seen_a_kilometre_out_is_avoided():
    escape = _encounter((1000.0, 0.0), (-15.0, 0.0))
    assert escape.avoidable
    assert escape.min_separation_ratio >= 1.0 and escape.min_separation >= 30.0
    assert escape.direction in (-1, 1) and escape.duration > 0.0
    assert escape.candidates > 100


def test_an_intruder_twice_as_fast_head_on_at_one_and_a_half_turn_radii_is_not():
    escape = _encounter((1.5 * RADIUS, 0.0), (-30.0, 0.0))
    assert not escape.avoidable
    assert escape.min_separation < 30.0


def test_a_track_that_misses_by_more_than_the_radius_needs_no_turn():
    escape = _encounter((1000.0, 80.0), (-15.0, 0.0))
    assert escape.avoidable and escape.min_separation >= 75.0


def test_the_search_starts_no_earlier_than_the_intruder_is_sensed():
    # sensed at 300 m (10 s before the CPA, closing at 30 m/s): fewer, later turns
    early = _encounter((1000.0, 0.0), (-15.0, 0.0))
    late = _encounter((1000.0, 0.0), (-15.0, 0.0), sensing_range=300.0)
    assert late.start_time >= (1000.0 - 300.0) / 30.0 - 1e-9
    assert late.candidates < early.candidates
    # sensed at 60 m, 1 s before the radius is reached: no escape
    assert not _encounter((1000.0, 0.0), (-15.0, 0.0), sensing_range=60.0).avoidable


def test_detection_time_of_straight_tracks():
    # closing at 30 m/s from 3000 m: within 2000 m after 33.3 s
    assert detection_time([0.0, 0.0], [15.0, 0.0], [[3000.0, 0.0]], [[-15.0, 0.0]], 2000.0) == (
        pytest.approx(1000.0 / 30.0)
    )
    assert detection_time([0.0, 0.0], [15.0, 0.0], [[500.0, 0.0]], [[0.0, 0.0]], 2000.0) == 0.0
    # diverging from outside the range, or passing wide of it: never
    never = detection_time([0.0, 0.0], [15.0, 0.0], [[-3000.0, 0.0]], [[-20.0, 0.0]], 2000.0)
    assert never == math.inf
    wide = detection_time([0.0, 0.0], [15.0, 0.0], [[3000.0, 2500.0]], [[-15.0, 0.0]], 2000.0)
    assert wide == math.inf
    # the first of several intruders
    both = detection_time(
        [0.0, 0.0], [15.0, 0.0], [[3000.0, 0.0], [0.0, 2600.0]], [[-15.0, 0.0], [0.0, -30.0]],
        2000.0,
    )  # fmt: skip
    # the second: |(-15 t, 2600 - 30 t)| = 2000, 1125 t^2 - 156000 t + 2.76e6 = 0
    first_root = (156000.0 - math.sqrt(156000.0**2 - 4.0 * 1125.0 * 2.76e6)) / 2250.0
    assert both == pytest.approx(first_root)


def test_without_intruders_everything_is_avoidable():
    escape = search_escape(
        VEHICLE, ((0.0, 0.0), 0.0, 15.0), (500.0, 0.0),
        (np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0)), 60.0,
    )  # fmt: skip
    assert escape.avoidable and escape.candidates == 0


@pytest.mark.parametrize(
    ("options", "named"),
    [({"start_spacing": 0.0}, "start_spacing"), ({"heading_changes": ()}, "heading_changes"),
     ({"heading_changes": (-0.1,)}, "heading_changes"), ({"step": 0.0}, "step")],
)  # fmt: skip
def test_an_escape_family_refuses_an_empty_or_negative_grid(options, named):
    with pytest.raises(ValueError, match=named):
        EscapeFamily(**options)


def test_a_campaign_searches_the_violated_runs_and_trusts_the_flights_that_kept_clear():
    spec = CampaignSpec(
        name="t", runs=6, seed=3,
        encounter=PairwiseEncounter(
            own_airspeed=(15.0, 15.0), intruder_airspeed=(30.0, 30.0),
            crossing_angle=(math.pi, math.pi), miss_distance=(0.0, 0.0),
            time_to_cpa=(30.0, 30.0), avoidability=True,
        ),
    )  # fmt: skip
    world = sample_batch(spec, np.arange(6, dtype=np.int64)).world
    violated = np.array([True, False, True, False, False, False])
    columns = avoidability(world, violated, 2000.0)
    # head-on, seen 2000 m out: both searched runs escape; the others are not searched
    np.testing.assert_array_equal(columns["avoidable"], [True] * 6)
    searched = columns["best_escape_min_separation_m"]
    assert np.all(searched[violated] >= 30.0)
    assert np.all(np.isnan(searched[~violated]))
    # sensed only 60 m out, 1.3 s before the collision: no escape
    blind = avoidability(world, violated, 60.0)
    np.testing.assert_array_equal(blind["avoidable"], ~violated)


@pytest.mark.parametrize("value", [-5, 0, "far", float("inf")])
def test_a_campaign_file_refuses_a_bad_sensing_range_naming_the_key(value):
    from wingfield.io.campaign_file import parse_campaign
    from wingfield.io.schema import ScenarioError

    data = {"name": "c", "runs": 4, "seed": 1, "encounter": {"sensing_range_m": value}}
    with pytest.raises(ScenarioError, match=r"c\.toml: encounter\.sensing_range_m"):
        parse_campaign(data, "c.toml")
