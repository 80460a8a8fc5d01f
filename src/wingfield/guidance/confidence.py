"""The turn-confidence stage: how far to trust the direction of the net force.

Where the repulsion cancels the attraction (a UAV trailing a slower body, a saddle of
the field) the net force ``F`` is short and its direction swings from one step to the
next; commanding full turns on it makes the UAV chatter between the bank limits, the
jitter the paper reports in dense traffic. The stage scales the authority of the course
command by

    s = max(min(1, |F| / (force_confidence |F_att|)), clip((m - m_0) / (1 - m_0), 0, 1))

(the first term 1 where the attraction is zero), so that a weak net force commands a weak
turn, unless its direction is steady: ``m`` is the length of the unit vector along ``F``
low-passed with time constant ``direction_filter_time`` (two floats of memory per UAV,
:class:`ForceDirection`), ``m_0 = steady_direction``. A body closing in head-on also
cancels the attraction, but turns ``F`` steadily, and that turn is never weakened.
Without ``jitter_suppression`` the authority is 1 (the paper's law).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from wingfield.geometry import FloatArray, as_vectors, norm
from wingfield.validation import check_fields, flag, quantity

__all__ = ["ForceDirection", "TurnConfidence"]


class ForceDirection(NamedTuple):
    """The memory of the stage: the low-passed unit vector along each UAV's net force.

    Attributes
    ----------
    force_east, force_north : ndarray, shape (...)
        Its components; NaN before the first step (the low-pass then starts at the first
        unit vector).
    """

    force_east: FloatArray
    force_north: FloatArray

    @classmethod
    def empty(cls, shape: tuple[int, ...]) -> ForceDirection:
        """The memory of UAVs that have not been commanded yet."""
        return cls(np.full(shape, np.nan), np.full(shape, np.nan))


@dataclass(frozen=True, kw_only=True)
class TurnConfidence:
    """Parameters of the turn-confidence stage.

    Parameters
    ----------
    jitter_suppression : bool
        Off: the authority is always 1 (the paper's law).
    force_confidence : float
        The net force, as a fraction of the attraction, below which the authority is
        scaled down in proportion (0: no scaling).
    direction_filter_time : float
        [s] Time constant of the low-pass on the direction of the net force.
    steady_direction : float
        Steadiness (length of that low-passed unit vector) from which the authority is
        never scaled down; 1: always scaled by the force alone.
    """

    jitter_suppression: bool = flag(True)
    force_confidence: float = quantity(0.7, low=0.0)
    direction_filter_time: float = quantity(0.5, unit="s", low=0.0, low_open=True)
    steady_direction: float = quantity(0.99, low=0.0, high=1.0)

    def __post_init__(self) -> None:
        check_fields(self)

    def track(
        self, force: ArrayLike, memory: ForceDirection, dt: float
    ) -> tuple[FloatArray, ForceDirection]:
        """How steady the direction of the net force has been: a low-pass of its unit vector.

        Parameters
        ----------
        force : array_like, shape (..., 2)
            This step's net force on each UAV.
        memory : ForceDirection
            Last step's low-passed unit vector (NaN: none yet, it starts at this one).
        dt : float
            [s] The step.

        Returns
        -------
        steadiness : ndarray, shape (...)
            The length of the low-passed unit vector, in [0, 1]: 1 for a force that keeps
            its direction, less for one that swings (0 where the force is zero throughout).
        memory : ForceDirection
            Holding the new low-passed vector.

        Examples
        --------
        A force that flips back and forth has no steady direction:

        >>> stage = TurnConfidence(direction_filter_time=0.5)
        >>> memory = ForceDirection.empty((1,))
        >>> for sign in (1.0, -1.0) * 20:
        ...     steadiness, memory = stage.track([[sign, 0.0]], memory, 0.05)
        >>> round(float(steadiness[0]), 2)
        0.03
        """
        net = as_vectors(force, "force")
        size = norm(net)
        with np.errstate(divide="ignore", invalid="ignore"):
            unit = np.where(size[..., None] > 0.0, net / size[..., None], 0.0)
        weight = -math.expm1(-dt / self.direction_filter_time)
        previous_east = np.broadcast_to(memory.force_east, size.shape)
        previous_north = np.broadcast_to(memory.force_north, size.shape)
        east = np.where(
            np.isnan(previous_east),
            unit[..., 0],
            previous_east + weight * (unit[..., 0] - previous_east),
        )
        north = np.where(
            np.isnan(previous_north),
            unit[..., 1],
            previous_north + weight * (unit[..., 1] - previous_north),
        )
        steadiness: FloatArray = np.minimum(np.hypot(east, north), 1.0)
        return steadiness, ForceDirection(east, north)

    def authority(
        self, force: ArrayLike, attraction: ArrayLike, steadiness: ArrayLike
    ) -> FloatArray:
        """The factor on the heading error: ``s`` of the module docstring.

        Parameters
        ----------
        force : array_like, shape (..., 2)
            Net force on each UAV.
        attraction : array_like, shape (..., 2)
            The attraction part of it.
        steadiness : array_like, shape (...)
            From :meth:`track`.

        Returns
        -------
        ndarray, shape (...)
            In [0, 1]: 1 where the net force is at least ``force_confidence`` times the
            attraction, where the attraction is zero, where the force has kept its
            direction, without ``jitter_suppression`` and with ``force_confidence = 0``;
            less where the repulsion cancels the attraction and the direction swings.

        Examples
        --------
        >>> stage = TurnConfidence(force_confidence=0.7)
        >>> float(stage.authority([0.35, 0.0], [1.0, 0.0], 0.5))
        0.5
        >>> float(stage.authority([0.35, 0.0], [1.0, 0.0], 1.0))
        1.0
        """
        net = norm(as_vectors(force, "force"))
        pull = norm(as_vectors(attraction, "attraction"))
        steady = np.asarray(steadiness, dtype=np.float64)
        shape = np.broadcast_shapes(net.shape, pull.shape, steady.shape)
        if not self.jitter_suppression or self.force_confidence == 0.0:
            return np.ones(shape)
        reference = self.force_confidence * pull
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = np.where(reference > 0.0, net / reference, 1.0)
        if self.steady_direction < 1.0:
            trusted = np.clip(
                (steady - self.steady_direction) / (1.0 - self.steady_direction), 0.0, 1.0
            )
        else:
            trusted = np.zeros(shape)
        result: FloatArray = np.broadcast_to(np.maximum(np.minimum(1.0, ratio), trusted), shape)
        return np.array(result)
