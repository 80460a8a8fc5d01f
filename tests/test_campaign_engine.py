"""Campaign engines: same rows on 1 and 2 workers and on Dask, kill and resume, the CLI."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from wingfield.campaign import run_campaign
from wingfield.campaign.engine import same_rows
from wingfield.campaign.results import read_runs
from wingfield.cli import main
from wingfield.guidance import with_changes
from wingfield.io.campaign_file import load_campaign
from wingfield.models import vehicle_with_changes

BIN = Path(sys.executable).parent
SPEC = """
name = "engine test"
runs = 12
seed = 7
batch_size = 2
[encounter]
kind = "pairwise"
intruder = "cooperative"
time_to_cpa_s = [4.0, 6.0]
time_after_cpa_s = 4.0
miss_distance_m = [0.0, 60.0]
[faults]
position_noise_m = [0.0, 12.0]
latency_s = [0.0, 0.5]
"""


@pytest.fixture(scope="module")
def spec_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("spec") / "engine.toml"
    path.write_text(SPEC, encoding="utf-8")
    return path


@pytest.fixture(scope="module")
def flown(spec_file: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The folder of a clean campaign flown by the command line in this process (one
    worker)."""
    out = tmp_path_factory.mktemp("reference") / "c"
    arguments = ["campaign", str(spec_file), "--out", str(out), "--workers", "1", "--json"]
    assert main(arguments) == 0
    return out


@pytest.fixture(scope="module")
def reference(flown: Path) -> dict[str, np.ndarray]:
    """The rows of :func:`flown`."""
    return read_runs(flown)


def test_one_and_two_workers_give_identical_rows(
    spec_file: Path, reference: dict[str, np.ndarray], tmp_path: Path
) -> None:
    outcome = run_campaign(load_campaign(spec_file), tmp_path, workers=2)
    rows = read_runs(tmp_path)
    assert rows["run_id"].tolist() == list(range(12))
    assert same_rows(rows, reference)
    assert outcome.summary["completed"] == 12
    assert outcome.flown_batches == 6
    # the faults were drawn per run
    assert set(np.unique(rows["position_noise_m"])) == {0.0, 12.0}


def test_the_summary_counts_the_rows(flown: Path, reference: dict[str, np.ndarray]) -> None:
    summary = json.loads((flown / "summary.json").read_text())
    assert summary["runs"] == summary["completed"] == 12
    assert summary["violations"] == int(np.count_nonzero(reference["violated"]))
    assert summary["unmitigated_violations"] == int(
        np.count_nonzero(reference["unmitigated_violated"])
    )
    low, high = summary["violation_rate_95"]
    assert low <= summary["violation_rate"] <= high
    nmac = summary["volumes"]["nmac"]
    assert nmac["radius_m"] == 152.4
    assert nmac["unmitigated_count"] == int(
        np.count_nonzero(reference["unmitigated_min_separation_m"] < 152.4)
    )


def test_kill_and_resume_loses_and_duplicates_nothing(
    spec_file: Path, reference: dict[str, np.ndarray], tmp_path: Path
) -> None:
    out = tmp_path / "killed"
    command = [str(BIN / "wingfield"), "campaign", str(spec_file), "--out", str(out)]
    process = subprocess.Popen(
        [*command, "--workers", "2"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    try:
        deadline = time.monotonic() + 120
        while not list((out / "runs").glob("part-*.parquet")):
            assert process.poll() is None, "the campaign ended before it could be killed"
            assert time.monotonic() < deadline
            time.sleep(0.02)
    finally:
        os.killpg(process.pid, signal.SIGKILL)  # the campaign and its worker processes
        process.wait()
    parts_before = len(list((out / "runs").glob("part-*.parquet")))
    assert 1 <= parts_before < 6
    # without --resume the folder is refused; with it the campaign is finished (in this
    # process: all that survives the kill is on disk)
    arguments = command[1:]
    assert main(arguments) == 2
    assert main([*arguments, "--resume", "--workers", "1", "--json"]) == 0
    rows = read_runs(out)
    assert rows["run_id"].tolist() == list(range(12))
    assert same_rows(rows, reference)
    assert not list((out / "runs").glob(".*.tmp"))
    assert len(list((out / "runs").glob("part-*.parquet"))) == 6  # one per batch
    # resuming a finished campaign flies nothing and changes nothing
    again = run_campaign(load_campaign(spec_file), out, resume=True)
    assert again.flown_batches == 0
    assert same_rows(read_runs(out), reference)


@pytest.mark.parametrize(
    "change",
    [
        ("seed = 7", "seed = 8"),
        ("[faults]", "[guidance]\nk_rep0 = 25.0\n[faults]"),
        ("[faults]", "[vehicle]\nroll_damping = 100.0\n[faults]"),
    ],
    ids=["seed", "law", "vehicle"],
)
def test_resume_refuses_a_different_spec(tmp_path: Path, change: tuple[str, str]) -> None:
    small = SPEC.replace("runs = 12", "runs = 3")
    first, second = tmp_path / "first.toml", tmp_path / "second.toml"
    first.write_text(small, encoding="utf-8")
    second.write_text(small.replace(*change), encoding="utf-8")
    assert second.read_text(encoding="utf-8") != small
    run_campaign(load_campaign(first), tmp_path / "c", workers=1)
    # the same spec resumes (nothing left to fly); one that differs only by ``change`` does not
    assert run_campaign(load_campaign(first), tmp_path / "c", resume=True).flown_batches == 0
    with pytest.raises(ValueError, match="different spec"):
        run_campaign(load_campaign(second), tmp_path / "c", resume=True)


def test_identity_changes_with_the_law_and_the_vehicle(spec_file: Path) -> None:
    spec = load_campaign(spec_file)
    identity = spec.identity()
    assert json.loads(json.dumps(identity)) == identity  # plain JSON data
    assert identity["guidance"]["method"] == "cauchy"
    assert identity["guidance"]["k_rep0"] == spec.guidance.repulsion.k_rep0
    assert identity["vehicle"]["model"] == "kinematic"
    assert identity["vehicle"]["roll_damping"] == spec.vehicle.roll_damping
    assert replace(spec).identity() == identity
    assert load_campaign(spec_file).identity() == identity
    changed = {
        "law parameter": replace(spec, guidance=with_changes(spec.guidance, {"k_rep0": 25.0})),
        "law": replace(spec, guidance=with_changes(spec.guidance, {"method": "khatib"})),
        "autopilot": replace(spec, vehicle=vehicle_with_changes(spec.vehicle, {"max_bank": 0.5})),
        "airframe": replace(
            spec, vehicle=vehicle_with_changes(spec.vehicle, {"roll_damping": 100.0})
        ),
    }
    for what, other in changed.items():
        assert other.identity() != identity, what
    assert changed["law"].identity()["guidance"]["method"] == "khatib"
    assert changed["autopilot"].identity()["vehicle"]["max_bank"] == 0.5


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ('name = "x"\nruns = 0\nseed = 1\n', "runs: must be a positive integer (got 0)"),
        (
            'name = "x"\nruns = 5\nseed = 1\n[encounter]\nmiss_distance_m = [9, 1]\n',
            "encounter.miss_distance_m: lo must not exceed hi",
        ),
        ('name = "x"\nruns = 5\nseed = 1\n[guidance]\nmethod = "none"\n', "guidance.method"),
        (
            'name = "x"\nruns = 5\nseed = 1\n[faults]\nlatncy_s = 1\n',
            "faults.latncy_s: unknown key (did you mean 'latency_s'?)",
        ),
        (
            'name = "x"\nruns = 5\nseed = 1\n[faults]\ndropout_probability = [0, 1]\n',
            "faults.dropout_probability",
        ),
        ('name = "x"\nruns = 5\nseed = 1\n[encounter]\nkind = "crowd"\n', "encounter.kind"),
        (
            'name = "x"\nruns = 5\nseed = 1\n[encounter]\ncrossing_angle_deg = [0, 200]\n',
            "encounter.crossing_angle_deg: must lie in [0, 180] deg (got [0, 200])",
        ),
        (
            'name = "x"\nruns = 5\nseed = 1\n[guidance]\nmax_bank_deg = 90\n',
            "guidance.max_bank_deg: must lie in (0, 90) deg (got 90)",
        ),
        (
            'name = "x"\nruns = 5\nseed = 1\n[guidance]\nkhatib_gain = 3\n',
            "guidance.khatib_gain: unknown key here (a key of method 'khatib', not of "
            "'cauchy') (got 3)",
        ),
        (
            'name = "x"\nruns = 5\nseed = 1\n[vehicle]\nroll_dampng = 3\n',
            "vehicle.roll_dampng: unknown key (did you mean 'roll_damping'?) (got 3)",
        ),
        (
            'name = "x"\nruns = 5\nseed = 1\n[vehicle]\nroll_damping = -1\n',
            "vehicle.roll_damping: must lie in (0, 10000] 1/s (got -1)",
        ),
        ("runs = [", "not valid TOML"),
    ],
)
def test_bad_specs_exit_2_with_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], text: str, message: str
) -> None:
    spec = tmp_path / "bad.toml"
    spec.write_text(text, encoding="utf-8")
    assert main(["campaign", str(spec), "--out", str(tmp_path / "out")]) == 2
    error = capsys.readouterr().err
    assert error.startswith(f"wingfield: error: {spec}: ")
    assert message in error
    assert error.count("\n") == 1
    assert not (tmp_path / "out").exists()


def test_bad_command_lines_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["campaign", str(tmp_path / "missing.toml"), "--out", str(tmp_path)]) == 2
    assert "file not found" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exit_info:
        main(["campaign", "x.toml", "--out", str(tmp_path), "--workers", "0"])
    assert exit_info.value.code == 2
    assert main(["report", str(tmp_path / "nothing")]) == 2
    assert "no campaign results" in capsys.readouterr().err
    both = ["--workers", "2", "--scheduler", "tcp://127.0.0.1:1"]
    assert main(["campaign", "x.toml", "--out", str(tmp_path / "o"), *both]) == 2
    assert "exclude each other" in capsys.readouterr().err


def test_report_writes_markdown_and_plots(flown: Path, tmp_path: Path) -> None:
    out = tmp_path / "c"
    shutil.copytree(flown, out)
    assert main(["report", str(out)]) == 0
    report = (out / "report.md").read_text(encoding="utf-8")
    summary = json.loads((out / "summary.json").read_text())
    assert f"{summary['violations']} | {summary['unmitigated_violations']}" in report
    images = (
        "min-separation.png",
        "violation-rates.png",
        "violation-heat-maps.png",
        "risk-ratio-faults.png",
    )
    for image in images:
        assert f"({image})" in report
        assert (out / image).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # a cooperative intruder: no avoidability search, so no split
    assert "avoidable_violations" not in summary
    assert "`a/k`" not in report
    # the three worst encounters, flown again to the same separation, and animated
    runs = read_runs(out)
    section = report[report.index("## Worst encounters") :]
    rows = [
        line.split(" | ")
        for line in section.splitlines()
        if line.startswith("| ") and "run-" in line
    ]
    worst = np.sort(runs["min_separation_m"])[:3]
    assert [float(row[1]) for row in rows] == pytest.approx(worst, abs=0.051)
    for row in rows:
        assert row[1] == row[3]  # recorded and flown again, to the digit
        run_id = int(row[0].removeprefix("| "))
        gif = out / f"worst-{rows.index(row) + 1}-run-{run_id}.gif"
        assert gif.read_bytes()[:6] == b"GIF89a" and f"({gif.name})" in section


def test_replayed_runs_fly_as_the_campaign_flew_them(flown: Path) -> None:
    from wingfield.campaign.replay import replay_run
    from wingfield.campaign.spec import spec_from_identity
    from wingfield.metrics import scenario_metrics

    identity = json.loads((flown / "campaign.json").read_text(encoding="utf-8"))
    spec = spec_from_identity(identity)
    assert spec.identity() == identity
    runs = read_runs(flown)
    for row in (0, 5):
        run_id = int(runs["run_id"][row])
        mitigated = scenario_metrics(replay_run(spec, run_id))
        plain = scenario_metrics(replay_run(spec, run_id, mitigated=False))
        assert mitigated.min_separation == pytest.approx(runs["min_separation_m"][row], abs=1e-6)
        assert plain.min_separation == pytest.approx(
            runs["unmitigated_min_separation_m"][row], abs=1e-6
        )
    with pytest.raises(ValueError, match="run_id"):
        replay_run(spec, spec.runs)


def test_a_non_cooperative_report_splits_the_violations(tmp_path: Path) -> None:
    spec = tmp_path / "nacp.toml"
    spec.write_text(
        SPEC.replace('intruder = "cooperative"', 'intruder = "non-cooperative"')
        .replace("[faults]", "[faults]\nupdate_rate_hz = 1.0")
        .replace("[encounter]", "[encounter]\navoidability = true")
        .replace('name = "engine test"', 'name = "nacp test"'),
        encoding="utf-8",
    )
    out = tmp_path / "c"
    assert main(["campaign", str(spec), "--out", str(out), "--workers", "1", "--json"]) == 0
    assert main(["report", str(out), "--animate", "0"]) == 0
    assert not list(out.glob("*.gif"))
    summary = json.loads((out / "summary.json").read_text())
    runs = read_runs(out)
    violated = runs["violated"].astype(bool)
    avoidable = runs["avoidable"].astype(bool)
    assert violated.any()  # the split below is not of nothing
    assert summary["avoidable_violations"] == int(np.sum(violated & avoidable))
    assert summary["unavoidable_violations"] == int(np.sum(violated & ~avoidable))
    assert np.all(avoidable[~violated])
    assert np.all(np.isnan(runs["best_escape_min_separation_m"][~violated]))
    report = (out / "report.md").read_text(encoding="utf-8")
    assert f"| of which avoidable (an escape existed) | {summary['avoidable_violations']} |" in (
        report
    )
    assert "`a/k`" in report and (out / "violation-heat-maps.png").is_file()
    # one table row per level of each swept fault
    assert "| position noise, 1-sigma per axis [m] |" in report
    assert "| latency [s] |" in report


def test_a_multi_uav_campaign_and_its_report(tmp_path: Path) -> None:
    spec = tmp_path / "multi.toml"
    spec.write_text(
        'name = "multi"\nruns = 2\nseed = 4\nbatch_size = 2\n[encounter]\nkind = "multi"\n'
        "agents = 3\narea_m = 800.0\nmin_path_length_m = 500.0\n",
        encoding="utf-8",
    )
    out = tmp_path / "out"
    assert main(["campaign", str(spec), "--out", str(out), "--workers", "1", "--json"]) == 0
    assert main(["report", str(out), "--animate", "x"]) == 2
    assert main(["report", str(out), "--animate", "1"]) == 0
    report = (out / "report.md").read_text(encoding="utf-8")
    assert report.count("](worst-") == 2  # one animation: its link and its image
    assert "min-separation.png" in report
    assert "violation-rates.png" not in report  # no crossing angle in a multi-UAV campaign
    assert "No fault was swept" in report
    assert read_runs(out)["run_id"].tolist() == [0, 1]
