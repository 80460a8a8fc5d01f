"""The simulator: golden built-in results, the two-phase step, arrival, within-step separation."""

from __future__ import annotations

import numpy as np
import pytest
from golden import BASELINE, OTHER_CPU_TOLERANCE, SAME_CPU, digest

from wingfield.guidance import build_law
from wingfield.io import builtin_scenario_names, load_scenario
from wingfield.metrics import scenario_metrics
from wingfield.sim import AgentSpec, ObstacleSpec, Scenario, simulate

# Regression anchors, measured with the defaults (dt = 0.05 s):
# (scenario, smallest separation over the pair's protected radius, time to goal per agent [s]).
# Tolerances: 0.02 on the ratio and 0.5 s on arrival times.
GOLDEN = [
    ("buildings-and-intruder", 3.831, [75.45]),
    ("dense-traffic", 2.486, [120.4, 112.8, 100.75]),
    ("four-uav-crossing", 3.671, [75.45, 75.45, 75.45, 75.45]),
    ("head-on", 2.813, [67.05]),
    ("head-on-intruder", 2.042, [69.85]),
    ("head-on-uavs", 2.754, [65.9, 65.9]),
    ("narrow-gap", 2.240, [64.6]),
]
PAPER_SCENARIOS = ("head-on", "narrow-gap", "four-uav-crossing", "buildings-and-intruder")


def test_golden_table_covers_every_built_in_scenario() -> None:
    assert sorted(name for name, _, _ in GOLDEN) == builtin_scenario_names()


@pytest.mark.parametrize(("name", "ratio", "arrivals"), GOLDEN)
def test_built_in_scenario_keeps_the_promise_and_matches_golden_results(
    name: str, ratio: float, arrivals: list[float]
) -> None:
    trajectory = simulate(load_scenario(name), engine="numpy")
    baseline = BASELINE["simulate"][name]
    assert trajectory.time.size == baseline["samples"]
    if SAME_CPU:
        flown = (trajectory.position, trajectory.course, trajectory.bank)
        assert digest(*flown, trajectory.roll_rate, trajectory.bank_command) == baseline["digest"]
    else:
        np.testing.assert_allclose(
            trajectory.position[-1], baseline["final_position"], atol=OTHER_CPU_TOLERANCE
        )
    metrics = scenario_metrics(trajectory)
    assert metrics.min_separation_ratio == pytest.approx(
        baseline["min_separation_ratio"], abs=1e-9
    )
    assert metrics.all_reached
    assert metrics.violations == 0
    assert metrics.min_separation_ratio > 1.0
    assert metrics.min_separation_ratio == pytest.approx(ratio, abs=0.02)
    times = [agent.time_to_goal for agent in metrics.agents]
    assert times == pytest.approx(arrivals, abs=0.5)


def test_jitter_suppression_cuts_dense_traffic_reversals_five_fold_and_keeps_the_promise() -> None:
    paper = scenario_metrics(
        simulate(load_scenario("dense-traffic", ["guidance.jitter_suppression=false"]))
    )
    suppressed = scenario_metrics(simulate(load_scenario("dense-traffic")))
    assert paper.all_reached and suppressed.all_reached
    assert suppressed.violations <= paper.violations == 0
    assert suppressed.fleet_reversals_per_min * 5.0 <= paper.fleet_reversals_per_min
    for on, off in zip(suppressed.agents, paper.agents, strict=True):
        assert on.time_to_goal is not None and off.time_to_goal is not None
        assert on.time_to_goal <= 1.03 * off.time_to_goal


@pytest.mark.parametrize("name", PAPER_SCENARIOS)
def test_paper_scenarios_are_real_encounters_or_traps_without_avoidance(name: str) -> None:
    unmitigated = scenario_metrics(simulate(load_scenario(name, ["guidance.method=none"])))
    avoided = scenario_metrics(simulate(load_scenario(name)))
    if name == "narrow-gap":
        # the straight path threads the gap: the test is that the field lets it through
        assert unmitigated.violations == 0 and avoided.violations == 0
    else:
        assert unmitigated.violations >= 1
    assert avoided.violations == 0


def test_bank_stays_within_the_limit_on_the_paper_scenarios() -> None:
    for name in PAPER_SCENARIOS:
        scenario = load_scenario(name)
        trajectory = simulate(scenario)
        limit = scenario.agents[0].vehicle.max_bank
        assert np.max(np.abs(trajectory.bank)) <= limit * (1 + 1e-6)


def _crossing(order: list[int]) -> Scenario:
    agents = [
        AgentSpec(
            id="a", start=(0.0, 0.0), goal=(600.0, 600.0), airspeed=15.0, protected_radius=30.0
        ),
        AgentSpec(
            id="b", start=(600.0, 0.0), goal=(0.0, 600.0), airspeed=18.0, protected_radius=25.0
        ),
        AgentSpec(
            id="c",
            start=(300.0, -100.0),
            goal=(300.0, 700.0),
            airspeed=20.0,
            protected_radius=35.0,
        ),
    ]
    return Scenario(name="crossing", duration=120.0, agents=tuple(agents[i] for i in order))


def test_two_phase_step_makes_agent_order_irrelevant() -> None:
    forward = simulate(_crossing([0, 1, 2]))
    shuffled = simulate(_crossing([2, 0, 1]))
    np.testing.assert_array_equal(shuffled.position[:, [1, 2, 0]], forward.position)
    np.testing.assert_array_equal(shuffled.time_to_goal[[1, 2, 0]], forward.time_to_goal)


def test_simulation_is_deterministic() -> None:
    first = simulate(load_scenario("four-uav-crossing"))
    second = simulate(load_scenario("four-uav-crossing"))
    np.testing.assert_array_equal(first.position, second.position)
    np.testing.assert_array_equal(first.bank_command, second.bank_command)


def test_agent_leaves_at_its_goal_and_no_longer_repels() -> None:
    agents = (
        AgentSpec(
            id="early",
            start=(500.0, -40.0),
            goal=(500.0, 0.0),
            airspeed=15.0,
            protected_radius=30.0,
        ),
        AgentSpec(
            id="late",
            start=(-1500.0, 0.0),
            goal=(1500.0, 0.0),
            airspeed=15.0,
            protected_radius=30.0,
        ),
    )
    trajectory = simulate(Scenario(name="park", duration=300.0, agents=agents))
    assert trajectory.reached.all()
    assert trajectory.time_to_goal[0] < 5.0
    stop = int(np.flatnonzero(~trajectory.active[:, 0])[0])
    parked = trajectory.position[stop:, 0]
    assert np.all(parked == parked[0])
    # the late one flies straight over the parked one's position
    assert np.max(np.abs(trajectory.position[:, 1, 1])) < 0.5
    metrics = scenario_metrics(trajectory)
    assert metrics.violations == 0


def test_run_ends_when_every_agent_has_arrived_or_at_duration() -> None:
    finished = simulate(load_scenario("head-on"))
    assert finished.time[-1] < 150.0
    assert not finished.active[-1].any()
    cut = simulate(load_scenario("head-on", ["duration_s=10"]))
    assert cut.time[-1] == pytest.approx(10.0)
    assert not cut.reached[0]
    assert np.isnan(cut.time_to_goal[0])


def test_moving_obstacles_fly_at_constant_velocity() -> None:
    trajectory = simulate(load_scenario("buildings-and-intruder"))
    intruder = [o.id for o in trajectory.scenario.obstacles].index("intruder")
    expected = np.array([600.0, 1165.685]) + np.outer(trajectory.time, [0.0, -10.0])
    np.testing.assert_allclose(trajectory.obstacle_position[:, intruder], expected, atol=1e-9)


def test_separation_is_measured_within_steps_not_only_at_samples() -> None:
    # two unmitigated UAVs at 25 m/s cross head-on with the longest step allowed (they
    # close one protected radius a step); they meet half way between two samples, each
    # 2.5 m apart, yet they pass straight through each other
    straight = build_law("none")
    agents = (
        AgentSpec(
            id="a",
            start=(0.0, 0.0),
            goal=(1000.0, 0.0),
            airspeed=25.0,
            protected_radius=5.0,
            guidance=straight,
        ),
        AgentSpec(
            id="b",
            start=(972.5, 0.0),
            goal=(-25.0, 0.0),
            airspeed=25.0,
            protected_radius=5.0,
            guidance=straight,
        ),
    )
    scenario = Scenario(name="cross", duration=60.0, dt=0.1, agents=agents)
    assert scenario.dt == pytest.approx(scenario.longest_step())
    trajectory = simulate(scenario)
    samples = np.hypot(*(trajectory.position[:, 0] - trajectory.position[:, 1]).T)
    assert samples.min() >= 2.49
    metrics = scenario_metrics(trajectory)
    assert metrics.pairs[0].min_distance < 1e-6
    assert metrics.violations == 1


def test_static_obstacle_is_avoided_by_a_moving_agent_that_starts_close() -> None:
    agent = AgentSpec(
        id="uav", start=(0.0, 0.0), goal=(800.0, 0.0), airspeed=20.0, protected_radius=30.0
    )
    obstacle = ObstacleSpec(id="pole", position=(150.0, 5.0), protected_radius=25.0)
    metrics = scenario_metrics(
        simulate(Scenario(name="close", duration=120.0, agents=(agent,), obstacles=(obstacle,)))
    )
    assert metrics.all_reached and metrics.violations == 0


@pytest.mark.parametrize("name", ["head-on", "buildings-and-intruder"])
def test_halving_dt_converges_on_a_scenario(name: str) -> None:
    runs = {dt: simulate(load_scenario(name, [f"dt_s={dt}"])) for dt in (0.1, 0.05, 0.025)}
    at_30_s = {dt: run.position[round(30.0 / dt), 0] for dt, run in runs.items()}
    coarse = float(np.max(np.abs(at_30_s[0.1] - at_30_s[0.025])))
    fine = float(np.max(np.abs(at_30_s[0.05] - at_30_s[0.025])))
    # metres, after 30 s and 450 m of flight; the dead zones and the confidence scaling of
    # jitter suppression make the command turn faster than the paper's law (0.025 m here)
    assert fine < 0.15
    assert fine < 0.5 * coarse  # first order: the gap to dt = 0.025 s thirds when dt halves
    separations = {dt: scenario_metrics(run).min_separation for dt, run in runs.items()}
    assert separations[0.05] == pytest.approx(separations[0.025], abs=0.08)
    arrivals = {dt: float(run.time_to_goal[0]) for dt, run in runs.items()}
    assert arrivals[0.05] == pytest.approx(arrivals[0.025], abs=0.1)


def test_stacked_worlds_fly_as_each_world_alone() -> None:
    from wingfield.campaign.flight import fly_world
    from wingfield.sim.world import World

    scenarios = [
        load_scenario("head-on", [f"agents.0.airspeed_mps={speed}"]) for speed in (15, 18)
    ]
    alone = [fly_world(World.from_scenario(scenario), engine="numpy") for scenario in scenarios]
    together = fly_world(World.stack([World.from_scenario(s) for s in scenarios]), engine="numpy")
    assert together.reached.all()
    for row, flight in enumerate(alone):
        np.testing.assert_array_equal(
            together.pair_min_separation[row], flight.pair_min_separation[0]
        )
        np.testing.assert_array_equal(together.time_to_goal[row], flight.time_to_goal[0])
        np.testing.assert_allclose(
            together.extra_path_length[row], flight.extra_path_length[0], atol=1e-9
        )
    # the separations are the flights' own: the scenario metrics of the same flight agree
    metrics = scenario_metrics(simulate(scenarios[1]))
    assert together.min_separation[1] == pytest.approx(metrics.min_separation, abs=1e-9)
    assert together.extra_path_length[1, 0] == pytest.approx(
        metrics.agents[0].extra_path_length, abs=1e-9
    )


def test_worlds_of_other_shapes_or_laws_are_not_stacked() -> None:
    from wingfield.sim.world import World

    head_on = World.from_scenario(load_scenario("head-on"))
    with pytest.raises(ValueError, match="only worlds of one shape fly together"):
        World.stack([head_on, World.from_scenario(load_scenario("head-on-uavs"))])
    khatib = World.from_scenario(load_scenario("head-on", ["guidance.method=khatib"]))
    with pytest.raises(ValueError, match="other laws or vehicle models"):
        World.stack([head_on, khatib])
    with pytest.raises(ValueError, match="at least one world"):
        World.stack([])
