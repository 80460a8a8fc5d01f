"""Scenarios: the validated description of one encounter that the simulator flies.

These are plain frozen dataclasses: files are parsed into them at the edge
(:mod:`wingfield.io.scenario_file`); the simulator never sees a dict from a file.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from wingfield._validation import require_finite, require_positive
from wingfield.guidance import GuidanceParams

__all__ = ["DEFAULT_DT", "AgentSpec", "ObstacleSpec", "Scenario"]

#: The default simulation step [s].
DEFAULT_DT = 0.05


def _vector(name: str, value: tuple[float, float]) -> None:
    if len(value) != 2:
        raise ValueError(f"{name} must have 2 components, got {len(value)}")
    for component in value:
        require_finite(name, component)


@dataclass(frozen=True, kw_only=True)
class AgentSpec:
    """A cooperative UAV: it runs its guidance law and the others see it as an obstacle.

    Parameters
    ----------
    id : str
        Unique name.
    start, goal : tuple of float
        ENU positions [m].
    airspeed : float
        [m/s], positive and constant.
    protected_radius : float
        ``b`` that the others' fields use for this UAV [m], positive.
    course : float or None
        Initial course [rad]; ``None``: toward the goal.
    goal_radius : float or None
        Arrival distance [m]; ``None``: the default of :meth:`resolved_goal_radius`.
    guidance : GuidanceParams
        The law this UAV runs.
    """

    id: str
    start: tuple[float, float]
    goal: tuple[float, float]
    airspeed: float
    protected_radius: float
    course: float | None = None
    goal_radius: float | None = None
    guidance: GuidanceParams = field(default_factory=GuidanceParams)

    def __post_init__(self) -> None:
        _vector("start", self.start)
        _vector("goal", self.goal)
        require_positive("airspeed", self.airspeed)
        require_positive("protected_radius", self.protected_radius)
        if self.course is not None:
            require_finite("course", self.course)
        if self.goal_radius is not None:
            require_positive("goal_radius", self.goal_radius)

    def initial_course(self) -> float:
        """The initial course [rad]: as given, or toward the goal."""
        if self.course is not None:
            return self.course
        return math.atan2(self.goal[1] - self.start[1], self.goal[0] - self.start[0])

    def resolved_goal_radius(self, gravity: float = 9.80665) -> float:
        """Arrival distance [m].

        By default, the UAV's tightest turn radius at its bank limit,
        ``V^2 / (g tan(max_bank))``, and no less than 10 m: a fixed-wing UAV cannot stop
        on a point, and a goal closer than one turn radius to its track can only be
        circled.
        """
        if self.goal_radius is not None:
            return self.goal_radius
        turn_radius = self.airspeed**2 / (gravity * math.tan(self.guidance.max_bank))
        return max(10.0, turn_radius)


@dataclass(frozen=True, kw_only=True)
class ObstacleSpec:
    """A body that does not avoid: static, or non-cooperative at constant velocity.

    Parameters
    ----------
    id : str
        Unique name.
    position : tuple of float
        ENU position at time zero [m].
    velocity : tuple of float
        [m/s]; zero for a static obstacle.
    protected_radius : float
        ``b`` of its field [m], positive.
    """

    id: str
    position: tuple[float, float]
    velocity: tuple[float, float] = (0.0, 0.0)
    protected_radius: float = 10.0

    def __post_init__(self) -> None:
        _vector("position", self.position)
        _vector("velocity", self.velocity)
        require_positive("protected_radius", self.protected_radius)


@dataclass(frozen=True, kw_only=True)
class Scenario:
    """One encounter: agents, obstacles, how long and how finely to fly it.

    Parameters
    ----------
    name : str
    duration : float
        Longest simulated time [s].
    dt : float
        Guidance and integration step [s] (default :data:`DEFAULT_DT`).
    agents : tuple of AgentSpec
        At least one.
    obstacles : tuple of ObstacleSpec
    description : str
    """

    name: str
    duration: float
    agents: tuple[AgentSpec, ...]
    obstacles: tuple[ObstacleSpec, ...] = ()
    dt: float = DEFAULT_DT
    description: str = ""

    def __post_init__(self) -> None:
        require_positive("duration", self.duration)
        require_positive("dt", self.dt)
        if self.dt > self.duration:
            raise ValueError(f"dt ({self.dt}) must not exceed duration ({self.duration})")
        if not self.agents:
            raise ValueError("a scenario needs at least one agent")
        ids = [agent.id for agent in self.agents] + [obstacle.id for obstacle in self.obstacles]
        duplicates = sorted({name for name in ids if ids.count(name) > 1})
        if duplicates:
            raise ValueError(f"ids must be unique, repeated: {', '.join(duplicates)}")

    @property
    def body_ids(self) -> tuple[str, ...]:
        """Ids of all bodies: the agents first, then the obstacles."""
        return tuple(a.id for a in self.agents) + tuple(o.id for o in self.obstacles)

    def agent_arrays(
        self, gravity: float = 9.80665
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The agents as arrays: starts and goals ``(N, 2)`` [m], airspeeds ``(N,)``
        [m/s] and goal radii ``(N,)`` [m] (for ``gravity`` [m/s^2])."""
        agents = self.agents
        return (
            np.array([a.start for a in agents], dtype=np.float64).reshape(len(agents), 2),
            np.array([a.goal for a in agents], dtype=np.float64).reshape(len(agents), 2),
            np.array([a.airspeed for a in agents], dtype=np.float64),
            np.array([a.resolved_goal_radius(gravity) for a in agents], dtype=np.float64),
        )

    def obstacle_arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """The obstacles' start positions and velocities, ``(M, 2)`` each [m], [m/s]."""
        count = len(self.obstacles)
        return (
            np.array([o.position for o in self.obstacles], dtype=np.float64).reshape(count, 2),
            np.array([o.velocity for o in self.obstacles], dtype=np.float64).reshape(count, 2),
        )

    def body_radii(self) -> np.ndarray:
        """Protected radii of all bodies, agents first ``(N + M,)`` [m]."""
        return np.array(
            [a.protected_radius for a in self.agents]
            + [o.protected_radius for o in self.obstacles],
            dtype=np.float64,
        )
