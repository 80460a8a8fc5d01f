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
        Angles already in [-pi, pi) come back unchanged (pi less one ulp stays a left
        turn), and those within one turn of it are shifted by exactly one turn, as the
        compiled kernels wrap them, bit for bit.

    Examples
    --------
    >>> float(wrap_angle(np.pi))
    -3.141592653589793
    >>> float(wrap_angle(3 * np.pi / 2))
    -1.5707963267948966
    """
    angle = np.asarray(angle, dtype=np.float64)
    # angles already in range stay exactly as they are (the modulo below would round
    # them, and turn pi less an ulp into -pi); one turn out, one exact shift
    shifted = np.where(angle > 0.0, angle - 2.0 * np.pi, angle + 2.0 * np.pi)
    wrapped = np.mod(angle + np.pi, 2.0 * np.pi) - np.pi
    # np.mod can return exactly 2*pi for tiny negative inputs through rounding.
    wrapped = np.where(wrapped >= np.pi, wrapped - 2.0 * np.pi, wrapped)
    near = (np.abs(angle) < 3.0 * np.pi) & (shifted >= -np.pi) & (shifted < np.pi)
    wrapped = np.where(near, shifted, wrapped)
    result: NDArray[np.float64] = np.where((angle >= -np.pi) & (angle < np.pi), angle, wrapped)
    return result
