"""Encounter files (DAIDALUS ``.daa`` rows, MIT Lincoln Laboratory model outputs) imported as
scenarios: units, frames, scaling, replayed intruders, and bad files refused."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from wingfield.cli import main
from wingfield.commands.common import EXIT_BAD_INPUT
from wingfield.io.encounter_file import (
    DURATION_FACTOR,
    load_encounter,
    parse_encounter,
    read_encounter,
)
from wingfield.io.schema import ScenarioError

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared" / "data" / "encounters" / "mit-ll-uncor"
FOOT = 0.3048
KNOT = 1852.0 / 3600.0

# own north at 100 kt, the intruder from the east toward the west at 80 kt, then turning
# north (track 0 from north clockwise is ENU course pi/2)
CROSSING = """\
NAME, sx, sy, alt, trk, gs, vs, time
[none], [ft], [ft], [ft], [deg], [knot], [fpm], [s]
Own, 0.0, 0.0, 1000, 0.0, 100.0, 0.0, 0.0
Other, 6000.0, 5000.0, 1000, 270.0, 80.0, 0.0, 0.0
Own, 0.0, 1688.0, 1000, 0.0, 100.0, 0.0, 10.0
Other, 4649.0, 5000.0, 1000, 270.0, 80.0, 0.0, 10.0
Own, 0.0, 3376.0, 1000, 0.0, 100.0, 0.0, 20.0
Other, 3298.0, 5000.0, 1000, 0.0, 80.0, 0.0, 20.0
Own, 0.0, 5064.0, 1000, 0.0, 100.0, 0.0, 30.0
Other, 3298.0, 6351.0, 1000, 0.0, 80.0, 0.0, 30.0
"""


def _write(tmp_path: Path, text: str, name: str = "enc.daa") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def _error(tmp_path: Path, text: str, overrides: tuple[str, ...] = ()) -> ScenarioError:
    path = _write(tmp_path, text)
    with pytest.raises(ScenarioError) as caught:
        load_encounter(path, overrides)
    assert str(path) in str(caught.value)
    return caught.value


def test_rows_are_read_in_their_units_into_enu() -> None:
    encounter = parse_encounter(CROSSING, "enc.daa")
    own, other = encounter.aircraft
    assert (own.name, other.name) == ("Own", "Other")
    np.testing.assert_allclose(other.position[1], [4649.0 * FOOT, 5000.0 * FOOT])
    np.testing.assert_allclose(own.velocity[0], [0.0, 100.0 * KNOT], atol=1e-12)
    np.testing.assert_allclose(other.velocity[0], [-80.0 * KNOT, 0.0], atol=1e-12)
    np.testing.assert_array_equal(other.line, [4, 6, 8, 10])
    assert own.altitude is not None
    np.testing.assert_allclose(own.altitude, 1000.0 * FOOT)


def test_velocity_columns_and_metres_give_the_same_scenario(tmp_path: Path) -> None:
    encounter = parse_encounter(CROSSING, "enc.daa")
    lines = ["NAME east north vx vy time", "unitless [m] [m] [m/s] [m/s] [s]"]
    for number in range(4):
        for aircraft in encounter.aircraft:
            east, north = aircraft.position[number]
            vx, vy = aircraft.velocity[number]
            time = aircraft.time[number]
            values = (float(v) for v in (east, north, vx, vy, time))
            lines.append(" ".join([aircraft.name, *map(repr, values)]))
    metric = load_encounter(_write(tmp_path, "\n".join(lines), "metric.csv"), ["dt_s=0.1"])
    feet = load_encounter(_write(tmp_path, CROSSING), ["dt_s=0.1"])
    assert metric.agents[0].goal == pytest.approx(feet.agents[0].goal)
    assert metric.agents[0].initial_course() == pytest.approx(feet.agents[0].initial_course())
    metric_track, feet_track = metric.obstacles[0].track, feet.obstacles[0].track
    assert metric_track is not None and feet_track is not None
    np.testing.assert_allclose(metric_track.position, feet_track.position)
    assert metric_track.end_velocity == pytest.approx(feet_track.end_velocity)


def test_lat_lon_are_converted_about_the_own_first_position() -> None:
    # 0.01 deg north and east of (45 N, 7 E): the meridian and the parallel radii of WGS-84
    text = (
        "NAME lat lon alt trk gs vs time\n[none] [deg] [deg] [m] [rad] [m/s] [m/s] [s]\n"
        "A, 45.0, 7.0, 0.0, 0.0, 50.0, 0.0, 0.0\nB, 45.01, 7.0, 0.0, 0.0, 50.0, 0.0, 0.0\n"
        "C, 45.0, 7.01, 0.0, 0.0, 50.0, 0.0, 0.0\n"
    )
    _, north, east = parse_encounter(text, "ll.daa").aircraft
    a, f = 6378137.0, 1.0 / 298.257223563
    e2 = f * (2.0 - f)
    sin = math.sin(math.radians(45.0))
    meridian = a * (1.0 - e2) / (1.0 - e2 * sin**2) ** 1.5
    parallel = a / math.sqrt(1.0 - e2 * sin**2) * math.cos(math.radians(45.0))
    step = math.radians(0.01)
    assert north.position[0, 0] == pytest.approx(0.0, abs=1e-6)
    assert north.position[0, 1] == pytest.approx(meridian * step, rel=1e-4)
    assert east.position[0, 0] == pytest.approx(parallel * step, rel=1e-4)


def test_lat_lon_columns_are_read_about_the_first_sample_on_the_ellipsoid(
    tmp_path: Path,
) -> None:
    # two aircraft 0.01 deg of latitude and of longitude apart at 52 deg north
    text = (
        "NAME, lat, lon, alt, trk, gs, vs, time\n"
        "unitless, [deg], [deg], [m], [deg], [m/s], [m/s], [s]\n"
        "own, 52.0, 5.0, 100, 0, 40, 0, 0\n"
        "own, 52.01, 5.0, 100, 0, 40, 0, 10\n"
        "intruder, 52.01, 5.01, 100, 270, 40, 0, 0\n"
        "intruder, 52.01, 5.0, 100, 270, 40, 0, 10\n"
    )
    (own, intruder) = read_encounter(_write(tmp_path, text)).aircraft
    np.testing.assert_allclose(own.position[0], 0.0, atol=1e-9)
    # the ellipsoid's meridional radius of curvature at 52 deg
    a, e2, latitude = 6378137.0, 0.00669437999014, math.radians(52.0)
    m = a * (1.0 - e2) / (1.0 - e2 * math.sin(latitude) ** 2) ** 1.5
    step = math.radians(0.01)
    assert intruder.position[0, 1] == pytest.approx(m * step, rel=1e-4)
    # east along the parallel of 52.01 deg, where the intruder is
    beside = math.radians(52.01)
    n = a / math.sqrt(1.0 - e2 * math.sin(beside) ** 2)
    assert intruder.position[0, 0] == pytest.approx(n * math.cos(beside) * step, rel=1e-4)


def test_scale_maps_speeds_by_k_distances_by_k_squared_and_times_by_k(tmp_path: Path) -> None:
    path = _write(tmp_path, CROSSING)
    plain = load_encounter(path)
    scaled = load_encounter(path, ["scale.speed_mps=15"])
    k = 15.0 / (100.0 * KNOT)
    own, plain_own = scaled.agents[0], plain.agents[0]
    assert own.airspeed == pytest.approx(15.0)
    assert plain_own.airspeed == pytest.approx(100.0 * KNOT)
    np.testing.assert_allclose(own.goal, np.array(plain_own.goal) * k**2)
    assert own.initial_course() == pytest.approx(math.pi / 2)
    assert scaled.duration == pytest.approx(DURATION_FACTOR * 30.0 * k)
    track, plain_track = scaled.obstacles[0].track, plain.obstacles[0].track
    assert track is not None and plain_track is not None
    np.testing.assert_allclose(track.time, plain_track.time * k)
    np.testing.assert_allclose(track.position, plain_track.position * k**2)
    np.testing.assert_allclose(
        track.velocity_at(0.0), plain_track.velocity_at(0.0) * k, rtol=1e-12
    )
    by_ratio = load_encounter(path, [f"scale.ratio={k!r}"])
    np.testing.assert_allclose(by_ratio.agents[0].goal, own.goal)


def test_intruder_replays_its_recorded_turn(tmp_path: Path) -> None:
    scenario = load_encounter(_write(tmp_path, CROSSING))
    intruder = scenario.obstacles[0]
    assert intruder.id == "Other" and intruder.track is not None
    # westward at first, northward after its turn at t = 20 s
    assert intruder.velocity_at(np.array([5.0]))[0, 0] < -30.0
    assert intruder.velocity_at(np.array([25.0]))[0, 1] > 30.0
    np.testing.assert_allclose(
        intruder.position_at(np.array([30.0]))[0], [3298 * FOOT, 6351 * FOOT]
    )


def test_named_own_aircraft_and_scenario_overrides(tmp_path: Path) -> None:
    path = _write(tmp_path, CROSSING)
    swapped = load_encounter(
        path,
        [
            "encounter.own=Other",
            "guidance.method=none",
            "obstacles.Own.protected_radius_m=50",
        ],
    )
    assert swapped.agents[0].id == "Other"
    assert swapped.agents[0].guidance.name == "none"
    assert swapped.obstacles[0].id == "Own"
    assert swapped.obstacles[0].protected_radius == 50.0
    assert swapped.agents[0].start == (0.0, 0.0)


def test_unknown_unit_is_refused_naming_line_2_the_column_and_the_unit(tmp_path: Path) -> None:
    error = _error(tmp_path, CROSSING.replace("[knot]", "[furlong/fortnight]"))
    assert error.field == "line 2, column 6 (gs)"
    assert error.value == "[furlong/fortnight]"
    error = _error(tmp_path, CROSSING.replace("[knot]", "[ft]"))
    assert error.field == "line 2, column 6 (gs)"
    assert "length, not of speed" in error.problem


def test_missing_columns_are_refused_naming_line_1(tmp_path: Path) -> None:
    without_time = "\n".join(", ".join(line.split(", ")[:-1]) for line in CROSSING.splitlines())
    error = _error(tmp_path, without_time)
    assert error.field == "line 1"
    assert "'time'" in error.problem
    no_velocity = CROSSING.replace("trk", "heading").replace("gs,", "speed,")
    error = _error(tmp_path, no_velocity)
    assert error.field == "line 1" and "trk and gs, or vx and vy" in error.problem


def test_one_aircraft_only_is_refused(tmp_path: Path) -> None:
    lines = [line for line in CROSSING.splitlines() if not line.startswith("Other")]
    error = _error(tmp_path, "\n".join(lines))
    assert error.field == "line 3, column 1 (NAME)"
    assert "at least two" in error.problem


def test_times_that_do_not_increase_are_refused_naming_the_row(tmp_path: Path) -> None:
    bad = CROSSING.replace(
        "Other, 3298.0, 6351.0, 1000, 0.0, 80.0, 0.0, 30.0",
        "Other, 3298.0, 6351.0, 1000, 0.0, 80.0, 0.0, 15.0",
    )
    error = _error(tmp_path, bad)
    assert error.field == "line 10, column 8 (time)"
    assert "'Other' must increase" in error.problem and "(line 8)" in error.problem


def test_bad_rows_and_values_are_refused_naming_line_and_column(tmp_path: Path) -> None:
    error = _error(tmp_path, CROSSING.replace("4649.0", "x4649"))
    assert error.field == "line 6, column 2 (sx)" and error.value == "x4649"
    error = _error(tmp_path, CROSSING.replace("Own, 0.0, 3376.0, 1000,", "Own, 0.0, 3376.0,"))
    assert error.field == "line 7" and "7 values" in error.problem
    error = _error(tmp_path, CROSSING, ("encounter.own=Nobody",))
    assert "'Own', 'Other'" in error.problem


def test_overriding_an_intruders_position_is_refused(tmp_path: Path) -> None:
    error = _error(tmp_path, CROSSING, ("obstacles.Other.position=[500,500]",))
    assert error.field == "obstacles[0].position"


def test_cli_refuses_a_bad_file_with_exit_2_and_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = _write(tmp_path, CROSSING.replace("[fpm]", "[furlong]").replace("[knot]", "[kt/h]"))
    assert main(["run", str(path), "--json"]) == EXIT_BAD_INPUT
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert f"{path}: line 2, column 6 (gs): unknown unit" in err and "'[kt/h]'" in err


def test_cli_flies_an_encounter_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = _write(tmp_path, CROSSING)
    code = main(["run", str(path), "--set", "scale.speed_mps=15", "--set", "dt_s=0.1", "--json"])
    data = json.loads(capsys.readouterr().out)
    assert code == 0
    assert data["scenario"] == "enc"
    assert [pair["ids"] for pair in data["pairs"]] == [["Own", "Other"]]
    assert data["agents"][0]["reached_goal"]


@pytest.mark.skipif(not SHARED.is_dir(), reason="the shared encounter examples are absent")
@pytest.mark.parametrize("number", [1, 2, 3, 4, 5])
def test_lincoln_laboratory_examples_import_with_two_aircraft(number: int) -> None:
    encounter = read_encounter(SHARED / f"{number}.txt")
    own, intruder = encounter.aircraft
    assert (own.name, intruder.name) == ("OWNSHIP", "INTRUDER")
    assert own.time.size == intruder.time.size == 1800
    # 10 Hz; positions and velocities agree (the recorded speed carries the track on)
    np.testing.assert_allclose(np.diff(own.time), 0.1, atol=1e-9)
    travelled = np.hypot(*np.diff(own.position, axis=0).T)
    speed = np.hypot(*own.velocity.T)
    assert np.median(np.abs(travelled - 0.1 * speed[:-1])) < 0.05


@pytest.mark.skipif(not SHARED.is_dir(), reason="the shared encounter examples are absent")
def test_lincoln_laboratory_example_flies_scaled_to_15_mps(
    capsys: pytest.CaptureFixture[str],
) -> None:
    code = main(
        [
            "run",
            str(SHARED / "2.txt"),
            "--set",
            "scale.speed_mps=15",
            "--set",
            "dt_s=0.1",
            "--json",
        ]
    )
    data = json.loads(capsys.readouterr().out)
    assert code == 0
    pair = data["pairs"][0]
    assert pair["ids"] == ["OWNSHIP", "INTRUDER"]
    assert data["agents"][0]["reached_goal"]
    assert pair["min_distance_m"] > pair["protected_radius_m"]
