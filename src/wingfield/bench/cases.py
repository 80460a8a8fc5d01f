"""The benchmark cases. Each returns a list of records (plain dicts, JSON-ready).

Every record has the keys ``case``, ``engine``, ``n_agents``, ``steps``,
``agent_steps_per_s``, ``pair_evals_per_s``, ``all_reached``, ``violations``,
``seconds`` and ``compile_s`` (``None`` where a key does not apply), and some have more
(``p50_us``, ``p99_us``, ``encounters_per_s``, ``checksum``). Timings are wall clock
after a warm-up call (numba compiles, or loads from its cache, on the warm-up; that
time is ``compile_s``); the best of a few repetitions is kept where a case is short.
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from wingfield.fields._vectors import FloatArray
from wingfield.guidance import GuidanceParams
from wingfield.sim.scenario import AgentSpec, Scenario

__all__ = [
    "CASES",
    "SPEED",
    "SWARM_DT",
    "allpairs",
    "circle_scenario",
    "encounters",
    "latency",
    "near_misses",
    "swarm",
    "traffic",
    "traffic_scenario",
]

Record = dict[str, Any]
#: Airspeed of every benchmark UAV [m/s].
SPEED = 15.0
#: Protected radius of every benchmark UAV [m].
RADIUS = 30.0
#: Step of the swarm and traffic cases [s].
SWARM_DT = 0.1
#: Cutoff tolerance of the compiled engine in the benchmarks (ignored force / peak).
TOLERANCE = 1e-3


def _record(case: str, engine: str, n_agents: int, **values: Any) -> Record:
    record: Record = {
        "case": case,
        "engine": engine,
        "n_agents": n_agents,
        "steps": None,
        "agent_steps_per_s": None,
        "pair_evals_per_s": None,
        "all_reached": None,
        "violations": None,
        "seconds": None,
        "compile_s": None,
    }
    record.update(values)
    return record


def _best_time(function: Callable[[], object], repeats: int) -> float:
    best = math.inf
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        best = min(best, time.perf_counter() - start)
    return best


def _random_swarm(n_agents: int, seed: int = 1) -> tuple[FloatArray, FloatArray, FloatArray]:
    rng = np.random.default_rng(seed)
    side = 200.0 * math.sqrt(n_agents)
    position = rng.uniform(0.0, side, (n_agents, 2))
    heading = rng.uniform(-math.pi, math.pi, n_agents)
    velocity = SPEED * np.stack((np.cos(heading), np.sin(heading)), axis=-1)
    return position, velocity, np.full(n_agents, RADIUS)


def allpairs(n_agents: int, engine: str, quick: bool = False) -> list[Record]:
    """The all-pairs field: the force of every other UAV on each, ``N (N - 1)`` pairs.

    Engines: ``kernel`` (:func:`wingfield.kernels.field.all_pairs_force`), ``numpy``
    (:func:`wingfield.fields.cauchy_force` over blocks of rows, so that no ``N x N``
    temporary exists: blocks of at most 2^20 pairs), ``probe`` (the compute-bound probe:
    the same pair arithmetic on inputs made from loop counters, no memory traffic).
    """
    position, velocity, radius = _random_swarm(n_agents)
    pairs = n_agents * (n_agents - 1)
    # short calls: many repetitions (about 2e8 pairs in all, 200 calls at N = 1000), the
    # best kept: on a shared machine the compiled calls of a few milliseconds are often
    # slowed by other work, and the best of many is the stable figure
    repeats = 5 if quick else max(5, min(200, int(2e8 / pairs)))
    if engine == "kernel":
        from wingfield.kernels.field import all_pairs_force

        start = time.perf_counter()
        all_pairs_force(position, velocity, radius)
        compile_s = time.perf_counter() - start
        seconds = _best_time(lambda: all_pairs_force(position, velocity, radius), repeats)
    elif engine == "numpy":
        from wingfield.fields.cauchy import cauchy_force

        rows = max(1, (1 << 20) // n_agents)

        def run() -> FloatArray:
            total = np.zeros((n_agents, 2))
            for first in range(0, n_agents, rows):
                block = slice(first, first + rows)
                force = cauchy_force(
                    position[block, None, :] - position[None, :, :],
                    velocity[block, None, :] - velocity[None, :, :],
                    radius[None, :],
                )
                total[block] = force.sum(axis=1)
            return total

        compile_s = None
        seconds = _best_time(run, 1 if n_agents > 2000 else min(repeats, 5))
    elif engine == "probe":
        from wingfield.kernels.field import compute_bound_probe

        start = time.perf_counter()
        compute_bound_probe(4, 4)
        compile_s = time.perf_counter() - start
        seconds = _best_time(lambda: compute_bound_probe(n_agents, n_agents - 1), repeats)
    else:
        raise ValueError(f"allpairs engine must be kernel, numpy or probe, got {engine!r}")
    return [
        _record(
            "allpairs",
            engine,
            n_agents,
            steps=1,
            pair_evals_per_s=pairs / seconds,
            seconds=seconds,
            compile_s=compile_s,
        )
    ]


def circle_scenario(n_agents: int, duration: float) -> Scenario:
    """``n_agents`` UAVs evenly on a circle of radius ``8 n_agents`` m, each to its antipode."""
    circle = 8.0 * n_agents
    angle = 2.0 * math.pi * np.arange(n_agents) / n_agents
    agents = tuple(
        AgentSpec(
            id=f"uav{index}",
            start=(circle * math.cos(a), circle * math.sin(a)),
            goal=(-circle * math.cos(a), -circle * math.sin(a)),
            airspeed=SPEED,
            protected_radius=RADIUS,
        )
        for index, a in enumerate(angle)
    )
    return Scenario(name=f"circle-{n_agents}", duration=duration, dt=SWARM_DT, agents=agents)


def traffic_scenario(n_agents: int, seed: int = 7) -> Scenario:
    """Random start/goal pairs in a square of side ``200 sqrt(N)`` m.

    Starts are pairwise at least ``4 b`` apart, goals likewise, and each goal is at
    least ``4 b`` from its own start (rejection sampling with a fixed seed). The duration
    allows three times the longest straight flight.
    """
    rng = np.random.default_rng(seed)
    side = 200.0 * math.sqrt(n_agents)
    spacing = 4.0 * RADIUS

    def spread(avoid: FloatArray | None) -> FloatArray:
        # rejection sampling; a cell grid of side `spacing` keeps it O(N)
        points = np.empty((n_agents, 2))
        cells: dict[tuple[int, int], list[int]] = {}
        count = 0
        while count < n_agents:
            candidate = rng.uniform(0.0, side, 2)
            if avoid is not None and math.hypot(*(candidate - avoid[count])) < spacing:
                continue
            column, row = int(candidate[0] // spacing), int(candidate[1] // spacing)
            near = [
                index
                for dc in (-1, 0, 1)
                for dr in (-1, 0, 1)
                for index in cells.get((column + dc, row + dr), [])
            ]
            if all(math.hypot(*(candidate - points[index])) >= spacing for index in near):
                points[count] = candidate
                cells.setdefault((column, row), []).append(count)
                count += 1
        return points

    starts = spread(None)
    goals = spread(starts)
    longest = float(np.max(np.hypot(*(goals - starts).T)))
    agents = tuple(
        AgentSpec(
            id=f"uav{index}",
            start=(float(starts[index, 0]), float(starts[index, 1])),
            goal=(float(goals[index, 0]), float(goals[index, 1])),
            airspeed=SPEED,
            protected_radius=RADIUS,
        )
        for index in range(n_agents)
    )
    return Scenario(
        name=f"traffic-{n_agents}",
        duration=3.0 * longest / SPEED,
        dt=SWARM_DT,
        agents=agents,
    )


class NumpyTreeSwarm:
    """The baseline stepper: library numpy functions for the law and the model, scipy's
    cKDTree for the neighbours within the same cutoff as the compiled engine."""

    def __init__(self, scenario: Scenario, cutoff: float) -> None:
        from wingfield.models.fixed_wing import FixedWingParams, initial_state

        agents = scenario.agents
        self.params = agents[0].guidance
        self.vehicle = FixedWingParams()
        self.dt = scenario.dt
        self.cutoff = cutoff
        self.start = np.array([a.start for a in agents])
        self.goal = np.array([a.goal for a in agents])
        self.radius = np.array([a.protected_radius for a in agents])
        self.goal_radius = np.array([a.resolved_goal_radius() for a in agents])
        self.state = initial_state(
            self.start, [a.initial_course() for a in agents], [a.airspeed for a in agents]
        )
        self.active = np.ones(len(agents), dtype=bool)

    def step(self) -> None:
        """One two-phase step of every flying agent."""
        from scipy.spatial import cKDTree

        from wingfield.guidance import (
            attractive_force,
            bank_command,
            course_command,
            repulsive_force,
        )
        from wingfield.models.fixed_wing import coordinated_turn_step
        from wingfield.sim.simulate import closest_point_on_segment

        state = self.state
        flying = np.flatnonzero(self.active)
        position = state.position[flying]
        velocity = state.velocity[flying]
        pairs = cKDTree(position).query_pairs(self.cutoff, output_type="ndarray")
        first = np.concatenate((pairs[:, 0], pairs[:, 1]))
        second = np.concatenate((pairs[:, 1], pairs[:, 0]))
        push = repulsive_force(
            (position[first] - position[second])[:, None, :],
            (velocity[first] - velocity[second])[:, None, :],
            self.radius[flying][second][:, None],
            np.ones((first.size, 1), dtype=bool),
            self.params,
        )
        force = attractive_force(position, self.goal[flying], self.start[flying], self.params)
        force[:, 0] += np.bincount(first, push[:, 0], minlength=flying.size)
        force[:, 1] += np.bincount(first, push[:, 1], minlength=flying.size)
        course = np.arctan2(velocity[:, 1], velocity[:, 0])
        command = np.zeros(self.active.size)
        command[flying] = bank_command(
            course_command(force, course),
            state.course[flying],
            state.airspeed[flying],
            self.params,
        )
        moved = coordinated_turn_step(state, command, self.vehicle, self.dt)
        keep = self.active
        moved_position = np.where(keep[:, None], moved.position, state.position)
        distance, _ = closest_point_on_segment(
            state.position - self.goal, moved_position - self.goal
        )
        arrived = keep & (distance <= self.goal_radius)
        self.state = type(state)(
            moved_position,
            np.where(keep, moved.course, state.course),
            np.where(keep, moved.bank, state.bank),
            np.where(keep, moved.roll_rate, state.roll_rate),
            state.airspeed,
        )
        self.active = keep & ~arrived

    def advance(self, steps: int) -> None:
        """``steps`` steps, one after the other."""
        for _ in range(steps):
            self.step()


def _cutoff() -> float:
    from wingfield.kernels.cutoff import cutoff_radius

    params = GuidanceParams()
    return cutoff_radius(
        RADIUS, tolerance=TOLERANCE, gamma=params.gamma, tie_break_band=params.tie_break_band
    )


#: Flights timed per swarm record (the best is reported): this shared machine's speed
#: drifts by up to 1.5x from one minute to the next.
SWARM_FLIGHTS = 3


def _flight_seconds(make: Callable[[], Any], steps: int, flights: int) -> list[float]:
    """Seconds of ``steps`` steps (one ``advance``) of each of ``flights`` fresh swarms from
    ``make``, each timed after its first step (allocations, the thread pool)."""
    seconds = []
    for _ in range(flights):
        flown = make()
        flown.step()
        start = time.perf_counter()
        flown.advance(steps)
        seconds.append(time.perf_counter() - start)
    return seconds


def swarm(n_agents: int, engine: str, quick: bool = False) -> list[Record]:
    """The circle: N UAVs to their antipodes, the first 200 steps (50 with ``quick``).

    The best of :data:`SWARM_FLIGHTS` flights (one with ``quick``) is reported, with the
    median as ``median_agent_steps_per_s``. Engines: ``kernel`` (:class:`CompiledSwarm`
    with the default law), ``numpy+ckdtree`` (:class:`NumpyTreeSwarm`) and ``rvo2``
    (RVO2's ORCA on the same circle, :mod:`wingfield.bench.rvo2`).
    """
    steps = 50 if quick else 200
    flights = 1 if quick else SWARM_FLIGHTS
    scenario = circle_scenario(n_agents, duration=10_000.0)
    if engine == "kernel":
        from wingfield.kernels.stepper import CompiledSwarm

        warm = CompiledSwarm(circle_scenario(8, 100.0), cutoff_tolerance=TOLERANCE)
        start = time.perf_counter()
        warm.step()
        compile_s: float | None = time.perf_counter() - start
        seconds = _flight_seconds(
            lambda: CompiledSwarm(scenario, cutoff_tolerance=TOLERANCE), steps, flights
        )
        # separations in a further, untimed flight of the same steps
        checked = CompiledSwarm(scenario, cutoff_tolerance=TOLERANCE, count_violations=True)
        for _ in range(steps + 1):
            checked.step()
        checked.finish()
        violations: int | None = checked.violations
    elif engine == "numpy+ckdtree":
        cutoff = _cutoff()
        seconds = _flight_seconds(lambda: NumpyTreeSwarm(scenario, cutoff), steps, flights)
        compile_s = None
        violations = None
    elif engine == "rvo2":
        return [_rvo2_swarm(n_agents, steps, flights)]
    else:
        raise ValueError(f"swarm engine must be kernel, numpy+ckdtree or rvo2, got {engine!r}")
    return [_swarm_record(engine, n_agents, steps, seconds, violations, compile_s)]


def _swarm_record(
    engine: str,
    n_agents: int,
    steps: int,
    seconds: list[float],
    violations: int | None,
    compile_s: float | None,
    **values: Any,
) -> Record:
    best = min(seconds)
    return _record(
        "swarm",
        engine,
        n_agents,
        steps=steps,
        agent_steps_per_s=n_agents * steps / best,
        median_agent_steps_per_s=n_agents * steps / float(np.median(seconds)),
        flights=len(seconds),
        violations=violations,
        seconds=best,
        compile_s=compile_s,
        **values,
    )


def _rvo2_swarm(n_agents: int, steps: int, flights: int) -> Record:
    """The circle flown by RVO2 (see :mod:`wingfield.bench.rvo2`), on as many threads as
    the kernel gets (``NUMBA_NUM_THREADS``, else every core); where RVO2 cannot be built,
    a record without figures that says why."""
    from wingfield.bench.rvo2 import RVO2UnavailableError, fly_circle

    threads = int(os.environ.get("NUMBA_NUM_THREADS") or os.cpu_count() or 1)
    try:
        flown = fly_circle(n_agents, steps, flights, threads=threads)
    except RVO2UnavailableError as error:
        return _record("swarm", "rvo2", n_agents, steps=steps, unavailable=str(error))
    return _swarm_record(
        "rvo2",
        n_agents,
        flown.steps,
        list(flown.seconds),
        flown.violations,
        flown.build_seconds,
        threads=flown.threads,
        closest_over_b=flown.closest_over_b,
    )


def traffic(n_agents: int, engine: str = "kernel", quick: bool = False) -> list[Record]:
    """Random traffic flown until every UAV arrives (or three times the longest flight)."""
    if engine != "kernel":
        raise ValueError(f"traffic engine must be kernel, got {engine!r}")
    from wingfield.kernels.stepper import CompiledSwarm

    scenario = traffic_scenario(n_agents)
    limit = max(1, math.ceil(scenario.duration / scenario.dt - 1e-9))
    warm = CompiledSwarm(circle_scenario(8, 100.0), cutoff_tolerance=TOLERANCE)
    start = time.perf_counter()
    warm.step()
    compile_s = time.perf_counter() - start
    flown = CompiledSwarm(scenario, cutoff_tolerance=TOLERANCE, count_violations=True)
    agent_steps = 0
    start = time.perf_counter()
    while flown.steps_done < limit and flown.active.any():
        agent_steps += int(flown.active.sum())
        flown.step()
    flown.finish()
    seconds = time.perf_counter() - start
    return [
        _record(
            "traffic",
            engine,
            n_agents,
            steps=flown.steps_done,
            agent_steps_per_s=agent_steps / seconds,
            all_reached=bool(flown.reached.all()),
            violations=flown.violations,
            seconds=seconds,
            compile_s=compile_s,
            arrived=int(flown.reached.sum()),
            min_separation_ratio=(
                flown.min_separation_ratio if math.isfinite(flown.min_separation_ratio) else None
            ),
            **near_misses(flown.closest_ratio),
        )
    ]


#: The near-miss thresholds of the traffic record, in protected radii.
NEAR_MISS_RATIOS = (1.2, 1.5)


def near_misses(closest_ratio: FloatArray) -> dict[str, int]:
    """The UAVs that came within each of :data:`NEAR_MISS_RATIOS` protected radii of a
    higher-numbered one (``CompiledSwarm.closest_ratio``): a smoother measure of safety
    than the few violating pairs, at most the close pairs.

    Returns
    -------
    dict
        ``{"near_misses_1_2b": count, "near_misses_1_5b": count}``.
    """
    return {
        f"near_misses_{str(ratio).replace('.', '_')}b": int(np.sum(closest_ratio < ratio))
        for ratio in NEAR_MISS_RATIOS
    }


def latency(n_obstacles: int, engine: str, quick: bool = False) -> list[Record]:
    """One UAV against ``n_obstacles`` moving bodies: one guidance call, p50 and p99 [us]."""
    rng = np.random.default_rng(3)
    obstacle_position = rng.uniform(-1500.0, 1500.0, (n_obstacles, 2))
    obstacle_velocity = rng.normal(0.0, 8.0, (n_obstacles, 2))
    obstacle_radius = np.full(n_obstacles, RADIUS)
    position = np.array([10.0, -20.0])
    goal = np.array([3000.0, 400.0])
    course = 0.3
    params = GuidanceParams()
    calls = 2000 if quick else 20000
    if engine == "kernel":
        from wingfield.kernels.stepper import _one_command, guidance_parameter_row

        # the onboard rate: 50 Hz; the memory holds a previous command
        state = np.array([position[0], position[1], course, SPEED, 0.1])
        row = guidance_parameter_row(params, 0.02)[None, :]
        goal_row = goal[None, :]

        def call() -> object:
            return _one_command(
                state, goal_row, obstacle_position, obstacle_velocity, obstacle_radius, row,
                9.80665,
            )  # fmt: skip

        start = time.perf_counter()
        call()
        compile_s: float | None = time.perf_counter() - start
    elif engine == "numpy":
        from wingfield.guidance import bank_command, guidance_commands

        velocity = SPEED * np.array([[math.cos(course), math.sin(course)]])
        mask = np.ones((1, n_obstacles), dtype=bool)

        def call() -> object:
            _, course_cmd = guidance_commands(
                position[None], velocity, goal[None], position[None], obstacle_position,
                obstacle_velocity, obstacle_radius, mask, params,
            )  # fmt: skip
            return bank_command(course_cmd, course, SPEED, params)

        compile_s = None
        calls = calls // 10
    else:
        raise ValueError(f"latency engine must be kernel or numpy, got {engine!r}")
    for _ in range(100):
        call()
    durations = np.empty(calls)
    for index in range(calls):
        start_ns = time.perf_counter_ns()
        call()
        durations[index] = time.perf_counter_ns() - start_ns
    p50, p99 = np.percentile(durations, [50.0, 99.0]) / 1000.0
    return [
        _record(
            "latency",
            engine,
            1,
            steps=calls,
            pair_evals_per_s=n_obstacles / (p50 * 1e-6),
            seconds=float(durations.sum() * 1e-9),
            compile_s=compile_s,
            n_obstacles=n_obstacles,
            p50_us=float(p50),
            p99_us=float(p99),
        )
    ]


def _encounter_geometry(count: int, seed: int = 11) -> tuple[FloatArray, FloatArray]:
    """Two UAVs 1.2 km apart crossing at a random angle through a common point."""
    rng = np.random.default_rng(seed)
    angle = rng.uniform(0.2, 2.0 * math.pi - 0.2, count)
    miss = rng.uniform(-40.0, 40.0, count)
    start = np.zeros((count, 2, 2))
    goal = np.zeros((count, 2, 2))
    start[:, 0] = [-600.0, 0.0]
    goal[:, 0] = [600.0, 0.0]
    direction = np.stack((np.cos(angle), np.sin(angle)), axis=-1)
    normal = np.stack((-np.sin(angle), np.cos(angle)), axis=-1)
    start[:, 1] = -600.0 * direction + miss[:, None] * normal
    goal[:, 1] = 600.0 * direction + miss[:, None] * normal
    return start, goal


def encounters(count: int, engine: str, quick: bool = False) -> list[Record]:
    """Batched pairwise encounters (dt = 0.05 s), each flown until both UAVs arrive."""
    start, goal = _encounter_geometry(count)
    if engine == "kernel":
        from wingfield.kernels.stepper import fly_encounters

        warm_start, warm_goal = _encounter_geometry(2)
        clock = time.perf_counter()
        fly_encounters(warm_start, warm_goal, SPEED, RADIUS)
        compile_s: float | None = time.perf_counter() - clock
        clock = time.perf_counter()
        result = fly_encounters(start, goal, SPEED, RADIUS)
        seconds = time.perf_counter() - clock
        steps = int(result.steps.sum())
        all_reached = bool(result.reached.all())
        violations = int(np.count_nonzero(result.min_separation_ratio < 1.0))
    elif engine == "numpy":
        from wingfield.metrics import scenario_metrics
        from wingfield.sim.simulate import simulate

        compile_s = None
        steps = 0
        all_reached = True
        violations = 0
        clock = time.perf_counter()
        for index in range(count):
            scenario = Scenario(
                name="encounter",
                duration=400.0,
                dt=0.05,
                agents=tuple(
                    AgentSpec(
                        id=f"uav{agent}",
                        start=(float(start[index, agent, 0]), float(start[index, agent, 1])),
                        goal=(float(goal[index, agent, 0]), float(goal[index, agent, 1])),
                        airspeed=SPEED,
                        protected_radius=RADIUS,
                    )
                    for agent in range(2)
                ),
            )
            trajectory = simulate(scenario)
            steps += trajectory.time.size - 1
            all_reached &= bool(trajectory.reached.all())
            violations += int(scenario_metrics(trajectory).violations > 0)
        seconds = time.perf_counter() - clock
    else:
        raise ValueError(f"encounters engine must be kernel or numpy, got {engine!r}")
    return [
        _record(
            "encounters",
            engine,
            2,
            steps=steps,
            agent_steps_per_s=2 * steps / seconds,
            all_reached=all_reached,
            violations=violations,
            seconds=seconds,
            compile_s=compile_s,
            encounters=count,
            encounters_per_s=count / seconds,
        )
    ]


#: The cases by name.
CASES: dict[str, Callable[..., list[Record]]] = {
    "allpairs": allpairs,
    "swarm": swarm,
    "traffic": traffic,
    "latency": latency,
    "encounters": encounters,
}
