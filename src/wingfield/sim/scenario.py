"""Scenarios: the validated description of one encounter that the simulator flies.

These are frozen dataclasses whose fields declare their constraints
(:mod:`wingfield.validation`); files are parsed into them at the edge
(:mod:`wingfield.io.scenario_file`), and the library gets the same checks when it builds
them directly. The simulator never sees a dict from a file.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from wingfield.geometry import FloatArray
from wingfield.guidance.protocol import GuidanceLaw
from wingfield.guidance.registry import build_law, law_entry, with_changes
from wingfield.models.protocol import VehicleModel
from wingfield.models.registry import build_vehicle, vehicle_entry, vehicle_with_changes
from wingfield.sim.track import RecordedTrack
from wingfield.validation import FieldError, check_fields, quantity, text, vector

__all__ = [
    "COORDINATE_LIMIT",
    "DEFAULT_AGENT_RADIUS",
    "DEFAULT_AIRSPEED",
    "DEFAULT_DT",
    "MAX_STEPS",
    "MIN_AIRSPEED",
    "MIN_GOAL_RADIUS",
    "SPEED_LIMIT",
    "AgentSpec",
    "ObstacleSpec",
    "Scenario",
    "default_goal_radius",
    "split_guidance",
]

#: The default simulation step [s].
DEFAULT_DT = 0.05
#: Airspeed of an agent that names none [m/s].
DEFAULT_AIRSPEED = 15.0
#: Protected radius of an agent that names none [m].
DEFAULT_AGENT_RADIUS = 30.0
#: The smallest default arrival radius [m].
MIN_GOAL_RADIUS = 10.0


#: How far an obstacle's position (and velocity) may lie from its track's at time zero
#: [m] ([m/s]): what the file's decimals round off.
_TRACK_TOLERANCE = 1e-6

#: The most steps a scenario may last.
MAX_STEPS = 1e9
#: The largest coordinate of a position [m]: 1000 km from the origin of the local ENU
#: frame, beyond which a flat local frame stops meaning anything.
COORDINATE_LIMIT = 1e6
#: The largest speed of a body, per component of a velocity and as an airspeed [m/s].
SPEED_LIMIT = 1e3
#: The slowest airspeed of a UAV [m/s]: below it no fixed-wing flies (and turn rates
#: g tan(bank) / V overflow).
MIN_AIRSPEED = 1.0


def default_goal_radius(vehicle: VehicleModel, airspeed: float) -> float:
    """The arrival distance of a UAV that names none [m]: its tightest turn radius, and no
    less than :data:`MIN_GOAL_RADIUS`. A fixed-wing UAV cannot stop on a point, and a goal
    closer than one turn radius to its track can only be circled."""
    return max(MIN_GOAL_RADIUS, float(vehicle.turn_radius(airspeed)))


def split_guidance(
    method: str, model: str, values: Mapping[str, Any]
) -> tuple[dict[str, Any], dict[str, Any]]:
    """Flat guidance values (SI) split between the law ``method`` and the stages of the
    vehicle ``model`` (its heading-to-bank autopilot): a name both take (such as
    ``jitter_suppression``) goes to both.

    Raises
    ------
    ValueError
        For a value that neither takes.
    """
    law_fields = set(law_entry(method).field_names())
    stage_fields = set(vehicle_entry(model).stage_field_names())
    unknown = sorted(set(values) - law_fields - stage_fields)
    if unknown:
        raise ValueError(
            f"method {method!r} on vehicle model {model!r} takes no parameter {', '.join(unknown)}"
        )
    law_values = {key: value for key, value in values.items() if key in law_fields}
    stage_values = {key: value for key, value in values.items() if key in stage_fields}
    return law_values, stage_values


def _default_law() -> GuidanceLaw:
    law: GuidanceLaw = build_law()
    return law


def _default_vehicle() -> VehicleModel:
    vehicle: VehicleModel = build_vehicle()
    return vehicle


@dataclass(frozen=True, kw_only=True)
class AgentSpec:
    """A cooperative UAV: it runs its guidance law and the others see it as an obstacle.

    Parameters
    ----------
    id : str
        Unique name.
    start, goal : tuple of float
        ENU positions [m], each coordinate within :data:`COORDINATE_LIMIT`.
    airspeed : float
        [m/s], from :data:`MIN_AIRSPEED` to :data:`SPEED_LIMIT`, constant (default
        :data:`DEFAULT_AIRSPEED`).
    protected_radius : float
        ``b`` that the others' fields use for this UAV [m], positive, at most
        :data:`COORDINATE_LIMIT` (default :data:`DEFAULT_AGENT_RADIUS`).
    course : float or None
        Initial course [rad]; ``None``: toward the goal.
    goal_radius : float or None
        Arrival distance [m]; ``None``: the default of :meth:`resolved_goal_radius`.
    guidance : GuidanceLaw
        The law this UAV runs (default: the Cauchy law with its defaults).
    vehicle : VehicleModel
        How it flies (default: the kinematic coordinated-turn model).
    """

    id: str = text()
    start: tuple[float, float] = vector(limit=COORDINATE_LIMIT)
    goal: tuple[float, float] = vector(limit=COORDINATE_LIMIT)
    airspeed: float = quantity(DEFAULT_AIRSPEED, unit="m/s", low=MIN_AIRSPEED, high=SPEED_LIMIT)
    protected_radius: float = quantity(
        DEFAULT_AGENT_RADIUS, unit="m", low=0.0, high=COORDINATE_LIMIT, low_open=True
    )
    course: float | None = quantity(None, unit="rad", file_name="heading", optional=True)
    goal_radius: float | None = quantity(None, unit="m", low=0.0, low_open=True, optional=True)
    guidance: GuidanceLaw = field(default_factory=_default_law)
    vehicle: VehicleModel = field(default_factory=_default_vehicle)

    def __post_init__(self) -> None:
        check_fields(self)

    def with_guidance(self, changes: Mapping[str, Any]) -> AgentSpec:
        """This agent with some guidance parameters changed (field names, SI units), the
        law's and its vehicle autopilot's alike (see :func:`split_guidance`); ``"method"``
        switches the law, keeping every parameter the new law also has."""
        method = str(changes.get("method", self.guidance.name))
        flat = {key: value for key, value in changes.items() if key != "method"}
        law_values, stage_values = split_guidance(method, self.vehicle.name, flat)
        law = with_changes(self.guidance, {"method": method, **law_values})
        vehicle = vehicle_with_changes(self.vehicle, stage_values)
        return replace(self, guidance=law, vehicle=vehicle)

    def initial_course(self) -> float:
        """The initial course [rad]: as given, or toward the goal."""
        if self.course is not None:
            return self.course
        return math.atan2(self.goal[1] - self.start[1], self.goal[0] - self.start[0])

    def resolved_goal_radius(self) -> float:
        """Arrival distance [m]: as given, or :func:`default_goal_radius`."""
        if self.goal_radius is not None:
            return self.goal_radius
        return default_goal_radius(self.vehicle, self.airspeed)


@dataclass(frozen=True, kw_only=True)
class ObstacleSpec:
    """A body that does not avoid: static, non-cooperative at constant velocity, or
    replaying a recorded track.

    Parameters
    ----------
    id : str
        Unique name.
    position : tuple of float
        ENU position at time zero [m], each coordinate within :data:`COORDINATE_LIMIT`.
    velocity : tuple of float
        [m/s] at time zero, each component within :data:`SPEED_LIMIT`; zero for a static
        obstacle.
    protected_radius : float
        ``b`` of its field [m], positive, at most :data:`COORDINATE_LIMIT`; required, as
        in scenario files.
    track : RecordedTrack or None
        ``None``: it flies straight on at ``velocity``; otherwise it replays this track,
        and ``position`` and ``velocity`` must be the track's at time zero.
    """

    id: str = text()
    position: tuple[float, float] = vector(limit=COORDINATE_LIMIT)
    velocity: tuple[float, float] = vector((0.0, 0.0), unit="m/s", limit=SPEED_LIMIT)
    protected_radius: float = quantity(unit="m", low=0.0, high=COORDINATE_LIMIT, low_open=True)
    track: RecordedTrack | None = None

    def __post_init__(self) -> None:
        check_fields(self)
        if self.track is None:
            return
        for name, value in (
            ("position", self.track.position_at(0.0)),
            ("velocity", self.track.velocity_at(0.0)),
        ):
            given = np.asarray(getattr(self, name))
            if not np.allclose(given, value, rtol=0.0, atol=_TRACK_TOLERANCE):
                raise FieldError(
                    name,
                    list(getattr(self, name)),
                    f"must be the recorded track's at time zero, {np.round(value, 6).tolist()}",
                )

    @property
    def static(self) -> bool:
        """Whether it stands still."""
        return self.track is None and self.velocity == (0.0, 0.0)

    def top_speed(self) -> float:
        """Its largest speed [m/s]: along its recorded track, or its constant one."""
        if self.track is not None:
            return self.track.top_speed()
        return math.hypot(*self.velocity)

    def position_at(self, time: FloatArray) -> FloatArray:
        """Its positions ``(T, 2)`` [m] at times ``(T,)`` [s]."""
        at = np.asarray(time, dtype=np.float64)
        if self.track is not None:
            return self.track.position_at(at)
        result: FloatArray = np.asarray(self.position) + np.multiply.outer(at, self.velocity)
        return result

    def velocity_at(self, time: FloatArray) -> FloatArray:
        """Its velocities ``(T, 2)`` [m/s] at times ``(T,)`` [s]."""
        at = np.asarray(time, dtype=np.float64)
        if self.track is not None:
            return self.track.velocity_at(at)
        return np.broadcast_to(np.asarray(self.velocity, dtype=np.float64), (*at.shape, 2))


@dataclass(frozen=True, kw_only=True)
class Scenario:
    """One encounter: agents, obstacles, how long and how finely to fly it.

    Besides each field's own constraints, a scenario's ids are unique, its ``dt`` does not
    exceed its duration nor :meth:`longest_step`, no agent starts inside an obstacle
    (a moving one where it is at t = 0) or ends inside a static one, and none starts
    closer to another than the larger of their protected radii.

    Parameters
    ----------
    name : str
    duration : float
        Longest simulated time [s].
    agents : tuple of AgentSpec
        At least one.
    obstacles : tuple of ObstacleSpec
    dt : float
        Guidance and integration step [s] (default :data:`DEFAULT_DT`).
    description : str
    """

    name: str = text()
    duration: float = quantity(unit="s", low=0.0, low_open=True)
    agents: tuple[AgentSpec, ...] = ()
    obstacles: tuple[ObstacleSpec, ...] = ()
    dt: float = quantity(DEFAULT_DT, unit="s", low=0.0, low_open=True)
    description: str = text("", required=False, multiline=True)

    def __post_init__(self) -> None:
        check_fields(self)
        if self.dt > self.duration:
            raise FieldError("dt", self.dt, f"must not exceed duration ({self.duration:g})")
        if not self.agents:
            raise FieldError("agents", (), "needs at least one agent")
        if self.duration / self.dt > MAX_STEPS:
            raise FieldError(
                "duration",
                self.duration,
                f"gives {self.duration / self.dt:.3g} steps of {self.dt:g} s; at most "
                f"{MAX_STEPS:.0e}",
            )
        self._check_ids()
        self._check_step()
        self._check_geometry()

    def recorded_samples(self) -> float:
        """Samples a recorded flight holds: ``(steps + 1)`` times the bodies."""
        return (self.duration / self.dt + 1.0) * (len(self.agents) + len(self.obstacles))

    def _check_ids(self) -> None:
        seen: dict[str, str] = {}
        paths = [f"agents[{i}]" for i in range(len(self.agents))]
        paths += [f"obstacles[{i}]" for i in range(len(self.obstacles))]
        for path, body_id in zip(paths, self.body_ids, strict=True):
            if body_id in seen:
                raise FieldError(f"{path}.id", body_id, f"repeats the id of {seen[body_id]}")
            seen[body_id] = path

    def longest_step(self) -> float:
        """The longest ``dt`` that samples every encounter of this scenario [s].

        Two bodies closing at their top speeds cover at most the smallest protected
        radius in one step, so a pass through a protected disc is seen in at least one
        sample; and a UAV covers at most its goal radius, so it cannot step over its goal.
        """
        speeds = [agent.airspeed for agent in self.agents]
        speeds += [obstacle.top_speed() for obstacle in self.obstacles]
        fastest = int(np.argmax(speeds[: len(self.agents)]))
        others = speeds[:fastest] + speeds[fastest + 1 :]
        closing = speeds[fastest] + max(others, default=0.0)
        radius = float(self.body_radii().min())
        limits = [radius / closing]
        limits += [agent.resolved_goal_radius() / agent.airspeed for agent in self.agents]
        return min(limits)

    def _check_step(self) -> None:
        longest = self.longest_step()
        if self.dt > longest:
            raise FieldError(
                "dt",
                self.dt,
                f"is too long a step for this scenario's speeds and radii: at most "
                f"{longest:.3g} s, so that two bodies closing at full speed cover no more "
                "than the smallest protected radius, and a UAV no more than its goal "
                "radius, in one step",
            )

    def _check_geometry(self) -> None:
        ends = np.array([(agent.start, agent.goal) for agent in self.agents], dtype=np.float64)
        for number, agent in enumerate(self.agents):
            reach = agent.resolved_goal_radius()
            apart = math.hypot(agent.goal[0] - agent.start[0], agent.goal[1] - agent.start[1])
            if apart <= reach:
                raise FieldError(
                    f"agents[{number}].goal",
                    list(agent.goal),
                    f"lies {apart:.3g} m from the start, within the goal radius {reach:.3g} m: "
                    "the UAV would arrive before it flies",
                )
        if self.obstacles:
            centres = np.array([obstacle.position for obstacle in self.obstacles], dtype=float)
            radii = np.array([obstacle.protected_radius for obstacle in self.obstacles])
            # (agent, start or goal, obstacle), searched in that order for the first inside;
            # a moving obstacle only where it is at t = 0, at the starts
            gap = np.hypot(*np.moveaxis(ends[:, :, None] - centres, -1, 0))
            inside = gap < radii
            inside[:, 1] &= np.array([obstacle.static for obstacle in self.obstacles])
            if inside.any():
                index, which, hit = np.unravel_index(int(np.argmax(inside)), inside.shape)
                obstacle = self.obstacles[hit]
                key = ("start", "goal")[which]
                kind = "static obstacle" if obstacle.static else "moving obstacle"
                when = "" if obstacle.static else " at t = 0"
                raise FieldError(
                    f"agents[{index}].{key}",
                    list(getattr(self.agents[index], key)),
                    f"lies inside {kind} {obstacle.id!r}{when}: {gap[index, which, hit]:.3g} m "
                    f"from its centre, protected radius {obstacle.protected_radius:.3g} m",
                )
        if len(self.agents) < 2:
            return
        from scipy.spatial import cKDTree

        starts = ends[:, 0]
        radius = np.array([agent.protected_radius for agent in self.agents])
        pairs = cKDTree(starts).query_pairs(float(radius.max()), output_type="ndarray")
        if pairs.size == 0:
            return
        first, second = pairs[:, 0], pairs[:, 1]
        distance = np.hypot(*(starts[second] - starts[first]).T)
        needed = np.maximum(radius[first], radius[second])
        close = np.flatnonzero(distance < needed)
        if close.size:
            # the first pair in reading order: the latest agent of the lowest pair
            worst = close[np.lexsort((first[close], second[close]))[0]]
            later = self.agents[second[worst]]
            raise FieldError(
                f"agents[{second[worst]}].start",
                list(later.start),
                f"lies {distance[worst]:.3g} m from the start of "
                f"{self.agents[first[worst]].id!r}, closer than the larger protected radius "
                f"{needed[worst]:.3g} m",
            )

    @property
    def body_ids(self) -> tuple[str, ...]:
        """Ids of all bodies: the agents first, then the obstacles."""
        return tuple(a.id for a in self.agents) + tuple(o.id for o in self.obstacles)

    @property
    def n_steps(self) -> int:
        """Steps of ``dt`` the scenario lasts at most."""
        return max(1, math.ceil(self.duration / self.dt - 1e-9))

    def body_radii(self) -> FloatArray:
        """Protected radii of all bodies, agents first ``(N + M,)`` [m]."""
        return np.array(
            [a.protected_radius for a in self.agents]
            + [o.protected_radius for o in self.obstacles],
            dtype=np.float64,
        )
