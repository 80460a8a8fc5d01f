"""The simulator: a two-phase step, all commands from one snapshot, then all agents move."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from wingfield.fields._vectors import FloatArray
from wingfield.guidance import GuidanceParams, guidance_step, initial_guidance_memory
from wingfield.models.fixed_wing import (
    FixedWingParams,
    FixedWingState,
    coordinated_turn_step,
    initial_state,
)
from wingfield.sim.scenario import Scenario
from wingfield.sim.trajectory import Trajectory

__all__ = ["ProgressCallback", "closest_point_on_segment", "simulate"]

#: Called after each step with (steps done, steps at most).
ProgressCallback = Callable[[int, int], None]


def closest_point_on_segment(start: FloatArray, end: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Closest approach to the origin of points moving linearly from ``start`` to ``end``.

    Parameters
    ----------
    start, end : ndarray, shape (..., 2)
        Relative positions at the two ends of a step [m].

    Returns
    -------
    distance : ndarray, shape (...)
        ``min over s in [0, 1] of |start + s (end - start)|`` [m].
    fraction : ndarray, shape (...)
        The ``s`` where it is reached (0 when the motion is zero).

    Examples
    --------
    >>> d, s = closest_point_on_segment(np.array([-10.0, 3.0]), np.array([10.0, 3.0]))
    >>> float(d), float(s)
    (3.0, 0.5)
    """
    motion = end - start
    length_squared = np.sum(motion * motion, axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        fraction = np.where(
            length_squared > 0.0, -np.sum(start * motion, axis=-1) / length_squared, 0.0
        )
    fraction = np.clip(fraction, 0.0, 1.0)
    closest = start + fraction[..., None] * motion
    return np.hypot(closest[..., 0], closest[..., 1]), fraction


def _entry_fraction(offset: FloatArray, motion: FloatArray, radius: FloatArray) -> FloatArray:
    """First fraction ``s`` of a step at which ``|offset + s motion|`` falls to ``radius``.

    0 where the step starts inside the radius; meaningful only where the step does come
    within it (the agents that arrive).
    """
    a = np.sum(motion * motion, axis=-1)
    b = np.sum(offset * motion, axis=-1)
    c = np.sum(offset * offset, axis=-1) - radius**2
    discriminant = np.maximum(b * b - a * c, 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        root = np.where(a > 0.0, (-b - np.sqrt(discriminant)) / a, 0.0)
    return np.where(c <= 0.0, 0.0, np.clip(root, 0.0, 1.0))


def _guidance_groups(scenario: Scenario) -> list[tuple[GuidanceParams, np.ndarray]]:
    groups: dict[GuidanceParams, list[int]] = {}
    for index, agent in enumerate(scenario.agents):
        groups.setdefault(agent.guidance, []).append(index)
    return [(params, np.array(indices)) for params, indices in groups.items()]


def _freeze(old: FixedWingState, new: FixedWingState, moving: np.ndarray) -> FixedWingState:
    return FixedWingState(
        np.where(moving[:, None], new.position, old.position),
        np.where(moving, new.course, old.course),
        np.where(moving, new.bank, old.bank),
        np.where(moving, new.roll_rate, old.roll_rate),
        old.airspeed,
    )


def simulate(
    scenario: Scenario,
    *,
    vehicle: FixedWingParams | None = None,
    progress: ProgressCallback | None = None,
) -> Trajectory:
    """Fly a scenario and return every sample.

    Each step computes every agent's command from the same snapshot (agents see each
    other and the obstacles where they are at the start of the step), holds it for
    ``dt``, then moves every agent and obstacle. An agent whose track within the step
    comes within its goal radius has arrived and leaves the simulation. The run ends at
    ``duration`` or when every agent has arrived.

    Parameters
    ----------
    scenario : Scenario
    vehicle : FixedWingParams, optional
        Vehicle model parameters (default: MATLAB's fixed-wing guidance model's).
    progress : callable, optional
        ``progress(done, total)`` after each step.

    Returns
    -------
    Trajectory
    """
    vehicle = vehicle or FixedWingParams()
    agents = scenario.agents
    n_agents = len(agents)
    n_obstacles = len(scenario.obstacles)
    dt = scenario.dt
    n_steps = max(1, math.ceil(scenario.duration / dt - 1e-9))

    start, goal, airspeed, goal_radius = scenario.agent_arrays(vehicle.gravity)
    obstacle_start, obstacle_velocity = scenario.obstacle_arrays()
    body_radius = scenario.body_radii()
    not_self = np.ones((n_agents, n_agents + n_obstacles), dtype=bool)
    not_self[np.arange(n_agents), np.arange(n_agents)] = False
    groups = _guidance_groups(scenario)

    state = initial_state(start, [a.initial_course() for a in agents], airspeed)
    samples = n_steps + 1
    position = np.empty((samples, n_agents, 2))
    course = np.empty((samples, n_agents))
    bank = np.empty((samples, n_agents))
    roll_rate = np.empty((samples, n_agents))
    commands = np.zeros((samples, n_agents))
    active_history = np.zeros((samples, n_agents), dtype=bool)
    obstacle_position = np.empty((samples, n_obstacles, 2))
    reached = np.zeros(n_agents, dtype=bool)
    time_to_goal = np.full(n_agents, np.nan)
    active = np.ones(n_agents, dtype=bool)
    memory = initial_guidance_memory(n_agents)  # what the guidance of every agent remembers

    def record(index: int, current: FixedWingState) -> None:
        position[index] = current.position
        course[index] = current.course
        bank[index] = current.bank
        roll_rate[index] = current.roll_rate
        active_history[index] = active
        obstacle_position[index] = obstacle_start + obstacle_velocity * (index * dt)

    record(0, state)
    last = n_steps
    for step in range(n_steps):
        time = step * dt
        velocity = state.velocity
        body_position = np.concatenate((state.position, obstacle_position[step]))
        body_velocity = np.concatenate((velocity, obstacle_velocity))
        counted = not_self & np.concatenate((active, np.ones(n_obstacles, dtype=bool)))[None, :]
        command = np.zeros(n_agents)
        for params, members in groups:
            flying = members[active[members]]
            if flying.size == 0:
                continue
            command[flying], remembered = guidance_step(
                state.position[flying],
                velocity[flying],
                state.course[flying],
                airspeed[flying],
                goal[flying],
                start[flying],
                body_position,
                body_velocity,
                body_radius,
                counted[flying],
                params,
                memory.select(flying),
                dt,
                gravity=vehicle.gravity,
            )
            memory = memory.replaced(flying, remembered)
        commands[step] = command
        moved = coordinated_turn_step(state, command, vehicle, dt)
        new_state = _freeze(state, moved, active)
        from_goal = state.position - goal
        distance, _ = closest_point_on_segment(from_goal, new_state.position - goal)
        arrived = active & (distance <= goal_radius)
        entry = _entry_fraction(from_goal, new_state.position - state.position, goal_radius)
        time_to_goal[arrived] = time + entry[arrived] * dt
        reached |= arrived
        state = new_state
        active = active & ~arrived
        record(step + 1, state)
        if progress is not None:
            progress(step + 1, n_steps)
        if not active.any():
            last = step + 1
            break
    commands[last] = commands[last - 1]
    keep = slice(0, last + 1)
    return Trajectory(
        scenario=scenario,
        time=np.arange(last + 1, dtype=np.float64) * dt,
        position=position[keep],
        course=course[keep],
        bank=bank[keep],
        roll_rate=roll_rate[keep],
        bank_command=commands[keep],
        active=active_history[keep],
        obstacle_position=obstacle_position[keep],
        reached=reached,
        time_to_goal=time_to_goal,
    )
