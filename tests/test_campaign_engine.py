"""Campaign engines: same rows on 1 and 2 workers and on Dask, kill and resume, the CLI."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from wingfield.campaign import run_campaign
from wingfield.campaign.engine import same_rows
from wingfield.campaign.results import read_runs
from wingfield.cli import main
from wingfield.io.campaign_file import load_campaign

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
def reference(spec_file: Path, tmp_path_factory: pytest.TempPathFactory) -> dict[str, np.ndarray]:
    """The rows of a clean campaign flown in this process (one worker)."""
    out = tmp_path_factory.mktemp("reference")
    run_campaign(load_campaign(spec_file), out, workers=1)
    return read_runs(out)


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


def test_the_summary_counts_the_rows(reference: dict[str, np.ndarray], tmp_path: Path) -> None:
    summary = json.loads((Path(_fresh(tmp_path)) / "summary.json").read_text())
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


def _fresh(out: Path) -> Path:
    spec = out / "spec.toml"
    spec.write_text(SPEC, encoding="utf-8")
    assert main(["campaign", str(spec), "--out", str(out / "c"), "--workers", "1", "--json"]) == 0
    return out / "c"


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
    # without --resume the folder is refused
    assert subprocess.run(command, capture_output=True).returncode == 2
    finished = subprocess.run([*command, "--resume", "--workers", "1"], capture_output=True)
    assert finished.returncode == 0, finished.stderr
    rows = read_runs(out)
    assert rows["run_id"].tolist() == list(range(12))
    assert same_rows(rows, reference)
    assert not list((out / "runs").glob(".*.tmp"))
    # resuming a finished campaign flies nothing and changes nothing
    again = run_campaign(load_campaign(spec_file), out, resume=True)
    assert again.flown_batches == 0
    assert same_rows(read_runs(out), reference)


def test_resume_refuses_a_different_spec(spec_file: Path, tmp_path: Path) -> None:
    other = tmp_path / "other.toml"
    other.write_text(SPEC.replace("seed = 7", "seed = 8").replace("runs = 12", "runs = 3"))
    run_campaign(load_campaign(other), tmp_path / "c", workers=1)
    with pytest.raises(ValueError, match="different spec"):
        run_campaign(load_campaign(spec_file), tmp_path / "c", resume=True)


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
            "encounter.crossing_angle_deg: must lie within [0, 180] (got [0, 200])",
        ),
        (
            'name = "x"\nruns = 5\nseed = 1\n[guidance]\nmax_bank_deg = 90\n',
            "guidance.max_bank_deg: max_bank_deg must lie in (0, 90) deg (got 90)",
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


def test_report_writes_markdown_and_plots(tmp_path: Path) -> None:
    out = _fresh(tmp_path)
    assert main(["report", str(out)]) == 0
    report = (out / "report.md").read_text(encoding="utf-8")
    summary = json.loads((out / "summary.json").read_text())
    assert f"{summary['violations']} | {summary['unmitigated_violations']}" in report
    for image in ("min-separation.png", "violation-rates.png", "risk-ratio-faults.png"):
        assert f"({image})" in report
        assert (out / image).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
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
    assert main(["report", str(out)]) == 0
    report = (out / "report.md").read_text(encoding="utf-8")
    assert "min-separation.png" in report
    assert "violation-rates.png" not in report  # no crossing angle in a multi-UAV campaign
    assert "No fault was swept" in report
    assert read_runs(out)["run_id"].tolist() == [0, 1]
