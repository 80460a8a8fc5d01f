"""Vectors, angles and the geometry of one step, in the local ENU frame.

The one home of what every layer measures with: the array conventions (the trailing axis
is the vector ``(x, y)``, x east and y north, leading axes are batch axes), wrapping
angles, gravity, and the two facts about a step of linear motion that the simulator and
the metrics share: the closest approach within the step and the moment a moving point
first comes within a radius.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "GRAVITY",
    "REVERSAL_TIE",
    "BoolArray",
    "FloatArray",
    "as_vectors",
    "closest_approach",
    "entry_fraction",
    "norm",
    "stack",
    "turn_error",
    "wrap_angle",
]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

#: Standard gravity [m/s^2].
GRAVITY = 9.80665

#: A heading error within this of half a turn is a reversal, resolved as a right turn
#: [rad]: far above the rounding of a course command (about 1e-14 rad), far below any
#: physical heading, so that rounding never chooses the side of a turn.
REVERSAL_TIE = 1e-9


def as_vectors(value: ArrayLike, name: str) -> FloatArray:
    """Return ``value`` as a float64 array whose trailing axis has length 2.

    Every public function of the package that takes vectors reads them through this, so
    NaN or infinity in an input is refused where it enters, never turned into a silent
    zero or carried into a command.

    Raises
    ------
    ValueError
        If the trailing axis is not of length 2, or a component is NaN or infinite
        (naming ``name``, the first such index and its value).

    Examples
    --------
    >>> as_vectors([[0.0, 1.0], [float("nan"), 2.0]], "rel_pos")
    Traceback (most recent call last):
    ...
    ValueError: rel_pos must be finite, got nan at index (1, 0)
    """
    array = np.asarray(value, dtype=np.float64)
    if array.ndim == 0 or array.shape[-1] != 2:
        raise ValueError(f"{name} must have a trailing axis of length 2, got shape {array.shape}")
    if not np.isfinite(array).all():
        where = tuple(int(i) for i in np.argwhere(~np.isfinite(array))[0])
        raise ValueError(f"{name} must be finite, got {array[where]} at index {where}")
    return array


def norm(vectors: FloatArray) -> FloatArray:
    """Euclidean length over the trailing axis, without overflow for large components."""
    return np.hypot(vectors[..., 0], vectors[..., 1])


def stack(x: ArrayLike, y: ArrayLike) -> FloatArray:
    """Stack two arrays of equal (or broadcastable) shape into vectors ``(..., 2)``."""
    return np.stack(np.broadcast_arrays(x, y), axis=-1)


def wrap_angle(angle: ArrayLike) -> FloatArray:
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
        clockwise, right-hand turn in the ENU frame). Angles already in [-pi, pi) come
        back unchanged (pi less one ulp stays a left turn), and those within one turn of
        it are shifted by exactly one turn, as the compiled kernels wrap them, bit for bit.

    Examples
    --------
    >>> float(wrap_angle(np.pi))
    -3.141592653589793
    >>> float(wrap_angle(3 * np.pi / 2))
    -1.5707963267948966
    """
    angle = np.asarray(angle, dtype=np.float64)
    inside = (angle >= -np.pi) & (angle < np.pi)
    if inside.all():
        return angle.copy()
    # angles already in range stay exactly as they are (the modulo below would round
    # them, and turn pi less an ulp into -pi); one turn out, one exact shift
    shifted = np.where(angle > 0.0, angle - 2.0 * np.pi, angle + 2.0 * np.pi)
    wrapped = np.mod(angle + np.pi, 2.0 * np.pi) - np.pi
    # np.mod can return exactly 2*pi for tiny negative inputs through rounding.
    wrapped = np.where(wrapped >= np.pi, wrapped - 2.0 * np.pi, wrapped)
    near = (np.abs(angle) < 3.0 * np.pi) & (shifted >= -np.pi) & (shifted < np.pi)
    wrapped = np.where(near, shifted, wrapped)
    result: FloatArray = np.where(inside, angle, wrapped)
    return result


def turn_error(course_command: ArrayLike, course: ArrayLike) -> FloatArray:
    """The heading error to turn through: the command less the course, wrapped.

    Parameters
    ----------
    course_command, course : array_like
        [rad], broadcastable shapes.

    Returns
    -------
    ndarray
        ``wrap_angle(course_command - course)`` in [-pi, pi) [rad], except that an error
        within :data:`REVERSAL_TIE` of half a turn (on either side) is exactly ``-pi``: a
        command straight behind the UAV is a right turn, however the rounding of the
        command falls. Two UAVs of a symmetric encounter that both reverse then turn the
        same way, and every engine turns them alike.

    Examples
    --------
    >>> float(turn_error(np.pi - 1e-12, 0.0))
    -3.141592653589793
    >>> float(turn_error(0.5, 0.25))
    0.25
    """
    error = wrap_angle(
        np.asarray(course_command, dtype=np.float64) - np.asarray(course, dtype=np.float64)
    )
    result: FloatArray = np.where(np.abs(error) > np.pi - REVERSAL_TIE, -np.pi, error)
    return result


def closest_approach(start: ArrayLike, end: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Closest approach to the origin of points moving linearly from ``start`` to ``end``.

    The separation of two bodies over a step is the closest approach of their relative
    position, both moving linearly between the samples: the definition the simulator's
    arrival, the metrics and the campaigns share.

    Parameters
    ----------
    start, end : array_like, shape (..., 2)
        Relative positions at the two ends of a step [m].

    Returns
    -------
    distance : ndarray, shape (...)
        ``min over s in [0, 1] of |start + s (end - start)|`` [m].
    fraction : ndarray, shape (...)
        The ``s`` where it is reached (0 when the motion is zero).

    Examples
    --------
    >>> d, s = closest_approach([-10.0, 3.0], [10.0, 3.0])
    >>> float(d), float(s)
    (3.0, 0.5)
    """
    begin = np.asarray(start, dtype=np.float64)
    finish = np.asarray(end, dtype=np.float64)
    start_x = begin[..., 0]
    start_y = begin[..., 1]
    motion_x = finish[..., 0] - start_x
    motion_y = finish[..., 1] - start_y
    length_squared = motion_x * motion_x + motion_y * motion_y
    with np.errstate(divide="ignore", invalid="ignore"):
        fraction = np.where(
            length_squared > 0.0,
            -(start_x * motion_x + start_y * motion_y) / length_squared,
            0.0,
        )
    fraction = np.clip(fraction, 0.0, 1.0)
    distance: FloatArray = np.hypot(start_x + fraction * motion_x, start_y + fraction * motion_y)
    return distance, fraction


def entry_fraction(offset: ArrayLike, motion: ArrayLike, radius: ArrayLike) -> FloatArray:
    """First fraction ``s`` of a step at which ``|offset + s motion|`` falls to ``radius``.

    Parameters
    ----------
    offset : array_like, shape (..., 2)
        The point's position relative to the centre at the start of the step [m].
    motion : array_like, shape (..., 2)
        Its displacement over the step [m].
    radius : array_like, shape (...)
        [m]

    Returns
    -------
    ndarray, shape (...)
        In [0, 1]: 0 where the step starts inside the radius; meaningful only where the
        step does come within it (for example the UAVs that arrive at their goal).

    Examples
    --------
    >>> float(entry_fraction([-20.0, 0.0], [20.0, 0.0], 5.0))
    0.75
    """
    begin = np.asarray(offset, dtype=np.float64)
    move = np.asarray(motion, dtype=np.float64)
    reach = np.asarray(radius, dtype=np.float64)
    a = move[..., 0] * move[..., 0] + move[..., 1] * move[..., 1]
    b = begin[..., 0] * move[..., 0] + begin[..., 1] * move[..., 1]
    c = begin[..., 0] * begin[..., 0] + begin[..., 1] * begin[..., 1] - reach**2
    discriminant = np.maximum(b * b - a * c, 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        root = np.where(a > 0.0, (-b - np.sqrt(discriminant)) / a, 0.0)
    result: FloatArray = np.where(c <= 0.0, 0.0, np.clip(root, 0.0, 1.0))
    return result
