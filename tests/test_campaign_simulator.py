"""The batched campaign simulator against simulate(), sampling and geometry, fault models."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from wingfield.campaign import (
    CampaignSpec,
    FaultSpec,
    MultiEncounter,
    PairwiseEncounter,
    fly_batch,
    pairwise_geometry,
    run_batch,
    sample_batch,
)
from wingfield.campaign.faults import hashed_normal, hashed_uniform
from wingfield.campaign.sampling import BatchSetup
from wingfield.campaign.simulator import compiled_supports, unmitigated
from wingfield.metrics import scenario_metrics
from wingfield.sim import AgentSpec, ObstacleSpec, Scenario, simulate

SHORT = {"time_to_cpa": (8.0, 12.0), "time_after_cpa": 8.0}


def as_scenario(setup: BatchSetup, row: int, params, dt: float) -> Scenario:
    """Run ``row`` of a batch written as a Scenario."""
    agents = tuple(
        AgentSpec(
            id=f"uav{i}",
            start=(float(setup.start[row, i, 0]), float(setup.start[row, i, 1])),
            goal=(float(setup.goal[row, i, 0]), float(setup.goal[row, i, 1])),
            airspeed=float(setup.airspeed[row, i]),
            protected_radius=float(setup.radius[row, i]),
            guidance=params,
        )
        for i in range(setup.start.shape[1])
    )
    n_agents = len(agents)
    obstacles = tuple(
        ObstacleSpec(
            id=f"intruder{j}",
            position=tuple(map(float, setup.obstacle_start[row, j])),
            velocity=tuple(map(float, setup.obstacle_velocity[row, j])),
            protected_radius=float(setup.radius[row, n_agents + j]),
        )
        for j in range(setup.obstacle_start.shape[1])
    )
    return Scenario(
        name=f"run{row}",
        duration=float(setup.parameters["duration_s"][row]),
        agents=agents,
        obstacles=obstacles,
        dt=dt,
    )


def with_rows(setup: BatchSetup, updates: dict[int, dict[str, float]], spec) -> BatchSetup:
    """Replace the geometry of some rows (head-on, parallel) in a sampled batch."""
    start, goal = setup.start.copy(), setup.goal.copy()
    obstacle_start, obstacle_velocity = setup.obstacle_start.copy(), setup.obstacle_velocity.copy()
    course, airspeed = setup.course.copy(), setup.airspeed.copy()
    encounter = spec.encounter
    for row, values in updates.items():
        own, own_goal, intruder, velocity = pairwise_geometry(
            values["own"],
            values["intruder"],
            math.radians(values["angle"]),
            values["miss"],
            1.0,
            10.0,
            encounter.time_after_cpa,
        )
        start[row, 0], goal[row, 0], airspeed[row, 0] = own, own_goal, values["own"]
        course[row, 0] = math.atan2(own_goal[1] - own[1], own_goal[0] - own[0])
        flight = 10.0 + encounter.time_after_cpa
        if encounter.intruder == "cooperative":
            start[row, 1] = intruder
            goal[row, 1] = (intruder[0] + velocity[0] * flight, intruder[1] + velocity[1] * flight)
            airspeed[row, 1] = values["intruder"]
            course[row, 1] = math.atan2(
                goal[row, 1, 1] - start[row, 1, 1], goal[row, 1, 0] - start[row, 1, 0]
            )
        else:
            obstacle_start[row, 0], obstacle_velocity[row, 0] = intruder, velocity
    goal_radius = np.maximum(10.0, airspeed**2 / (9.80665 * math.tan(spec.guidance.max_bank)))
    return replace(
        setup,
        start=start,
        goal=goal,
        course=course,
        airspeed=airspeed,
        goal_radius=goal_radius,
        obstacle_start=obstacle_start,
        obstacle_velocity=obstacle_velocity,
    )


@pytest.mark.parametrize("engine", ["compiled", "numpy"])
@pytest.mark.parametrize("intruder", ["non-cooperative", "cooperative"])
@pytest.mark.parametrize("mitigated", [True, False])
def test_batched_encounters_equal_simulate(intruder: str, mitigated: bool, engine: str) -> None:
    spec = CampaignSpec(
        name="equal", runs=4, seed=11, encounter=PairwiseEncounter(intruder=intruder, **SHORT)
    )
    setup = sample_batch(spec, np.arange(4, dtype=np.int64))
    # row 2 exactly head-on (the tie-break), row 3 flying in formation (zero relative velocity)
    setup = with_rows(
        setup,
        {
            2: {"own": 20.0, "intruder": 20.0, "angle": 180.0, "miss": 0.0},
            3: {"own": 18.0, "intruder": 18.0, "angle": 0.0, "miss": 60.0},
        },
        spec,
    )
    params = spec.guidance if mitigated else unmitigated(spec.guidance)
    flight = fly_batch(setup, params, spec.dt, record=True, engine=engine)
    assert flight.position is not None
    for row in range(4):
        trajectory = simulate(as_scenario(setup, row, params, spec.dt))
        metrics = scenario_metrics(trajectory)
        samples = trajectory.time.size
        assert flight.steps[row] == samples - 1
        if engine == "numpy":
            # the same numpy functions in the same order: bit-identical
            np.testing.assert_array_equal(flight.position[row, :samples], trajectory.position)
        else:
            # compiled tan/atan/atan2/hypot and the polynomial model differ at the last bit
            np.testing.assert_allclose(
                flight.position[row, :samples], trajectory.position, rtol=0, atol=1e-9
            )
        assert flight.min_separation[row] == pytest.approx(metrics.min_separation, abs=1e-9)
        assert bool(flight.violated[row]) == (metrics.violations > 0)
        own = metrics.agents[0]
        assert bool(flight.reached[row, 0]) == own.reached_goal
        if own.time_to_goal is not None:
            assert flight.time_to_goal[row, 0] == pytest.approx(own.time_to_goal, abs=1e-9)
        assert flight.extra_path_length[row, 0] == pytest.approx(own.extra_path_length, abs=1e-8)
        assert flight.max_bank[row, 0] == pytest.approx(own.max_bank, abs=1e-12)
        flown = max(trajectory.last_flown_sample(0) * spec.dt, spec.dt)
        assert flight.bank_reversals[row, 0] == round(own.bank_reversals_per_min * flown / 60)


def test_the_head_on_row_is_avoided_and_would_collide_unmitigated() -> None:
    spec = CampaignSpec(name="head-on", runs=1, seed=1, encounter=PairwiseEncounter(**SHORT))
    setup = sample_batch(spec, np.arange(1, dtype=np.int64))
    setup = with_rows(
        setup, {0: {"own": 20.0, "intruder": 20.0, "angle": 180.0, "miss": 0.0}}, spec
    )
    guided = fly_batch(setup, spec.guidance, spec.dt)
    plain = fly_batch(setup, unmitigated(spec.guidance), spec.dt)
    assert plain.min_separation[0] < 1.0 and plain.violated[0]
    assert guided.min_separation[0] > guided.pair_radius[0, 0] and not guided.violated[0]


def test_a_run_does_not_depend_on_its_batch() -> None:
    spec = CampaignSpec(
        name="batching",
        runs=6,
        seed=5,
        encounter=PairwiseEncounter(**SHORT),
        faults=FaultSpec(position_noise=(0.0, 12.0), latency=(0.0, 0.5)),
    )
    together = fly_batch(sample_batch(spec, np.arange(6, dtype=np.int64)), spec.guidance, spec.dt)
    alone = fly_batch(sample_batch(spec, np.array([4], dtype=np.int64)), spec.guidance, spec.dt)
    assert alone.min_separation[0] == together.min_separation[4]
    assert alone.time_to_goal[0, 0] == together.time_to_goal[4, 0]
    assert alone.bank_reversals[0, 0] == together.bank_reversals[4, 0]


def test_geometry_gives_the_miss_distance_at_the_time_to_cpa() -> None:
    for angle in (0.0, 37.0, 90.0, 151.0, 180.0):
        for side in (1.0, -1.0):
            own, own_goal, intruder, velocity = pairwise_geometry(
                15.0, 22.0, math.radians(angle), 40.0, side, 30.0, 10.0
            )
            own_velocity = np.array([15.0, 0.0])
            relative_position = np.array(intruder) - np.array(own)
            relative_velocity = np.array(velocity) - own_velocity
            time = -relative_position @ relative_velocity / (relative_velocity @ relative_velocity)
            closest = relative_position + time * relative_velocity
            assert time == pytest.approx(30.0)
            assert np.hypot(*closest) == pytest.approx(40.0)
            assert own_goal == pytest.approx((150.0, 0.0))
            cosine = velocity @ own_velocity / (np.hypot(*velocity) * 15.0)
            assert math.degrees(math.acos(np.clip(cosine, -1, 1))) == pytest.approx(
                angle, abs=1e-6
            )


def test_geometry_with_zero_relative_velocity_is_finite() -> None:
    own, _, intruder, velocity = pairwise_geometry(20.0, 20.0, 0.0, 50.0, 1.0, 30.0, 10.0)
    assert np.all(np.isfinite([*own, *intruder, *velocity]))
    assert math.dist(own, intruder) == pytest.approx(50.0)


def test_runs_are_reproducible_from_seed_and_run_id() -> None:
    spec = CampaignSpec(name="seed", runs=10, seed=42)
    first = sample_batch(spec, np.array([3, 7], dtype=np.int64))
    second = sample_batch(spec, np.array([7], dtype=np.int64))
    other_seed = sample_batch(replace(spec, seed=43), np.array([7], dtype=np.int64))
    for name, values in first.parameters.items():
        assert values[1] == second.parameters[name][0]
    assert other_seed.parameters["miss_distance_m"][0] != second.parameters["miss_distance_m"][0]
    lo, hi = spec.encounter.miss_distance
    many = sample_batch(spec, np.arange(200, dtype=np.int64)).parameters
    assert lo <= many["miss_distance_m"].min() < many["miss_distance_m"].max() <= hi
    assert set(np.unique(many["miss_side"])) == {-1.0, 1.0}


def test_fault_levels_are_drawn_per_run_and_leave_the_encounter_unchanged() -> None:
    plain = CampaignSpec(name="levels", runs=300, seed=9)
    swept = replace(plain, faults=FaultSpec(position_noise=(0.0, 4.0, 12.0, 38.0)))
    ids = np.arange(300, dtype=np.int64)
    levels = sample_batch(swept, ids).parameters["position_noise_m"]
    assert set(np.unique(levels)) == {0.0, 4.0, 12.0, 38.0}
    np.testing.assert_array_equal(
        sample_batch(plain, ids).parameters["miss_distance_m"],
        sample_batch(swept, ids).parameters["miss_distance_m"],
    )


def test_hashed_draws_are_uniform_and_normal() -> None:
    counter = np.arange(20000, dtype=np.uint64)
    uniform = hashed_uniform(np.uint64(7), counter)
    east, north = hashed_normal(np.uint64(7), counter)
    assert abs(uniform.mean() - 0.5) < 0.01 and abs(uniform.std() - math.sqrt(1 / 12)) < 0.01
    assert abs(east.mean()) < 0.03 and abs(east.std() - 1.0) < 0.03
    assert abs(np.corrcoef(east, north)[0, 1]) < 0.03
    assert not np.array_equal(uniform, hashed_uniform(np.uint64(8), counter))


def _one_run(faults: FaultSpec, intruder: str = "non-cooperative"):
    spec = CampaignSpec(
        name="faults",
        runs=1,
        seed=3,
        encounter=PairwiseEncounter(intruder=intruder, **SHORT),
        faults=faults,
    )
    setup = sample_batch(spec, np.arange(1, dtype=np.int64))
    setup = with_rows(
        setup, {0: {"own": 20.0, "intruder": 20.0, "angle": 150.0, "miss": 0.0}}, spec
    )
    return fly_batch(setup, spec.guidance, spec.dt, record=True)


def test_a_slow_update_rate_of_a_straight_intruder_changes_nothing() -> None:
    # reports at 1 Hz, extrapolated at the reported velocity: exact for a constant velocity
    perfect = _one_run(FaultSpec())
    slow = _one_run(FaultSpec(update_rate=(1.0,)))
    assert perfect.position is not None and slow.position is not None
    np.testing.assert_allclose(slow.position, perfect.position, atol=1e-6)


def test_latency_noise_and_dropouts_change_the_flight_but_stay_finite() -> None:
    perfect = _one_run(FaultSpec())
    for faults in (
        FaultSpec(latency=(2.0,)),
        FaultSpec(position_noise=(38.0,)),
        FaultSpec(dropout_probability=(0.9,), update_rate=(2.0,)),
    ):
        flight = _one_run(faults)
        assert flight.position is not None and perfect.position is not None
        assert np.all(np.isfinite(flight.position))
        assert np.all(np.isfinite(flight.min_separation))
        assert flight.min_separation[0] != perfect.min_separation[0]


def test_a_track_that_never_arrives_means_no_avoidance() -> None:
    # latency beyond the run: the intruder is never seen, as if unmitigated
    blind = _one_run(FaultSpec(latency=(1000.0,)))
    spec = CampaignSpec(name="x", runs=1, seed=3, encounter=PairwiseEncounter(**SHORT))
    setup = sample_batch(spec, np.arange(1, dtype=np.int64))
    setup = with_rows(
        setup, {0: {"own": 20.0, "intruder": 20.0, "angle": 150.0, "miss": 0.0}}, spec
    )
    plain = fly_batch(setup, unmitigated(spec.guidance), spec.dt)
    assert blind.min_separation[0] == pytest.approx(plain.min_separation[0], abs=1e-6)


def test_multi_uav_batch_rows() -> None:
    spec = CampaignSpec(
        name="multi",
        runs=3,
        seed=2,
        encounter=MultiEncounter(agents=3, area=800.0, min_path_length=500.0),
    )
    columns = run_batch(spec, 0)
    assert columns["run_id"].tolist() == [0, 1, 2]
    assert {"agent2_start_x_m", "agent0_airspeed_mps"} <= columns.keys()
    setup = sample_batch(spec, np.arange(3, dtype=np.int64))
    starts = setup.start
    for row in range(3):
        gaps = [math.dist(starts[row, i], starts[row, j]) for i in range(3) for j in range(i)]
        assert min(gaps) >= spec.encounter.min_start_separation
        assert np.all(np.hypot(*(setup.goal[row] - starts[row]).T) >= 500.0)
    assert np.all(columns["unmitigated_min_separation_m"] >= 0.0)
    assert np.all(np.isfinite(columns["min_separation_m"]))


@pytest.mark.parametrize(
    "encounter",
    [
        PairwiseEncounter(intruder="cooperative", **SHORT),
        PairwiseEncounter(**SHORT),
        MultiEncounter(agents=3, area=600.0, min_path_length=400.0, min_start_separation=100.0),
    ],
)
def test_the_compiled_engine_agrees_with_the_numpy_engine(encounter) -> None:
    spec = CampaignSpec(
        name="engines",
        runs=6,
        seed=17,
        encounter=encounter,
        faults=FaultSpec(
            position_noise=(0.0, 12.0),
            latency=(0.0, 0.5),
            update_rate=(0.0, 2.0),
            dropout_probability=(0.0, 0.3),
        ),
    )
    setup = sample_batch(spec, np.arange(6, dtype=np.int64))
    assert setup.has_faults
    for params in (spec.guidance, unmitigated(spec.guidance)):
        compiled = fly_batch(setup, params, spec.dt, engine="compiled")
        reference = fly_batch(setup, params, spec.dt, engine="numpy")
        np.testing.assert_array_equal(compiled.steps, reference.steps)
        np.testing.assert_array_equal(compiled.reached, reference.reached)
        np.testing.assert_array_equal(compiled.bank_reversals, reference.bank_reversals)
        for name in ("pair_min_separation", "time_to_goal", "path_length", "max_bank"):
            np.testing.assert_allclose(
                getattr(compiled, name), getattr(reference, name), rtol=0, atol=1e-8
            )
    # the fault models made a difference to the guided flight (both engines applied them)
    perfect = fly_batch(setup, spec.guidance, spec.dt, faults=False, engine="compiled")
    faulty = fly_batch(setup, spec.guidance, spec.dt, engine="compiled")
    assert not np.array_equal(perfect.pair_min_separation, faulty.pair_min_separation)


def test_the_model_trigonometry_is_chosen_per_uav_not_per_batch() -> None:
    # a very slow UAV needs the library sin/cos/tan; the other runs of its batch do not
    spec = CampaignSpec(name="slow", runs=3, seed=4, encounter=PairwiseEncounter(**SHORT))
    setup = sample_batch(spec, np.arange(3, dtype=np.int64))
    airspeed = setup.airspeed.copy()
    airspeed[0, 0] = 0.04
    slow = replace(setup, airspeed=airspeed)
    together = fly_batch(slow, spec.guidance, spec.dt)
    alone = fly_batch(setup, spec.guidance, spec.dt)
    assert np.all(np.isfinite(together.path_length))
    for row in (1, 2):
        assert together.min_separation[row] == alone.min_separation[row]
        assert together.path_length[row, 0] == alone.path_length[row, 0]
        assert together.time_to_goal[row, 0] == alone.time_to_goal[row, 0]


def test_laws_without_a_kernel_fly_with_numpy() -> None:
    spec = CampaignSpec(name="khatib", runs=2, seed=8, encounter=PairwiseEncounter(**SHORT))
    setup = sample_batch(spec, np.arange(2, dtype=np.int64))
    khatib = replace(spec.guidance, method="khatib")
    assert not compiled_supports(khatib) and compiled_supports(spec.guidance)
    automatic = fly_batch(setup, khatib, spec.dt)
    reference = fly_batch(setup, khatib, spec.dt, engine="numpy")
    np.testing.assert_array_equal(automatic.pair_min_separation, reference.pair_min_separation)
    with pytest.raises(ValueError, match="compiled engine supports method"):
        fly_batch(setup, khatib, spec.dt, engine="compiled")
    with pytest.raises(ValueError, match="engine must be one of"):
        fly_batch(setup, spec.guidance, spec.dt, engine="fortran")
