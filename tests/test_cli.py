"""The ``wingfield`` command line: subcommands, JSON output, files written, bad input."""

from __future__ import annotations

import contextlib
import io
import json
import re
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest
from tables import read_csv

from wingfield.cli import build_parser, main
from wingfield.commands.common import EXIT_BAD_INPUT
from wingfield.commands.demo import DEMO_SCENARIOS
from wingfield.guidance import METHODS
from wingfield.io import load_scenario
from wingfield.io.results import TRAJECTORY_COLUMNS
from wingfield.sim import simulate

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
PAPER_SCENARIOS = ("head-on", "narrow-gap", "four-uav-crossing", "buildings-and-intruder")

TOP_KEYS = {
    "scenario",
    "method",
    "all_reached",
    "violations",
    "min_separation_m",
    "min_separation_ids",
    "min_separation_ratio",
    "min_separation_ratio_ids",
    "fleet_bank_reversals_per_min",
    "worst_agent_bank_reversals_per_min",
    "worst_agent_bank_reversals_id",
    "agents",
    "pairs",
}
AGENT_KEYS = {
    "id",
    "reached_goal",
    "time_to_goal_s",
    "path_length_m",
    "extra_path_length_m",
    "max_cross_track_m",
    "rms_cross_track_m",
    "max_bank_deg",
    "fraction_at_bank_limit",
    "bank_reversals_per_min",
    "rms_roll_rate_deg_s",
}
PAIR_KEYS = {
    "ids",
    "min_distance_m",
    "time_of_min_distance_s",
    "protected_radius_m",
    "violated",
    "at_start",
    "well_clear_distance_m",
    "well_clear_tau_mod_s",
    "first_loss_of_well_clear_s",
}
AT_START_KEYS = {
    "range_m",
    "time_to_cpa_s",
    "distance_at_cpa_m",
    "horizontal_miss_distance_m",
    "tau_mod_s",
    "closure_rate_mps",
}

#: A small scenario: one UAV past a tower a little off its line, a few hundred steps.
MINI = """\
name = "mini"
description = "one UAV past a tower"
duration_s = 60.0
dt_s = 0.1

[[agents]]
id = "uav1"
start = [0.0, 0.0]
goal = [400.0, 0.0]

[[obstacles]]
id = "tower"
position = [200.0, 10.0]
protected_radius_m = 15.0
"""


def run_cli(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    code = main(list(args))
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def run_json(capsys: pytest.CaptureFixture[str], *args: str) -> dict[str, Any]:
    code, out, err = run_cli(capsys, "run", *args, "--json")
    assert code == 0, err
    assert "Traceback" not in err
    data: dict[str, Any] = json.loads(out)
    return data


@pytest.fixture(scope="module")
def head_on() -> dict[str, Any]:
    """``wingfield run head-on --json``, parsed (flown once for the module)."""
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert main(["run", "head-on", "--json"]) == 0
    data: dict[str, Any] = json.loads(out.getvalue())
    return data


@pytest.fixture
def mini_file(tmp_path: Path) -> Path:
    path = tmp_path / "mini.toml"
    path.write_text(MINI, encoding="utf-8")
    return path


def assert_one_line_error(code: int, err: str, *fragments: str) -> None:
    assert code == EXIT_BAD_INPUT
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("wingfield: error: ")
    for fragment in fragments:
        assert fragment in lines[0], (fragment, lines[0])


# --- scenarios -----------------------------------------------------------------------------


def test_scenarios_lists_every_built_in_name_with_its_description(
    capsys: pytest.CaptureFixture[str],
) -> None:
    from wingfield.io import list_builtin_scenarios

    code, out, err = run_cli(capsys, "scenarios")
    assert code == 0
    assert err == ""
    listing = list_builtin_scenarios()
    lines = out.splitlines()
    assert len(lines) == len(listing)
    for line, entry in zip(lines, listing, strict=True):
        assert line.split()[0] == entry["name"]
        assert line.rstrip().endswith(entry["description"])
    for name in (*PAPER_SCENARIOS, "dense-traffic"):
        assert name in {line.split()[0] for line in lines}


def test_scenarios_json_is_a_list_of_name_and_description(
    capsys: pytest.CaptureFixture[str],
) -> None:
    code, out, _ = run_cli(capsys, "scenarios", "--json")
    assert code == 0
    listing = json.loads(out)
    assert isinstance(listing, list)
    assert all(set(entry) == {"name", "description"} for entry in listing)
    assert all(isinstance(entry["description"], str) and entry["description"] for entry in listing)
    names = [entry["name"] for entry in listing]
    assert names == sorted(names)
    assert {*PAPER_SCENARIOS, "dense-traffic"} <= set(names)


# --- run -----------------------------------------------------------------------------------


def documented_json_keys() -> set[str]:
    text = README.read_text(encoding="utf-8")
    paragraph = text[text.index("`wingfield run --json` prints") : text.index("Bad input")]
    return set(re.findall(r"`([a-z_]+)`", paragraph))


def test_run_json_has_the_documented_keys(head_on: dict[str, Any]) -> None:
    assert set(head_on) == TOP_KEYS
    assert head_on["agents"] and head_on["pairs"]
    for agent in head_on["agents"]:
        assert set(agent) == AGENT_KEYS
    for pair in head_on["pairs"]:
        assert set(pair) == PAIR_KEYS
        assert set(pair["at_start"]) == AT_START_KEYS
    # the README names exactly these keys
    assert documented_json_keys() == TOP_KEYS | AGENT_KEYS | PAIR_KEYS | AT_START_KEYS


def test_run_head_on_keeps_the_promise(head_on: dict[str, Any]) -> None:
    assert head_on["scenario"] == "head-on"
    assert head_on["method"] == "cauchy"
    assert head_on["all_reached"] is True
    assert head_on["violations"] == 0
    (agent,) = head_on["agents"]
    assert agent["id"] == "uav1"
    assert agent["reached_goal"] is True
    assert agent["time_to_goal_s"] > 0.0
    (pair,) = head_on["pairs"]
    assert pair["ids"] == ["uav1", "tower"]
    assert pair["violated"] is False
    assert pair["min_distance_m"] == head_on["min_separation_m"]
    assert pair["min_distance_m"] > pair["protected_radius_m"]
    assert head_on["min_separation_ratio"] == pytest.approx(
        pair["min_distance_m"] / pair["protected_radius_m"], abs=1e-5
    )


def test_run_method_none_flies_into_the_obstacle(
    capsys: pytest.CaptureFixture[str], head_on: dict[str, Any]
) -> None:
    # the closest approach comes after about 33 s: 45 s of flight hold it
    data = run_json(capsys, "head-on", "--method", "none", "--set", "duration_s=45")
    assert data["method"] == "none"
    assert data["violations"] >= 1
    assert data["pairs"][0]["violated"] is True
    assert data["min_separation_m"] < head_on["min_separation_m"]


def test_run_method_khatib_runs_the_classic_field(
    capsys: pytest.CaptureFixture[str], head_on: dict[str, Any]
) -> None:
    data = run_json(capsys, "head-on", "--method", "khatib", "--set", "duration_s=45")
    assert data["method"] == "khatib"
    assert set(data) == TOP_KEYS
    assert data["min_separation_m"] != pytest.approx(head_on["min_separation_m"], abs=1.0)


def test_run_method_khatib_keeps_the_shared_keys_of_a_cauchy_guidance_table(
    capsys: pytest.CaptureFixture[str],
) -> None:
    # buildings-and-intruder's [guidance] sets k_rep0, which khatib does not take
    cauchy = run_json(capsys, "buildings-and-intruder", "--set", "duration_s=30")
    data = run_json(
        capsys, "buildings-and-intruder", "--method", "khatib", "--set", "duration_s=30"
    )
    assert cauchy["method"] == "cauchy"
    assert data["method"] == "khatib"
    assert set(data) == TOP_KEYS
    assert [agent["id"] for agent in data["agents"]] == ["uav1"]
    assert len(data["pairs"]) == 4
    assert data["agents"][0]["path_length_m"] == pytest.approx(30 * 15.0, rel=1e-6)
    # the laws differ: the UAV's track does
    assert data["agents"][0]["max_cross_track_m"] != pytest.approx(
        cauchy["agents"][0]["max_cross_track_m"], abs=1e-3
    )


def test_run_engine_compiled_and_numpy_report_the_same_flight(
    capsys: pytest.CaptureFixture[str],
) -> None:
    numpy = run_json(capsys, "head-on", "--engine", "numpy")
    compiled = run_json(capsys, "head-on", "--engine", "compiled")
    for data in (numpy, compiled):
        assert set(data) == TOP_KEYS
        assert data["all_reached"] is True
        assert data["violations"] == 0
    arrival = [data["agents"][0]["time_to_goal_s"] for data in (numpy, compiled)]
    assert arrival[0] > 0.0
    assert arrival[1] == pytest.approx(arrival[0], abs=1e-6)
    assert compiled["min_separation_m"] == pytest.approx(numpy["min_separation_m"], abs=1e-6)
    assert compiled["min_separation_m"] > compiled["pairs"][0]["protected_radius_m"]


def test_run_engine_compiled_refuses_a_law_it_has_no_twin_of(
    capsys: pytest.CaptureFixture[str],
) -> None:
    code, out, err = run_cli(
        capsys, "run", "head-on", "--method", "khatib", "--engine", "compiled", "--json"
    )
    assert out == ""
    assert_one_line_error(code, err, "compiled engine cannot fly", "khatib")


def test_run_engine_defaults_to_auto() -> None:
    assert build_parser().parse_args(["run", "head-on"]).engine == "auto"


def test_run_unknown_engine_is_an_argparse_error(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exit_info:
        main(["run", "head-on", "--engine", "fast"])
    assert exit_info.value.code == 2
    err = capsys.readouterr().err
    assert "--engine" in err
    assert "Traceback" not in err


@pytest.mark.parametrize("method", METHODS)
def test_run_method_takes_every_registered_law(
    capsys: pytest.CaptureFixture[str], method: str
) -> None:
    data = run_json(capsys, "head-on", "--method", method, "--set", "duration_s=5")
    assert data["method"] == method


def test_run_method_overrides_an_agent_guidance_table(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    path = tmp_path / "own.toml"
    path.write_text(
        MINI.replace("[[obstacles]]", '[agents.guidance]\nmethod = "khatib"\n\n[[obstacles]]')
    )
    assert run_json(capsys, str(path))["method"] == "khatib"
    assert run_json(capsys, str(path), "--method", "none")["method"] == "none"


def test_run_set_form_paper_changes_the_flight(
    capsys: pytest.CaptureFixture[str], head_on: dict[str, Any]
) -> None:
    data = run_json(capsys, "head-on", "--set", "guidance.form=paper", "--set", "duration_s=45")
    assert data["method"] == "cauchy"
    assert abs(data["min_separation_m"] - head_on["min_separation_m"]) > 1.0


def test_run_set_short_duration_leaves_the_agent_short_of_its_goal(
    capsys: pytest.CaptureFixture[str],
) -> None:
    data = run_json(capsys, "head-on", "--set", "duration_s=5")
    assert data["all_reached"] is False
    (agent,) = data["agents"]
    assert agent["reached_goal"] is False
    assert agent["time_to_goal_s"] is None
    assert agent["path_length_m"] == pytest.approx(5 * 15.0, rel=1e-6)


def test_run_set_can_be_repeated_and_addresses_agents_by_id(
    capsys: pytest.CaptureFixture[str], mini_file: Path
) -> None:
    data = run_json(
        capsys,
        str(mini_file),
        "--set",
        "agents.uav1.goal=[300, 0]",
        "--set",
        "duration_s=5",
        "--set",
        "guidance.method=none",
    )
    assert data["method"] == "none"
    assert data["agents"][0]["path_length_m"] == pytest.approx(5 * 15.0, rel=1e-6)


def test_run_scenario_file(capsys: pytest.CaptureFixture[str], mini_file: Path) -> None:
    data = run_json(capsys, str(mini_file))
    assert data["scenario"] == "mini"
    assert data["all_reached"] is True
    assert [agent["id"] for agent in data["agents"]] == ["uav1"]
    assert [pair["ids"] for pair in data["pairs"]] == [["uav1", "tower"]]
    assert data["pairs"][0]["protected_radius_m"] == 15.0


def test_run_without_json_prints_a_table(
    capsys: pytest.CaptureFixture[str], mini_file: Path
) -> None:
    code, out, err = run_cli(capsys, "run", str(mini_file))
    assert code == 0
    assert err == ""
    header, rule, row = out.splitlines()
    assert header.split()[:2] == ["scenario", "method"]
    assert set(rule.replace(" ", "")) == {"-"}
    assert row.split()[:4] == ["mini", "cauchy", "1/1", "0"]


def test_run_out_writes_figures_trajectory_and_summary(
    capsys: pytest.CaptureFixture[str], mini_file: Path, tmp_path: Path
) -> None:
    out = tmp_path / "results" / "deeper"
    data = run_json(capsys, str(mini_file), "--out", str(out))
    names = {
        "mini-trajectories.png",
        "mini-roll.png",
        "mini-trajectory.csv",
        "mini-summary.json",
    }
    assert {path.name for path in out.iterdir()} == names  # and no temporary files
    for png in ("mini-trajectories.png", "mini-roll.png"):
        content = (out / png).read_bytes()
        assert content.startswith(PNG_SIGNATURE)
        assert len(content) > 1000

    header, rows = read_csv(out / "mini-trajectory.csv")
    assert header == list(TRAJECTORY_COLUMNS)
    trajectory = simulate(load_scenario(mini_file))
    agent_rows = [row for row in rows if row["id"] == "uav1"]
    tower_rows = [row for row in rows if row["id"] == "tower"]
    assert len(agent_rows) + len(tower_rows) == len(rows)
    # the run ends when the only agent arrives, at the last sample
    assert len(agent_rows) == trajectory.time.size
    assert len(tower_rows) == trajectory.time.size
    assert {row["kind"] for row in agent_rows} == {"agent"}
    assert float(agent_rows[-1]["time_s"]) == pytest.approx(trajectory.time[-1])
    assert float(agent_rows[-1]["time_s"]) >= data["agents"][0]["time_to_goal_s"]

    summary = json.loads((out / "mini-summary.json").read_text(encoding="utf-8"))
    assert summary == data


def test_run_out_without_json_reports_the_files(
    capsys: pytest.CaptureFixture[str], mini_file: Path, tmp_path: Path
) -> None:
    folder = tmp_path / "out"
    code, out, _ = run_cli(capsys, "run", str(mini_file), "--out", str(folder))
    assert code == 0
    wrote = sorted(line.removeprefix("wrote ") for line in out.splitlines() if "wrote" in line)
    assert wrote == sorted(str(path) for path in folder.iterdir())
    assert len(wrote) == 4


def test_run_out_parquet_has_the_rows_of_the_csv(
    capsys: pytest.CaptureFixture[str], mini_file: Path, tmp_path: Path
) -> None:
    parquet = pytest.importorskip("pyarrow.parquet")
    run_json(capsys, str(mini_file), "--out", str(tmp_path / "csv"))
    run_json(capsys, str(mini_file), "--out", str(tmp_path / "pq"), "--format", "parquet")
    assert not (tmp_path / "pq" / "mini-trajectory.csv").exists()
    table = parquet.read_table(tmp_path / "pq" / "mini-trajectory.parquet")
    _, rows = read_csv(tmp_path / "csv" / "mini-trajectory.csv")
    assert table.num_rows == len(rows)
    assert table.column_names == list(TRAJECTORY_COLUMNS)
    assert table.column("id").to_pylist() == [row["id"] for row in rows]
    x = table.column("x_m").to_pylist()
    assert x == pytest.approx([float(row["x_m"]) for row in rows], abs=1e-9)


# --- field ---------------------------------------------------------------------------------


def test_field_writes_a_png(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    target = tmp_path / "figs" / "field.png"
    code, out, _ = run_cli(capsys, "field", "--a", "10", "--b", "20", "--out", str(target))
    assert code == 0
    assert target.read_bytes().startswith(PNG_SIGNATURE)
    assert str(target) in out
    assert [p.name for p in target.parent.iterdir()] == ["field.png"]


@pytest.mark.parametrize(
    "arguments",
    [["--a", "-1"], ["--b", "0"], ["--a", "nan"], ["--theta-deg", "inf"], ["--form", "gradiant"]],
)
def test_field_rejects_bad_arguments_with_exit_code_2(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, arguments: list[str]
) -> None:
    with pytest.raises(SystemExit) as exit_info:
        main(["field", *arguments, "--out", str(tmp_path / "f.png")])
    assert exit_info.value.code == 2
    err = capsys.readouterr().err
    assert arguments[0] in err
    assert "Traceback" not in err
    assert not (tmp_path / "f.png").exists()


# --- bad input -----------------------------------------------------------------------------


def write(tmp_path: Path, name: str, text: str | bytes) -> Path:
    path = tmp_path / name
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text, encoding="utf-8")
    return path


@pytest.mark.parametrize(
    ("name", "content", "fragments"),
    [
        ("broken.toml", 'name = "x"\nduration_s = = 3\n', ["not valid TOML"]),
        ("binary.toml", b"\x89\xff\x00\x01", ["not UTF-8"]),
        ("unknown.toml", MINI.replace("duration_s", "bogus = 1\nduration_s"), ["bogus", "1"]),
        (
            "typo.toml",
            MINI.replace("goal = [400.0, 0.0]", "goal = [400.0, 0.0]\nairspeed = 20"),
            ["agents[0].airspeed", "unknown key", "airspeed_mps", "20"],
        ),
        (
            "type.toml",
            MINI.replace("duration_s = 60.0", 'duration_s = "long"'),
            ["duration_s", "expected a number", "'long'"],
        ),
        (
            "negative.toml",
            MINI.replace("goal = [400.0, 0.0]", "goal = [400.0, 0.0]\nairspeed_mps = -3.0"),
            ["agents[0].airspeed_mps", "must lie in [1, 1000] m/s", "-3.0"],
        ),
        (
            "radius.toml",
            MINI.replace("protected_radius_m = 15.0", "protected_radius_m = 0"),
            ["obstacles[0].protected_radius_m", "must lie in (0, 1e+06] m", "(got 0)"],
        ),
        (
            "bank.toml",
            MINI.replace("[[agents]]", "[guidance]\nmax_bank_deg = 95\n\n[[agents]]"),
            ["guidance.max_bank_deg: must lie in (0, 90) deg (got 95)"],
        ),
        (
            "other-law.toml",
            MINI.replace("[[agents]]", "[guidance]\nkhatib_gain = 3\n\n[[agents]]"),
            ["guidance.khatib_gain", "a key of method 'khatib'", "(got 3)"],
        ),
        (
            "vehicle-key.toml",
            MINI.replace("[[agents]]", "[guidance]\nroll_damping = 90\n\n[[agents]]"),
            ["guidance.roll_damping", "a key of the [vehicle] table", "(got 90)"],
        ),
        (
            "model.toml",
            MINI.replace("[[agents]]", '[vehicle]\nmodel = "rigid"\n\n[[agents]]'),
            ["vehicle.model", "'kinematic'", "(got 'rigid')"],
        ),
        (
            "inside.toml",
            MINI.replace("position = [200.0, 10.0]", "position = [5.0, 0.0]"),
            ["agents[0].start", "inside static obstacle 'tower'", "(got [0.0, 0.0])"],
        ),
    ],
)
def test_run_bad_file_exits_2_with_one_line_naming_file_field_and_value(
    capsys: pytest.CaptureFixture[str],
    tmp_path: Path,
    name: str,
    content: str | bytes,
    fragments: list[str],
) -> None:
    path = write(tmp_path, name, content)
    code, out, err = run_cli(capsys, "run", str(path), "--json")
    assert out == ""
    assert_one_line_error(code, err, str(path), *fragments)


def test_run_missing_file_exits_2(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    path = tmp_path / "nowhere.toml"
    code, out, err = run_cli(capsys, "run", str(path))
    assert out == ""
    assert_one_line_error(code, err, str(path), "file not found")


def test_run_directory_exits_2(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    code, _, err = run_cli(capsys, "run", str(tmp_path))
    assert_one_line_error(code, err, str(tmp_path), "directory")


def test_run_unknown_built_in_name_lists_the_built_ins(
    capsys: pytest.CaptureFixture[str],
) -> None:
    code, _, err = run_cli(capsys, "run", "head-of")
    assert_one_line_error(code, err, "head-of", "built-in", "head-on", "narrow-gap")


@pytest.mark.parametrize(
    ("override", "fragments"),
    [
        ("guidance.form", ["--set guidance.form", "KEY=VALUE"]),
        ("guidance.form=papr", ["guidance.form", "'papr'", "gradient"]),
        ("agents.uav9.airspeed_mps=20", ["uav9", "uav1"]),
        ("agents.3.airspeed_mps=20", ["agents.3", "out of range"]),
        ("agents.0.airspeed_mps=fast", ["agents[0].airspeed_mps", "'fast'"]),
        ("duration_s=-1", ["duration_s", "-1"]),
        ("guidance.max_bank=35", ["guidance.max_bank", "max_bank_deg"]),
        ("guidance.khatib_gain=3", ["guidance.khatib_gain", "a key of method 'khatib'", "3"]),
        ("guidance.roll_damping=90", ["guidance.roll_damping", "[vehicle] table", "90"]),
        ("vehicle.model=rigid", ["vehicle.model", "'kinematic'", "'rigid'"]),
        ("vehicle.roll_stiffness=-1", ["vehicle.roll_stiffness", "must lie in (0, 1e+06]", "-1"]),
    ],
)
def test_run_bad_set_exits_2_with_one_line(
    capsys: pytest.CaptureFixture[str], override: str, fragments: list[str]
) -> None:
    code, out, err = run_cli(capsys, "run", "head-on", "--set", override, "--json")
    assert out == ""
    assert_one_line_error(code, err, "head-on", *fragments)


def test_run_out_on_an_existing_file_exits_2(
    capsys: pytest.CaptureFixture[str], mini_file: Path, tmp_path: Path
) -> None:
    blocker = tmp_path / "not-a-folder"
    blocker.write_text("keep\n", encoding="utf-8")
    code, _, err = run_cli(capsys, "run", str(mini_file), "--out", str(blocker))
    assert_one_line_error(code, err, str(blocker))
    assert blocker.read_text(encoding="utf-8") == "keep\n"


def test_run_unknown_method_is_one_line_naming_the_registered_laws(
    capsys: pytest.CaptureFixture[str],
) -> None:
    code, _, err = run_cli(capsys, "run", "head-on", "--method", "magic")
    assert_one_line_error(code, err, "--method: unknown guidance law 'magic'")
    assert all(method in err for method in METHODS)


# --- help ----------------------------------------------------------------------------------


def documented_commands() -> dict[str, set[str]]:
    """Subcommand -> options, from every ``wingfield SUBCOMMAND ...`` in README code."""
    text = README.read_text(encoding="utf-8")
    code = re.findall(r"```[a-z]*\n(.*?)```", text, flags=re.DOTALL)
    code += re.findall(r"`([^`\n]+)`", re.sub(r"```.*?```", "", text, flags=re.DOTALL))
    commands: dict[str, set[str]] = {}
    for snippet in code:
        for line in snippet.splitlines():
            line = line.split("#")[0]
            for match in re.finditer(r"\bwingfield[ \t]+([a-z][a-z-]*)(.*)", line):
                options = set(re.findall(r"(?<![\w-])(--[a-z][a-z-]*)", match.group(2)))
                commands.setdefault(match.group(1), set()).update(options)
    return commands


def parser_commands() -> set[str]:
    """Every subcommand the ``wingfield`` parser knows."""
    import argparse

    actions = build_parser()._subparsers._group_actions  # type: ignore[union-attr]
    return {
        name
        for action in actions
        if isinstance(action, argparse._SubParsersAction)
        for name in action.choices
    }


def test_readme_documents_the_subcommands() -> None:
    commands = documented_commands()
    assert set(commands) == parser_commands()
    assert {"scenarios", "run", "field", "demo", "reproduce", "campaign"} <= set(commands)
    assert {"--method", "--set", "--out", "--json", "--format"} <= commands["run"]


def help_text(capsys: pytest.CaptureFixture[str], *args: str) -> str:
    with pytest.raises(SystemExit) as exit_info:
        main([*args, "--help"])
    assert exit_info.value.code == 0
    return capsys.readouterr().out


def test_help_mentions_every_documented_subcommand(capsys: pytest.CaptureFixture[str]) -> None:
    text = help_text(capsys)
    assert text.startswith("usage: wingfield")
    for command in documented_commands():
        assert re.search(rf"^\s+{command}\b", text, flags=re.MULTILINE), command


@pytest.mark.parametrize("command", sorted(parser_commands()))
def test_subcommand_help_mentions_every_documented_option(
    capsys: pytest.CaptureFixture[str], command: str
) -> None:
    text = help_text(capsys, command)
    assert text.startswith(f"usage: wingfield {command}")
    assert "Traceback" not in text
    for option in documented_commands().get(command, set()):
        assert option in text, option


def test_run_help_names_the_engines(capsys: pytest.CaptureFixture[str]) -> None:
    text = help_text(capsys, "run")
    assert "--engine" in text
    assert "{auto,numpy,compiled}" in text


def test_version(capsys: pytest.CaptureFixture[str]) -> None:
    import wingfield

    with pytest.raises(SystemExit) as exit_info:
        main(["--version"])
    assert exit_info.value.code == 0
    assert capsys.readouterr().out.strip() == f"wingfield {wingfield.__version__}"


def test_no_subcommand_is_an_argparse_error(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exit_info:
        main([])
    assert exit_info.value.code == 2
    assert "COMMAND" in capsys.readouterr().err


# --- demo ----------------------------------------------------------------------------------


def test_demo_flies_every_demo_scenario_and_writes_the_figures(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    out = tmp_path / "out"
    code, text, _ = run_cli(capsys, "demo", "--out", str(out))
    assert code == 0
    assert set(PAPER_SCENARIOS) <= set(DEMO_SCENARIOS)
    rows = {line.split()[0]: line.split() for line in text.splitlines()[2:] if line.strip()}
    for name in DEMO_SCENARIOS:
        assert name in rows, name
        reached, violations = rows[name][2], rows[name][3]
        arrived, total = reached.split("/")
        assert arrived == total
        assert violations == "0"
        for suffix in ("trajectories.png", "roll.png"):
            assert (out / f"{name}-{suffix}").read_bytes().startswith(PNG_SIGNATURE)
        assert (out / f"{name}-trajectory.csv").is_file()
        summary = json.loads((out / f"{name}-summary.json").read_text(encoding="utf-8"))
        assert summary["scenario"] == name
    for field in ("field-a14-b34.png", "field-a8-b6-30deg.png"):
        assert (out / field).read_bytes().startswith(PNG_SIGNATURE)
    assert not [path for path in out.iterdir() if path.name.startswith(".")]


# --- real processes ------------------------------------------------------------------------


def command() -> list[str]:
    script = Path(sys.executable).with_name("wingfield")
    return [str(script)] if script.exists() else [sys.executable, "-m", "wingfield.cli"]


def run_process(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [*command(), *args], capture_output=True, text=True, timeout=120, cwd=cwd, check=False
    )


def test_process_run_json_exits_0_with_clean_stderr(tmp_path: Path) -> None:
    # past the closest approach (about 33 s in), short of the goal
    result = run_process("run", "head-on", "--json", "--set", "duration_s=45", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert "Traceback" not in result.stderr
    assert result.stderr == ""  # no progress bar when writing JSON
    data = json.loads(result.stdout)
    assert data["violations"] == 0
    assert set(data) == TOP_KEYS


def test_process_missing_file_exits_2_with_one_line(tmp_path: Path) -> None:
    result = run_process("run", "missing.toml", cwd=tmp_path)
    assert result.returncode == 2
    assert result.stdout == ""
    assert "Traceback" not in result.stderr
    assert result.stderr.strip().splitlines() == ["wingfield: error: missing.toml: file not found"]


def test_process_bad_field_argument_exits_2(tmp_path: Path) -> None:
    result = run_process("field", "--a", "-1", cwd=tmp_path)
    assert result.returncode == 2
    assert "Traceback" not in result.stderr
    assert "--a" in result.stderr
    assert list(tmp_path.iterdir()) == []


def test_run_out_never_writes_outside_the_folder(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    path = write(tmp_path, "escape.toml", MINI.replace('name = "mini"', 'name = "../escaped"'))
    run_cli(capsys, "run", str(path), "--out", str(tmp_path / "out"), "--json")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["escape.toml", "out"]


def _slow_warm(seconds: float) -> Any:
    import time

    def warm(families: Any, done: Any = None) -> None:
        for name in families:
            time.sleep(seconds)
            if done is not None:
                done(name)

    return warm


@pytest.mark.parametrize(("seconds", "announced"), [(0.0, False), (0.6, True)])
def test_preparing_kernels_says_so_only_when_it_takes_long(
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
    seconds: float,
    announced: bool,
) -> None:
    import wingfield.sim.compilation
    from wingfield.commands import common

    monkeypatch.setattr(common, "ANNOUNCE_AFTER_S", 0.2)
    monkeypatch.setattr(wingfield.sim.compilation, "warm", _slow_warm(seconds))
    common.prepare_kernels(("step", "field"))
    error = capsys.readouterr().err
    assert ("compiling kernels, first run only" in error) is announced
    assert ("2/2 families" in error) is announced  # the progress counted both families


@pytest.mark.parametrize(
    ("command", "missing", "extra"),
    [
        (["campaign", "{spec}", "--out", "{out}"], "pyarrow", "campaign"),
        (["campaign", "{spec}", "--out", "{out}", "--scheduler", "tcp://127.0.0.1:1"],
         "distributed", "dask"),
        (["report", "{out}"], "pyarrow", "campaign"),
        (["run", "head-on", "--out", "{out}", "--format", "parquet"], "pyarrow", "parquet"),
    ],
)  # fmt: skip
def test_a_missing_extra_is_named_before_any_work(
    command: list[str],
    missing: str,
    extra: str,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    import importlib.util

    found = importlib.util.find_spec
    monkeypatch.setattr(
        importlib.util, "find_spec", lambda name, *rest: None if name == missing else found(name)
    )
    spec = ROOT / "examples" / "campaigns" / "pairwise-nacp.toml"
    out = tmp_path / "out"
    arguments = [part.format(spec=spec, out=out) for part in command]
    assert main(arguments) == 2
    error = capsys.readouterr().err
    assert f"needs {missing}: pip install 'wingfield[{extra}]'" in error
    assert error.count("\n") == 1
    assert not out.exists()  # nothing flown, nothing written


@pytest.mark.parametrize(
    ("command", "message"),
    [
        (["run", "head-on", "--out", "{file}"], "--out {file}: exists and is not a folder"),
        (["demo", "--out", "{file}/x"], "--out {file}/x: {file} is a file, not a folder"),
        (["reproduce", "--out", "{file}"], "--out {file}: exists and is not a folder"),
        (["campaign", "{spec}", "--out", "{file}"], "--out {file}: exists and is not a folder"),
        (["field", "--out", "{folder}"], "--out {folder}: is a folder; give a file name"),
    ],
)
def test_an_output_path_is_checked_before_any_work(
    command: list[str], message: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    names = {
        "file": tmp_path / "afile",
        "folder": tmp_path / "afolder",
        "spec": ROOT / "examples" / "campaigns" / "pairwise-nacp.toml",
    }
    names["file"].write_text("keep me\n", encoding="utf-8")
    names["folder"].mkdir()
    started = time.perf_counter()
    assert main([part.format(**names) for part in command]) == 2
    error = capsys.readouterr().err
    assert message.format(**names) in error and error.count("\n") == 1
    assert time.perf_counter() - started < 5.0  # refused at once, nothing flown
    assert names["file"].read_text(encoding="utf-8") == "keep me\n"
    assert list(names["folder"].iterdir()) == []
