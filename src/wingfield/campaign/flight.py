"""Fly a batch of runs on an engine, with their metrics accumulated step by step.

:func:`fly_world` flies any :class:`~wingfield.sim.world.World` of B runs to its end with
the one two-phase step of :mod:`wingfield.sim` (numpy or compiled); :func:`fly_batch`
flies a campaign batch, the UAVs perceiving each other through the runs' fault models
(:class:`~wingfield.sim.perception.Tracks`) unless the flight is unmitigated or perfect
knowledge is asked for. The figures are those of
:mod:`wingfield.metrics.running`, accumulated as the batch flies (the compiled engine
accumulates them in its kernel), so no trajectory is kept unless asked for. Every ``50``
steps, when fewer than three quarters of the runs still fly, the finished ones are dropped
from the flight (which changes no run's arithmetic: runs never interact).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from wingfield.campaign.sampling import BatchSetup
from wingfield.geometry import FloatArray
from wingfield.guidance.protocol import GuidanceLaw
from wingfield.guidance.registry import with_changes
from wingfield.metrics.running import RunningMetrics
from wingfield.metrics.steps import DEFAULT_REVERSAL_DEADBAND, extra_path_length
from wingfield.sim.flight import Perception
from wingfield.sim.perception import Tracks
from wingfield.sim.simulate import ENGINES, EngineError
from wingfield.sim.world import World

__all__ = ["BatchFlight", "batch_tracks", "fly_batch", "fly_world", "unmitigated"]

#: How often (in steps) the batch checks for finished runs, and below which fraction of
#: runs still flying it drops the others.
COMPACT_EVERY = 50
COMPACT_BELOW = 0.75


@dataclass(frozen=True)
class BatchFlight:
    """Results of B runs of N UAVs.

    Attributes
    ----------
    pair_min_separation : ndarray, shape (B, P)
        Closest approach of each pair [m] (infinite if never flown together), for the
        pairs of :attr:`pairs`.
    pairs : tuple of (int, int)
        Body indices (agents first, then obstacles) of each pair with at least one agent.
    pair_radius : ndarray, shape (B, P)
        The protected radius of each pair (the larger ``b``) [m].
    reached : ndarray of bool, shape (B, N)
    time_to_goal : ndarray, shape (B, N)
        [s], NaN where not reached.
    path_length, extra_path_length : ndarray, shape (B, N)
        [m]
    max_bank : ndarray, shape (B, N)
        [rad]
    bank_reversals : ndarray of int64, shape (B, N)
    steps : ndarray of int64, shape (B,)
        Steps each run was flown.
    position : ndarray, shape (B, T, N, 2) or None
        Every sample, when recorded; samples after a run ended repeat its last one.
    """

    pair_min_separation: FloatArray
    pairs: tuple[tuple[int, int], ...]
    pair_radius: FloatArray
    reached: NDArray[np.bool_]
    time_to_goal: FloatArray
    path_length: FloatArray
    extra_path_length: FloatArray
    max_bank: FloatArray
    bank_reversals: NDArray[np.int64]
    steps: NDArray[np.int64]
    position: FloatArray | None = None

    @property
    def min_separation(self) -> FloatArray:
        """Smallest separation over all pairs of each run ``(B,)`` [m]."""
        result: FloatArray = np.min(self.pair_min_separation, axis=1)
        return result

    @property
    def violated(self) -> NDArray[np.bool_]:
        """Whether any pair of each run came within its protected radius ``(B,)``."""
        result: NDArray[np.bool_] = np.any(self.pair_min_separation < self.pair_radius, axis=1)
        return result


def unmitigated(law: GuidanceLaw) -> GuidanceLaw:
    """The same law without avoidance (``"none"``: its attraction and confidence kept)."""
    result: GuidanceLaw = with_changes(law, {"method": "none"})
    return result


def batch_tracks(setup: BatchSetup) -> Tracks:
    """The faulty tracks through which the UAVs of a batch perceive the other bodies."""
    world = setup.world
    return Tracks.create(
        setup.noise_key,
        setup.position_noise,
        setup.latency_steps,
        setup.interval_steps,
        setup.dropout_probability,
        world.n_agents,
        world.n_bodies,
    )


@dataclass
class _Finals:
    """The figures of every run of the batch, kept up to date as runs are dropped."""

    position: FloatArray
    reached: NDArray[np.bool_]
    time_to_goal: FloatArray
    steps: NDArray[np.int64]
    metrics: RunningMetrics

    def store(self, rows: NDArray[np.intp], flight: Any, metrics: RunningMetrics) -> None:
        self.position[rows] = flight.state.position
        self.reached[rows] = flight.reached
        self.time_to_goal[rows] = flight.time_to_goal
        self.steps[rows] = flight.steps_flown
        for name in ("separation", "path_length", "max_bank", "reversals"):
            getattr(self.metrics, name)[rows] = getattr(metrics, name)


def fly_batch(
    setup: BatchSetup,
    law: GuidanceLaw,
    *,
    faults: bool = True,
    record: bool = False,
    deadband: float = DEFAULT_REVERSAL_DEADBAND,
    engine: str = "auto",
) -> BatchFlight:
    """Fly B campaign encounters at once.

    Parameters
    ----------
    setup : BatchSetup
        The batch's world, fault levels and parameters.
    law : GuidanceLaw
        The law every UAV runs (:func:`unmitigated` for the unmitigated flight).
    faults : bool
        Perceive the other bodies through the fault models of ``setup`` (ignored for the
        law ``"none"``, which looks at nothing); false: perfect knowledge.
    record, deadband, engine
        As for :func:`fly_world`.

    Returns
    -------
    BatchFlight
    """
    perception = (
        batch_tracks(setup) if faults and law.name != "none" and setup.has_faults else None
    )
    return fly_world(
        setup.world.with_law(law),
        perception=perception,
        record=record,
        deadband=deadband,
        engine=engine,
    )


def fly_world(
    world: World,
    *,
    perception: Perception | None = None,
    record: bool = False,
    deadband: float = DEFAULT_REVERSAL_DEADBAND,
    engine: str = "auto",
) -> BatchFlight:
    """Fly every run of a world to its end, with the running metrics of each.

    Parameters
    ----------
    world : World
        B runs (:meth:`World.from_scenario`, :meth:`World.stack`, a campaign batch).
    perception : Perception, optional
        How the UAVs see the other bodies (default: exactly).
    record : bool
        Keep every sample's positions (for tests and plots).
    deadband : float
        Dead band of the bank-reversal count [rad].
    engine : {"auto", "numpy", "compiled"}
        ``"auto"``: compiled when the compiled engine flies the world's laws and vehicles,
        numpy otherwise. The choice depends on them alone, so every batch of a campaign
        is flown by the same engine.

    Returns
    -------
    BatchFlight
    """
    from wingfield.sim.compiled import CompiledFlight, unsupported
    from wingfield.sim.flight import NumpyFlight

    if engine not in ENGINES:
        raise EngineError(f"engine must be one of {', '.join(map(repr, ENGINES))}, got {engine!r}")
    if engine == "auto":
        engine = "compiled" if unsupported(world) is None else "numpy"
    flight: Any = (CompiledFlight if engine == "compiled" else NumpyFlight)(
        world, perception=perception
    )
    metrics = RunningMetrics.empty(world.n_runs, world.n_agents, world.n_obstacles, deadband)
    use_kernel_metrics = engine == "compiled"
    if use_kernel_metrics:
        flight.track_metrics(metrics)
    finals = _Finals(
        position=flight.state.position.copy(),
        reached=np.zeros((world.n_runs, world.n_agents), dtype=bool),
        time_to_goal=np.full((world.n_runs, world.n_agents), np.nan),
        steps=np.zeros(world.n_runs, dtype=np.int64),
        metrics=RunningMetrics.empty(world.n_runs, world.n_agents, world.n_obstacles, deadband),
    )
    rows = np.arange(world.n_runs, dtype=np.intp)
    history = [flight.state.position.copy()] if record else None
    max_steps = int(np.max(world.n_steps)) if world.n_runs else 0
    while flight.steps_done < max_steps:
        step = flight.steps_done
        if not record and step % COMPACT_EVERY == 0 and rows.size > 8:
            running = np.any(flight.alive, axis=1)
            if np.count_nonzero(running) < COMPACT_BELOW * running.size:
                finals.store(rows, flight, metrics)
                keep = np.flatnonzero(running)
                flight = flight.select(keep)
                metrics = metrics.select(keep)
                if use_kernel_metrics:
                    flight.track_metrics(metrics)
                rows = rows[keep]
        if not np.any(flight.alive):
            break
        if use_kernel_metrics and history is None:
            flight.advance(min(max_steps, (step // COMPACT_EVERY + 1) * COMPACT_EVERY) - step)
        else:
            done = flight.step()
            if not use_kernel_metrics:
                metrics.update(done)
            if history is not None:
                history.append(flight.state.position.copy())
    finals.store(rows, flight, metrics)
    return _result(world, finals, history)


def _result(world: World, finals: _Finals, history: list[FloatArray] | None) -> BatchFlight:
    pairs = finals.metrics.pairs
    first = np.array([i for i, _ in pairs], dtype=np.intp)
    second = np.array([j for _, j in pairs], dtype=np.intp)
    pair_radius = np.maximum(world.radius[:, first], world.radius[:, second])
    position = np.stack(history, axis=1) if history is not None else None
    return BatchFlight(
        pair_min_separation=finals.metrics.separation,
        pairs=pairs,
        pair_radius=pair_radius,
        reached=finals.reached,
        time_to_goal=finals.time_to_goal,
        path_length=finals.metrics.path_length,
        extra_path_length=extra_path_length(
            finals.metrics.path_length, finals.position, world.start, world.goal
        ),
        max_bank=finals.metrics.max_bank,
        bank_reversals=finals.metrics.reversals,
        steps=finals.steps,
        position=position,
    )
