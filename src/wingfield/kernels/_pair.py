"""Compiled scalar building blocks: the Cauchy force of one pair, with and without guidance.

These give :func:`wingfield.fields.cauchy_force` and the pair part of
:func:`wingfield.guidance.repulsive_force` on scalars, so that the batched kernels built
on them agree with the numpy functions to rounding (about 1e-14 of the force). The formulas
are the same; the arithmetic is rearranged for speed (:func:`unit_pair`):

- no frame is built: ``X`` and ``Y`` enter only through ``rel_pos . rel_vel`` and
  ``rel_pos x rel_vel``, so a pair costs one square root and two divisions (the frame's
  ``cos(theta) = v_x / |v|``, ``1 / |rel_pos|``, ``1 / a``, ``1 / b`` and ``1 / u``
  cost two and five);
- positions are taken in units of ``b`` (the field is scale-free), so ``1 / b`` is one
  factor that batched kernels compute once per body;
- ``sin(pi xi / 2)`` is a minimax polynomial of degree 15 (:func:`closing_sine`,
  maximum error 4.4e-16 measured against ``numpy.sin``);
- far away (the field's denominator above 1e300, ``|rel_pos| |rel_vel|`` above about
  ``1e150 b``) the force is exactly zero, as the numpy field's overflow gives; below,
  :func:`unit_pair` is finite without any test, so a loop can sum it without a select.

The code is written without data-dependent branches (selects only) so that the
compiler can vectorise loops over bodies.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import cast

from llvmlite import ir
from numba import njit, types
from numba.core.extending import intrinsic

from wingfield.fields.cauchy import MAJOR_AXIS_OFFSET

__all__ = [
    "cauchy_pair",
    "closing_sine",
    "finite_or_zero",
    "fused_multiply_add",
    "guided_pair",
    "guided_unit_pair",
    "half_pi_sine",
    "multiply_add",
    "projected_pair",
    "tie_break_position",
    "unit_pair",
    "wrap_scalar",
]

_TWO_PI = 2.0 * math.pi
_LARGEST = 1.7976931348623157e308
_SMALLEST_NORMAL = 2.2250738585072014e-308
#: Beyond this denominator the pair's force is taken as zero (see :func:`unit_pair`).
_FAR = 1e300
# sin(pi x / 2) ~ x (C1 + C3 x^2 + ... + C15 x^14): minimax on [-1, 1] (Remez's
# exchange in 40-digit arithmetic: error 1.8e-16; in float64, 4.4e-16 against numpy.sin)
_C1 = 1.5707963267948937
_C3 = -0.6459640975061229
_C5 = 0.07969262624460043
_C7 = -0.004681754126291477
_C9 = 0.00016044115696306867
_C11 = -3.598794214451225e-06
_C13 = 5.687218760673206e-08
_C15 = -6.420160005738441e-10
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


def _fused_multiply_add_typing(typing_context, a, b, c):  # type: ignore[no-untyped-def]
    signature = types.float64(types.float64, types.float64, types.float64)

    def generate(context, builder, signature, arguments):  # type: ignore[no-untyped-def]
        double = ir.DoubleType()
        function_type = ir.FunctionType(double, [double, double, double])
        function = builder.module.declare_intrinsic("llvm.fma", [double], function_type)
        return builder.call(function, arguments)

    return signature, generate


#: ``fused_multiply_add(a, b, c)``: ``a * b + c`` rounded once, LLVM's ``fma`` intrinsic
#: (an instruction on x86-64 with FMA3, a correctly rounded library call elsewhere), in
#: every compilation alike; callable in compiled code only. Written out where the
#: compiler must not decide: its contraction of ``a * b + c`` (``fastmath``
#: ``contract``) differs between a fresh compilation and parallel code loaded from
#: numba's cache.
fused_multiply_add = cast(
    "Callable[[float, float, float], float]", intrinsic(_fused_multiply_add_typing)
)


@njit(cache=True, inline="always")
def multiply_add(a: float, b: float, c: float, fused: bool) -> float:
    """``a * b + c``: rounded once with ``fused`` (:func:`fused_multiply_add`), else
    as the compilation's ``fastmath`` flags allow."""
    return fused_multiply_add(a, b, c) if fused else a * b + c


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
def closing_sine(xi: float, fused: bool = False) -> float:
    """``sin(pi xi / 2)`` for ``xi`` in [-1, 1], a minimax polynomial of degree 15.

    Maximum error 4.4e-16 on [-1, 1] (measured against ``numpy.sin`` on 2e6 points; the
    polynomial itself is within 1.8e-16 of the sine). Two terms shorter than the Taylor
    polynomial of :func:`half_pi_sine` for the same accuracy. With ``fused``, each
    Horner step is one fused multiply-add (:func:`multiply_add`): half the latency.
    """
    x2 = xi * xi
    poly = multiply_add(x2, _C15, _C13, fused)
    poly = multiply_add(x2, poly, _C11, fused)
    poly = multiply_add(x2, poly, _C9, fused)
    poly = multiply_add(x2, poly, _C7, fused)
    poly = multiply_add(x2, poly, _C5, fused)
    poly = multiply_add(x2, poly, _C3, fused)
    poly = multiply_add(x2, poly, _C1, fused)
    return xi * poly


@njit(cache=True, inline="always")
def finite_or_zero(value: float) -> float:
    """``value``, or 0 where it overflowed (infinite or NaN): only far beyond any body."""
    return value if abs(value) <= _LARGEST else 0.0


@njit(cache=True, inline="always")
def unit_pair(
    qx: float, qy: float, ux: float, uy: float, k_rep0: float, gamma: float, gradient: bool
) -> tuple[float, float]:
    """``b`` times the Cauchy force, for the relative position ``q = rel_pos / b``.

    ``(ux, uy)`` is any vector along the relative velocity (the relative velocity
    itself, or its unit vector); ``(0, 0)`` means ``rel_vel = 0``. The force of a body of
    semi-minor axis ``b`` is the result times ``1 / b`` (the field is scale-free:
    ``F(p, v, b) = F(p / b, v, 1) / b``), which the caller applies.

    No frame is built: with ``dot = q . u`` and ``cross = q_x u_y - q_y u_x`` (``X`` and
    ``Y`` times ``|u|``), ``m = 1.734 + xi`` and ``s = m^2 |u|^2`` (``(a / b)^2 |u|^2``),

    .. code-block:: text

        xi = -dot / sqrt(|q|^2 |u|^2)
        u_field = 1 + Gamma q2 = D / s,        D = s + Gamma (dot^2 + m^2 cross^2)
        F b = 2 k_rep (s / D) (dot u_x + m^2 cross u_y,  dot u_y - m^2 cross u_x) / D

    (the gradient form; the paper form negates both and the sign of the ``cross u_x``
    term). One square root and two divisions, against two and six with the frame.
    Degenerate cases as :func:`wingfield.fields.cauchy_force`: ``rel_vel = 0`` lays the
    major axis along the line of centres toward the body (``u = -q``) with ``xi = 0``;
    ``rel_pos = 0`` gives exactly 0. Where ``|q|^2 |u|^2`` is below 2.2e-308 (not a
    normal float), ``xi`` is taken as 0: the force there is below ``1e-150 / b``, unless
    ``|u|`` itself is below 1e-150 m/s.

    Overflow: where ``D`` exceeds 1e300 (``|rel_pos| |u|`` above about ``1e150 b``, far
    beyond any body, or ``|u|`` above 1e150) the result is exactly 0. Below that, with
    ``Gamma >= 1e-10``, every term is finite (``s / D <= 1`` and the bracket over ``D`` is
    at most ``17 / sqrt(Gamma)``), so the result is finite and at most
    ``4 |k_rep0| 17 / sqrt(Gamma)``; only the caller's factor ``1 / b`` can still
    overflow (``b`` below about 1e-300 m).
    """
    speed_squared = ux * ux + uy * uy
    moving = speed_squared > 0.0
    # rel_vel = 0: the major axis along the line of centres, toward the body
    wx = ux if moving else -qx
    wy = uy if moving else -qy
    distance_squared = qx * qx + qy * qy
    length_squared = speed_squared if moving else distance_squared
    dot = qx * wx + qy * wy
    cross = qx * wy - qy * wx
    product = distance_squared * length_squared
    return projected_pair(
        dot, cross, wx, wy, length_squared, product, moving, k_rep0, gamma, gradient
    )


@njit(cache=True, inline="always")
def projected_pair(
    dot: float,
    cross: float,
    wx: float,
    wy: float,
    length_squared: float,
    product: float,
    moving: bool,
    k_rep0: float,
    gamma: float,
    gradient: bool,
    fused: bool = False,
) -> tuple[float, float]:
    """:func:`unit_pair` from its projections: ``dot = q . w``, ``cross = q_x w_y - q_y w_x``,
    ``length_squared = |w|^2`` and ``product = |q|^2 |w|^2``, with ``w`` along the relative
    velocity (``-q`` where it is zero: ``moving`` false).

    With ``fused`` the chain from ``xi`` to the force is shortened for loops that wait on
    it: the sine in fused multiply-adds, and ``D = m^2 (|w|^2 + Gamma cross^2) + Gamma
    dot^2`` (one multiply-add after ``m^2``). Equal to the plain form to rounding.
    """
    valid = moving & (product >= _SMALLEST_NORMAL)
    # |dot| <= sqrt(product) (Cauchy-Schwarz): |xi| exceeds 1 by rounding at most
    xi = -dot / math.sqrt(product if valid else 1.0) if valid else 0.0
    # gradient: (+, -); paper: (-, +) on the x term and the cross u_x term
    sign = 1.0 if gradient else -1.0
    gain = 2.0 * sign * k_rep0
    m = MAJOR_AXIS_OFFSET + xi
    m_squared = m * m
    stretch = m_squared * length_squared
    if fused:
        denominator = fused_multiply_add(
            m_squared, length_squared + gamma * (cross * cross), gamma * (dot * dot)
        )
    else:
        denominator = stretch + gamma * (dot * dot + m_squared * (cross * cross))
    keep = denominator <= _FAR
    # both zero: stretch = 0 and dot = cross = 0, so the force is exactly 0
    inverse = 1.0 / (denominator if denominator >= _SMALLEST_NORMAL else 1.0)
    # sign 2 k_rep (s / D), k_rep = k_rep0 (1 + sin(pi xi / 2)); s / D <= 1
    amplitude = multiply_add(gain, closing_sine(xi, fused), gain, fused) * (stretch * inverse)
    across = m_squared * cross
    force_x = amplitude * ((dot * wx + across * wy) * inverse)
    force_y = amplitude * ((dot * wy - sign * across * wx) * inverse)
    force_x = force_x if keep else 0.0
    force_y = force_y if keep else 0.0
    return force_x, force_y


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
    inverse_b = 1.0 / b
    force_x, force_y = unit_pair(
        px * inverse_b,
        py * inverse_b,
        velocity_cos if moving else 0.0,
        velocity_sin if moving else 0.0,
        k_rep0,
        gamma,
        gradient,
    )
    return finite_or_zero(force_x * inverse_b), finite_or_zero(force_y * inverse_b)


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
    inverse_b = 1.0 / b
    force_x, force_y = unit_pair(px * inverse_b, py * inverse_b, vx, vy, k_rep0, gamma, gradient)
    return finite_or_zero(force_x * inverse_b), finite_or_zero(force_y * inverse_b)


@njit(cache=True, inline="always")
def tie_break_position(
    px: float, py: float, vx: float, vy: float, edge: float
) -> tuple[float, float]:
    """The position the head-on tie-break lets the field see, ``edge = band b`` [m].

    A UAV closing (``rel_pos . rel_vel < 0``) with its lateral offset from the relative
    velocity's line inside ``(-edge, edge)`` is seen at the band's right-hand edge;
    anything else (``edge = 0`` included) is returned unchanged. Without branches.
    """
    speed_squared = vx * vx + vy * vy
    moving = speed_squared > 0.0
    inverse_speed = 1.0 / math.sqrt(speed_squared if moving else 1.0)
    cos_v = vx * inverse_speed
    sin_v = vy * inverse_speed
    # closing (xi > 0) is rel_pos . rel_vel < 0, so no length is needed here
    along = px * cos_v + py * sin_v
    lateral = px * sin_v - py * cos_v
    inside = moving & (along < 0.0) & (abs(lateral) < edge)
    shift = edge - lateral if inside else 0.0
    return px + shift * sin_v, py - shift * cos_v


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
    near_boost: float,
    near_reach_squared: float,
    near_slope: float,
    fused: bool = False,
) -> tuple[float, float]:
    """One body's repulsion as :func:`wingfield.guidance.repulsive_force` sees it.

    The head-on tie-break (``band > 0``: a UAV closing inside the band is seen at the
    band's right-hand edge), the near boost (the force times
    ``1 + min(near_boost, max(0, near_slope (near_reach_squared - |rel_pos|^2 / b^2)))``,
    ``near_slope = near_boost / (near_reach_squared - 1)``, 0 for none) and the
    reference-radius scaling (``reference_radius > 0``) are applied as in the numpy
    guidance. The boost depends on ``|rel_pos|`` only, so the pair stays odd. The pair
    of a body with itself (``rel_pos = rel_vel = 0``) gives exactly zero. ``fused``: see
    :func:`projected_pair`.
    """
    inverse_b = 1.0 / b
    # the near boost, from the distance before the tie-break moves the position
    qx = px * inverse_b
    qy = py * inverse_b
    extra = near_slope * (near_reach_squared - (qx * qx + qy * qy))
    extra = extra if extra > 0.0 else 0.0
    lift = 1.0 + (extra if extra < near_boost else near_boost)
    force_x, force_y = guided_unit_pair(qx, qy, vx, vy, band, k_rep0, gamma, gradient, fused)
    # selects, not min and max: those (NaN-aware) cost the vector loop about a third
    scale = b / reference_radius if reference_radius > 0.0 else 1.0
    scale = scale if scale > 1.0 else 1.0
    multiplier = inverse_b * scale * lift
    return finite_or_zero(force_x * multiplier), finite_or_zero(force_y * multiplier)


@njit(cache=True, inline="always")
def guided_unit_pair(
    qx: float,
    qy: float,
    vx: float,
    vy: float,
    band: float,
    k_rep0: float,
    gamma: float,
    gradient: bool,
    fused: bool = False,
) -> tuple[float, float]:
    """:func:`unit_pair` with the head-on tie-break, at ``q = rel_pos / b``.

    The tie-break moves a closing UAV whose lateral offset lies inside the band to the
    band's right-hand edge, perpendicular to the relative velocity: ``q . v`` stays, and
    ``q_x v_y - q_y v_x`` (the lateral offset times ``|v|``) becomes ``band |v|``; the
    field needs nothing else (``|q'|^2 |v|^2 = dot^2 + cross^2``). So the tie-break costs
    one square root and no division, where shifting the position costs one of each
    (:func:`tie_break_position`, equal to rounding). ``band = 0`` is the plain field.
    """
    speed_squared = vx * vx + vy * vy
    moving = speed_squared > 0.0
    wx = vx if moving else -qx
    wy = vy if moving else -qy
    dot = qx * wx + qy * wy
    cross = qx * wy - qy * wx
    # the squared cross product at the band's edge
    edge_squared = band * band * speed_squared
    inside = moving & (dot < 0.0) & (cross * cross < edge_squared)
    # moving: |q'|^2 |v|^2 = dot^2 + cross^2; still: w = -q, so this is |q|^4 as well
    # (fused: from the squares, so that the square root stays off the path to xi)
    squares = dot * dot + (edge_squared if inside else cross * cross)
    cross = band * math.sqrt(speed_squared) if inside else cross
    length_squared = speed_squared if moving else qx * qx + qy * qy
    product = squares if fused else dot * dot + cross * cross
    return projected_pair(
        dot, cross, wx, wy, length_squared, product, moving, k_rep0, gamma, gradient, fused
    )


@njit(cache=True, inline="always")
def wrap_scalar(angle: float) -> float:
    """:func:`wingfield.angles.wrap_angle` for one angle: to [-pi, pi)."""
    # most angles are already wrapped or one turn out: skip the (slow) modulo for them
    if -math.pi <= angle < math.pi:
        return angle
    if -3.0 * math.pi <= angle < 3.0 * math.pi:
        shifted = angle - _TWO_PI if angle > 0.0 else angle + _TWO_PI
        if -math.pi <= shifted < math.pi:
            return shifted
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
