"""One run of a campaign flown again and recorded whole, for figures and animations.

A run is reproducible from ``(seed, run_id)`` alone: :func:`replay_run` samples it again
(:func:`~wingfield.campaign.sampling.sample_batch`), flies it with the same law, vehicle
and faulty perception as the campaign did, and records a
:class:`~wingfield.sim.Trajectory`, with a :class:`~wingfield.sim.Scenario` that describes
its bodies: ``own`` (and ``intruder`` for a cooperative intruder, or ``uav0``, ``uav1``, ...
in a multi-UAV encounter) and the obstacle ``intruder`` of a non-cooperative one.
"""

from __future__ import annotations

import numpy as np

from wingfield.campaign.flight import batch_tracks, unmitigated
from wingfield.campaign.sampling import sample_batch
from wingfield.campaign.spec import CampaignSpec, PairwiseEncounter
from wingfield.sim.scenario import AgentSpec, ObstacleSpec, Scenario
from wingfield.sim.simulate import record_world
from wingfield.sim.trajectory import Trajectory

__all__ = ["replay_run", "run_scenario"]


def _agent_ids(spec: CampaignSpec) -> list[str]:
    if isinstance(spec.encounter, PairwiseEncounter):
        return ["own", "intruder"][: spec.encounter.n_agents]
    return [f"uav{index}" for index in range(spec.encounter.n_agents)]


def run_scenario(spec: CampaignSpec, run_id: int, *, mitigated: bool = True) -> Scenario:
    """The scenario of one run: its bodies as the campaign sampled them.

    Parameters
    ----------
    spec : CampaignSpec
    run_id : int
        Within ``[0, spec.runs)``.
    mitigated : bool
        The campaign's law (default), or the unmitigated flight (``"none"``).
    """
    if not 0 <= run_id < spec.runs:
        raise ValueError(f"run_id must be within [0, {spec.runs}), got {run_id}")
    world = sample_batch(spec, np.array([run_id], dtype=np.int64)).world
    law = spec.guidance if mitigated else unmitigated(spec.guidance)
    agents = tuple(
        AgentSpec(
            id=agent_id,
            start=(float(world.start[0, index, 0]), float(world.start[0, index, 1])),
            goal=(float(world.goal[0, index, 0]), float(world.goal[0, index, 1])),
            airspeed=float(world.airspeed[0, index]),
            protected_radius=float(world.radius[0, index]),
            course=float(world.course[0, index]),
            goal_radius=float(world.goal_radius[0, index]),
            guidance=law,
            vehicle=spec.vehicle,
        )
        for index, agent_id in enumerate(_agent_ids(spec))
    )
    n_agents = world.n_agents
    obstacles = tuple(
        ObstacleSpec(
            id="intruder",
            position=(
                float(world.obstacle_start[0, index, 0]),
                float(world.obstacle_start[0, index, 1]),
            ),
            velocity=(
                float(world.obstacle_velocity[0, index, 0]),
                float(world.obstacle_velocity[0, index, 1]),
            ),
            protected_radius=float(world.radius[0, n_agents + index]),
        )
        for index in range(world.n_obstacles)
    )
    return Scenario(
        name=f"{spec.name}, run {run_id}{'' if mitigated else ', unmitigated'}",
        duration=float(world.n_steps[0]) * spec.dt,
        agents=agents,
        obstacles=obstacles,
        dt=spec.dt,
    )


def replay_run(spec: CampaignSpec, run_id: int, *, mitigated: bool = True) -> Trajectory:
    """Fly one run of a campaign again, as the campaign flew it, and record it.

    The same encounter, law, vehicle and faulty perception (the law ``"none"`` looks at
    nothing, so the unmitigated flight has none) as :func:`~wingfield.campaign.fly_batch`;
    on the numpy engine, which the compiled one agrees with to rounding.

    Parameters
    ----------
    spec : CampaignSpec
    run_id : int
    mitigated : bool
        The campaign's law (default), or the unmitigated flight.

    Returns
    -------
    Trajectory
        Of :func:`run_scenario`'s scenario.
    """
    scenario = run_scenario(spec, run_id, mitigated=mitigated)
    setup = sample_batch(spec, np.array([run_id], dtype=np.int64))
    world = setup.world.with_law(scenario.agents[0].guidance)
    perception = batch_tracks(setup) if mitigated and setup.has_faults else None
    return record_world(scenario, world, engine="numpy", perception=perception)
