"""Path-following vector fields of Nelson et al. (2007), in the ENU frame.

Courses are measured from +x (east), counter-clockwise, in radians.

- Straight line: ``chi_c = chi_q - chi_inf (2/pi) atan(k_path e)``, where ``e`` is the
  cross-track error, positive to the left of the line.
- Orbit: ``chi_c = phi + lambda (pi/2 + atan(k_orbit (d - rho) / rho))``, where ``phi`` is
  the bearing of the UAV from the centre, ``d`` its distance and ``lambda = +1`` for a
  counter-clockwise orbit, ``-1`` for a clockwise one.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from wingfield.geometry import FloatArray, as_vectors, norm, wrap_angle

__all__ = [
    "DEFAULT_COURSE_AT_INFINITY",
    "DEFAULT_K_ORBIT",
    "DEFAULT_K_PATH",
    "cross_track_error",
    "orbit_course",
    "straight_line_course",
]

#: ``chi_inf``, the approach angle far from the line [rad] (55 degrees).
DEFAULT_COURSE_AT_INFINITY = float(np.deg2rad(55.0))
#: ``k_path`` [1/m].
DEFAULT_K_PATH = 0.02
#: ``k_orbit``.
DEFAULT_K_ORBIT = 2.0


def cross_track_error(
    position: ArrayLike, line_origin: ArrayLike, line_course: ArrayLike
) -> FloatArray:
    """Signed distance from a line, positive to the left of its direction.

    Parameters
    ----------
    position, line_origin : array_like, shape (..., 2)
        ENU positions [m].
    line_course : array_like, shape (...)
        Direction of the line [rad].

    Returns
    -------
    ndarray, shape (...)
        [m]

    Examples
    --------
    >>> float(cross_track_error([5.0, 2.0], [0.0, 0.0], 0.0))
    2.0
    """
    offset = as_vectors(position, "position") - as_vectors(line_origin, "line_origin")
    result: FloatArray = (
        np.cos(line_course) * offset[..., 1] - np.sin(line_course) * offset[..., 0]
    )
    return result


def straight_line_course(
    position: ArrayLike,
    line_origin: ArrayLike,
    line_course: ArrayLike,
    *,
    course_at_infinity: float = DEFAULT_COURSE_AT_INFINITY,
    k_path: float = DEFAULT_K_PATH,
) -> FloatArray:
    """Course command that converges onto a straight line and follows it.

    Parameters
    ----------
    position, line_origin : array_like, shape (..., 2)
        ENU positions [m].
    line_course : array_like, shape (...)
        Direction of the line [rad].
    course_at_infinity : float
        ``chi_inf`` in (0, pi/2] [rad].
    k_path : float
        How sharply the field bends toward the line [1/m].

    Returns
    -------
    ndarray, shape (...)
        Course command in [-pi, pi) [rad].

    Examples
    --------
    >>> float(straight_line_course([0.0, 0.0], [0.0, 0.0], 0.0))
    0.0
    >>> round(float(np.rad2deg(straight_line_course([0.0, 1e6], [0.0, 0.0], 0.0))), 3)
    -55.0
    """
    error = cross_track_error(position, line_origin, line_course)
    course = np.asarray(line_course, dtype=np.float64)
    return wrap_angle(course - course_at_infinity * (2.0 / np.pi) * np.arctan(k_path * error))


def orbit_course(
    position: ArrayLike,
    centre: ArrayLike,
    radius: ArrayLike,
    *,
    direction: ArrayLike = 1.0,
    k_orbit: float = DEFAULT_K_ORBIT,
) -> FloatArray:
    """Course command that converges onto a circular orbit and follows it.

    Parameters
    ----------
    position, centre : array_like, shape (..., 2)
        ENU positions [m].
    radius : array_like, shape (...)
        Orbit radius ``rho`` [m], positive.
    direction : array_like, shape (...)
        +1 counter-clockwise, -1 clockwise.
    k_orbit : float
        Convergence gain.

    Returns
    -------
    ndarray, shape (...)
        Course command in [-pi, pi) [rad]. At the centre itself the bearing is taken as 0.

    Examples
    --------
    On a counter-clockwise orbit, a UAV east of the centre flies north:

    >>> round(float(np.rad2deg(orbit_course([100.0, 0.0], [0.0, 0.0], 100.0))), 6)
    90.0
    """
    offset = as_vectors(position, "position") - as_vectors(centre, "centre")
    distance = norm(offset)
    bearing = np.where(distance > 0.0, np.arctan2(offset[..., 1], offset[..., 0]), 0.0)
    rho = np.asarray(radius, dtype=np.float64)
    turn = 0.5 * np.pi + np.arctan(k_orbit * (distance - rho) / rho)
    return wrap_angle(bearing + np.asarray(direction, dtype=np.float64) * turn)
