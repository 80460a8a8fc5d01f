"""An independent scalar reference for the Cauchy repulsive field (eqs. 7-10).

Written from ``shared/docs/design.md`` ("The guidance law, equation by equation") with
the :mod:`math` module only, one obstacle and one point at a time, so that the
vectorised implementation in :mod:`wingfield.fields.cauchy` can be held against it.
It deliberately imports nothing from ``wingfield`` and nothing from numpy.

Conventions (those documented in the module docstring of ``wingfield.fields.cauchy``):

- ``rel_pos = (dx, dy) = p_uav - p_obs`` [m], ``rel_vel = (vx, vy) = v_uav - v_obs`` [m/s];
- ``rel_vel = 0``: ``xi = 0`` and the major axis points from the UAV toward the obstacle;
- ``rel_pos = 0``: ``xi = 0`` and the force is zero;
- both zero: ``theta = 0``.

>>> potential(-82.02, 0.0, 15.0, 0.0, 30.0)  # doctest: +ELLIPSIS
30.0...
>>> fx, fy = force(30.0, 0.0, 0.0, 15.0, 30.0)
>>> round(fx, 4), round(fy, 4) + 0.0
(1.1138, 0.0)
"""

from __future__ import annotations

import math

K_REP0 = 30.0
GAMMA = 0.34
MAJOR_AXIS_OFFSET = 1.734
FORMS = ("gradient", "paper")


def _is_zero(x: float, y: float) -> bool:
    return x == 0.0 and y == 0.0


def theta(dx: float, dy: float, vx: float, vy: float) -> float:
    """Inclination of the major axis [rad] (eq. 7 and the degenerate conventions)."""
    if not _is_zero(vx, vy):
        return math.atan2(vy, vx)
    if not _is_zero(dx, dy):
        return math.atan2(-dy, -dx)
    return 0.0


def frame_coordinates(dx: float, dy: float, angle: float) -> tuple[float, float]:
    """``(X, Y)``: the relative position in the field frame inclined at ``angle``."""
    c = math.cos(angle)
    s = math.sin(angle)
    return dx * c + dy * s, dx * s - dy * c


def xi(dx: float, dy: float, vx: float, vy: float) -> float:
    """``cos(eta) = -(rel_pos . rel_vel) / (|rel_pos| |rel_vel|)``, 0 if either is zero."""
    if _is_zero(dx, dy) or _is_zero(vx, vy):
        return 0.0
    # The cosine of the angle between the two vectors, from their directions (robust to
    # any magnitude, unlike dividing the dot product by the product of the lengths).
    value = -math.cos(math.atan2(dy, dx) - math.atan2(vy, vx))
    return min(1.0, max(-1.0, value))


def k_rep(xi_value: float, k_rep0: float = K_REP0) -> float:
    """``k_rep0 (sin(pi xi / 2) + 1)`` (eq. 10)."""
    return k_rep0 * (math.sin(math.pi * xi_value / 2.0) + 1.0)


def semi_major_axis(xi_value: float, b: float) -> float:
    """``a = b (1.734 + xi)`` (eq. 10)."""
    return b * (MAJOR_AXIS_OFFSET + xi_value)


def _q(X: float, Y: float, a: float, b: float) -> float:
    return (X / a) ** 2 + (Y / b) ** 2


def potential_in_frame(X: float, Y: float, a: float, b: float, k: float) -> float:
    """``U = k / (1 + (X/a)^2 + (Y/b)^2)`` (eq. 7)."""
    return k / (1.0 + _q(X, Y, a, b))


def u(X: float, Y: float, a: float, b: float, gamma: float = GAMMA) -> float:
    """``u = 1 + Gamma ((X/a)^2 + (Y/b)^2)`` (eq. 9)."""
    return 1.0 + gamma * _q(X, Y, a, b)


def force_in_frame(
    X: float,
    Y: float,
    angle: float,
    a: float,
    b: float,
    k: float,
    *,
    gamma: float = GAMMA,
    form: str = "gradient",
) -> tuple[float, float]:
    """Eq. 8 for a given frame and given gains, as written in design.md."""
    if form not in FORMS:
        raise ValueError(form)
    c = math.cos(angle)
    s = math.sin(angle)
    factor = 2.0 * k / u(X, Y, a, b, gamma) ** 2
    if form == "gradient":
        fx = factor * (X * c / a**2 + Y * s / b**2)
        fy = factor * (X * s / a**2 - Y * c / b**2)
    else:
        fx = -factor * (X * c / a**2 + Y * s / b**2)
        fy = -factor * (X * s / a**2 + Y * c / b**2)
    return fx, fy


def potential(
    dx: float, dy: float, vx: float, vy: float, b: float, k_rep0: float = K_REP0
) -> float:
    """The velocity-adaptive potential of one obstacle (eqs. 7 and 10)."""
    angle = theta(dx, dy, vx, vy)
    xi_value = xi(dx, dy, vx, vy)
    X, Y = frame_coordinates(dx, dy, angle)
    return potential_in_frame(X, Y, semi_major_axis(xi_value, b), b, k_rep(xi_value, k_rep0))


def force(
    dx: float,
    dy: float,
    vx: float,
    vy: float,
    b: float,
    k_rep0: float = K_REP0,
    *,
    gamma: float = GAMMA,
    form: str = "gradient",
) -> tuple[float, float]:
    """The velocity-adaptive force of one obstacle (eqs. 7-10)."""
    if form not in FORMS:
        raise ValueError(form)
    if _is_zero(dx, dy):
        return 0.0, 0.0
    angle = theta(dx, dy, vx, vy)
    xi_value = xi(dx, dy, vx, vy)
    X, Y = frame_coordinates(dx, dy, angle)
    return force_in_frame(
        X,
        Y,
        angle,
        semi_major_axis(xi_value, b),
        b,
        k_rep(xi_value, k_rep0),
        gamma=gamma,
        form=form,
    )


def potential_bound(
    dx: float, dy: float, vx: float, vy: float, b: float, k_rep0: float = K_REP0
) -> float:
    """The potential with ``k_rep`` at its maximum ``2 k_rep0`` (a comparison scale)."""
    angle = theta(dx, dy, vx, vy)
    a = semi_major_axis(xi(dx, dy, vx, vy), b)
    X, Y = frame_coordinates(dx, dy, angle)
    return potential_in_frame(X, Y, a, b, 2.0 * k_rep0)


def force_bound(
    dx: float,
    dy: float,
    vx: float,
    vy: float,
    b: float,
    k_rep0: float = K_REP0,
    *,
    gamma: float = GAMMA,
) -> float:
    """An upper bound on ``|force|`` of either form with ``k_rep`` at its maximum ``2 k_rep0``.

    Used only to scale the absolute floor of comparisons: where ``k_rep`` nearly
    vanishes (flying straight away, ``xi`` near -1), ``1 + sin(pi xi / 2)`` cancels and
    only an absolute error relative to this bound is meaningful.
    """
    angle = theta(dx, dy, vx, vy)
    a = semi_major_axis(xi(dx, dy, vx, vy), b)
    X, Y = frame_coordinates(dx, dy, angle)
    return 4.0 * k_rep0 / u(X, Y, a, b, gamma) ** 2 * (abs(X) / a**2 + abs(Y) / b**2)
