"""Per-run sampling and encounter geometry.

Every run draws from its own streams, derived from ``(seed, run_id)`` alone with
:class:`numpy.random.SeedSequence` (``spawn_key = (run_id, stream)``), never from global
random state, so that a run's parameters do not depend on which batch, worker or engine
flies it:

- stream 0: the encounter parameters;
- stream 1: the fault level of each fault field;
- stream 2: a 64-bit key for the counter-based noise of the fault models
  (:mod:`wingfield.campaign.faults`).

Pairwise geometry (see ``docs/campaigns.md``): the own UAV flies east at ``V_o`` and
reaches the origin at ``t = T`` (the time to the closest point of approach). The intruder
flies at ``V_i`` along the crossing angle ``theta`` (counter-clockwise from east), placed
so that at ``t = T`` it is at ``side * d * n``, where ``n`` is the unit normal
(counter-clockwise) of the relative velocity ``v_i - v_o`` and ``d`` the miss distance:
unmitigated, both straight at constant velocity, the closest approach is then ``d`` at
``T``. When the relative velocity is zero (same speed, zero angle) ``n`` is north. The
goals lie on the straight tracks ``time_after_cpa`` seconds past the closest approach.
A run lasts ``2 (T + time_after_cpa)`` seconds at most.

Recorded encounters (:class:`~wingfield.campaign.spec.FileEncounter`) draw nothing: run
``i`` flies imported file ``i mod F``, as imported (its duration, its intruders' recorded
tracks), with the campaign's law and vehicle; only its fault levels and noise are its own.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from wingfield.campaign.spec import (
    CampaignSpec,
    FileEncounter,
    MultiEncounter,
    PairwiseEncounter,
)
from wingfield.geometry import FloatArray
from wingfield.sim.scenario import default_goal_radius
from wingfield.sim.world import World

__all__ = [
    "PAIRWISE_PARAMETERS",
    "BatchSetup",
    "fault_key",
    "run_stream",
    "sample_batch",
]

#: Sampled parameters of a pairwise run, in file units, as they appear in the results.
PAIRWISE_PARAMETERS: tuple[str, ...] = (
    "own_airspeed_mps",
    "intruder_airspeed_mps",
    "crossing_angle_deg",
    "miss_distance_m",
    "miss_side",
    "time_to_cpa_s",
)
#: Fault parameters of every run, in file units.
FAULT_PARAMETERS: tuple[str, ...] = (
    "position_noise_m",
    "latency_s",
    "update_rate_hz",
    "dropout_probability",
)
_STREAM_ENCOUNTER = 0
_STREAM_FAULT_LEVELS = 1
_STREAM_FAULT_NOISE = 2
_MAX_REDRAWS = 1000


def run_stream(seed: int, run_id: int, stream: int) -> np.random.Generator:
    """The generator of one stream of one run: ``SeedSequence(seed, spawn_key=(run_id, stream))``.

    Examples
    --------
    >>> a = run_stream(42, 7, 0).random()
    >>> b = run_stream(42, 7, 0).random()
    >>> a == b and a != run_stream(42, 8, 0).random()
    True
    """
    sequence = np.random.SeedSequence(seed, spawn_key=(run_id, stream))
    return np.random.Generator(np.random.PCG64(sequence))


def fault_key(seed: int, run_id: int) -> int:
    """The 64-bit key of a run's counter-based fault noise (stream 2)."""
    sequence = np.random.SeedSequence(seed, spawn_key=(run_id, _STREAM_FAULT_NOISE))
    return int(sequence.generate_state(1, np.uint64)[0])


@dataclass(frozen=True)
class BatchSetup:
    """B sampled runs: the world they fly, their fault levels and their parameters.

    Attributes
    ----------
    run_id : ndarray of int64, shape (B,)
    world : World
        Starts, goals, obstacles and step counts of each run, every UAV running the
        campaign's law on its vehicle.
    position_noise : ndarray, shape (B,)
        [m]
    latency_steps, interval_steps : ndarray of int64, shape (B,)
        Report delay and period in steps.
    dropout_probability : ndarray, shape (B,)
    noise_key : ndarray of uint64, shape (B,)
    parameters : dict of str to ndarray
        The sampled parameters in file units (the columns of the results).
    """

    run_id: NDArray[np.int64]
    world: World
    position_noise: FloatArray
    latency_steps: NDArray[np.int64]
    interval_steps: NDArray[np.int64]
    dropout_probability: FloatArray
    noise_key: NDArray[np.uint64]
    parameters: dict[str, FloatArray]

    @property
    def has_faults(self) -> bool:
        """Whether any run of the batch perceives the others through a faulty track."""
        return bool(
            np.any(self.position_noise > 0.0)
            or np.any(self.latency_steps > 0)
            or np.any(self.interval_steps > 1)
            or np.any(self.dropout_probability > 0.0)
        )


def _uniform(bounds: tuple[float, float], unit: float) -> float:
    low, high = bounds
    return low + (high - low) * unit


def _pairwise(encounter: PairwiseEncounter, rng: np.random.Generator) -> dict[str, float]:
    units = rng.random(6)
    return {
        "own_airspeed_mps": _uniform(encounter.own_airspeed, units[0]),
        "intruder_airspeed_mps": _uniform(encounter.intruder_airspeed, units[1]),
        "crossing_angle_deg": math.degrees(_uniform(encounter.crossing_angle, units[2])),
        "miss_distance_m": _uniform(encounter.miss_distance, units[3]),
        "miss_side": 1.0 if units[4] < 0.5 else -1.0,
        "time_to_cpa_s": _uniform(encounter.time_to_cpa, units[5]),
    }


def pairwise_geometry(
    own_airspeed: float,
    intruder_airspeed: float,
    crossing_angle: float,
    miss_distance: float,
    miss_side: float,
    time_to_cpa: float,
    time_after_cpa: float,
) -> tuple[tuple[float, float], tuple[float, float], tuple[float, float], tuple[float, float]]:
    """Starts and goals of the own UAV and the intruder (see the module docstring).

    Parameters
    ----------
    own_airspeed, intruder_airspeed : float
        [m/s]
    crossing_angle : float
        [rad]
    miss_distance : float
        [m]
    miss_side : float
        +1 or -1: on which side of the relative velocity the intruder passes.
    time_to_cpa, time_after_cpa : float
        [s]

    Returns
    -------
    own_start, own_goal, intruder_start, intruder_velocity : tuple of float
        [m], [m], [m], [m/s]; the intruder's goal is ``intruder_start +
        intruder_velocity (time_to_cpa + time_after_cpa)``.

    Examples
    --------
    >>> own, _, intruder, velocity = pairwise_geometry(20.0, 20.0, math.pi, 50.0, 1.0, 10.0, 5.0)
    >>> own, tuple(round(c, 9) + 0.0 for c in intruder)
    ((-200.0, 0.0), (200.0, -50.0))
    """
    velocity = (
        intruder_airspeed * math.cos(crossing_angle),
        intruder_airspeed * math.sin(crossing_angle),
    )
    relative = (velocity[0] - own_airspeed, velocity[1])
    speed = math.hypot(*relative)
    normal = (-relative[1] / speed, relative[0] / speed) if speed > 1e-9 else (0.0, 1.0)
    at_cpa = (miss_side * miss_distance * normal[0], miss_side * miss_distance * normal[1])
    intruder_start = (at_cpa[0] - velocity[0] * time_to_cpa, at_cpa[1] - velocity[1] * time_to_cpa)
    own_start = (-own_airspeed * time_to_cpa, 0.0)
    own_goal = (own_airspeed * time_after_cpa, 0.0)
    return own_start, own_goal, intruder_start, velocity


def _multi(encounter: MultiEncounter, rng: np.random.Generator) -> dict[str, float]:
    half = 0.5 * encounter.area
    starts: list[tuple[float, float]] = []
    values: dict[str, float] = {}
    for index in range(encounter.agents):
        for _ in range(_MAX_REDRAWS):
            start = (float(rng.uniform(-half, half)), float(rng.uniform(-half, half)))
            if all(math.dist(start, other) >= encounter.min_start_separation for other in starts):
                break
        starts.append(start)
        for _ in range(_MAX_REDRAWS):
            goal = (float(rng.uniform(-half, half)), float(rng.uniform(-half, half)))
            if math.dist(start, goal) >= encounter.min_path_length:
                break
        values[f"agent{index}_start_x_m"] = start[0]
        values[f"agent{index}_start_y_m"] = start[1]
        values[f"agent{index}_goal_x_m"] = goal[0]
        values[f"agent{index}_goal_y_m"] = goal[1]
        values[f"agent{index}_airspeed_mps"] = float(rng.uniform(*encounter.airspeed))
    return values


def _fault_levels(spec: CampaignSpec, run_id: int) -> dict[str, float]:
    rng = run_stream(spec.seed, run_id, _STREAM_FAULT_LEVELS)
    levels = {}
    for name, column in zip(spec.faults.fields(), FAULT_PARAMETERS, strict=True):
        choices = spec.faults.fields()[name]
        levels[column] = float(choices[int(rng.integers(len(choices)))])
    return levels


def _steps(duration: float, dt: float) -> int:
    return max(1, math.ceil(duration / dt - 1e-9))


def sample_batch(spec: CampaignSpec, run_ids: NDArray[np.int64]) -> BatchSetup:
    """Draw and place the encounters of the given runs.

    Parameters
    ----------
    spec : CampaignSpec
    run_ids : ndarray of int, shape (B,)

    Returns
    -------
    BatchSetup
    """
    encounter = spec.encounter
    if isinstance(encounter, FileEncounter):
        return _file_batch(spec, encounter, run_ids)
    n_agents = encounter.n_agents
    n_obstacles = encounter.n_obstacles
    size = len(run_ids)
    start = np.zeros((size, n_agents, 2))
    goal = np.zeros((size, n_agents, 2))
    course = np.zeros((size, n_agents))
    airspeed = np.zeros((size, n_agents))
    goal_radius = np.zeros((size, n_agents))
    obstacle_start = np.zeros((size, n_obstacles, 2))
    obstacle_velocity = np.zeros((size, n_obstacles, 2))
    n_steps = np.zeros(size, dtype=np.int64)
    rows: list[dict[str, float]] = []
    for row, run_id in enumerate(run_ids.tolist()):
        rng = run_stream(spec.seed, run_id, _STREAM_ENCOUNTER)
        agents: list[tuple[tuple[float, float], tuple[float, float], float]] = []
        if isinstance(encounter, PairwiseEncounter):
            values = _pairwise(encounter, rng)
            own_start, own_goal, intruder_start, velocity = pairwise_geometry(
                values["own_airspeed_mps"],
                values["intruder_airspeed_mps"],
                math.radians(values["crossing_angle_deg"]),
                values["miss_distance_m"],
                values["miss_side"],
                values["time_to_cpa_s"],
                encounter.time_after_cpa,
            )
            agents.append((own_start, own_goal, values["own_airspeed_mps"]))
            flight = values["time_to_cpa_s"] + encounter.time_after_cpa
            if encounter.intruder == "cooperative":
                intruder_goal = (
                    intruder_start[0] + velocity[0] * flight,
                    intruder_start[1] + velocity[1] * flight,
                )
                agents.append((intruder_start, intruder_goal, values["intruder_airspeed_mps"]))
            else:
                obstacle_start[row, 0] = intruder_start
                obstacle_velocity[row, 0] = velocity
            duration = 2.0 * flight
        else:
            values = _multi(encounter, rng)
            longest = 0.0
            for index in range(n_agents):
                agent_start = (
                    values[f"agent{index}_start_x_m"],
                    values[f"agent{index}_start_y_m"],
                )
                agent_goal = (values[f"agent{index}_goal_x_m"], values[f"agent{index}_goal_y_m"])
                speed = values[f"agent{index}_airspeed_mps"]
                agents.append((agent_start, agent_goal, speed))
                longest = max(longest, math.dist(agent_start, agent_goal) / speed)
            duration = 2.0 * longest + 20.0
        for index, (agent_start, agent_goal, speed) in enumerate(agents):
            start[row, index] = agent_start
            goal[row, index] = agent_goal
            course[row, index] = math.atan2(
                agent_goal[1] - agent_start[1], agent_goal[0] - agent_start[0]
            )
            airspeed[row, index] = speed
            goal_radius[row, index] = default_goal_radius(spec.vehicle, speed)
        n_steps[row] = _steps(duration, spec.dt)
        values["duration_s"] = duration
        values.update(_fault_levels(spec, run_id))
        rows.append(values)
    parameters: dict[str, FloatArray] = {
        key: np.array([values[key] for values in rows], dtype=np.float64) for key in rows[0]
    }
    radius = np.full((size, n_agents + n_obstacles), encounter.protected_radius)
    everyone = np.arange(n_agents, dtype=np.int64)
    world = World(
        start=start,
        goal=goal,
        course=course,
        airspeed=airspeed,
        goal_radius=goal_radius,
        radius=radius,
        obstacle_start=obstacle_start,
        obstacle_velocity=obstacle_velocity,
        n_steps=n_steps,
        dt=spec.dt,
        laws=((spec.guidance, everyone),),
        vehicles=((spec.vehicle, everyone),),
    )
    return _setup(spec, run_ids, world, parameters)


def _file_batch(
    spec: CampaignSpec, encounter: FileEncounter, run_ids: NDArray[np.int64]
) -> BatchSetup:
    """The runs of a recorded-encounter campaign: the imported files, in turn."""
    count = len(encounter.scenarios)
    chosen = [int(run_id) % count for run_id in run_ids.tolist()]
    world = World.stack([World.from_scenario(encounter.scenarios[index]) for index in chosen])
    everyone = np.arange(world.n_agents, dtype=np.int64)
    goal_radius = np.vectorize(lambda speed: default_goal_radius(spec.vehicle, float(speed)))
    world = replace(
        world,
        goal_radius=goal_radius(world.airspeed).astype(np.float64),
        laws=((spec.guidance, everyone),),
        vehicles=((spec.vehicle, everyone),),
    )
    rows = []
    for run_id, index in zip(run_ids.tolist(), chosen, strict=True):
        scenario = encounter.scenarios[index]
        values = {
            "encounter_index": float(index),
            "own_airspeed_mps": scenario.agents[0].airspeed,
            "duration_s": scenario.n_steps * spec.dt,
        }
        values.update(_fault_levels(spec, run_id))
        rows.append(values)
    parameters: dict[str, FloatArray] = {
        key: np.array([values[key] for values in rows], dtype=np.float64) for key in rows[0]
    }
    return _setup(spec, run_ids, world, parameters)


def _setup(
    spec: CampaignSpec,
    run_ids: NDArray[np.int64],
    world: World,
    parameters: dict[str, FloatArray],
) -> BatchSetup:
    """The batch of ``world`` with the fault levels and noise keys of its runs."""
    noise = parameters["position_noise_m"]
    latency = parameters["latency_s"]
    rate = parameters["update_rate_hz"]
    with np.errstate(divide="ignore"):
        period = np.where(rate > 0.0, np.rint(1.0 / (np.where(rate > 0, rate, 1.0) * spec.dt)), 1)
    return BatchSetup(
        run_id=np.asarray(run_ids, dtype=np.int64),
        world=world,
        position_noise=noise,
        latency_steps=np.rint(latency / spec.dt).astype(np.int64),
        interval_steps=np.maximum(1, period).astype(np.int64),
        dropout_probability=parameters["dropout_probability"],
        noise_key=np.array(
            [fault_key(spec.seed, run_id) for run_id in run_ids.tolist()], dtype=np.uint64
        ),
        parameters=parameters,
    )
