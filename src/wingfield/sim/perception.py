"""Perception: what each UAV sees of the other bodies.

Perfect perception (``None`` wherever a perception is asked for) gives every law the true
positions and velocities of every body at the start of each step. :class:`Tracks` is the
alternative the campaigns fly: surveillance with faults. Each observer keeps one track of
each other body, fed by reports:

- a report is measured every ``interval`` steps (the update rate; every step when the
  rate is 0), at the start of the step: the body's true position plus Gaussian noise of
  ``position_noise`` 1-sigma per axis, and its true velocity;
- each report is lost with ``dropout_probability``;
- a report that is not lost is received ``latency`` steps after it was measured and
  replaces the track;
- between receptions the track is extrapolated at the last reported velocity from the
  moment the report was received: the observer does not know the latency, so a latency
  ``L`` leaves the track of a body flying at ``v`` about ``v L`` behind it;
- until its first report arrives, a body is not seen at all.

Typical ADS-B accuracy classes (NACp, 95% horizontal accuracy bound, converted to a
1-sigma per axis by dividing by about 2.45): NACp 8 (< 92.6 m): about 38 m;
NACp 9 (< 30 m): about 12 m; NACp 10 (< 10 m): about 4 m.

The randomness is counter-based: each draw is a hash of the run's 64-bit key (from its
own ``SeedSequence``), the observer, the body, the report number and the draw, so it
does not depend on the batch, worker or engine, nor on the order of evaluation.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from wingfield.geometry import FloatArray

__all__ = ["NACP_POSITION_SIGMA_M", "Seen", "Tracks", "hashed_normal", "hashed_uniform"]

#: 1-sigma per-axis position error [m] of ADS-B navigation accuracy categories (NACp).
NACP_POSITION_SIGMA_M: dict[int, float] = {8: 38.0, 9: 12.0, 10: 4.0, 11: 1.2}

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_MIX_1 = np.uint64(0xBF58476D1CE4E5B9)
_MIX_2 = np.uint64(0x94D049BB133111EB)
_DRAWS_PER_REPORT = 3  # counters c (normal pair, uniforms 2c and 2c+1) and c + 2 (dropout)


def _mix(value: NDArray[np.uint64]) -> NDArray[np.uint64]:
    """The splitmix64 finaliser (a bijective 64-bit hash)."""
    value = (value ^ (value >> np.uint64(30))) * _MIX_1
    value = (value ^ (value >> np.uint64(27))) * _MIX_2
    return value ^ (value >> np.uint64(31))


def hashed_uniform(key: NDArray[np.uint64], counter: NDArray[np.uint64]) -> FloatArray:
    """Uniform numbers in [0, 1) from a key and a counter, elementwise.

    Parameters
    ----------
    key, counter : ndarray of uint64, broadcastable

    Returns
    -------
    ndarray
        53-bit uniform numbers.

    Examples
    --------
    >>> u = hashed_uniform(np.uint64(1), np.arange(10000, dtype=np.uint64))
    >>> bool(0.0 <= u.min() and u.max() < 1.0 and abs(u.mean() - 0.5) < 0.01)
    True
    """
    with np.errstate(over="ignore"):
        mixed = _mix(np.asarray(key, dtype=np.uint64) + _mix(counter * _GOLDEN + _GOLDEN))
    result: FloatArray = (mixed >> np.uint64(11)).astype(np.float64) * (1.0 / 2.0**53)
    return result


def hashed_normal(
    key: NDArray[np.uint64], counter: NDArray[np.uint64]
) -> tuple[FloatArray, FloatArray]:
    """Two independent standard normal numbers per counter (Box-Muller).

    Uses the uniforms of counters ``2 c`` and ``2 c + 1``.
    """
    counter = np.asarray(counter, dtype=np.uint64)
    with np.errstate(over="ignore"):
        first = 1.0 - hashed_uniform(key, counter * np.uint64(2))
        second = hashed_uniform(key, counter * np.uint64(2) + np.uint64(1))
    radius = np.sqrt(-2.0 * np.log(first))
    angle = 2.0 * np.pi * second
    return radius * np.cos(angle), radius * np.sin(angle)


class Seen(NamedTuple):
    """What each of N observers perceives of K bodies in B runs.

    Attributes
    ----------
    position, velocity : ndarray, shape (B, N, K, 2)
        Perceived positions [m] and velocities [m/s].
    mask : ndarray of bool, shape (B, N, K)
        Which bodies each observer has a track of.
    """

    position: FloatArray
    velocity: FloatArray
    mask: NDArray[np.bool_]


@dataclass
class Tracks:
    """The tracks of B runs: N observers, K bodies each, with reports in flight.

    Use :meth:`create`, then :meth:`update` at the start of every step and read
    :meth:`perceived`.
    """

    key: NDArray[np.uint64]  # (B,)
    noise: FloatArray  # (B,)
    latency: NDArray[np.int64]  # (B,)
    interval: NDArray[np.int64]  # (B,)
    dropout: FloatArray  # (B,)
    queue_position: FloatArray  # (B, N, K, Q, 2)
    queue_velocity: FloatArray  # (B, N, K, Q, 2)
    queue_lost: NDArray[np.bool_]  # (B, N, K, Q)
    position: FloatArray  # (B, N, K, 2)
    velocity: FloatArray  # (B, N, K, 2)
    received: NDArray[np.int64]  # (B, N, K), step of reception
    seen: NDArray[np.bool_]  # (B, N, K)

    @classmethod
    def create(
        cls,
        key: NDArray[np.uint64],
        noise: FloatArray,
        latency: NDArray[np.int64],
        interval: NDArray[np.int64],
        dropout: FloatArray,
        n_agents: int,
        n_bodies: int,
    ) -> Tracks:
        """Empty tracks; the queue holds the reports measured but not yet received."""
        size = key.shape[0]
        depth = int(np.max(latency // interval)) + 1 if size else 1
        shape = (size, n_agents, n_bodies)
        return cls(
            key=key,
            noise=noise,
            latency=latency,
            interval=interval,
            dropout=dropout,
            queue_position=np.zeros((*shape, depth, 2)),
            queue_velocity=np.zeros((*shape, depth, 2)),
            queue_lost=np.ones((*shape, depth), dtype=bool),
            position=np.zeros((*shape, 2)),
            velocity=np.zeros((*shape, 2)),
            received=np.zeros(shape, dtype=np.int64),
            seen=np.zeros(shape, dtype=bool),
        )

    def update(self, step: int, body_position: FloatArray, body_velocity: FloatArray) -> None:
        """Measure and receive the reports of ``step``.

        Parameters
        ----------
        step : int
        body_position, body_velocity : ndarray, shape (B, K, 2)
            True state of every body at the start of the step.
        """
        _, n_agents, n_bodies = self.seen.shape
        depth = self.queue_lost.shape[-1]
        measuring = np.flatnonzero(step % self.interval == 0)
        if measuring.size:
            report = step // self.interval[measuring]
            slot = report % depth
            observer = np.arange(n_agents, dtype=np.uint64)[None, :, None]
            body = np.arange(n_bodies, dtype=np.uint64)[None, None, :]
            counter = (
                (report.astype(np.uint64)[:, None, None] * np.uint64(n_agents) + observer)
                * np.uint64(n_bodies)
                + body
            ) * np.uint64(_DRAWS_PER_REPORT)
            key = self.key[measuring][:, None, None]
            east, north = hashed_normal(key, counter)
            lost = (
                hashed_uniform(key, counter + np.uint64(2))
                < self.dropout[measuring][:, None, None]
            )
            sigma = self.noise[measuring][:, None, None, None]
            error = sigma * np.stack((east, north), axis=-1)
            truth = body_position[measuring][:, None, :, :]
            self.queue_position[measuring, :, :, slot] = truth + error
            self.queue_velocity[measuring, :, :, slot] = np.broadcast_to(
                body_velocity[measuring][:, None, :, :], error.shape
            )
            self.queue_lost[measuring, :, :, slot] = lost
        since = step - self.latency
        receiving = np.flatnonzero((since >= 0) & (since % self.interval == 0))
        if receiving.size:
            slot = (since[receiving] // self.interval[receiving]) % depth
            arrived = ~self.queue_lost[receiving, :, :, slot]
            new_position = self.queue_position[receiving, :, :, slot]
            new_velocity = self.queue_velocity[receiving, :, :, slot]
            self.position[receiving] = np.where(
                arrived[..., None], new_position, self.position[receiving]
            )
            self.velocity[receiving] = np.where(
                arrived[..., None], new_velocity, self.velocity[receiving]
            )
            self.received[receiving] = np.where(arrived, step, self.received[receiving])
            self.seen[receiving] = self.seen[receiving] | arrived

    def select(self, rows: NDArray[np.intp]) -> Tracks:
        """The tracks of the runs ``rows`` only."""
        return Tracks(**{name: value[rows] for name, value in vars(self).items()})

    def perceived(self, step: int, dt: float) -> tuple[FloatArray, FloatArray]:
        """Tracked positions and velocities ``(B, N, K, 2)`` at ``step``, extrapolated."""
        age = (step - self.received).astype(np.float64) * dt
        return self.position + self.velocity * age[..., None], self.velocity

    def observe(
        self, step: int, dt: float, body_position: FloatArray, body_velocity: FloatArray
    ) -> Seen:
        """:meth:`update` with the true state of every body at the start of ``step``
        (``(B, K, 2)`` each), then what each observer perceives."""
        self.update(step, body_position, body_velocity)
        position, velocity = self.perceived(step, dt)
        return Seen(position, velocity, self.seen)
