"""``wingfield reproduce``: the figures, the report, and the committed docs/reproduction.md.

The report is written again and held to the committed one: the same words and claims,
and every number within one unit of its last printed digit (the flights are the same;
a number printed on the edge of a rounding may land on either side of it on another CPU).
"""

from __future__ import annotations

import math
import re
from decimal import Decimal
from pathlib import Path

import numpy as np
import pytest

from wingfield.fields import ellipse_force
from wingfield.fields.cauchy import adaptive_gains, closing_cosine, relative_velocity_angle
from wingfield.guidance import CauchyRepulsion
from wingfield.io import load_scenario
from wingfield.reports.comparisons import fly, fly_all, force_peak_distance, with_guidance
from wingfield.reports.reproduction import (
    FIGURES,
    KHATIB,
    NO_SUPPRESSION,
    ReproductionResult,
    reproduce,
)

DOCS = Path(__file__).resolve().parents[1] / "docs"
PAPER_FIGURES = ("fig1a", "fig1b", "fig2", "fig3", "fig4a", "fig4b", "fig5", "fig6a", "fig6b")
#: A decimal number, or a fraction such as ``3/4`` (compared exactly).
NUMBER = re.compile(r"\d+/\d+|-?\d+(?:\.\d+)?")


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
    plain = {"head_on_tie_break": False, "reference_radius": 0.0, "near_boost": 0.0}
    circle = CauchyRepulsion(contours=contours, **plain)  # type: ignore[arg-type]
    mask = np.ones((40, 1))
    got = circle.force(rel_pos[:, None], rel_vel[:, None], b[:, None], mask)
    k_rep, a = adaptive_gains(closing_cosine(rel_pos, rel_vel), b)
    radius = b if contours == "circular" else a
    theta = relative_velocity_angle(rel_pos, rel_vel)
    expected = ellipse_force(rel_pos, theta, radius, radius, k_rep)
    np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-15)
    # and a circle does differ from the ellipse
    ellipse = CauchyRepulsion().force(rel_pos[:, None], rel_vel[:, None], b[:, None], mask)
    assert not np.allclose(got, ellipse)


def test_flights_do_not_depend_on_the_number_of_workers() -> None:
    scenario = load_scenario("head-on", ["duration_s=40"])
    jobs = [(scenario, ("default", {})), (scenario, KHATIB), (scenario, NO_SUPPRESSION)]
    # repr: a flight that never arrives has a NaN arrival time, and NaN != NaN
    assert repr(fly_all(jobs, workers=1)) == repr(fly_all(jobs, workers=2))


def test_with_guidance_changes_every_agent() -> None:
    scenario = with_guidance(load_scenario("four-uav-crossing"), {"form": "paper"})
    assert {agent.guidance.repulsion.form for agent in scenario.agents} == {"paper"}
    flight, trajectory = fly(load_scenario("head-on", ["duration_s=30"]))
    assert flight.agents == 1 and trajectory.time[-1] == pytest.approx(30.0)


def words_and_numbers(text: str) -> tuple[str, list[str]]:
    """The text with every number replaced by ``#``, and the numbers in order."""
    return NUMBER.sub("#", text), NUMBER.findall(text)


def same_number(written: str, committed: str) -> bool:
    """Fractions and integers exactly; decimals within one unit of the last digit."""
    if "/" in written or "/" in committed or "." not in committed:
        return written == committed
    unit = Decimal(1).scaleb(Decimal(committed).as_tuple().exponent)  # type: ignore[arg-type]
    return abs(Decimal(written) - Decimal(committed)) <= unit


def test_numbers_compare_within_a_unit_of_the_last_digit() -> None:
    assert same_number("2.81", "2.82") and same_number("67.1", "67.0")
    assert not same_number("2.80", "2.82") and not same_number("3/4", "4/4")
    assert not same_number("12", "13")
    assert words_and_numbers("min sep 2.81 at 3/4, 12 s") == (
        "min sep # at #, # s",
        ["2.81", "3/4", "12"],
    )


@pytest.fixture(scope="module")
def reproduced(tmp_path_factory: pytest.TempPathFactory) -> ReproductionResult:
    return reproduce(tmp_path_factory.mktemp("reproduction"), workers=2)


def test_reproduce_writes_every_figure(reproduced: ReproductionResult) -> None:
    folder = reproduced.report.parent
    for prefix in FIGURES:
        image = folder / f"{prefix}.png"
        assert image in reproduced.figures, prefix
        assert image.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", prefix
        assert image.stat().st_size > 10_000
        assert (DOCS / f"{prefix}.png").exists(), f"commit docs/{prefix}.png"


def test_reproduce_writes_the_committed_report_to_its_last_digits(
    reproduced: ReproductionResult,
) -> None:
    written_words, written_numbers = words_and_numbers(reproduced.report.read_text("utf-8"))
    committed_words, committed_numbers = words_and_numbers(
        (DOCS / "reproduction.md").read_text(encoding="utf-8")
    )
    # the same claims, verdicts, tables and prose
    assert written_words.splitlines() == committed_words.splitlines()
    assert len(written_numbers) == len(committed_numbers)
    differing = [
        (index, mine, theirs)
        for index, (mine, theirs) in enumerate(
            zip(written_numbers, committed_numbers, strict=True)
        )
        if not same_number(mine, theirs)
    ]
    assert differing == []


def test_reproduce_report_states_what_the_flights_measured(reproduced: ReproductionResult) -> None:
    written = reproduced.report.read_text(encoding="utf-8")
    # the paper's promises on head-on and narrow-gap, and the classic APF baseline
    flights = {(f.scenario, f.variant): f for f in reproduced.flights}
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
