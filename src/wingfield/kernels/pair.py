"""Compiled scalar building blocks: the Cauchy force of one pair, with and without guidance.

These give :func:`wingfield.fields.cauchy_force` and the pair part of
:meth:`wingfield.guidance.CauchyRepulsion.force` on scalars, so that the batched kernels built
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
from typing import NamedTuple

from wingfield.fields.cauchy import MAJOR_AXIS_OFFSET
from wingfield.kernels.arithmetic import (
    SMALLEST_NORMAL,
    closing_sine,
    finite_or_zero,
    fused_multiply_add,
    kernel,
    multiply_add,
)

__all__ = [
    "PairParameters",
    "cauchy_pair",
    "guided_pair",
    "guided_unit_pair",
    "projected_pair",
    "tie_break_position",
    "unit_pair",
]

#: Beyond this denominator the pair's force is taken as zero (see :func:`unit_pair`).
_FAR = 1e300


class PairParameters(NamedTuple):
    """The constants of a guided pair: the repulsion stage of a law, as scalars.

    ``k_rep0``, ``gamma`` and ``gradient`` (the force form) of the field; ``band``, the
    tie-break band in units of ``b`` (0: off); ``reference_radius`` [m] (0: no scaling);
    ``near_boost``, ``near_reach_squared`` (units of ``b^2``) and ``near_slope``
    (``near_boost / (near_reach_squared - 1)``, 0: no boost).
    """

    k_rep0: float
    gamma: float
    gradient: bool
    band: float
    reference_radius: float
    near_boost: float
    near_reach_squared: float
    near_slope: float


@kernel(inline=True)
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


@kernel(inline=True)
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
    valid = moving & (product >= SMALLEST_NORMAL)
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
    inverse = 1.0 / (denominator if denominator >= SMALLEST_NORMAL else 1.0)
    # sign 2 k_rep (s / D), k_rep = k_rep0 (1 + sin(pi xi / 2)); s / D <= 1
    amplitude = multiply_add(gain, closing_sine(xi, fused), gain, fused) * (stretch * inverse)
    across = m_squared * cross
    force_x = amplitude * ((dot * wx + across * wy) * inverse)
    force_y = amplitude * ((dot * wy - sign * across * wx) * inverse)
    force_x = force_x if keep else 0.0
    force_y = force_y if keep else 0.0
    return force_x, force_y


@kernel(inline=True)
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


@kernel(inline=True)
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


@kernel(inline=True)
def guided_pair(
    px: float,
    py: float,
    vx: float,
    vy: float,
    b: float,
    pair: PairParameters,
    fused: bool = False,
) -> tuple[float, float]:
    """One body's repulsion as :meth:`wingfield.guidance.CauchyRepulsion.force` sees it.

    The head-on tie-break (``pair.band > 0``: a UAV closing inside the band is seen at
    the band's right-hand edge), the near boost (the force times
    ``1 + min(near_boost, max(0, near_slope (near_reach_squared - |rel_pos|^2 / b^2)))``,
    ``near_slope = near_boost / (near_reach_squared - 1)``, 0 for none) and the
    reference-radius scaling (``reference_radius > 0``) are applied as in the numpy
    repulsion. The boost depends on ``|rel_pos|`` only, so the pair stays odd. The pair
    of a body with itself (``rel_pos = rel_vel = 0``) gives exactly zero. ``fused``: see
    :func:`projected_pair`.
    """
    inverse_b = 1.0 / b
    # the near boost, from the distance before the tie-break moves the position
    qx = px * inverse_b
    qy = py * inverse_b
    extra = pair.near_slope * (pair.near_reach_squared - (qx * qx + qy * qy))
    extra = extra if extra > 0.0 else 0.0
    lift = 1.0 + (extra if extra < pair.near_boost else pair.near_boost)
    force_x, force_y = guided_unit_pair(
        qx, qy, vx, vy, pair.band, pair.k_rep0, pair.gamma, pair.gradient, fused
    )
    # selects, not min and max: those (NaN-aware) cost the vector loop about a third
    scale = b / pair.reference_radius if pair.reference_radius > 0.0 else 1.0
    scale = scale if scale > 1.0 else 1.0
    multiplier = inverse_b * scale * lift
    return finite_or_zero(force_x * multiplier), finite_or_zero(force_y * multiplier)


@kernel(inline=True)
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
