"""The classic repulsive potential of Khatib (1986), the baseline the paper compares against.

``U = 0.5 eta (1/rho - 1/rho0)^2`` for ``rho <= rho0`` and 0 beyond, where ``rho`` is the
distance to the obstacle's centre. The force is ``eta (1/rho - 1/rho0) / rho^2`` along the
line of centres, away from the obstacle. Its contours are circles whatever the motion.

Coincident bodies (``rho = 0``) get a zero force (the direction is undefined); distances
below ``1e-6 rho0`` are taken as ``1e-6 rho0`` so that the potential and force stay finite.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from wingfield.geometry import FloatArray, as_vectors, norm

__all__ = ["khatib_force", "khatib_potential"]

_MIN_DISTANCE_FRACTION = 1e-6


def _distance(
    rel_pos: FloatArray, influence_distance: FloatArray
) -> tuple[FloatArray, FloatArray]:
    distance = norm(rel_pos)
    return distance, np.maximum(distance, _MIN_DISTANCE_FRACTION * influence_distance)


def _check_positive(value: ArrayLike, name: str) -> FloatArray:
    array = np.asarray(value, dtype=np.float64)
    if not np.all(np.isfinite(array)) or np.any(array <= 0.0):
        raise ValueError(f"{name} must be positive and finite, got {value!r}")
    return array


def khatib_potential(
    rel_pos: ArrayLike, influence_distance: ArrayLike, *, gain: ArrayLike
) -> FloatArray:
    """Khatib's repulsive potential.

    Parameters
    ----------
    rel_pos : array_like, shape (..., 2)
        ``p_uav - p_obs`` [m].
    influence_distance : array_like, broadcastable to (...)
        ``rho0`` [m], positive: beyond it the potential is zero.
    gain : array_like, broadcastable to (...)
        ``eta`` [m^2 per unit of force times metre].

    Returns
    -------
    ndarray, shape (...)
    """
    pos = as_vectors(rel_pos, "rel_pos")
    rho0 = _check_positive(influence_distance, "influence_distance")
    _, rho = _distance(pos, rho0)
    excess = np.where(rho <= rho0, 1.0 / rho - 1.0 / rho0, 0.0)
    result: FloatArray = 0.5 * np.asarray(gain, dtype=np.float64) * excess**2
    return result


def khatib_force(
    rel_pos: ArrayLike, influence_distance: ArrayLike, *, gain: ArrayLike
) -> FloatArray:
    """Khatib's repulsive force, ``-grad U``.

    Parameters
    ----------
    rel_pos : array_like, shape (..., 2)
        ``p_uav - p_obs`` [m].
    influence_distance : array_like, broadcastable to (...)
        ``rho0`` [m], positive.
    gain : array_like, broadcastable to (...)
        ``eta``.

    Returns
    -------
    ndarray, shape (..., 2)
        Points away from the obstacle within ``rho0``; zero beyond and at ``rho = 0``.

    Examples
    --------
    >>> khatib_force([10.0, 0.0], 20.0, gain=1000.0)
    array([0.5, 0. ])
    """
    pos = as_vectors(rel_pos, "rel_pos")
    rho0 = _check_positive(influence_distance, "influence_distance")
    distance, rho = _distance(pos, rho0)
    size = np.where(
        rho <= rho0, np.asarray(gain, dtype=np.float64) * (1.0 / rho - 1.0 / rho0) / rho**2, 0.0
    )
    with np.errstate(divide="ignore", invalid="ignore"):
        direction = np.where(distance[..., None] > 0.0, pos / distance[..., None], 0.0)
    result: FloatArray = size[..., None] * direction
    return result
