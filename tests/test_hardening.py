"""Every bad input the hardening issue lists, with its exact input: refused at once with
exit 2 (or the documented exception), one line naming the field and the value, and
nothing left in ``--out``."""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np
import pytest

from wingfield.cli import main
from wingfield.fields import cauchy_force, cauchy_potential, khatib_force
from wingfield.io import load_scenario
from wingfield.io.scenario_file import DEFAULT_AGENT_RADIUS, DEFAULT_AIRSPEED
from wingfield.sim import simulate
from wingfield.sim.scenario import AgentSpec, ObstacleSpec, Scenario
from wingfield.validation import FieldError

SCENARIO = """\
name = "probe"
duration_s = 100.0

[[agents]]
id = "uav1"
start = [0.0, 0.0]
goal = [800.0, 0.0]

[[obstacles]]
id = "tower"
position = [400.0, 100.0]
protected_radius_m = 20.0
"""

CAMPAIGN = """\
name = "probe"
runs = 20
seed = 1

[encounter]
kind = "pairwise"
"""


def refused(
    arguments: list[str], out: Path, capsys: pytest.CaptureFixture[str], *fragments: str
) -> str:
    """Run the command line; check exit 2, one line holding every fragment, within a
    second, and an ``out`` folder left empty or absent."""
    started = time.perf_counter()
    code = main(arguments)
    elapsed = time.perf_counter() - started
    error = capsys.readouterr().err
    assert code == 2, error
    assert error.count("\n") == 1 and error.startswith("wingfield: error: "), error
    for fragment in fragments:
        assert fragment in error, (fragment, error)
    assert elapsed < 1.0, elapsed
    assert not out.exists() or not any(out.iterdir())
    return error


@pytest.mark.parametrize(
    ("override", "fragments"),
    [
        # a step of 750 m at 15 m/s
        ("dt_s=50", ["probe.toml: dt_s: is too long a step", "at most 1.33 s", "(got 50)"]),
        # start on the goal
        (
            "agents.uav1.goal=[0,0]",
            ["agents[0].goal: lies 0 m from the start", "(got [0.0, 0.0])"],
        ),
        # coordinates and speeds beyond the documented bounds
        (
            "agents.uav1.start=[1e300,0]",
            ["agents[0].start: must have components within +-1e+06 m", "1e+300"],
        ),
        (
            "obstacles.tower.velocity=[1e308,1e308]",
            ["obstacles[0].velocity: must have components within +-1000 m/s", "1e+308"],
        ),
        ("agents.uav1.airspeed_mps=1e6", ["agents[0].airspeed_mps: must lie in [1, 1000] m/s"]),
        # below any fixed-wing's airspeed (a denormal overflowed g / V)
        ("agents.uav1.airspeed_mps=2.2e-313", ["agents[0].airspeed_mps: must lie in [1, 1000]"]),
        # a roll loop too stiff to integrate (8.7e80 gave NaN positions)
        ("vehicle.roll_stiffness=8.7e80", ["vehicle.roll_stiffness: must lie in (0, 1e+06]"]),
        # a radius whose ellipse overflowed the field's arithmetic
        (
            "agents.uav1.protected_radius_m=1e308",
            ["agents[0].protected_radius_m: must lie in (0, 1e+06] m"],
        ),
        # names that print as something else
        ('name="uav\\u0000one"', ["name: must not hold control or formatting", "U+0000 at 3"]),
        ('agents.uav1.id="uav\\u202e1"', ["agents[0].id: must not hold control", "U+202E at 3"]),
    ],
)
def test_a_meaningless_scenario_is_refused_naming_the_field(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], override: str, fragments: list[str]
) -> None:
    path = tmp_path / "probe.toml"
    path.write_text(SCENARIO)
    out = tmp_path / "out"
    refused(["run", str(path), "--set", override, "--out", str(out)], out, capsys, *fragments)


def test_a_moving_obstacle_on_an_agent_start_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "probe.toml"
    path.write_text(SCENARIO)
    out = tmp_path / "out"
    refused(
        [
            "run",
            str(path),
            "--set",
            "obstacles.tower.position=[0,5]",
            "--set",
            "obstacles.tower.velocity=[1,0]",
            "--out",
            str(out),
        ],
        out,
        capsys,
        "agents[0].start: lies inside moving obstacle 'tower' at t = 0: 5 m from its centre",
    )


@pytest.mark.parametrize(
    ("text", "fragments"),
    [
        pytest.param(
            CAMPAIGN + "time_to_cpa_s = 1e9\n",
            ["encounter.time_to_cpa_s: must lie in (0, 3600] s", "(got 1000000000.0)"],
            id="time_to_cpa",
        ),
        pytest.param(
            CAMPAIGN + "intruder_airspeed_mps = [10, 1e5]\n",
            ["encounter.intruder_airspeed_mps: must lie in"],
            id="intruder_airspeed",
        ),
        pytest.param(
            CAMPAIGN + "miss_distance_m = [0, 1e12]\n",
            ["encounter.miss_distance_m: must lie in [0, 1e+06] m"],
            id="miss_distance",
        ),
        pytest.param(
            CAMPAIGN.replace("seed = 1", "seed = 1\ndt_s = 1.0"),
            ["dt_s: is too long a step for the encounter's speeds: at most 0.545 s"],
            id="step",
        ),
        pytest.param(
            CAMPAIGN + "\n[faults]\nlatency_s = [0.0, 1e6]\n",
            ["faults.latency_s: must lie in [0, 60] s"],
            id="latency",
        ),
        pytest.param(
            CAMPAIGN + "\n[faults]\nupdate_rate_hz = [0.0, 1e-300]\n",
            ["faults.update_rate_hz: must be 0 (every step) or at least 0.000278 Hz"],
            id="update_rate",
        ),
    ],
)
def test_a_campaign_beyond_its_bounds_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], text: str, fragments: list[str]
) -> None:
    path = tmp_path / "c.toml"
    path.write_text(text)
    out = tmp_path / "out"
    refused(["campaign", str(path), "--out", str(out)], out, capsys, *fragments)


def test_format_without_out_is_refused(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    refused(
        ["run", "head-on", "--format", "parquet"],
        tmp_path / "none",
        capsys,
        "--format parquet: names the data files of --out DIR",
    )


def test_a_byte_order_mark_is_read_as_the_utf8_signature_it_is(tmp_path: Path) -> None:
    path = tmp_path / "bom.toml"
    path.write_bytes(b"\xef\xbb\xbf" + SCENARIO.encode())
    assert load_scenario(path).name == "probe"


# --- the library's constructors check what the files check --------------------------------


def test_agent_ids_must_be_non_blank_strings() -> None:
    with pytest.raises(FieldError, match="id must not be empty"):
        AgentSpec(id="", start=(0.0, 0.0), goal=(500.0, 0.0))
    with pytest.raises(FieldError, match="id must be a string, got 3"):
        AgentSpec(id=3, start=(0.0, 0.0), goal=(500.0, 0.0))  # type: ignore[arg-type]


def test_the_library_defaults_are_the_files_defaults() -> None:
    agent = AgentSpec(id="a", start=(0.0, 0.0), goal=(500.0, 0.0))
    from_file = load_scenario("head-on").agents[0]
    assert agent.airspeed == DEFAULT_AIRSPEED == from_file.airspeed
    assert agent.protected_radius == DEFAULT_AGENT_RADIUS == from_file.protected_radius
    # an obstacle's radius is required in both
    with pytest.raises(TypeError, match="protected_radius"):
        ObstacleSpec(id="o", position=(1.0, 2.0))  # type: ignore[call-arg]


def test_an_agent_inside_a_static_obstacle_or_on_another_start_is_refused() -> None:
    agent = AgentSpec(id="a", start=(0.0, 0.0), goal=(500.0, 0.0))
    tower = ObstacleSpec(id="tower", position=(5.0, 0.0), protected_radius=10.0)
    with pytest.raises(FieldError, match=r"agents\[0\]\.start.*inside static obstacle"):
        Scenario(name="s", duration=60.0, agents=(agent,), obstacles=(tower,))
    twin = AgentSpec(id="b", start=(0.0, 0.0), goal=(0.0, 500.0))
    with pytest.raises(FieldError, match=r"agents\[1\]\.start.*closer than"):
        Scenario(name="s", duration=60.0, agents=(agent, twin))


def test_simulate_names_what_it_needs() -> None:
    with pytest.raises(TypeError, match=r"simulate needs a Scenario.*got str"):
        simulate("head-on")  # type: ignore[arg-type]


# --- NaN and infinity are refused where they enter -----------------------------------------


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_the_fields_refuse_non_finite_vectors(bad: float) -> None:
    with pytest.raises(ValueError, match=r"rel_pos must be finite, got (nan|inf|-inf)"):
        cauchy_force([bad, 0.0], [0.0, 15.0], 30.0)
    with pytest.raises(ValueError, match="rel_vel must be finite"):
        cauchy_potential([10.0, 0.0], [0.0, bad], 30.0)
    with pytest.raises(ValueError, match="must be finite"):
        khatib_force([bad, 0.0], 30.0, gain=1.0)


def test_every_law_refuses_a_non_finite_observation() -> None:
    from wingfield.guidance import METHODS, build_law
    from wingfield.guidance.protocol import Observation

    for method in METHODS:
        law = build_law(method)
        for field in range(7):
            arrays = [
                np.array([[0.0, 0.0]]),
                np.array([[15.0, 0.0]]),
                np.array([[800.0, 0.0]]),
                np.array([[0.0, 0.0]]),
                np.array([[[400.0, 10.0]]]),
                np.array([[[0.0, 0.0]]]),
            ]
            arrays.append(np.array([[30.0]]))
            arrays[field][..., 0] = math.nan
            observation = Observation(*arrays, np.array([[True]]))
            with pytest.raises(ValueError, match="must be finite"):
                law.command(observation, law.initial_memory((1,)), 0.05)


def test_the_onboard_call_refuses_non_finite_input() -> None:
    from wingfield.guidance import build_law
    from wingfield.kernels.onboard import NO_MEMORY, onboard_command, onboard_records
    from wingfield.models import HeadingAutopilot

    records = onboard_records(build_law(), HeadingAutopilot(), 0.05)
    bodies = np.array([[400.0, 10.0]]), np.zeros((1, 2)), np.array([30.0])
    own = (0.0, 0.0, 0.0, 15.0)
    assert math.isfinite(onboard_command(own, (800.0, 0.0), *bodies, records, NO_MEMORY, 9.8)[0])
    with pytest.raises(ValueError, match="own state and the goal must be finite"):
        onboard_command((math.nan, 0.0, 0.0, 15.0), (800.0, 0.0), *bodies, records, NO_MEMORY, 9.8)
    position = np.array([[400.0, math.inf]])
    with pytest.raises(ValueError, match="every body's position, velocity and radius"):
        onboard_command(own, (800.0, 0.0), position, *bodies[1:], records, NO_MEMORY, 9.8)


# --- the minor items ------------------------------------------------------------------------


def test_every_subcommand_has_a_description() -> None:
    import argparse

    from wingfield.cli import build_parser

    parser = build_parser()
    (commands,) = (
        action for action in parser._actions if isinstance(action, argparse._SubParsersAction)
    )
    for name, subparser in commands.choices.items():
        assert subparser.description and len(subparser.description) > 40, name


def test_field_help_names_the_axes_for_what_they_are(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        main(["field", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "semi-major" not in text and "semi-minor" not in text
    assert "half-axis along the direction theta" in text and "half-axis across theta" in text


def test_the_trajectory_csv_holds_no_negative_zero(tmp_path: Path) -> None:
    assert main(["run", "head-on", "--out", str(tmp_path)]) == 0
    (table,) = tmp_path.glob("*-trajectory.csv")
    cells = [cell for line in table.read_text().splitlines()[1:] for cell in line.split(",")]
    assert "-0" not in cells and "0" in cells


def test_progress_prints_plain_lines_when_not_on_a_terminal() -> None:
    import io

    from wingfield.commands.common import Progress

    stream = io.StringIO()
    with Progress(4, "flying", "flight", interval=0.0, stream=stream) as progress:
        for done in range(1, 5):
            progress.update_to(done)
    lines = stream.getvalue().splitlines()
    assert "\r" not in stream.getvalue()
    assert lines[0].startswith("flying: 1/4 flights (25%), ")
    assert lines[-1].startswith("flying: 4/4 flights (100%), ")
    quiet = io.StringIO()
    with Progress(4, "flying", "flight", stream=quiet) as progress:  # a short wait
        progress.update_to(4)
    assert quiet.getvalue() == ""
