"""Angle helpers: the one place where angles are wrapped."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["wrap_angle"]


def wrap_angle(angle: ArrayLike) -> NDArray[np.float64]:
    """Wrap angles to the half-open interval [-pi, pi).

    Parameters
    ----------
    angle : array_like
        Angles [rad], any shape.

    Returns
    -------
    ndarray
        The same angles, wrapped to [-pi, pi) [rad]. An angle of exactly +pi maps to
        -pi, so a heading error of half a turn is always resolved the same way (a
        clockwise, right-hand turn in the ENU frame; see :mod:`wingfield.guidance`).

    Examples
    --------
    >>> float(wrap_angle(np.pi))
    -3.141592653589793
    >>> float(wrap_angle(3 * np.pi / 2))
    -1.5707963267948966
    """
    wrapped = np.mod(np.asarray(angle, dtype=np.float64) + np.pi, 2.0 * np.pi) - np.pi
    # np.mod can return exactly 2*pi for tiny negative inputs through rounding.
    return np.where(wrapped >= np.pi, wrapped - 2.0 * np.pi, wrapped)
