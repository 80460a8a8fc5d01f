"""Campaign results on disk: one Parquet part file per batch, written atomically.

Layout of a campaign folder ``DIR``:

- ``DIR/campaign.json``: the spec's identity (what determines the rows), written first;
- ``DIR/runs/part-SSSSSSSSS-EEEEEEEEE.parquet``: the rows of runs ``[S, E)``, one part
  per batch. A part is written to a temporary file beside it and renamed into place, so
  a batch counts as done exactly when its part exists, and a killed campaign leaves at
  worst a temporary file, which is removed on resume;
- ``DIR/summary.json``: the statistics (:mod:`wingfield.campaign.summary`).

pyarrow is imported only when a part is written or read.
"""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from wingfield.atomic import atomic_path, write_text_atomic
from wingfield.campaign.spec import CampaignSpec

__all__ = [
    "IDENTITY_FILE",
    "RUNS_FOLDER",
    "completed_batches",
    "part_path",
    "prepare_folder",
    "read_runs",
    "write_part",
]

RUNS_FOLDER = "runs"
IDENTITY_FILE = "campaign.json"
_PART = re.compile(r"^part-(\d{9})-(\d{9})\.parquet$")


def _pyarrow() -> Any:
    try:
        import pyarrow
        import pyarrow.parquet
    except ModuleNotFoundError:
        raise ModuleNotFoundError(
            "campaign results need pyarrow: pip install 'wingfield[campaign]'"
        ) from None
    return pyarrow


def part_path(out: Path, start: int, stop: int) -> Path:
    """The part file of runs ``[start, stop)``."""
    return out / RUNS_FOLDER / f"part-{start:09d}-{stop:09d}.parquet"


def prepare_folder(out: Path, spec: CampaignSpec, *, resume: bool) -> None:
    """Create or check the campaign folder.

    A fresh campaign needs a folder without results; ``resume`` needs the results of
    the same spec identity. Temporary files left by a killed campaign are removed.

    Raises
    ------
    ValueError
        When the folder holds other results, or results to resume from a different spec.
    """
    identity_file = out / IDENTITY_FILE
    identity = spec.identity()
    runs = out / RUNS_FOLDER
    if identity_file.exists():
        try:
            previous = json.loads(identity_file.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            previous = None
        if not resume:
            raise ValueError(
                f"{out}: already holds a campaign; use --resume to finish it "
                f"or choose another --out"
            )
        if previous != identity:
            raise ValueError(
                f"{out}: holds a campaign of a different spec; --resume needs the same "
                f"encounter, guidance, faults, seed, runs, dt and batch_size"
            )
    elif runs.exists() and any(runs.iterdir()):
        raise ValueError(f"{out}: has a {RUNS_FOLDER}/ folder but no {IDENTITY_FILE}")
    runs.mkdir(parents=True, exist_ok=True)
    for stale in runs.glob(".part-*.tmp"):
        stale.unlink(missing_ok=True)
    if not identity_file.exists():
        write_text_atomic(identity_file, json.dumps(identity, indent=2) + "\n")


def completed_batches(out: Path, spec: CampaignSpec) -> set[int]:
    """Indices of the batches whose part file is in place."""
    done = set()
    for path in (out / RUNS_FOLDER).glob("part-*.parquet"):
        match = _PART.match(path.name)
        if match is None:
            continue
        start, stop = int(match.group(1)), int(match.group(2))
        index, offset = divmod(start, spec.batch_size)
        if offset == 0 and index < spec.n_batches and spec.batch_range(index) == (start, stop):
            done.add(index)
    return done


def write_part(
    out: Path, spec: CampaignSpec, index: int, columns: dict[str, NDArray[Any]]
) -> Path:
    """Write the rows of batch ``index`` atomically; return the part's path."""
    pyarrow = _pyarrow()
    start, stop = spec.batch_range(index)
    table = pyarrow.table({name: np.asarray(values) for name, values in columns.items()})
    path = part_path(out, start, stop)
    with atomic_path(path) as temporary:
        pyarrow.parquet.write_table(table, temporary)
    return path


def read_runs(out: Path) -> dict[str, NDArray[Any]]:
    """All rows of a campaign folder, sorted by ``run_id``.

    Returns
    -------
    dict of str to ndarray
        Column name -> values (an empty dict when no part is in place).

    Raises
    ------
    ValueError
        When a run id appears twice.
    """
    pyarrow = _pyarrow()
    paths = sorted(
        path for path in (out / RUNS_FOLDER).glob("part-*.parquet") if _PART.match(path.name)
    )
    if not paths:
        return {}
    table = pyarrow.concat_tables([pyarrow.parquet.read_table(path) for path in paths])
    columns = {name: table.column(name).to_numpy() for name in table.column_names}
    order = np.argsort(columns["run_id"], kind="stable")
    columns = {name: values[order] for name, values in columns.items()}
    run_id = columns["run_id"]
    if run_id.size > 1 and np.any(run_id[1:] == run_id[:-1]):
        raise ValueError(f"{out}: duplicated run ids in {RUNS_FOLDER}/")
    return columns
