"""Gain sensitivity: how the Cauchy law's ``k_rep0`` and the protected radius ``b`` trade
separation against path, over a family of crossing encounters.

One UAV flies the default guidance law (with ``k_rep0`` replaced) toward a goal straight
ahead; one non-cooperative intruder crosses its track at constant velocity. Every cell of a
grid of ``k_rep0`` and ``b`` flies the same family of encounters
(:data:`DEFAULT_ENCOUNTERS`), all the encounters of a row of the grid flown together as
one batch of runs (:func:`wingfield.campaign.flight.fly_world`), and is summarised by:

- the success rate: the fraction of encounters in which the UAV reached its goal and never
  came within ``b`` of the intruder;
- the smallest separation over all the encounters, in units of ``b``;
- the reach rate, and the mean and largest extra path length over the straight line
  (at constant airspeed the delay at the goal is the extra length over the airspeed).

A run fails to reach when the UAV has not arrived ``slack`` seconds after the straight
flight would have (:class:`CrossingEncounter`): a detour that long counts as a failure
even when the separation was kept.

Reading the grid. The Cauchy force on the minor axis of a body peaks at about
``1.125 k_rep / b`` (see :class:`wingfield.guidance.CauchyRepulsion`), where ``k_rep`` runs
from ``k_rep0`` for a body abreast (``xi = 0``) to ``2 k_rep0`` for one closing straight in
(``xi = 1``, any collision course) (eq. 10), against an attraction capped at 1 (the net
force is dimensionless, so ``k_rep0`` carries metres).
Below ``reference_radius`` (30 m by default) the peak grows as ``b`` shrinks; above it the
repulsion is scaled by ``b / reference_radius``, so the peak depends on ``k_rep0`` alone
while the field's reach, ``a = b (1.734 + xi)`` along the relative velocity, keeps growing
with ``b``: for a given gain a larger ``b`` starts the avoidance earlier and makes the
detour longer. A peak below the attraction lets the UAV push through the field; a peak
above it is not enough on its own when the field is small next to the UAV's turn radius
(``V^2 / (g tan(max_bank))``, about 33 m at 15 m/s and 35 degrees), because the turn
then starts too late.

Everything here is a pure function of its arguments: the same grid gives the same arrays,
with one worker or many.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, TypeVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from wingfield.campaign.flight import fly_world
from wingfield.fields.cauchy import DEFAULT_K_REP0
from wingfield.geometry import FloatArray
from wingfield.guidance.protocol import GuidanceLaw
from wingfield.guidance.registry import build_law, law_values, with_changes
from wingfield.sim.compilation import worker_pool
from wingfield.sim.scenario import AgentSpec, ObstacleSpec, Scenario
from wingfield.sim.world import World

__all__ = [
    "DEFAULT_ENCOUNTERS",
    "DEFAULT_K_REP0_VALUES",
    "DEFAULT_RADIUS_VALUES",
    "PAPER_K_REP0",
    "PAPER_PROTECTED_RADIUS",
    "SENSITIVITY_DT",
    "CrossingEncounter",
    "SensitivityResult",
    "sensitivity_grid",
]

_ArrayT = TypeVar("_ArrayT", bound="np.ndarray[Any, Any]")

#: The paper's base repulsion gain (Tables 1 and 2).
PAPER_K_REP0 = DEFAULT_K_REP0
#: The protected radius the paper tuned ``k_rep0`` for [m].
PAPER_PROTECTED_RADIUS = 30.0
#: Default grid of ``k_rep0`` [m].
DEFAULT_K_REP0_VALUES: tuple[float, ...] = (10.0, 20.0, 30.0, 45.0, 60.0, 90.0)
#: Default grid of protected radii ``b`` [m].
DEFAULT_RADIUS_VALUES: tuple[float, ...] = (10.0, 20.0, 30.0, 50.0, 80.0)
#: Simulation step of the sweep [s]: twice the simulator's default, to keep the default
#: grid quick. Against 0.05 s, on the default encounters and ``k_rep0`` and ``b`` in
#: {10, 30, 90} x {10, 30, 80}, it moved no run's success, its separation by under 0.3 %
#: and its extra path length by under 1.2 m (1 %).
SENSITIVITY_DT = 0.1


@dataclass(frozen=True, kw_only=True)
class CrossingEncounter:
    """One UAV and one constant-velocity intruder whose tracks cross ahead of it.

    The UAV starts at the origin flying east (course 0) toward a goal on the east axis,
    ``uav_speed * (time_to_closest_approach + run_on)`` away. The intruder is placed so
    that, if the UAV flew straight, their closest approach would come at
    ``time_to_closest_approach``, with the UAV at ``miss_fraction * b`` from the intruder,
    on the left of the track of the UAV relative to the intruder for a positive value (the
    intruder then passes on the UAV's right). A miss fraction of 0 is a true collision
    course.

    Parameters
    ----------
    name : str
        Short label for tables.
    crossing_angle : float
        Intruder's course relative to the UAV's [rad], in ``[-pi, pi]``: ``pi`` head-on,
        ``pi / 2`` crossing from the UAV's right to its left, ``-pi / 2`` from its left.
    intruder_speed : float
        [m/s], positive.
    miss_fraction : float
        Closest approach of the straight tracks, as a signed fraction of ``b``.
    time_to_closest_approach : float
        [s], positive.
    uav_speed : float
        [m/s], positive (15 m/s, the paper's airspeed).
    run_on : float
        Flight time from the closest-approach point on to the goal, on the straight track
        [s], positive.
    slack : float
        Simulated time beyond the straight flight to the goal [s], non-negative: a UAV
        that has not arrived by then has failed.
    """

    name: str
    crossing_angle: float
    intruder_speed: float
    miss_fraction: float = 0.0
    time_to_closest_approach: float = 30.0
    uav_speed: float = 15.0
    run_on: float = 15.0
    slack: float = 25.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.crossing_angle) and abs(self.crossing_angle) <= math.pi):
            raise ValueError(
                f"crossing_angle must lie in [-pi, pi] rad, got {self.crossing_angle!r}"
            )
        for name in ("intruder_speed", "time_to_closest_approach", "uav_speed", "run_on"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"{name} must be finite and positive, got {value!r}")
        if not math.isfinite(self.miss_fraction):
            raise ValueError(f"miss_fraction must be finite, got {self.miss_fraction!r}")
        if not (math.isfinite(self.slack) and self.slack >= 0.0):
            raise ValueError(f"slack must be finite and non-negative, got {self.slack!r}")
        if self.relative_speed() <= 1e-9 * self.uav_speed:
            raise ValueError(
                f"encounter {self.name!r}: the intruder flies with the UAV and never closes"
            )

    def intruder_velocity(self) -> tuple[float, float]:
        """The intruder's velocity, ENU [m/s]."""
        return (
            self.intruder_speed * math.cos(self.crossing_angle),
            self.intruder_speed * math.sin(self.crossing_angle),
        )

    def relative_speed(self) -> float:
        """``|v_uav - v_intruder|`` on the straight tracks [m/s]."""
        east, north = self.intruder_velocity()
        return math.hypot(self.uav_speed - east, -north)

    def goal_distance(self) -> float:
        """Straight-line distance from the UAV's start to its goal [m]."""
        return self.uav_speed * (self.time_to_closest_approach + self.run_on)

    def scenario(
        self,
        protected_radius: float,
        guidance: GuidanceLaw | None = None,
        *,
        dt: float = SENSITIVITY_DT,
    ) -> Scenario:
        """The encounter as a scenario, for a protected radius ``b``.

        Parameters
        ----------
        protected_radius : float
            ``b`` of the intruder and of the UAV [m], positive.
        guidance : GuidanceLaw, optional
            The UAV's law (default: the Cauchy law with its defaults).
        dt : float
            Simulation step [s].

        Returns
        -------
        Scenario
        """
        guidance = guidance or build_law()
        if not (math.isfinite(protected_radius) and protected_radius > 0.0):
            raise ValueError(
                f"protected_radius must be finite and positive, got {protected_radius!r}"
            )
        east, north = self.intruder_velocity()
        relative_east = self.uav_speed - east
        relative_north = -north
        speed = self.relative_speed()
        # unit vector to the left of the relative velocity
        left_east, left_north = -relative_north / speed, relative_east / speed
        miss = self.miss_fraction * protected_radius
        meeting = self.uav_speed * self.time_to_closest_approach
        # p_uav - p_intruder = miss * left at the closest approach of the straight tracks
        intruder_east = meeting - miss * left_east - east * self.time_to_closest_approach
        intruder_north = -miss * left_north - north * self.time_to_closest_approach
        uav = AgentSpec(
            id="uav",
            start=(0.0, 0.0),
            goal=(self.goal_distance(), 0.0),
            airspeed=self.uav_speed,
            protected_radius=protected_radius,
            course=0.0,
            guidance=guidance,
        )
        intruder = ObstacleSpec(
            id="intruder",
            position=(intruder_east, intruder_north),
            velocity=(east, north),
            protected_radius=protected_radius,
        )
        duration = self.time_to_closest_approach + self.run_on + self.slack
        return Scenario(
            name=self.name,
            duration=duration,
            dt=dt,
            agents=(uav,),
            obstacles=(intruder,),
            description=(
                f"crossing at {math.degrees(self.crossing_angle):.0f} deg, intruder "
                f"{self.intruder_speed:g} m/s, miss {self.miss_fraction:g} b, closest "
                f"approach at {self.time_to_closest_approach:g} s"
            ),
        )


def _encounter(
    name: str, angle_degrees: float, speed: float, miss: float, time_to_cpa: float
) -> CrossingEncounter:
    return CrossingEncounter(
        name=name,
        crossing_angle=math.radians(angle_degrees),
        intruder_speed=speed,
        miss_fraction=miss,
        time_to_closest_approach=time_to_cpa,
    )


#: The default family: six crossings of a 15 m/s UAV, head-on to 45 degrees, from either
#: side, intruders at 10 to 15 m/s, four on a true collision course and two with a nominal
#: miss of half the protected radius (one passing on each side), the closest approach 30 s
#: (fast closing) or 35 s (slower closing) ahead.
DEFAULT_ENCOUNTERS: tuple[CrossingEncounter, ...] = (
    _encounter("head-on", 180.0, 15.0, 0.0, 30.0),
    _encounter("head-on slow, passing right", 180.0, 10.0, 0.5, 30.0),
    _encounter("135 from right", 135.0, 12.0, 0.0, 30.0),
    _encounter("90 from left, passing left", -90.0, 15.0, -0.5, 35.0),
    _encounter("90 from right slow", 90.0, 10.0, 0.0, 35.0),
    _encounter("45 from left", -45.0, 12.0, 0.0, 35.0),
)


def _frozen(array: _ArrayT) -> _ArrayT:
    array.setflags(write=False)
    return array


@dataclass(frozen=True)
class SensitivityResult:
    """Outcomes of a gain grid: K values of ``k_rep0``, B radii, E encounters.

    Attributes
    ----------
    k_rep0_values : ndarray, shape (K,)
        [m] (the force is dimensionless).
    radius_values : ndarray, shape (B,)
        Protected radius ``b`` of the intruder and the UAV [m].
    encounters : tuple of CrossingEncounter
        The E encounters every cell flew.
    reached : ndarray of bool, shape (K, B, E)
        The UAV reached its goal.
    separation_ratio : ndarray, shape (K, B, E)
        Closest approach to the intruder over ``b``.
    extra_path_length : ndarray, shape (K, B, E)
        Length flown over the straight line [m], up to where the UAV stopped: for a run
        that did not arrive, a lower bound.
    """

    k_rep0_values: FloatArray
    radius_values: FloatArray
    encounters: tuple[CrossingEncounter, ...]
    reached: NDArray[np.bool_]
    separation_ratio: FloatArray
    extra_path_length: FloatArray

    def __post_init__(self) -> None:
        shape = (self.k_rep0_values.size, self.radius_values.size, len(self.encounters))
        for name in ("reached", "separation_ratio", "extra_path_length"):
            if getattr(self, name).shape != shape:
                raise ValueError(
                    f"{name} must have shape {shape}, got {getattr(self, name).shape}"
                )

    @property
    def succeeded(self) -> NDArray[np.bool_]:
        """Reached the goal and never closer than ``b``, shape (K, B, E)."""
        result: NDArray[np.bool_] = self.reached & (self.separation_ratio >= 1.0)
        return result

    @property
    def success_rate(self) -> FloatArray:
        """Fraction of encounters that succeeded, shape (K, B), in [0, 1]."""
        result: FloatArray = np.mean(self.succeeded, axis=-1)
        return result

    @property
    def reach_rate(self) -> FloatArray:
        """Fraction of encounters in which the UAV reached its goal, shape (K, B)."""
        result: FloatArray = np.mean(self.reached, axis=-1)
        return result

    @property
    def min_separation_ratio(self) -> FloatArray:
        """Smallest separation over ``b`` over the encounters, shape (K, B)."""
        result: FloatArray = np.min(self.separation_ratio, axis=-1)
        return result

    @property
    def mean_extra_path_length(self) -> FloatArray:
        """Mean extra path length over the encounters [m], shape (K, B)."""
        result: FloatArray = np.mean(self.extra_path_length, axis=-1)
        return result

    @property
    def max_extra_path_length(self) -> FloatArray:
        """Largest extra path length over the encounters [m], shape (K, B)."""
        result: FloatArray = np.max(self.extra_path_length, axis=-1)
        return result

    def to_records(self) -> list[dict[str, float]]:
        """One row per cell, ``k_rep0`` major, for tables.

        Returns
        -------
        list of dict
            Keys ``k_rep0`` [m], ``protected_radius`` [m], ``success_rate``,
            ``reach_rate``, ``min_separation_ratio``, ``mean_extra_path_length`` [m] and
            ``max_extra_path_length`` [m].
        """
        columns = {
            "success_rate": self.success_rate,
            "reach_rate": self.reach_rate,
            "min_separation_ratio": self.min_separation_ratio,
            "mean_extra_path_length": self.mean_extra_path_length,
            "max_extra_path_length": self.max_extra_path_length,
        }
        records = []
        for row, k_rep0 in enumerate(self.k_rep0_values):
            for column, radius in enumerate(self.radius_values):
                record = {"k_rep0": float(k_rep0), "protected_radius": float(radius)}
                record.update(
                    {name: float(values[row, column]) for name, values in columns.items()}
                )
                records.append(record)
        return records


def _grid_values(name: str, values: ArrayLike, *, allow_zero: bool) -> FloatArray:
    try:
        array = np.asarray(values, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a sequence of numbers, got {values!r}") from None
    if array.ndim != 1 or array.size == 0:
        raise ValueError(f"{name} must be a non-empty 1-D sequence, got shape {array.shape}")
    bad = ~np.isfinite(array) | ((array < 0.0) if allow_zero else (array <= 0.0))
    if bad.any():
        condition = "finite and non-negative" if allow_zero else "finite and positive"
        raise ValueError(f"{name} must be {condition}, got {float(array[bad][0])!r}")
    result: FloatArray = array.copy()
    return result


def _fly_row(
    task: tuple[float, tuple[float, ...], GuidanceLaw, tuple[CrossingEncounter, ...], float],
) -> tuple[NDArray[np.bool_], FloatArray, FloatArray]:
    """Fly every encounter of every radius of one ``k_rep0`` row of the grid together:
    (reached, separation / b, extra path), each ``(radii, encounters)``."""
    k_rep0, radii, guidance, encounters, dt = task
    law = with_changes(guidance, {"k_rep0": k_rep0})
    scenarios = [
        encounter.scenario(radius, law, dt=dt) for radius in radii for encounter in encounters
    ]
    flight = fly_world(World.stack([World.from_scenario(s) for s in scenarios]), engine="numpy")
    shape = (len(radii), len(encounters))
    ratio = flight.min_separation / np.repeat(np.asarray(radii), len(encounters))
    return (
        flight.reached[:, 0].reshape(shape),
        ratio.reshape(shape),
        flight.extra_path_length[:, 0].reshape(shape),
    )


def sensitivity_grid(
    k_rep0_values: ArrayLike = DEFAULT_K_REP0_VALUES,
    radius_values: ArrayLike = DEFAULT_RADIUS_VALUES,
    *,
    encounters: Sequence[CrossingEncounter] = DEFAULT_ENCOUNTERS,
    guidance: GuidanceLaw | None = None,
    dt: float = SENSITIVITY_DT,
    workers: int = 1,
) -> SensitivityResult:
    """Fly a family of crossing encounters on every cell of a ``k_rep0`` x ``b`` grid.

    Parameters
    ----------
    k_rep0_values : array_like, shape (K,)
        Base repulsion gains [m], finite and non-negative; each replaces
        ``guidance.k_rep0``.
    radius_values : array_like, shape (B,)
        Protected radii ``b`` of the intruder and the UAV [m], finite and positive.
    encounters : sequence of CrossingEncounter
        The E encounters of each cell (default :data:`DEFAULT_ENCOUNTERS`).
    guidance : GuidanceLaw, optional
        The UAV's law apart from ``k_rep0``, a law that has one (default: the Cauchy
        law's defaults, which include the ``reference_radius`` scaling above 30 m).
    dt : float
        Simulation step [s] (default :data:`SENSITIVITY_DT`).
    workers : int
        Processes to fly the rows (one ``k_rep0`` each) in; 1 flies them here. The
        result does not depend on it.

    Returns
    -------
    SensitivityResult

    Examples
    --------
    >>> result = sensitivity_grid([30.0], [30.0], encounters=DEFAULT_ENCOUNTERS[:1])
    >>> result.success_rate.shape
    (1, 1)
    """
    k_array = _grid_values("k_rep0_values", k_rep0_values, allow_zero=True)
    radius_array = _grid_values("radius_values", radius_values, allow_zero=False)
    family = tuple(encounters)
    if not family:
        raise ValueError("encounters must hold at least one CrossingEncounter")
    if not all(isinstance(encounter, CrossingEncounter) for encounter in family):
        raise ValueError("encounters must all be CrossingEncounter objects")
    if not (math.isfinite(dt) and dt > 0.0):
        raise ValueError(f"dt must be finite and positive, got {dt!r}")
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ValueError(f"workers must be a positive integer, got {workers!r}")
    law = guidance or build_law()
    if "k_rep0" not in law_values(law):
        raise ValueError(
            f"the grid varies k_rep0, which the law {law.name!r} does not have (use a "
            "Cauchy law; k_rep0 = 0 flies it without repulsion)"
        )
    radii = tuple(float(radius) for radius in radius_array)
    tasks = [(float(k_rep0), radii, law, family, dt) for k_rep0 in k_array]
    if workers == 1 or len(tasks) == 1:
        rows = [_fly_row(task) for task in tasks]
    else:
        with worker_pool(min(workers, len(tasks))) as pool:
            rows = list(pool.map(_fly_row, tasks))
    reached = np.stack([row[0] for row in rows])
    ratio = np.stack([row[1] for row in rows])
    extra = np.stack([row[2] for row in rows])
    return SensitivityResult(
        k_rep0_values=_frozen(k_array),
        radius_values=_frozen(radius_array),
        encounters=family,
        reached=_frozen(reached),
        separation_ratio=_frozen(ratio),
        extra_path_length=_frozen(extra),
    )
