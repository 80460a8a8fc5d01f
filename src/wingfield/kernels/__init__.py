"""Compiled kernels: the field, neighbour search and the simulator step, in numba.

An additional engine next to the numpy library; importing this package compiles nothing
until first use (kernels are cached on disk after the first compilation).

Threads: numba's OpenMP layer is asked to wait passively between parallel regions
(``OMP_WAIT_POLICY=PASSIVE``, unless the environment already sets it). With GNU
OpenMP's default policy on a machine busy with other work, every parallel region of a
step was measured to wait about a scheduler time slice (a floor of 17 ms per step on 2
cores, against 1.2 ms with passive waiting for 1000 UAVs).
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
