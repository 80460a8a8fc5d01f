"""The repulsion stage: the push of every body on each UAV, summed.

Three stages, each a frozen parameter class with a ``force`` method of the same
signature: :class:`CauchyRepulsion` (the paper's velocity-adaptive elliptical field, with
the head-on tie-break and the near boost), :class:`KhatibRepulsion` (the classic field the
paper compares against) and :class:`NoRepulsion` (an unmitigated flight).

The head-on tie-break (the rules of the air, ICAO Annex 2: when two aircraft approach
head-on, each alters its heading to the right). In an exactly head-on encounter the
repulsion has no lateral part by symmetry and the UAV would fly straight in. With
``head_on_tie_break`` on, a UAV that is closing on a body (``xi > 0``) and lies within
``tie_break_band * b`` of the line through the body along the relative velocity is treated
as if it were on the right-hand edge of that band, so that it passes with the body on its
left. Two UAVs that both run the law make the same choice, and so turn apart. Outside
the band the field is the paper's.

The near boost (``near_boost``, ``near_reach``). The Cauchy force of a body peaks at about
``1.1 k_rep0 / b`` on its minor axis, barely above the bounded attraction (1 with the
paper's ``k_rep0 = 30`` and ``b = 30 m``), so that in a crowd a UAV converging slowly on
another, or trailing it, is held off only by a repulsion that just balances its pull to
the goal. Near a body its repulsion is multiplied by
``1 + near_boost clip((R^2 - r^2) / (R^2 - 1), 0, 1)``, ``r = |rel_pos| / b``,
``R = near_reach``: ``1 + near_boost`` within ``b``, falling to 1 at ``R b``, the paper's
field beyond. The factor depends on the distance alone, so the pair force stays odd
(``F(-p, -v) = -F(p, v)``) and far away nothing changes (the compiled engine's cutoff
lies about 53 b out). Measured on random traffic of 1000 UAVs, see the performance notes.

The reference-radius scaling (``reference_radius``, both fields): the repulsion of a body
whose ``b`` exceeds it is multiplied by ``b / reference_radius``, so that its peak is never
weaker than that of a body of this size (see :class:`CauchyRepulsion`).

Arrays: ``rel_pos`` and ``rel_vel`` are ``(..., K, 2)`` over K bodies, ``b`` and ``mask``
``(..., K)``; the result is the sum over the bodies, ``(..., 2)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from wingfield.fields.cauchy import (
    DEFAULT_GAMMA,
    DEFAULT_K_REP0,
    FORCE_FORMS,
    adaptive_gains,
    cauchy_force,
    closing_cosine,
    ellipse_force,
    relative_velocity_angle,
)
from wingfield.fields.khatib import khatib_force
from wingfield.geometry import FloatArray, as_vectors, norm, stack
from wingfield.validation import check_fields, choice, flag, quantity

__all__ = [
    "CONTOURS",
    "MAX_NEAR_REACH",
    "CauchyRepulsion",
    "KhatibRepulsion",
    "NoRepulsion",
    "near_lift",
    "right_of_way_position",
]

#: Contours of the Cauchy field: the paper's velocity-adaptive ellipse, or circles of its
#: semi-minor axis (a = b) or of its semi-major axis (b = a).
CONTOURS: tuple[str, ...] = ("ellipse", "circular", "circular-major")
#: The largest ``near_reach`` (in units of ``b``): the boost stays well inside the
#: compiled engine's cutoff (about 53 b with the defaults), which bounds the far field.
MAX_NEAR_REACH = 10.0


def right_of_way_position(
    rel_pos: ArrayLike, rel_vel: ArrayLike, b: ArrayLike, band: float
) -> FloatArray:
    """Apply the head-on tie-break to relative positions.

    Parameters
    ----------
    rel_pos : array_like, shape (..., 2)
        ``p_uav - p_obs`` [m].
    rel_vel : array_like, shape (..., 2)
        ``v_uav - v_obs`` [m/s].
    b : array_like, shape (...)
        The body's semi-minor axis [m].
    band : float
        Half-width of the band as a fraction of ``b``.

    Returns
    -------
    ndarray, shape (..., 2)
        ``rel_pos``, except where the UAV is closing (``xi > 0``) and within ``band * b``
        of the line along the relative velocity: there it is moved across that line to
        the right-hand edge of the band (lateral coordinate ``Y = band * b``).

    Examples
    --------
    Exactly head-on, flying east at a body 200 m ahead: the UAV is seen 3 m to the right
    (south) of the line, so the field pushes it further right.

    >>> right_of_way_position([-200.0, 0.0], [15.0, 0.0], 30.0, 0.1) + 0.0
    array([-200.,   -3.])
    """
    pos = as_vectors(rel_pos, "rel_pos")
    vel = as_vectors(rel_vel, "rel_vel")
    pos, vel = np.broadcast_arrays(pos, vel)
    theta = relative_velocity_angle(pos, vel)
    xi = closing_cosine(pos, vel)
    right_normal = stack(np.sin(theta), -np.cos(theta))
    lateral = np.sum(pos * right_normal, axis=-1)
    edge = band * np.asarray(b, dtype=np.float64)
    inside = (xi > 0.0) & (np.abs(lateral) < edge) & (norm(vel) > 0.0)
    shift = np.where(inside, edge - lateral, 0.0)
    result: FloatArray = pos + shift[..., None] * right_normal
    return result


def near_lift(rel_pos: ArrayLike, b: ArrayLike, boost: float, reach: float) -> FloatArray:
    """The factor on a body's repulsion near it (the near boost).

    Parameters
    ----------
    rel_pos : array_like, shape (..., 2)
        ``p_uav - p_body`` [m] (before the head-on tie-break).
    b : array_like, shape (...)
        The body's protected radius [m].
    boost : float
        ``near_boost``: the extra factor within ``b`` (0: none).
    reach : float
        ``near_reach``: where the boost has fallen to nothing, in units of ``b``.

    Returns
    -------
    ndarray, shape (...)
        ``1 + boost clip((R^2 - r^2) / (R^2 - 1), 0, 1)`` with ``r = |rel_pos| / b``
        and ``R = reach``: ``1 + boost`` within ``b``, falling to 1 at ``R b`` and 1
        beyond.

    Examples
    --------
    >>> near_lift([[15.0, 0.0], [45.0, 0.0], [90.0, 0.0]], 30.0, 1.0, 2.0).tolist()
    [2.0, 1.5833333333333335, 1.0]
    """
    pos = as_vectors(rel_pos, "rel_pos")
    radius = np.asarray(b, dtype=np.float64)
    shape = np.broadcast_shapes(pos.shape[:-1], radius.shape)
    if boost == 0.0:
        return np.ones(shape)
    scaled = pos / radius[..., None]
    squared = np.sum(scaled * scaled, axis=-1)
    reach_squared = reach * reach
    near = np.clip((reach_squared - squared) / (reach_squared - 1.0), 0.0, 1.0)
    result: FloatArray = np.broadcast_to(1.0 + boost * near, shape)
    return np.array(result)


def _summed(
    forces: FloatArray, radius: FloatArray, mask: ArrayLike, reference_radius: float
) -> FloatArray:
    """The counted bodies' forces, those of bodies larger than the reference scaled up."""
    if reference_radius > 0.0:
        forces = forces * np.maximum(1.0, radius / reference_radius)[..., None]
    counted = np.asarray(mask, dtype=bool)
    result: FloatArray = np.sum(np.where(counted[..., None], forces, 0.0), axis=-2)
    return result


@dataclass(frozen=True, kw_only=True)
class CauchyRepulsion:
    """The velocity-adaptive elliptical field of the paper, eqs. 7-10.

    Parameters
    ----------
    form : {"gradient", "paper"}
        Force form (see :func:`wingfield.fields.cauchy_force`).
    contours : {"ellipse", "circular", "circular-major"}
        ``"ellipse"``: the paper's adaptive ellipse (``a = b (1.734 + xi)``).
        ``"circular"``: the same adaptive amplitude on circles of radius ``b``;
        ``"circular-major"``: on circles of radius ``a`` (the ellipse's reach ahead, all
        round). The comparisons of the paper's main claim (a smaller deviation from the
        path with the ellipse).
    k_rep0 : float
        Base amplitude of the field (the paper's 30).
    gamma : float
        ``Gamma`` of eq. 9 (the paper's 0.34).
    head_on_tie_break : bool
        Apply the rules-of-the-air tie-break (see the module docstring).
    tie_break_band : float
        Half-width of the tie-break band, as a fraction of the body's ``b``.
    near_boost : float
        Extra factor on a body's repulsion near it: ``1 + near_boost`` within ``b``,
        falling linearly in the squared distance to 1 at ``near_reach * b`` (0: the
        paper's field everywhere).
    near_reach : float
        Where the near boost ends, in units of ``b``; in ``(1, 10]``.
    reference_radius : float
        [m] The repulsion of a body whose ``b`` exceeds this is multiplied by
        ``b / reference_radius``, so that its peak on the minor axis is never weaker than
        that of a body of this size. The Cauchy force peaks at about ``1.125 k_rep / b``;
        the paper tuned ``k_rep0 = 30`` for ``b = 30 m``, and without the scaling a large
        body's peak falls below the attraction (for ``b = 100 m`` it is 0.68 against 1)
        and a fast intruder breaks through. The shape of the field is unchanged. 0 turns
        the scaling off (the paper's literal balance).
    """

    form: str = choice("gradient", FORCE_FORMS)
    contours: str = choice("ellipse", CONTOURS)
    k_rep0: float = quantity(DEFAULT_K_REP0, low=0.0)
    gamma: float = quantity(DEFAULT_GAMMA, low=0.0, low_open=True)
    head_on_tie_break: bool = flag(True)
    tie_break_band: float = quantity(0.1, low=0.0)
    near_boost: float = quantity(4.0, low=0.0)
    near_reach: float = quantity(3.0, low=1.0, high=MAX_NEAR_REACH, low_open=True)
    reference_radius: float = quantity(30.0, unit="m", low=0.0)

    def __post_init__(self) -> None:
        check_fields(self)

    @property
    def band(self) -> float:
        """The tie-break band in use (0 without the tie-break), in units of ``b``."""
        return self.tie_break_band if self.head_on_tie_break else 0.0

    def force(
        self, rel_pos: ArrayLike, rel_vel: ArrayLike, b: ArrayLike, mask: ArrayLike
    ) -> FloatArray:
        """Sum of the repulsive forces of the bodies on each UAV.

        Parameters
        ----------
        rel_pos : array_like, shape (..., K, 2)
            ``p_uav - p_body`` for each of K bodies [m].
        rel_vel : array_like, shape (..., K, 2)
            ``v_uav - v_body`` [m/s].
        b : array_like, shape (..., K)
            Each body's protected radius [m], positive.
        mask : array_like of bool, shape (..., K)
            Which bodies count.

        Returns
        -------
        ndarray, shape (..., 2)
        """
        pos = as_vectors(rel_pos, "rel_pos")
        vel = as_vectors(rel_vel, "rel_vel")
        radius = np.asarray(b, dtype=np.float64)
        lift = near_lift(pos, radius, self.near_boost, self.near_reach)
        if self.band > 0.0:
            pos = right_of_way_position(pos, vel, radius, self.band)
        if self.contours != "ellipse":
            k_rep, a = adaptive_gains(closing_cosine(pos, vel), radius, k_rep0=self.k_rep0)
            circle = radius if self.contours == "circular" else a
            forces = ellipse_force(
                pos,
                relative_velocity_angle(pos, vel),
                circle,
                circle,
                k_rep,
                gamma=self.gamma,
                form=self.form,  # type: ignore[arg-type]
            )
        else:
            forces = cauchy_force(
                pos,
                vel,
                radius,
                k_rep0=self.k_rep0,
                gamma=self.gamma,
                form=self.form,  # type: ignore[arg-type]
            )
        return _summed(forces * lift[..., None], radius, mask, self.reference_radius)


@dataclass(frozen=True, kw_only=True)
class KhatibRepulsion:
    """Khatib's classic field, with its gain and reach in units of each body's ``b``.

    Parameters
    ----------
    khatib_gain : float
        Khatib's ``eta`` in units of ``b^3``: the force at distance ``b`` is
        ``khatib_gain (1 - b / rho0)``.
    khatib_influence : float
        Khatib's ``rho0`` in units of ``b``, above 1.
    reference_radius : float
        [m] As for :class:`CauchyRepulsion`.
    """

    khatib_gain: float = quantity(3.0, low=0.0, low_open=True)
    khatib_influence: float = quantity(3.0, low=1.0, low_open=True)
    reference_radius: float = quantity(30.0, unit="m", low=0.0)

    def __post_init__(self) -> None:
        check_fields(self)

    def force(
        self, rel_pos: ArrayLike, rel_vel: ArrayLike, b: ArrayLike, mask: ArrayLike
    ) -> FloatArray:
        """As :meth:`CauchyRepulsion.force` (the relative velocity is not used)."""
        pos = as_vectors(rel_pos, "rel_pos")
        radius = np.asarray(b, dtype=np.float64)
        forces = khatib_force(
            pos, self.khatib_influence * radius, gain=self.khatib_gain * radius**3
        )
        return _summed(forces, radius, mask, self.reference_radius)


@dataclass(frozen=True, kw_only=True)
class NoRepulsion:
    """No repulsion at all: the UAV flies to its goal ignoring every body (unmitigated)."""

    def force(
        self, rel_pos: ArrayLike, rel_vel: ArrayLike, b: ArrayLike, mask: ArrayLike
    ) -> FloatArray:
        """Zero, of shape ``(..., 2)``."""
        pos = as_vectors(rel_pos, "rel_pos")
        vel = as_vectors(rel_vel, "rel_vel")
        return np.zeros((*np.broadcast_shapes(pos.shape, vel.shape)[:-2], 2))
