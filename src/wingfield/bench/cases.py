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

from wingfield.geometry import FloatArray
from wingfield.sim.scenario import AgentSpec, Scenario
from wingfield.sim.world import World

__all__ = [
    "CASES",
    "SPEED",
    "SWARM_DT",
    "allpairs",
    "circle_scenario",
    "compiled_flight",
    "encounter_world",
    "encounters",
    "latency",
    "near_misses",
    "numpy_flight",
    "random_swarm",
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


def random_swarm(n_agents: int, seed: int = 1) -> tuple[FloatArray, FloatArray, FloatArray]:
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
    position, velocity, radius = random_swarm(n_agents)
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


def _cutoff() -> float:
    from wingfield.fields.cutoff import cutoff_radius
    from wingfield.guidance import CauchyRepulsion

    repulsion = CauchyRepulsion()
    return cutoff_radius(
        RADIUS, tolerance=TOLERANCE, gamma=repulsion.gamma, tie_break_band=repulsion.band
    )


def compiled_flight(scenario: Scenario, **options: Any) -> Any:
    """The compiled engine flying ``scenario`` with the benchmarks' cutoff."""
    from wingfield.sim.compiled import CompiledFlight

    return CompiledFlight(World.from_scenario(scenario), cutoff_tolerance=TOLERANCE, **options)


def numpy_flight(scenario: Scenario) -> Any:
    """The numpy engine flying ``scenario``, each UAV considering the bodies within the
    compiled engine's cutoff (found with a k-d tree): the same law."""
    from wingfield.sim.flight import NumpyFlight
    from wingfield.sim.neighbours import TreeNeighbours

    return NumpyFlight(World.from_scenario(scenario), neighbours=TreeNeighbours(_cutoff()))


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
    median as ``median_agent_steps_per_s``. Engines: ``kernel`` (the compiled engine,
    :func:`compiled_flight`), ``numpy+ckdtree`` (the numpy engine on the bodies within the
    same cutoff, :func:`numpy_flight`: the same law) and ``rvo2`` (RVO2's ORCA on the same
    circle, :mod:`wingfield.bench.rvo2`).
    """
    steps = 50 if quick else 200
    flights = 1 if quick else SWARM_FLIGHTS
    scenario = circle_scenario(n_agents, duration=10_000.0)
    if engine == "kernel":
        start = time.perf_counter()
        compiled_flight(circle_scenario(8, 100.0)).step()
        compile_s: float | None = time.perf_counter() - start
        seconds = _flight_seconds(lambda: compiled_flight(scenario), steps, flights)
        # separations in a further, untimed flight of the same steps
        checked = compiled_flight(scenario, count_violations=True)
        checked.advance(steps + 1)
        checked.finish()
        violations: int | None = checked.violations
    elif engine == "numpy+ckdtree":
        seconds = _flight_seconds(lambda: numpy_flight(scenario), steps, flights)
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
    scenario = traffic_scenario(n_agents)
    limit = scenario.n_steps
    start = time.perf_counter()
    compiled_flight(circle_scenario(8, 100.0)).step()
    compile_s = time.perf_counter() - start
    flown = compiled_flight(scenario, count_violations=True)
    agent_steps = 0
    start = time.perf_counter()
    while flown.steps_done < limit and flown.active.any():
        agent_steps += int(flown.active.sum())
        flown.advance(1)  # step() would also copy out the step's record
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
    higher-numbered one (``CompiledFlight.closest_ratio``): a smoother measure of safety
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
    """One UAV against ``n_obstacles`` moving bodies: one guidance call (the law, the
    autopilot), p50 and p99 [us]."""
    from wingfield.guidance.registry import build_law
    from wingfield.models.autopilot import HeadingAutopilot

    rng = np.random.default_rng(3)
    obstacle_position = rng.uniform(-1500.0, 1500.0, (n_obstacles, 2))
    obstacle_velocity = rng.normal(0.0, 8.0, (n_obstacles, 2))
    obstacle_radius = np.full(n_obstacles, RADIUS)
    position = np.array([10.0, -20.0])
    goal = np.array([3000.0, 400.0])
    course = 0.3
    law = build_law()
    autopilot = HeadingAutopilot()
    calls = 2000 if quick else 20000
    dt = 0.02  # the onboard rate: 50 Hz
    if engine == "kernel":
        from wingfield.kernels.onboard import onboard_command, onboard_records

        records = onboard_records(law, autopilot, dt)
        own = (float(position[0]), float(position[1]), course, SPEED)
        target = (float(goal[0]), float(goal[1]))
        # the memory holds a previous command
        memory = (0.1, math.nan, math.nan)

        def call() -> object:
            return onboard_command(
                own, target, obstacle_position, obstacle_velocity, obstacle_radius, records,
                memory, 9.80665,
            )  # fmt: skip

        start = time.perf_counter()
        call()
        compile_s: float | None = time.perf_counter() - start
    elif engine == "numpy":
        from wingfield.guidance.protocol import Observation

        velocity = SPEED * np.array([[math.cos(course), math.sin(course)]])
        observation = Observation(
            position=position[None],
            velocity=velocity,
            goal=goal[None],
            path_start=position[None],
            body_position=obstacle_position[None],
            body_velocity=obstacle_velocity[None],
            body_radius=obstacle_radius[None],
            body_mask=np.ones((1, n_obstacles), dtype=bool),
        )
        memory_numpy = law.initial_memory((1,))

        def call() -> object:
            command, _ = law.command(observation, memory_numpy, dt)
            return autopilot.command(command.course, command.authority, course, SPEED, 0.1, dt)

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


def encounter_world(count: int, max_steps: int = 10_000) -> World:
    """``count`` two-UAV encounters (:func:`_encounter_geometry`, dt = 0.05 s) as one world
    of ``count`` runs, every UAV on the default law and vehicle."""
    from wingfield.guidance.registry import build_law
    from wingfield.models.registry import build_vehicle
    from wingfield.sim.scenario import default_goal_radius

    start, goal = _encounter_geometry(count)
    offset = goal - start
    vehicle = build_vehicle()
    both = np.arange(2, dtype=np.int64)
    return World(
        start=start,
        goal=goal,
        course=np.arctan2(offset[..., 1], offset[..., 0]),
        airspeed=np.full((count, 2), SPEED),
        goal_radius=np.full((count, 2), default_goal_radius(vehicle, SPEED)),
        radius=np.full((count, 2), RADIUS),
        obstacle_start=np.zeros((count, 0, 2)),
        obstacle_velocity=np.zeros((count, 0, 2)),
        n_steps=np.full(count, max_steps, dtype=np.int64),
        dt=0.05,
        laws=((build_law(), both),),
        vehicles=((vehicle, both),),
    )


def encounters(count: int, engine: str, quick: bool = False) -> list[Record]:
    """Batched pairwise encounters (dt = 0.05 s), each flown until both UAVs arrive, with
    the campaigns' running metrics: the compiled engine (``kernel``, in parallel over the
    encounters) against the numpy engine over the same batch (``numpy``)."""
    from wingfield.metrics.running import RunningMetrics

    world = encounter_world(count)

    def fly(flight: Any) -> tuple[Any, RunningMetrics]:
        metrics = RunningMetrics.empty(flight.world.n_runs, 2, 0)
        steps = int(flight.world.n_steps[0])
        if engine == "kernel":
            flight.track_metrics(metrics)
            flight.advance(steps)
        else:
            while flight.steps_done < steps and flight.active.any():
                metrics.update(flight.step())
        return flight, metrics

    if engine == "kernel":
        from wingfield.sim.compiled import CompiledFlight

        clock = time.perf_counter()
        fly(CompiledFlight(encounter_world(2)))
        compile_s: float | None = time.perf_counter() - clock
        make: Callable[[], Any] = lambda: CompiledFlight(world)  # noqa: E731
    elif engine == "numpy":
        from wingfield.sim.flight import NumpyFlight

        compile_s = None
        make = lambda: NumpyFlight(world)  # noqa: E731
    else:
        raise ValueError(f"encounters engine must be kernel or numpy, got {engine!r}")
    clock = time.perf_counter()
    flight, metrics = fly(make())
    seconds = time.perf_counter() - clock
    steps = int(flight.steps_flown.sum())
    violations = int(np.count_nonzero(metrics.separation[:, 0] < RADIUS))
    return [
        _record(
            "encounters",
            engine,
            2,
            steps=steps,
            agent_steps_per_s=2 * steps / seconds,
            all_reached=bool(flight.reached.all()),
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
