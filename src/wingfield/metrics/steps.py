"""The metrics of one step: each definition once, for any number of steps at a time.

Every metric wingfield reports is built from these step quantities, whether after a
flight from its recorded trajectory (:mod:`wingfield.metrics.scenario`) or step by step
as a campaign flies (:mod:`wingfield.metrics.running`):

- the separation of two bodies over a step: the closest approach of their relative
  position, both moving linearly between the samples
  (:func:`wingfield.geometry.closest_approach`), not only at the samples;
- the path flown over a step: the length of the chord between the samples, and the extra
  length of a path over the straight line from start to goal
  (:func:`extra_path_length`);
- the sign of a bank command for the reversal count: +1 or -1 beyond a dead band of
  :data:`DEFAULT_REVERSAL_DEADBAND`, 0 within it (it keeps the last sign); a reversal is a
  change between two decided signs.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from wingfield.geometry import FloatArray, closest_approach

__all__ = [
    "DEFAULT_REVERSAL_DEADBAND",
    "count_reversals",
    "extra_path_length",
    "path_increment",
    "reversal_sign",
    "step_separation",
    "update_reversals",
]

#: Dead band of the bank-reversal count [rad] (0.5 degrees).
DEFAULT_REVERSAL_DEADBAND = math.radians(0.5)


def step_separation(
    first_before: ArrayLike,
    first_after: ArrayLike,
    second_before: ArrayLike,
    second_after: ArrayLike,
) -> FloatArray:
    """Separation of pairs of bodies over a step [m], shape of the inputs less the vector.

    Examples
    --------
    Two bodies that pass 3 m apart halfway through the step:

    >>> float(step_separation([-10.0, 3.0], [10.0, 3.0], [0.0, 0.0], [0.0, 0.0]))
    3.0
    """
    start = np.asarray(first_before, dtype=np.float64) - np.asarray(
        second_before, dtype=np.float64
    )
    end = np.asarray(first_after, dtype=np.float64) - np.asarray(second_after, dtype=np.float64)
    distance, _ = closest_approach(start, end)
    return distance


def path_increment(before: ArrayLike, after: ArrayLike) -> FloatArray:
    """Length of the chord flown over a step [m], ``(..., 2)`` positions to ``(...)``."""
    before_array = np.asarray(before, dtype=np.float64)
    after_array = np.asarray(after, dtype=np.float64)
    result: FloatArray = np.hypot(
        after_array[..., 0] - before_array[..., 0], after_array[..., 1] - before_array[..., 1]
    )
    return result


def extra_path_length(
    path_length: ArrayLike, position: ArrayLike, start: ArrayLike, goal: ArrayLike
) -> FloatArray:
    """The path flown beyond the straight line from start to goal [m].

    The straight distance counted is the progress along the line from ``start`` to where
    the UAV stopped (``position``; none when behind the start), so a UAV that did not
    arrive is charged only for its detour so far.

    Parameters
    ----------
    path_length : array_like, shape (...)
        Length flown [m].
    position, start, goal : array_like, shape (..., 2)
        Where the UAV stopped, started and was going [m].

    Returns
    -------
    ndarray, shape (...)
    """
    start_array = np.asarray(start, dtype=np.float64)
    line = np.asarray(goal, dtype=np.float64) - start_array
    line_length = np.maximum(np.hypot(line[..., 0], line[..., 1]), 1e-12)
    offset = np.asarray(position, dtype=np.float64) - start_array
    along = (offset[..., 0] * line[..., 0] + offset[..., 1] * line[..., 1]) / line_length
    result: FloatArray = np.asarray(path_length, dtype=np.float64) - np.maximum(along, 0.0)
    return result


def reversal_sign(
    bank_command: ArrayLike, deadband: float = DEFAULT_REVERSAL_DEADBAND
) -> FloatArray:
    """+1 or -1 for a bank command beyond ``deadband`` [rad], 0 within it."""
    command = np.asarray(bank_command, dtype=np.float64)
    result: FloatArray = np.sign(command) * (np.abs(command) > deadband)
    return result


def update_reversals(
    last_sign: FloatArray, sign: FloatArray
) -> tuple[NDArray[np.bool_], FloatArray]:
    """One step of the reversal count: where a reversal happened, and the new last sign.

    Parameters
    ----------
    last_sign : ndarray
        The last decided sign (0: none yet).
    sign : ndarray
        This step's sign (:func:`reversal_sign`; 0 keeps the last one).
    """
    decided = sign != 0.0
    reversed_: NDArray[np.bool_] = decided & (last_sign != 0.0) & (sign != last_sign)
    return reversed_, np.where(decided, sign, last_sign)


def count_reversals(bank_command: ArrayLike, deadband: float = DEFAULT_REVERSAL_DEADBAND) -> int:
    """Sign reversals of a sequence of bank commands with a dead band.

    Parameters
    ----------
    bank_command : array_like, shape (T,)
        [rad]
    deadband : float
        Values within ``+-deadband`` keep the last sign [rad].

    Returns
    -------
    int

    Examples
    --------
    >>> count_reversals(np.radians([5.0, 0.2, -0.3, 4.0, -6.0, -7.0, 8.0]))
    2
    """
    signs = reversal_sign(bank_command, deadband)
    decided = signs[signs != 0]
    return int(np.count_nonzero(decided[1:] != decided[:-1]))
