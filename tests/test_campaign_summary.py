"""Campaign statistics: Wilson interval, paired risk ratio with zero counts, volumes."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wingfield.campaign import CampaignSpec, paired_risk_ratio, summarize, wilson_interval
from wingfield.viz.campaign_plots import binned_violation_rates, fault_risk_ratios


def test_wilson_interval_brackets_the_rate_and_narrows_with_runs() -> None:
    for successes, trials in ((0, 10), (3, 10), (10, 10), (30, 100), (300, 1000)):
        low, high = wilson_interval(successes, trials)
        assert 0.0 <= low <= successes / trials <= high <= 1.0
    assert np.diff(wilson_interval(300, 1000))[0] < np.diff(wilson_interval(30, 100))[0]
    # the textbook value for 0 of 10
    assert wilson_interval(0, 10)[1] == pytest.approx(0.2775, abs=1e-4)


def test_risk_ratio_is_the_ratio_of_the_paired_counts() -> None:
    rng = np.random.default_rng(0)
    plain = rng.random(2000) < 0.3
    avoid = plain & (rng.random(2000) < 0.2)
    result = paired_risk_ratio(avoid, plain, 1000, 5)
    assert result["risk_ratio"] == pytest.approx(avoid.sum() / plain.sum())
    low, high = result["risk_ratio_95"]
    assert low < result["risk_ratio"] < high
    assert low > 0.12 and high < 0.28
    assert paired_risk_ratio(avoid, plain, 1000, 5) == result  # seeded


def test_risk_ratio_with_zero_counts() -> None:
    nothing = np.zeros(50, dtype=bool)
    some = np.arange(50) < 5
    undefined = paired_risk_ratio(some, nothing, 200, 1)
    assert undefined["risk_ratio"] is None and undefined["risk_ratio_95"] is None
    perfect = paired_risk_ratio(nothing, some, 200, 1)
    assert perfect["risk_ratio"] == 0.0
    low, high = perfect["risk_ratio_95"]
    assert low == 0.0
    assert high == pytest.approx(wilson_interval(0, 50)[1] / 0.1)


def _runs(n: int) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(3)
    plain_separation = rng.uniform(0.0, 200.0, n)
    separation = plain_separation + rng.uniform(0.0, 60.0, n)
    return {
        "run_id": np.arange(n),
        "min_separation_m": separation,
        "unmitigated_min_separation_m": plain_separation,
        "violated": separation < 30.0,
        "unmitigated_violated": plain_separation < 30.0,
        "reached": np.ones(n, dtype=bool),
        "unmitigated_reached": np.ones(n, dtype=bool),
        "extra_path_m": rng.uniform(0, 50, n),
        "max_bank_deg": rng.uniform(0, 35, n),
        "bank_reversals": rng.integers(0, 5, n),
        "position_noise_m": rng.choice([0.0, 12.0], n),
    }


def test_summary_counts_volumes_and_stays_json_finite() -> None:
    spec = CampaignSpec(name="s", runs=500, seed=1, volumes=(("near", 50.0), ("far", 150.0)))
    runs = _runs(500)
    summary = summarize(spec, runs)
    assert summary["completed"] == 500
    assert summary["violations"] == int(runs["violated"].sum())
    near = summary["volumes"]["near"]
    assert near["count"] == int((runs["min_separation_m"] < 50.0).sum())
    assert near["unmitigated_count"] == int((runs["unmitigated_min_separation_m"] < 50.0).sum())
    assert summary["min_separation_m"]["q0.5"] == pytest.approx(
        np.median(runs["min_separation_m"])
    )

    def finite(value: object) -> bool:
        if isinstance(value, dict):
            return all(finite(item) for item in value.values())
        if isinstance(value, list):
            return all(finite(item) for item in value)
        return not isinstance(value, float) or math.isfinite(value)

    assert finite(summary)
    assert summarize(spec, {})["completed"] == 0


def test_binned_rates_and_per_level_risk_ratios() -> None:
    runs = _runs(400)
    edges = np.array([0.0, 100.0, 200.0])
    _, rates, counts = binned_violation_rates(
        runs["unmitigated_min_separation_m"], runs["unmitigated_violated"], edges
    )
    assert counts.sum() == 400
    assert rates[1] == 0.0 and rates[0] > 0.0
    rows = fault_risk_ratios(runs, "position_noise_m", 200, 1)
    assert [row["level"] for row in rows] == [0.0, 12.0]
    assert sum(row["runs"] for row in rows) == 400


def test_summary_splits_the_violations_into_avoidable_and_unavoidable() -> None:
    spec = CampaignSpec(name="s", runs=400, seed=1)
    runs = _runs(400)
    assert "avoidable_violations" not in summarize(spec, runs)
    # every other violation found an escape; runs kept clear are avoidable by their flight
    violated = np.flatnonzero(runs["violated"])
    avoidable = np.ones(400, dtype=bool)
    avoidable[violated[::2]] = False
    summary = summarize(spec, {**runs, "avoidable": avoidable})
    assert summary["unavoidable_violations"] == violated[::2].size
    assert summary["avoidable_violations"] == violated.size - violated[::2].size
    assert (
        summary["avoidable_violations"] + summary["unavoidable_violations"]
        == (summary["violations"])
    )
