"""Compiled scalar arithmetic shared by every kernel, and the kernels' one fastmath policy.

Polynomials that replace library calls where a kernel needs them to vectorise or to be
bit-identical in every compilation (the sine of the field's adaptive gain, the model
step's sine, cosine and tangent), the explicit fused multiply-add, overflow guards,
wrapping, and :data:`FASTMATH`, the flags every kernel of the package is compiled with.

Fast-math: reassociation only (``FASTMATH``), no fused multiply-adds (``contract``): with
them, the code numba compiles in a fresh process and the same code loaded from its
on-disk cache rounded a few bank commands differently (1 ulp, 2 of 1000 UAVs of random
traffic on the third step), and a chaotic crowd then flew another flight on the first run
than on every later one. Without them both agree bit for bit (3500 steps of that crowd).
Where a fused multiply-add pays, it is written out (:func:`fused_multiply_add`). The
reassociation lets the loops over bodies sum in vector lanes; no kernel assumes anything
about NaN, infinities or signed zeros.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, TypeVar, cast

from llvmlite import ir
from numba import njit, types
from numba.core.extending import intrinsic

from wingfield.geometry import REVERSAL_TIE

__all__ = [
    "FASTMATH",
    "LARGEST",
    "SMALLEST_NORMAL",
    "Record",
    "RecordArray",
    "bank_tangent",
    "closing_sine",
    "finite_or_zero",
    "fused_multiply_add",
    "half_pi_sine",
    "kernel",
    "multiply_add",
    "sign",
    "small_sin_cos_sinc",
    "turn_error_scalar",
    "vector_length",
    "wrap_scalar",
]

#: A record of a structured array (a compiled law, autopilot): named fields, read in
#: compiled code as ``record.field``; numpy's type stubs know nothing of its fields.
Record = Any
#: A structured array of records.
RecordArray = Any
#: The fast-math flags of every kernel (see the module docstring).
FASTMATH = frozenset({"reassoc"})


_Function = TypeVar("_Function", bound=Callable[..., Any])


def kernel(*, parallel: bool = False, inline: bool = False) -> Callable[[_Function], _Function]:
    """The decorator of every compiled function of the package: numba's ``njit``, cached
    on disk, with :data:`FASTMATH`; ``inline``: inlined into its callers by numba (the
    helpers of the loops that must vectorise), ``parallel``: with ``prange`` loops."""
    options: dict[str, Any] = {"cache": True, "fastmath": set(FASTMATH)}
    if parallel:
        options["parallel"] = True
    if inline:
        options["inline"] = "always"
    return cast("Callable[[_Function], _Function]", njit(**options))


_TWO_PI = 2.0 * math.pi
LARGEST = 1.7976931348623157e308
SMALLEST_NORMAL = 2.2250738585072014e-308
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


#: Squared lengths between these are safe from underflow and overflow in ``x^2 + y^2``.
_SQUARED_LOW = 1e-300
_SQUARED_HIGH = 1e300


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


@kernel(inline=True)
def multiply_add(a: float, b: float, c: float, fused: bool) -> float:
    """``a * b + c``: rounded once with ``fused`` (:func:`fused_multiply_add`), else
    as the compilation's ``fastmath`` flags allow."""
    return fused_multiply_add(a, b, c) if fused else a * b + c


@kernel(inline=True)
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


@kernel(inline=True)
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


@kernel(inline=True)
def finite_or_zero(value: float) -> float:
    """``value``, or 0 where it overflowed (infinite or NaN): only far beyond any body."""
    return value if abs(value) <= LARGEST else 0.0


@kernel(inline=True)
def wrap_scalar(angle: float) -> float:
    """:func:`wingfield.geometry.wrap_angle` for one angle: to [-pi, pi)."""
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


@kernel(inline=True)
def turn_error_scalar(course_command: float, course: float) -> float:
    """:func:`wingfield.geometry.turn_error` for one UAV [rad], bit for bit."""
    error = wrap_scalar(course_command - course)
    return -math.pi if abs(error) > math.pi - REVERSAL_TIE else error


@kernel(inline=True)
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


@kernel(inline=True)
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


@kernel(inline=True)
def vector_length(x: float, y: float) -> float:
    """``hypot(x, y)``: ``sqrt(x^2 + y^2)`` (an ulp from it) unless that would underflow or
    overflow, where the library's ``hypot`` (several times slower) is called."""
    squared = x * x + y * y
    if _SQUARED_LOW <= squared <= _SQUARED_HIGH:
        return math.sqrt(squared)
    return math.hypot(x, y)


@kernel(inline=True)
def sign(value: float) -> float:
    """``numpy.sign`` of a float (0 at 0)."""
    return 1.0 if value > 0.0 else (-1.0 if value < 0.0 else 0.0)
