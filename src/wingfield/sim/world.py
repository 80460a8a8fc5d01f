"""The world a flight starts from: B independent runs of N UAVs and M obstacles, as arrays.

A :class:`World` is what every engine flies: one scenario (``B = 1``,
:meth:`World.from_scenario`) or a batch of campaign encounters of the same shape. It holds
the starts, goals and airspeeds of the UAVs, the obstacles' straight tracks, every body's
protected radius, how many steps each run lasts, and which guidance law and which vehicle
model each UAV slot runs (the same for every run). Runs never interact.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from wingfield.geometry import FloatArray
from wingfield.guidance.protocol import GuidanceLaw
from wingfield.models.protocol import VehicleModel
from wingfield.sim.scenario import Scenario

__all__ = ["IntArray", "ObstaclePath", "World", "groups"]

IntArray = NDArray[np.int64]


class ObstaclePath(NamedTuple):
    """Every obstacle's position and velocity at the start of each step, for worlds with
    recorded tracks (:class:`~wingfield.sim.track.RecordedTrack`).

    Attributes
    ----------
    position, velocity : ndarray, shape (B, M, P, 2)
        At time ``k dt`` for ``k = 0 .. P - 1`` [m], [m/s]; beyond ``P - 1`` each flies
        straight on at its last velocity. Between two steps a body moves in a straight
        line, as the separation metrics assume.
    """

    position: FloatArray
    velocity: FloatArray


def groups(items: Sequence[object]) -> tuple[tuple[object, IntArray], ...]:
    """Equal items and the indices that hold them, in the order they first appear."""
    found: dict[object, list[int]] = {}
    for index, item in enumerate(items):
        found.setdefault(item, []).append(index)
    return tuple((item, np.array(indices, dtype=np.int64)) for item, indices in found.items())


@dataclass(frozen=True)
class World:
    """B runs of N UAVs and M obstacles (arrays, batch axis first).

    Attributes
    ----------
    start, goal : ndarray, shape (B, N, 2)
        [m]; the desired path of each UAV is the straight line from its start to its goal.
    course : ndarray, shape (B, N)
        Initial course [rad].
    airspeed : ndarray, shape (B, N)
        [m/s]
    goal_radius : ndarray, shape (B, N)
        Arrival distance [m].
    radius : ndarray, shape (B, N + M)
        Protected radius of every body, UAVs first [m].
    obstacle_start, obstacle_velocity : ndarray, shape (B, M, 2)
        The obstacles' positions at time zero [m] and constant velocities [m/s].
    n_steps : ndarray of int64, shape (B,)
        Steps each run lasts at most.
    dt : float
        [s]
    laws : tuple of (GuidanceLaw, ndarray of int64)
        Each law and the UAV slots that run it.
    vehicles : tuple of (VehicleModel, ndarray of int64)
        Each vehicle model and the UAV slots that fly it.
    obstacle_path : ObstaclePath or None
        ``None``: every obstacle flies straight on from ``obstacle_start`` at
        ``obstacle_velocity``; otherwise (some replay a recorded track) every obstacle's
        position and velocity at each step, ``obstacle_start`` and ``obstacle_velocity``
        being those at time zero.
    """

    start: FloatArray
    goal: FloatArray
    course: FloatArray
    airspeed: FloatArray
    goal_radius: FloatArray
    radius: FloatArray
    obstacle_start: FloatArray
    obstacle_velocity: FloatArray
    n_steps: IntArray
    dt: float
    laws: tuple[tuple[GuidanceLaw, IntArray], ...]
    vehicles: tuple[tuple[VehicleModel, IntArray], ...]
    obstacle_path: ObstaclePath | None = None

    @classmethod
    def from_scenario(cls, scenario: Scenario) -> World:
        """The one run of a scenario (``B = 1``)."""
        agents = scenario.agents
        count = len(agents)
        obstacles = scenario.obstacles
        laws = groups([agent.guidance for agent in agents])
        vehicles = groups([agent.vehicle for agent in agents])
        return cls(
            start=np.array([a.start for a in agents], dtype=np.float64).reshape(1, count, 2),
            goal=np.array([a.goal for a in agents], dtype=np.float64).reshape(1, count, 2),
            course=np.array([[a.initial_course() for a in agents]], dtype=np.float64),
            airspeed=np.array([[a.airspeed for a in agents]], dtype=np.float64),
            goal_radius=np.array([[a.resolved_goal_radius() for a in agents]], dtype=np.float64),
            radius=scenario.body_radii()[None, :],
            obstacle_start=np.array([o.position for o in obstacles], dtype=np.float64).reshape(
                1, len(obstacles), 2
            ),
            obstacle_velocity=np.array([o.velocity for o in obstacles], dtype=np.float64).reshape(
                1, len(obstacles), 2
            ),
            n_steps=np.array([scenario.n_steps], dtype=np.int64),
            dt=scenario.dt,
            laws=laws,  # type: ignore[arg-type]
            vehicles=vehicles,  # type: ignore[arg-type]
            obstacle_path=_path(scenario),
        )

    @classmethod
    def stack(cls, worlds: Sequence[World]) -> World:
        """The runs of several worlds as one (in order), to be flown together.

        Raises
        ------
        ValueError
            When the worlds differ in shape (UAVs, obstacles), time step, or which law or
            vehicle model each UAV slot runs.
        """
        if not worlds:
            raise ValueError("stack needs at least one world")
        first = worlds[0]
        for index, world in enumerate(worlds[1:], start=1):
            shape = (world.n_agents, world.n_obstacles, world.dt)
            if shape != (first.n_agents, first.n_obstacles, first.dt):
                raise ValueError(
                    f"world {index} has {shape[0]} UAVs, {shape[1]} obstacles and "
                    f"dt {shape[2]:g} s, world 0 {first.n_agents}, {first.n_obstacles} and "
                    f"{first.dt:g} s: only worlds of one shape fly together"
                )
            if not (
                _same_slots(world.laws, first.laws) and _same_slots(world.vehicles, first.vehicles)
            ):
                raise ValueError(
                    f"world {index} runs other laws or vehicle models than world 0: only "
                    "worlds whose UAV slots run the same ones fly together"
                )

        def joined(name: str) -> Any:
            return np.concatenate([getattr(world, name) for world in worlds])

        path = None
        if any(world.obstacle_path is not None for world in worlds):
            samples = max(int(np.max(world.n_steps)) for world in worlds) + 2
            paths = [world.path_of(samples) for world in worlds]
            path = ObstaclePath(
                np.concatenate([item.position for item in paths]),
                np.concatenate([item.velocity for item in paths]),
            )
        return replace(
            first,
            start=joined("start"),
            goal=joined("goal"),
            course=joined("course"),
            airspeed=joined("airspeed"),
            goal_radius=joined("goal_radius"),
            radius=joined("radius"),
            obstacle_start=joined("obstacle_start"),
            obstacle_velocity=joined("obstacle_velocity"),
            n_steps=joined("n_steps"),
            obstacle_path=path,
        )

    @property
    def n_runs(self) -> int:
        """B."""
        return int(self.start.shape[0])

    @property
    def n_agents(self) -> int:
        """N, the UAVs of each run."""
        return int(self.start.shape[1])

    @property
    def n_obstacles(self) -> int:
        """M, the obstacles of each run."""
        return int(self.obstacle_start.shape[1])

    @property
    def n_bodies(self) -> int:
        """N + M."""
        return self.n_agents + self.n_obstacles

    def obstacle_position(self, step: int) -> FloatArray:
        """The obstacles' positions at the start of ``step`` ``(B, M, 2)`` [m]."""
        path = self.obstacle_path
        if path is None:
            result: FloatArray = self.obstacle_start + self.obstacle_velocity * (step * self.dt)
            return result
        last = path.position.shape[2] - 1
        if step <= last:
            return path.position[:, :, step]
        extrapolated: FloatArray = path.position[:, :, last] + path.velocity[:, :, last] * (
            (step - last) * self.dt
        )
        return extrapolated

    def obstacle_velocity_at(self, step: int) -> FloatArray:
        """The obstacles' velocities at the start of ``step`` ``(B, M, 2)`` [m/s]."""
        path = self.obstacle_path
        if path is None:
            return self.obstacle_velocity
        result: FloatArray = path.velocity[:, :, min(step, path.velocity.shape[2] - 1)]
        return result

    def path_of(self, samples: int) -> ObstaclePath:
        """Every obstacle's position and velocity at the first ``samples`` steps (the
        constant-velocity tracks too), as :class:`ObstaclePath`."""
        steps = np.arange(samples)
        if self.obstacle_path is not None and self.obstacle_path.position.shape[2] >= samples:
            return ObstaclePath(
                self.obstacle_path.position[:, :, :samples],
                self.obstacle_path.velocity[:, :, :samples],
            )
        position = np.stack([self.obstacle_position(int(step)) for step in steps], axis=2)
        velocity = np.stack([self.obstacle_velocity_at(int(step)) for step in steps], axis=2)
        return ObstaclePath(position, velocity)

    def select(self, rows: NDArray[np.intp]) -> World:
        """The runs ``rows`` only."""
        return replace(
            self,
            start=self.start[rows],
            goal=self.goal[rows],
            course=self.course[rows],
            airspeed=self.airspeed[rows],
            goal_radius=self.goal_radius[rows],
            radius=self.radius[rows],
            obstacle_start=self.obstacle_start[rows],
            obstacle_velocity=self.obstacle_velocity[rows],
            n_steps=self.n_steps[rows],
            obstacle_path=None
            if self.obstacle_path is None
            else ObstaclePath(*(values[rows] for values in self.obstacle_path)),
        )

    def with_law(self, law: GuidanceLaw) -> World:
        """The same world with every UAV running ``law``."""
        return replace(self, laws=((law, np.arange(self.n_agents, dtype=np.int64)),))


def _path(scenario: Scenario) -> ObstaclePath | None:
    """The per-step path of a scenario's obstacles, when any replays a recorded track."""
    obstacles = scenario.obstacles
    if all(obstacle.track is None for obstacle in obstacles):
        return None
    time = np.arange(scenario.n_steps + 2, dtype=np.float64) * scenario.dt
    position = np.stack([obstacle.position_at(time) for obstacle in obstacles])[None]
    velocity = np.stack([obstacle.velocity_at(time) for obstacle in obstacles])[None]
    return ObstaclePath(np.ascontiguousarray(position), np.ascontiguousarray(velocity))


def _same_slots(
    mine: tuple[tuple[object, IntArray], ...], theirs: tuple[tuple[object, IntArray], ...]
) -> bool:
    """Whether two ``(item, slots)`` groupings hold equal items on the same slots."""
    return len(mine) == len(theirs) and all(
        item == other and np.array_equal(slots, other_slots)
        for (item, slots), (other, other_slots) in zip(mine, theirs, strict=True)
    )
