"""Fly a scenario on an engine and record its trajectory.

Two engines fly the same two-phase step (:mod:`wingfield.sim.flight`):

- ``"numpy"``: the library's numpy functions, any law and any vehicle model; the
  reference;
- ``"compiled"``: the compiled backend (:mod:`wingfield.sim.compiled`), for the laws and
  models that have a compiled twin (the potential-field laws with the bounded or linear
  attraction and elliptic contours, the kinematic model); it agrees with the numpy engine
  to rounding, and refuses a scenario it cannot fly (:class:`EngineError`) instead of
  falling back;
- ``"auto"`` chooses the compiled engine for scenarios of at least
  :data:`COMPILED_FROM` UAVs that it can fly, and the numpy engine otherwise (for a few
  UAVs the numpy engine is fast enough, and needs no compilation).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from wingfield.sim.flight import NumpyFlight, Perception, StepRecord
from wingfield.sim.scenario import Scenario
from wingfield.sim.trajectory import Trajectory
from wingfield.sim.world import World

__all__ = [
    "COMPILED_FROM",
    "ENGINES",
    "MAX_RECORDED_SAMPLES",
    "EngineError",
    "ProgressCallback",
    "TrajectoryTooLargeError",
    "check_recordable",
    "choose_engine",
    "record_world",
    "simulate",
    "start_flight",
]

#: Called after each step with (steps done, steps at most).
ProgressCallback = Callable[[int, int], None]
#: The engines of :func:`simulate`.
ENGINES: tuple[str, ...] = ("auto", "numpy", "compiled")
#: ``engine="auto"`` flies scenarios of at least this many UAVs compiled, when it can.
COMPILED_FROM = 100


#: The most samples (steps + 1, times bodies) :func:`simulate` records: about 3 GB of
#: trajectory at 64 bytes a body and sample.
MAX_RECORDED_SAMPLES = 5e7


class TrajectoryTooLargeError(ValueError):
    """A scenario whose recorded trajectory would exceed :data:`MAX_RECORDED_SAMPLES`."""


def check_recordable(scenario: Scenario) -> None:
    """Refuse, before flying, a scenario whose trajectory would not fit.

    Raises
    ------
    TrajectoryTooLargeError
        Naming the scenario, its ``duration_s`` and ``dt_s``, the samples and their size.
    """
    samples = scenario.recorded_samples()
    if samples > MAX_RECORDED_SAMPLES:
        bodies = len(scenario.agents) + len(scenario.obstacles)
        raise TrajectoryTooLargeError(
            f"{scenario.name}: duration_s = {scenario.duration:g} and dt_s = {scenario.dt:g} "
            f"give {scenario.duration / scenario.dt:.3g} steps of {bodies} bodies, "
            f"{samples:.3g} samples (about {samples * 64.0 / 1e9:.3g} GB of trajectory); "
            f"at most {MAX_RECORDED_SAMPLES:.0e}: lengthen dt_s or shorten duration_s"
        )


class EngineError(ValueError):
    """An engine was asked to fly what it cannot (says what and why)."""


def choose_engine(engine: str, world: World) -> str:
    """The engine that flies ``world``: ``"numpy"`` or ``"compiled"``.

    Raises
    ------
    EngineError
        For an unknown engine, or ``"compiled"`` for a world it cannot fly.
    """
    if engine not in ENGINES:
        raise EngineError(f"engine must be one of {', '.join(map(repr, ENGINES))}, got {engine!r}")
    if engine == "numpy":
        return engine
    from wingfield.sim.compiled import unsupported

    reason = unsupported(world)
    if engine == "compiled":
        if reason is not None:
            raise EngineError(f"the compiled engine cannot fly this: {reason}")
        return engine
    return "compiled" if reason is None and world.n_agents >= COMPILED_FROM else "numpy"


def start_flight(
    world: World, engine: str = "auto", *, perception: Perception | None = None
) -> NumpyFlight:
    """A world in flight on ``engine`` (see :func:`choose_engine`), the UAVs perceiving the
    bodies through ``perception`` (``None``: the truth)."""
    if choose_engine(engine, world) == "compiled":
        from wingfield.sim.compiled import CompiledFlight

        flight: NumpyFlight = CompiledFlight(world, perception=perception)  # type: ignore[assignment]
        return flight
    return NumpyFlight(world, perception=perception)


def simulate(
    scenario: Scenario,
    *,
    engine: str = "auto",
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
    engine : {"auto", "numpy", "compiled"}
        See the module docstring.
    progress : callable, optional
        ``progress(done, total)`` after each step.

    Returns
    -------
    Trajectory

    Raises
    ------
    EngineError
        For an unknown engine, or the compiled engine asked for a law or model it does
        not have.
    TrajectoryTooLargeError
        For a trajectory of more than :data:`MAX_RECORDED_SAMPLES` samples.
    """
    if not isinstance(scenario, Scenario):
        kind = type(scenario).__name__
        raise TypeError(f"simulate needs a Scenario (see wingfield.load_scenario), got {kind}")
    check_recordable(scenario)
    return record_world(scenario, World.from_scenario(scenario), engine=engine, progress=progress)


def record_world(
    scenario: Scenario,
    world: World,
    *,
    engine: str = "auto",
    perception: Perception | None = None,
    progress: ProgressCallback | None = None,
) -> Trajectory:
    """Fly a world of one run and record every sample, as :func:`simulate` does.

    For a run made otherwise than from a scenario (a campaign's, with its faulty
    perception): ``scenario`` describes its bodies (ids, radii, goals, vehicles) for the
    metrics and figures of the trajectory, and must match ``world``, whose steps are
    flown (``world.n_steps``).

    Parameters
    ----------
    scenario : Scenario
    world : World
        One run (``n_runs == 1``).
    engine : {"auto", "numpy", "compiled"}
    perception : Perception, optional
        How the UAVs see the other bodies (default: exactly).
    progress : callable, optional
        ``progress(done, total)`` after each step.
    """
    if world.n_runs != 1:
        raise ValueError(f"record_world needs a world of one run, got {world.n_runs}")
    flight = start_flight(world, engine, perception=perception)
    n_agents = world.n_agents
    n_steps = int(world.n_steps[0])
    samples = n_steps + 1
    position = np.empty((samples, n_agents, 2))
    course = np.empty((samples, n_agents))
    bank = np.empty((samples, n_agents))
    roll_rate = np.empty((samples, n_agents))
    commands = np.zeros((samples, n_agents))
    active = np.zeros((samples, n_agents), dtype=bool)
    obstacle_position = np.empty((samples, world.n_obstacles, 2))

    def record(index: int) -> None:
        state = flight.state
        position[index] = state.position[0]
        course[index] = state.course[0]
        bank[index] = state.bank[0]
        roll_rate[index] = state.roll_rate[0]
        active[index] = flight.active[0]
        obstacle_position[index] = world.obstacle_position(index)[0]

    record(0)
    last = n_steps
    for step in range(n_steps):
        done: StepRecord = flight.step()
        commands[step] = done.bank_command[0]
        record(step + 1)
        if progress is not None:
            progress(step + 1, n_steps)
        if not flight.active.any():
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
        active=active[keep],
        obstacle_position=obstacle_position[keep],
        reached=flight.reached[0].copy(),
        time_to_goal=flight.time_to_goal[0].copy(),
    )
