"""The cutoff radius beyond which a body's Cauchy force is ignored, derived from the field.

Let ``F(r, alpha)`` be the size of the force of a body of semi-minor axis ``b`` on a UAV
at distance ``r``, where ``alpha`` is the angle between the relative velocity and the
line from the body to the UAV. In the field's frame ``X = r cos(alpha)``,
``Y = r sin(alpha)``, and ``xi = -cos(alpha)``, so the gains ``k_rep`` and ``a`` are
functions of ``alpha`` alone, and

.. code-block:: text

    |F| = 2 k_rep(alpha) sqrt(X^2 / a^4 + Y^2 / b^4) / u^2,
    u = 1 + Gamma (X^2 / a^2 + Y^2 / b^2),   k_rep = k_rep0 (sin(pi xi / 2) + 1),
    a = b (1.734 + xi).

The size does not depend on the relative speed at all, only on its direction (the
major axis adapts to the closing geometry, not to the speed), so the worst case over
every relative velocity of any speed is the maximum over ``alpha`` (plus the case of
zero relative velocity, whose frame lies along the line of centres; it is smaller).
It scales as ``|F|(r; b) = (k_rep0 / b) g(r / b, alpha)``: the ratio of the ignored
force to the body's own peak ``P = max over r, alpha of |F|`` is a function of ``r / b``
and ``Gamma`` only. Far away it decays as ``r^-3`` (the strongest direction is straight
ahead of a closing UAV: ``|F| -> 2 (2 k_rep0) a^2 / (Gamma^2 r^3)``, ``a = 2.734 b``).

The cutoff is ``R = rho(Gamma, tolerance) b + 2 band b``: ``rho`` is the smallest
distance (in units of ``b``) beyond which ``max over alpha of |F| / P <= tolerance``,
found by bisection on a fine grid of ``alpha`` and enlarged by 1 % to cover the grid;
``2 band b`` covers the head-on tie-break, which moves the position the field sees by
less than that. The reference-radius scaling multiplies the force and its peak alike
and leaves the ratio unchanged. With the defaults (``Gamma = 0.34``, tolerance 1e-3)
``rho`` is about 53, so ``R`` is about 1.6 km for ``b = 30 m``.

This bounds the force of each ignored body. Ignored bodies beyond ``R`` add up; their
sum is at most their number times the bound (and in practice far less: they lie in all
directions and decay as ``r^-3``).
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from wingfield.fields.cauchy import DEFAULT_GAMMA, cauchy_force

__all__ = ["DEFAULT_TOLERANCE", "cutoff_radius", "cutoff_scale", "peak_force", "worst_ratio"]

#: Default bound on the ignored force of one body, relative to its peak.
DEFAULT_TOLERANCE = 1e-3
_ANGLES = np.linspace(-math.pi, math.pi, 4097)
_MARGIN = 1.01


def _force_size(distance_over_b: np.ndarray, gamma: float) -> np.ndarray:
    """``|F| b / k_rep0`` on a grid: rows are distances (units of b), columns angles."""
    rho = np.asarray(distance_over_b, dtype=np.float64)[:, None]
    rel_pos = np.stack(np.broadcast_arrays(rho * np.cos(_ANGLES), rho * np.sin(_ANGLES)), axis=-1)
    moving = cauchy_force(rel_pos, [1.0, 0.0], 1.0, k_rep0=1.0, gamma=gamma)
    # zero relative velocity: the frame along the line of centres (one direction suffices)
    still = cauchy_force(rel_pos[:, :1], [0.0, 0.0], 1.0, k_rep0=1.0, gamma=gamma)
    sizes = np.hypot(moving[..., 0], moving[..., 1])
    still_size = np.hypot(still[..., 0], still[..., 1])
    result: np.ndarray = np.maximum(sizes, still_size)
    return result


@lru_cache(maxsize=32)
def peak_force(gamma: float = DEFAULT_GAMMA) -> float:
    """The peak ``max |F| b / k_rep0`` of the Cauchy force over all positions and velocities.

    Found on a grid of distances and angles, then refined around the maximum.

    Examples
    --------
    >>> round(peak_force(), 2)
    1.98
    """
    coarse = np.linspace(0.02, 6.0, 300)
    sizes = _force_size(coarse, gamma).max(axis=1)
    best = coarse[int(np.argmax(sizes))]
    fine = np.linspace(max(1e-3, best - 0.02), best + 0.02, 201)
    return float(_force_size(fine, gamma).max())


def worst_ratio(distance_over_b: float, gamma: float = DEFAULT_GAMMA) -> float:
    """``max over directions of |F| / peak`` at ``distance_over_b`` (units of ``b``)."""
    size = _force_size(np.array([distance_over_b]), gamma).max()
    return float(size / peak_force(gamma))


@lru_cache(maxsize=64)
def cutoff_scale(tolerance: float = DEFAULT_TOLERANCE, gamma: float = DEFAULT_GAMMA) -> float:
    """``rho``: beyond ``rho b`` every body's force is at most ``tolerance`` of its peak.

    Examples
    --------
    >>> 50.0 < cutoff_scale() < 56.0
    True
    """
    if not (0.0 < tolerance < 1.0):
        raise ValueError(f"cutoff tolerance must lie in (0, 1), got {tolerance!r}")
    if not (math.isfinite(gamma) and gamma > 0.0):
        raise ValueError(f"gamma must be positive and finite, got {gamma!r}")
    # beyond the peak the worst-case size falls monotonically (as r^-3 far away)
    low, high = 3.0, 6.0
    while worst_ratio(high, gamma) > tolerance:
        low, high = high, 2.0 * high
    for _ in range(60):
        middle = 0.5 * (low + high)
        if worst_ratio(middle, gamma) > tolerance:
            low = middle
        else:
            high = middle
    return _MARGIN * high


def cutoff_radius(
    b: float,
    *,
    tolerance: float = DEFAULT_TOLERANCE,
    gamma: float = DEFAULT_GAMMA,
    tie_break_band: float = 0.0,
) -> float:
    """Distance [m] beyond which a body of semi-minor axis ``b`` may be ignored.

    Parameters
    ----------
    b : float
        The body's protected radius [m], positive.
    tolerance : float
        Bound on its ignored force relative to its own peak force (default 1e-3).
    gamma : float
        ``Gamma`` of the field.
    tie_break_band : float
        The guidance's head-on band (units of ``b``); it widens the cutoff by
        ``2 band b``.

    Returns
    -------
    float
        ``cutoff_scale(tolerance, gamma) b + 2 tie_break_band b``.

    Examples
    --------
    >>> 1500.0 < cutoff_radius(30.0) < 1700.0
    True
    """
    if not (math.isfinite(b) and b > 0.0):
        raise ValueError(f"b (semi-minor axis) must be positive and finite, got {b!r}")
    return cutoff_scale(float(tolerance), float(gamma)) * b + 2.0 * tie_break_band * b
