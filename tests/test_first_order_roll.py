"""The first-order-roll vehicle model: its roll response, its turn, and that it flies
wherever a registered model flies (a ``[vehicle]`` table, ``wingfield run``, a campaign on
the numpy engine)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from wingfield.campaign.runs import engine_of, run_batch
from wingfield.cli import main
from wingfield.guidance import GuidanceCommand
from wingfield.io import load_scenario
from wingfield.io.campaign_file import load_campaign
from wingfield.metrics import scenario_metrics
from wingfield.models import CoordinatedTurn, FirstOrderRoll, build_vehicle, check_vehicle_model
from wingfield.sim import simulate
from wingfield.sim.simulate import EngineError
from wingfield.validation import FieldError

ROOT = Path(__file__).resolve().parents[1]
SLOW_ROLL = ["vehicle.model=first-order-roll"]


def test_the_model_passes_the_conformance_check_with_a_slow_and_a_fast_roll() -> None:
    check_vehicle_model(FirstOrderRoll())
    check_vehicle_model(FirstOrderRoll(roll_time_constant=2.0, max_substep=0.02), dt=0.1)


def test_the_bank_follows_a_held_command_as_a_first_order_lag() -> None:
    model = FirstOrderRoll(roll_time_constant=0.5)
    state = model.initial_state([0.0, 0.0], 0.0, 15.0)
    command = 0.4
    for step in range(1, 11):
        state = model.integrate(state, command, 0.05)
        elapsed = 0.05 * step
        expected = command * (1.0 - math.exp(-elapsed / 0.5))
        assert float(state.bank) == pytest.approx(expected, rel=1e-12)
        assert float(state.roll_rate) == pytest.approx((command - expected) / 0.5, rel=1e-9)
    assert float(state.bank_command) == command


def test_a_held_bank_flies_the_circle_of_its_turn_radius() -> None:
    model = FirstOrderRoll(roll_time_constant=0.05)
    state = model.initial_state([0.0, 0.0], 0.0, 15.0)
    bank = math.radians(30.0)
    for _ in range(40):  # settle the roll: 2 s, forty time constants
        state = model.integrate(state, bank, 0.05)
    start_course = float(state.course)
    centre = np.asarray(state.position) + 15.0**2 / (9.80665 * math.tan(bank)) * np.array(
        [-math.sin(start_course), math.cos(start_course)]
    )
    radii = []
    for _ in range(200):
        state = model.integrate(state, bank, 0.05)
        radii.append(float(np.hypot(*(np.asarray(state.position) - centre))))
    assert np.ptp(radii) < 1e-6
    assert radii[0] == pytest.approx(15.0**2 / (9.80665 * math.tan(bank)), rel=1e-4)


def test_a_fast_roll_flies_as_the_kinematic_model_and_a_slow_one_turns_later() -> None:
    kinematic = CoordinatedTurn()
    # MATLAB's roll loop is a double pole at 58 rad/s: a lag of 2 / 58 s = 34 ms
    fast = FirstOrderRoll(roll_time_constant=2.0 / 58.3, max_substep=0.005)
    slow = FirstOrderRoll(roll_time_constant=1.0)
    command = GuidanceCommand(np.array([math.pi / 2]), np.array([1.0]))
    flown = {}
    early = {}
    for name, model in (("kinematic", kinematic), ("fast", fast), ("slow", slow)):
        state = model.initial_state(np.zeros((1, 2)), np.zeros(1), np.full(1, 15.0))
        for step in range(100):
            state = model.step(state, command, 0.05)
            if step == 19:
                early[name] = float(state.course[0])
        flown[name] = state
    gap_fast = float(np.max(np.abs(flown["fast"].position - flown["kinematic"].position)))
    gap_slow = float(np.max(np.abs(flown["slow"].position - flown["kinematic"].position)))
    assert gap_fast < 0.05 and gap_slow > 5.0
    # rolling in later, the slow airframe has turned less after 1 s
    assert early["slow"] < 0.8 * early["kinematic"]


def test_bad_parameters_are_refused_by_name() -> None:
    for field, value in (("roll_time_constant", 0.0), ("max_substep", -1.0)):
        with pytest.raises(FieldError) as raised:
            FirstOrderRoll(**{field: value})  # type: ignore[arg-type]
        assert raised.value.field == field
    with pytest.raises(ValueError, match="gravity"):
        FirstOrderRoll(gravity=0.0)


def test_the_registry_builds_the_model_with_the_autopilot_keys() -> None:
    model = build_vehicle("first-order-roll", {"roll_time_constant": 0.8, "max_bank": 0.5})
    assert isinstance(model, FirstOrderRoll)
    assert model.roll_time_constant == 0.8 and model.max_bank == 0.5
    assert model.turn_radius(15.0) == pytest.approx(15.0**2 / (9.80665 * math.tan(0.5)))


def test_a_scenario_with_the_model_keeps_separation_on_the_numpy_engine_only() -> None:
    scenario = load_scenario("four-uav-crossing", SLOW_ROLL)
    assert {agent.vehicle.name for agent in scenario.agents} == {"first-order-roll"}
    metrics = scenario_metrics(simulate(scenario))
    assert metrics.all_reached and metrics.violations == 0
    with pytest.raises(EngineError, match="'first-order-roll' has no compiled twin"):
        simulate(scenario, engine="compiled")


def test_a_vehicle_table_names_the_model_and_its_keys(tmp_path: Path) -> None:
    path = tmp_path / "slow.toml"
    path.write_text(
        "\n".join(
            [
                'name = "slow"',
                "duration_s = 60.0",
                "[vehicle]",
                'model = "first-order-roll"',
                "roll_time_constant_s = 0.8",
                "[[agents]]",
                'id = "a"',
                "start = [0.0, 0.0]",
                "goal = [600.0, 0.0]",
            ]
        ),
        encoding="utf-8",
    )
    (agent,) = load_scenario(path).agents
    assert isinstance(agent.vehicle, FirstOrderRoll)
    assert agent.vehicle.roll_time_constant == 0.8


def test_wingfield_run_flies_the_model(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["run", "head-on", "--set", *SLOW_ROLL, "--set", "duration_s=80"]) == 0
    assert "head-on" in capsys.readouterr().out


def test_a_campaign_flies_the_model_on_the_numpy_engine(tmp_path: Path) -> None:
    text = (ROOT / "examples" / "campaigns" / "cooperative.toml").read_text(encoding="utf-8")
    spec_path = tmp_path / "slow-campaign.toml"
    spec_path.write_text(
        text.replace("runs = 10000", "runs = 6\nbatch_size = 6")
        + '\n[vehicle]\nmodel = "first-order-roll"\nroll_time_constant_s = 0.5\n',
        encoding="utf-8",
    )
    spec = load_campaign(spec_path)
    assert spec.vehicle.name == "first-order-roll"
    assert engine_of(spec) == "numpy"
    rows = run_batch(spec, 0)
    assert rows["run_id"].tolist() == list(range(6))
    assert np.all(np.isfinite(rows["min_separation_m"]))
