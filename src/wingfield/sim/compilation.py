"""Compile the compiled engine's kernels ahead of use: one small call of each family.

numba compiles a kernel the first time it is called with a signature, and caches it on
disk (:mod:`wingfield.kernels.cache`). Every kernel of the package is called with one
signature only (contiguous float64 arrays and named tuples of them), so one small call
of each family compiles, or loads from the cache, exactly what the real calls run:

- ``"step"``: the two-phase step (:func:`~wingfield.kernels.step.fly_steps`), for every
  search mode, perception, the metrics and the separation check alike, and the
  separation check of the last step;
- ``"onboard"``: :func:`~wingfield.kernels.onboard.onboard_command`;
- ``"field"``: the field over arrays and over all pairs, and the compute-bound probe;
- ``"neighbours"``: the neighbour pairs.

:func:`warm` runs them here; the command line shows its progress
(:mod:`wingfield.commands.common`) and the test suite runs them in two processes at once.
:func:`worker_pool` gives the processes that fly on either engine in parallel. Nothing
here prints.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context

import numpy as np

from wingfield.sim.world import World

__all__ = ["FAMILIES", "warm", "worker_pool"]


def _step() -> None:
    # a tiny world of three UAVs and an obstacle, flown with every option of the step
    from wingfield.guidance.registry import build_law
    from wingfield.models.registry import build_vehicle
    from wingfield.sim.compiled import CompiledFlight

    everyone = np.arange(3, dtype=np.int64)
    world = World(
        start=np.array([[[0.0, 0.0], [400.0, 0.0], [0.0, 400.0]]]),
        goal=np.array([[[400.0, 400.0], [0.0, 400.0], [400.0, 0.0]]]),
        course=np.zeros((1, 3)),
        airspeed=np.full((1, 3), 15.0),
        goal_radius=np.full((1, 3), 33.0),
        radius=np.full((1, 4), 30.0),
        obstacle_start=np.array([[[200.0, 200.0]]]),
        obstacle_velocity=np.array([[[0.0, -5.0]]]),
        n_steps=np.array([4], dtype=np.int64),
        dt=0.1,
        laws=((build_law(), everyone),),
        vehicles=((build_vehicle(), everyone),),
    )
    flight = CompiledFlight(world, cutoff_tolerance=1e-3, count_violations=True)
    flight.advance(2)
    flight.finish()
    CompiledFlight(world).advance(2)


def _onboard() -> None:
    from wingfield.guidance.registry import build_law
    from wingfield.kernels.onboard import NO_MEMORY, onboard_command, onboard_records
    from wingfield.models.autopilot import HeadingAutopilot

    records = onboard_records(build_law(), HeadingAutopilot(), 0.02)
    onboard_command(
        (0.0, 0.0, 0.1, 15.0), (900.0, 0.0), np.array([[100.0, 0.0]]), np.array([[0.0, 5.0]]),
        np.array([30.0]), records, NO_MEMORY, 9.80665,
    )  # fmt: skip


def _field() -> None:
    from wingfield.kernels.field import all_pairs_force, cauchy_force_kernel, compute_bound_probe

    rng = np.random.default_rng(0)
    position = rng.uniform(-300.0, 300.0, (6, 2))
    velocity = rng.normal(0.0, 15.0, (6, 2))
    radius = np.full(6, 30.0)
    cauchy_force_kernel(position, velocity, 30.0)
    all_pairs_force(position, velocity, radius)
    all_pairs_force(position[None], velocity[None], radius[None])
    all_pairs_force(position, velocity, radius, tie_break_band=0.1)
    compute_bound_probe(4, 4)


def _neighbours() -> None:
    from wingfield.kernels.neighbours import neighbour_pairs

    neighbour_pairs(np.random.default_rng(0).uniform(-300.0, 300.0, (6, 2)), 100.0)


#: The kernel families and the call that compiles each.
FAMILIES: dict[str, Callable[[], None]] = {
    "step": _step,
    "onboard": _onboard,
    "field": _field,
    "neighbours": _neighbours,
}


def warm(
    families: Sequence[str] = tuple(FAMILIES), done: Callable[[str], None] | None = None
) -> None:
    """Compile (or load from the cache) the given kernel families, in order.

    Parameters
    ----------
    families : sequence of str
        Names of :data:`FAMILIES`.
    done : callable, optional
        ``done(family)`` after each.
    """
    unknown = sorted(set(families) - set(FAMILIES))
    if unknown:
        raise ValueError(
            f"unknown kernel families {', '.join(unknown)} (known: {', '.join(FAMILIES)})"
        )
    for family in families:
        FAMILIES[family]()
        if done is not None:
            done(family)


def _one_thread_each() -> None:
    os.environ["NUMBA_NUM_THREADS"] = "1"


def worker_pool(workers: int) -> ProcessPoolExecutor:
    """A pool of ``workers`` processes to fly in, on either engine.

    The processes are spawned, not forked (forking a process whose compiled kernels have
    started their threads is unsafe), and each runs the compiled kernels on one thread:
    the workers share the cores, and no result depends on the threads.
    """
    return ProcessPoolExecutor(
        max_workers=workers, mp_context=get_context("spawn"), initializer=_one_thread_each
    )
