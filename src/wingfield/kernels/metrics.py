"""The compiled twin of the campaigns' running metrics (:mod:`wingfield.metrics.running`).

For each run of a batch, after a step: the separation of every tracked pair over the step
(a pair counts while its UAVs fly), the path length, the largest bank and the
bank-command reversals of each UAV, with the definitions of :mod:`wingfield.metrics.steps`.
Held equal to the numpy figures by a test.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from wingfield.geometry import FloatArray
from wingfield.kernels.arithmetic import kernel
from wingfield.kernels.geometry import segment_distance

__all__ = ["StepMetrics", "accumulate_run"]

IntArray = NDArray[np.int64]
BoolArray = NDArray[np.bool_]


class StepMetrics(NamedTuple):
    """Running figures of B runs of N UAVs (arrays flattened over runs where per UAV).

    Attributes
    ----------
    enabled : bool
        Whether to accumulate them at all.
    pair_first, pair_second : ndarray of int64, shape (P,)
        Body indices within a run (UAVs first, then obstacles) of the tracked pairs.
    separation : ndarray, shape (B, P)
        Closest approach of each pair so far [m].
    path_length, max_bank, last_sign : ndarray, shape (U,)
        [m], [rad], the last decided sign of the bank command (0: none yet).
    reversals : ndarray of int64, shape (U,)
    deadband : float
        [rad] of the reversal count.
    """

    enabled: bool
    pair_first: IntArray
    pair_second: IntArray
    separation: FloatArray
    path_length: FloatArray
    max_bank: FloatArray
    reversals: IntArray
    last_sign: FloatArray
    deadband: float


@kernel()
def accumulate_run(
    run: int,
    shape: tuple[int, int],
    positions: tuple[FloatArray, FloatArray],
    obstacles: tuple[FloatArray, FloatArray],
    moving: BoolArray,
    bank: tuple[FloatArray, FloatArray],
    metrics: StepMetrics,
) -> None:
    """Add one step of run ``run`` to ``metrics``.

    Parameters
    ----------
    run : int
        The run: its UAVs are ``run N .. run N + N`` and its obstacles ``run M ..
        run M + M``.
    shape : (int, int)
        ``(N, M)``.
    positions : (ndarray, ndarray)
        Every UAV's position at the step's start and end ``(U, 2)`` [m].
    obstacles : (ndarray, ndarray)
        Every obstacle's position at the step's start and end ``(B M, 2)`` [m].
    moving : ndarray of bool, shape (U,)
        The UAVs that flew the step.
    bank : (ndarray, ndarray)
        Every UAV's bank at the step's end and the command it held over it ``(U,)``.
    metrics : StepMetrics
    """
    before, after = positions
    obstacles_before, obstacles_after = obstacles
    bank_angle, held = bank
    n_agents, n_obstacles = shape
    base = run * n_agents
    for pair in range(metrics.pair_first.shape[0]):
        one = base + metrics.pair_first[pair]
        if not moving[one]:
            continue
        body = metrics.pair_second[pair]
        if body < n_agents:
            other = base + body
            if not moving[other]:
                continue
            start_x = before[other, 0]
            start_y = before[other, 1]
            end_x = after[other, 0]
            end_y = after[other, 1]
        else:
            obstacle = run * n_obstacles + body - n_agents
            start_x = obstacles_before[obstacle, 0]
            start_y = obstacles_before[obstacle, 1]
            end_x = obstacles_after[obstacle, 0]
            end_y = obstacles_after[obstacle, 1]
        gap = segment_distance(
            before[one, 0] - start_x,
            before[one, 1] - start_y,
            after[one, 0] - end_x,
            after[one, 1] - end_y,
        )
        metrics.separation[run, pair] = min(metrics.separation[run, pair], gap)
    for own in range(base, base + n_agents):
        if not moving[own]:
            continue
        metrics.path_length[own] += math.hypot(
            after[own, 0] - before[own, 0], after[own, 1] - before[own, 1]
        )
        metrics.max_bank[own] = max(metrics.max_bank[own], abs(bank_angle[own]))
        command = held[own]
        sign = 0.0
        if abs(command) > metrics.deadband:
            sign = 1.0 if command > 0.0 else -1.0
        if sign != 0.0:
            if metrics.last_sign[own] != 0.0 and sign != metrics.last_sign[own]:
                metrics.reversals[own] += 1
            metrics.last_sign[own] = sign
