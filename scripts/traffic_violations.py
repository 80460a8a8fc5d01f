"""Fly the benchmark's random traffic and explain every pair that breaks separation.

Usage (from the repository root)::

    .venv/bin/python scripts/traffic_violations.py N SEED [--no-cutoff] [KEY=VALUE ...]

``KEY=VALUE`` sets a field of every UAV's ``GuidanceParams`` (``k_rep0=45``,
``jitter_suppression=false``). The scenario is ``wingfield.bench.cases.traffic_scenario``
flown with the compiled engine (the benchmark's 1e-3 cutoff unless ``--no-cutoff``).

For each violating pair it prints, where the two first came within ``2 b`` of each
other: the angle between their courses, the closing cosine ``xi`` and the relative speed;
and for each of the two UAVs the heading error of its net force (attraction plus the
repulsion of every body within 20 b), the bank that error gives by the heading law alone
(saturated, before the stages of jitter suppression), the bank the swarm commanded at that
step, and the part of its repulsion along its own velocity (negative: pointing behind
it). A summary line follows, with the mean and median time to goal and the near misses
(``CompiledSwarm.closest_ratio``: the UAVs that came within 1.2 b and 1.5 b of a
higher-numbered UAV).
"""

from __future__ import annotations

import dataclasses
import math
import sys

import numpy as np
from wingfield.kernels.stepper import CompiledSwarm

from wingfield.bench.cases import (
    NEAR_MISS_RATIOS,
    RADIUS,
    SPEED,
    TOLERANCE,
    near_misses,
    traffic_scenario,
)
from wingfield.fields.cauchy import closing_cosine
from wingfield.guidance import GRAVITY, GuidanceParams, attractive_force, repulsive_force


def _value(text: str) -> object:
    if text.lower() in ("true", "false"):
        return text.lower() == "true"
    return float(text)


def _wrap(angle: float) -> float:
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def main(arguments: list[str]) -> None:
    n_agents, seed = int(arguments[0]), int(arguments[1])
    cutoff = "--no-cutoff" not in arguments
    overrides = dict(item.split("=", 1) for item in arguments[2:] if "=" in item)
    scenario = traffic_scenario(n_agents, seed)
    if overrides:
        agents = tuple(
            dataclasses.replace(
                agent,
                guidance=dataclasses.replace(
                    agent.guidance, **{key: _value(text) for key, text in overrides.items()}
                ),
            )
            for agent in scenario.agents
        )
        scenario = dataclasses.replace(scenario, agents=agents)
    params: GuidanceParams = scenario.agents[0].guidance
    swarm = CompiledSwarm(
        scenario, cutoff_tolerance=TOLERANCE if cutoff else None, count_violations=True
    )
    limit = max(1, math.ceil(scenario.duration / scenario.dt - 1e-9))
    positions, courses = [swarm.position.copy()], [swarm.course.copy()]
    actives = [swarm.active.copy()]
    commands = []
    while swarm.steps_done < limit and swarm.active.any():
        swarm.step()
        positions.append(swarm.position.copy())
        courses.append(swarm.course.copy())
        actives.append(swarm.active.copy())
        commands.append(swarm.last_command.copy())
    swarm.finish()
    position, course, active = np.array(positions), np.array(courses), np.array(actives)
    command = np.array(commands)
    goal, start = swarm.goal, swarm.start
    counts = " / ".join(str(count) for count in near_misses(swarm.closest_ratio).values())
    print(
        f"traffic N={n_agents} seed={seed} cutoff={cutoff} {overrides}: "
        f"arrived {int(swarm.reached.sum())}/{n_agents}, violating pairs {swarm.violations}, "
        f"closest {swarm.min_separation_ratio:.3f} b, "
        f"time to goal mean {float(np.nanmean(swarm.time_to_goal)):.1f} s, "
        f"median {float(np.nanmedian(swarm.time_to_goal)):.1f} s; near misses (UAVs that "
        f"came within {' / '.join(f'{ratio} b' for ratio in NEAR_MISS_RATIOS)} of a "
        f"higher-numbered UAV) {counts}"
    )
    print(
        "   i    j   t[s]  min/b  dpsi[deg]   xi  vrel[m/s] | per UAV: err[deg] "
        "bank law->commanded[deg] rep_along_v"
    )
    errors, tapered, raw_banks, along = [], [], [], []
    for first, second in sorted(swarm.violated_pairs):
        both = active[:, first] & active[:, second]
        distance = np.hypot(*(position[:, first] - position[:, second]).T)
        distance = np.where(both, distance, np.inf)
        step = int(np.flatnonzero(distance < 2.0 * RADIUS)[0])
        velocity = SPEED * np.stack((np.cos(course[step]), np.sin(course[step])), axis=-1)
        rel_pos = position[step, first] - position[step, second]
        rel_vel = velocity[first] - velocity[second]
        cells = []
        for own in (first, second):
            near = np.flatnonzero(
                active[step]
                & (np.arange(n_agents) != own)
                & (np.hypot(*(position[step] - position[step, own]).T) < 20.0 * RADIUS)
            )
            push = repulsive_force(
                position[step, own] - position[step, near],
                velocity[own] - velocity[near],
                np.full(near.size, RADIUS),
                np.ones(near.size, dtype=bool),
                params,
            )
            force = push + attractive_force(position[step, own], goal[own], start[own], params)
            error = _wrap(math.atan2(force[1], force[0]) - course[step, own])
            bank = min(
                params.max_bank, math.atan(SPEED * params.heading_gain * abs(error) / GRAVITY)
            )
            unit = velocity[own] / SPEED
            errors.append(abs(error))
            raw_banks.append(bank)
            # the command held over the step from this state, positive when it turns
            # toward the force
            given = float(command[step, own]) if step < command.shape[0] else math.nan
            tapered.append(given if error >= 0.0 else -given)
            along.append(float(push @ unit))
            cells.append(
                f"{math.degrees(abs(error)):6.1f} {math.degrees(bank):5.1f}->"
                f"{math.degrees(tapered[-1]):5.1f} {along[-1]:6.2f}"
            )
        print(
            f"{first:4d} {second:4d} {step * scenario.dt:6.1f} "
            f"{float(np.min(distance)) / RADIUS:6.3f} "
            f"{math.degrees(abs(_wrap(course[step, first] - course[step, second]))):9.1f} "
            f"{float(closing_cosine(rel_pos, rel_vel)):5.2f} {float(np.hypot(*rel_vel)):9.2f} | "
            + " | ".join(cells)
        )
    if errors:
        error_array = np.degrees(errors)
        print(
            f"summary over {len(errors)} UAVs at 2 b: heading error above 150 deg "
            f"{np.mean(error_array > 150.0):.2f}; median bank by the heading law "
            f"{np.degrees(np.median(raw_banks)):.1f} deg, "
            f"commanded (positive: toward the force) {np.degrees(np.median(tapered)):.1f} deg; "
            f"repulsion pointing behind (along v < 0) {np.mean(np.array(along) < 0):.2f}"
        )


if __name__ == "__main__":
    main(sys.argv[1:])
