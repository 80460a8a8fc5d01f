"""The velocity-adaptive elliptical (Cauchy) repulsive field, eqs. 7-10 of the paper.

For one obstacle with semi-minor axis ``b`` the field lives in a frame whose first axis
points along the relative velocity ``rel_vel = v_uav - v_obs``:

.. code-block:: text

    theta = atan2(rel_vel_y, rel_vel_x)
    X = dx cos(theta) + dy sin(theta)          (dx, dy) = rel_pos = p_uav - p_obs
    Y = dx sin(theta) - dy cos(theta)
    xi = cos(eta) = -(rel_pos . rel_vel) / (|rel_pos| |rel_vel|)      (+1: closing head-on)
    k_rep = k_rep0 (sin(pi xi / 2) + 1),      a = b (1.734 + xi)           (eq. 10)
    U = k_rep / (1 + (X/a)^2 + (Y/b)^2)                                     (eq. 7)
    u = 1 + Gamma ((X/a)^2 + (Y/b)^2)                                       (eq. 9)

and the force takes one of two forms (eq. 8):

``form="gradient"`` (default)
    ``Fx = +2 k u^-2 (X cos/a^2 + Y sin/b^2)``, ``Fy = +2 k u^-2 (X sin/a^2 - Y cos/b^2)``:
    minus the gradient of the Gamma-shifted potential with the gains and the frame held
    fixed. It always points away from the obstacle; with ``Gamma = 1`` it is exactly
    ``-grad U`` of :func:`ellipse_potential`.
``form="paper"``
    eq. 8 exactly as printed: ``Fx = -2 k u^-2 (X cos/a^2 + Y sin/b^2)``,
    ``Fy = -2 k u^-2 (X sin/a^2 + Y cos/b^2)``. Its x term is ``+dU/dx`` and its y term
    flips the sign of the ``Y cos`` part; it is neither a gradient nor equivariant under
    rotation of the scene.

Degenerate geometry is handled on purpose, with finite and deterministic results:

- ``rel_vel = 0`` (an obstacle flying with the UAV): the relative velocity gives no
  direction, so ``xi = 0`` (neutral gains ``k_rep = k_rep0``, ``a = 1.734 b``) and the
  major axis is laid along the line of centres, from the UAV toward the obstacle. The
  gradient-form force then points straight away from the obstacle (the paper form, which
  attracts along the major axis, straight at it).
- ``rel_pos = 0`` (coincident bodies): ``xi = 0`` and the force is zero (its direction
  is undefined); the potential takes its peak value ``k_rep0``.
- both zero: ``theta = 0``, ``xi = 0``, zero force.
- far away, where ``(X/a)^2`` would overflow, the force is zero (it decays as ``r^-3``).

``b`` must be positive and finite; anything else raises ``ValueError``.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from numpy.typing import ArrayLike

from wingfield.geometry import FloatArray, as_vectors, norm, stack

__all__ = [
    "DEFAULT_GAMMA",
    "DEFAULT_K_REP0",
    "FORCE_FORMS",
    "MAJOR_AXIS_OFFSET",
    "adaptive_gains",
    "cauchy_force",
    "cauchy_potential",
    "closing_cosine",
    "ellipse_force",
    "ellipse_potential",
    "relative_velocity_angle",
]

ForceForm = Literal["gradient", "paper"]
#: The names accepted by ``form``.
FORCE_FORMS: tuple[str, ...] = ("gradient", "paper")
#: The paper's amplitude ``k_rep0`` (Tables 1 and 2).
DEFAULT_K_REP0 = 30.0
#: The paper's ``Gamma`` (eq. 9); 1/3 puts the force maximum at distance ``b`` on the minor axis.
DEFAULT_GAMMA = 0.34
#: The constant of ``a = b (1.734 + xi)`` in eq. 10 (close to sqrt(3)).
MAJOR_AXIS_OFFSET = 1.734


def _check_semi_minor_axis(b: ArrayLike) -> FloatArray:
    b_array = np.asarray(b, dtype=np.float64)
    if not np.all(np.isfinite(b_array)) or np.any(b_array <= 0.0):
        raise ValueError(f"b (semi-minor axis) must be positive and finite, got {b!r}")
    return b_array


def _check_form(form: str) -> None:
    if form not in FORCE_FORMS:
        raise ValueError(f"form must be one of {FORCE_FORMS}, got {form!r}")


def relative_velocity_angle(rel_pos: ArrayLike, rel_vel: ArrayLike) -> FloatArray:
    """The inclination ``theta`` of the field's major axis, eq. 7.

    Parameters
    ----------
    rel_pos : array_like, shape (..., 2)
        ``p_uav - p_obs`` [m].
    rel_vel : array_like, shape (..., 2)
        ``v_uav - v_obs`` [m/s].

    Returns
    -------
    ndarray, shape (...)
        ``atan2(rel_vel_y, rel_vel_x)`` [rad]; where ``rel_vel = 0``, the direction from
        the UAV toward the obstacle; where both are zero, 0.
    """
    pos = as_vectors(rel_pos, "rel_pos")
    vel = as_vectors(rel_vel, "rel_vel")
    pos, vel = np.broadcast_arrays(pos, vel)
    moving = norm(vel) > 0.0
    apart = norm(pos) > 0.0
    along_velocity = np.arctan2(vel[..., 1], vel[..., 0])
    toward_obstacle = np.arctan2(-pos[..., 1], -pos[..., 0])
    return np.where(moving, along_velocity, np.where(apart, toward_obstacle, 0.0))


def closing_cosine(rel_pos: ArrayLike, rel_vel: ArrayLike) -> FloatArray:
    """``xi = cos(eta)``, the cosine of the angle between the line of sight and ``rel_vel``.

    ``xi = +1`` when the UAV flies straight at the obstacle, ``-1`` when straight away.

    Parameters
    ----------
    rel_pos : array_like, shape (..., 2)
        ``p_uav - p_obs`` [m].
    rel_vel : array_like, shape (..., 2)
        ``v_uav - v_obs`` [m/s].

    Returns
    -------
    ndarray, shape (...)
        ``-(rel_pos . rel_vel) / (|rel_pos| |rel_vel|)`` in [-1, 1]; 0 where either vector
        is zero.
    """
    pos = as_vectors(rel_pos, "rel_pos")
    vel = as_vectors(rel_vel, "rel_vel")
    pos_length = norm(pos)[..., None]
    vel_length = norm(vel)[..., None]
    with np.errstate(invalid="ignore", divide="ignore"):
        pos_unit = np.where(pos_length > 0.0, pos / pos_length, 0.0)
        vel_unit = np.where(vel_length > 0.0, vel / vel_length, 0.0)
    cosine = -np.sum(pos_unit * vel_unit, axis=-1)
    result: FloatArray = np.clip(cosine, -1.0, 1.0)
    return result


def adaptive_gains(
    xi: ArrayLike, b: ArrayLike, *, k_rep0: float = DEFAULT_K_REP0
) -> tuple[FloatArray, FloatArray]:
    """Amplitude and semi-major axis adapted to the likelihood of collision, eq. 10.

    Parameters
    ----------
    xi : array_like, shape (...)
        ``cos(eta)`` from :func:`closing_cosine`, in [-1, 1].
    b : array_like, broadcastable to (...)
        Semi-minor axis [m], positive.
    k_rep0 : float
        Base amplitude (the paper's 30).

    Returns
    -------
    k_rep : ndarray
        ``k_rep0 (sin(pi xi / 2) + 1)``: from 0 (flying away) to ``2 k_rep0`` (head-on).
    a : ndarray
        ``b (1.734 + xi)`` [m]: the semi-major axis along the relative velocity.

    Examples
    --------
    >>> k_rep, a = adaptive_gains(1.0, 30.0)
    >>> float(k_rep), float(a)
    (60.0, 82.02)
    """
    xi_array = np.clip(np.asarray(xi, dtype=np.float64), -1.0, 1.0)
    b_array = _check_semi_minor_axis(b)
    k_rep = k_rep0 * (np.sin(0.5 * np.pi * xi_array) + 1.0)
    a = b_array * (MAJOR_AXIS_OFFSET + xi_array)
    return k_rep, a


def _ellipse_coordinates(
    rel_pos: FloatArray, theta: ArrayLike
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    cos_theta = np.cos(theta)
    sin_theta = np.sin(theta)
    X = rel_pos[..., 0] * cos_theta + rel_pos[..., 1] * sin_theta
    Y = rel_pos[..., 0] * sin_theta - rel_pos[..., 1] * cos_theta
    return X, Y, cos_theta, sin_theta


def ellipse_potential(
    rel_pos: ArrayLike, theta: ArrayLike, a: ArrayLike, b: ArrayLike, k_rep: ArrayLike
) -> FloatArray:
    """The Cauchy potential of eq. 7 for a given frame and given gains.

    Parameters
    ----------
    rel_pos : array_like, shape (..., 2)
        ``p_uav - p_obs`` [m].
    theta : array_like, shape (...)
        Inclination of the major axis [rad].
    a, b : array_like, shape (...)
        Semi-major axis (along ``theta``) and semi-minor axis [m], positive.
    k_rep : array_like, shape (...)
        Amplitude.

    Returns
    -------
    ndarray, shape (...)
        ``k_rep / (1 + (X/a)^2 + (Y/b)^2)``.
    """
    pos = as_vectors(rel_pos, "rel_pos")
    X, Y, _, _ = _ellipse_coordinates(pos, theta)
    a_array = np.asarray(a, dtype=np.float64)
    b_array = np.asarray(b, dtype=np.float64)
    with np.errstate(over="ignore"):
        q = (X / a_array) ** 2 + (Y / b_array) ** 2
    result: FloatArray = np.asarray(k_rep, dtype=np.float64) / (1.0 + q)
    return result


def ellipse_force(
    rel_pos: ArrayLike,
    theta: ArrayLike,
    a: ArrayLike,
    b: ArrayLike,
    k_rep: ArrayLike,
    *,
    gamma: float = DEFAULT_GAMMA,
    form: ForceForm = "gradient",
) -> FloatArray:
    """The repulsive force of eq. 8 for a given frame and given gains.

    Parameters
    ----------
    rel_pos : array_like, shape (..., 2)
        ``p_uav - p_obs`` [m].
    theta : array_like, shape (...)
        Inclination of the major axis [rad].
    a, b : array_like, shape (...)
        Semi-major and semi-minor axes [m], positive.
    k_rep : array_like, shape (...)
        Amplitude.
    gamma : float
        ``Gamma`` of eq. 9, which shifts where the force peaks.
    form : {"gradient", "paper"}
        Which force; see the module docstring.

    Returns
    -------
    ndarray, shape (..., 2)
        The force on the UAV, in ENU components.
    """
    _check_form(form)
    pos = as_vectors(rel_pos, "rel_pos")
    X, Y, cos_theta, sin_theta = _ellipse_coordinates(pos, theta)
    a_array = np.asarray(a, dtype=np.float64)
    b_array = np.asarray(b, dtype=np.float64)
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        x_scaled = X / a_array
        y_scaled = Y / b_array
        q = x_scaled**2 + y_scaled**2
        u = 1.0 + gamma * q
        amplitude = 2.0 * np.asarray(k_rep, dtype=np.float64) / u
        # X / (a^2 u) and Y / (b^2 u), ordered so that nothing overflows before it shrinks
        along = (x_scaled / u) / a_array
        across = (y_scaled / u) / b_array
        if form == "gradient":
            force_x = amplitude * (along * cos_theta + across * sin_theta)
            force_y = amplitude * (along * sin_theta - across * cos_theta)
        else:
            force_x = -amplitude * (along * cos_theta + across * sin_theta)
            force_y = -amplitude * (along * sin_theta + across * cos_theta)
        force = stack(force_x, force_y)
    # Only far beyond any obstacle can the terms above overflow; the force there is zero.
    return np.where(np.isfinite(force), force, 0.0)


def _adapted_frame(
    rel_pos: ArrayLike, rel_vel: ArrayLike, b: ArrayLike, k_rep0: float
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
    pos = as_vectors(rel_pos, "rel_pos")
    vel = as_vectors(rel_vel, "rel_vel")
    b_array = _check_semi_minor_axis(b)
    theta = relative_velocity_angle(pos, vel)
    xi = closing_cosine(pos, vel)
    k_rep, a = adaptive_gains(xi, b_array, k_rep0=k_rep0)
    return pos, theta, a, b_array, k_rep


def cauchy_potential(
    rel_pos: ArrayLike, rel_vel: ArrayLike, b: ArrayLike, *, k_rep0: float = DEFAULT_K_REP0
) -> FloatArray:
    """The velocity-adaptive Cauchy repulsive potential of one obstacle, eqs. 7 and 10.

    Parameters
    ----------
    rel_pos : array_like, shape (..., 2)
        ``p_uav - p_obs`` [m].
    rel_vel : array_like, shape (..., 2)
        ``v_uav - v_obs`` [m/s].
    b : array_like, broadcastable to (...)
        Semi-minor axis [m], positive: the obstacle's protected radius.
    k_rep0 : float
        Base amplitude (the paper's 30).

    Returns
    -------
    ndarray, shape (...)
        The potential, between 0 and ``2 k_rep0``.

    Examples
    --------
    >>> float(cauchy_potential([0.0, 0.0], [15.0, 0.0], 30.0))
    30.0
    >>> round(float(cauchy_potential([-82.02, 0.0], [15.0, 0.0], 30.0)), 6)
    30.0
    """
    pos, theta, a, b_array, k_rep = _adapted_frame(rel_pos, rel_vel, b, k_rep0)
    return ellipse_potential(pos, theta, a, b_array, k_rep)


def cauchy_force(
    rel_pos: ArrayLike,
    rel_vel: ArrayLike,
    b: ArrayLike,
    *,
    k_rep0: float = DEFAULT_K_REP0,
    gamma: float = DEFAULT_GAMMA,
    form: ForceForm = "gradient",
) -> FloatArray:
    """The velocity-adaptive Cauchy repulsive force of one obstacle, eqs. 7-10.

    Parameters
    ----------
    rel_pos : array_like, shape (..., 2)
        ``p_uav - p_obs`` [m].
    rel_vel : array_like, shape (..., 2)
        ``v_uav - v_obs`` [m/s].
    b : array_like, broadcastable to (...)
        Semi-minor axis [m], positive: the obstacle's protected radius.
    k_rep0 : float
        Base amplitude (the paper's 30).
    gamma : float
        ``Gamma`` of eq. 9 (the paper's 0.34).
    form : {"gradient", "paper"}
        ``"gradient"``: minus the gradient of the Gamma-shifted potential with the gains
        held fixed, pointing away from the obstacle. ``"paper"``: eq. 8 as printed.

    Returns
    -------
    ndarray, shape (..., 2)
        The force on the UAV, ENU components (dimension of ``k_rep0`` per metre).

    Examples
    --------
    A UAV 30 m to the right of a static obstacle, flying north past it, is pushed east:

    >>> cauchy_force([30.0, 0.0], [0.0, 15.0], 30.0).round(4) + 0.0
    array([1.1138, 0.    ])
    """
    pos, theta, a, b_array, k_rep = _adapted_frame(rel_pos, rel_vel, b, k_rep0)
    return ellipse_force(pos, theta, a, b_array, k_rep, gamma=gamma, form=form)
