"""Metrics of a flown scenario, from its trajectory: separation, violations, path, control.

Definitions shared by the command line, the tests and campaigns (the step quantities of
:mod:`wingfield.metrics.steps`):

- The separation of two bodies is their closest approach over each time step, with both
  moving linearly between samples, not only at the samples. A step counts for an agent
  while it is still flying (it leaves at its goal); obstacles are there throughout.
- A pair's protected radius is the obstacle's ``b`` for an agent-obstacle pair, and the
  larger of the two ``b`` for two agents (neither may reach inside the other's). A pair
  is violated when its separation falls below that radius.
- Alerting and well clear (:mod:`wingfield.metrics.well_clear`): each pair's figures at
  the start of the flight (time to CPA, distance at CPA, horizontal miss distance, modified
  tau, closure rate: the encounter as it stood before anyone turned) and the first sample
  at which it was not well clear, while the agent (both agents) still flew.
- Path: length flown, extra length over the straight line from start to goal, maximum
  and RMS cross-track error from that line, time to goal.
- Control: maximum absolute bank, fraction of time at the bank limit, bank-command sign
  reversals per minute (a reversal is counted when the command crosses from beyond
  ``+deadband`` to beyond ``-deadband`` or back, default 0.5 degrees), RMS roll rate.
- The scenario's figures, each with one meaning: the *minimum separation* is the smallest
  closest approach over all pairs [m], with its pair; the *minimum separation ratio* is
  the smallest closest approach over the pair's protected radius, over all pairs, with
  its pair, which need not be the same pair. Bank reversals per minute come as the
  *fleet* figure (all reversals of all agents over all their flight minutes) and the
  *worst agent*'s (the largest per-agent figure, with its agent).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from wingfield.fields.vector_field import cross_track_error
from wingfield.geometry import FloatArray, closest_approach
from wingfield.metrics.steps import (
    DEFAULT_REVERSAL_DEADBAND,
    count_reversals,
    extra_path_length,
    path_increment,
)
from wingfield.metrics.well_clear import (
    AlertingFigures,
    WellClearVolume,
    alerting_figures,
    first_loss_of_well_clear,
)
from wingfield.sim.trajectory import Trajectory

__all__ = [
    "AgentMetrics",
    "PairMetrics",
    "ScenarioMetrics",
    "agent_metrics",
    "extreme_pairs",
    "pair_metrics",
    "pair_min_distances",
    "scenario_metrics",
    "separation_ratio",
]

#: Fraction of the bank limit above which the bank counts as "at the limit".
_AT_LIMIT_FRACTION = 0.99


@dataclass(frozen=True)
class PairMetrics:
    """Separation of one agent from one other body.

    Attributes
    ----------
    first, second : str
        Ids: an agent, then another agent or an obstacle.
    min_distance : float
        Closest approach [m].
    time_of_min_distance : float
        When it happened [s].
    protected_radius : float
        The radius the pair must keep [m].
    violated : bool
        ``min_distance < protected_radius``.
    at_start : AlertingFigures
        The alerting figures at the start of the flight (0-d arrays), with ``DMOD`` the
        well-clear distance.
    well_clear : WellClearVolume
        The volume of :attr:`first_loss_of_well_clear`.
    first_loss_of_well_clear : float
        The first sample time at which the pair was not well clear [s] (NaN: never).
    """

    first: str
    second: str
    min_distance: float
    time_of_min_distance: float
    protected_radius: float
    violated: bool
    at_start: AlertingFigures
    well_clear: WellClearVolume
    first_loss_of_well_clear: float


@dataclass(frozen=True)
class AgentMetrics:
    """Path and control figures of one agent (SI units, radians).

    Attributes
    ----------
    id : str
    reached_goal : bool
    time_to_goal : float or None
        [s], ``None`` if the goal was not reached.
    path_length, extra_path_length : float
        [m]; the extra over the straight line is counted up to where the agent stopped.
    max_cross_track, rms_cross_track : float
        Distance from the straight line from start to goal [m].
    max_bank : float
        [rad]
    fraction_at_bank_limit : float
        Fraction of flying time with ``|bank| >= 0.99 max_bank``.
    bank_reversals_per_min : float
        Bank-command sign reversals per minute of flight.
    rms_roll_rate : float
        [rad/s]
    bank_reversals : int
        Bank-command sign reversals over the flight.
    flight_time : float
        The time the figures per minute are counted over [s]: up to the sample where the
        agent stopped (at least one step).
    """

    id: str
    reached_goal: bool
    time_to_goal: float | None
    path_length: float
    extra_path_length: float
    max_cross_track: float
    rms_cross_track: float
    max_bank: float
    fraction_at_bank_limit: float
    bank_reversals_per_min: float
    rms_roll_rate: float
    bank_reversals: int
    flight_time: float


@dataclass(frozen=True)
class ScenarioMetrics:
    """Everything measured on one flown scenario.

    Attributes
    ----------
    scenario : str
    method : str
        The guidance method of the first agent (``"mixed"`` if they differ).
    all_reached : bool
    violations : int
        Number of violated pairs.
    min_separation : float
        Smallest separation over all pairs [m] (infinite with no pair).
    min_separation_ratio : float
        Smallest separation over the pair's protected radius, over all pairs (infinite
        with no pair).
    agents : tuple of AgentMetrics
    pairs : tuple of PairMetrics
    min_separation_pair : PairMetrics or None
        The pair of :attr:`min_separation` (``None`` with no pair).
    min_separation_ratio_pair : PairMetrics or None
        The pair of :attr:`min_separation_ratio` (``None`` with no pair); it may differ
        from :attr:`min_separation_pair` when the pairs' protected radii differ.
    fleet_reversals_per_min : float
        All bank-command reversals of all agents over all their flight minutes [1/min].
    worst_agent_reversals_per_min : float
        The largest per-agent :attr:`AgentMetrics.bank_reversals_per_min` [1/min].
    worst_agent_reversals_id : str
        The agent of :attr:`worst_agent_reversals_per_min` (the first, on a tie).
    """

    scenario: str
    method: str
    all_reached: bool
    violations: int
    min_separation: float
    min_separation_ratio: float
    agents: tuple[AgentMetrics, ...]
    pairs: tuple[PairMetrics, ...]
    min_separation_pair: PairMetrics | None
    min_separation_ratio_pair: PairMetrics | None
    fleet_reversals_per_min: float
    worst_agent_reversals_per_min: float
    worst_agent_reversals_id: str


def pair_min_distances(trajectory: Trajectory) -> tuple[FloatArray, FloatArray]:
    """Closest approach of every agent to every body, within steps.

    Parameters
    ----------
    trajectory : Trajectory

    Returns
    -------
    distance : ndarray, shape (N, N + M)
        [m]; infinite on the diagonal and where a pair never flew a step together.
    time : ndarray, shape (N, N + M)
        When the closest approach happened [s]; NaN where the distance is infinite.
    """
    bodies = trajectory.body_position
    agents = trajectory.position
    n_agents = trajectory.n_agents
    body_active = np.concatenate(
        (trajectory.active, np.ones((trajectory.time.size, trajectory.n_obstacles), dtype=bool)),
        axis=1,
    )
    relative = agents[:, :, None, :] - bodies[:, None, :, :]
    if relative.shape[0] < 2:
        distance = np.hypot(relative[..., 0], relative[..., 1])[:1]
        fraction = np.zeros_like(distance)
        counted = trajectory.active[:1, :, None] & body_active[:1, None, :]
    else:
        distance, fraction = closest_approach(relative[:-1], relative[1:])
        counted = trajectory.active[:-1, :, None] & body_active[:-1, None, :]
    counted = counted & ~np.eye(n_agents, bodies.shape[1], dtype=bool)[None]
    distance = np.where(counted, distance, np.inf)
    step = np.argmin(distance, axis=0)
    best = np.take_along_axis(distance, step[None], axis=0)[0]
    best_fraction = np.take_along_axis(fraction, step[None], axis=0)[0]
    when = np.where(np.isfinite(best), (step + best_fraction) * trajectory.dt, np.nan)
    return best, when


def _well_clear_figures(
    trajectory: Trajectory,
    pair: tuple[int, int],
    kinematics: tuple[FloatArray, FloatArray],
    volume: WellClearVolume,
) -> tuple[AlertingFigures, float]:
    first, second = pair
    position, velocity = kinematics
    relative_position = position[:, first] - position[:, second]
    relative_velocity = velocity[:, first] - velocity[:, second]
    at_start = alerting_figures(relative_position[0], relative_velocity[0], volume.distance)
    flying = trajectory.active[:, first]
    if second < trajectory.n_agents:
        flying = flying & trajectory.active[:, second]
    rows = np.flatnonzero(flying)
    lost = first_loss_of_well_clear(
        trajectory.time[rows], relative_position[rows], relative_velocity[rows], volume
    )
    return at_start, lost


def pair_metrics(
    trajectory: Trajectory, well_clear: WellClearVolume | None = None
) -> tuple[PairMetrics, ...]:
    """Separation and alerting figures of each agent-agent pair (once) and each
    agent-obstacle pair.

    Parameters
    ----------
    trajectory : Trajectory
    well_clear : WellClearVolume, optional
        The well-clear volume of every pair (default: each pair's
        :meth:`WellClearVolume.for_radius` of its protected radius).
    """
    distance, when = pair_min_distances(trajectory)
    ids = trajectory.scenario.body_ids
    radii = trajectory.scenario.body_radii()
    n_agents = trajectory.n_agents
    kinematics = (trajectory.body_position, trajectory.body_velocity)
    result = []
    for first in range(n_agents):
        for second in range(first + 1, len(ids)):
            if second < n_agents:
                # the closest approach of two agents, seen from either side
                closest = min(distance[first, second], distance[second, first])
                moment = (
                    when[first, second]
                    if closest == distance[first, second]
                    else when[second, first]
                )
                radius = max(radii[first], radii[second])
            else:
                closest = distance[first, second]
                moment = when[first, second]
                radius = radii[second]
            if not math.isfinite(closest):
                continue
            volume = well_clear or WellClearVolume.for_radius(float(radius))
            at_start, lost = _well_clear_figures(trajectory, (first, second), kinematics, volume)
            result.append(
                PairMetrics(
                    first=ids[first],
                    second=ids[second],
                    min_distance=float(closest),
                    time_of_min_distance=float(moment),
                    protected_radius=float(radius),
                    violated=bool(closest < radius),
                    at_start=at_start,
                    well_clear=volume,
                    first_loss_of_well_clear=lost,
                )
            )
    return tuple(result)


def _agent_metrics(trajectory: Trajectory, index: int, deadband: float) -> AgentMetrics:
    agent = trajectory.scenario.agents[index]
    # samples up to and including the one where the agent stopped
    last = trajectory.last_flown_sample(index)
    path = trajectory.position[: last + 1, index]
    length = float(np.sum(path_increment(path[:-1], path[1:])))
    start = np.asarray(agent.start)
    goal = np.asarray(agent.goal)
    line = goal - start
    line_course = math.atan2(line[1], line[0])
    error = np.abs(cross_track_error(path, start, line_course))
    extra = extra_path_length(length, path[-1], start, goal)
    bank = trajectory.bank[: last + 1, index]
    flight_time = max(last * trajectory.dt, trajectory.dt)
    reversals = count_reversals(trajectory.bank_command[:last, index], deadband)
    limit = agent.vehicle.max_bank
    time_to_goal = float(trajectory.time_to_goal[index]) if trajectory.reached[index] else None
    return AgentMetrics(
        id=agent.id,
        reached_goal=bool(trajectory.reached[index]),
        time_to_goal=time_to_goal,
        path_length=length,
        extra_path_length=float(extra),
        max_cross_track=float(np.max(error)),
        rms_cross_track=float(np.sqrt(np.mean(error**2))),
        max_bank=float(np.max(np.abs(bank))),
        fraction_at_bank_limit=float(np.mean(np.abs(bank) >= _AT_LIMIT_FRACTION * limit)),
        bank_reversals_per_min=reversals / (flight_time / 60.0),
        rms_roll_rate=float(np.sqrt(np.mean(trajectory.roll_rate[: last + 1, index] ** 2))),
        bank_reversals=int(reversals),
        flight_time=float(flight_time),
    )


def agent_metrics(
    trajectory: Trajectory, deadband: float = DEFAULT_REVERSAL_DEADBAND
) -> tuple[AgentMetrics, ...]:
    """Path and control figures of every agent."""
    return tuple(_agent_metrics(trajectory, i, deadband) for i in range(trajectory.n_agents))


def scenario_metrics(
    trajectory: Trajectory, deadband: float = DEFAULT_REVERSAL_DEADBAND
) -> ScenarioMetrics:
    """All metrics of a flown scenario."""
    pairs = pair_metrics(trajectory)
    agents = agent_metrics(trajectory, deadband)
    methods = {agent.guidance.name for agent in trajectory.scenario.agents}
    violated: NDArray[np.bool_] = np.array([p.violated for p in pairs], dtype=bool)
    closest, tightest = extreme_pairs(pairs)
    worst = max(agents, key=lambda agent: agent.bank_reversals_per_min)
    minutes = sum(agent.flight_time for agent in agents) / 60.0
    return ScenarioMetrics(
        scenario=trajectory.scenario.name,
        method=methods.pop() if len(methods) == 1 else "mixed",
        all_reached=bool(np.all(trajectory.reached)),
        violations=int(np.count_nonzero(violated)),
        min_separation=closest.min_distance if closest is not None else math.inf,
        min_separation_ratio=separation_ratio(tightest) if tightest is not None else math.inf,
        agents=agents,
        pairs=pairs,
        min_separation_pair=closest,
        min_separation_ratio_pair=tightest,
        fleet_reversals_per_min=sum(agent.bank_reversals for agent in agents) / minutes,
        worst_agent_reversals_per_min=worst.bank_reversals_per_min,
        worst_agent_reversals_id=worst.id,
    )


def extreme_pairs(
    pairs: Sequence[PairMetrics],
) -> tuple[PairMetrics | None, PairMetrics | None]:
    """The pair of the minimum separation and the pair of the minimum separation ratio.

    Parameters
    ----------
    pairs : sequence of PairMetrics

    Returns
    -------
    closest : PairMetrics or None
        The pair with the smallest closest approach (``None`` without pairs).
    tightest : PairMetrics or None
        The pair with the smallest :func:`separation_ratio` (``None`` without pairs).
        On a tie, the first in the order of ``pairs``.
    """
    closest = min(pairs, key=lambda pair: pair.min_distance, default=None)
    tightest = min(pairs, key=separation_ratio, default=None)
    return closest, tightest


def separation_ratio(pair: PairMetrics) -> float:
    """A pair's closest approach over its protected radius."""
    return pair.min_distance / pair.protected_radius
