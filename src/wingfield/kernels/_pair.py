"""Compiled scalar building blocks: the Cauchy force of one pair, with and without guidance.

These mirror :func:`wingfield.fields.cauchy_force` and the pair part of
:func:`wingfield.guidance.repulsive_force` operation for operation, on scalars, so that
the batched kernels built on them agree with the numpy functions to rounding. Three
deliberate differences, all at the level of an ulp or so:

- the frame's trigonometry comes from the relative velocity directly,
  ``cos(theta) = v_x / |v|``, not ``cos(atan2(v_y, v_x))``;
- lengths are ``sqrt(x^2 + y^2)`` rather than ``hypot`` (overflow above 1e154 m gives a
  zero force, as the numpy field does far away);
- ``sin(pi xi / 2)`` is its Taylor polynomial to degree 21 on ``xi`` in [-1, 1]
  (maximum error 2.2e-16, measured against ``numpy.sin``).

The code is written without data-dependent branches (selects only) so that the
compiler can vectorise loops over bodies.
"""

from __future__ import annotations

import math

from numba import njit

from wingfield.fields.cauchy import MAJOR_AXIS_OFFSET

__all__ = ["cauchy_pair", "guided_pair", "half_pi_sine", "wrap_scalar"]

_TWO_PI = 2.0 * math.pi
_LARGEST = 1.7976931348623157e308
# Taylor coefficients of sin(pi x / 2) in odd powers of x: (-1)^n (pi/2)^(2n+1) / (2n+1)!
_S1 = 1.5707963267948966
_S3 = -0.6459640975062462
_S5 = 0.07969262624616703
_S7 = -0.004681754135318687
_S9 = 0.00016044118478735975
_S11 = -3.598843235212084e-06
_S13 = 5.692172921967924e-08
_S15 = -6.688035109811464e-10
_S17 = 6.066935731106192e-12
_S19 = -4.377065467313739e-14
_S21 = 2.571422892860472e-16


@njit(cache=True, inline="always")
def half_pi_sine(x: float) -> float:
    """``sin(pi x / 2)`` for ``x`` in [-1, 1], as a polynomial (error below 3e-16)."""
    x2 = x * x
    poly = _S19 + x2 * _S21
    poly = _S17 + x2 * poly
    poly = _S15 + x2 * poly
    poly = _S13 + x2 * poly
    poly = _S11 + x2 * poly
    poly = _S9 + x2 * poly
    poly = _S7 + x2 * poly
    poly = _S5 + x2 * poly
    poly = _S3 + x2 * poly
    poly = _S1 + x2 * poly
    return x * poly


@njit(cache=True, inline="always")
def _cauchy_core(
    px: float,
    py: float,
    moving: bool,
    velocity_cos: float,
    velocity_sin: float,
    b: float,
    k_rep0: float,
    gamma: float,
    gradient: bool,
) -> tuple[float, float]:
    distance = math.sqrt(px * px + py * py)
    apart = distance > 0.0
    inverse_distance = 1.0 / (distance if apart else 1.0)
    # rel_vel = 0: the major axis along the line of centres, toward the body; both zero: 0
    cos_theta = velocity_cos if moving else (-px * inverse_distance if apart else 1.0)
    sin_theta = velocity_sin if moving else -py * inverse_distance
    X = px * cos_theta + py * sin_theta
    Y = px * sin_theta - py * cos_theta
    xi = min(1.0, max(-1.0, -X * inverse_distance))
    xi = xi if (moving & apart) else 0.0
    k_rep = k_rep0 * (half_pi_sine(xi) + 1.0)
    inverse_a = 1.0 / (b * (MAJOR_AXIS_OFFSET + xi))
    inverse_b = 1.0 / b
    x_scaled = X * inverse_a
    y_scaled = Y * inverse_b
    inverse_u = 1.0 / (1.0 + gamma * (x_scaled * x_scaled + y_scaled * y_scaled))
    amplitude = 2.0 * k_rep * inverse_u
    along = x_scaled * inverse_u * inverse_a
    across = y_scaled * inverse_u * inverse_b
    # gradient: (+, -); paper: (-, +) on the x term and the Y cos term
    sign = 1.0 if gradient else -1.0
    force_x = sign * amplitude * (along * cos_theta + across * sin_theta)
    force_y = sign * amplitude * (along * sin_theta - sign * across * cos_theta)
    # only far beyond any body can the terms above overflow; the force there is zero
    force_x = force_x if abs(force_x) <= _LARGEST else 0.0
    force_y = force_y if abs(force_y) <= _LARGEST else 0.0
    return force_x, force_y


@njit(cache=True, inline="always")
def cauchy_pair(
    px: float,
    py: float,
    vx: float,
    vy: float,
    b: float,
    k_rep0: float,
    gamma: float,
    gradient: bool,
) -> tuple[float, float]:
    """The Cauchy force on a UAV at ``(px, py)`` from a body, relative velocity ``(vx, vy)``.

    Scalar version of :func:`wingfield.fields.cauchy_force`, degenerate cases included
    (``rel_vel = 0``, ``rel_pos = 0``, both, and overflow far away).
    """
    speed = math.sqrt(vx * vx + vy * vy)
    moving = speed > 0.0
    inverse_speed = 1.0 / (speed if moving else 1.0)
    return _cauchy_core(
        px, py, moving, vx * inverse_speed, vy * inverse_speed, b, k_rep0, gamma, gradient
    )


@njit(cache=True, inline="always")
def guided_pair(
    px: float,
    py: float,
    vx: float,
    vy: float,
    b: float,
    k_rep0: float,
    gamma: float,
    gradient: bool,
    band: float,
    reference_radius: float,
) -> tuple[float, float]:
    """One body's repulsion as :func:`wingfield.guidance.repulsive_force` sees it.

    The head-on tie-break (``band > 0``: a UAV closing inside the band is seen at the
    band's right-hand edge) and the reference-radius scaling (``reference_radius > 0``)
    are applied as in the numpy guidance. The pair of a body with itself
    (``rel_pos = rel_vel = 0``) gives exactly zero.
    """
    speed = math.sqrt(vx * vx + vy * vy)
    moving = speed > 0.0
    inverse_speed = 1.0 / (speed if moving else 1.0)
    cos_v = vx * inverse_speed
    sin_v = vy * inverse_speed
    # the tie-break, without branches (band = 0 gives a zero shift); closing (xi > 0)
    # is rel_pos . rel_vel < 0, so no length is needed here
    along = px * cos_v + py * sin_v
    lateral = px * sin_v - py * cos_v
    edge = band * b
    inside = moving & (along < 0.0) & (abs(lateral) < edge)
    shift = edge - lateral if inside else 0.0
    px = px + shift * sin_v
    py = py - shift * cos_v
    force_x, force_y = _cauchy_core(px, py, moving, cos_v, sin_v, b, k_rep0, gamma, gradient)
    scale = max(1.0, b / reference_radius) if reference_radius > 0.0 else 1.0
    return force_x * scale, force_y * scale


@njit(cache=True, inline="always")
def wrap_scalar(angle: float) -> float:
    """:func:`wingfield.angles.wrap_angle` for one angle: to [-pi, pi)."""
    wrapped = (angle + math.pi) % _TWO_PI - math.pi
    if wrapped >= math.pi:
        wrapped -= _TWO_PI
    return wrapped


@njit(cache=True, inline="always")
def small_sin_cos_sinc(x: float) -> tuple[float, float, float]:
    """``sin(x)``, ``cos(x)`` and ``sin(x) / x`` for ``|x| <= 0.5``, as polynomials.

    Taylor series to degree 14-15 (remainder below 3e-17 on that interval).
    """
    x2 = x * x
    sinc = 1.0 + x2 * (
        -1.0 / 6.0
        + x2
        * (
            1.0 / 120.0
            + x2
            * (
                -1.0 / 5040.0
                + x2 * (1.0 / 362880.0 + x2 * (-1.0 / 39916800.0 + x2 * (1.0 / 6227020800.0)))
            )
        )
    )
    cosine = 1.0 + x2 * (
        -0.5
        + x2
        * (
            1.0 / 24.0
            + x2
            * (
                -1.0 / 720.0
                + x2
                * (
                    1.0 / 40320.0
                    + x2
                    * (-1.0 / 3628800.0 + x2 * (1.0 / 479001600.0 + x2 * (-1.0 / 87178291200.0)))
                )
            )
        )
    )
    return x * sinc, cosine, sinc


@njit(cache=True, inline="always")
def bank_tangent(phi: float) -> float:
    """``tan(phi)`` for ``|phi| <= 1.3`` rad, from Taylor polynomials of sin and cos.

    ``sin(phi) = half_pi_sine(phi / (pi / 2))`` (error below 3e-16) and cos to degree 22.
    """
    x2 = phi * phi
    cosine = 1.0
    term = 1.0
    # cos: sum of (-1)^n x^(2n) / (2n)!, n up to 11, in Horner form
    cosine = -1.0 / 1124000727777607680000.0
    cosine = 1.0 / 2432902008176640000.0 + x2 * cosine
    cosine = -1.0 / 6402373705728000.0 + x2 * cosine
    cosine = 1.0 / 20922789888000.0 + x2 * cosine
    cosine = -1.0 / 87178291200.0 + x2 * cosine
    cosine = 1.0 / 479001600.0 + x2 * cosine
    cosine = -1.0 / 3628800.0 + x2 * cosine
    cosine = 1.0 / 40320.0 + x2 * cosine
    cosine = -1.0 / 720.0 + x2 * cosine
    cosine = 1.0 / 24.0 + x2 * cosine
    cosine = -0.5 + x2 * cosine
    cosine = term + x2 * cosine
    return half_pi_sine(phi * (2.0 / math.pi)) / cosine
