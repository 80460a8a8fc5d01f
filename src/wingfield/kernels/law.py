"""The compiled twin of the potential-field laws (:mod:`wingfield.guidance.potential_field`).

A law is compiled into one record per UAV (:data:`LAW`, named fields of a numpy
structured array) by :func:`law_record`, which refuses the laws that have no compiled twin
(:class:`UnsupportedError`): the ``"cauchy"`` and ``"none"`` laws with the bounded or
linear attraction and elliptic contours are compiled; Khatib's field, the path attraction,
circular contours and every other law are flown by the numpy engine.

The functions here give, for one UAV, what the numpy law gives: the attraction, the
repulsion of a range of bodies of a snapshot (:class:`Bodies`) and of a run's obstacles,
and from the net force the course command, its authority and the new memory
(:func:`guidance_command`). They agree with the numpy law to rounding (tested).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from wingfield.geometry import FloatArray
from wingfield.guidance.attraction import Attraction
from wingfield.guidance.potential_field import PotentialFieldLaw
from wingfield.guidance.protocol import GuidanceLaw
from wingfield.guidance.repulsion import CauchyRepulsion, NoRepulsion
from wingfield.kernels.arithmetic import Record, RecordArray, kernel, vector_length
from wingfield.kernels.pair import PairParameters, guided_pair

__all__ = [
    "LAW",
    "Bodies",
    "Motion",
    "Obstacles",
    "UnsupportedError",
    "attraction_force",
    "guidance_command",
    "law_record",
    "law_records",
    "obstacle_repulsion",
    "pair_parameters",
    "repulsion_range",
]

#: The compiled law of one UAV (see :func:`law_record` for the meaning of each field).
LAW = np.dtype(
    [
        ("linear", np.bool_),
        ("k_att", np.float64),
        ("max_attraction", np.float64),
        ("repel", np.bool_),
        ("k_rep0", np.float64),
        ("gamma", np.float64),
        ("gradient", np.bool_),
        ("band", np.float64),
        ("reference_radius", np.float64),
        ("near_boost", np.float64),
        ("near_reach_squared", np.float64),
        ("near_slope", np.float64),
        ("force_confidence", np.float64),
        ("direction_weight", np.float64),
        ("steady_direction", np.float64),
    ],
    align=True,
)


class UnsupportedError(ValueError):
    """A law, vehicle or world that the compiled engine does not fly (says why)."""


class Motion(NamedTuple):
    """Where one body is and how it moves: ``x``, ``y`` [m], ``vx``, ``vy`` [m/s]."""

    x: float
    y: float
    vx: float
    vy: float


class Bodies(NamedTuple):
    """A snapshot of bodies, one array per quantity (slots in the snapshot's order).

    ``x``, ``y`` [m], ``vx``, ``vy`` [m/s], ``radius`` (protected radius ``b`` [m]) and
    ``cutoff_squared`` [m^2]: a body is ignored by a UAV farther than its cutoff (inf: never;
    -1: always, a UAV that has arrived).
    """

    x: FloatArray
    y: FloatArray
    vx: FloatArray
    vy: FloatArray
    radius: FloatArray
    cutoff_squared: FloatArray


class Obstacles(NamedTuple):
    """The obstacles of B runs, run ``r``'s at rows ``r M .. r M + M``.

    ``position`` ``(B M, 2)`` [m] at the current step, ``velocity`` ``(B M, 2)`` [m/s],
    ``radius`` ``(B M,)`` [m] and ``cutoff_squared`` ``(B M,)`` [m^2].
    """

    position: FloatArray
    velocity: FloatArray
    radius: FloatArray
    cutoff_squared: FloatArray


def law_record(law: GuidanceLaw, dt: float) -> Record:
    """The compiled law of a UAV that runs ``law`` with step ``dt`` [s].

    Fields: ``linear`` (the attraction is the linear pull; else bounded), ``k_att``,
    ``max_attraction``; ``repel`` (the Cauchy field; else none) and the guided pair's
    constants (:class:`~wingfield.kernels.pair.PairParameters`); ``force_confidence``
    (0: no confidence factor, as without jitter suppression), ``direction_weight``
    (``1 - exp(-dt / direction_filter_time)``) and ``steady_direction``.

    Raises
    ------
    UnsupportedError
        For a law without a compiled twin.
    """
    if not isinstance(law, PotentialFieldLaw):
        raise UnsupportedError(f"the law {law.name!r} has no compiled twin")
    attraction: Attraction = law.attraction
    if attraction.attraction not in ("bounded", "linear"):
        raise UnsupportedError(
            f"the compiled engine flies the bounded or linear attraction, not "
            f"{attraction.attraction!r}"
        )
    repulsion = law.repulsion
    if not isinstance(repulsion, CauchyRepulsion | NoRepulsion):
        raise UnsupportedError(f"the compiled engine has no twin of the {law.name!r} field")
    record = np.zeros((), dtype=LAW)
    record["linear"] = attraction.attraction == "linear"
    record["k_att"] = attraction.k_att
    record["max_attraction"] = attraction.max_attraction
    if isinstance(repulsion, CauchyRepulsion):
        if repulsion.contours != "ellipse":
            raise UnsupportedError(
                f"the compiled engine flies elliptic contours, not {repulsion.contours!r}"
            )
        reach_squared = repulsion.near_reach * repulsion.near_reach
        record["repel"] = True
        record["k_rep0"] = repulsion.k_rep0
        record["gamma"] = repulsion.gamma
        record["gradient"] = repulsion.form == "gradient"
        record["band"] = repulsion.band
        record["reference_radius"] = repulsion.reference_radius
        record["near_boost"] = repulsion.near_boost
        record["near_reach_squared"] = reach_squared
        record["near_slope"] = repulsion.near_boost / (reach_squared - 1.0)
    confidence = law.confidence
    record["force_confidence"] = (
        confidence.force_confidence if confidence.jitter_suppression else 0.0
    )
    record["direction_weight"] = -math.expm1(-dt / confidence.direction_filter_time)
    record["steady_direction"] = confidence.steady_direction
    result: Record = record[()]
    return result


def law_records(laws: list[Record]) -> RecordArray:
    """Records of many UAVs as one contiguous structured array."""
    return np.array(laws, dtype=LAW)


@kernel(inline=True)
def pair_parameters(law: Record) -> PairParameters:
    """The guided pair's constants from a law record."""
    return PairParameters(
        law.k_rep0,
        law.gamma,
        law.gradient,
        law.band,
        law.reference_radius,
        law.near_boost,
        law.near_reach_squared,
        law.near_slope,
    )


@kernel(inline=True)
def attraction_force(
    own: Motion, goal_x: float, goal_y: float, law: Record
) -> tuple[float, float]:
    """The attraction on one UAV, as :meth:`wingfield.guidance.Attraction.force` (bounded
    or linear)."""
    pull_x = 2.0 * law.k_att * (goal_x - own.x)
    pull_y = 2.0 * law.k_att * (goal_y - own.y)
    if not law.linear:
        size = vector_length(pull_x, pull_y)
        if size > law.max_attraction:
            scale = law.max_attraction / size
            pull_x *= scale
            pull_y *= scale
    return pull_x, pull_y


@kernel(inline=True)
def repulsion_range(
    own: Motion,
    first: int,
    last: int,
    x: FloatArray,
    y: FloatArray,
    vx: FloatArray,
    vy: FloatArray,
    radius: FloatArray,
    cutoff_squared: FloatArray,
    pair: PairParameters,
) -> tuple[float, float]:
    """Sum of the guided repulsion of the bodies in slots ``first:last`` of a snapshot
    (``x``, ``y``, ``vx``, ``vy``, ``radius``, ``cutoff_squared``; see :class:`Bodies`)
    on one UAV, within their cutoff.

    One loop without branches, which the compiler vectorises. It indexes the whole
    arrays with unsigned integers: no array views (each would cost an atomic reference
    count, shared by the threads) and no negative-index wraparound, so the loads stay
    contiguous. The UAV itself may be among the bodies: it adds exactly zero. Inlined
    into its callers, which hold the arrays (a tuple of arrays taken apart in a loop costs
    reference counts too).
    """
    push_x = 0.0
    push_y = 0.0
    for index in range(max(0, last - first)):
        other = np.uint64(first + index)
        dx = own.x - x[other]
        dy = own.y - y[other]
        fx, fy = guided_pair(dx, dy, own.vx - vx[other], own.vy - vy[other], radius[other], pair)
        near = dx * dx + dy * dy <= cutoff_squared[other]
        push_x += fx if near else 0.0
        push_y += fy if near else 0.0
    return push_x, push_y


@kernel(inline=True)
def obstacle_repulsion(
    own: Motion,
    first: int,
    last: int,
    position: FloatArray,
    velocity: FloatArray,
    radius: FloatArray,
    cutoff_squared: FloatArray,
    pair: PairParameters,
) -> tuple[float, float]:
    """The guided repulsion of the obstacles ``first:last`` (``position`` and ``velocity``
    ``(M, 2)``, ``radius``, ``cutoff_squared``) on one UAV, within their cutoff."""
    push_x = 0.0
    push_y = 0.0
    for obstacle in range(first, last):
        dx = own.x - position[obstacle, 0]
        dy = own.y - position[obstacle, 1]
        fx, fy = guided_pair(
            dx, dy, own.vx - velocity[obstacle, 0], own.vy - velocity[obstacle, 1],
            radius[obstacle], pair,
        )  # fmt: skip
        near = dx * dx + dy * dy <= cutoff_squared[obstacle]
        push_x += fx if near else 0.0
        push_y += fy if near else 0.0
    return push_x, push_y


@kernel(inline=True)
def guidance_command(
    force: tuple[float, float],
    attraction: tuple[float, float],
    own: Motion,
    law: Record,
    direction: tuple[float, float],
) -> tuple[float, float, float, float]:
    """The course command, its authority and the new memory of one UAV.

    :func:`wingfield.guidance.course_command` and the turn-confidence stage
    (:class:`wingfield.guidance.TurnConfidence`), on scalars.

    Parameters
    ----------
    force, attraction : (float, float)
        The net force on the UAV and its attraction part.
    own : Motion
        The UAV's position and velocity; the direction of its velocity is the course
        command where the net force is exactly zero.
    law : record of :data:`LAW`
    direction : (float, float)
        The low-passed unit vector along the net force (the law's memory); NaN before
        the first step.

    Returns
    -------
    course, authority, east, north : float
        The course command [rad], its authority, and the new low-passed unit vector.
    """
    force_x, force_y = force
    size = vector_length(force_x, force_y)
    course_command = math.atan2(force_y, force_x)
    if not size > 0.0:
        course_command = math.atan2(own.vy, own.vx)
    # the low-pass of the unit vector along the force (kept without jitter suppression)
    unit_x = force_x / size if size > 0.0 else 0.0
    unit_y = force_y / size if size > 0.0 else 0.0
    weight = law.direction_weight
    previous_east, previous_north = direction
    east = unit_x
    if not math.isnan(previous_east):
        east = previous_east + weight * (unit_x - previous_east)
    north = unit_y
    if not math.isnan(previous_north):
        north = previous_north + weight * (unit_y - previous_north)
    # the confidence in the force's direction (1 without jitter suppression)
    authority = 1.0
    fraction = law.force_confidence
    if fraction != 0.0:
        reference = fraction * vector_length(attraction[0], attraction[1])
        ratio = size / reference if reference > 0.0 else 1.0
        steady = law.steady_direction
        trusted = 0.0
        if steady < 1.0:
            steadiness = min(vector_length(east, north), 1.0)
            trusted = min(1.0, max(0.0, (steadiness - steady) / (1.0 - steady)))
        authority = max(min(1.0, ratio), trusted)
    return course_command, authority, east, north
