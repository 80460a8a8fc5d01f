"""Scenarios too long, too fine or meaningless are refused before anything is flown."""

from __future__ import annotations

import time

import pytest

from wingfield.cli import main
from wingfield.io import load_scenario
from wingfield.sim import simulate
from wingfield.sim.scenario import AgentSpec, Scenario
from wingfield.sim.simulate import MAX_RECORDED_SAMPLES, TrajectoryTooLargeError
from wingfield.validation import FieldError


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ("dt_s=1e-9", "duration_s: gives 1.5e+11 steps of 1e-09 s; at most 1e+09"),
        ("duration_s=1e8", "duration_s: gives 2e+09 steps of 0.05 s; at most 1e+09"),
        ("duration_s=1e300", "duration_s: gives 2e+301 steps"),
        ("duration_s=2e6", "duration_s = 2e+06 and dt_s = 0.05 give 4e+07 steps of 2 bodies"),
    ],
)
def test_a_run_too_long_or_too_fine_is_refused_at_once(
    override: str, message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    started = time.perf_counter()
    assert main(["run", "head-on", "--set", override]) == 2
    error = capsys.readouterr().err
    assert message in error and error.count("\n") == 1
    assert time.perf_counter() - started < 1.0


def test_simulate_refuses_a_trajectory_that_would_not_fit() -> None:
    scenario = load_scenario("head-on", ["duration_s=2e6"])
    assert scenario.recorded_samples() > MAX_RECORDED_SAMPLES
    with pytest.raises(TrajectoryTooLargeError, match="lengthen dt_s or shorten duration_s"):
        simulate(scenario)


@pytest.mark.parametrize("goal", [(0.0, 0.0), (20.0, 0.0), (0.0, -32.0)])
def test_a_goal_within_the_goal_radius_of_the_start_is_refused(goal: tuple[float, float]) -> None:
    agent = AgentSpec(id="a", start=(0.0, 0.0), goal=goal, airspeed=15.0, protected_radius=30.0)
    with pytest.raises(FieldError, match=r"agents\[0\]\.goal") as raised:
        Scenario(name="s", duration=60.0, agents=(agent,))
    assert "within the goal radius" in str(raised.value)
    # just outside the radius (32.8 m at 15 m/s and 35 deg) it flies
    far = AgentSpec(id="a", start=(0.0, 0.0), goal=(34.0, 0.0), airspeed=15.0)
    Scenario(name="s", duration=60.0, agents=(far,))


@pytest.mark.parametrize(
    ("values", "message"),
    [
        ({"runs": 1_000_000_000_000}, "c.toml: runs: must be at most 1e+09"),
        ({"runs": 100_000_000, "batch_size": 10}, "c.toml: batch_size: gives 10000000 batches"),
    ],
)
def test_a_campaign_too_large_to_book_keep_is_refused(values: dict, message: str) -> None:
    from wingfield.io.campaign_file import parse_campaign
    from wingfield.io.schema import ScenarioError

    started = time.perf_counter()
    with pytest.raises(ScenarioError, match=message.replace("+", r"\+")):
        parse_campaign({"name": "c", "seed": 1, **values}, "c.toml")
    assert time.perf_counter() - started < 1.0
