"""Compiled kernels: the field, neighbour search and the simulator step, in numba.

An additional engine next to the numpy library; importing this package compiles nothing
until first use (kernels are cached on disk after the first compilation).

Threads: numba's OpenMP layer is asked to spin briefly between parallel regions and then
sleep (``GOMP_SPINCOUNT=3000``, unless the environment sets ``OMP_WAIT_POLICY`` or
``GOMP_SPINCOUNT``). With GNU OpenMP's default (300000 spins) on a machine busy with other
work, every parallel region of a step was measured to wait about a scheduler time slice
(a floor of 17 ms per step on 2 cores, against 1.2 ms with passive waiting for 1000
UAVs), and two such processes sharing two cores ran 15x slower. A short spin covers the
gaps between the regions of one step: on the 5000-UAV circle it measured about 1.1x
passive waiting (``OMP_WAIT_POLICY=PASSIVE``) alone, and the same as passive waiting when
two processes share the cores; the full spin is faster still on a machine the swarm has
to itself (see ``docs/performance.md``).

Cache: numba keys a cached function by its own file alone, and the kernels inline
helpers from this package's other files; so importing the package clears the kernels'
cache entries whenever any of its sources changed (:mod:`wingfield.kernels._cache`).
"""

from __future__ import annotations

import os

#: Spins of GNU OpenMP's threads between parallel regions before they sleep.
SPIN_COUNT = 3000

if "OMP_WAIT_POLICY" not in os.environ and "GOMP_SPINCOUNT" not in os.environ:
    os.environ["GOMP_SPINCOUNT"] = str(SPIN_COUNT)

from wingfield.kernels import _cache  # noqa: E402

_cache.refresh()
