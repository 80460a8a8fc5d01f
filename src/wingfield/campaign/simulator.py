"""The batched simulator: B independent encounters of the same shape, flown at once.

It is :func:`wingfield.sim.simulate` with a leading batch axis: every step computes each
UAV's command from one snapshot with :func:`wingfield.guidance.guidance_commands` and
:func:`~wingfield.guidance.bank_command`, moves every UAV with
:func:`wingfield.models.coordinated_turn_step`, and detects arrival within the step at
the goal-radius crossing. The metrics follow :mod:`wingfield.metrics`: separation is the
closest approach within each step, the bank-reversal count has a 0.5 degree dead band,
extra path is measured up to where the UAV stopped. They are accumulated step by step, so
no trajectory is kept (except on request, for tests).

Two engines fly that step. ``"compiled"`` (the default for every law the kernels
implement) is :func:`wingfield.kernels.encounters.fly_encounter_steps`, a numba loop over
the batch built on the shared compiled guidance and model kernels; it agrees with
:func:`~wingfield.sim.simulate` to 1e-9 m (tested; measured about 1e-13 m: compiled
``tan``, ``atan2`` and ``hypot`` and the polynomial model trigonometry differ from
numpy's at the last bit). ``"numpy"``
is the library's numpy functions over the batch, one step at a time: bit-identical with
:func:`~wingfield.sim.simulate`, kept as the reference and for the laws without a kernel
(Khatib's field, the path attraction, circular contours). The fault models
(:class:`~wingfield.campaign.faults.Tracks`) are numpy in both.

Runs never interact: all arithmetic is elementwise along the batch axis and nothing is
reduced across runs, so a run's result does not depend on the other runs of its batch.
Each run ends at its own step count, or when all its UAVs have arrived. Finished runs
are dropped from the arrays as the batch goes on (which changes no run's arithmetic).
The guidance memory of jitter suppression (every field of
:class:`~wingfield.guidance.GuidanceMemory`, per UAV) is carried from step to step exactly
as :func:`~wingfield.sim.simulate` carries it.
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from wingfield.campaign.faults import Tracks
from wingfield.campaign.sampling import BatchSetup
from wingfield.fields._vectors import FloatArray
from wingfield.guidance import GuidanceMemory, GuidanceParams, guidance_step
from wingfield.metrics import DEFAULT_REVERSAL_DEADBAND
from wingfield.models.fixed_wing import (
    FixedWingParams,
    FixedWingState,
    coordinated_turn_step,
    initial_state,
)
from wingfield.sim.simulate import closest_point_on_segment

__all__ = ["ENGINES", "BatchFlight", "compiled_supports", "fly_batch"]

#: The fields of the guidance memory, carried per UAV as arrays ``memory_<field>``.
_MEMORY_FIELDS = tuple(item.name for item in fields(GuidanceMemory))


@dataclass(frozen=True)
class BatchFlight:
    """Results of B runs of N UAVs.

    Attributes
    ----------
    pair_min_separation : ndarray, shape (B, P)
        Closest approach of each pair [m] (infinite if never flown together), for the
        pairs of :attr:`pairs`.
    pairs : tuple of (int, int)
        Body indices (agents first, then obstacles) of each pair with at least one agent.
    pair_radius : ndarray, shape (B, P)
        The protected radius of each pair (the larger ``b``) [m].
    reached : ndarray of bool, shape (B, N)
    time_to_goal : ndarray, shape (B, N)
        [s], NaN where not reached.
    path_length, extra_path_length : ndarray, shape (B, N)
        [m]
    max_bank : ndarray, shape (B, N)
        [rad]
    bank_reversals : ndarray of int64, shape (B, N)
    steps : ndarray of int64, shape (B,)
        Steps each run was flown.
    position : ndarray, shape (B, T, N, 2) or None
        Every sample, when recorded; samples after a run ended repeat its last one.
    """

    pair_min_separation: FloatArray
    pairs: tuple[tuple[int, int], ...]
    pair_radius: FloatArray
    reached: NDArray[np.bool_]
    time_to_goal: FloatArray
    path_length: FloatArray
    extra_path_length: FloatArray
    max_bank: FloatArray
    bank_reversals: NDArray[np.int64]
    steps: NDArray[np.int64]
    position: FloatArray | None = None

    @property
    def min_separation(self) -> FloatArray:
        """Smallest separation over all pairs of each run ``(B,)`` [m]."""
        result: FloatArray = np.min(self.pair_min_separation, axis=1)
        return result

    @property
    def violated(self) -> NDArray[np.bool_]:
        """Whether any pair of each run came within its protected radius ``(B,)``."""
        result: NDArray[np.bool_] = np.any(self.pair_min_separation < self.pair_radius, axis=1)
        return result


def _entry_fraction(offset: FloatArray, motion: FloatArray, radius: FloatArray) -> FloatArray:
    """First fraction of a step at which ``|offset + s motion|`` falls to ``radius``."""
    a = np.sum(motion * motion, axis=-1)
    b = np.sum(offset * motion, axis=-1)
    c = np.sum(offset * offset, axis=-1) - radius**2
    discriminant = np.maximum(b * b - a * c, 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        root = np.where(a > 0.0, (-b - np.sqrt(discriminant)) / a, 0.0)
    result: FloatArray = np.where(c <= 0.0, 0.0, np.clip(root, 0.0, 1.0))
    return result


def _closest_distance(start: FloatArray, end: FloatArray) -> FloatArray:
    """:func:`~wingfield.sim.simulate.closest_point_on_segment`'s distance, term by term.

    The same arithmetic in the same order on contiguous components (a sum over the two
    components of a vector is their plain sum), only faster.
    """
    start_x = np.ascontiguousarray(start[..., 0])
    start_y = np.ascontiguousarray(start[..., 1])
    motion_x = end[..., 0] - start_x
    motion_y = end[..., 1] - start_y
    length_squared = motion_x * motion_x + motion_y * motion_y
    with np.errstate(divide="ignore", invalid="ignore"):
        fraction = np.where(
            length_squared > 0.0,
            -(start_x * motion_x + start_y * motion_y) / length_squared,
            0.0,
        )
    fraction = np.clip(fraction, 0.0, 1.0)
    result: FloatArray = np.hypot(start_x + fraction * motion_x, start_y + fraction * motion_y)
    return result


def _freeze(old: FixedWingState, new: FixedWingState, moving: NDArray[np.bool_]) -> FixedWingState:
    return FixedWingState(
        np.where(moving[..., None], new.position, old.position),
        np.where(moving, new.course, old.course),
        np.where(moving, new.bank, old.bank),
        np.where(moving, new.roll_rate, old.roll_rate),
        old.airspeed,
    )


#: The engines of :func:`fly_batch`.
ENGINES: tuple[str, ...] = ("auto", "compiled", "numpy")


def compiled_supports(params: GuidanceParams) -> bool:
    """Whether the compiled engine implements a law (see
    :func:`wingfield.kernels.stepper.guidance_parameter_row`: the Cauchy law or none,
    bounded or linear attraction, elliptic contours)."""
    from wingfield.kernels.stepper import guidance_parameter_row

    try:
        guidance_parameter_row(params, 1.0)
    except ValueError:
        return False
    return True


def fly_batch(
    setup: BatchSetup,
    params: GuidanceParams,
    dt: float,
    *,
    faults: bool = True,
    vehicle: FixedWingParams | None = None,
    record: bool = False,
    deadband: float = DEFAULT_REVERSAL_DEADBAND,
    engine: str = "auto",
) -> BatchFlight:
    """Fly B encounters at once.

    Parameters
    ----------
    setup : BatchSetup
        Starts, goals, obstacles, step counts and fault levels of each run.
    params : GuidanceParams
        The law every UAV runs (``method="none"`` for the unmitigated flight).
    dt : float
        Step [s].
    faults : bool
        Perceive the other bodies through the fault models of ``setup`` (ignored when
        the law ignores them, ``method="none"``); false: perfect knowledge.
    vehicle : FixedWingParams, optional
    record : bool
        Keep every sample's positions (for tests and plots).
    deadband : float
        Dead band of the bank-reversal count [rad].
    engine : {"auto", "compiled", "numpy"}
        ``"compiled"``: the numba step of :mod:`wingfield.kernels.encounters`;
        ``"numpy"``: the library's numpy functions (the reference, and the engine of the
        laws the kernels do not implement); ``"auto"``: compiled when
        :func:`compiled_supports` the law, numpy otherwise. The choice depends on the law
        alone, so every batch of a campaign is flown by the same engine.

    Returns
    -------
    BatchFlight
    """
    if engine not in ENGINES:
        raise ValueError(f"engine must be one of {', '.join(ENGINES)}, got {engine!r}")
    vehicle = vehicle or FixedWingParams()
    if engine == "auto":
        engine = "compiled" if compiled_supports(params) else "numpy"
    if engine == "numpy":
        return _fly_numpy(setup, params, dt, faults, vehicle, record, deadband)
    return _fly_compiled(setup, params, dt, faults, vehicle, record, deadband)


def _pairs(n_agents: int, n_bodies: int) -> tuple[tuple[int, int], ...]:
    """Body indices of every pair with at least one agent, agent first."""
    return tuple((i, j) for i in range(n_agents) for j in range(i + 1, n_bodies))


def _create_tracks(setup: BatchSetup, n_agents: int, n_bodies: int) -> Tracks:
    return Tracks.create(
        setup.noise_key,
        setup.position_noise,
        setup.latency_steps,
        setup.interval_steps,
        setup.dropout_probability,
        n_agents,
        n_bodies,
    )


def _fly_compiled(
    setup: BatchSetup,
    params: GuidanceParams,
    dt: float,
    faults: bool,
    vehicle: FixedWingParams,
    record: bool,
    deadband: float,
) -> BatchFlight:
    """The compiled engine: :func:`~wingfield.kernels.encounters.fly_encounter_steps`.

    Without faults the kernel flies up to :data:`_COMPACT_EVERY` steps per call; with
    faults the tracks are updated here (numpy) and the kernel flies one step per call.
    """
    from wingfield.kernels._step import MEMORY_COLUMNS
    from wingfield.kernels.encounters import fly_encounter_steps
    from wingfield.kernels.stepper import (
        _polynomial_trigonometry_holds,
        _transition,
        guidance_parameter_row,
    )

    size, n_agents, _ = setup.start.shape
    n_obstacles = setup.obstacle_start.shape[1]
    n_bodies = n_agents + n_obstacles
    max_steps = int(np.max(setup.n_steps)) if size else 0
    pairs = _pairs(n_agents, n_bodies)
    pair_first = np.array([i for i, _ in pairs], dtype=np.int64)
    pair_second = np.array([j for _, j in pairs], dtype=np.int64)
    row = guidance_parameter_row(params, dt)
    transition, substeps, substep = _transition(vehicle, dt)
    airspeed = np.ascontiguousarray(setup.airspeed, dtype=np.float64)
    # decided for each UAV on its own airspeed, so that no run depends on its batch
    if _polynomial_trigonometry_holds(
        airspeed.reshape(-1), row[None, :], vehicle.gravity, substep
    ):
        polynomial = np.ones((size, n_agents), dtype=bool)
    else:
        polynomial = np.array(
            [
                _polynomial_trigonometry_holds(
                    np.array([speed]), row[None, :], vehicle.gravity, substep
                )
                for speed in airspeed.reshape(-1).tolist()
            ],
            dtype=bool,
        ).reshape(size, n_agents)
    tracks = None
    if faults and params.method != "none" and setup.has_faults:
        tracks = _create_tracks(setup, n_agents, n_bodies)

    state = initial_state(setup.start, setup.course, airspeed)
    velocity = state.velocity
    # every per-run array, batch axis first; finished runs are dropped from all of them
    run: dict[str, NDArray[Any]] = {
        "row": np.arange(size, dtype=np.intp),
        "n_steps": setup.n_steps,
        "steps": np.zeros(size, dtype=np.int64),
        "position": state.position,
        "course": state.course,
        "bank": state.bank,
        "roll_rate": state.roll_rate,
        "velocity": velocity,
        "airspeed": state.airspeed,
        "goal": setup.goal,
        "goal_radius": setup.goal_radius,
        "params": np.broadcast_to(row, (size, n_agents, row.size)),
        "polynomial": polynomial,
        "memory": np.full((size, n_agents, MEMORY_COLUMNS), np.nan),
        "active": np.ones((size, n_agents), dtype=bool),
        "reached": np.zeros((size, n_agents), dtype=bool),
        "time_to_goal": np.full((size, n_agents), np.nan),
        "path_length": np.zeros((size, n_agents)),
        "max_bank": np.zeros((size, n_agents)),
        "reversals": np.zeros((size, n_agents), dtype=np.int64),
        "last_sign": np.zeros((size, n_agents)),
        "obstacle_start": setup.obstacle_start,
        "obstacle_velocity": setup.obstacle_velocity,
        "radius": setup.radius,
        "separation": np.full((size, len(pairs)), np.inf),
    }
    run = {name: np.array(value, order="C", copy=True) for name, value in run.items()}
    final = {name: run[name].copy() for name in _OUTPUTS}
    history = [run["position"].copy()] if record else None
    no_position = np.zeros((0, n_agents, n_bodies, 2))
    no_seen = np.zeros((0, n_agents, n_bodies), dtype=bool)

    step = 0
    while step < max_steps:
        if not record and step % _COMPACT_EVERY == 0 and run["row"].size > 8:
            alive = run["active"] & (step < run["n_steps"])[:, None]
            running = np.any(alive, axis=1)
            if np.count_nonzero(running) < _COMPACT_BELOW * running.size:
                _store(final, run)
                keep = np.flatnonzero(running)
                run = {name: value[keep] for name, value in run.items()}
                if tracks is not None:
                    tracks = tracks.select(keep)
        if tracks is not None or record:
            until = step + 1
        else:
            until = min(max_steps, (step // _COMPACT_EVERY + 1) * _COMPACT_EVERY)
        seen_position, seen_velocity, seen = no_position, no_position, no_seen
        if tracks is not None:
            now = step * dt
            obstacle_now = run["obstacle_start"] + run["obstacle_velocity"] * now
            tracks.update(
                step,
                np.concatenate((run["position"], obstacle_now), axis=1),
                np.concatenate((run["velocity"], run["obstacle_velocity"]), axis=1),
            )
            seen_position, seen_velocity = tracks.perceived(step, dt)
            seen = tracks.seen
        count = run["row"].size * n_agents
        reached_step = fly_encounter_steps(
            step,
            until,
            dt,
            vehicle.gravity,
            deadband,
            n_agents,
            run["n_steps"],
            run["steps"],
            run["position"].reshape(count, 2),
            run["course"].reshape(count),
            run["bank"].reshape(count),
            run["roll_rate"].reshape(count),
            run["velocity"].reshape(count, 2),
            run["airspeed"].reshape(count),
            run["goal"].reshape(count, 2),
            run["goal_radius"].reshape(count),
            run["params"].reshape(count, row.size),
            run["polynomial"].reshape(count),
            run["memory"].reshape(count, MEMORY_COLUMNS),
            run["active"].reshape(count),
            run["reached"].reshape(count),
            run["time_to_goal"].reshape(count),
            run["path_length"].reshape(count),
            run["max_bank"].reshape(count),
            run["reversals"].reshape(count),
            run["last_sign"].reshape(count),
            run["obstacle_start"],
            run["obstacle_velocity"],
            run["radius"],
            pair_first,
            pair_second,
            run["separation"],
            tracks is not None,
            np.ascontiguousarray(seen_position),
            np.ascontiguousarray(seen_velocity),
            np.ascontiguousarray(seen),
            transition,
            substeps,
            substep,
        )
        if reached_step < until:
            break  # no run flies any more
        if history is not None:
            history.append(run["position"].copy())
        step = until
    _store(final, run)
    return _result(setup, pairs, final, history)


def _fly_numpy(
    setup: BatchSetup,
    params: GuidanceParams,
    dt: float,
    faults: bool,
    vehicle: FixedWingParams,
    record: bool,
    deadband: float,
) -> BatchFlight:
    """The numpy engine: :func:`wingfield.guidance.guidance_step` and
    :func:`wingfield.models.coordinated_turn_step` over the batch, one step at a time."""
    size, n_agents, _ = setup.start.shape
    n_obstacles = setup.obstacle_start.shape[1]
    n_bodies = n_agents + n_obstacles
    max_steps = int(np.max(setup.n_steps)) if size else 0

    pairs = _pairs(n_agents, n_bodies)
    first = np.array([i for i, _ in pairs], dtype=np.intp)
    second = np.array([j for _, j in pairs], dtype=np.intp)
    # each UAV sees every body but itself
    others = np.array(
        [[j for j in range(n_bodies) if j != i] for i in range(n_agents)], dtype=np.intp
    ).reshape(n_agents, n_bodies - 1)
    observer = np.arange(n_agents, dtype=np.intp)[:, None]
    obstacle_ones = np.ones((size, n_obstacles), dtype=bool)
    tracks = None
    if faults and params.method != "none" and setup.has_faults:
        tracks = _create_tracks(setup, n_agents, n_bodies)

    state = initial_state(setup.start, setup.course, setup.airspeed)
    # every per-run array, batch axis first; finished runs are dropped from all of them
    run: dict[str, NDArray[Any]] = {
        "row": np.arange(size, dtype=np.intp),
        "start": setup.start,
        "goal": setup.goal,
        "goal_radius": setup.goal_radius,
        "n_steps": setup.n_steps,
        "obstacle_start": setup.obstacle_start,
        "obstacle_velocity": setup.obstacle_velocity,
        "radius": setup.radius,
        "position": state.position,
        "course": state.course,
        "bank": state.bank,
        "roll_rate": state.roll_rate,
        "airspeed": state.airspeed,
        **{f"memory_{name}": np.full((size, n_agents), np.nan) for name in _MEMORY_FIELDS},
        "active": np.ones((size, n_agents), dtype=bool),
        "reached": np.zeros((size, n_agents), dtype=bool),
        "time_to_goal": np.full((size, n_agents), np.nan),
        "separation": np.full((size, len(pairs)), np.inf),
        "path_length": np.zeros((size, n_agents)),
        "max_bank": np.zeros((size, n_agents)),
        "reversals": np.zeros((size, n_agents), dtype=np.int64),
        "last_sign": np.zeros((size, n_agents)),
        "steps": np.zeros(size, dtype=np.int64),
        "obstacle_ones": obstacle_ones,
    }
    final = {name: run[name].copy() for name in _OUTPUTS}
    history = [state.position.copy()] if record else []

    for step in range(max_steps):
        alive: NDArray[np.bool_] = run["active"] & (step < run["n_steps"])[:, None]
        running: NDArray[np.bool_] = np.any(alive, axis=1)
        if (
            not record
            and step % _COMPACT_EVERY == 0
            and running.size > 8
            and np.count_nonzero(running) < _COMPACT_BELOW * running.size
        ):
            _store(final, run)
            keep = np.flatnonzero(running)
            run = {name: value[keep] for name, value in run.items()}
            if tracks is not None:
                tracks = tracks.select(keep)
            alive = alive[keep]
            running = running[keep]
        if not running.any():
            break
        run["steps"] += running
        state = FixedWingState(
            run["position"], run["course"], run["bank"], run["roll_rate"], run["airspeed"]
        )
        goal = run["goal"]
        velocity = state.velocity
        obstacle_now = run["obstacle_start"] + run["obstacle_velocity"] * (step * dt)
        obstacle_next = run["obstacle_start"] + run["obstacle_velocity"] * ((step + 1) * dt)
        body_position = np.concatenate((state.position, obstacle_now), axis=1)
        body_velocity = np.concatenate((velocity, run["obstacle_velocity"]), axis=1)
        body_active = np.concatenate((run["active"], run["obstacle_ones"]), axis=1)
        counted = body_active[:, others]
        if tracks is not None:
            tracks.update(step, body_position, body_velocity)
            seen_position, seen_velocity = tracks.perceived(step, dt)
            seen_position = seen_position[:, observer, others]
            seen_velocity = seen_velocity[:, observer, others]
            counted = counted & tracks.seen[:, observer, others]
        else:
            seen_position = body_position[:, others]
            seen_velocity = body_velocity[:, others]
        command, remembered = guidance_step(
            state.position[:, :, None, :],
            velocity[:, :, None, :],
            state.course[:, :, None],
            state.airspeed[:, :, None],
            goal[:, :, None, :],
            run["start"][:, :, None, :],
            seen_position,
            seen_velocity,
            run["radius"][:, others],
            counted[:, :, None, :],
            params,
            GuidanceMemory(*(run[f"memory_{name}"][:, :, None] for name in _MEMORY_FIELDS)),
            dt,
            gravity=vehicle.gravity,
        )
        command = np.where(alive, command[..., 0], 0.0)
        for name in _MEMORY_FIELDS:
            key = f"memory_{name}"
            run[key] = np.where(alive, getattr(remembered, name)[..., 0], run[key])
        moved = coordinated_turn_step(state, command, vehicle, dt)
        new_state = _freeze(state, moved, alive)

        # arrival within the step, at the goal-radius crossing; only UAVs that start the
        # step within reach of their goal radius can arrive (the exact test follows)
        from_goal = state.position - goal
        near = alive & (
            np.hypot(from_goal[..., 0], from_goal[..., 1])
            <= run["goal_radius"] + _REACH * run["airspeed"] * dt
        )
        arrived = near
        if near.any():
            where = np.nonzero(near)
            distance, _ = closest_point_on_segment(
                from_goal[where], new_state.position[where] - goal[where]
            )
            arrived = np.zeros_like(near)
            arrived[where] = distance <= run["goal_radius"][where]
            if arrived.any():
                where = np.nonzero(arrived)
                entry = _entry_fraction(
                    from_goal[where],
                    new_state.position[where] - state.position[where],
                    run["goal_radius"][where],
                )
                time_to_goal = run["time_to_goal"].copy()
                time_to_goal[where] = step * dt + entry * dt
                run["time_to_goal"] = time_to_goal
                run["reached"] = run["reached"] | arrived

        # separation within the step, while the agent of the pair is flying
        new_bodies = np.concatenate((new_state.position, obstacle_next), axis=1)
        gap = _closest_distance(
            body_position[:, first] - body_position[:, second],
            new_bodies[:, first] - new_bodies[:, second],
        )
        alive_bodies = np.concatenate((alive, run["obstacle_ones"]), axis=1)
        pair_counted = alive[:, first] & alive_bodies[:, second]
        run["separation"] = np.minimum(run["separation"], np.where(pair_counted, gap, np.inf))

        # path and control
        motion = new_state.position - state.position
        run["path_length"] = run["path_length"] + np.where(
            alive, np.hypot(motion[..., 0], motion[..., 1]), 0.0
        )
        run["max_bank"] = np.maximum(run["max_bank"], np.where(alive, np.abs(new_state.bank), 0.0))
        sign = np.where(alive, np.sign(command) * (np.abs(command) > deadband), 0.0)
        decided = sign != 0.0
        last_sign = run["last_sign"]
        run["reversals"] = run["reversals"] + (decided & (last_sign != 0.0) & (sign != last_sign))
        run["last_sign"] = np.where(decided, sign, last_sign)

        run["position"] = new_state.position
        run["course"] = new_state.course
        run["bank"] = new_state.bank
        run["roll_rate"] = new_state.roll_rate
        run["active"] = run["active"] & ~arrived
        if record:
            history.append(new_state.position.copy())
    _store(final, run)
    return _result(setup, pairs, final, history if record else None)


def _result(
    setup: BatchSetup,
    pairs: tuple[tuple[int, int], ...],
    final: dict[str, NDArray[Any]],
    history: list[FloatArray] | None,
) -> BatchFlight:
    """The flight's figures from the final per-run arrays of :data:`_OUTPUTS`."""
    first = np.array([i for i, _ in pairs], dtype=np.intp)
    second = np.array([j for _, j in pairs], dtype=np.intp)
    start = setup.start
    line = setup.goal - start
    line_length = np.maximum(np.hypot(line[..., 0], line[..., 1]), 1e-12)
    along = np.sum((final["position"] - start) * line, axis=-1) / line_length
    pair_radius = np.maximum(setup.radius[:, first], setup.radius[:, second])
    return BatchFlight(
        pair_min_separation=final["separation"],
        pairs=pairs,
        pair_radius=pair_radius,
        reached=final["reached"],
        time_to_goal=final["time_to_goal"],
        path_length=final["path_length"],
        extra_path_length=final["path_length"] - np.maximum(along, 0.0),
        max_bank=final["max_bank"],
        bank_reversals=final["reversals"],
        steps=final["steps"],
        position=np.stack(history, axis=1) if history is not None else None,
    )


#: Per-run arrays that make the result.
_OUTPUTS = (
    "position",
    "reached",
    "time_to_goal",
    "separation",
    "path_length",
    "max_bank",
    "reversals",
    "steps",
)
#: A UAV can arrive within a step only if it starts it closer to its goal than the goal
#: radius plus this many times the distance it flies in a step (the chord of a step is
#: never longer than the distance flown).
_REACH = 1.01
#: How often (in steps) the batch checks for finished runs, and below which fraction of
#: runs still flying it drops the others.
_COMPACT_EVERY = 50
_COMPACT_BELOW = 0.75


def _store(final: dict[str, NDArray[Any]], run: dict[str, NDArray[Any]]) -> None:
    """Copy the current values of the runs in ``run`` into the full-batch ``final``."""
    rows = run["row"]
    for name in _OUTPUTS:
        final[name][rows] = run[name]


def unmitigated(params: GuidanceParams) -> GuidanceParams:
    """The same law without repulsion (``method="none"``)."""
    return replace(params, method="none")
