"""The sampled velocity-obstacle law: its geometry, its choice, and that it flies wherever a
registered law flies (a scenario file, ``wingfield run``, a campaign on the numpy engine)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from wingfield.campaign.runs import engine_of, run_batch
from wingfield.cli import main
from wingfield.guidance import Observation, build_law, check_guidance_law
from wingfield.guidance.velocity_obstacle import (
    VelocityObstacle,
    VelocityObstacleLaw,
    candidate_offsets,
    entry_time,
)
from wingfield.io import load_scenario
from wingfield.io.campaign_file import load_campaign
from wingfield.io.schema import ScenarioError
from wingfield.metrics import scenario_metrics
from wingfield.sim import simulate
from wingfield.sim.simulate import EngineError
from wingfield.validation import FieldError

LAW = build_law("velocity-obstacle")
ROOT = Path(__file__).resolve().parents[1]


def scene(body_position: list[list[float]], body_velocity: list[list[float]]) -> Observation:
    """One UAV at the origin flying east at 15 m/s toward a goal 1 km east."""
    count = len(body_position)
    return Observation(
        position=np.array([[0.0, 0.0]]),
        velocity=np.array([[15.0, 0.0]]),
        goal=np.array([[1000.0, 0.0]]),
        path_start=np.array([[0.0, 0.0]]),
        body_position=np.array([body_position], dtype=np.float64).reshape(1, count, 2),
        body_velocity=np.array([body_velocity], dtype=np.float64).reshape(1, count, 2),
        body_radius=np.full((1, count), 30.0),
        body_mask=np.ones((1, count), dtype=bool),
    )


def test_candidates_start_at_the_goal_course_and_try_right_before_left() -> None:
    offsets = candidate_offsets(72)
    assert offsets.size == 72 and offsets[0] == 0.0
    assert offsets[1] == pytest.approx(-math.radians(5.0)) and offsets[2] == -offsets[1]
    assert offsets[-1] == pytest.approx(-math.pi)
    # every course once
    assert np.unique(np.round(np.degrees(offsets) % 360.0, 9)).size == 72
    assert np.degrees(candidate_offsets(9)).round(6).tolist() == [
        0.0, -40.0, 40.0, -80.0, 80.0, -120.0, 120.0, -160.0, 160.0,
    ]  # fmt: skip


@pytest.mark.parametrize(
    ("offset", "motion", "expected"),
    [
        ([100.0, 0.0], [-10.0, 0.0], 8.0),  # closing head-on: 100 m to 20 m at 10 m/s
        ([100.0, 15.0], [-10.0, 0.0], (100.0 - math.sqrt(175.0)) / 10.0),  # off-centre
        ([100.0, 25.0], [-10.0, 0.0], math.inf),  # passes 25 m clear of a 20 m disc
        ([100.0, 0.0], [10.0, 0.0], math.inf),  # opening
        ([100.0, 0.0], [0.0, 0.0], math.inf),  # still
        ([5.0, 0.0], [-1.0, 0.0], 0.0),  # inside and closing
        ([5.0, 0.0], [1.0, 0.0], math.inf),  # inside and opening
        ([0.0, 0.0], [0.0, 0.0], math.inf),  # coincident and still
    ],
)
def test_entry_time_into_a_disc(offset: list[float], motion: list[float], expected: float) -> None:
    time = float(entry_time(np.array(offset), np.array(motion), np.array(20.0)))
    assert time == pytest.approx(expected)


def test_the_law_passes_the_conformance_check_with_other_parameters() -> None:
    check_guidance_law(LAW)
    check_guidance_law(
        VelocityObstacleLaw(
            avoidance=VelocityObstacle(time_horizon=5.0, candidates=8, hold_weight=0.0)
        ),
        seed=3,
    )


def test_with_nothing_in_conflict_the_law_flies_to_its_goal() -> None:
    clear = scene([[0.0, 500.0], [-300.0, 0.0]], [[0.0, 0.0], [-15.0, 0.0]])
    command, _ = LAW.command(clear, LAW.initial_memory((1,)), 0.05)
    assert command.course[0] == 0.0 and command.authority[0] == 1.0
    # a conflict beyond the horizon does not count: 2 km ahead, closing at 30 m/s (66 s)
    far = scene([[2000.0, 0.0]], [[-15.0, 0.0]])
    assert LAW.command(far, LAW.initial_memory((1,)), 0.05)[0].course[0] == 0.0


def test_an_exact_head_on_conflict_is_resolved_by_a_right_turn() -> None:
    head_on = scene([[300.0, 0.0]], [[-15.0, 0.0]])
    course, cost = LAW.costs(head_on, 0.05)
    command, _ = LAW.command(head_on, LAW.initial_memory((1,)), 0.05)
    assert command.course[0] < 0.0  # clockwise: a right turn
    # the mirror-image left turn costs the same: the order of the candidates decides
    best = int(np.argmin(cost[0]))
    mirror = int(np.argmin(np.abs(course[0] + course[0, best])))
    assert cost[0, mirror] == cost[0, best] and mirror > best
    # the chosen course clears the inflated disc over the horizon
    chosen = 15.0 * np.array([math.cos(command.course[0]), math.sin(command.course[0])])
    radius = LAW.avoidance.safety_factor * 30.0
    clear = entry_time(np.array([-300.0, 0.0]), chosen - [-15.0, 0.0], np.array(radius))
    assert float(clear) > LAW.avoidance.time_horizon


def test_bad_parameters_are_refused_by_name() -> None:
    for field, value in (("time_horizon", 0.0), ("candidates", 4), ("safety_factor", 0.5)):
        with pytest.raises(FieldError) as raised:
            VelocityObstacle(**{field: value})  # type: ignore[arg-type]
        assert raised.value.field == field


@pytest.mark.parametrize("name", ["head-on", "four-uav-crossing", "buildings-and-intruder"])
def test_the_law_keeps_separation_on_the_paper_scenarios(name: str) -> None:
    metrics = scenario_metrics(
        simulate(load_scenario(name, ["guidance.method=velocity-obstacle"]))
    )
    assert metrics.all_reached
    assert metrics.violations == 0 and metrics.min_separation_ratio > 1.2


def test_the_compiled_engine_refuses_the_law_and_auto_flies_it_with_numpy() -> None:
    scenario = load_scenario("head-on", ["guidance.method=velocity-obstacle", "duration_s=5"])
    with pytest.raises(EngineError, match="'velocity-obstacle' has no compiled twin"):
        simulate(scenario, engine="compiled")
    assert simulate(scenario).time[-1] == pytest.approx(5.0)


def test_a_scenario_file_takes_the_law_and_its_keys(tmp_path: Path) -> None:
    path = tmp_path / "vo.toml"
    path.write_text(
        "\n".join(
            [
                'name = "vo"',
                "duration_s = 60.0",
                "[guidance]",
                'method = "velocity-obstacle"',
                "time_horizon_s = 12.0",
                "candidates = 36",
                "max_bank_deg = 30.0",
                "[[agents]]",
                'id = "a"',
                "start = [0.0, 0.0]",
                "goal = [600.0, 0.0]",
            ]
        ),
        encoding="utf-8",
    )
    (agent,) = load_scenario(path).agents
    assert agent.guidance.avoidance.time_horizon == 12.0
    assert agent.guidance.avoidance.candidates == 36
    assert agent.vehicle.max_bank == pytest.approx(math.radians(30.0))
    with pytest.raises(ScenarioError, match=r"guidance\.k_rep0: unknown key here"):
        load_scenario(path, ["guidance.k_rep0=20"])
    with pytest.raises(ScenarioError, match=r"guidance\.candidates: must be an integer"):
        load_scenario(path, ["guidance.candidates=3"])


def test_wingfield_run_flies_the_law(capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["run", "head-on", "--method", "velocity-obstacle", "--set", "duration_s=80"])
    assert code == 0
    assert "velocity-obstacle" in capsys.readouterr().out


def test_a_campaign_flies_the_law_on_the_numpy_engine(tmp_path: Path) -> None:
    text = (ROOT / "examples" / "campaigns" / "cooperative.toml").read_text(encoding="utf-8")
    spec_path = tmp_path / "vo-campaign.toml"
    spec_path.write_text(
        text.replace("runs = 10000", "runs = 6\nbatch_size = 6")
        + '\n[guidance]\nmethod = "velocity-obstacle"\n',
        encoding="utf-8",
    )
    spec = load_campaign(spec_path)
    assert spec.guidance.name == "velocity-obstacle"
    assert engine_of(spec) == "numpy"
    rows = run_batch(spec, 0)
    assert rows["run_id"].tolist() == list(range(6))
    assert np.all(np.isfinite(rows["min_separation_m"]))
    assert np.all(rows["min_separation_m"] > 0.0)
