"""``wingfield reproduce``: the figures, the report, and the committed docs/reproduction.md."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest

from wingfield.analysis.comparisons import fly, fly_all, force_peak_distance, with_guidance
from wingfield.fields import ellipse_force
from wingfield.fields.cauchy import adaptive_gains, closing_cosine, relative_velocity_angle
from wingfield.guidance import GuidanceParams, repulsive_force
from wingfield.io import load_scenario
from wingfield.reproduce import FIGURES, KHATIB, NO_SUPPRESSION, reproduce

DOCS = Path(__file__).resolve().parents[1] / "docs"
PAPER_FIGURES = ("fig1a", "fig1b", "fig2", "fig3", "fig4a", "fig4b", "fig5", "fig6a", "fig6b")


def test_every_figure_of_the_paper_has_a_prefix() -> None:
    assert set(PAPER_FIGURES) <= set(FIGURES)


@pytest.mark.parametrize("gamma", [0.34, 1.0 / 3.0, 1.0, 2.5])
def test_force_peak_matches_the_closed_form(gamma: float) -> None:
    distance, peak = force_peak_distance(gamma)
    expected = 1.0 / math.sqrt(3.0 * gamma)
    assert distance == pytest.approx(expected, abs=2e-5)
    assert peak == pytest.approx(2.0 * expected / (1.0 + gamma * expected**2) ** 2, rel=1e-8)


@pytest.mark.parametrize("contours", ["circular", "circular-major"])
def test_circular_contours_use_circles_with_the_adaptive_amplitude(contours: str) -> None:
    rng = np.random.default_rng(5)
    rel_pos = rng.normal(scale=60.0, size=(40, 2))
    rel_vel = rng.normal(scale=15.0, size=(40, 2))
    b = rng.uniform(5.0, 60.0, size=40)
    params = GuidanceParams(
        contours=contours, head_on_tie_break=False, reference_radius=0.0, near_boost=0.0
    )
    got = repulsive_force(rel_pos[:, None], rel_vel[:, None], b[:, None], np.ones((40, 1)), params)
    k_rep, a = adaptive_gains(closing_cosine(rel_pos, rel_vel), b)
    radius = b if contours == "circular" else a
    theta = relative_velocity_angle(rel_pos, rel_vel)
    expected = ellipse_force(rel_pos, theta, radius, radius, k_rep)
    np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-15)
    # and a circle does differ from the ellipse
    ellipse = repulsive_force(
        rel_pos[:, None], rel_vel[:, None], b[:, None], np.ones((40, 1)), GuidanceParams()
    )
    assert not np.allclose(got, ellipse)


def test_flights_do_not_depend_on_the_number_of_workers() -> None:
    scenario = load_scenario("head-on", ["duration_s=40"])
    jobs = [(scenario, ("default", {})), (scenario, KHATIB), (scenario, NO_SUPPRESSION)]
    # repr: a flight that never arrives has a NaN arrival time, and NaN != NaN
    assert repr(fly_all(jobs, workers=1)) == repr(fly_all(jobs, workers=2))


def test_with_guidance_changes_every_agent() -> None:
    scenario = with_guidance(load_scenario("four-uav-crossing"), {"form": "paper"})
    assert {agent.guidance.form for agent in scenario.agents} == {"paper"}
    flight, trajectory = fly(load_scenario("head-on", ["duration_s=30"]))
    assert flight.agents == 1 and trajectory.time[-1] == pytest.approx(30.0)


def _numbers(text: str) -> list[str]:
    return re.findall(r"-?\d+\.\d+|\d+/\d+", text)


def test_reproduce_writes_every_figure_and_the_committed_report(tmp_path: Path) -> None:
    """The committed docs/reproduction.md is what the command writes (all its numbers)."""
    result = reproduce(tmp_path, workers=2)
    for prefix in FIGURES:
        image = tmp_path / f"{prefix}.png"
        assert image.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", prefix
        assert image.stat().st_size > 10_000
    written = result.report.read_text(encoding="utf-8")
    committed = (DOCS / "reproduction.md").read_text(encoding="utf-8")
    assert _numbers(written) == _numbers(committed)
    assert written == committed
    for prefix in FIGURES:
        assert (DOCS / f"{prefix}.png").exists(), f"commit docs/{prefix}.png"

    # the paper's promises on head-on and narrow-gap, and the classic APF baseline
    flights = {(f.scenario, f.variant): f for f in result.flights}
    assert flights[("head-on", "default")].kept
    assert flights[("narrow-gap", "default")].kept
    khatib_kept = [flights[(name, KHATIB[0])].kept for name in ("head-on", "narrow-gap")]
    if all(khatib_kept):
        assert "It does not fail on head-on or narrow-gap" in written
    else:
        assert "It fails on" in written
    # the jitter claim quotes the measured flights
    on = flights[("dense-traffic", "default")]
    off = flights[("dense-traffic", NO_SUPPRESSION[0])]
    assert on.violations <= off.violations
    assert f"{off.reversals_per_min / on.reversals_per_min:.1f}x fewer reversals" in written
