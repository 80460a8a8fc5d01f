"""Fly scenarios under guidance variants and summarise them, for the reproduction report.

A *variant* is a set of guidance parameter changes (field names, SI units) applied to
every agent of a scenario, its law's and its autopilot's alike (``{"form": "paper"}``,
``{"method": "khatib"}``, ``{"jitter_suppression": False}``, ...; see
:meth:`wingfield.sim.AgentSpec.with_guidance`). The
functions here take :class:`~wingfield.sim.Scenario` objects (reading files is the outer
layers' job), fly them, and return :class:`Flight` summaries of the metrics that the
report's tables print. Flights are independent, so :func:`fly_all` can spread them over
worker processes; the results do not depend on the number of workers.

Each flight runs on the compiled engine when it has the flight's law and vehicle model
(it agrees with the numpy engine to rounding, and a report flies dozens of variants), and
on the numpy engine otherwise (:func:`engine_for`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace

import numpy as np

from wingfield.fields.cauchy import DEFAULT_GAMMA, ellipse_force
from wingfield.metrics import ScenarioMetrics, scenario_metrics
from wingfield.sim import Scenario, Trajectory, simulate
from wingfield.sim.compilation import worker_pool
from wingfield.sim.world import World

__all__ = [
    "Flight",
    "Variant",
    "engine_for",
    "fly",
    "fly_all",
    "force_peak_distance",
    "summarise",
    "with_guidance",
]

#: A guidance variant: a label and the guidance parameters it changes.
Variant = tuple[str, Mapping[str, object]]


@dataclass(frozen=True)
class Flight:
    """The figures of one scenario flown with one guidance variant.

    Parameters
    ----------
    scenario, variant : str
        Names.
    agents, reached, violations : int
        Agents, agents that reached their goal, protected-radius violations.
    min_separation_ratio : float
        Smallest separation over the pair's protected radius (inf with no pair).
    time_to_goal : tuple of float
        [s] per agent, NaN where it did not arrive.
    extra_path_length, max_cross_track : float
        [m] the largest over the agents.
    max_bank : float
        [deg] the largest over the agents.
    reversals_per_min : float
        The fleet figure: all bank-command reversals over all flight minutes
        (:attr:`wingfield.metrics.ScenarioMetrics.fleet_reversals_per_min`).
    max_reversals_per_min : float
        The worst agent's figure, the largest per agent
        (:attr:`wingfield.metrics.ScenarioMetrics.worst_agent_reversals_per_min`).
    rms_roll_rate : float
        [deg/s] the largest per-agent RMS roll rate.
    """

    scenario: str
    variant: str
    agents: int
    reached: int
    violations: int
    min_separation_ratio: float
    time_to_goal: tuple[float, ...]
    extra_path_length: float
    max_cross_track: float
    max_bank: float
    reversals_per_min: float
    max_reversals_per_min: float
    rms_roll_rate: float

    @property
    def kept(self) -> bool:
        """Every agent arrived with no violation."""
        return self.reached == self.agents and self.violations == 0


def with_guidance(scenario: Scenario, changes: Mapping[str, object]) -> Scenario:
    """The scenario with ``changes`` applied to every agent's guidance."""
    agents = tuple(agent.with_guidance(changes) for agent in scenario.agents)
    return replace(scenario, agents=agents)


def summarise(scenario: Scenario, variant: str, metrics: ScenarioMetrics) -> Flight:
    """The :class:`Flight` of metrics already computed."""
    agents = metrics.agents
    return Flight(
        scenario=scenario.name,
        variant=variant,
        agents=len(agents),
        reached=sum(agent.reached_goal for agent in agents),
        violations=metrics.violations,
        min_separation_ratio=metrics.min_separation_ratio,
        time_to_goal=tuple(
            math.nan if agent.time_to_goal is None else agent.time_to_goal for agent in agents
        ),
        extra_path_length=max(agent.extra_path_length for agent in agents),
        max_cross_track=max(agent.max_cross_track for agent in agents),
        max_bank=max(math.degrees(agent.max_bank) for agent in agents),
        reversals_per_min=metrics.fleet_reversals_per_min,
        max_reversals_per_min=metrics.worst_agent_reversals_per_min,
        rms_roll_rate=max(math.degrees(agent.rms_roll_rate) for agent in agents),
    )


def engine_for(scenario: Scenario) -> str:
    """``"compiled"`` when the compiled engine can fly ``scenario``, else ``"numpy"``."""
    from wingfield.sim.compiled import unsupported

    return "numpy" if unsupported(World.from_scenario(scenario)) else "compiled"


def fly(scenario: Scenario, variant: Variant = ("default", {})) -> tuple[Flight, Trajectory]:
    """Fly one scenario under one variant, on the engine of :func:`engine_for`.

    Parameters
    ----------
    scenario : Scenario
    variant : (str, mapping)
        Label and guidance changes.

    Returns
    -------
    flight : Flight
    trajectory : Trajectory
    """
    label, changes = variant
    flown = with_guidance(scenario, changes) if changes else scenario
    trajectory = simulate(flown, engine=engine_for(flown))
    return summarise(flown, label, scenario_metrics(trajectory)), trajectory


def _fly_summary(job: tuple[Scenario, Variant]) -> Flight:
    return fly(*job)[0]


def fly_all(
    jobs: Sequence[tuple[Scenario, Variant]],
    *,
    workers: int = 1,
    progress: Callable[[int, int], None] | None = None,
) -> list[Flight]:
    """Fly many (scenario, variant) jobs, in order, optionally in worker processes.

    Parameters
    ----------
    jobs : sequence of (Scenario, Variant)
    workers : int
        Processes (1: in this process). The results are the same for any number.
    progress : callable, optional
        ``progress(done, total)`` in flights, after each one is back.

    Returns
    -------
    list of Flight
        In the order of ``jobs``.
    """
    if workers < 1:
        raise ValueError(f"workers must be at least 1, got {workers!r}")
    report = progress or (lambda done, total: None)
    flights: list[Flight] = []
    report(0, len(jobs))
    if workers == 1 or len(jobs) < 2:
        for job in jobs:
            flights.append(_fly_summary(job))
            report(len(flights), len(jobs))
        return flights
    with worker_pool(min(workers, len(jobs))) as pool:
        for flight in pool.map(_fly_summary, jobs, chunksize=1):
            flights.append(flight)
            report(len(flights), len(jobs))
    return flights


def force_peak_distance(
    gamma: float = DEFAULT_GAMMA, *, axis: str = "minor", a_over_b: float = 1.0
) -> tuple[float, float]:
    """Where the gradient-form force of a fixed ellipse peaks along one of its axes.

    Along the minor axis ``|F| = 2 k (Y/b^2) / (1 + Gamma (Y/b)^2)^2``, which peaks at
    ``Y = b / sqrt(3 Gamma)``; along the major axis the same with ``a``. Found here
    numerically on a fine grid, as a check of that closed form.

    Parameters
    ----------
    gamma : float
        ``Gamma`` of eq. 9.
    axis : {"minor", "major"}
    a_over_b : float
        ``a / b`` (only used along the major axis).

    Returns
    -------
    distance : float
        Peak distance in units of ``b``.
    peak : float
        Peak force in units of ``k_rep / b``.
    """
    if axis not in ("minor", "major"):
        raise ValueError(f"axis must be 'minor' or 'major', got {axis!r}")
    distances = np.linspace(1e-4, 6.0, 600_001)
    along = np.array([0.0, 1.0]) if axis == "minor" else np.array([1.0, 0.0])
    positions = distances[:, None] * along
    force = ellipse_force(positions, 0.0, a_over_b, 1.0, 1.0, gamma=gamma)
    size = np.hypot(force[:, 0], force[:, 1])
    best = int(np.argmax(size))
    return float(distances[best]), float(size[best])
