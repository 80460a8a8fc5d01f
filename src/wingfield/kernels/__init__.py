"""The compiled backend: twins of the numpy field, laws, autopilot, model and step, in numba.

- :mod:`~wingfield.kernels.arithmetic`: shared scalar arithmetic and the one fast-math
  policy (:func:`~wingfield.kernels.arithmetic.kernel`, the decorator of every kernel);
- :mod:`~wingfield.kernels.pair`: the Cauchy force of one pair (the field, guided);
- :mod:`~wingfield.kernels.field`: the field over arrays and all pairs of a swarm;
- :mod:`~wingfield.kernels.law`, :mod:`~wingfield.kernels.autopilot`,
  :mod:`~wingfield.kernels.vehicle`, :mod:`~wingfield.kernels.geometry`: the compiled
  law, heading-to-bank autopilot, coordinated-turn model and step geometry;
- :mod:`~wingfield.kernels.neighbours`: cell grids and neighbour ranges;
- :mod:`~wingfield.kernels.separation`, :mod:`~wingfield.kernels.metrics`: separation in
  large swarms, the campaigns' running metrics;
- :mod:`~wingfield.kernels.step`: the two-phase step;
- :mod:`~wingfield.kernels.onboard`: the law of one UAV among bodies, for onboard use;
- :mod:`~wingfield.kernels.cache`: numba's on-disk cache kept in step with the sources.

Kernels take arrays and named tuples of arrays, never a scenario or a trajectory
(:mod:`wingfield.sim.compiled` converts). Importing this package compiles nothing until
first use (kernels are cached on disk after the first compilation).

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
"""

from __future__ import annotations

import os

#: Spins of GNU OpenMP's threads between parallel regions before they sleep.
SPIN_COUNT = 3000

if "OMP_WAIT_POLICY" not in os.environ and "GOMP_SPINCOUNT" not in os.environ:
    os.environ["GOMP_SPINCOUNT"] = str(SPIN_COUNT)

from wingfield.kernels import cache  # noqa: E402

cache.refresh()
