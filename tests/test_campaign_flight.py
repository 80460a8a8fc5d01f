"""The batched campaign flight against simulate(), sampling and geometry, fault models, engines."""

from __future__ import annotations

import math
from dataclasses import replace
from functools import cache
from typing import Any

import numpy as np
import pytest

from wingfield.campaign import (
    BatchFlight,
    CampaignSpec,
    FaultSpec,
    MultiEncounter,
    PairwiseEncounter,
    fly_batch,
    pairwise_geometry,
    run_batch,
    sample_batch,
    unmitigated,
)
from wingfield.campaign.runs import engine_of
from wingfield.campaign.sampling import BatchSetup
from wingfield.campaign.spec import MAX_LATENCY
from wingfield.guidance import GuidanceLaw, build_law, with_changes
from wingfield.metrics import scenario_metrics
from wingfield.sim import AgentSpec, ObstacleSpec, Scenario, simulate
from wingfield.sim.compiled import CompiledFlight, unsupported
from wingfield.sim.perception import hashed_normal, hashed_uniform
from wingfield.sim.scenario import default_goal_radius
from wingfield.sim.simulate import EngineError
from wingfield.sim.trajectory import Trajectory

SHORT = {"time_to_cpa": (8.0, 12.0), "time_after_cpa": 8.0}
#: Faults of every kind, each swept over a clean and a faulty level.
ALL_FAULTS = FaultSpec(
    position_noise=(0.0, 12.0),
    latency=(0.0, 0.5),
    update_rate=(0.0, 2.0),
    dropout_probability=(0.0, 0.3),
)


def ids(count: int) -> np.ndarray:
    return np.arange(count, dtype=np.int64)


def as_scenario(setup: BatchSetup, row: int, law: GuidanceLaw) -> Scenario:
    """Run ``row`` of a batch written as a Scenario, every UAV running ``law``."""
    world = setup.world
    (vehicle, _), *others = world.vehicles
    assert not others
    agents = tuple(
        AgentSpec(
            id=f"uav{i}",
            start=(float(world.start[row, i, 0]), float(world.start[row, i, 1])),
            goal=(float(world.goal[row, i, 0]), float(world.goal[row, i, 1])),
            airspeed=float(world.airspeed[row, i]),
            protected_radius=float(world.radius[row, i]),
            course=float(world.course[row, i]),
            goal_radius=float(world.goal_radius[row, i]),
            guidance=law,
            vehicle=vehicle,
        )
        for i in range(world.n_agents)
    )
    obstacles = tuple(
        ObstacleSpec(
            id=f"intruder{j}",
            position=(
                float(world.obstacle_start[row, j, 0]),
                float(world.obstacle_start[row, j, 1]),
            ),
            velocity=(
                float(world.obstacle_velocity[row, j, 0]),
                float(world.obstacle_velocity[row, j, 1]),
            ),
            protected_radius=float(world.radius[row, world.n_agents + j]),
        )
        for j in range(world.n_obstacles)
    )
    scenario = Scenario(
        name=f"run{row}",
        duration=float(setup.parameters["duration_s"][row]),
        agents=agents,
        obstacles=obstacles,
        dt=world.dt,
    )
    assert scenario.n_steps == world.n_steps[row]
    return scenario


def with_rows(setup: BatchSetup, updates: dict[int, dict[str, float]], spec) -> BatchSetup:
    """Replace the geometry of some rows (head-on, parallel) in a sampled batch."""
    world = setup.world
    start, goal = world.start.copy(), world.goal.copy()
    obstacle_start, obstacle_velocity = world.obstacle_start.copy(), world.obstacle_velocity.copy()
    course, airspeed = world.course.copy(), world.airspeed.copy()
    goal_radius = world.goal_radius.copy()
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
        for index in range(world.n_agents):
            goal_radius[row, index] = default_goal_radius(spec.vehicle, airspeed[row, index])
    return replace(
        setup,
        world=replace(
            world,
            start=start,
            goal=goal,
            course=course,
            airspeed=airspeed,
            goal_radius=goal_radius,
            obstacle_start=obstacle_start,
            obstacle_velocity=obstacle_velocity,
        ),
    )


def _equal_setup(intruder: str) -> tuple[CampaignSpec, BatchSetup]:
    spec = CampaignSpec(
        name="equal", runs=4, seed=11, encounter=PairwiseEncounter(intruder=intruder, **SHORT)
    )
    setup = sample_batch(spec, ids(4))
    # row 2 exactly head-on (the tie-break), row 3 flying in formation (zero relative velocity)
    setup = with_rows(
        setup,
        {
            2: {"own": 20.0, "intruder": 20.0, "angle": 180.0, "miss": 0.0},
            3: {"own": 18.0, "intruder": 18.0, "angle": 0.0, "miss": 60.0},
        },
        spec,
    )
    return spec, setup


@cache
def _simulated(intruder: str, mitigated: bool) -> tuple[Trajectory, ...]:
    """simulate() (the numpy engine) of each run of the batch of :func:`_equal_setup`;
    shared by both engines' parametrizations."""
    spec, setup = _equal_setup(intruder)
    law = spec.guidance if mitigated else unmitigated(spec.guidance)
    return tuple(
        simulate(as_scenario(setup, row, law), engine="numpy") for row in range(setup.run_id.size)
    )


@pytest.mark.parametrize("engine", ["compiled", "numpy"])
@pytest.mark.parametrize("intruder", ["non-cooperative", "cooperative"])
@pytest.mark.parametrize("mitigated", [True, False])
def test_batched_encounters_equal_simulate(intruder: str, mitigated: bool, engine: str) -> None:
    spec, setup = _equal_setup(intruder)
    law = spec.guidance if mitigated else unmitigated(spec.guidance)
    flight = fly_batch(setup, law, record=True, engine=engine)
    assert flight.position is not None
    for row, trajectory in enumerate(_simulated(intruder, mitigated)):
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
        else:
            assert np.isnan(flight.time_to_goal[row, 0])
        assert flight.extra_path_length[row, 0] == pytest.approx(own.extra_path_length, abs=1e-8)
        assert flight.max_bank[row, 0] == pytest.approx(own.max_bank, abs=1e-12)
        flown = max(trajectory.last_flown_sample(0) * spec.dt, spec.dt)
        assert flight.bank_reversals[row, 0] == round(own.bank_reversals_per_min * flown / 60)


def test_the_head_on_row_is_avoided_and_would_collide_unmitigated() -> None:
    spec = CampaignSpec(name="head-on", runs=1, seed=1, encounter=PairwiseEncounter(**SHORT))
    setup = sample_batch(spec, ids(1))
    setup = with_rows(
        setup, {0: {"own": 20.0, "intruder": 20.0, "angle": 180.0, "miss": 0.0}}, spec
    )
    guided = fly_batch(setup, spec.guidance)
    plain = fly_batch(setup, unmitigated(spec.guidance))
    assert plain.min_separation[0] < 1.0 and plain.violated[0]
    assert guided.min_separation[0] > guided.pair_radius[0, 0] and not guided.violated[0]


def _same_runs(first: BatchFlight, second: BatchFlight) -> None:
    """Every per-run figure of two flights of the same runs is bit-identical."""
    for name in (
        "pair_min_separation",
        "reached",
        "time_to_goal",
        "path_length",
        "extra_path_length",
        "max_bank",
        "bank_reversals",
        "steps",
    ):
        np.testing.assert_array_equal(getattr(first, name), getattr(second, name), err_msg=name)


def together_rows(flight: BatchFlight, rows: list[int]) -> BatchFlight:
    """The flight of some runs of a batch (all per-run arrays cut to ``rows``)."""
    return replace(
        flight,
        pair_min_separation=flight.pair_min_separation[rows],
        pair_radius=flight.pair_radius[rows],
        reached=flight.reached[rows],
        time_to_goal=flight.time_to_goal[rows],
        path_length=flight.path_length[rows],
        extra_path_length=flight.extra_path_length[rows],
        max_bank=flight.max_bank[rows],
        bank_reversals=flight.bank_reversals[rows],
        steps=flight.steps[rows],
    )


@pytest.mark.parametrize("engine", ["compiled", "numpy"])
def test_a_run_does_not_depend_on_its_batch(engine: str, monkeypatch: pytest.MonkeyPatch) -> None:
    # ten runs: enough (more than 8) that the finished runs are dropped from the flight
    spec = CampaignSpec(
        name="batching",
        runs=10,
        seed=5,
        encounter=PairwiseEncounter(**SHORT),
        faults=FaultSpec(position_noise=(0.0, 12.0), latency=(0.0, 0.5)),
    )
    selected: list[int] = []
    flight_class: Any = CompiledFlight
    if engine == "numpy":
        from wingfield.sim.flight import NumpyFlight

        flight_class = NumpyFlight
    select = flight_class.select

    def counting_select(self: Any, rows: np.ndarray) -> Any:
        selected.append(rows.size)
        return select(self, rows)

    monkeypatch.setattr(flight_class, "select", counting_select)
    setup = sample_batch(spec, ids(10))
    together = fly_batch(setup, spec.guidance, engine=engine)
    assert selected and min(selected) < 10, "no finished run was dropped from the batch"
    # run 0 with noise and latency, 4 without faults, 8 with noise, 7 with latency
    assert setup.position_noise[0] > 0 and setup.latency_steps[0] > 0
    assert setup.position_noise[4] == 0 and setup.latency_steps[4] == 0
    assert setup.position_noise[8] > 0 and setup.latency_steps[7] > 0
    for run_id in (0, 4):
        alone = fly_batch(
            sample_batch(spec, np.array([run_id], dtype=np.int64)), spec.guidance, engine=engine
        )
        _same_runs(alone, together_rows(together, [run_id]))
    # a batch in another order and composition
    order = np.array([8, 2, 7], dtype=np.int64)
    _same_runs(
        fly_batch(sample_batch(spec, order), spec.guidance, engine=engine),
        together_rows(together, order.tolist()),
    )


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
    np.testing.assert_array_equal(first.world.start[1], second.world.start[0])
    assert first.noise_key[1] == second.noise_key[0]
    assert other_seed.parameters["miss_distance_m"][0] != second.parameters["miss_distance_m"][0]
    lo, hi = spec.encounter.miss_distance
    many = sample_batch(spec, ids(200)).parameters
    assert lo <= many["miss_distance_m"].min() < many["miss_distance_m"].max() <= hi
    assert set(np.unique(many["miss_side"])) == {-1.0, 1.0}


def test_fault_levels_are_drawn_per_run_and_leave_the_encounter_unchanged() -> None:
    plain = CampaignSpec(name="levels", runs=300, seed=9)
    swept = replace(plain, faults=FaultSpec(position_noise=(0.0, 4.0, 12.0, 38.0)))
    run_ids = ids(300)
    levels = sample_batch(swept, run_ids).parameters["position_noise_m"]
    assert set(np.unique(levels)) == {0.0, 4.0, 12.0, 38.0}
    np.testing.assert_array_equal(
        sample_batch(plain, run_ids).parameters["miss_distance_m"],
        sample_batch(swept, run_ids).parameters["miss_distance_m"],
    )


def test_hashed_draws_are_uniform_and_normal() -> None:
    counter = np.arange(20000, dtype=np.uint64)
    uniform = hashed_uniform(np.uint64(7), counter)
    east, north = hashed_normal(np.uint64(7), counter)
    assert abs(uniform.mean() - 0.5) < 0.01 and abs(uniform.std() - math.sqrt(1 / 12)) < 0.01
    assert abs(east.mean()) < 0.03 and abs(east.std() - 1.0) < 0.03
    assert abs(np.corrcoef(east, north)[0, 1]) < 0.03
    assert not np.array_equal(uniform, hashed_uniform(np.uint64(8), counter))


def _one_run(faults: FaultSpec, intruder: str = "non-cooperative") -> BatchFlight:
    spec = CampaignSpec(
        name="faults",
        runs=1,
        seed=3,
        encounter=PairwiseEncounter(intruder=intruder, **SHORT),
        faults=faults,
    )
    setup = sample_batch(spec, ids(1))
    setup = with_rows(
        setup, {0: {"own": 20.0, "intruder": 20.0, "angle": 150.0, "miss": 0.0}}, spec
    )
    return fly_batch(setup, spec.guidance, record=True)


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
    # latency beyond the run (the longest a fault may have): the intruder is never seen
    blind = _one_run(FaultSpec(latency=(MAX_LATENCY,)))
    spec = CampaignSpec(name="x", runs=1, seed=3, encounter=PairwiseEncounter(**SHORT))
    setup = sample_batch(spec, ids(1))
    setup = with_rows(
        setup, {0: {"own": 20.0, "intruder": 20.0, "angle": 150.0, "miss": 0.0}}, spec
    )
    plain = fly_batch(setup, unmitigated(spec.guidance))
    assert plain.violated[0]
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
    setup = sample_batch(spec, ids(3))
    starts = setup.world.start
    np.testing.assert_array_equal(starts[:, 2, 0], columns["agent2_start_x_m"])
    for row in range(3):
        gaps = [math.dist(starts[row, i], starts[row, j]) for i in range(3) for j in range(i)]
        assert min(gaps) >= spec.encounter.min_start_separation
        assert np.all(np.hypot(*(setup.world.goal[row] - starts[row]).T) >= 500.0)
    assert np.all(columns["unmitigated_min_separation_m"] >= 0.0)
    assert np.all(np.isfinite(columns["min_separation_m"]))


@pytest.mark.parametrize(
    "encounter",
    [
        PairwiseEncounter(intruder="cooperative", **SHORT),
        PairwiseEncounter(**SHORT),
        MultiEncounter(agents=3, area=600.0, min_path_length=400.0, min_start_separation=100.0),
    ],
    ids=["cooperative", "non-cooperative", "multi"],
)
def test_the_compiled_engine_agrees_with_the_numpy_engine(encounter) -> None:
    spec = CampaignSpec(name="engines", runs=6, seed=17, encounter=encounter, faults=ALL_FAULTS)
    setup = sample_batch(spec, ids(6))
    assert setup.has_faults
    flights = {}
    for label, law, faults in (
        ("faults", spec.guidance, True),
        ("perfect", spec.guidance, False),
        ("unmitigated", unmitigated(spec.guidance), True),
    ):
        compiled = fly_batch(setup, law, faults=faults, engine="compiled")
        reference = fly_batch(setup, law, faults=faults, engine="numpy")
        flights[label] = compiled
        np.testing.assert_array_equal(compiled.steps, reference.steps, err_msg=label)
        np.testing.assert_array_equal(compiled.reached, reference.reached, err_msg=label)
        np.testing.assert_array_equal(
            compiled.bank_reversals, reference.bank_reversals, err_msg=label
        )
        for name in ("pair_min_separation", "time_to_goal", "path_length", "max_bank"):
            np.testing.assert_allclose(
                getattr(compiled, name),
                getattr(reference, name),
                rtol=0,
                atol=1e-9,
                err_msg=f"{label}: {name}",
            )
    # the fault models made a difference to the guided flight (both engines applied them)
    assert not np.array_equal(
        flights["perfect"].pair_min_separation, flights["faults"].pair_min_separation
    )


def test_the_model_trigonometry_is_chosen_per_uav_not_per_batch() -> None:
    # a very slow UAV needs the library sin/cos/tan; the other runs of its batch do not
    spec = CampaignSpec(name="slow", runs=3, seed=4, encounter=PairwiseEncounter(**SHORT))
    setup = sample_batch(spec, ids(3))
    airspeed = setup.world.airspeed.copy()
    airspeed[0, 0] = 0.04
    slow = replace(setup, world=replace(setup.world, airspeed=airspeed))
    together = fly_batch(slow, spec.guidance, engine="compiled")
    alone = fly_batch(setup, spec.guidance, engine="compiled")
    assert np.all(np.isfinite(together.path_length))
    assert together.path_length[0, 0] < alone.path_length[0, 0]
    for row in (1, 2):
        assert together.min_separation[row] == alone.min_separation[row]
        assert together.path_length[row, 0] == alone.path_length[row, 0]
        assert together.time_to_goal[row, 0] == alone.time_to_goal[row, 0]


def test_laws_without_a_kernel_fly_with_numpy() -> None:
    spec = CampaignSpec(name="khatib", runs=2, seed=8, encounter=PairwiseEncounter(**SHORT))
    setup = sample_batch(spec, ids(2))
    khatib = with_changes(spec.guidance, {"method": "khatib"})
    assert khatib.name == "khatib"
    assert unsupported(setup.world.with_law(khatib)) is not None
    assert unsupported(setup.world) is None
    assert engine_of(spec) == "compiled"
    assert engine_of(replace(spec, guidance=khatib)) == "numpy"
    automatic = fly_batch(setup, khatib)
    reference = fly_batch(setup, khatib, engine="numpy")
    _same_runs(automatic, reference)
    with pytest.raises(EngineError, match="compiled engine cannot fly this"):
        fly_batch(setup, khatib, engine="compiled")
    with pytest.raises(EngineError, match="engine must be one of"):
        fly_batch(setup, spec.guidance, engine="fortran")


def test_a_khatib_campaign_flies_on_the_numpy_engine(monkeypatch: pytest.MonkeyPatch) -> None:
    import wingfield.sim.compiled
    import wingfield.sim.flight

    spec = CampaignSpec(
        name="khatib",
        runs=2,
        seed=8,
        encounter=PairwiseEncounter(**SHORT),
        guidance=build_law("khatib"),
        faults=FaultSpec(position_noise=(4.0,)),
    )
    flown: list[tuple[str, str]] = []

    def spy(engine: str, real: type) -> Any:
        def build(world: Any, **options: Any) -> Any:
            flown.append((engine, world.laws[0][0].name))
            return real(world, **options)

        return build

    monkeypatch.setattr(
        wingfield.sim.compiled,
        "CompiledFlight",
        spy("compiled", wingfield.sim.compiled.CompiledFlight),
    )
    monkeypatch.setattr(
        wingfield.sim.flight, "NumpyFlight", spy("numpy", wingfield.sim.flight.NumpyFlight)
    )
    assert engine_of(spec) == "numpy"
    columns = run_batch(spec, 0)
    # the guided flight on numpy; the unmitigated one (the law "none", which has a
    # compiled twin) on the compiled engine, as for every other law
    assert flown == [("numpy", "khatib"), ("compiled", "none")]
    monkeypatch.undo()
    reference = fly_batch(sample_batch(spec, ids(2)), spec.guidance, engine="numpy")
    np.testing.assert_array_equal(columns["min_separation_m"], reference.min_separation)
    np.testing.assert_array_equal(columns["time_to_goal_s"], reference.time_to_goal[:, 0])
