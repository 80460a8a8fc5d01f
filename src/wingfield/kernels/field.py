"""Compiled, batched Cauchy field kernels: element-wise and all pairs.

:func:`cauchy_force_kernel` is :func:`wingfield.fields.cauchy_force` over flat pairs;
:func:`all_pairs_force` sums the force of every other body on each agent, for one swarm
``(N, 2)`` or a batch of independent encounters ``(B, N, 2)``, without any ``N x N``
temporary (memory is ``O(B N)``). Both run in parallel over agents and agree with the
numpy functions to rounding (tested to 1e-9).
"""

from __future__ import annotations

import math

import numpy as np
from numba import prange
from numpy.typing import ArrayLike

from wingfield.fields.cauchy import DEFAULT_GAMMA, DEFAULT_K_REP0
from wingfield.geometry import FloatArray, as_vectors
from wingfield.kernels.arithmetic import finite_or_zero, kernel
from wingfield.kernels.pair import cauchy_pair, tie_break_position, unit_pair

__all__ = ["all_pairs_force", "cauchy_force_kernel", "compute_bound_probe"]


@kernel(parallel=True)
def _elementwise(
    rel_pos: FloatArray,
    rel_vel: FloatArray,
    b: FloatArray,
    k_rep0: float,
    gamma: float,
    gradient: bool,
) -> FloatArray:
    count = rel_pos.shape[0]
    force = np.empty((count, 2))
    for index in prange(count):
        fx, fy = cauchy_pair(
            rel_pos[index, 0],
            rel_pos[index, 1],
            rel_vel[index, 0],
            rel_vel[index, 1],
            b[index],
            k_rep0,
            gamma,
            gradient,
        )
        force[index, 0] = fx
        force[index, 1] = fy
    return force


def _check_b(b: FloatArray) -> None:
    if not np.all(np.isfinite(b)) or np.any(b <= 0.0):
        raise ValueError(f"b (semi-minor axis) must be positive and finite, got {b!r}")


def _check_form(form: str) -> bool:
    if form not in ("gradient", "paper"):
        raise ValueError(f"form must be one of ('gradient', 'paper'), got {form!r}")
    return form == "gradient"


def cauchy_force_kernel(
    rel_pos: ArrayLike,
    rel_vel: ArrayLike,
    b: ArrayLike,
    *,
    k_rep0: float = DEFAULT_K_REP0,
    gamma: float = DEFAULT_GAMMA,
    form: str = "gradient",
) -> FloatArray:
    """Compiled :func:`wingfield.fields.cauchy_force`, same arguments, same broadcasting.

    Parameters
    ----------
    rel_pos : array_like, shape (..., 2)
        ``p_uav - p_obs`` [m].
    rel_vel : array_like, shape (..., 2)
        ``v_uav - v_obs`` [m/s].
    b : array_like, broadcastable to (...)
        Semi-minor axis [m], positive.
    k_rep0, gamma : float
        Field constants.
    form : {"gradient", "paper"}

    Returns
    -------
    ndarray, shape (..., 2)
    """
    gradient = _check_form(form)
    pos = as_vectors(rel_pos, "rel_pos")
    vel = as_vectors(rel_vel, "rel_vel")
    radius = np.asarray(b, dtype=np.float64)
    _check_b(radius)
    shape = np.broadcast_shapes(pos.shape[:-1], vel.shape[:-1], radius.shape)
    flat_pos = np.ascontiguousarray(np.broadcast_to(pos, (*shape, 2)).reshape(-1, 2))
    flat_vel = np.ascontiguousarray(np.broadcast_to(vel, (*shape, 2)).reshape(-1, 2))
    flat_b = np.ascontiguousarray(np.broadcast_to(radius, shape).reshape(-1))
    force = _elementwise(flat_pos, flat_vel, flat_b, float(k_rep0), float(gamma), gradient)
    return force.reshape((*shape, 2))


@kernel(parallel=True)
def _all_pairs(
    x: FloatArray,
    y: FloatArray,
    vx: FloatArray,
    vy: FloatArray,
    inverse_radius: FloatArray,
    multiplier: FloatArray,
    edge: FloatArray,
    k_rep0: float,
    gamma: float,
    gradient: bool,
    careful: bool,
) -> FloatArray:
    # structure-of-arrays inputs (B, N) each, so that the inner loop loads contiguously;
    # per body: 1 / b, the force's factor (1 / b times the reference-radius scaling)
    # and the tie-break's edge (band b), computed once instead of once per pair
    batches, agents = x.shape
    force = np.zeros((batches, agents, 2))
    for flat in prange(batches * agents):
        batch = flat // agents
        agent = flat - batch * agents
        xs = x[batch]
        ys = y[batch]
        vxs = vx[batch]
        vys = vy[batch]
        inverse_b = inverse_radius[batch]
        factor = multiplier[batch]
        edges = edge[batch]
        own_x = xs[agent]
        own_y = ys[agent]
        own_vx = vxs[agent]
        own_vy = vys[agent]
        sum_x = 0.0
        sum_y = 0.0
        # the pair with itself gives exactly zero: no branch, so the loops vectorise;
        # careful: the tie-break (a zero edge leaves positions as they are) and a check
        # of every pair for overflow
        if careful:
            for other in range(agents):
                rel_vx = own_vx - vxs[other]
                rel_vy = own_vy - vys[other]
                px, py = tie_break_position(
                    own_x - xs[other], own_y - ys[other], rel_vx, rel_vy, edges[other]
                )
                fx, fy = unit_pair(
                    px * inverse_b[other],
                    py * inverse_b[other],
                    rel_vx,
                    rel_vy,
                    k_rep0,
                    gamma,
                    gradient,
                )
                sum_x += finite_or_zero(fx * factor[other])
                sum_y += finite_or_zero(fy * factor[other])
        else:
            # no overflow check per pair: unit_pair gives finite values (0 far away), and
            # the caller checks the sums for the extreme parameters where the factor
            # could still overflow
            for other in range(agents):
                fx, fy = unit_pair(
                    (own_x - xs[other]) * inverse_b[other],
                    (own_y - ys[other]) * inverse_b[other],
                    own_vx - vxs[other],
                    own_vy - vys[other],
                    k_rep0,
                    gamma,
                    gradient,
                )
                sum_x += fx * factor[other]
                sum_y += fy * factor[other]
        force[batch, agent, 0] = sum_x
        force[batch, agent, 1] = sum_y
    return force


def all_pairs_force(
    position: ArrayLike,
    velocity: ArrayLike,
    radius: ArrayLike,
    *,
    k_rep0: float = DEFAULT_K_REP0,
    gamma: float = DEFAULT_GAMMA,
    form: str = "gradient",
    tie_break_band: float = 0.0,
    reference_radius: float = 0.0,
) -> FloatArray:
    """Sum over every other body of the Cauchy force on each agent.

    ``force[..., i, :] = sum_{j != i} cauchy_force(p_i - p_j, v_i - v_j, b_j)``; with
    ``tie_break_band`` and ``reference_radius`` as in
    :class:`wingfield.guidance.CauchyRepulsion` it is the Cauchy law's repulsion.

    Parameters
    ----------
    position, velocity : array_like, shape (N, 2) or (B, N, 2)
        Positions [m] and velocities [m/s] of N bodies, optionally in B independent
        encounters.
    radius : array_like, shape broadcastable to (N,) or (B, N)
        Each body's ``b`` [m], positive.
    k_rep0, gamma : float
    form : {"gradient", "paper"}
    tie_break_band : float
        Head-on tie-break band in units of ``b``; 0: off (the plain field).
    reference_radius : float
        [m]; 0: no scaling of large bodies.

    Returns
    -------
    ndarray, same shape as ``position``
    """
    gradient = _check_form(form)
    pos = as_vectors(position, "position")
    vel = as_vectors(velocity, "velocity")
    if pos.ndim not in (2, 3) or pos.shape != vel.shape:
        raise ValueError(
            f"position and velocity must both be (N, 2) or (B, N, 2), got {pos.shape} "
            f"and {vel.shape}"
        )
    single = pos.ndim == 2
    pos3 = pos[None] if single else pos
    vel3 = vel[None] if single else vel
    radius_array = np.asarray(radius, dtype=np.float64)
    _check_b(radius_array)
    b = np.ascontiguousarray(np.broadcast_to(radius_array, pos3.shape[:-1]))
    if not (math.isfinite(tie_break_band) and tie_break_band >= 0.0):
        raise ValueError(f"tie_break_band must be finite and >= 0, got {tie_break_band!r}")
    if not (math.isfinite(reference_radius) and reference_radius >= 0.0):
        raise ValueError(f"reference_radius must be finite and >= 0, got {reference_radius!r}")
    inverse_radius = 1.0 / b
    scaling = np.maximum(1.0, b / reference_radius) if reference_radius > 0.0 else 1.0
    arrays = (
        np.ascontiguousarray(pos3[..., 0]),
        np.ascontiguousarray(pos3[..., 1]),
        np.ascontiguousarray(vel3[..., 0]),
        np.ascontiguousarray(vel3[..., 1]),
        inverse_radius,
        inverse_radius * scaling,
        tie_break_band * b,
    )
    constants = (float(k_rep0), float(gamma), gradient)
    careful = tie_break_band > 0.0 or not gamma >= 1e-10
    force = _all_pairs(*arrays, *constants, careful)
    if not careful and not np.all(np.isfinite(force)):
        # extreme b, k_rep0 or gamma: the loop that checks every pair for overflow
        force = _all_pairs(*arrays, *constants, True)
    return force[0] if single else force


@kernel(parallel=True)
def _probe(rows: int, columns: int, b: float, k_rep0: float, gamma: float) -> float:
    total = 0.0
    inverse_b = 1.0 / b
    for row in prange(rows):
        x = 37.0 + 0.25 * row
        partial = 0.0
        for column in range(columns):
            # inputs made from the loop counters: no memory traffic at all
            fx, fy = unit_pair(
                (x - 3.0 * column) * inverse_b,
                (11.0 + column) * inverse_b,
                15.0 - 0.5 * column,
                -2.0,
                k_rep0,
                gamma,
                True,
            )
            partial += fx * inverse_b + fy * inverse_b
        total += partial
    return total


def compute_bound_probe(rows: int, columns: int) -> float:
    """Evaluate ``rows * columns`` Cauchy pairs on inputs made from loop counters.

    The same flop mix as :func:`all_pairs_force` without loading any data: its rate
    estimates the compute bound of the pair on this machine. Returns a checksum (so the
    work cannot be optimised away).
    """
    return float(_probe(int(rows), int(columns), 30.0, DEFAULT_K_REP0, DEFAULT_GAMMA))
