"""Tests of scenario-file parsing, overrides and built-in scenarios."""

from __future__ import annotations

import math
import pickle
import tomllib
from pathlib import Path

import pytest

from wingfield.guidance import GuidanceParams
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
)
from wingfield.sim.scenario import DEFAULT_DT, Scenario

VALID = """\
name = "crossing"
description = "Two UAVs cross near a tower"
duration_s = 200
dt_s = 0.1

[guidance]
form = "paper"
max_bank_deg = 30
course_at_infinity_deg = 45.0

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

[[agents]]
id = "uav2"
start = [800.0, 0.0]
goal = [0.0, 800.0]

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


def test_scenario_guidance_applies_to_every_agent_and_agent_tables_override_it(
    tmp_path: Path,
) -> None:
    first, second = load_scenario(write(tmp_path, VALID)).agents

    assert second.guidance == GuidanceParams(
        form="paper", max_bank=math.radians(30.0), course_at_infinity=math.radians(45.0)
    )
    assert first.guidance.method == "khatib"
    assert first.guidance.max_bank == pytest.approx(math.radians(20.0))
    assert first.guidance.form == "paper"
    assert first.guidance.course_at_infinity == pytest.approx(math.radians(45.0))
    assert first.guidance.k_att == GuidanceParams().k_att


def test_obstacle_values_and_default_velocity(tmp_path: Path) -> None:
    tower, intruder = load_scenario(write(tmp_path, VALID)).obstacles

    assert tower.position == (500.0, 550.0)
    assert tower.velocity == (0.0, 0.0)
    assert tower.protected_radius == 11.0
    assert intruder.velocity == (0.0, -10.0)


def test_defaults_of_a_minimal_file(tmp_path: Path) -> None:
    text = 'name = "m"\nduration_s = 10\n[[agents]]\nid = "a"\nstart = [0, 0]\ngoal = [100, 0]\n'
    scenario = load_scenario(write(tmp_path, text))

    assert scenario.dt == DEFAULT_DT
    assert scenario.description == ""
    assert scenario.obstacles == ()
    assert scenario.agents[0].guidance == GuidanceParams()


def test_guidance_defaults_come_from_guidance_params() -> None:
    defaults = guidance_defaults()
    params = GuidanceParams()

    assert defaults["max_bank_deg"] == pytest.approx(math.degrees(params.max_bank))
    assert defaults["course_at_infinity_deg"] == pytest.approx(
        math.degrees(params.course_at_infinity)
    )
    assert defaults["head_on_tie_break"] is params.head_on_tie_break
    assert defaults["method"] == params.method


def test_guidance_defaults_written_to_a_file_give_the_default_params() -> None:
    data = {
        "name": "d",
        "duration_s": 10,
        "guidance": guidance_defaults(),
        "agents": [{"id": "a", "start": [0, 0], "goal": [100, 0]}],
    }
    parsed = parse_scenario(data, "defaults").agents[0].guidance
    expected = GuidanceParams()

    for name in expected.__dataclass_fields__:
        assert getattr(parsed, name) == pytest.approx(getattr(expected, name)), name


def test_a_moving_obstacle_may_start_near_an_agent(tmp_path: Path) -> None:
    text = edited("position = [0.0, 500.0]", "position = [0.0, 5.0]")

    scenario = load_scenario(write(tmp_path, text))

    assert scenario.obstacles[1].position == (0.0, 5.0)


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
        ('form = "paper"', 'fom = "paper"', "guidance.fom", "paper"),
        ("heading_deg = 90.0", "heading = 90.0", "agents[0].heading", 90.0),
        ('method = "khatib"', 'methd = "khatib"', "agents[0].guidance.methd", "khatib"),
        ("protected_radius_m = 11.0", "radius_m = 11.0", "obstacles[0].radius_m", 11.0),
    ],
)
def test_unknown_key(tmp_path: Path, old: str, new: str, field: str, value: object) -> None:
    path = write(tmp_path, edited(old, new))

    error = load_error(path)

    assert error.field == field
    assert "unknown key" in str(error)
    assert_names(error, path, value)


def test_unknown_key_suggests_the_close_one(tmp_path: Path) -> None:
    error = load_error(write(tmp_path, edited("airspeed_mps = 15.0", "airspeed_mp = 15.0")))

    assert "did you mean 'airspeed_mps'?" in str(error)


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
        ('form = "paper"', "head_on_tie_break = 1", "guidance.head_on_tie_break", 1),
        ('form = "paper"', "form = 1", "guidance.form", 1),
        ("start = [800.0, 0.0]", 'start = ["800", 0.0]', "agents[1].start", ["800", 0.0]),
        ("start = [800.0, 0.0]", "start = [true, 0.0]", "agents[1].start", [True, 0.0]),
        ("velocity = [0.0, -10.0]", "velocity = -10.0", "obstacles[1].velocity", -10.0),
    ],
)
def test_wrong_type(tmp_path: Path, old: str, new: str, field: str, value: object) -> None:
    path = write(tmp_path, edited(old, new))

    error = load_error(path)

    assert error.field == field
    assert "expected" in str(error)
    assert_names(error, path, value)


@pytest.mark.parametrize(
    ("line", "field", "value"),
    [
        ('guidance = "fast"', "guidance", "fast"),
        ("agents = 3", "agents", 3),
        ('obstacles = "x"', "obstacles", "x"),
        ("agents = [1]", "agents[0]", 1),
        ("obstacles = [[0, 0]]", "obstacles[0]", [0, 0]),
    ],
)
def test_a_table_that_is_not_a_table(tmp_path: Path, line: str, field: str, value: object) -> None:
    agent = '{ id = "a", start = [0, 0], goal = [100, 0] }'
    agents = "" if line.startswith("agents") else f"agents = [{agent}]\n"
    path = write(tmp_path, f'name = "m"\nduration_s = 10\n{agents}{line}\n')

    error = load_error(path)

    assert error.field == field
    assert "expected" in str(error)
    assert_names(error, path, value)


@pytest.mark.parametrize(
    ("old", "new", "field"),
    [
        ("duration_s = 200", "duration_s = inf", "duration_s"),
        ("airspeed_mps = 15.0", "airspeed_mps = nan", "agents[0].airspeed_mps"),
        ("heading_deg = 90.0", "heading_deg = -inf", "agents[0].heading_deg"),
        ("start = [800.0, 0.0]", "start = [800.0, inf]", "agents[1].start"),
        ('form = "paper"', "k_att = inf", "guidance.k_att"),
    ],
)
def test_non_finite_number(tmp_path: Path, old: str, new: str, field: str) -> None:
    path = write(tmp_path, edited(old, new))

    error = load_error(path)

    assert error.field == field
    assert "finite" in str(error)
    bad = new.split(" = ", 1)[1]
    assert bad in str(error)
    assert path.name in str(error)


@pytest.mark.parametrize(
    ("old", "new", "field", "value"),
    [
        ("airspeed_mps = 15.0", "airspeed_mps = 0", "agents[0].airspeed_mps", 0),
        (
            "protected_radius_m = 30.0",
            "protected_radius_m = -1.5",
            "agents[0].protected_radius_m",
            -1.5,
        ),
        ("goal_radius_m = 40.0", "goal_radius_m = 0.0", "agents[0].goal_radius_m", 0.0),
        (
            "protected_radius_m = 11.0",
            "protected_radius_m = 0",
            "obstacles[0].protected_radius_m",
            0,
        ),
        ("duration_s = 200", "duration_s = 0", "duration_s", 0),
        ("dt_s = 0.1", "dt_s = -0.1", "dt_s", -0.1),
    ],
)
def test_non_positive(tmp_path: Path, old: str, new: str, field: str, value: object) -> None:
    path = write(tmp_path, edited(old, new))

    error = load_error(path)

    assert error.field == field
    assert "must be positive" in str(error)
    assert_names(error, path, value)


def test_step_longer_than_duration(tmp_path: Path) -> None:
    path = write(tmp_path, edited("dt_s = 0.1", "dt_s = 300"))

    error = load_error(path)

    assert error.field == "dt_s"
    assert "duration_s" in str(error)
    assert_names(error, path, 300)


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
    path = write(tmp_path, edited(old, new))

    error = load_error(path)

    assert error.field == field
    assert "2 numbers" in str(error)
    assert_names(error, path, value)


@pytest.mark.parametrize(
    ("old", "new", "field", "value"),
    [
        ('method = "khatib"', 'method = "potential"', "agents[0].guidance.method", "potential"),
        ('form = "paper"', 'form = "Paper"', "guidance.form", "Paper"),
        ('form = "paper"', 'attraction = "quadratic"', "guidance.attraction", "quadratic"),
    ],
)
def test_bad_choice(tmp_path: Path, old: str, new: str, field: str, value: object) -> None:
    path = write(tmp_path, edited(old, new))

    error = load_error(path)

    assert error.field == field
    assert "must be one of" in str(error)
    assert_names(error, path, value)


def test_bad_choice_lists_the_options(tmp_path: Path) -> None:
    error = load_error(write(tmp_path, edited('form = "paper"', 'form = "Paper"')))

    assert "'gradient'" in str(error)
    assert "'paper'" in str(error)


@pytest.mark.parametrize(
    ("old", "new", "field", "value"),
    [
        ('id = "uav2"', 'id = "uav1"', "agents[1].id", "uav1"),
        ('id = "intruder"', 'id = "uav2"', "obstacles[1].id", "uav2"),
    ],
)
def test_duplicate_ids(tmp_path: Path, old: str, new: str, field: str, value: object) -> None:
    path = write(tmp_path, edited(old, new))

    error = load_error(path)

    assert error.field == field
    assert "duplicate id" in str(error)
    assert_names(error, path, value)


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
    ("old", "new", "field", "value"),
    [
        ("start = [800.0, 0.0]", "start = [505.0, 550.0]", "agents[1].start", [505.0, 550.0]),
        ("goal = [0.0, 800.0]", "goal = [500.0, 540.0]", "agents[1].goal", [500.0, 540.0]),
    ],
)
def test_agent_inside_a_static_obstacle(
    tmp_path: Path, old: str, new: str, field: str, value: object
) -> None:
    path = write(tmp_path, edited(old, new))

    error = load_error(path)

    assert error.field == field
    assert "'tower'" in str(error)
    assert_names(error, path, value)


def test_agents_starting_too_close(tmp_path: Path) -> None:
    text = edited("start = [800.0, 0.0]", "start = [20.0, 0.0]")
    path = write(tmp_path, text)

    error = load_error(path)

    assert error.field == "agents[1].start"
    assert "'uav1'" in str(error)
    assert "'uav2'" in str(error)
    assert "20 m apart" in str(error)
    assert_names(error, path, [20.0, 0.0])


def test_larger_protected_radius_decides_the_spacing(tmp_path: Path) -> None:
    text = edited("start = [800.0, 0.0]", "start = [35.0, 0.0]\nprotected_radius_m = 40.0")

    error = load_error(write(tmp_path, text))

    assert error.field == "agents[1].start"
    assert "40 m" in str(error)


@pytest.mark.parametrize(
    ("old", "new", "field", "value"),
    [
        ("max_bank_deg = 30", "max_bank_deg = 95", "guidance.max_bank_deg", 95),
        (
            'method = "khatib"',
            "khatib_influence = 0.5",
            "agents[0].guidance.khatib_influence",
            0.5,
        ),
        ('form = "paper"', "tie_break_band = -1.0", "guidance.tie_break_band", -1.0),
        ('form = "paper"', "gamma = 0", "guidance.gamma", 0),
    ],
)
def test_guidance_params_rejections_become_scenario_errors(
    tmp_path: Path, old: str, new: str, field: str, value: object
) -> None:
    path = write(tmp_path, edited(old, new))

    error = load_error(path)

    assert error.field == field
    assert_names(error, path, value)


@pytest.mark.parametrize(
    ("new", "problem"),
    [
        ("max_bank_deg = 95", "max_bank_deg must lie in (0, 90) deg"),
        ("course_dead_zone_deg = 90.0", "course_dead_zone_deg must lie in [0, 90) deg"),
        ("reversal_taper_deg = 200.0", "reversal_taper_deg must lie in [0, 180] deg"),
        (
            "reversal_hysteresis_deg = 80.0",
            "reversal_hysteresis_deg must lie in [0, 90 - reversal_taper_deg] deg",
        ),
        (
            "bank_dead_zone_deg = 31.0",
            "bank_dead_zone_deg must lie below max_bank_deg (30 deg) with jitter_suppression",
        ),
    ],
)
def test_rejected_degree_keys_are_explained_in_degrees(
    tmp_path: Path, new: str, problem: str
) -> None:
    # the file writes degrees: the bounds and the angles the message names must match
    # the value it quotes, not the radians GuidanceParams checks
    added = new if new.startswith("max_bank_deg") else "max_bank_deg = 30\n" + new
    error = load_error(write(tmp_path, edited("max_bank_deg = 30", added)))

    assert error.problem == problem
    assert "rad" not in str(error) and "pi" not in str(error)


def test_agent_guidance_rejection_is_blamed_on_the_table_that_set_it(tmp_path: Path) -> None:
    error = load_error(write(tmp_path, edited("max_bank_deg = 20.0", "max_bank_deg = 90.0")))

    assert error.field == "agents[0].guidance.max_bank_deg"
    assert error.value == 90.0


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
    "agents",
    "obstacles",
    *(f"agents.0.{key}" for key in ("id", "start", "goal", "airspeed_mps", "heading_deg")),
    *(f"agents.0.{key}" for key in ("protected_radius_m", "goal_radius_m", "guidance")),
    *(f"obstacles.1.{key}" for key in ("id", "position", "velocity", "protected_radius_m")),
    *(f"guidance.{key}" for key in guidance_defaults()),
    *(f"agents.uav2.guidance.{key}" for key in guidance_defaults()),
]
_PROBE_VALUES = ["0", "-1", "95", "1e308", "inf", "nan", "true", '"x"', "[1]", "[1, 2]", "{}"]


@pytest.mark.parametrize("key", _PROBE_KEYS)
def test_no_bad_value_escapes_as_another_exception(tmp_path: Path, key: str) -> None:
    path = write(tmp_path, VALID)
    outcomes: list[Scenario | ScenarioError] = []
    for value in _PROBE_VALUES:
        try:
            outcomes.append(load_scenario(path, [f"{key}={value}"]))
        except ScenarioError as error:
            assert error.source == str(path)
            assert error.field
            outcomes.append(error)

    assert any(isinstance(outcome, ScenarioError) for outcome in outcomes)


# --- overrides -------------------------------------------------------------------------------


def test_override_dotted_key(tmp_path: Path) -> None:
    scenario = load_scenario(write(tmp_path, VALID), ["guidance.form=gradient"])

    assert [agent.guidance.form for agent in scenario.agents] == ["gradient", "gradient"]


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
            "guidance.head_on_tie_break=false",
            'name="quoted name"',
            "description=two words",
        ],
    )

    assert scenario.agents[1].start == (300.0, 20.0)
    assert scenario.agents[1].guidance.head_on_tie_break is False
    assert scenario.name == "quoted name"
    assert scenario.description == "two words"


def test_override_value_that_is_not_toml_is_a_bare_string() -> None:
    result = apply_overrides({}, ["guidance.form=paper", "name=a = b"], "x")

    assert result == {"guidance": {"form": "paper"}, "name": "a = b"}


def test_override_creates_missing_guidance_tables() -> None:
    data = {"agents": [{"id": "uav1"}]}

    result = apply_overrides(data, ["guidance.k_att=0.01", "agents.uav1.guidance.gamma=0.5"], "x")

    assert result["guidance"] == {"k_att": 0.01}
    assert result["agents"][0]["guidance"] == {"gamma": 0.5}


def test_override_does_not_mutate_its_input() -> None:
    data = tomllib.loads(VALID)
    before = tomllib.loads(VALID)

    result = apply_overrides(data, ["agents.0.airspeed_mps=20", "guidance.form=gradient"], "x")

    assert data == before
    assert result is not data
    assert result["agents"][0]["airspeed_mps"] == 20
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


def test_override_with_bad_value_reports_the_field(tmp_path: Path) -> None:
    path = write(tmp_path, VALID)

    error = load_error(path, ("agents.uav1.airspeed_mps=-4",))

    assert error.field == "agents[0].airspeed_mps"
    assert_names(error, path, -4)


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
    assert str(error).startswith("head-on: duration_s: ")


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
    error = ScenarioError("f.toml", "agents[0].id", "duplicate id", "uav1")

    copy = pickle.loads(pickle.dumps(error))

    assert (copy.source, copy.field, copy.problem, copy.value) == (
        "f.toml",
        "agents[0].id",
        "duplicate id",
        "uav1",
    )
    assert str(copy) == str(error)
