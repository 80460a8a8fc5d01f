"""One batch of runs: sample, fly with and without avoidance, and tabulate.

:func:`run_batch` is what every engine executes; it depends only on the spec and the
batch index, so the rows of a batch are the same whichever process or machine flies it.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from wingfield.campaign.flight import BatchFlight, fly_batch, unmitigated
from wingfield.campaign.sampling import sample_batch
from wingfield.campaign.spec import CampaignSpec, PairwiseEncounter
from wingfield.metrics.avoidability import search_escape
from wingfield.metrics.well_clear import (
    DEFAULT_WELL_CLEAR_RADII,
    AlertingFigures,
    alerting_figures,
)
from wingfield.sim.world import World

__all__ = [
    "ALERTING_COLUMNS",
    "AVOIDABILITY_COLUMNS",
    "RESULT_COLUMNS",
    "alerting_at_start",
    "avoidability",
    "engine_of",
    "run_batch",
]

#: The alerting figures of the own UAV (agent 0) at the start, against the body whose
#: straight-line CPA is closest (see :func:`alerting_at_start`).
ALERTING_COLUMNS: tuple[str, ...] = (
    "at_start_time_to_cpa_s",
    "at_start_distance_at_cpa_m",
    "at_start_horizontal_miss_distance_m",
    "at_start_tau_mod_s",
    "at_start_closure_rate_mps",
)

#: The avoidability columns of a pairwise campaign against a non-cooperative intruder,
#: with ``[encounter] avoidability = true`` (see :func:`avoidability`).
AVOIDABILITY_COLUMNS: tuple[str, ...] = ("avoidable", "best_escape_min_separation_m")

#: Result columns of every run, after the run id and the sampled parameters (and
#: :data:`AVOIDABILITY_COLUMNS` where they apply).
RESULT_COLUMNS: tuple[str, ...] = (
    "min_separation_m",
    "violated",
    "reached",
    "time_to_goal_s",
    "extra_path_m",
    "max_bank_deg",
    "bank_reversals",
    "unmitigated_min_separation_m",
    "unmitigated_violated",
    "unmitigated_reached",
    "unmitigated_time_to_goal_s",
    *ALERTING_COLUMNS,
)


def _own(flight: BatchFlight, multi: bool) -> dict[str, NDArray[np.generic]]:
    """Per-run figures: the own UAV's (agent 0) in a pairwise encounter; in a multi-UAV
    encounter all reached, the latest arrival, the mean extra path, the largest bank and
    the total reversals."""
    if multi:
        reached = np.all(flight.reached, axis=1)
        time = np.where(reached, np.max(flight.time_to_goal, axis=1, initial=-np.inf), np.nan)
        extra = np.mean(flight.extra_path_length, axis=1)
        bank = np.max(flight.max_bank, axis=1)
        reversals = np.sum(flight.bank_reversals, axis=1)
    else:
        reached = flight.reached[:, 0]
        time = flight.time_to_goal[:, 0]
        extra = flight.extra_path_length[:, 0]
        bank = flight.max_bank[:, 0]
        reversals = flight.bank_reversals[:, 0]
    return {
        "min_separation_m": flight.min_separation,
        "violated": flight.violated,
        "reached": reached,
        "time_to_goal_s": time,
        "extra_path_m": extra,
        "max_bank_deg": np.degrees(bank),
        "bank_reversals": reversals.astype(np.int64),
    }


def alerting_at_start(world: World) -> dict[str, NDArray[np.generic]]:
    """The own UAV's (agent 0's) alerting figures at the start of each run (columns of
    :data:`ALERTING_COLUMNS`, shape ``(B,)``): against the body, UAV or obstacle, whose
    CPA flying straight is closest, with ``DMOD`` that pair's default well-clear distance
    (:data:`~wingfield.metrics.well_clear.DEFAULT_WELL_CLEAR_RADII` times its protected
    radius). ``tau_mod`` is infinite when not closing."""
    n_agents = world.n_agents
    heading = np.stack((np.cos(world.course), np.sin(world.course)), axis=-1)
    velocity = np.concatenate((world.airspeed[..., None] * heading, world.obstacle_velocity), 1)
    position = np.concatenate((world.start, world.obstacle_start), axis=1)
    others = np.arange(1, position.shape[1])
    relative_position = position[:, :1] - position[:, others]
    relative_velocity = velocity[:, :1] - velocity[:, others]
    radius = world.radius[:, others]
    radius = np.where(others < n_agents, np.maximum(world.radius[:, :1], radius), radius)
    every = alerting_figures(
        relative_position, relative_velocity, DEFAULT_WELL_CLEAR_RADII * radius
    )
    closest = np.argmin(every.distance_at_cpa, axis=1)[:, None]
    figures = AlertingFigures(
        *(np.take_along_axis(values, closest, axis=1)[:, 0] for values in every)
    )
    return {
        "at_start_time_to_cpa_s": figures.time_to_cpa,
        "at_start_distance_at_cpa_m": figures.distance_at_cpa,
        "at_start_horizontal_miss_distance_m": figures.horizontal_miss_distance,
        "at_start_tau_mod_s": figures.tau_mod,
        "at_start_closure_rate_mps": figures.closure_rate,
    }


def avoidability(
    world: World, violated: NDArray[np.bool_], sensing_range: float
) -> dict[str, NDArray[np.generic]]:
    """Whether each run of a non-cooperative pairwise batch was avoidable (columns of
    :data:`AVOIDABILITY_COLUMNS`, shape ``(B,)``).

    A run the law kept clear was avoidable: its own flight shows it, and no search is
    flown (``best_escape_min_separation_m`` NaN). For a run it did not, the escape search
    of :func:`~wingfield.metrics.avoidability.search_escape` (perfect knowledge of the
    intruder's track, from the moment it is within ``sensing_range`` [m]) decides, and
    gives the best escape's smallest separation [m].
    """
    avoidable = ~violated
    best = np.full(violated.shape, np.nan)
    vehicle = world.vehicles[0][0]
    for run in np.flatnonzero(violated):
        escape = search_escape(
            vehicle,
            (world.start[run, 0], float(world.course[run, 0]), float(world.airspeed[run, 0])),
            world.goal[run, 0],
            (world.obstacle_start[run], world.obstacle_velocity[run], world.radius[run, 1:]),
            float(world.n_steps[run]) * world.dt,
            sensing_range=sensing_range,
        )
        avoidable[run] = escape.avoidable
        best[run] = escape.min_separation
    return {"avoidable": avoidable, "best_escape_min_separation_m": best}


def engine_of(spec: CampaignSpec) -> str:
    """The engine that flies the campaign's law: ``"compiled"`` when it flies the law and
    the vehicle, ``"numpy"`` otherwise (the same for every batch). The unmitigated flight
    of each batch (no avoidance) chooses its engine the same way, for its own law."""
    from wingfield.sim.compiled import unsupported

    world = sample_batch(spec, np.zeros(1, dtype=np.int64)).world
    return "compiled" if unsupported(world) is None else "numpy"


def run_batch(spec: CampaignSpec, index: int) -> dict[str, NDArray[np.generic]]:
    """Fly batch ``index`` of a campaign, with the law and unmitigated.

    Parameters
    ----------
    spec : CampaignSpec
    index : int
        Batch index, ``0 <= index < spec.n_batches``.

    Returns
    -------
    dict of str to ndarray
        Columns of one row per run: ``run_id``, the sampled parameters, then
        :data:`RESULT_COLUMNS`.
    """
    if not 0 <= index < spec.n_batches:
        raise ValueError(f"batch index must lie in [0, {spec.n_batches}), got {index!r}")
    start, stop = spec.batch_range(index)
    setup = sample_batch(spec, np.arange(start, stop, dtype=np.int64))
    multi = spec.encounter.kind == "multi"
    guided = _own(fly_batch(setup, spec.guidance), multi)
    plain = _own(fly_batch(setup, unmitigated(spec.guidance), faults=False), multi)
    columns: dict[str, NDArray[np.generic]] = {"run_id": setup.run_id}
    columns.update(setup.parameters)
    columns.update(guided)
    columns["unmitigated_min_separation_m"] = plain["min_separation_m"]
    columns["unmitigated_violated"] = plain["violated"]
    columns["unmitigated_reached"] = plain["reached"]
    columns["unmitigated_time_to_goal_s"] = plain["time_to_goal_s"]
    columns.update(alerting_at_start(setup.world))
    encounter = spec.encounter
    if (
        isinstance(encounter, PairwiseEncounter)
        and encounter.intruder == "non-cooperative"
        and encounter.avoidability
    ):
        violated = np.asarray(guided["violated"], dtype=bool)
        columns.update(avoidability(setup.world, violated, encounter.sensing_range))
    return columns
