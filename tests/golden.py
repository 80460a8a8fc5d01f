"""The outputs of wingfield before its redesign (commit 249186d), which the redesigned code
reproduces: see ``golden/baseline-249186d.json`` and its ``note``.

Flights are compared bit for bit (a SHA-256 of their arrays) on the kind of CPU the
baseline was recorded on, since numpy's and the kernels' vector code round differently on
other instruction sets; elsewhere the positions are compared to :data:`OTHER_CPU_TOLERANCE`.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["BASELINE", "OTHER_CPU_TOLERANCE", "SAME_CPU", "digest"]

BASELINE: dict[str, Any] = json.loads(
    (Path(__file__).parent / "golden" / "baseline-249186d.json").read_text(encoding="utf-8")
)
#: Positions of flights compared on another CPU than the baseline's [m].
OTHER_CPU_TOLERANCE = 1e-6


def _host_cpu() -> str:
    import llvmlite.binding as llvm

    return str(llvm.get_host_cpu_name())


#: Whether this machine's CPU is the baseline's (then flights are compared bit for bit).
SAME_CPU = _host_cpu() == BASELINE["host_cpu"]


def digest(*arrays: Any) -> str:
    """SHA-256 of float64 arrays, in order."""
    hashed = hashlib.sha256()
    for array in arrays:
        hashed.update(np.ascontiguousarray(array, dtype=np.float64).tobytes())
    return hashed.hexdigest()
