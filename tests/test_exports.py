"""Animations and exports: geodesy, ACMI and KML written and read back, the GIF, and
``wingfield run --animate --acmi --kml`` with its checks of bad input."""

from __future__ import annotations

import math
import time
import tomllib
from pathlib import Path

import numpy as np
import pytest
from tables import read_csv

from wingfield.cli import main
from wingfield.io import parse_scenario
from wingfield.io.acmi import acmi_text, parse_acmi, read_acmi
from wingfield.io.geodesy import WGS84_A, WGS84_F, GeoOrigin, ecef_to_geodetic
from wingfield.io.kml import kml_text, parse_kml, read_kml
from wingfield.io.tracks import body_tracks, geo_tracks, to_body
from wingfield.sim import Trajectory, simulate

#: One UAV, a building beside its line and an intruder crossing it: every kind of body.
ENCOUNTER = """\
name = "crossing"
duration_s = 40.0
dt_s = 0.2

[[agents]]
id = "uav1"
start = [0.0, 0.0]
goal = [500.0, 0.0]

[[obstacles]]
id = "tower"
position = [150.0, 40.0]
protected_radius_m = 12.0

[[obstacles]]
id = "intruder, the first"
position = [300.0, -300.0]
velocity = [0.0, 15.0]
protected_radius_m = 20.0
"""


@pytest.fixture(scope="module")
def encounter() -> Trajectory:
    return simulate(parse_scenario(tomllib.loads(ENCOUNTER), "crossing.toml"))


@pytest.fixture(scope="module")
def straight() -> Trajectory:
    """The encounter without avoidance: the UAV flies through the intruder."""
    data = tomllib.loads(ENCOUNTER)
    data["guidance"] = {"method": "none"}
    return simulate(parse_scenario(data, "straight.toml"))


# --- geodesy -------------------------------------------------------------------------------


@pytest.mark.parametrize("latitude", [-89.9, -33.9, 0.0, 52.0, 78.2])
def test_enu_round_trip_is_exact_to_rounding(latitude: float) -> None:
    origin = GeoOrigin(latitude, 170.0, 35.0)
    rng = np.random.default_rng(3)
    position = rng.uniform(-8000.0, 8000.0, size=(200, 2))
    up = rng.uniform(0.0, 500.0, size=200)
    back = origin.to_enu(*origin.to_geodetic(position, up))
    np.testing.assert_allclose(back[:, :2], position, atol=1e-6)
    np.testing.assert_allclose(back[:, 2], up, atol=1e-6)


def test_a_metre_north_and_east_match_the_radii_of_curvature() -> None:
    latitude = 52.0
    origin = GeoOrigin(latitude, 5.0)
    e2 = WGS84_F * (2.0 - WGS84_F)
    sin = math.sin(math.radians(latitude))
    meridional = WGS84_A * (1.0 - e2) / (1.0 - e2 * sin**2) ** 1.5
    prime_vertical = WGS84_A / math.sqrt(1.0 - e2 * sin**2)
    north, _, _ = origin.to_geodetic([[0.0, 10.0]])
    _, east, _ = origin.to_geodetic([[10.0, 0.0]])
    assert math.radians(float(north[0]) - latitude) * meridional == pytest.approx(10.0, rel=1e-6)
    parallel = prime_vertical * math.cos(math.radians(latitude))
    assert math.radians(float(east[0]) - 5.0) * parallel == pytest.approx(10.0, rel=1e-6)


def test_the_origin_is_where_it_says_and_out_of_range_is_refused() -> None:
    back = GeoOrigin(-33.9, 151.2, 40.0).to_geodetic([[0.0, 0.0]])
    assert [float(value[0]) for value in back] == pytest.approx([-33.9, 151.2, 40.0])
    polar = WGS84_A * (1.0 - WGS84_F)
    latitude, _, altitude = ecef_to_geodetic([0.0, 0.0, polar + 10.0])
    assert float(latitude) == pytest.approx(90.0) and float(altitude) == pytest.approx(10.0)
    for bad in ((95.0, 0.0), (0.0, 190.0), (math.nan, 0.0)):
        with pytest.raises(ValueError, match=r"latitude|longitude|finite"):
            GeoOrigin(*bad)


# --- ACMI and KML --------------------------------------------------------------------------


def test_tracks_have_every_agent_sample_and_obstacle_end_points(encounter: Trajectory) -> None:
    uav, tower, intruder = body_tracks(encounter)
    assert (uav.kind, tower.kind, intruder.kind) == ("agent", "obstacle", "intruder")
    assert uav.time.size == encounter.last_flown_sample(0) + 1
    np.testing.assert_array_equal(intruder.time, encounter.time[[0, -1]])
    np.testing.assert_array_equal(intruder.position, encounter.obstacle_position[[0, -1], 1])
    assert intruder.course[0] == pytest.approx(math.pi / 2)
    assert tower.up[0] == 0.0 and uav.up[0] == intruder.up[0] > 0.0


@pytest.mark.parametrize("form", ["acmi", "kml"])
def test_a_file_reads_back_to_the_same_tracks(encounter: Trajectory, form: str) -> None:
    origin = GeoOrigin(-12.5, -77.0)
    tracks = geo_tracks(encounter, origin)
    if form == "acmi":
        recording = parse_acmi(acmi_text(tracks, origin=origin, title="crossing"))
        read, read_origin = recording.tracks, recording.origin
        assert recording.properties["Title"] == "crossing"
    else:
        document = parse_kml(kml_text(tracks, origin=origin, name="crossing"))
        read, read_origin = document.tracks, document.origin
        assert document.name == "crossing"
    assert read_origin == origin
    expected = body_tracks(encounter)
    assert [track.id for track in read] == [track.id for track in expected]
    for got, want in zip((to_body(track, origin) for track in read), expected, strict=True):
        assert got.kind == want.kind
        assert got.protected_radius == want.protected_radius
        np.testing.assert_allclose(got.time, want.time, atol=1e-6)
        np.testing.assert_allclose(got.position, want.position, atol=1e-3)
        np.testing.assert_allclose(got.up, want.up, atol=1e-3)
        turn = np.angle(np.exp(1j * (got.course - want.course)))
        np.testing.assert_allclose(turn, 0.0, atol=1e-5)
        np.testing.assert_allclose(got.bank, want.bank, atol=1e-5)
    # the UAV turned, so bank and heading are not trivially zero
    assert np.ptp(read[0].roll_deg) > 1.0


def test_acmi_reader_takes_partial_updates_escapes_and_continued_lines() -> None:
    text = (
        "\ufeffFileType=text/acmi/tacview\r\nFileVersion=2.2\r\n"
        "0,ReferenceLongitude=10,ReferenceLatitude=40\r\n"
        "0,Comments=two\\\nlines\r\n"
        "#0\r\n"
        "a1,T=0.5|0.25|1000|1|2|90,Name=Viper\\, one,Type=Air+FixedWing\r\n"
        "c2,T=1|1|5,Type=Ground+Static+Building\r\n"
        "#1.5\r\n"
        "A1,T=|0.26||||95\r\n"
        "-c2\r\n"
    )
    recording = parse_acmi(text)
    viper, building = recording.tracks
    assert viper.id == "Viper, one" and viper.kind == "agent"
    assert building.kind == "obstacle" and math.isnan(building.roll_deg[0])
    np.testing.assert_allclose(viper.time, [0.0, 1.5])
    np.testing.assert_allclose(viper.longitude_deg, [10.5, 10.5])
    np.testing.assert_allclose(viper.latitude_deg, [40.25, 40.26])
    np.testing.assert_allclose(viper.altitude, [1000.0, 1000.0])
    np.testing.assert_allclose(viper.heading_deg, [90.0, 95.0])
    assert recording.properties["Comments"] == "two\nlines"
    with pytest.raises(ValueError, match="line 2: T= has 2 fields"):
        parse_acmi("FileType=text/acmi/tacview\n1,T=1|2\n")
    with pytest.raises(ValueError, match="not a text ACMI"):
        parse_acmi("hello\n")


def test_kml_reader_refuses_a_track_whose_times_and_points_differ() -> None:
    text = (
        '<kml xmlns="http://www.opengis.net/kml/2.2" xmlns:gx="http://www.google.com/kml/ext/2.2">'
        "<Placemark><name>x</name><gx:Track><when>2025-01-01T00:00:00Z</when>"
        "<when>2025-01-01T00:00:01Z</when><gx:coord>1 2 3</gx:coord></gx:Track></Placemark>"
        "</kml>"
    )
    with pytest.raises(ValueError, match="2 when and 1 gx:coord"):
        parse_kml(text)


# --- animation -----------------------------------------------------------------------------


def test_animation_orients_glyphs_and_shows_the_bank(encounter: Trajectory) -> None:
    from wingfield.viz.animation import AnimationOptions, animate_trajectory

    animation = animate_trajectory(encounter, AnimationOptions(speed_up=10.0, fps=5))
    samples = animation.frame_samples
    assert animation.n_frames == math.floor(encounter.time[-1] * 5 / 10.0 + 1e-9) + 1
    assert samples[0] == 0 and samples[-1] == encounter.time.size - 1
    by_gid = {artist.get_gid(): artist for artist in animation.artists if artist.get_gid()}
    banks = []
    for frame in range(animation.n_frames):
        animation.update(frame)
        sample = samples[frame]
        (outline,) = by_gid["aircraft"].get_paths()
        nose = outline.vertices[0] - encounter.position[sample, 0]
        turn = math.atan2(nose[1], nose[0]) - encounter.course[sample, 0]
        assert math.remainder(turn, 2 * math.pi) == pytest.approx(0.0, abs=1e-9)
        x, y = by_gid["bank"].get_data()
        banks.append(math.atan2(y[1] - y[0], x[1] - x[0]))
        assert banks[-1] == pytest.approx(encounter.bank[sample, 0], abs=1e-9)
    assert max(abs(bank) for bank in banks) > 0.1  # it did bank to avoid


def test_animation_highlights_the_closest_pair_within_two_b(straight: Trajectory) -> None:
    from wingfield.viz.animation import HIGHLIGHT_RATIO, AnimationOptions, animate_trajectory

    animation = animate_trajectory(straight, AnimationOptions(speed_up=4.0, fps=5))
    label = next(artist for artist in animation.artists if artist.get_gid() == "closest")
    radius = straight.scenario.obstacles[1].protected_radius
    seen = []
    for frame, sample in enumerate(animation.frame_samples):
        animation.update(frame)
        gap = straight.position[sample, 0] - straight.obstacle_position[sample, 1]
        ratio = float(np.hypot(*gap)) / radius
        if ratio < HIGHLIGHT_RATIO:
            assert label.get_text() == f"closest: uav1\u2013intruder, the first {ratio:.2f} b"
        elif ratio > 5.7:  # farther than the tower ever is (b 12 m, 40 m off the line)
            assert label.get_text() == ""
        seen.append(ratio < HIGHLIGHT_RATIO)
    assert any(seen) and not all(seen)


def test_gif_has_the_frames_and_the_check_refuses_too_many(
    encounter: Trajectory, tmp_path: Path
) -> None:
    from PIL import Image

    from wingfield.viz.animation import (
        AnimationOptions,
        animate_trajectory,
        save_animation,
        write_animations,
    )

    written = write_animations(encounter, tmp_path / "x", AnimationOptions(speed_up=20.0, fps=4))
    assert written[0] == tmp_path / "x.gif"
    with Image.open(written[0]) as image:
        assert image.n_frames == math.floor(encounter.time[-1] * 4 / 20.0 + 1e-9) + 1
        assert image.size == (640, 480)
    assert sorted(path.name for path in tmp_path.iterdir()) == sorted(p.name for p in written)
    with pytest.raises(ValueError, match="frames"):
        animate_trajectory(encounter, AnimationOptions(speed_up=0.01, fps=50))
    with pytest.raises(ValueError, match=r"use \.gif or \.mp4"):
        save_animation(animate_trajectory(encounter), tmp_path / "x.avi")


def test_mp4_when_an_ffmpeg_is_found(straight: Trajectory, tmp_path: Path) -> None:
    import subprocess

    from wingfield.viz.animation import AnimationOptions, ffmpeg_path, write_animations

    executable = ffmpeg_path()
    if executable is None:
        pytest.skip("no ffmpeg (pip install 'wingfield[video]')")
    written = write_animations(straight, tmp_path / "x", AnimationOptions(speed_up=20.0, fps=4))
    assert [path.name for path in written] == ["x.gif", "x.mp4"]
    probe = subprocess.run([executable, "-i", str(written[1])], capture_output=True, text=True)
    assert "Video: h264" in probe.stderr and "640x480" in probe.stderr


# --- the command line ----------------------------------------------------------------------


def test_run_animate_acmi_kml_writes_a_long_gif_and_tracks_within_a_decimetre(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The must-show: four-uav-crossing animated and exported, read back."""
    from PIL import Image

    out = tmp_path / "out"
    started = time.perf_counter()
    assert (
        main(["run", "four-uav-crossing", "--out", str(out), "--animate", "--acmi", "--kml"]) == 0
    )
    elapsed = time.perf_counter() - started
    printed = capsys.readouterr().out
    name = "four-uav-crossing"
    for suffix in (".gif", ".acmi", ".kml"):
        assert f"wrote {out / (name + suffix)}" in printed
    with Image.open(out / f"{name}.gif") as image:
        assert image.n_frames >= 100
    assert (out / f"{name}.gif").stat().st_size < 2_000_000
    assert (
        (out / f"{name}.acmi")
        .read_text(encoding="utf-8")
        .startswith("FileType=text/acmi/tacview\nFileVersion=2.2\n")
    )
    _, rows = read_csv(out / f"{name}-trajectory.csv")
    recording = read_acmi(out / f"{name}.acmi")
    document = read_kml(out / f"{name}.kml")
    assert recording.origin == document.origin == GeoOrigin(52.0, 5.0)
    for tracks, origin in (
        (recording.tracks, recording.origin),
        (document.tracks, document.origin),
    ):
        assert [track.id for track in tracks] == ["uav1", "uav2", "uav3", "uav4"]
        for track in tracks:
            mine = [row for row in rows if row["id"] == track.id]
            expected = np.array([[float(row["x_m"]), float(row["y_m"])] for row in mine])
            back = to_body(track, origin)
            assert back.position.shape == expected.shape
            assert float(np.max(np.abs(back.position - expected))) < 0.1
            np.testing.assert_allclose(back.time, [float(row["time_s"]) for row in mine])
    assert elapsed < 120.0  # a few seconds alone; generous on a shared machine


@pytest.mark.parametrize(
    ("options", "message"),
    [
        (["--out", "{out}", "--acmi", "--geo-origin", "95,0"], "--geo-origin 95,0: latitude"),
        (
            ["--out", "{out}", "--kml", "--geo-origin", "52;5"],
            "--geo-origin 52;5: expected LAT,LON",
        ),
        (
            ["--out", "{out}", "--kml", "--geo-origin", "52,x"],
            "--geo-origin 52,x: expected LAT,LON",
        ),
        (["--out", "{out}", "--acmi", "--geo-origin", "0,181"], "--geo-origin 0,181: longitude"),
        (["--out", "{out}", "--animate", "--fps", "0"], "--fps 0: must be a positive number"),
        (["--out", "{out}", "--animate", "--fps", "7.5"], "--fps 7.5: must be a whole number"),
        (["--out", "{out}", "--animate", "--fps", "60"], "--fps 60: must be at most 50"),
        (["--out", "{out}", "--animate", "--speed-up", "-2"], "--speed-up -2: must be a positive"),
        (["--out", "{out}", "--animate", "--speed-up", "fast"], "--speed-up fast: not a number"),
        (["--out", "{out}", "--animate", "--speed-up", "0.001"], "--speed-up 0.001 with --fps 15"),
        (["--animate"], "--animate: needs --out DIR"),
        (["--acmi"], "--acmi: needs --out DIR"),
        (["--kml", "--json"], "--kml: needs --out DIR"),
    ],
)
def test_bad_animation_and_export_options_are_refused_before_any_work(
    options: list[str], message: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "out"
    arguments = [part.format(out=out) for part in options]
    started = time.perf_counter()
    assert main(["run", "four-uav-crossing", *arguments]) == 2
    captured = capsys.readouterr()
    assert captured.err.startswith("wingfield: error: ") and captured.err.count("\n") == 1
    assert message in captured.err, captured.err
    assert captured.out == ""
    assert not out.exists()  # nothing written
    assert time.perf_counter() - started < 5.0  # nothing flown


def test_an_intruder_replaying_a_turn_is_exported_turning() -> None:
    from wingfield.sim.scenario import AgentSpec, ObstacleSpec, Scenario
    from wingfield.sim.track import RecordedTrack

    # east at 20 m/s for 10 s, then north: every sample exported, the course following
    track = RecordedTrack(
        time=np.array([0.0, 10.0, 20.0]),
        position=np.array([[-100.0, 400.0], [100.0, 400.0], [100.0, 600.0]]),
        start_velocity=(20.0, 0.0),
        end_velocity=(0.0, 20.0),
    )
    intruder = ObstacleSpec(
        id="intruder",
        position=(-100.0, 400.0),
        velocity=(20.0, 0.0),
        protected_radius=30.0,
        track=track,
    )
    agent = AgentSpec(id="uav1", start=(0.0, 0.0), goal=(0.0, -800.0))
    trajectory = simulate(
        Scenario(name="turn", duration=20.0, agents=(agent,), obstacles=(intruder,))
    )
    (_, exported) = body_tracks(trajectory)
    assert exported.kind == "intruder"
    assert exported.time.size == trajectory.time.size
    np.testing.assert_allclose(exported.position, track.position_at(exported.time), atol=1e-9)
    assert exported.course[0] == pytest.approx(0.0)
    assert exported.course[-1] == pytest.approx(math.pi / 2)
