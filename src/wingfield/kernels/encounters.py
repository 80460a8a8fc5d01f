"""A compiled step for batches of independent encounters, with the campaign's metrics.

:func:`fly_encounter_steps` advances B runs of N UAVs (and M constant-velocity
obstacles each) by a range of steps. It is the step of :func:`wingfield.sim.simulate`
with a batch axis, built from the shared compiled pieces: every UAV's command from one
snapshot (:func:`~wingfield.kernels._step.agent_force` and
:func:`~wingfield.kernels._step.bank_from_force`, with the guidance memory of jitter
suppression), then the coordinated-turn model and arrival of the compiled swarm step
(polynomial trigonometry where it holds for the UAV, the library functions otherwise),
and the metrics of :mod:`wingfield.metrics` accumulated as it goes: closest approach of
every pair within each step, path length, largest bank, bank-command reversals with a
dead band, and the interpolated time of arrival.

What a UAV perceives of the others is either the truth (``perceived`` false) or given
per step by the caller, ``seen_position`` / ``seen_velocity`` / ``seen`` of shape
``(B, N, K)`` over all ``K = N + M`` bodies (the observer's own entry is ignored); then
only one step may be flown per call.

Runs never interact: each run's arithmetic depends only on its own arrays, in the same
order whatever the batch, so a run's result does not depend on the other runs of its
batch. The kernel is compiled without ``fastmath`` (no reassociation, no fused
multiply-adds), so its results do not depend on which x86-64 machine flies it either.
It runs on one thread: a campaign's parallelism is its worker processes.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

from wingfield.fields._vectors import FloatArray
from wingfield.kernels._step import (
    M_BANK,
    M_FORCE_EAST,
    M_FORCE_NORTH,
    agent_force,
    attraction_force,
    bank_from_force,
    segment_distance,
)
from wingfield.kernels.stepper import _BLOCK, _advance_block

__all__ = ["fly_encounter_steps"]

BoolArray = NDArray[np.bool_]
IntArray = NDArray[np.int64]


@njit(cache=True, error_model="numpy")
def fly_encounter_steps(
    first_step: int,
    last_step: int,
    dt: float,
    gravity: float,
    deadband: float,
    n_agents: int,
    n_steps: IntArray,
    steps: IntArray,
    position: FloatArray,
    course: FloatArray,
    bank: FloatArray,
    roll_rate: FloatArray,
    velocity: FloatArray,
    airspeed: FloatArray,
    goal: FloatArray,
    goal_radius: FloatArray,
    params: FloatArray,
    polynomial: BoolArray,
    memory: FloatArray,
    active: BoolArray,
    reached: BoolArray,
    time_to_goal: FloatArray,
    path_length: FloatArray,
    max_bank: FloatArray,
    reversals: IntArray,
    last_sign: FloatArray,
    obstacle_start: FloatArray,
    obstacle_velocity: FloatArray,
    radius: FloatArray,
    pair_first: IntArray,
    pair_second: IntArray,
    separation: FloatArray,
    perceived: bool,
    seen_position: FloatArray,
    seen_velocity: FloatArray,
    seen: BoolArray,
    transition: FloatArray,
    substeps: int,
    substep: float,
) -> int:
    """Fly steps ``first_step`` to ``last_step - 1`` of B runs, in place.

    Parameters
    ----------
    first_step, last_step : int
        The steps to fly (the obstacles' positions and the times of arrival follow from
        the step number).
    dt, gravity, deadband : float
        Step [s], gravity [m/s^2], dead band of the reversal count [rad].
    n_agents : int
        N, the UAVs of each run; the per-UAV arrays hold run ``r``'s UAV ``i`` at
        ``r N + i``.
    n_steps, steps : ndarray of int64, shape (B,)
        Steps each run lasts at most; steps flown so far (counted while any UAV of the
        run flies).
    position, velocity, goal : ndarray, shape (B N, 2)
    course, bank, roll_rate, airspeed, goal_radius : ndarray, shape (B N)
    params : ndarray, shape (B N, PARAMETER_COLUMNS)
        Each UAV's guidance parameter row (:func:`guidance_parameter_row`).
    polynomial : ndarray of bool, shape (B N)
        Whether the model step may use polynomial trigonometry for that UAV.
    memory : ndarray, shape (B N, MEMORY_COLUMNS)
        The guidance memory (columns ``M_*`` of :mod:`wingfield.kernels._step`: the last
        bank command and the low-passed force direction), NaN before the first step.
    active, reached : ndarray of bool, shape (B N)
    time_to_goal, path_length, max_bank, last_sign : ndarray, shape (B N)
    reversals : ndarray of int64, shape (B N)
    obstacle_start, obstacle_velocity : ndarray, shape (B, M, 2)
    radius : ndarray, shape (B, K)
        Protected radius of every body, UAVs first.
    pair_first, pair_second : ndarray of int64, shape (P,)
        Body indices of the pairs whose separation is tracked.
    separation : ndarray, shape (B, P)
        Closest approach of each pair so far [m].
    perceived : bool
        Use ``seen_*`` for what each UAV perceives (one step only).
    seen_position, seen_velocity : ndarray, shape (B, N, K, 2)
    seen : ndarray of bool, shape (B, N, K)
    transition : ndarray, shape (4,)
        The roll loop's transition matrix over one sub-step, row by row.
    substeps : int
    substep : float
        [s]

    Returns
    -------
    int
        The first step not flown (``last_step``, or earlier when no run flies any more).
    """
    runs = n_steps.shape[0]
    count = runs * n_agents
    n_obstacles = obstacle_start.shape[1]
    n_bodies = n_agents + n_obstacles
    body_position = np.empty((n_bodies, 2))
    body_velocity = np.empty((n_bodies, 2))
    body_radius = np.empty(n_bodies)
    body_cutoff_squared = np.full(n_bodies, np.inf)
    no_bodies = np.empty(0)
    no_index = np.zeros(1, dtype=np.int64)
    alive = np.zeros(count, dtype=np.bool_)
    poly_alive = np.zeros(count, dtype=np.bool_)
    library_alive = np.zeros(count, dtype=np.bool_)
    command = np.zeros(count)
    old = np.empty((count, 2))
    arrived = np.zeros(count, dtype=np.bool_)
    entry = np.zeros(count)
    library_arrived = np.zeros(count, dtype=np.bool_)
    library_entry = np.zeros(count)
    obstacle_now = np.empty((n_obstacles, 2))
    obstacle_next = np.empty((n_obstacles, 2))
    step = first_step
    while step < last_step:
        flying = 0
        any_library = False
        for run in range(runs):
            running = False
            for agent in range(run * n_agents, (run + 1) * n_agents):
                alive[agent] = active[agent] and step < n_steps[run]
                running = running or alive[agent]
                poly_alive[agent] = alive[agent] and polynomial[agent]
                library_alive[agent] = alive[agent] and not polynomial[agent]
                any_library = any_library or library_alive[agent]
            if running:
                steps[run] += 1
                flying += 1
        if flying == 0:
            break
        now = step * dt
        # every command from one snapshot
        for run in range(runs):
            base = run * n_agents
            for obstacle in range(n_obstacles):
                obstacle_now[obstacle, 0] = (
                    obstacle_start[run, obstacle, 0] + obstacle_velocity[run, obstacle, 0] * now
                )
                obstacle_now[obstacle, 1] = (
                    obstacle_start[run, obstacle, 1] + obstacle_velocity[run, obstacle, 1] * now
                )
            for agent in range(n_agents):
                own = base + agent
                command[own] = 0.0
                if not alive[own]:
                    continue
                found = 0
                for body in range(n_bodies):
                    if body == agent:
                        continue
                    if body < n_agents and not active[base + body]:
                        continue  # arrived UAVs are no longer seen
                    if perceived:
                        if not seen[run, agent, body]:
                            continue
                        body_position[found, 0] = seen_position[run, agent, body, 0]
                        body_position[found, 1] = seen_position[run, agent, body, 1]
                        body_velocity[found, 0] = seen_velocity[run, agent, body, 0]
                        body_velocity[found, 1] = seen_velocity[run, agent, body, 1]
                    elif body < n_agents:
                        other = base + body
                        body_position[found, 0] = position[other, 0]
                        body_position[found, 1] = position[other, 1]
                        body_velocity[found, 0] = velocity[other, 0]
                        body_velocity[found, 1] = velocity[other, 1]
                    else:
                        obstacle = body - n_agents
                        body_position[found, 0] = obstacle_now[obstacle, 0]
                        body_position[found, 1] = obstacle_now[obstacle, 1]
                        body_velocity[found, 0] = obstacle_velocity[run, obstacle, 0]
                        body_velocity[found, 1] = obstacle_velocity[run, obstacle, 1]
                    body_radius[found] = radius[run, body]
                    found += 1
                force_x, force_y = agent_force(
                    position[own, 0], position[own, 1], velocity[own, 0], velocity[own, 1],
                    goal[own, 0], goal[own, 1], params[own], no_bodies, no_bodies, no_bodies,
                    no_bodies, no_bodies, no_bodies, body_position[:found],
                    body_velocity[:found], body_radius[:found], body_cutoff_squared[:found],
                    False, no_index, 0.0, 0.0, 1.0, 1, 1,
                )  # fmt: skip
                attraction_x, attraction_y = attraction_force(
                    position[own, 0], position[own, 1], goal[own, 0], goal[own, 1], params[own]
                )
                command[own], east, north = bank_from_force(
                    force_x, force_y, attraction_x, attraction_y, velocity[own, 0],
                    velocity[own, 1], course[own], airspeed[own], params[own],
                    memory[own, M_BANK], memory[own, M_FORCE_EAST], memory[own, M_FORCE_NORTH],
                    gravity,
                )  # fmt: skip
                memory[own, M_BANK] = command[own]
                memory[own, M_FORCE_EAST] = east
                memory[own, M_FORCE_NORTH] = north
        # then every UAV moves
        old[:, :] = position
        for first in range(0, count, _BLOCK):
            last = min(count, first + _BLOCK)
            _advance_block(
                first, last, position, course, bank, roll_rate, velocity, airspeed, command,
                poly_alive, goal, goal_radius, transition, substeps, substep, gravity,
                arrived, entry, True,
            )  # fmt: skip
            if any_library:
                _advance_block(
                    first, last, position, course, bank, roll_rate, velocity, airspeed,
                    command, library_alive, goal, goal_radius, transition, substeps, substep,
                    gravity, library_arrived, library_entry, False,
                )  # fmt: skip
                for agent in range(first, last):
                    if library_alive[agent]:
                        arrived[agent] = library_arrived[agent]
                        entry[agent] = library_entry[agent]
        # the metrics of the step
        following = (step + 1) * dt
        for run in range(runs):
            base = run * n_agents
            for obstacle in range(n_obstacles):
                obstacle_now[obstacle, 0] = (
                    obstacle_start[run, obstacle, 0] + obstacle_velocity[run, obstacle, 0] * now
                )
                obstacle_now[obstacle, 1] = (
                    obstacle_start[run, obstacle, 1] + obstacle_velocity[run, obstacle, 1] * now
                )
                obstacle_next[obstacle, 0] = (
                    obstacle_start[run, obstacle, 0]
                    + obstacle_velocity[run, obstacle, 0] * following
                )
                obstacle_next[obstacle, 1] = (
                    obstacle_start[run, obstacle, 1]
                    + obstacle_velocity[run, obstacle, 1] * following
                )
            for pair in range(pair_first.shape[0]):
                one = base + pair_first[pair]
                if not alive[one]:
                    continue
                body = pair_second[pair]
                if body < n_agents:
                    other = base + body
                    if not alive[other]:
                        continue
                    start_x = old[other, 0]
                    start_y = old[other, 1]
                    end_x = position[other, 0]
                    end_y = position[other, 1]
                else:
                    start_x = obstacle_now[body - n_agents, 0]
                    start_y = obstacle_now[body - n_agents, 1]
                    end_x = obstacle_next[body - n_agents, 0]
                    end_y = obstacle_next[body - n_agents, 1]
                gap = segment_distance(
                    old[one, 0] - start_x,
                    old[one, 1] - start_y,
                    position[one, 0] - end_x,
                    position[one, 1] - end_y,
                )
                separation[run, pair] = min(separation[run, pair], gap)
            for own in range(base, base + n_agents):
                if not alive[own]:
                    continue
                if arrived[own]:
                    time_to_goal[own] = step * dt + entry[own] * dt
                    reached[own] = True
                    active[own] = False
                path_length[own] += math.hypot(
                    position[own, 0] - old[own, 0], position[own, 1] - old[own, 1]
                )
                max_bank[own] = max(max_bank[own], abs(bank[own]))
                held = command[own]
                sign = 0.0
                if abs(held) > deadband:
                    sign = 1.0 if held > 0.0 else -1.0
                if sign != 0.0:
                    if last_sign[own] != 0.0 and sign != last_sign[own]:
                        reversals[own] += 1
                    last_sign[own] = sign
        step += 1
    return step
