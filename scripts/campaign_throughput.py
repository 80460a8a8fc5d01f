"""Throughput of the campaign engine against a plain scalar Python encounter loop.

Both fly the same pairwise encounters (non-cooperative intruder, the default Cauchy law
with jitter suppression, the same fixed-wing model and step), each flown twice (with the
law and unmitigated), with the same metrics. The scalar loop uses the math module, one
encounter and one body at a time; the campaign engine is timed everything included
(sampling, both flights, metrics, Parquet part files, summary), in one process and with
local worker processes. The scalar loop's results are checked against the engine's.

The campaign flies with its default engine (compiled, numba). Before timing, one tiny
campaign is flown in a separate process, so that numba's on-disk cache holds the compiled
kernels (a one-time compilation per installation, about a minute); loading them from that
cache in every process that flies is timed.

Usage::

    python scripts/campaign_throughput.py [--runs 4000] [--scalar-runs 40] [--workers 2]
"""

from __future__ import annotations

import argparse
import math
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from wingfield.campaign import CampaignSpec, run_campaign, sample_batch
from wingfield.campaign.results import read_runs
from wingfield.guidance import GuidanceParams
from wingfield.models.fixed_wing import FixedWingParams, roll_transition_matrix

GRAVITY = 9.80665


def _wrap(angle: float) -> float:
    wrapped = math.fmod(angle + math.pi, 2.0 * math.pi)
    if wrapped < 0.0:
        wrapped += 2.0 * math.pi
    wrapped -= math.pi
    return wrapped - 2.0 * math.pi if wrapped >= math.pi else wrapped


def _cauchy(dx: float, dy: float, vx: float, vy: float, b: float, p: GuidanceParams):
    """Gradient-form Cauchy force with the head-on tie-break and the near boost, one body
    (math module)."""
    speed = math.hypot(vx, vy)
    distance = math.hypot(dx, dy)
    # the near boost, from the distance before the tie-break
    reach = p.near_reach * p.near_reach
    near = (reach - (distance / b) ** 2) / (reach - 1.0)
    lift = 1.0 + p.near_boost * max(0.0, min(1.0, near))
    if speed > 0.0:
        theta = math.atan2(vy, vx)
    elif distance > 0.0:
        theta = math.atan2(-dy, -dx)
    else:
        theta = 0.0
    xi = 0.0
    if speed > 0.0 and distance > 0.0:
        xi = max(-1.0, min(1.0, -(dx * vx + dy * vy) / (distance * speed)))
    if p.head_on_tie_break and p.tie_break_band > 0.0 and speed > 0.0 and xi > 0.0:
        nx, ny = math.sin(theta), -math.cos(theta)
        lateral = dx * nx + dy * ny
        edge = p.tie_break_band * b
        if abs(lateral) < edge:
            dx += (edge - lateral) * nx
            dy += (edge - lateral) * ny
            distance = math.hypot(dx, dy)
            xi = 0.0
            if distance > 0.0:
                xi = max(-1.0, min(1.0, -(dx * vx + dy * vy) / (distance * speed)))
    k_rep = p.k_rep0 * (math.sin(0.5 * math.pi * xi) + 1.0)
    a = b * (1.734 + xi)
    c, s = math.cos(theta), math.sin(theta)
    x = dx * c + dy * s
    y = dx * s - dy * c
    xs, ys = x / a, y / b
    u = 1.0 + p.gamma * (xs * xs + ys * ys)
    amplitude = 2.0 * k_rep / u
    along, across = (xs / u) / a, (ys / u) / b
    scale = lift * (max(1.0, b / p.reference_radius) if p.reference_radius > 0.0 else 1.0)
    return (
        scale * amplitude * (along * c + across * s),
        scale * amplitude * (along * s - across * c),
    )


def fly_scalar(
    start, goal, speed, obstacle, velocity, b, n_steps, dt, p: GuidanceParams, model
) -> tuple[float, bool, float]:
    """One encounter, one step at a time: (min separation, reached, time to goal)."""
    m00, m01, m10, m11 = roll_transition_matrix(model, dt / 10).ravel().tolist()
    substeps = max(1, math.ceil(dt / model.max_substep - 1e-9))
    substep = dt / substeps
    x, y = start
    course = _wrap(math.atan2(goal[1] - y, goal[0] - x))
    bank = roll = 0.0
    last = math.nan
    goal_radius = max(10.0, speed**2 / (GRAVITY * math.tan(p.max_bank)))
    lag = -math.expm1(-dt / p.command_filter_time) if p.command_filter_time > 0.0 else 1.0
    direction_weight = -math.expm1(-dt / p.direction_filter_time)
    east = north = math.nan
    separation = math.inf
    for step in range(n_steps):
        ox = obstacle[0] + velocity[0] * (step * dt)
        oy = obstacle[1] + velocity[1] * (step * dt)
        vx, vy = speed * math.cos(course), speed * math.sin(course)
        fx, fy = 2.0 * p.k_att * (goal[0] - x), 2.0 * p.k_att * (goal[1] - y)
        size = math.hypot(fx, fy)
        if size > p.max_attraction:
            fx, fy = fx * p.max_attraction / size, fy * p.max_attraction / size
        pull = math.hypot(fx, fy)
        if p.method == "cauchy":
            rx, ry = _cauchy(x - ox, y - oy, vx - velocity[0], vy - velocity[1], b, p)
            fx, fy = fx + rx, fy + ry
        net = math.hypot(fx, fy)
        course_cmd = math.atan2(fy, fx) if net > 0.0 else math.atan2(vy, vx)
        error = _wrap(course_cmd - course)
        if not p.jitter_suppression:
            command = math.atan(speed * p.heading_gain * error / GRAVITY)
            command = max(-p.max_bank, min(p.max_bank, command))
        else:
            # the low-passed force direction, its steadiness and the turn confidence
            ux, uy = (fx / net, fy / net) if net > 0.0 else (0.0, 0.0)
            east = ux if math.isnan(east) else east + direction_weight * (ux - east)
            north = uy if math.isnan(north) else north + direction_weight * (uy - north)
            steadiness = min(math.hypot(east, north), 1.0)
            confidence = 1.0
            if p.force_confidence > 0.0:
                reference = p.force_confidence * pull
                ratio = net / reference if reference > 0.0 else 1.0
                trusted = 0.0
                if p.steady_direction < 1.0:
                    trusted = (steadiness - p.steady_direction) / (1.0 - p.steady_direction)
                    trusted = max(0.0, min(1.0, trusted))
                confidence = max(min(1.0, ratio), trusted)
            shrunk = math.copysign(max(abs(error) - p.course_dead_zone, 0.0), error)
            command = math.atan(speed * p.heading_gain * shrunk * confidence / GRAVITY)
            command = max(-p.max_bank, min(p.max_bank, command))
            stretch = p.max_bank / (p.max_bank - p.bank_dead_zone)
            command = math.copysign(max(abs(command) - p.bank_dead_zone, 0.0) * stretch, command)
            if p.reversal_taper > 0.0:
                shifted = error
                if p.reversal_hysteresis > 0.0 and abs(error) > 0.5 * math.pi:
                    held = 0.0 if math.isnan(last) else last
                    side = (
                        math.copysign(1.0, held) if held != 0.0 else (1.0 if error > 0 else -1.0)
                    )
                    shifted = _wrap(error - side * p.reversal_hysteresis)
                factor = max(0.0, min(1.0, (math.pi - abs(shifted)) / p.reversal_taper))
                command = math.copysign(abs(command) * factor, shifted)
            if p.command_filter_time > 0.0 and not math.isnan(last):
                command = last + lag * (command - last)
            last = command
        old_x, old_y = x, y
        tan_bank = math.tan(bank)
        for _ in range(substeps):
            offset = bank - command
            bank = command + m00 * offset + m01 * roll
            roll = m10 * offset + m11 * roll
            new_tan = math.tan(bank)
            turn = 0.5 * (tan_bank + new_tan) * GRAVITY / speed * substep
            half = 0.5 * turn
            chord = speed * substep * (math.sin(half) / half if half != 0.0 else 1.0)
            x += chord * math.cos(course + half)
            y += chord * math.sin(course + half)
            course += turn
            tan_bank = new_tan
        course = _wrap(course)
        # separation within the step
        sx, sy = old_x - ox, old_y - oy
        ex = x - (obstacle[0] + velocity[0] * ((step + 1) * dt))
        ey = y - (obstacle[1] + velocity[1] * ((step + 1) * dt))
        mx, my = ex - sx, ey - sy
        length = mx * mx + my * my
        fraction = min(1.0, max(0.0, -(sx * mx + sy * my) / length)) if length > 0 else 0.0
        separation = min(separation, math.hypot(sx + fraction * mx, sy + fraction * my))
        # arrival within the step
        gx, gy = old_x - goal[0], old_y - goal[1]
        mx, my = x - old_x, y - old_y
        length = mx * mx + my * my
        fraction = min(1.0, max(0.0, -(gx * mx + gy * my) / length)) if length > 0 else 0.0
        if math.hypot(gx + fraction * mx, gy + fraction * my) <= goal_radius:
            qa, qb = length, gx * mx + gy * my
            qc = gx * gx + gy * gy - goal_radius**2
            root = (-qb - math.sqrt(max(qb * qb - qa * qc, 0.0))) / qa if qa > 0 else 0.0
            entry = 0.0 if qc <= 0.0 else min(1.0, max(0.0, root))
            return separation, True, step * dt + entry * dt
    return separation, False, math.nan


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=4000, help="encounters for the engine")
    parser.add_argument("--scalar-runs", type=int, default=40, help="encounters for the loop")
    parser.add_argument("--workers", type=int, default=2, help="local worker processes")
    arguments = parser.parse_args()

    spec = CampaignSpec(name="throughput", runs=arguments.runs, seed=2026)
    warm = (
        "import tempfile; from wingfield.campaign import CampaignSpec, run_campaign; "
        "folder = tempfile.TemporaryDirectory(); "
        "run_campaign(CampaignSpec(name='warm', runs=2, seed=1), folder.name, workers=1); "
        "folder.cleanup()"
    )
    subprocess.run([sys.executable, "-c", warm], check=True)
    params = spec.guidance
    model = FixedWingParams()
    setup = sample_batch(spec, np.arange(arguments.scalar_runs, dtype=np.int64))
    began = time.perf_counter()
    began_cpu = time.process_time()
    scalar = []
    for row in range(arguments.scalar_runs):
        flights = []
        for law in (params, GuidanceParams(method="none")):
            flights.append(
                fly_scalar(
                    tuple(setup.start[row, 0]),
                    tuple(setup.goal[row, 0]),
                    float(setup.airspeed[row, 0]),
                    tuple(setup.obstacle_start[row, 0]),
                    tuple(setup.obstacle_velocity[row, 0]),
                    float(setup.radius[row, 1]),
                    int(setup.n_steps[row]),
                    spec.dt,
                    law,
                    model,
                )
            )
        scalar.append(flights)
    scalar_time = (time.perf_counter() - began) / arguments.scalar_runs
    scalar_cpu = (time.process_time() - began_cpu) / arguments.scalar_runs

    timings = {}
    engine_cpu = math.nan
    for workers in (1, arguments.workers):
        folder = Path(tempfile.mkdtemp(prefix="wingfield-throughput-"))
        try:
            began = time.perf_counter()
            began_cpu = time.process_time()
            run_campaign(spec, folder, workers=workers)
            timings[workers] = (time.perf_counter() - began) / spec.runs
            if workers == 1:  # flown in this process: its CPU time is the engine's
                engine_cpu = (time.process_time() - began_cpu) / spec.runs
            rows = read_runs(folder)
        finally:
            shutil.rmtree(folder, ignore_errors=True)
    deviation = max(
        abs(flights[0][0] - rows["min_separation_m"][row])
        + abs(flights[1][0] - rows["unmitigated_min_separation_m"][row])
        for row, flights in enumerate(scalar)
    )
    agree = all(flights[0][1] == rows["reached"][row] for row, flights in enumerate(scalar))
    print(f"scalar loop: {scalar_time * 1e3:.1f} ms per encounter ({arguments.scalar_runs} runs)")
    for workers, per_run in timings.items():
        print(
            f"campaign, {workers} worker(s): {per_run * 1e3:.2f} ms per encounter "
            f"({spec.runs} runs, everything included): {scalar_time / per_run:.1f}x, "
            f"{1e6 * per_run / 60:.0f} min per million"
        )
    print(
        f"CPU time per encounter (less sensitive to other load): scalar loop "
        f"{scalar_cpu * 1e3:.1f} ms, campaign in one process {engine_cpu * 1e3:.2f} ms: "
        f"{scalar_cpu / engine_cpu:.1f}x"
    )
    print(
        f"largest min-separation difference, loop vs engine: {deviation:.2e} m; "
        f"arrivals agree: {agree}"
    )


if __name__ == "__main__":
    main()
