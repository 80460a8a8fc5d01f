"""Engines: fly the pending batches of a campaign in local processes or on a Dask cluster.

Both engines execute the same :func:`wingfield.campaign.runs.run_batch` on the same
batches (fixed by the spec's ``batch_size``), and the calling process writes each batch's
part file as soon as it comes back. Results are therefore identical whatever the engine
or the number of workers, and a killed campaign loses at most the batches in flight.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable, Iterator
from concurrent.futures import FIRST_COMPLETED, Future, wait
from dataclasses import dataclass
from importlib import import_module
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from wingfield.atomic import write_text_atomic
from wingfield.campaign.results import completed_batches, prepare_folder, read_runs, write_part
from wingfield.campaign.runs import run_batch
from wingfield.campaign.spec import CampaignSpec
from wingfield.campaign.summary import summarize
from wingfield.sim.compilation import worker_pool

__all__ = ["CampaignOutcome", "ProgressCallback", "default_workers", "run_campaign"]

#: Called with (runs done, runs in the campaign) whenever a batch is written.
ProgressCallback = Callable[[int, int], None]
SUMMARY_FILE = "summary.json"

Columns = dict[str, NDArray[Any]]


@dataclass(frozen=True)
class CampaignOutcome:
    """What :func:`run_campaign` did.

    Attributes
    ----------
    out : Path
    flown_batches : int
        Batches flown by this call (the others were already done).
    summary : dict
        The contents of ``summary.json``.
    """

    out: Path
    flown_batches: int
    summary: dict[str, Any]


def default_workers() -> int:
    """All cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not on Linux
        return max(1, os.cpu_count() or 1)


def _in_process(spec: CampaignSpec, pending: Iterator[int]) -> Iterator[tuple[int, Columns]]:
    for index in pending:
        yield index, run_batch(spec, index)


def _local(
    spec: CampaignSpec, pending: Iterator[int], workers: int
) -> Iterator[tuple[int, Columns]]:
    # a bounded number of batches in flight keeps memory flat for huge campaigns
    with worker_pool(workers) as pool:
        queue = pending
        running: dict[Future[Columns], int] = {}

        def top_up() -> None:
            while len(running) < 2 * workers:
                index = next(queue, None)
                if index is None:
                    return
                running[pool.submit(run_batch, spec, index)] = index

        try:
            top_up()
            while running:
                done, _ = wait(running, return_when=FIRST_COMPLETED)
                for future in sorted(done, key=running.__getitem__):
                    index = running.pop(future)
                    yield index, future.result()
                top_up()
        except BaseException:
            # interrupted or failed: do not start the queued batches
            pool.shutdown(wait=False, cancel_futures=True)
            raise


#: Batches a Dask scheduler holds at a time: enough to keep a cluster busy, few enough
#: that a campaign of a million batches is never listed whole.
DASK_BATCHES_IN_FLIGHT = 256


def _dask(
    spec: CampaignSpec, pending: Iterator[int], address: str, timeout: float
) -> Iterator[tuple[int, Columns]]:
    try:
        distributed: Any = import_module("distributed")
    except ModuleNotFoundError:
        raise ModuleNotFoundError(
            "--scheduler needs dask.distributed: pip install 'wingfield[dask]'"
        ) from None
    try:
        client = distributed.Client(address, timeout=timeout)
    except OSError as error:
        raise ValueError(f"--scheduler {address}: cannot connect ({error})") from None
    try:
        remote_spec = client.scatter(spec, broadcast=True)
        completed = distributed.as_completed()
        indices: dict[str, int] = {}

        def submit_next() -> None:
            index = next(pending, None)
            if index is not None:
                key = f"wingfield-batch-{index}"
                indices[key] = index
                completed.add(client.submit(run_batch, remote_spec, index, pure=False, key=key))

        for _ in range(DASK_BATCHES_IN_FLIGHT):
            submit_next()
        for future in completed:
            result = future.result()
            index = indices.pop(future.key)
            future.release()
            submit_next()
            yield index, result
    finally:
        client.close()


def run_campaign(
    spec: CampaignSpec,
    out: str | os.PathLike[str],
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    resume: bool = False,
    progress: ProgressCallback | None = None,
    connect_timeout: float = 30.0,
) -> CampaignOutcome:
    """Fly a campaign (or what remains of it) and write its results and summary.

    Parameters
    ----------
    spec : CampaignSpec
    out : path-like
        Campaign folder (see :mod:`wingfield.campaign.results`).
    workers : int, optional
        Local worker processes (default: all cores; 1 flies in this process).
    scheduler : str, optional
        Address of a Dask scheduler (``tcp://HOST:PORT``); the batches go there instead.
    resume : bool
        Finish the campaign already in ``out``: only the batches without a part file are
        flown.
    progress : callable, optional
        ``progress(done, total)`` in runs.
    connect_timeout : float
        How long to try to reach the Dask scheduler [s].

    Returns
    -------
    CampaignOutcome
    """
    folder = Path(out)
    if workers is not None and workers < 1:
        raise ValueError(f"--workers must be at least 1, got {workers}")
    prepare_folder(folder, spec, resume=resume)
    done = completed_batches(folder, spec)
    # the batches left, generated as they are handed out: never a list of a million
    pending = (index for index in range(spec.n_batches) if index not in done)
    finished = sum(len(range(*spec.batch_range(index))) for index in done)
    if progress is not None:
        progress(finished, spec.runs)
    if scheduler is not None:
        results = _dask(spec, pending, scheduler, connect_timeout)
    else:
        count = workers or default_workers()
        count = min(count, max(1, spec.n_batches - len(done)))
        results = _in_process(spec, pending) if count == 1 else _local(spec, pending, count)
    flown = 0
    for index, columns in results:
        write_part(folder, spec, index, columns)
        flown += 1
        finished += len(range(*spec.batch_range(index)))
        if progress is not None:
            progress(finished, spec.runs)
    summary = write_summary(spec, folder)
    return CampaignOutcome(out=folder, flown_batches=flown, summary=summary)


def write_summary(spec: CampaignSpec, out: Path) -> dict[str, Any]:
    """Compute the summary of the runs in ``out`` and write ``summary.json``."""
    runs = read_runs(out)
    summary = summarize(spec, runs)
    write_text_atomic(out / SUMMARY_FILE, json.dumps(summary, indent=2, allow_nan=False) + "\n")
    return summary


def same_rows(first: Columns, second: Columns) -> bool:
    """Whether two result tables hold bit-identical rows (NaN equal to NaN)."""
    if first.keys() != second.keys():
        return False
    return all(
        np.array_equal(first[name], second[name], equal_nan=first[name].dtype.kind == "f")
        for name in first
    )
