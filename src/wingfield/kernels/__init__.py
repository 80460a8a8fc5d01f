"""Compiled kernels: the field, neighbour search and the simulator step, in numba.

An additional engine next to the numpy library; importing this package compiles nothing
until first use (kernels are cached on disk after the first compilation).

Threads: numba's OpenMP layer is asked to wait passively between parallel regions
(``OMP_WAIT_POLICY=PASSIVE``, unless the environment sets ``OMP_WAIT_POLICY`` or
``GOMP_SPINCOUNT``). With GNU OpenMP's default policy on a machine busy with other work,
every parallel region of a step was measured to wait about a scheduler time slice (a
floor of 17 ms per step on 2 cores, against 1.2 ms with passive waiting for 1000 UAVs).
On a machine the swarm has to itself, ``GOMP_SPINCOUNT=300000`` (GNU OpenMP's own
default, which the C++ libraries it is compared with run under) lets the threads spin
between regions instead: 1.1-1.6x on the 5000-UAV circle here, but 15x slower when two
such processes share two cores (see ``docs/performance.md``).
"""

from __future__ import annotations

import os

if "OMP_WAIT_POLICY" not in os.environ and "GOMP_SPINCOUNT" not in os.environ:
    os.environ["OMP_WAIT_POLICY"] = "PASSIVE"
