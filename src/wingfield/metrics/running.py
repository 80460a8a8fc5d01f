"""Metrics accumulated step by step, without keeping a trajectory (campaigns).

:class:`RunningMetrics` holds, for B runs of N UAVs and M obstacles, what the campaigns
report of each run, and :meth:`RunningMetrics.update` adds one step's
:class:`~wingfield.sim.flight.StepRecord` to it with the step quantities of
:mod:`wingfield.metrics.steps`: the separation of every pair with at least one UAV (a
step counts while the pair's UAVs fly), the path length, the largest bank and the
bank-command reversals of every UAV. The compiled engine accumulates the same figures in
its kernel (:mod:`wingfield.kernels.metrics`), held equal to these by a test.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from wingfield.geometry import FloatArray
from wingfield.metrics.steps import (
    DEFAULT_REVERSAL_DEADBAND,
    path_increment,
    reversal_sign,
    step_separation,
    update_reversals,
)
from wingfield.sim.flight import StepRecord

__all__ = ["RunningMetrics", "agent_pairs"]


def agent_pairs(n_agents: int, n_bodies: int) -> tuple[tuple[int, int], ...]:
    """Body indices (UAVs first) of every pair with at least one UAV, UAV first, once."""
    return tuple((i, j) for i in range(n_agents) for j in range(i + 1, n_bodies))


@dataclass
class RunningMetrics:
    """The running figures of B runs.

    Attributes
    ----------
    pairs : tuple of (int, int)
        The tracked pairs (:func:`agent_pairs`).
    separation : ndarray, shape (B, P)
        Closest approach of each pair so far [m] (infinite before the pair flew a step).
    path_length : ndarray, shape (B, N)
        [m]
    max_bank : ndarray, shape (B, N)
        Largest absolute bank [rad].
    reversals : ndarray of int64, shape (B, N)
        Bank-command sign reversals.
    last_sign : ndarray, shape (B, N)
        The last decided sign of each bank command (0: none yet).
    deadband : float
        [rad] of the reversal count.
    """

    pairs: tuple[tuple[int, int], ...]
    separation: FloatArray
    path_length: FloatArray
    max_bank: FloatArray
    reversals: NDArray[np.int64]
    last_sign: FloatArray
    deadband: float = DEFAULT_REVERSAL_DEADBAND

    @classmethod
    def empty(
        cls,
        n_runs: int,
        n_agents: int,
        n_obstacles: int,
        deadband: float = DEFAULT_REVERSAL_DEADBAND,
    ) -> RunningMetrics:
        """Nothing flown yet."""
        pairs = agent_pairs(n_agents, n_agents + n_obstacles)
        size = (n_runs, n_agents)
        return cls(
            pairs=pairs,
            separation=np.full((n_runs, len(pairs)), np.inf),
            path_length=np.zeros(size),
            max_bank=np.zeros(size),
            reversals=np.zeros(size, dtype=np.int64),
            last_sign=np.zeros(size),
            deadband=deadband,
        )

    def update(self, record: StepRecord) -> None:
        """Add one step of every run."""
        first = np.array([i for i, _ in self.pairs], dtype=np.intp)
        second = np.array([j for _, j in self.pairs], dtype=np.intp)
        before = np.concatenate((record.before, record.obstacles_before), axis=1)
        after = np.concatenate((record.after, record.obstacles_after), axis=1)
        alive = record.alive
        ones = np.ones((alive.shape[0], record.obstacles_before.shape[1]), dtype=bool)
        alive_bodies = np.concatenate((alive, ones), axis=1)
        counted = alive[:, first] & alive_bodies[:, second]
        gap = step_separation(
            before[:, first], after[:, first], before[:, second], after[:, second]
        )
        self.separation = np.minimum(self.separation, np.where(counted, gap, np.inf))
        self.path_length = self.path_length + np.where(
            alive, path_increment(record.before, record.after), 0.0
        )
        self.max_bank = np.maximum(self.max_bank, np.where(alive, np.abs(record.bank), 0.0))
        sign = np.where(alive, reversal_sign(record.bank_command, self.deadband), 0.0)
        reversed_, self.last_sign = update_reversals(self.last_sign, sign)
        self.reversals = self.reversals + reversed_

    def select(self, rows: NDArray[np.intp]) -> RunningMetrics:
        """The figures of the runs ``rows`` only."""
        return RunningMetrics(
            pairs=self.pairs,
            separation=self.separation[rows],
            path_length=self.path_length[rows],
            max_bank=self.max_bank[rows],
            reversals=self.reversals[rows],
            last_sign=self.last_sign[rows],
            deadband=self.deadband,
        )
