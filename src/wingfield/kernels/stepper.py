"""A compiled simulator: the same two-phase step as :func:`wingfield.sim.simulate`.

:func:`simulate_compiled` flies a :class:`~wingfield.sim.Scenario` and returns the same
:class:`~wingfield.sim.Trajectory` as :func:`~wingfield.sim.simulate`: every agent's
command from one snapshot, the coordinated-turn model in sub-steps of at most
``max_substep`` (the roll loop's 2x2 transition matrix is computed once per ``dt`` in
Python and passed in), arrival on the step's track, arrived agents frozen and no longer
seen. Without a cutoff it agrees with ``simulate`` to rounding (tested: 1e-9 m on small
scenarios); with ``cutoff_tolerance`` each agent sees only the bodies within the cutoff
of :mod:`wingfield.kernels.cutoff`, found with the cell grid of
:mod:`wingfield.kernels.neighbours`, and the force of every ignored body is below that
fraction of its peak.

:class:`CompiledSwarm` is the engine underneath, usable without recording samples (for
thousands of agents); it also counts separation violations as :mod:`wingfield.metrics`
defines them. :func:`fly_encounters` flies a batch of independent small encounters in
parallel, each to its end.

Supported guidance: ``method`` ``"cauchy"`` or ``"none"``, ``attraction`` ``"bounded"`` or
``"linear"``; any other setting raises ``ValueError``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numba import njit, prange
from numpy.typing import NDArray

from wingfield.angles import wrap_angle
from wingfield.fields._vectors import FloatArray
from wingfield.guidance import GuidanceParams
from wingfield.kernels import _step
from wingfield.kernels._step import (
    PARAMETER_COLUMNS,
    advance_agent,
    agent_force,
    arrival,
    bank_from_force,
    segment_distance,
)
from wingfield.kernels.cutoff import cutoff_radius
from wingfield.kernels.neighbours import build_cell_grid
from wingfield.models.fixed_wing import FixedWingParams, roll_transition_matrix
from wingfield.sim.scenario import Scenario
from wingfield.sim.trajectory import Trajectory

__all__ = [
    "CompiledSwarm",
    "EncounterBatch",
    "fly_encounters",
    "guidance_parameter_row",
    "simulate_compiled",
]

_REASSOCIATE = {"reassoc", "contract"}
BoolArray = NDArray[np.bool_]
IntArray = NDArray[np.int64]


def guidance_parameter_row(params: GuidanceParams) -> FloatArray:
    """The kernel's row of parameters for one guidance law.

    Raises
    ------
    ValueError
        For a law the compiled engine does not implement.
    """
    if params.method not in ("cauchy", "none"):
        raise ValueError(
            f"the compiled engine supports method 'cauchy' or 'none', got {params.method!r}"
        )
    if params.attraction not in ("bounded", "linear"):
        raise ValueError(
            "the compiled engine supports attraction 'bounded' or 'linear', "
            f"got {params.attraction!r}"
        )
    row = np.zeros(PARAMETER_COLUMNS)
    row[_step.P_LINEAR] = 1.0 if params.attraction == "linear" else 0.0
    row[_step.P_K_ATT] = params.k_att
    row[_step.P_MAX_ATTRACTION] = params.max_attraction
    row[_step.P_K_REP0] = params.k_rep0
    row[_step.P_GAMMA] = params.gamma
    row[_step.P_GRADIENT] = 1.0 if params.form == "gradient" else 0.0
    row[_step.P_BAND] = params.tie_break_band if params.head_on_tie_break else 0.0
    row[_step.P_REFERENCE_RADIUS] = params.reference_radius
    row[_step.P_HEADING_GAIN] = params.heading_gain
    row[_step.P_MAX_BANK] = params.max_bank
    row[_step.P_REPEL] = 1.0 if params.method == "cauchy" else 0.0
    return row


@njit(cache=True, parallel=True, fastmath=_REASSOCIATE)
def _commands(
    position: FloatArray,
    course: FloatArray,
    airspeed: FloatArray,
    goal: FloatArray,
    active: BoolArray,
    params: FloatArray,
    agent_radius: FloatArray,
    agent_cutoff_squared: FloatArray,
    obstacle_position: FloatArray,
    obstacle_velocity: FloatArray,
    obstacle_radius: FloatArray,
    obstacle_cutoff_squared: FloatArray,
    use_grid: bool,
    cell_start: IntArray,
    order: IntArray,
    origin_x: float,
    origin_y: float,
    cell_size: float,
    columns: int,
    rows: int,
    gravity: float,
) -> FloatArray:
    count = position.shape[0]
    x = np.empty(count)
    y = np.empty(count)
    vx = np.empty(count)
    vy = np.empty(count)
    for agent in prange(count):
        x[agent] = position[agent, 0]
        y[agent] = position[agent, 1]
        vx[agent] = airspeed[agent] * math.cos(course[agent])
        vy[agent] = airspeed[agent] * math.sin(course[agent])
    command = np.zeros(count)
    for agent in prange(count):
        if not active[agent]:
            continue
        force_x, force_y = agent_force(
            agent,
            x,
            y,
            vx,
            vy,
            goal,
            active,
            params,
            agent_radius,
            agent_cutoff_squared,
            obstacle_position,
            obstacle_velocity,
            obstacle_radius,
            obstacle_cutoff_squared,
            use_grid,
            cell_start,
            order,
            origin_x,
            origin_y,
            cell_size,
            columns,
            rows,
        )
        command[agent] = bank_from_force(
            force_x,
            force_y,
            vx[agent],
            vy[agent],
            course[agent],
            airspeed[agent],
            params[agent, _step.P_HEADING_GAIN],
            params[agent, _step.P_MAX_BANK],
            gravity,
        )
    return command


@njit(cache=True, parallel=True)
def _advance(
    position: FloatArray,
    course: FloatArray,
    bank: FloatArray,
    roll_rate: FloatArray,
    airspeed: FloatArray,
    command: FloatArray,
    active: BoolArray,
    goal: FloatArray,
    goal_radius: FloatArray,
    transition: FloatArray,
    substeps: int,
    substep: float,
    gravity: float,
    arrived: BoolArray,
    entry: FloatArray,
) -> None:
    for agent in prange(position.shape[0]):
        arrived[agent] = False
        entry[agent] = 0.0
        if not active[agent]:
            continue
        old_x = position[agent, 0]
        old_y = position[agent, 1]
        advance_agent(
            agent,
            position,
            course,
            bank,
            roll_rate,
            airspeed,
            command[agent],
            transition,
            substeps,
            substep,
            gravity,
        )
        reached, fraction = arrival(
            old_x,
            old_y,
            position[agent, 0],
            position[agent, 1],
            goal[agent, 0],
            goal[agent, 1],
            goal_radius[agent],
        )
        arrived[agent] = reached
        entry[agent] = fraction


@njit(cache=True)
def _violations(
    old_position: FloatArray,
    new_position: FloatArray,
    active: BoolArray,
    agent_radius: FloatArray,
    old_obstacles: FloatArray,
    new_obstacles: FloatArray,
    obstacle_radius: FloatArray,
    cell_start: IntArray,
    order: IntArray,
    origin_x: float,
    origin_y: float,
    cell_size: float,
    columns: int,
    rows: int,
) -> tuple[IntArray, IntArray, FloatArray]:
    """Pairs closer than their protected radius within this step (metrics' definition).

    Also returns each agent's smallest separation over its protected radius this step
    (among the pairs the grid reaches: within one cell of it).
    """
    count = old_position.shape[0]
    firsts = []
    seconds = []
    closest_ratio = np.full(count, np.inf)
    for agent in range(count):
        if not active[agent]:
            continue
        column = min(columns - 1, max(0, int((old_position[agent, 0] - origin_x) / cell_size)))
        row = min(rows - 1, max(0, int((old_position[agent, 1] - origin_y) / cell_size)))
        for near_row in range(max(0, row - 1), min(rows, row + 2)):
            for near_column in range(max(0, column - 1), min(columns, column + 2)):
                cell = near_row * columns + near_column
                for slot in range(cell_start[cell], cell_start[cell + 1]):
                    other = order[slot]
                    if other <= agent:
                        continue
                    distance = segment_distance(
                        old_position[agent, 0] - old_position[other, 0],
                        old_position[agent, 1] - old_position[other, 1],
                        new_position[agent, 0] - new_position[other, 0],
                        new_position[agent, 1] - new_position[other, 1],
                    )
                    radius = max(agent_radius[agent], agent_radius[other])
                    ratio = distance / radius
                    closest_ratio[agent] = min(closest_ratio[agent], ratio)
                    closest_ratio[other] = min(closest_ratio[other], ratio)
                    if distance < radius:
                        firsts.append(agent)
                        seconds.append(other)
        for obstacle in range(old_obstacles.shape[0]):
            distance = segment_distance(
                old_position[agent, 0] - old_obstacles[obstacle, 0],
                old_position[agent, 1] - old_obstacles[obstacle, 1],
                new_position[agent, 0] - new_obstacles[obstacle, 0],
                new_position[agent, 1] - new_obstacles[obstacle, 1],
            )
            ratio = distance / obstacle_radius[obstacle]
            closest_ratio[agent] = min(closest_ratio[agent], ratio)
            if distance < obstacle_radius[obstacle]:
                firsts.append(agent)
                seconds.append(count + obstacle)
    first = np.empty(len(firsts), dtype=np.int64)
    second = np.empty(len(seconds), dtype=np.int64)
    for slot in range(len(firsts)):
        first[slot] = firsts[slot]
        second[slot] = seconds[slot]
    return first, second, closest_ratio


def _transition(vehicle: FixedWingParams, dt: float) -> tuple[FloatArray, int, float]:
    substeps = max(1, math.ceil(dt / vehicle.max_substep - 1e-9))
    substep = dt / substeps
    matrix = roll_transition_matrix(vehicle, substep)
    return np.ascontiguousarray(matrix.reshape(4)), substeps, substep


class CompiledSwarm:
    """The state of a scenario in flight, advanced one compiled step at a time.

    Parameters
    ----------
    scenario : Scenario
    vehicle : FixedWingParams, optional
    cutoff_tolerance : float, optional
        Ignore bodies whose force is below this fraction of their peak everywhere
        beyond their distance (see :mod:`wingfield.kernels.cutoff`); ``None``: every
        body counts (the exact law).
    count_violations : bool
        Track the pairs that come closer than their protected radius.
    """

    def __init__(
        self,
        scenario: Scenario,
        *,
        vehicle: FixedWingParams | None = None,
        cutoff_tolerance: float | None = None,
        count_violations: bool = False,
    ) -> None:
        self.scenario = scenario
        self.vehicle = vehicle = vehicle or FixedWingParams()
        agents = scenario.agents
        self.n_agents = n_agents = len(agents)
        self.n_obstacles = n_obstacles = len(scenario.obstacles)
        self.dt = dt = scenario.dt
        self.params = np.array([guidance_parameter_row(a.guidance) for a in agents])
        self.start = np.array([a.start for a in agents], dtype=np.float64)
        self.goal = np.array([a.goal for a in agents], dtype=np.float64)
        self.airspeed = np.array([a.airspeed for a in agents], dtype=np.float64)
        self.goal_radius = np.array(
            [a.resolved_goal_radius(vehicle.gravity) for a in agents], dtype=np.float64
        )
        self.position = self.start.copy()
        self.course = wrap_angle(np.array([a.initial_course() for a in agents]))
        self.bank = np.zeros(n_agents)
        self.roll_rate = np.zeros(n_agents)
        self.active = np.ones(n_agents, dtype=bool)
        self.reached = np.zeros(n_agents, dtype=bool)
        self.time_to_goal = np.full(n_agents, np.nan)
        radii = scenario.body_radii()
        self.agent_radius = np.ascontiguousarray(radii[:n_agents])
        self.obstacle_radius = np.ascontiguousarray(radii[n_agents:])
        self.obstacle_start = np.array(
            [o.position for o in scenario.obstacles], dtype=np.float64
        ).reshape(n_obstacles, 2)
        self.obstacle_velocity = np.array(
            [o.velocity for o in scenario.obstacles], dtype=np.float64
        ).reshape(n_obstacles, 2)
        self.transition, self.substeps, self.substep = _transition(vehicle, dt)
        self.use_grid = cutoff_tolerance is not None
        if cutoff_tolerance is not None:
            self.agent_cutoff = np.array(
                [self._cutoff(a.protected_radius, a.guidance, cutoff_tolerance) for a in agents]
            )
            self.obstacle_cutoff = np.array(
                [
                    max(
                        self._cutoff(o.protected_radius, a.guidance, cutoff_tolerance)
                        for a in agents
                    )
                    for o in scenario.obstacles
                ],
                dtype=np.float64,
            ).reshape(n_obstacles)
        else:
            self.agent_cutoff = np.full(n_agents, np.inf)
            self.obstacle_cutoff = np.full(n_obstacles, np.inf)
        if cutoff_tolerance is not None and n_agents > 1:
            # an agent's own law decides the cutoff of the bodies it sees; take the widest
            self.agent_cutoff = np.full(n_agents, float(np.max(self.agent_cutoff)))
        reach = float(np.max(self.agent_radius)) + 2.0 * float(np.max(self.airspeed)) * dt
        self.cell_size = max(reach, float(np.max(self.agent_cutoff)) if self.use_grid else 0.0)
        self.count_violations = count_violations
        self.violated_pairs: set[tuple[int, int]] = set()
        self.min_separation_ratio = math.inf
        self.steps_done = 0
        self._arrived = np.zeros(n_agents, dtype=bool)
        self._entry = np.zeros(n_agents)
        self.last_command = np.zeros(n_agents)

    @staticmethod
    def _cutoff(b: float, params: GuidanceParams, tolerance: float) -> float:
        band = params.tie_break_band if params.head_on_tie_break else 0.0
        return cutoff_radius(b, tolerance=tolerance, gamma=params.gamma, tie_break_band=band)

    def obstacle_position(self, step: int) -> FloatArray:
        """Obstacle positions at the start of ``step`` ``(M, 2)`` [m]."""
        result: FloatArray = self.obstacle_start + self.obstacle_velocity * (step * self.dt)
        return result

    def step(self) -> None:
        """Advance every flying agent by one ``dt``."""
        step = self.steps_done
        obstacles = np.ascontiguousarray(self.obstacle_position(step))
        grid = build_cell_grid(
            np.ascontiguousarray(self.position[:, 0]),
            np.ascontiguousarray(self.position[:, 1]),
            self.active,
            self.cell_size,
        )
        command = _commands(
            self.position,
            self.course,
            self.airspeed,
            self.goal,
            self.active,
            self.params,
            self.agent_radius,
            self.agent_cutoff**2,
            obstacles,
            self.obstacle_velocity,
            self.obstacle_radius,
            self.obstacle_cutoff**2,
            self.use_grid,
            *grid,
            self.vehicle.gravity,
        )
        old_position = self.position.copy() if self.count_violations else self.position
        _advance(
            self.position,
            self.course,
            self.bank,
            self.roll_rate,
            self.airspeed,
            command,
            self.active,
            self.goal,
            self.goal_radius,
            self.transition,
            self.substeps,
            self.substep,
            self.vehicle.gravity,
            self._arrived,
            self._entry,
        )
        if self.count_violations:
            first, second, ratio = _violations(
                old_position,
                self.position,
                self.active,
                self.agent_radius,
                obstacles,
                np.ascontiguousarray(self.obstacle_position(step + 1)),
                self.obstacle_radius,
                *grid,
            )
            self.violated_pairs.update(zip(first.tolist(), second.tolist(), strict=True))
            if ratio.size:
                self.min_separation_ratio = min(self.min_separation_ratio, float(ratio.min()))
        arrived = self._arrived & self.active
        self.time_to_goal[arrived] = step * self.dt + self._entry[arrived] * self.dt
        self.reached |= arrived
        self.active &= ~arrived
        self.last_command = command
        self.steps_done = step + 1

    @property
    def violations(self) -> int:
        """Number of distinct pairs that have come closer than their protected radius."""
        return len(self.violated_pairs)


def simulate_compiled(
    scenario: Scenario,
    *,
    vehicle: FixedWingParams | None = None,
    cutoff_tolerance: float | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> Trajectory:
    """Fly a scenario with the compiled engine; the result of :func:`wingfield.sim.simulate`.

    Parameters
    ----------
    scenario : Scenario
    vehicle : FixedWingParams, optional
    cutoff_tolerance : float, optional
        See :class:`CompiledSwarm`; ``None`` (default) flies the exact law.
    progress : callable, optional
        ``progress(done, total)`` after each step.

    Returns
    -------
    Trajectory
    """
    swarm = CompiledSwarm(scenario, vehicle=vehicle, cutoff_tolerance=cutoff_tolerance)
    n_agents = swarm.n_agents
    n_steps = max(1, math.ceil(scenario.duration / scenario.dt - 1e-9))
    samples = n_steps + 1
    position = np.empty((samples, n_agents, 2))
    course = np.empty((samples, n_agents))
    bank = np.empty((samples, n_agents))
    roll_rate = np.empty((samples, n_agents))
    commands = np.zeros((samples, n_agents))
    active_history = np.zeros((samples, n_agents), dtype=bool)
    obstacle_position = np.empty((samples, swarm.n_obstacles, 2))

    def record(index: int) -> None:
        position[index] = swarm.position
        course[index] = swarm.course
        bank[index] = swarm.bank
        roll_rate[index] = swarm.roll_rate
        active_history[index] = swarm.active
        obstacle_position[index] = swarm.obstacle_position(index)

    record(0)
    last = n_steps
    for step in range(n_steps):
        swarm.step()
        commands[step] = swarm.last_command
        record(step + 1)
        if progress is not None:
            progress(step + 1, n_steps)
        if not swarm.active.any():
            last = step + 1
            break
    commands[last] = commands[last - 1]
    keep = slice(0, last + 1)
    return Trajectory(
        scenario=scenario,
        time=np.arange(last + 1, dtype=np.float64) * scenario.dt,
        position=position[keep],
        course=course[keep],
        bank=bank[keep],
        roll_rate=roll_rate[keep],
        bank_command=commands[keep],
        active=active_history[keep],
        obstacle_position=obstacle_position[keep],
        reached=swarm.reached.copy(),
        time_to_goal=swarm.time_to_goal.copy(),
    )


@njit(cache=True, parallel=True, fastmath=_REASSOCIATE)
def _fly_batch(
    start: FloatArray,
    course0: FloatArray,
    airspeed: FloatArray,
    goal: FloatArray,
    goal_radius: FloatArray,
    radius: FloatArray,
    params: FloatArray,
    transition: FloatArray,
    substeps: int,
    substep: float,
    gravity: float,
    max_steps: int,
) -> tuple[BoolArray, IntArray, FloatArray]:
    batches, agents = start.shape[0], start.shape[1]
    reached = np.zeros((batches, agents), dtype=np.bool_)
    steps_flown = np.zeros(batches, dtype=np.int64)
    closest_ratio = np.full(batches, np.inf)
    no_obstacles = np.empty((0, 2))
    no_radius = np.empty(0)
    no_index = np.zeros(1, dtype=np.int64)
    for batch in prange(batches):
        position = start[batch].copy()
        course = course0[batch].copy()
        bank = np.zeros(agents)
        roll_rate = np.zeros(agents)
        speed = airspeed[batch]
        own_goal = goal[batch]
        own_radius = radius[batch]
        own_params = params[batch]
        active = np.ones(agents, dtype=np.bool_)
        cutoff_squared = np.full(agents, np.inf)
        x = np.empty(agents)
        y = np.empty(agents)
        vx = np.empty(agents)
        vy = np.empty(agents)
        command = np.zeros(agents)
        old = np.empty((agents, 2))
        step = 0
        while step < max_steps:
            for agent in range(agents):
                x[agent] = position[agent, 0]
                y[agent] = position[agent, 1]
                vx[agent] = speed[agent] * math.cos(course[agent])
                vy[agent] = speed[agent] * math.sin(course[agent])
            for agent in range(agents):
                command[agent] = 0.0
                if not active[agent]:
                    continue
                force_x, force_y = agent_force(
                    agent,
                    x,
                    y,
                    vx,
                    vy,
                    own_goal,
                    active,
                    own_params,
                    own_radius,
                    cutoff_squared,
                    no_obstacles,
                    no_obstacles,
                    no_radius,
                    no_radius,
                    False,
                    no_index,
                    no_index,
                    0.0,
                    0.0,
                    1.0,
                    1,
                    1,
                )
                command[agent] = bank_from_force(
                    force_x,
                    force_y,
                    vx[agent],
                    vy[agent],
                    course[agent],
                    speed[agent],
                    own_params[agent, _step.P_HEADING_GAIN],
                    own_params[agent, _step.P_MAX_BANK],
                    gravity,
                )
            old[:, :] = position
            for agent in range(agents):
                if active[agent]:
                    advance_agent(
                        agent,
                        position,
                        course,
                        bank,
                        roll_rate,
                        speed,
                        command[agent],
                        transition,
                        substeps,
                        substep,
                        gravity,
                    )
            for agent in range(agents):
                if not active[agent]:
                    continue
                for other in range(agent + 1, agents):
                    if not active[other]:
                        continue
                    distance = segment_distance(
                        old[agent, 0] - old[other, 0],
                        old[agent, 1] - old[other, 1],
                        position[agent, 0] - position[other, 0],
                        position[agent, 1] - position[other, 1],
                    )
                    ratio = distance / max(own_radius[agent], own_radius[other])
                    closest_ratio[batch] = min(closest_ratio[batch], ratio)
            still_flying = False
            for agent in range(agents):
                if not active[agent]:
                    continue
                arrived, _ = arrival(
                    old[agent, 0],
                    old[agent, 1],
                    position[agent, 0],
                    position[agent, 1],
                    own_goal[agent, 0],
                    own_goal[agent, 1],
                    goal_radius[batch, agent],
                )
                if arrived:
                    active[agent] = False
                    reached[batch, agent] = True
                else:
                    still_flying = True
            step += 1
            if not still_flying:
                break
        steps_flown[batch] = step
    return reached, steps_flown, closest_ratio


@dataclass(frozen=True)
class EncounterBatch:
    """Results of :func:`fly_encounters`.

    Attributes
    ----------
    reached : ndarray of bool, shape (B, N)
        Which agents arrived.
    steps : ndarray of int, shape (B,)
        Steps flown by each encounter (to its last arrival, or ``max_steps``).
    min_separation_ratio : ndarray, shape (B,)
        Smallest separation of any pair within steps over the pair's larger ``b``.
    """

    reached: NDArray[np.bool_]
    steps: NDArray[np.int64]
    min_separation_ratio: FloatArray


def fly_encounters(
    start: FloatArray,
    goal: FloatArray,
    airspeed: FloatArray,
    protected_radius: FloatArray,
    *,
    params: GuidanceParams | None = None,
    vehicle: FixedWingParams | None = None,
    dt: float = 0.05,
    max_steps: int = 10_000,
    goal_radius: float | None = None,
) -> EncounterBatch:
    """Fly B independent encounters of N agents each (no obstacles) in parallel.

    Every encounter is flown as :func:`wingfield.sim.simulate` would fly it (initial
    course toward the goal, one law for all agents), each to its own end.

    Parameters
    ----------
    start, goal : ndarray, shape (B, N, 2)
        [m]
    airspeed, protected_radius : ndarray, shape (B, N)
        [m/s] and [m], positive.
    params : GuidanceParams, optional
    vehicle : FixedWingParams, optional
    dt : float
        [s]
    max_steps : int
    goal_radius : float, optional
        [m]; ``None``: the default of :meth:`AgentSpec.resolved_goal_radius`.

    Returns
    -------
    EncounterBatch
    """
    params = params or GuidanceParams()
    vehicle = vehicle or FixedWingParams()
    start = np.ascontiguousarray(start, dtype=np.float64)
    goal = np.ascontiguousarray(goal, dtype=np.float64)
    if start.ndim != 3 or start.shape[-1] != 2 or goal.shape != start.shape:
        raise ValueError(
            f"start and goal must both have shape (B, N, 2), got {start.shape} and {goal.shape}"
        )
    shape = start.shape[:2]
    speed = np.ascontiguousarray(np.broadcast_to(np.asarray(airspeed, np.float64), shape))
    radius = np.ascontiguousarray(np.broadcast_to(np.asarray(protected_radius, np.float64), shape))
    for name, values in (("airspeed", speed), ("protected_radius", radius)):
        if not np.all(np.isfinite(values)) or np.any(values <= 0.0):
            raise ValueError(f"{name} must be positive and finite")
    if not (math.isfinite(dt) and dt > 0.0):
        raise ValueError(f"dt must be positive and finite, got {dt!r}")
    if goal_radius is None:
        turn = speed**2 / (vehicle.gravity * math.tan(params.max_bank))
        arrive = np.maximum(10.0, turn)
    else:
        arrive = np.full(shape, float(goal_radius))
    row = guidance_parameter_row(params)
    rows = np.ascontiguousarray(np.broadcast_to(row, (*shape, row.size)))
    offset = goal - start
    course = wrap_angle(np.arctan2(offset[..., 1], offset[..., 0]))
    transition, substeps, substep = _transition(vehicle, dt)
    reached, steps, ratio = _fly_batch(
        start,
        np.ascontiguousarray(course),
        speed,
        goal,
        np.ascontiguousarray(arrive),
        radius,
        rows,
        transition,
        substeps,
        substep,
        vehicle.gravity,
        int(max_steps),
    )
    return EncounterBatch(reached, steps, ratio)
