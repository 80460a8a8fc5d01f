"""Tests of scenario-file parsing, overrides and built-in scenarios."""

from __future__ import annotations

import math
import pickle
import re
import tomllib
from pathlib import Path

import pytest

from wingfield.guidance import (
    METHODS,
    Attraction,
    CauchyRepulsion,
    KhatibRepulsion,
    NoRepulsion,
    PotentialFieldLaw,
    TurnConfidence,
    build_law,
    law_values,
)
from wingfield.io import (
    DEFAULT_AGENT_RADIUS,
    DEFAULT_AIRSPEED,
    ScenarioError,
    apply_overrides,
    builtin_scenario_names,
    builtin_scenario_path_text,
    guidance_defaults,
    list_builtin_scenarios,
    load_scenario,
    parse_scenario,
    vehicle_defaults,
)
from wingfield.models import CoordinatedTurn, HeadingAutopilot
from wingfield.models.registry import build_vehicle, vehicle_values
from wingfield.sim.scenario import DEFAULT_DT, Scenario

#: Two UAVs: ``uav1`` flies Khatib's law on a stiffer-rolling airframe of its own, ``uav2``
#: the Cauchy law in the paper's form; both share the scenario's [guidance] and [vehicle].
VALID = """\
name = "crossing"
description = "Two UAVs cross near a tower"
duration_s = 200
dt_s = 0.1

[guidance]
max_bank_deg = 30
course_at_infinity_deg = 45.0
k_att = 0.01

[vehicle]
roll_damping = 90.0

[[agents]]
id = "uav1"
start = [0.0, 0.0]
goal = [800, 800.0]
airspeed_mps = 15.0
protected_radius_m = 30.0
heading_deg = 90.0
goal_radius_m = 40.0

[agents.guidance]
method = "khatib"
max_bank_deg = 20.0
khatib_gain = 2.5

[agents.vehicle]
model = "kinematic"
roll_stiffness = 2500.0

[[agents]]
id = "uav2"
start = [800.0, 0.0]
goal = [0.0, 800.0]

[agents.guidance]
form = "paper"

[[obstacles]]
id = "tower"
position = [500.0, 550.0]
protected_radius_m = 11.0

[[obstacles]]
id = "intruder"
position = [0.0, 500.0]
velocity = [0.0, -10.0]
protected_radius_m = 20.0
"""

MINIMAL = 'name = "m"\nduration_s = 10\n[[agents]]\nid = "a"\nstart = [0, 0]\ngoal = [100, 0]\n'


def write(tmp_path: Path, text: str, name: str = "scenario.toml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def edited(old: str, new: str) -> str:
    """``VALID`` with exactly one occurrence of ``old`` replaced by ``new``."""
    assert VALID.count(old) == 1, old
    return VALID.replace(old, new)


def load_error(path: Path | str, overrides: tuple[str, ...] = ()) -> ScenarioError:
    with pytest.raises(ScenarioError) as info:
        load_scenario(path, overrides)
    return info.value


def assert_names(error: ScenarioError, path: Path, value: object) -> None:
    """The message names the file and, when there is one, the bad value."""
    message = str(error)
    assert path.name in message
    assert error.source == str(path)
    assert error.value == value
    if value is not None:
        assert repr(value) in message
    assert "\n" not in message


def assert_field_error(
    tmp_path: Path, text: str, field: str, value: object, *fragments: str
) -> ScenarioError:
    """Loading ``text`` fails on ``field`` with ``value``, the message holding ``fragments``;
    the field path is stated once, at the start of the message (after the file)."""
    path = write(tmp_path, text)
    error = load_error(path)
    assert error.field == field
    assert str(error).startswith(f"{path}: {field}: ")
    for fragment in fragments:
        assert fragment in str(error), (fragment, str(error))
    assert_names(error, path, value)
    return error


# --- a valid file --------------------------------------------------------------------------


def test_valid_file_parses_into_the_dataclasses(tmp_path: Path) -> None:
    scenario = load_scenario(write(tmp_path, VALID))

    assert scenario.name == "crossing"
    assert scenario.description == "Two UAVs cross near a tower"
    assert scenario.duration == 200.0
    assert isinstance(scenario.duration, float)
    assert scenario.dt == 0.1
    assert [agent.id for agent in scenario.agents] == ["uav1", "uav2"]
    assert [obstacle.id for obstacle in scenario.obstacles] == ["tower", "intruder"]


def test_agent_values_are_converted_to_si_and_radians(tmp_path: Path) -> None:
    first, second = load_scenario(write(tmp_path, VALID)).agents

    assert first.start == (0.0, 0.0)
    assert first.goal == (800.0, 800.0)
    assert all(isinstance(component, float) for component in first.goal)
    assert first.airspeed == 15.0
    assert first.protected_radius == 30.0
    assert first.course == pytest.approx(math.pi / 2)
    assert first.goal_radius == 40.0
    assert second.course is None
    assert second.goal_radius is None
    assert second.airspeed == DEFAULT_AIRSPEED
    assert second.protected_radius == DEFAULT_AGENT_RADIUS


def test_scenario_guidance_builds_each_agents_law_and_agent_tables_override_it(
    tmp_path: Path,
) -> None:
    first, second = load_scenario(write(tmp_path, VALID)).agents

    # uav2: the scenario's Cauchy law with its own paper form
    assert isinstance(second.guidance, PotentialFieldLaw)
    assert second.guidance.name == "cauchy"
    assert second.guidance.repulsion == CauchyRepulsion(form="paper")
    assert second.guidance.attraction.k_att == 0.01
    assert second.guidance.attraction.course_at_infinity == pytest.approx(math.radians(45.0))
    assert second.guidance.attraction.attraction == Attraction().attraction
    assert second.guidance.confidence == TurnConfidence()
    # uav1: Khatib's law, keeping the scenario's attraction
    assert isinstance(first.guidance, PotentialFieldLaw)
    assert first.guidance.name == "khatib"
    assert first.guidance.repulsion == KhatibRepulsion(khatib_gain=2.5)
    assert first.guidance.attraction.k_att == 0.01
    assert first.guidance.attraction.course_at_infinity == pytest.approx(math.radians(45.0))
    assert first.guidance.attraction.max_attraction == Attraction().max_attraction


def test_guidance_bank_keys_reach_the_vehicle_autopilot(tmp_path: Path) -> None:
    first, second = load_scenario(write(tmp_path, VALID)).agents

    assert isinstance(second.vehicle.autopilot, HeadingAutopilot)
    assert second.vehicle.autopilot.max_bank == pytest.approx(math.radians(30.0))
    assert first.vehicle.autopilot.max_bank == pytest.approx(math.radians(20.0))
    assert first.vehicle.max_bank == first.vehicle.autopilot.max_bank
    assert first.vehicle.autopilot.heading_gain == HeadingAutopilot().heading_gain


def test_vehicle_tables_build_each_agents_model_and_agent_tables_override_them(
    tmp_path: Path,
) -> None:
    first, second = load_scenario(write(tmp_path, VALID)).agents
    default = CoordinatedTurn()

    assert isinstance(first.vehicle, CoordinatedTurn)
    assert first.vehicle.name == "kinematic"
    assert first.vehicle.roll_stiffness == 2500.0
    assert first.vehicle.roll_damping == 90.0
    assert first.vehicle.max_substep == default.max_substep
    assert isinstance(second.vehicle, CoordinatedTurn)
    assert second.vehicle.roll_stiffness == default.roll_stiffness
    assert second.vehicle.roll_damping == 90.0


def test_vehicle_table_sets_the_model_and_every_key(tmp_path: Path) -> None:
    text = MINIMAL.replace(
        "[[agents]]",
        '[vehicle]\nmodel = "kinematic"\nroll_stiffness = 2000\nroll_damping = 80.5\n'
        "max_substep_s = 0.01\n\n[[agents]]",
    )

    (agent,) = load_scenario(write(tmp_path, text)).agents

    assert agent.vehicle == CoordinatedTurn(
        roll_stiffness=2000.0, roll_damping=80.5, max_substep=0.01
    )
    assert isinstance(agent.vehicle.roll_stiffness, float)


def test_obstacle_values_and_default_velocity(tmp_path: Path) -> None:
    tower, intruder = load_scenario(write(tmp_path, VALID)).obstacles

    assert tower.position == (500.0, 550.0)
    assert tower.velocity == (0.0, 0.0)
    assert tower.protected_radius == 11.0
    assert intruder.velocity == (0.0, -10.0)


def test_defaults_of_a_minimal_file(tmp_path: Path) -> None:
    scenario = load_scenario(write(tmp_path, MINIMAL))

    assert scenario.dt == DEFAULT_DT
    assert scenario.description == ""
    assert scenario.obstacles == ()
    assert scenario.agents[0].guidance == build_law()
    assert scenario.agents[0].vehicle == build_vehicle()


def test_guidance_defaults_come_from_the_law_and_the_autopilot() -> None:
    defaults = guidance_defaults()
    repulsion = CauchyRepulsion()
    autopilot = HeadingAutopilot()

    assert next(iter(defaults)) == "method"
    assert defaults["method"] == "cauchy"
    assert defaults["max_bank_deg"] == pytest.approx(math.degrees(autopilot.max_bank))
    assert defaults["heading_gain"] == autopilot.heading_gain
    assert defaults["course_at_infinity_deg"] == pytest.approx(
        math.degrees(Attraction().course_at_infinity)
    )
    assert defaults["head_on_tie_break"] is repulsion.head_on_tie_break
    assert defaults["form"] == repulsion.form
    assert defaults["jitter_suppression"] is True
    assert "khatib_gain" not in defaults
    assert "roll_damping" not in defaults


def test_guidance_defaults_of_another_method_hold_its_own_keys() -> None:
    khatib = guidance_defaults("khatib")

    assert khatib["method"] == "khatib"
    assert khatib["khatib_gain"] == KhatibRepulsion().khatib_gain
    assert "form" not in khatib and "k_rep0" not in khatib
    assert khatib["max_bank_deg"] == guidance_defaults()["max_bank_deg"]
    assert "khatib_gain" not in guidance_defaults("none")


def test_vehicle_defaults_come_from_the_model() -> None:
    model = CoordinatedTurn()

    assert vehicle_defaults() == {
        "model": "kinematic",
        "roll_stiffness": model.roll_stiffness,
        "roll_damping": model.roll_damping,
        "max_substep_s": model.max_substep,
    }


@pytest.mark.parametrize("method", METHODS)
def test_defaults_written_to_a_file_give_the_default_law_and_vehicle(method: str) -> None:
    data = {
        "name": "d",
        "duration_s": 10,
        "guidance": guidance_defaults(method),
        "vehicle": vehicle_defaults(),
        "agents": [{"id": "a", "start": [0, 0], "goal": [100, 0]}],
    }
    (agent,) = parse_scenario(data, "defaults").agents
    expected_law = build_law(method)

    assert agent.guidance.name == method
    assert type(agent.guidance) is type(expected_law)
    parsed, expected = law_values(agent.guidance), law_values(expected_law)
    assert parsed.keys() == expected.keys()
    for name, value in expected.items():
        assert parsed[name] == pytest.approx(value), name
    vehicle, default = vehicle_values(agent.vehicle), vehicle_values(build_vehicle())
    assert vehicle.keys() == default.keys()
    for name, value in default.items():
        assert vehicle[name] == pytest.approx(value), name


def test_method_none_builds_a_law_without_repulsion(tmp_path: Path) -> None:
    text = MINIMAL.replace("[[agents]]", '[guidance]\nmethod = "none"\n\n[[agents]]')

    (agent,) = load_scenario(write(tmp_path, text)).agents

    assert agent.guidance.name == "none"
    assert agent.guidance.repulsion == NoRepulsion()


def test_a_moving_obstacle_may_not_start_on_an_agent(tmp_path: Path) -> None:
    text = edited("position = [0.0, 500.0]", "position = [0.0, 5.0]")

    error = load_error(write(tmp_path, text))

    assert error.field == "agents[0].start"
    assert "inside moving obstacle 'intruder' at t = 0: 5 m from its centre" in str(error)


def test_parse_scenario_accepts_a_plain_dict() -> None:
    scenario = parse_scenario(tomllib.loads(VALID), "inline")

    assert isinstance(scenario, Scenario)
    assert scenario.agents[1].id == "uav2"


# --- files that cannot be read -------------------------------------------------------------


def test_missing_file(tmp_path: Path) -> None:
    path = tmp_path / "absent.toml"

    error = load_error(path)

    assert error.field == ""
    assert "not found" in str(error)
    assert_names(error, path, None)


def test_missing_plain_name_lists_the_builtins() -> None:
    error = load_error("no-such-scenario")

    assert error.field == ""
    assert "no-such-scenario" in str(error)
    assert "head-on" in str(error)


def test_directory(tmp_path: Path) -> None:
    path = tmp_path / "folder.toml"
    path.mkdir()

    error = load_error(path)

    assert error.field == ""
    assert "directory" in str(error)
    assert_names(error, path, None)


def test_unreadable_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    path = write(tmp_path, VALID, "locked.toml")

    def refuse(self: Path) -> bytes:
        raise PermissionError(13, "Permission denied", str(self))

    monkeypatch.setattr(Path, "read_bytes", refuse)
    error = load_error(path)

    assert error.field == ""
    assert "Permission denied" in str(error)
    assert_names(error, path, None)


def test_not_toml_reports_line_and_column(tmp_path: Path) -> None:
    path = write(tmp_path, 'name = "x"\nduration_s 200\n', "broken.toml")

    error = load_error(path)

    assert error.field == ""
    assert "not valid TOML" in str(error)
    assert "line 2" in str(error)
    assert "column" in str(error)
    assert_names(error, path, None)


def test_not_utf8(tmp_path: Path) -> None:
    path = tmp_path / "binary.toml"
    path.write_bytes(b"name = \xff\xfe\n")

    error = load_error(path)

    assert "UTF-8" in str(error)
    assert_names(error, path, None)


# --- bad contents ----------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("old", "new", "field", "value"),
    [
        ("dt_s = 0.1\n", "dt_s = 0.1\nspeed = 3\n", "speed", 3),
        ("k_att = 0.01", "k_at = 0.01", "guidance.k_at", 0.01),
        ('form = "paper"', 'fom = "paper"', "agents[1].guidance.fom", "paper"),
        ("heading_deg = 90.0", "heading = 90.0", "agents[0].heading", 90.0),
        ('method = "khatib"', 'methd = "khatib"', "agents[0].guidance.methd", "khatib"),
        ("protected_radius_m = 11.0", "radius_m = 11.0", "obstacles[0].radius_m", 11.0),
        ("roll_damping = 90.0", "roll_dampng = 90.0", "vehicle.roll_dampng", 90.0),
        ('model = "kinematic"', 'modle = "kinematic"', "agents[0].vehicle.modle", "kinematic"),
    ],
)
def test_unknown_key(tmp_path: Path, old: str, new: str, field: str, value: object) -> None:
    assert_field_error(tmp_path, edited(old, new), field, value, "unknown key")


def test_unknown_key_suggests_the_close_one(tmp_path: Path) -> None:
    error = load_error(write(tmp_path, edited("airspeed_mps = 15.0", "airspeed_mp = 15.0")))

    assert "did you mean 'airspeed_mps'?" in str(error)


def test_unknown_vehicle_key_suggests_the_close_one(tmp_path: Path) -> None:
    error = load_error(write(tmp_path, edited("roll_damping = 90.0", "roll_dampng = 90.0")))

    assert "did you mean 'roll_damping'?" in str(error)


@pytest.mark.parametrize(
    ("old", "new", "field", "value", "method"),
    [
        ('form = "paper"', "khatib_gain = 3", "agents[1].guidance.khatib_gain", 3, "khatib"),
        ("khatib_gain = 2.5", "k_rep0 = 30.0", "agents[0].guidance.k_rep0", 30.0, "cauchy"),
        (
            "k_att = 0.01",
            "k_att = 0.01\nkhatib_influence = 2",
            "guidance.khatib_influence",
            2,
            "khatib",
        ),
        # the scenario's table must suit every agent's law: uav1 flies khatib
        ("k_att = 0.01", 'k_att = 0.01\nform = "paper"', "guidance.form", "paper", "cauchy"),
    ],
)
def test_guidance_key_of_another_method_is_refused_with_a_hint(
    tmp_path: Path, old: str, new: str, field: str, value: object, method: str
) -> None:
    error = assert_field_error(
        tmp_path,
        edited(old, new),
        field,
        value,
        f"unknown key here (a key of method {method!r}, not of",
    )

    assert "did you mean" not in str(error)


@pytest.mark.parametrize(
    ("old", "new", "field", "value"),
    [
        ("k_att = 0.01", "k_att = 0.01\nroll_damping = 3", "guidance.roll_damping", 3),
        ('form = "paper"', "max_substep_s = 0.01", "agents[1].guidance.max_substep_s", 0.01),
        (
            "khatib_gain = 2.5",
            "khatib_gain = 2.5\nroll_stiffness = 10",
            "agents[0].guidance.roll_stiffness",
            10,
        ),
    ],
)
def test_vehicle_key_in_a_guidance_table_names_the_vehicle_table(
    tmp_path: Path, old: str, new: str, field: str, value: object
) -> None:
    assert_field_error(
        tmp_path, edited(old, new), field, value, "unknown key here (a key of the [vehicle] table)"
    )


@pytest.mark.parametrize(
    ("old", "new", "field", "value"),
    [
        ("roll_damping = 90.0", "max_bank_deg = 30", "vehicle.max_bank_deg", 30),
        ("roll_stiffness = 2500.0", "heading_gain = 1.0", "agents[0].vehicle.heading_gain", 1.0),
    ],
)
def test_guidance_key_in_a_vehicle_table_names_the_guidance_table(
    tmp_path: Path, old: str, new: str, field: str, value: object
) -> None:
    assert_field_error(
        tmp_path,
        edited(old, new),
        field,
        value,
        "unknown key here (a key of the [guidance] table)",
    )


@pytest.mark.parametrize(
    ("old", "field"),
    [
        ('name = "crossing"\n', "name"),
        ("duration_s = 200\n", "duration_s"),
        ('id = "uav2"\n', "agents[1].id"),
        ("start = [800.0, 0.0]\n", "agents[1].start"),
        ("goal = [0.0, 800.0]\n", "agents[1].goal"),
        ('id = "tower"\n', "obstacles[0].id"),
        ("position = [500.0, 550.0]\n", "obstacles[0].position"),
        ("protected_radius_m = 11.0\n", "obstacles[0].protected_radius_m"),
    ],
)
def test_missing_required_key(tmp_path: Path, old: str, field: str) -> None:
    path = write(tmp_path, edited(old, ""))

    error = load_error(path)

    assert error.field == field
    assert "missing required key" in str(error)
    assert field in str(error)
    assert_names(error, path, None)


@pytest.mark.parametrize(
    ("old", "new", "field", "value"),
    [
        ("duration_s = 200", 'duration_s = "long"', "duration_s", "long"),
        ('name = "crossing"', "name = 3", "name", 3),
        ('description = "Two UAVs cross near a tower"', "description = 1", "description", 1),
        ("airspeed_mps = 15.0", "airspeed_mps = true", "agents[0].airspeed_mps", True),
        ('id = "uav2"', "id = 2", "agents[1].id", 2),
        ("max_bank_deg = 30", 'max_bank_deg = "30"', "guidance.max_bank_deg", "30"),
        (
            'form = "paper"',
            "head_on_tie_break = 1",
            "agents[1].guidance.head_on_tie_break",
            1,
        ),
        ("k_att = 0.01", "jitter_suppression = 0", "guidance.jitter_suppression", 0),
        ('form = "paper"', "form = 1", "agents[1].guidance.form", 1),
        ("khatib_gain = 2.5", 'khatib_gain = "2.5"', "agents[0].guidance.khatib_gain", "2.5"),
        ("roll_damping = 90.0", 'roll_damping = "90"', "vehicle.roll_damping", "90"),
        (
            "roll_stiffness = 2500.0",
            "roll_stiffness = false",
            "agents[0].vehicle.roll_stiffness",
            False,
        ),
        ("start = [800.0, 0.0]", 'start = ["800", 0.0]', "agents[1].start", ["800", 0.0]),
        ("start = [800.0, 0.0]", "start = [true, 0.0]", "agents[1].start", [True, 0.0]),
        ("velocity = [0.0, -10.0]", "velocity = -10.0", "obstacles[1].velocity", -10.0),
    ],
)
def test_wrong_type(tmp_path: Path, old: str, new: str, field: str, value: object) -> None:
    assert_field_error(tmp_path, edited(old, new), field, value, "expected")


@pytest.mark.parametrize(
    ("line", "field", "value"),
    [
        ('guidance = "fast"', "guidance", "fast"),
        ("vehicle = 3", "vehicle", 3),
        ("agents = 3", "agents", 3),
        ('obstacles = "x"', "obstacles", "x"),
        ("agents = [1]", "agents[0]", 1),
        ("obstacles = [[0, 0]]", "obstacles[0]", [0, 0]),
    ],
)
def test_a_table_that_is_not_a_table(tmp_path: Path, line: str, field: str, value: object) -> None:
    agent = '{ id = "a", start = [0, 0], goal = [100, 0] }'
    agents = "" if line.startswith("agents") else f"agents = [{agent}]\n"
    text = f'name = "m"\nduration_s = 10\n{agents}{line}\n'

    assert_field_error(tmp_path, text, field, value, "expected")


@pytest.mark.parametrize(
    ("entry", "field", "value"),
    [('guidance = "fast"', "agents[0].guidance", "fast"), ("vehicle = 3", "agents[0].vehicle", 3)],
)
def test_an_agent_table_that_is_not_a_table(
    tmp_path: Path, entry: str, field: str, value: object
) -> None:
    agent = f'{{ id = "a", start = [0, 0], goal = [100, 0], {entry} }}'
    text = f'name = "m"\nduration_s = 10\nagents = [{agent}]\n'

    assert_field_error(tmp_path, text, field, value, "expected a table")


@pytest.mark.parametrize(
    ("old", "new", "field"),
    [
        ("duration_s = 200", "duration_s = inf", "duration_s"),
        ("airspeed_mps = 15.0", "airspeed_mps = nan", "agents[0].airspeed_mps"),
        ("heading_deg = 90.0", "heading_deg = -inf", "agents[0].heading_deg"),
        ("start = [800.0, 0.0]", "start = [800.0, inf]", "agents[1].start"),
        ("k_att = 0.01", "k_att = inf", "guidance.k_att"),
        ("roll_damping = 90.0", "roll_damping = nan", "vehicle.roll_damping"),
    ],
)
def test_non_finite_number(tmp_path: Path, old: str, new: str, field: str) -> None:
    path = write(tmp_path, edited(old, new))

    error = load_error(path)

    assert error.field == field
    assert "finite" in str(error)
    bad = new.split(" = ", 1)[1]
    assert repr(error.value) == bad  # NaN is not equal to itself: compare its text
    assert str(error).endswith(f"(got {bad})")
    assert error.source == str(path)
    assert path.name in str(error)


@pytest.mark.parametrize(
    ("old", "new", "field", "value"),
    [
        ("goal_radius_m = 40.0", "goal_radius_m = 0.0", "agents[0].goal_radius_m", 0.0),
        ("duration_s = 200", "duration_s = 0", "duration_s", 0),
        ("dt_s = 0.1", "dt_s = -0.1", "dt_s", -0.1),
        (
            "roll_damping = 90.0",
            "roll_damping = 90.0\nmax_substep_s = 0.0",
            "vehicle.max_substep_s",
            0.0,
        ),
    ],
)
def test_non_positive(tmp_path: Path, old: str, new: str, field: str, value: object) -> None:
    error = assert_field_error(tmp_path, edited(old, new), field, value, "must be positive")

    assert error.problem == "must be positive"  # the key is not repeated


def test_step_longer_than_duration(tmp_path: Path) -> None:
    error = assert_field_error(
        tmp_path, edited("dt_s = 0.1", "dt_s = 300"), "dt_s", 300, "duration"
    )

    assert error.problem == "must not exceed duration (200)"


@pytest.mark.parametrize(
    ("old", "new", "field", "value"),
    [
        (
            "start = [800.0, 0.0]",
            "start = [800.0, 0.0, 0.0]",
            "agents[1].start",
            [800.0, 0.0, 0.0],
        ),
        ("goal = [0.0, 800.0]", "goal = [0.0]", "agents[1].goal", [0.0]),
        ("position = [500.0, 550.0]", "position = []", "obstacles[0].position", []),
    ],
)
def test_wrong_vector_length(
    tmp_path: Path, old: str, new: str, field: str, value: object
) -> None:
    assert_field_error(tmp_path, edited(old, new), field, value, "2 numbers")


@pytest.mark.parametrize(
    ("old", "new", "field", "value"),
    [
        ('method = "khatib"', 'method = "potential"', "agents[0].guidance.method", "potential"),
        ("k_att = 0.01", 'k_att = 0.01\nmethod = "Cauchy"', "guidance.method", "Cauchy"),
        ('form = "paper"', 'form = "Paper"', "agents[1].guidance.form", "Paper"),
        ("k_att = 0.01", 'attraction = "quadratic"', "guidance.attraction", "quadratic"),
        ("roll_damping = 90.0", 'model = "rigid"', "vehicle.model", "rigid"),
        ('model = "kinematic"', 'model = "dynamic"', "agents[0].vehicle.model", "dynamic"),
    ],
)
def test_bad_choice(tmp_path: Path, old: str, new: str, field: str, value: object) -> None:
    assert_field_error(tmp_path, edited(old, new), field, value, "must be one of")


def test_bad_choice_lists_the_options(tmp_path: Path) -> None:
    error = load_error(write(tmp_path, edited('form = "paper"', 'form = "Paper"')))

    assert "'gradient'" in str(error)
    assert "'paper'" in str(error)


def test_unknown_vehicle_model_lists_the_registered_ones(tmp_path: Path) -> None:
    error = load_error(write(tmp_path, edited("roll_damping = 90.0", 'model = "rigid"')))

    assert error.problem == "must be one of 'kinematic', 'first-order-roll'"


def test_unknown_method_lists_the_registered_ones(tmp_path: Path) -> None:
    error = load_error(write(tmp_path, edited('method = "khatib"', 'method = "potential"')))

    for method in METHODS:
        assert repr(method) in error.problem


@pytest.mark.parametrize(
    ("old", "new", "field", "value", "problem"),
    [
        ('id = "uav2"', 'id = "uav1"', "agents[1].id", "uav1", "repeats the id of agents[0]"),
        (
            'id = "intruder"',
            'id = "uav2"',
            "obstacles[1].id",
            "uav2",
            "repeats the id of agents[1]",
        ),
        (
            'id = "intruder"',
            'id = "tower"',
            "obstacles[1].id",
            "tower",
            "repeats the id of obstacles[0]",
        ),
    ],
)
def test_duplicate_ids(
    tmp_path: Path, old: str, new: str, field: str, value: object, problem: str
) -> None:
    error = assert_field_error(tmp_path, edited(old, new), field, value)

    assert error.problem == problem


@pytest.mark.parametrize(
    "text",
    [
        'name = "empty"\nduration_s = 10\nagents = []\n',
        'name = "empty"\nduration_s = 10\n',
    ],
    ids=["empty", "missing"],
)
def test_no_agents(tmp_path: Path, text: str) -> None:
    path = write(tmp_path, text)

    error = load_error(path)

    assert error.field == "agents"
    assert "at least one" in str(error)
    assert_names(error, path, None)


@pytest.mark.parametrize(
    ("old", "new", "field", "value", "distance"),
    [
        (
            "start = [800.0, 0.0]",
            "start = [505.0, 550.0]",
            "agents[1].start",
            [505.0, 550.0],
            "5 m",
        ),
        (
            "goal = [0.0, 800.0]",
            "goal = [500.0, 540.0]",
            "agents[1].goal",
            [500.0, 540.0],
            "10 m",
        ),
    ],
)
def test_agent_inside_a_static_obstacle(
    tmp_path: Path, old: str, new: str, field: str, value: object, distance: str
) -> None:
    error = assert_field_error(tmp_path, edited(old, new), field, value)

    assert error.problem == (
        f"lies inside static obstacle 'tower': {distance} from its centre, protected radius 11 m"
    )


def test_agents_starting_too_close(tmp_path: Path) -> None:
    text = edited("start = [800.0, 0.0]", "start = [20.0, 0.0]")

    error = assert_field_error(tmp_path, text, "agents[1].start", [20.0, 0.0])

    assert "'uav1'" in error.problem
    assert "lies 20 m from the start of 'uav1'" in error.problem
    assert "larger protected radius 30 m" in error.problem


def test_larger_protected_radius_decides_the_spacing(tmp_path: Path) -> None:
    text = edited("start = [800.0, 0.0]", "start = [35.0, 0.0]\nprotected_radius_m = 40.0")

    path = write(tmp_path, text)

    error = load_error(path)

    assert error.field == "agents[1].start"
    assert "larger protected radius 40 m" in str(error)
    assert_names(error, path, [35.0, 0.0])


@pytest.mark.parametrize(
    ("old", "new", "field", "value"),
    [
        ("max_bank_deg = 30", "max_bank_deg = 95", "guidance.max_bank_deg", 95),
        (
            "khatib_gain = 2.5",
            "khatib_influence = 0.5",
            "agents[0].guidance.khatib_influence",
            0.5,
        ),
        ("khatib_gain = 2.5", "khatib_gain = 0", "agents[0].guidance.khatib_gain", 0),
        ('form = "paper"', "tie_break_band = -1.0", "agents[1].guidance.tie_break_band", -1.0),
        ('form = "paper"', "gamma = 0", "agents[1].guidance.gamma", 0),
        ("k_att = 0.01", "k_att = 0.01\nsteady_direction = 1.5", "guidance.steady_direction", 1.5),
    ],
)
def test_stage_rejections_become_scenario_errors(
    tmp_path: Path, old: str, new: str, field: str, value: object
) -> None:
    error = assert_field_error(tmp_path, edited(old, new), field, value, "must ")

    key = field.rsplit(".", 1)[1]
    assert key not in error.problem  # the key is named once, in the field path


@pytest.mark.parametrize(
    ("new", "field", "problem"),
    [
        ("max_bank_deg = 95", "max_bank_deg", "must lie in (0, 90) deg"),
        ("course_dead_zone_deg = 90.0", "course_dead_zone_deg", "must lie in [0, 90) deg"),
        ("reversal_taper_deg = 200.0", "reversal_taper_deg", "must lie in [0, 180] deg"),
        (
            "reversal_hysteresis_deg = 80.0",
            "reversal_hysteresis_deg",
            "must lie in [0, 55.6225] deg (given reversal_taper_deg = 34.3775)",
        ),
        (
            "bank_dead_zone_deg = 31.0",
            "bank_dead_zone_deg",
            "must lie in [0, 30) deg (given max_bank_deg = 30, jitter_suppression = true)",
        ),
    ],
)
def test_rejected_degree_keys_are_explained_in_degrees(
    tmp_path: Path, new: str, field: str, problem: str
) -> None:
    # the file writes degrees: the bounds and the angles the message names must match
    # the value it quotes, not the radians the autopilot checks
    added = new if new.startswith("max_bank_deg") else "max_bank_deg = 30\n" + new
    path = write(tmp_path, edited("max_bank_deg = 30", added))

    error = load_error(path)

    assert error.field == f"guidance.{field}"
    assert error.problem == problem
    assert_names(error, path, tomllib.loads(new)[field])
    assert "rad" not in str(error) and "pi" not in str(error)


def test_agent_guidance_rejection_is_blamed_on_the_table_that_set_it(tmp_path: Path) -> None:
    path = write(tmp_path, edited("max_bank_deg = 20.0", "max_bank_deg = 90.0"))

    error = load_error(path)

    assert error.field == "agents[0].guidance.max_bank_deg"
    assert_names(error, path, 90.0)


def test_related_key_rejection_is_blamed_on_the_table_that_set_the_key(tmp_path: Path) -> None:
    # the scenario sets the dead zone; the agent's lower bank limit makes it too wide
    text = edited("max_bank_deg = 30", "max_bank_deg = 30\nbank_dead_zone_deg = 25.0")

    path = write(tmp_path, text)

    error = load_error(path)

    assert error.field == "guidance.bank_dead_zone_deg"
    assert_names(error, path, 25.0)
    assert "given max_bank_deg = 20" in error.problem


def test_agent_vehicle_rejection_is_blamed_on_the_table_that_set_it(tmp_path: Path) -> None:
    path = write(tmp_path, edited("roll_stiffness = 2500.0", "roll_damping = -2"))

    error = load_error(path)

    assert error.field == "agents[0].vehicle.roll_damping"
    assert_names(error, path, -2)


def test_data_that_is_not_a_table() -> None:
    with pytest.raises(ScenarioError) as info:
        parse_scenario([1, 2], "inline")  # type: ignore[arg-type]

    assert info.value.field == ""
    assert str(info.value).startswith("inline: ")


_PROBE_KEYS = [
    "name",
    "description",
    "duration_s",
    "dt_s",
    "guidance",
    "vehicle",
    "agents",
    "obstacles",
    *(f"agents.0.{key}" for key in ("id", "start", "goal", "airspeed_mps", "heading_deg")),
    *(f"agents.0.{key}" for key in ("protected_radius_m", "goal_radius_m", "guidance")),
    "agents.0.vehicle",
    *(f"obstacles.1.{key}" for key in ("id", "position", "velocity", "protected_radius_m")),
    *(f"guidance.{key}" for key in guidance_defaults()),
    *(f"agents.uav2.guidance.{key}" for key in guidance_defaults()),
    *(f"agents.uav1.guidance.{key}" for key in guidance_defaults("khatib")),
    *(f"vehicle.{key}" for key in vehicle_defaults()),
    *(f"agents.uav1.vehicle.{key}" for key in vehicle_defaults()),
]
_PROBE_VALUES = ["0", "-1", "95", "1e308", "inf", "nan", "true", '"x"', "[1]", "[1, 2]", "{}"]


@pytest.fixture(scope="module")
def probe_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write(tmp_path_factory.mktemp("probe"), VALID)


@pytest.mark.parametrize("key", _PROBE_KEYS)
def test_no_bad_value_escapes_as_another_exception(probe_file: Path, key: str) -> None:
    outcomes: list[Scenario | ScenarioError] = []
    for value in _PROBE_VALUES:
        try:
            outcomes.append(load_scenario(probe_file, [f"{key}={value}"]))
        except ScenarioError as error:
            assert error.source == str(probe_file)
            assert error.field
            assert "\n" not in str(error)
            outcomes.append(error)

    assert any(isinstance(outcome, ScenarioError) for outcome in outcomes)


# --- overrides -------------------------------------------------------------------------------


def test_override_dotted_key_reaches_every_agent(tmp_path: Path) -> None:
    scenario = load_scenario(write(tmp_path, VALID), ["guidance.k_att=0.02"])

    assert [agent.guidance.attraction.k_att for agent in scenario.agents] == [0.02, 0.02]


def test_override_agent_guidance_key(tmp_path: Path) -> None:
    scenario = load_scenario(write(tmp_path, VALID), ["agents.uav2.guidance.form=gradient"])

    assert scenario.agents[1].guidance.repulsion.form == "gradient"


def test_override_vehicle_keys(tmp_path: Path) -> None:
    scenario = load_scenario(
        write(tmp_path, VALID),
        ["vehicle.roll_damping=100", "agents.uav1.vehicle.max_substep_s=0.01"],
    )

    first, second = scenario.agents
    assert [first.vehicle.roll_damping, second.vehicle.roll_damping] == [100.0, 100.0]
    assert first.vehicle.max_substep == 0.01
    assert second.vehicle.max_substep == CoordinatedTurn().max_substep


def test_override_method_drops_the_keys_of_the_replaced_law_from_its_table(
    tmp_path: Path,
) -> None:
    # like --method: the keys the new law also has are kept
    scenario = load_scenario(
        write(tmp_path, VALID),
        ["agents.uav1.guidance.method=cauchy", "agents.uav2.guidance.method=khatib"],
    )

    first, second = scenario.agents
    assert first.guidance.name == "cauchy"
    assert first.guidance.repulsion == CauchyRepulsion()  # khatib_gain = 2.5 dropped
    assert first.vehicle.autopilot.max_bank == pytest.approx(math.radians(20.0))
    assert second.guidance.name == "khatib"
    assert second.guidance.repulsion == KhatibRepulsion()  # form = "paper" dropped
    for agent in (first, second):
        assert agent.guidance.attraction.k_att == 0.01


def test_override_method_keeps_keys_of_no_law_for_the_parser_to_name(tmp_path: Path) -> None:
    path = write(tmp_path, VALID)

    error = load_error(
        path, ("agents.uav2.guidance.k_atr=0.01", "agents.uav2.guidance.method=none")
    )

    assert error.field == "agents[1].guidance.k_atr"
    assert "did you mean 'k_att'?" in str(error)
    assert_names(error, path, 0.01)


def test_override_scenario_method_leaves_agent_tables_alone(tmp_path: Path) -> None:
    # only the table whose method is set loses the replaced law's keys: uav2's own
    # table still holds the Cauchy form, which Khatib's law does not take
    path = write(tmp_path, VALID)

    error = load_error(path, ("guidance.method=khatib",))

    assert error.field == "agents[1].guidance.form"
    assert "unknown key here (a key of method 'cauchy', not of 'khatib')" in str(error)
    assert_names(error, path, "paper")


def test_override_builtin_method_drops_the_keys_of_the_replaced_law() -> None:
    # buildings-and-intruder's [guidance] sets k_rep0, a key of the Cauchy law only
    (agent,) = load_scenario("buildings-and-intruder", ["guidance.method=khatib"]).agents

    assert agent.guidance.name == "khatib"
    assert agent.guidance.attraction.k_att == 0.008


def test_override_top_level_number(tmp_path: Path) -> None:
    scenario = load_scenario(write(tmp_path, VALID), ["duration_s=100"])

    assert scenario.duration == 100.0


def test_override_by_index_and_by_id(tmp_path: Path) -> None:
    scenario = load_scenario(
        write(tmp_path, VALID), ["agents.0.airspeed_mps=20", "agents.uav2.airspeed_mps=18.5"]
    )

    assert [agent.airspeed for agent in scenario.agents] == [20.0, 18.5]


def test_override_obstacle_by_id(tmp_path: Path) -> None:
    scenario = load_scenario(write(tmp_path, VALID), ["obstacles.tower.protected_radius_m=15"])

    assert scenario.obstacles[0].protected_radius == 15.0


def test_override_values_are_toml(tmp_path: Path) -> None:
    scenario = load_scenario(
        write(tmp_path, VALID),
        [
            "agents.uav2.start=[300, 20]",
            "agents.uav2.guidance.head_on_tie_break=false",
            "guidance.jitter_suppression=false",
            'name="quoted name"',
            "description=two words",
        ],
    )

    first, second = scenario.agents
    assert second.start == (300.0, 20.0)
    assert second.guidance.repulsion.head_on_tie_break is False
    # a key both the law and the autopilot take reaches both
    for agent in (first, second):
        assert agent.guidance.confidence.jitter_suppression is False
        assert agent.vehicle.autopilot.jitter_suppression is False
    assert scenario.name == "quoted name"
    assert scenario.description == "two words"


def test_override_value_that_is_not_toml_is_a_bare_string() -> None:
    result = apply_overrides({}, ["guidance.form=paper", "name=a = b"], "x")

    assert result == {"guidance": {"form": "paper"}, "name": "a = b"}


def test_override_creates_missing_guidance_and_vehicle_tables() -> None:
    data = {"agents": [{"id": "uav1"}]}

    result = apply_overrides(
        data,
        [
            "guidance.k_att=0.01",
            "agents.uav1.guidance.gamma=0.5",
            "vehicle.roll_damping=100",
            "agents.uav1.vehicle.model=kinematic",
        ],
        "x",
    )

    assert result["guidance"] == {"k_att": 0.01}
    assert result["vehicle"] == {"roll_damping": 100}
    assert result["agents"][0]["guidance"] == {"gamma": 0.5}
    assert result["agents"][0]["vehicle"] == {"model": "kinematic"}


def test_override_does_not_mutate_its_input() -> None:
    data = tomllib.loads(VALID)
    before = tomllib.loads(VALID)

    result = apply_overrides(data, ["agents.0.airspeed_mps=20", "guidance.k_att=0.02"], "x")

    assert data == before
    assert result is not data
    assert result["agents"][0]["airspeed_mps"] == 20
    assert result["guidance"]["k_att"] == 0.02
    assert result["agents"] is not data["agents"]


def test_overrides_apply_in_order() -> None:
    result = apply_overrides({}, ["duration_s=1", "duration_s=2"], "x")

    assert result["duration_s"] == 2


def test_override_with_unknown_key_reports_its_path(tmp_path: Path) -> None:
    path = write(tmp_path, VALID)

    error = load_error(path, ("agents.uav2.guidance.k_atr=0.01",))

    assert error.field == "agents[1].guidance.k_atr"
    assert "unknown key" in str(error)
    assert "did you mean 'k_att'?" in str(error)
    assert_names(error, path, 0.01)


def test_override_with_bad_value_reports_the_field(tmp_path: Path) -> None:
    path = write(tmp_path, VALID)

    error = load_error(path, ("agents.uav1.airspeed_mps=-4",))

    assert error.field == "agents[0].airspeed_mps"
    assert_names(error, path, -4)


def test_override_with_bad_vehicle_model_reports_the_field(tmp_path: Path) -> None:
    path = write(tmp_path, VALID)

    error = load_error(path, ("vehicle.model=rigid",))

    assert error.field == "vehicle.model"
    assert "must be one of 'kinematic'" in str(error)
    assert_names(error, path, "rigid")


@pytest.mark.parametrize(
    ("override", "field", "problem"),
    [
        ("duration_s", "--set duration_s", "KEY=VALUE"),
        ("=5", "--set", "empty key"),
        ("agents..id=x", "--set agents..id", "empty key"),
        ("agents.5.airspeed_mps=20", "--set agents.5.airspeed_mps", "index 5 out of range"),
        ("agents.-1.airspeed_mps=20", "--set agents.-1.airspeed_mps", "out of range"),
        ("agents.uav9.airspeed_mps=20", "--set agents.uav9.airspeed_mps", "'uav9'"),
        ("tuning.gain=2", "--set tuning.gain", "no table 'tuning'"),
        ("name.first=a", "--set name.first", "not a table"),
    ],
)
def test_bad_override(tmp_path: Path, override: str, field: str, problem: str) -> None:
    path = write(tmp_path, VALID)

    error = load_error(path, (override,))

    assert error.field == field
    assert problem in str(error)
    assert_names(error, path, override)


def test_unknown_id_lists_the_known_ones() -> None:
    with pytest.raises(ScenarioError) as info:
        apply_overrides(tomllib.loads(VALID), ["agents.uav9.airspeed_mps=1"], "src")

    assert "'uav1'" in str(info.value)
    assert "'uav2'" in str(info.value)


# --- built-in scenarios ----------------------------------------------------------------------


def test_builtin_names_are_sorted_and_include_head_on() -> None:
    names = builtin_scenario_names()

    assert names == sorted(names)
    assert "head-on" in names
    assert all(not name.endswith(".toml") for name in names)


def test_every_builtin_loads_by_name() -> None:
    for name in builtin_scenario_names():
        scenario = load_scenario(name)
        assert isinstance(scenario, Scenario)
        assert tomllib.loads(builtin_scenario_path_text(name))["name"] == scenario.name
        for agent in scenario.agents:
            assert isinstance(agent.guidance, PotentialFieldLaw)
            assert isinstance(agent.vehicle, CoordinatedTurn)


def test_builtin_guidance_table_reaches_the_law() -> None:
    # buildings-and-intruder sets the paper's Table 2 gains in its [guidance] table
    (agent,) = load_scenario("buildings-and-intruder").agents

    assert agent.guidance.attraction.k_att == 0.008
    assert agent.guidance.repulsion.k_rep0 == 30.0


def test_builtin_listing_gives_the_file_descriptions() -> None:
    listing = list_builtin_scenarios()

    assert [entry["name"] for entry in listing] == builtin_scenario_names()
    for entry in listing:
        assert set(entry) == {"name", "description"}
        assert entry["description"] == load_scenario(entry["name"]).description


def test_builtin_with_overrides_names_the_builtin() -> None:
    error = load_error("head-on", ("duration_s=-1",))

    assert error.source == "head-on"
    assert error.field == "duration_s"
    assert error.value == -1
    assert str(error) == "head-on: duration_s: must be positive (got -1)"


def test_unknown_builtin_name() -> None:
    with pytest.raises(ScenarioError) as info:
        builtin_scenario_path_text("no-such-scenario")

    assert info.value.source == "no-such-scenario"
    assert "head-on" in str(info.value)


def test_path_like_is_always_a_path(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)

    error = load_error(Path("head-on"))

    assert error.source == "head-on"
    assert "not found" in str(error)


# --- the error type --------------------------------------------------------------------------


def test_error_text_omits_empty_parts() -> None:
    assert str(ScenarioError("f.toml", "a.b", "bad", 3)) == "f.toml: a.b: bad (got 3)"
    assert str(ScenarioError("f.toml", "", "bad", "x")) == "f.toml: bad (got 'x')"
    assert str(ScenarioError("f.toml", "a.b", "bad")) == "f.toml: a.b: bad"


def test_error_survives_pickling() -> None:
    error = ScenarioError("f.toml", "agents[1].id", "repeats the id of agents[0]", "uav1")

    copy = pickle.loads(pickle.dumps(error))

    assert (copy.source, copy.field, copy.problem, copy.value) == (
        "f.toml",
        "agents[1].id",
        "repeats the id of agents[0]",
        "uav1",
    )
    assert str(copy) == str(error)


def test_the_readme_scenario_example_parses_to_what_its_comments_say() -> None:
    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text(encoding="utf-8")
    (example,) = [
        block
        for block in re.findall(r"```toml\n(.*?)```", readme, flags=re.DOTALL)
        if "[[agents]]" in block
    ]
    scenario = parse_scenario(tomllib.loads(example), "README.md")
    (agent,) = scenario.agents
    assert agent.guidance.name == "cauchy" and agent.vehicle.name == "kinematic"
    assert agent.vehicle.max_bank == pytest.approx(math.radians(35.0))
    assert agent.course == pytest.approx(math.radians(45.0))
    assert scenario.obstacles[0].protected_radius == 11.0


@pytest.mark.parametrize(
    ("old", "new", "field", "value", "problem"),
    [
        ("roll_damping = 90.0", "roll_damping = 0", "vehicle.roll_damping", 0, "(0, 10000] 1/s"),
        (
            "protected_radius_m = 30.0",
            "protected_radius_m = -1.5",
            "agents[0].protected_radius_m",
            -1.5,
            "(0, 1e+06] m",
        ),
        (
            "protected_radius_m = 11.0",
            "protected_radius_m = 0",
            "obstacles[0].protected_radius_m",
            0,
            "(0, 1e+06] m",
        ),
        (
            "roll_stiffness = 2500.0",
            "roll_stiffness = -1",
            "agents[0].vehicle.roll_stiffness",
            -1,
            "(0, 1e+06] 1/s^2",
        ),
    ],
)
def test_out_of_a_bounded_range(
    tmp_path: Path, old: str, new: str, field: str, value: object, problem: str
) -> None:
    error = assert_field_error(tmp_path, edited(old, new), field, value, "must lie in")
    assert error.problem == f"must lie in {problem}"
