"""The Dask engine against a real scheduler and worker on 127.0.0.1 (no mocks).

The module starts its own ``dask scheduler`` and ``dask worker`` and stops them at the end;
every wait is bounded, and a watchdog stops the cluster if a test runs longer than
:data:`WATCHDOG_S`, so that a hung Dask call fails instead of hanging the suite.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from wingfield.campaign import run_campaign
from wingfield.campaign.engine import same_rows
from wingfield.campaign.results import read_runs
from wingfield.cli import main
from wingfield.io.campaign_file import parse_campaign

pytest.importorskip("distributed")

BIN = Path(sys.executable).parent
#: Longest a test may use the cluster [s] before the watchdog stops it.
WATCHDOG_S = 120.0
SPEC = {
    "name": "dask test",
    "runs": 8,
    "seed": 3,
    "batch_size": 3,
    "encounter": {"time_to_cpa_s": [4.0, 6.0], "time_after_cpa_s": 4.0},
    "faults": {"update_rate_hz": [0.0, 2.0], "dropout_probability": [0.0, 0.3]},
}


def _stop(process: subprocess.Popen[bytes]) -> None:
    if process.poll() is None:
        os.killpg(process.pid, signal.SIGTERM)
        try:
            process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            os.killpg(process.pid, signal.SIGKILL)
            process.wait()


def _stop_all(processes: list[subprocess.Popen[bytes]]) -> None:
    for process in reversed(processes):
        _stop(process)


@pytest.fixture(scope="module")
def cluster(
    tmp_path_factory: pytest.TempPathFactory,
) -> Iterator[tuple[str, list[subprocess.Popen[bytes]]]]:
    """A fresh ``dask scheduler`` with one ``dask worker``: its address and processes;
    torn down after the module."""
    folder = tmp_path_factory.mktemp("dask")
    scheduler_file = folder / "scheduler.json"
    common = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL, "cwd": folder}
    processes = [
        subprocess.Popen(
            [
                str(BIN / "dask"),
                "scheduler",
                "--host",
                "127.0.0.1",
                "--port",
                "0",
                "--scheduler-file",
                str(scheduler_file),
                "--no-dashboard",
            ],
            start_new_session=True,
            **common,
        )
    ]
    try:
        deadline = time.monotonic() + 60
        while not scheduler_file.exists():
            assert processes[0].poll() is None, "dask scheduler did not start"
            assert time.monotonic() < deadline
            time.sleep(0.1)
        address = json.loads(scheduler_file.read_text())["address"]
        processes.append(
            subprocess.Popen(
                [
                    str(BIN / "dask"),
                    "worker",
                    "--scheduler-file",
                    str(scheduler_file),
                    "--nworkers",
                    "1",
                    "--nthreads",
                    "1",
                    "--no-dashboard",
                ],
                start_new_session=True,
                **common,
            )
        )
        from distributed import Client

        with Client(address, timeout=30) as client:
            client.wait_for_workers(1, timeout=60)
        yield address, processes
    finally:
        _stop_all(processes)


@pytest.fixture
def scheduler(cluster: tuple[str, list[subprocess.Popen[bytes]]]) -> Iterator[str]:
    """The cluster's address, watched: stopped if the test outlasts :data:`WATCHDOG_S`."""
    address, processes = cluster
    for process in processes:
        assert process.poll() is None, "the dask cluster is not running"
    watchdog = threading.Timer(WATCHDOG_S, _stop_all, args=(processes,))
    watchdog.daemon = True
    watchdog.start()
    try:
        yield address
    finally:
        watchdog.cancel()


def test_dask_gives_the_same_rows_as_local_processes(scheduler: str, tmp_path: Path) -> None:
    spec = parse_campaign(SPEC, "dask.toml")
    run_campaign(spec, tmp_path / "local", workers=1)
    outcome = run_campaign(spec, tmp_path / "dask", scheduler=scheduler)
    assert outcome.flown_batches == 3
    rows = read_runs(tmp_path / "dask")
    assert rows["run_id"].tolist() == list(range(8))
    assert same_rows(rows, read_runs(tmp_path / "local"))
    assert outcome.summary == json.loads((tmp_path / "local" / "summary.json").read_text())


def test_dask_resumes_a_partial_campaign(scheduler: str, tmp_path: Path) -> None:
    spec = parse_campaign(SPEC, "dask.toml")
    run_campaign(spec, tmp_path / "local", workers=1)
    out = tmp_path / "partial"
    run_campaign(spec, out, workers=1)
    (out / "runs" / "part-000000003-000000006.parquet").unlink()
    spec_file = tmp_path / "dask.toml"
    spec_file.write_text(
        "\n".join(
            [
                'name = "dask test"',
                "runs = 8",
                "seed = 3",
                "batch_size = 3",
                "[encounter]",
                "time_to_cpa_s = [4.0, 6.0]",
                "time_after_cpa_s = 4.0",
                "[faults]",
                "update_rate_hz = [0.0, 2.0]",
                "dropout_probability = [0.0, 0.3]",
            ]
        )
    )
    code = main(
        [
            "campaign",
            str(spec_file),
            "--out",
            str(out),
            "--resume",
            "--json",
            "--scheduler",
            scheduler,
        ]
    )
    assert code == 0
    assert same_rows(read_runs(out), read_runs(tmp_path / "local"))


def test_an_unreachable_scheduler_is_a_clean_error(tmp_path: Path) -> None:
    spec = parse_campaign({"name": "x", "runs": 2, "seed": 1}, "x.toml")
    with pytest.raises(ValueError, match="cannot connect"):
        run_campaign(spec, tmp_path, scheduler="tcp://127.0.0.1:9", connect_timeout=1.0)
