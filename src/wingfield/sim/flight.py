"""The two-phase step, on the numpy engine: observe, command, move, arrive.

Each step computes every UAV's command from one snapshot of the world (UAVs see each
other and the obstacles where they are at the start of the step, through the world's
perception), then moves every UAV with its vehicle model, then lets those that came
within their goal radius during the step arrive: they leave the flight and are no longer
seen. Order never matters, as in RVO2's simulator. The runs of a :class:`World` never
interact: every array operation is elementwise along the run axis.

:class:`NumpyFlight` holds a world in flight and advances it one step at a time; each
step returns a :class:`StepRecord`, from which the simulator records trajectories and the
campaigns accumulate their metrics. The laws and the models are called on the flying
UAVs only, gathered from every run into one batch per law (and per model).
"""

from __future__ import annotations

from typing import Any, NamedTuple, Protocol

import numpy as np
from numpy.typing import NDArray

from wingfield.geometry import BoolArray, FloatArray, closest_approach, entry_fraction
from wingfield.guidance.protocol import GuidanceCommand, Observation
from wingfield.models.protocol import FixedWingState
from wingfield.sim.perception import Seen
from wingfield.sim.world import IntArray, World

__all__ = ["NeighbourSearch", "NumpyFlight", "Perception", "StepRecord", "initial_state"]


class Perception(Protocol):
    """What a flight asks of a perception: the tracks of every body, each step."""

    def observe(
        self, step: int, dt: float, body_position: FloatArray, body_velocity: FloatArray
    ) -> Seen:
        """What each UAV perceives at the start of ``step`` (see
        :meth:`wingfield.sim.perception.Tracks.observe`)."""
        ...  # pragma: no cover

    def select(self, rows: NDArray[np.intp]) -> Perception:
        """The perception of the runs ``rows`` only."""
        ...  # pragma: no cover


class NeighbourSearch(Protocol):
    """Which bodies each flying UAV considers (by default: all of them)."""

    def __call__(
        self, body_position: FloatArray, rows: IntArray, columns: IntArray
    ) -> tuple[IntArray, BoolArray]:
        """For the flying UAVs ``(rows, columns)``, indices ``(n, L)`` into the run's
        bodies ``(B, K, 2)`` and which of them hold a body."""
        ...  # pragma: no cover


class StepRecord(NamedTuple):
    """What one step of B runs did (arrays of the whole batch, run axis first).

    Attributes
    ----------
    step : int
        The step's index: it ran from ``step dt`` to ``(step + 1) dt``.
    alive : ndarray of bool, shape (B, N)
        The UAVs that flew the step.
    before, after : ndarray, shape (B, N, 2)
        Their positions at its start and end [m] (the others did not move).
    obstacles_before, obstacles_after : ndarray, shape (B, M, 2)
        The obstacles' positions at its start and end [m].
    bank_command : ndarray, shape (B, N)
        The bank command each flying UAV held over the step [rad] (0 for the others).
    bank : ndarray, shape (B, N)
        The bank angles at its end [rad].
    arrived : ndarray of bool, shape (B, N)
        The UAVs that reached their goal within the step.
    """

    step: int
    alive: BoolArray
    before: FloatArray
    after: FloatArray
    obstacles_before: FloatArray
    obstacles_after: FloatArray
    bank_command: FloatArray
    bank: FloatArray
    arrived: BoolArray


def _take(values: tuple[Any, ...], index: tuple[IntArray, IntArray]) -> Any:
    """The named tuple ``values`` with each array indexed by ``index``."""
    return type(values)(*(np.asarray(value)[index] for value in values))


def _put(values: tuple[Any, ...], index: tuple[IntArray, IntArray], new: tuple[Any, ...]) -> Any:
    """A copy of the named tuple ``values`` with ``new`` written at ``index``."""
    arrays = []
    for value, replacement in zip(values, new, strict=True):
        array = np.array(value, copy=True)
        array[index] = replacement
        arrays.append(array)
    return type(values)(*arrays)


def initial_state(world: World) -> FixedWingState:
    """The state of every UAV of every run at time zero, each from its own vehicle model."""
    size = (world.n_runs, world.n_agents)
    state = FixedWingState(
        np.zeros((*size, 2)),
        np.zeros(size),
        np.zeros(size),
        np.zeros(size),
        np.zeros(size),
        np.full(size, np.nan),
    )
    for model, members in world.vehicles:
        own = model.initial_state(
            world.start[:, members], world.course[:, members], world.airspeed[:, members]
        )
        index = (slice(None), members)
        state = _put(state, index, own)  # type: ignore[arg-type]
    return state


class NumpyFlight:
    """A world in flight on the numpy engine.

    Parameters
    ----------
    world : World
    perception : Perception, optional
        What the UAVs perceive of the bodies (``None``: the truth). The unmitigated law
        (``"none"``) is given the truth whatever this is: it looks at nothing.
    neighbours : NeighbourSearch, optional
        Which bodies each UAV considers (``None``: every body of its run).

    Attributes
    ----------
    state : FixedWingState
        Every UAV's state, arrays ``(B, N, ...)``.
    active : ndarray of bool, shape (B, N)
        The UAVs still flying toward their goals.
    reached : ndarray of bool, shape (B, N)
    time_to_goal : ndarray, shape (B, N)
        Arrival time [s], interpolated within the step; NaN where not reached.
    steps_done : int
        Steps flown.
    steps_flown : ndarray of int64, shape (B,)
        Steps each run flew (those with at least one UAV flying).
    """

    def __init__(
        self,
        world: World,
        *,
        perception: Perception | None = None,
        neighbours: NeighbourSearch | None = None,
    ) -> None:
        self.world = world
        self.perception = perception
        self.neighbours = neighbours
        size = (world.n_runs, world.n_agents)
        self.state = initial_state(world)
        self.memories: list[Any] = [
            law.initial_memory((world.n_runs, members.size)) for law, members in world.laws
        ]
        self.active: BoolArray = np.ones(size, dtype=bool)
        self.reached: BoolArray = np.zeros(size, dtype=bool)
        self.time_to_goal: FloatArray = np.full(size, np.nan)
        self.steps_done = 0
        self.steps_flown: NDArray[np.int64] = np.zeros(world.n_runs, dtype=np.int64)
        self._not_self = np.ones((world.n_agents, world.n_bodies), dtype=bool)
        self._not_self[np.arange(world.n_agents), np.arange(world.n_agents)] = False

    def select(self, rows: NDArray[np.intp]) -> NumpyFlight:
        """The flight of the runs ``rows`` only, as it stands (runs never interact)."""
        chosen = NumpyFlight.__new__(NumpyFlight)
        chosen.world = self.world.select(rows)
        chosen.perception = None if self.perception is None else self.perception.select(rows)
        chosen.neighbours = self.neighbours
        chosen.state = type(self.state)(*(value[rows] for value in self.state))
        chosen.memories = [
            type(memory)(*(value[rows] for value in memory)) for memory in self.memories
        ]
        chosen.active = self.active[rows]
        chosen.reached = self.reached[rows]
        chosen.time_to_goal = self.time_to_goal[rows]
        chosen.steps_done = self.steps_done
        chosen.steps_flown = self.steps_flown[rows]
        chosen._not_self = self._not_self
        return chosen

    @property
    def alive(self) -> BoolArray:
        """The UAVs that fly the next step: active, in runs that have not ended."""
        result: BoolArray = self.active & (self.steps_done < self.world.n_steps)[:, None]
        return result

    def _observation(
        self,
        index: tuple[IntArray, IntArray],
        bodies: tuple[FloatArray, FloatArray, BoolArray],
        seen: Seen | None,
    ) -> Observation:
        rows, columns = index
        body_position, body_velocity, body_active = bodies
        state = self.state
        mask = body_active[rows] & self._not_self[columns]
        if seen is not None:
            position = seen.position[rows, columns]
            velocity = seen.velocity[rows, columns]
            mask = mask & seen.mask[rows, columns]
        else:
            position = body_position[rows]
            velocity = body_velocity[rows]
        radius = self.world.radius[rows]
        if self.neighbours is not None:
            near, valid = self.neighbours(body_position, rows, columns)
            pick = np.arange(rows.size)[:, None]
            position = position[pick, near]
            velocity = velocity[pick, near]
            radius = radius[pick, near]
            mask = mask[pick, near] & valid
        return Observation(
            position=state.position[index],
            velocity=state.velocity[index],
            goal=self.world.goal[index],
            path_start=self.world.start[index],
            body_position=position,
            body_velocity=velocity,
            body_radius=radius,
            body_mask=mask,
        )

    def advance(self, steps: int) -> None:
        """Fly ``steps`` steps, one after the other."""
        if steps < 0:
            raise ValueError(f"steps must be at least 0, got {steps}")
        for _ in range(steps):
            self.step()

    def step(self) -> StepRecord:
        """Fly one step of every run; return what it did."""
        world = self.world
        step = self.steps_done
        dt = world.dt
        alive = self.alive
        self.steps_flown += np.any(alive, axis=1)
        state = self.state
        obstacles_before = world.obstacle_position(step)
        ones = np.ones((world.n_runs, world.n_obstacles), dtype=bool)
        bodies = (
            np.concatenate((state.position, obstacles_before), axis=1),
            np.concatenate((state.velocity, world.obstacle_velocity_at(step)), axis=1),
            np.concatenate((self.active, ones), axis=1),
        )
        seen = None
        if self.perception is not None and any(law.name != "none" for law, _ in world.laws):
            seen = self.perception.observe(step, dt, bodies[0], bodies[1])
        # every command from the same snapshot
        course = np.zeros(alive.shape)
        authority = np.zeros(alive.shape)
        for group, (law, members) in enumerate(world.laws):
            rows, slots = np.nonzero(alive[:, members])
            if rows.size == 0:
                continue
            index = (rows, members[slots])
            observation = self._observation(index, bodies, None if law.name == "none" else seen)
            memory = _take(self.memories[group], (rows, slots))
            command, memory = law.command(observation, memory, dt)
            course[index] = command.course
            authority[index] = command.authority
            self.memories[group] = _put(self.memories[group], (rows, slots), memory)
        # then every UAV moves
        moved = state
        for model, members in world.vehicles:
            rows, slots = np.nonzero(alive[:, members])
            if rows.size == 0:
                continue
            index = (rows, members[slots])
            own = model.step(
                _take(state, index), GuidanceCommand(course[index], authority[index]), dt
            )
            moved = _put(moved, index, own)
        # and arrives where its track within the step comes within the goal radius
        from_goal = state.position - world.goal
        distance, _ = closest_approach(from_goal, moved.position - world.goal)
        arrived = alive & (distance <= world.goal_radius)
        if arrived.any():
            entry = entry_fraction(from_goal, moved.position - state.position, world.goal_radius)
            self.time_to_goal = np.where(arrived, step * dt + entry * dt, self.time_to_goal)
            self.reached = self.reached | arrived
        self.state = moved
        self.active = self.active & ~arrived
        self.steps_done = step + 1
        return StepRecord(
            step=step,
            alive=alive,
            before=state.position,
            after=moved.position,
            obstacles_before=obstacles_before,
            obstacles_after=world.obstacle_position(step + 1),
            bank_command=np.where(alive, moved.bank_command, 0.0),
            bank=moved.bank,
            arrived=arrived,
        )
