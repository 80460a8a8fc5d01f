"""Random scenario files that none of the defaults were tuned on (shared by tests and sweeps)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

SIDE_M = 1200.0


def _far_from(point: np.ndarray, others: list[np.ndarray], distance: float) -> bool:
    return all(float(np.linalg.norm(point - other)) >= distance for other in others)


def random_scenario_text(rng: np.random.Generator, name: str) -> str:
    """A TOML scenario: 1-5 UAVs, 0-5 static obstacles, 0-2 intruders, in a 1.2 km square.

    Airspeeds 12-25 m/s; protected radii 10-50 m (UAVs) and 5-60 m (obstacles). Intruders
    fly at 5-20 m/s and slower than the UAV they meet (at most 0.9 of its airspeed), aimed
    at a point on that UAV's straight path, and start clear of every UAV's start by three
    radii plus 100 m. Starts and goals keep clear of static obstacles by three radii plus
    60 m and of each other by 150 m; goals are at least 500 m from their start. When there
    is room, one static obstacle sits on a UAV's straight path.
    """
    lines = [f'name = "{name}"', "duration_s = 500.0", ""]
    agents: list[tuple[np.ndarray, np.ndarray, float]] = []
    for index in range(int(rng.integers(1, 6))):
        for _ in range(10_000):
            start = rng.uniform(0.0, SIDE_M, 2)
            goal = rng.uniform(0.0, SIDE_M, 2)
            if np.linalg.norm(goal - start) < 500.0:
                continue
            if _far_from(start, [a[0] for a in agents], 150.0) and _far_from(
                goal, [a[1] for a in agents], 150.0
            ):
                break
        speed = float(rng.uniform(12.0, 25.0))
        agents.append((start, goal, speed))
        lines += [
            "[[agents]]",
            f'id = "uav{index}"',
            f"start = [{start[0]:.3f}, {start[1]:.3f}]",
            f"goal = [{goal[0]:.3f}, {goal[1]:.3f}]",
            f"airspeed_mps = {speed:.3f}",
            f"protected_radius_m = {rng.uniform(10.0, 50.0):.3f}",
            "",
        ]
    ends = [a[0] for a in agents] + [a[1] for a in agents]
    statics: list[tuple[np.ndarray, float]] = []
    candidates = []
    if rng.uniform() < 0.6:
        start, goal, _ = agents[0]
        candidates.append(start + rng.uniform(0.3, 0.7) * (goal - start))
    candidates += [rng.uniform(100.0, SIDE_M - 100.0, 2) for _ in range(int(rng.integers(0, 6)))]
    for position in candidates:
        radius = float(rng.uniform(5.0, 60.0))
        if not _far_from(position, ends, 3.0 * radius + 60.0):
            continue
        if not all(np.linalg.norm(position - p) >= 2.0 * (radius + r) + 60.0 for p, r in statics):
            continue
        statics.append((position, radius))
    for index, (position, radius) in enumerate(statics):
        lines += [
            "[[obstacles]]",
            f'id = "static{index}"',
            f"position = [{position[0]:.3f}, {position[1]:.3f}]",
            f"protected_radius_m = {radius:.3f}",
            "",
        ]
    for index in range(int(rng.integers(0, 3))):
        start, goal, speed = agents[int(rng.integers(0, len(agents)))]
        fraction = rng.uniform(0.3, 0.7)
        meeting = start + fraction * (goal - start)
        meeting_time = fraction * float(np.linalg.norm(goal - start)) / speed
        intruder_speed = float(rng.uniform(5.0, min(20.0, 0.9 * speed)))
        angle = float(rng.uniform(-math.pi, math.pi))
        velocity = intruder_speed * np.array([math.cos(angle), math.sin(angle)])
        position = meeting - velocity * meeting_time
        radius = float(rng.uniform(5.0, 40.0))
        if not _far_from(position, [a[0] for a in agents], 3.0 * radius + 100.0):
            continue
        lines += [
            "[[obstacles]]",
            f'id = "intruder{index}"',
            f"position = [{position[0]:.3f}, {position[1]:.3f}]",
            f"velocity = [{velocity[0]:.3f}, {velocity[1]:.3f}]",
            f"protected_radius_m = {radius:.3f}",
            "",
        ]
    return "\n".join(lines)


def write_random_scenarios(folder: Path, count: int, seed: int) -> list[Path]:
    """Write ``count`` random scenario files into ``folder``."""
    rng = np.random.default_rng(seed)
    paths = []
    for index in range(count):
        path = folder / f"unseen-{seed}-{index:03d}.toml"
        path.write_text(random_scenario_text(rng, f"unseen-{seed}-{index:03d}"))
        paths.append(path)
    return paths
