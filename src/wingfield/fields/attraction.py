"""Attraction toward a point, eqs. 4-5 of the paper (with the sign fixed).

The paper prints the gradient ``+2 k_att (p - p_wp)`` as the force, which points away
from the goal; the pull is its negative. Its size grows with the distance to the goal:
with the printed ``k_att = 0.008`` it is about 16 at 1 km, an order of magnitude above
the strongest Cauchy repulsion, so the literal pull flies straight through obstacles far
from the goal. :func:`bounded_attraction` caps it.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from wingfield.geometry import FloatArray, as_vectors, norm

__all__ = [
    "DEFAULT_K_ATT",
    "DEFAULT_MAX_ATTRACTION",
    "bounded_attraction",
    "linear_attraction",
    "linear_attraction_potential",
]

#: The paper's attraction gain (Tables 1 and 2) [1/m].
DEFAULT_K_ATT = 0.008
#: The cap of :func:`bounded_attraction`.
DEFAULT_MAX_ATTRACTION = 1.0


def linear_attraction_potential(
    position: ArrayLike, goal: ArrayLike, *, k_att: float = DEFAULT_K_ATT
) -> FloatArray:
    """``U_att = k_att |p - p_goal|^2``, eq. 4.

    Parameters
    ----------
    position, goal : array_like, shape (..., 2)
        ENU positions [m].
    k_att : float
        Gain.

    Returns
    -------
    ndarray, shape (...)
    """
    offset = as_vectors(position, "position") - as_vectors(goal, "goal")
    result: FloatArray = k_att * np.sum(offset * offset, axis=-1)
    return result


def linear_attraction(
    position: ArrayLike, goal: ArrayLike, *, k_att: float = DEFAULT_K_ATT
) -> FloatArray:
    """The literal linear pull of eq. 5 with the sign fixed: ``-2 k_att (p - p_goal)``.

    Parameters
    ----------
    position, goal : array_like, shape (..., 2)
        ENU positions [m].
    k_att : float
        Gain.

    Returns
    -------
    ndarray, shape (..., 2)
        The force toward the goal; its size grows linearly with the distance.

    Examples
    --------
    >>> linear_attraction([0.0, 0.0], [800.0, 800.0])
    array([12.8, 12.8])
    """
    toward_goal = as_vectors(goal, "goal") - as_vectors(position, "position")
    return 2.0 * k_att * toward_goal


def bounded_attraction(
    position: ArrayLike,
    goal: ArrayLike,
    *,
    k_att: float = DEFAULT_K_ATT,
    max_force: float = DEFAULT_MAX_ATTRACTION,
) -> FloatArray:
    """The linear pull of eq. 5, capped in size at ``max_force``.

    Far from the goal this is ``max_force`` times the unit vector toward the goal; within
    ``max_force / (2 k_att)`` of it, the linear pull. At the goal itself it is zero.

    Parameters
    ----------
    position, goal : array_like, shape (..., 2)
        ENU positions [m].
    k_att : float
        Gain of the linear part.
    max_force : float
        The cap, positive.

    Returns
    -------
    ndarray, shape (..., 2)

    Examples
    --------
    >>> bounded_attraction([0.0, 0.0], [800.0, 0.0])
    array([1., 0.])
    """
    pull = linear_attraction(position, goal, k_att=k_att)
    size = norm(pull)[..., None]
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        scale = np.where(size > max_force, max_force / size, 1.0)
    return pull * scale
