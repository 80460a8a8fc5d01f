"""Test-suite settings.

Hypothesis draws the same examples on every run by default. ``make test`` is the gate
that decides whether a change lands, so it must not pass or fail by chance. The property
tests therefore run derandomized (the examples follow from each test's name) unless
``WINGFIELD_HYPOTHESIS=explore`` asks for fresh random examples, which is how new edge
cases are found; a failure found that way is pinned with ``@example`` in the test.

A parallel run (``pytest -n N``) compiles the kernels once before the workers start
(see ``kernel_warmup``), unless ``WINGFIELD_WARM_KERNELS=0``.
"""

from __future__ import annotations

import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

import pytest
from hypothesis import settings

settings.register_profile("deterministic", derandomize=True, database=None)
settings.register_profile("explore")
settings.load_profile(os.environ.get("WINGFIELD_HYPOTHESIS", "deterministic"))

_WARM_FOLDER = pytest.StashKey[Path]()


def pytest_configure(config: pytest.Config) -> None:
    """In the controller of a parallel run: compile the kernels for the workers."""
    if hasattr(config, "workerinput") or os.environ.get("WINGFIELD_WARM_KERNELS") == "0":
        return
    if not config.getoption("numprocesses", default=None):
        return
    try:
        import numba  # noqa: F401
    except ImportError:
        return
    from kernel_warmup import RECORD_VARIABLE, warm

    folder = Path(tempfile.mkdtemp(prefix="wingfield-warm-"))
    config.stash[_WARM_FOLDER] = folder
    record = folder / "flight.json"
    # the workers start after this hook and inherit the variable
    os.environ[RECORD_VARIABLE] = str(record)
    start = time.perf_counter()
    sys.stderr.write("compiling the kernels once for the workers (minutes on a cold cache)\n")
    outcome = warm(record)
    sys.stderr.write(f"kernels: {outcome} in {time.perf_counter() - start:.0f} s\n")


def pytest_unconfigure(config: pytest.Config) -> None:
    folder = config.stash.get(_WARM_FOLDER, None)
    if folder is not None:
        shutil.rmtree(folder, ignore_errors=True)
