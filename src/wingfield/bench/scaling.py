"""How the cost of a step grows with the number of agents: measure and draw it.

``python -m wingfield.bench.scaling [--out PATH] [--json]`` times one step of the swarm
(the circle of :func:`wingfield.bench.cases.circle_scenario`) with the compiled engine
and with the numpy + cKDTree baseline, and one all-pairs field evaluation, for a range
of N, and writes a log-log plot of the time per step against N (atomically).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["main", "measure", "plot"]

KERNEL_SIZES = (250, 500, 1000, 2000, 5000, 10000, 20000)
BASELINE_SIZES = (250, 500, 1000, 2000, 5000)
ALLPAIRS_SIZES = (250, 500, 1000, 2000, 5000, 10000)


def _per_step(step: Any, steps: int) -> float:
    step()
    start = time.perf_counter()
    for _ in range(steps):
        step()
    return (time.perf_counter() - start) / steps


def measure(steps: int = 20) -> dict[str, list[tuple[int, float]]]:
    """Seconds per step for each engine and N."""
    from wingfield.bench.cases import circle_scenario as circle
    from wingfield.bench.cases import compiled_flight, numpy_flight, random_swarm
    from wingfield.kernels.field import all_pairs_force

    result: dict[str, list[tuple[int, float]]] = {
        "swarm, compiled (cell grid)": [],
        "swarm, numpy + cKDTree": [],
        "all pairs field, compiled": [],
    }
    for n in KERNEL_SIZES:
        swarm = compiled_flight(circle(n, 10_000.0))
        result["swarm, compiled (cell grid)"].append((n, _per_step(swarm.step, steps)))
    for n in BASELINE_SIZES:
        baseline = numpy_flight(circle(n, 10_000.0))
        result["swarm, numpy + cKDTree"].append((n, _per_step(baseline.step, max(3, steps // 4))))
    for n in ALLPAIRS_SIZES:
        position, velocity, radius = random_swarm(n)
        seconds = _per_step(lambda p=position, v=velocity, b=radius: all_pairs_force(p, v, b), 3)
        result["all pairs field, compiled"].append((n, seconds))
    return result


def plot(result: dict[str, list[tuple[int, float]]], out: str | Path) -> Path:
    """Draw the log-log plot of seconds per step against N and save it atomically."""
    from wingfield.viz import save_figure
    from wingfield.viz.backend import new_figure

    figure = new_figure(figsize=(6.4, 4.4))
    axes = figure.add_subplot()
    for (label, points), marker in zip(result.items(), "osd", strict=False):
        n = np.array([p[0] for p in points], dtype=float)
        seconds = np.array([p[1] for p in points])
        axes.loglog(n, seconds * 1e3, marker=marker, label=label)
    reference = np.array([250.0, 20000.0])
    first = result["swarm, compiled (cell grid)"][2]
    axes.loglog(reference, first[1] * 1e3 * reference / first[0], "k:", lw=0.8, label="slope 1")
    axes.loglog(
        reference, first[1] * 1e3 * (reference / first[0]) ** 2, "k--", lw=0.8, label="slope 2"
    )
    axes.set_xlabel("agents N")
    axes.set_ylabel("time per step [ms]")
    from numba import get_num_threads

    threads = get_num_threads()
    axes.set_title(
        f"Cost of one step against N (2-core x86-64 VM, {threads} thread"
        f"{'s' if threads > 1 else ''})"
    )
    axes.grid(True, which="both", alpha=0.3)
    axes.legend(fontsize=8)
    return save_figure(figure, out)


def main(argv: Sequence[str] | None = None) -> int:
    """Measure, print the numbers and write the plot."""
    parser = argparse.ArgumentParser(prog="python -m wingfield.bench.scaling")
    parser.add_argument("--out", default="docs/images/performance-scaling.png")
    parser.add_argument("--steps", type=int, default=20)
    parser.add_argument("--json", action="store_true", help="print the measurements as JSON")
    arguments = parser.parse_args(argv)
    result = measure(arguments.steps)
    if arguments.json:
        json.dump(result, sys.stdout, indent=2)
        sys.stdout.write("\n")
    else:
        for label, points in result.items():
            print(label, " ".join(f"N={n}:{seconds * 1e3:.3g}ms" for n, seconds in points))
    plot(result, arguments.out)
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
