"""Metrics: closest approach within steps, bank reversals, pair/agent/scenario figures, results."""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import numpy as np
import pytest
from tables import read_csv

from wingfield.atomic import atomic_path, write_text_atomic
from wingfield.geometry import closest_approach
from wingfield.guidance import build_law
from wingfield.io.results import TRAJECTORY_COLUMNS, metrics_to_dict, write_trajectory
from wingfield.metrics import (
    DEFAULT_REVERSAL_DEADBAND,
    agent_metrics,
    count_reversals,
    pair_metrics,
    scenario_metrics,
)
from wingfield.sim import AgentSpec, ObstacleSpec, Scenario, Trajectory, simulate

STRAIGHT = build_law("none")
SPEED = 15.0


def straight_agent(
    agent_id: str,
    start: tuple[float, float],
    goal: tuple[float, float],
    *,
    radius: float = 30.0,
    goal_radius: float | None = 40.0,
) -> AgentSpec:
    """An agent that ignores everything and flies the straight line to its goal."""
    return AgentSpec(
        id=agent_id,
        start=start,
        goal=goal,
        airspeed=SPEED,
        protected_radius=radius,
        goal_radius=goal_radius,
        guidance=STRAIGHT,
    )


def avoiding_agent(
    agent_id: str, start: tuple[float, float], goal: tuple[float, float]
) -> AgentSpec:
    """An agent running the default (Cauchy) guidance law."""
    return AgentSpec(id=agent_id, start=start, goal=goal, airspeed=SPEED, protected_radius=30.0)


def fly(
    agents: tuple[AgentSpec, ...],
    obstacles: tuple[ObstacleSpec, ...] = (),
    *,
    duration: float = 100.0,
    dt: float = 0.05,
) -> Trajectory:
    scenario = Scenario(
        name="hand-built", duration=duration, dt=dt, agents=agents, obstacles=obstacles
    )
    return simulate(scenario)


# --- closest_approach --------------------------------------------------------------


def test_closest_point_detects_bodies_that_swap_places_within_one_step() -> None:
    # body A goes from (0, 0) to (10, 0), body B from (10, 0) to (0, 0): the samples are
    # 10 m apart at both ends of the step, yet the bodies meet half way.
    a_start, a_end = np.array([0.0, 0.0]), np.array([10.0, 0.0])
    b_start, b_end = np.array([10.0, 0.0]), np.array([0.0, 0.0])
    distance, fraction = closest_approach(a_start - b_start, a_end - b_end)
    assert np.hypot(*(a_start - b_start)) == pytest.approx(10.0)
    assert np.hypot(*(a_end - b_end)) == pytest.approx(10.0)
    assert float(distance) == pytest.approx(0.0, abs=1e-12)
    assert float(fraction) == pytest.approx(0.5)


def test_closest_point_with_zero_motion_is_the_start_distance_at_fraction_zero() -> None:
    start = np.array([[3.0, 4.0], [0.0, 0.0]])
    with np.errstate(all="raise"):
        distance, fraction = closest_approach(start, start.copy())
    np.testing.assert_allclose(distance, [5.0, 0.0])
    np.testing.assert_array_equal(fraction, [0.0, 0.0])


@pytest.mark.parametrize(
    ("start", "end", "expected_distance", "expected_fraction"),
    [
        ((5.0, 0.0), (10.0, 0.0), 5.0, 0.0),  # moving away: closest at the start
        ((-10.0, 0.0), (-5.0, 0.0), 5.0, 1.0),  # approaching, not yet there: at the end
        ((-10.0, 3.0), (10.0, 3.0), 3.0, 0.5),  # passing: in between
    ],
)
def test_closest_point_fraction_is_clipped_to_the_step(
    start: tuple[float, float],
    end: tuple[float, float],
    expected_distance: float,
    expected_fraction: float,
) -> None:
    distance, fraction = closest_approach(np.array(start), np.array(end))
    assert float(distance) == pytest.approx(expected_distance)
    assert float(fraction) == pytest.approx(expected_fraction)


def test_closest_point_matches_dense_sampling_on_a_batch() -> None:
    rng = np.random.default_rng(7)
    start = rng.normal(scale=50.0, size=(3, 4, 2))
    end = rng.normal(scale=50.0, size=(3, 4, 2))
    distance, fraction = closest_approach(start, end)
    assert distance.shape == fraction.shape == (3, 4)
    s = np.linspace(0.0, 1.0, 20001)
    points = start[..., None, :] + s[:, None] * (end - start)[..., None, :]
    sampled = np.hypot(points[..., 0], points[..., 1]).min(axis=-1)
    np.testing.assert_allclose(distance, sampled, atol=1e-3)
    assert np.all((fraction >= 0.0) & (fraction <= 1.0))
    at_fraction = start + fraction[..., None] * (end - start)
    np.testing.assert_allclose(np.hypot(at_fraction[..., 0], at_fraction[..., 1]), distance)


# --- count_reversals ------------------------------------------------------------------------


def test_count_reversals_ignores_excursions_within_the_dead_band() -> None:
    command = np.radians([5.0, 0.4, -0.4, 0.0, -0.3, 4.0])
    assert count_reversals(command) == 0
    # the same excursion beyond the dead band is a reversal there and back
    assert count_reversals(np.radians([5.0, -0.6, 4.0])) == 2


def test_count_reversals_is_zero_for_a_constant_sign() -> None:
    assert count_reversals(np.radians([1.0, 10.0, 35.0, 0.6, 20.0])) == 0
    assert count_reversals(-np.radians([1.0, 10.0, 35.0, 0.6, 20.0])) == 0
    assert count_reversals(np.zeros(10)) == 0


def test_count_reversals_counts_every_alternation() -> None:
    command = np.radians([2.0, -2.0, 2.0, -2.0, 2.0])
    assert count_reversals(command) == 4
    # zeros in between keep the last sign, so they neither add nor hide a reversal
    assert count_reversals(np.radians([0.0, 2.0, 0.0, 0.0, -2.0, 0.0])) == 1


def test_count_reversals_honours_a_custom_dead_band() -> None:
    command = np.array([0.2, -0.15, 0.2])
    assert count_reversals(command, deadband=0.1) == 2
    assert count_reversals(command, deadband=0.18) == 0
    assert math.degrees(DEFAULT_REVERSAL_DEADBAND) == pytest.approx(0.5)


# --- pair_metrics --------------------------------------------------------------------------


def test_pair_metrics_detects_an_intruder_crossing_between_samples() -> None:
    # the agent flies east at 15 m/s; the intruder dives south at 100 m/s through the
    # point the agent reaches at t = 1.02 s, half way through a 0.04 s step (the longest
    # the scenario allows): at the samples either side they are 2 m apart
    agent = straight_agent("uav1", (0.0, 0.0), (1000.0, 0.0))
    intruder = ObstacleSpec(
        id="dart", position=(15.3, 102.0), velocity=(0.0, -100.0), protected_radius=5.0
    )
    trajectory = fly((agent,), (intruder,), duration=2.0, dt=0.04)
    at_samples = np.hypot(*(trajectory.position[:, 0] - trajectory.obstacle_position[:, 0]).T)
    assert at_samples.min() > 2.0
    (pair,) = pair_metrics(trajectory)
    assert pair.min_distance == pytest.approx(0.0, abs=1e-6)
    assert pair.time_of_min_distance == pytest.approx(1.02, abs=1e-6)
    assert pair.violated


@pytest.mark.parametrize("offset", [40.0, -25.0])
def test_pair_metrics_straight_past_a_static_obstacle_gives_the_offset(offset: float) -> None:
    agent = straight_agent("uav1", (0.0, 0.0), (1000.0, 0.0))
    tower = ObstacleSpec(id="tower", position=(500.0, offset), protected_radius=10.0)
    trajectory = fly((agent,), (tower,))
    (pair,) = pair_metrics(trajectory)
    assert (pair.first, pair.second) == ("uav1", "tower")
    assert pair.min_distance == pytest.approx(abs(offset), abs=1e-6)
    assert pair.time_of_min_distance == pytest.approx(500.0 / SPEED, abs=1e-6)
    assert pair.protected_radius == 10.0
    assert not pair.violated


def test_pair_metrics_obstacle_pair_uses_the_obstacle_radius_not_the_agent_radius() -> None:
    agent = straight_agent("uav1", (0.0, 0.0), (1000.0, 0.0), radius=100.0)
    tower = ObstacleSpec(id="tower", position=(500.0, 40.0), protected_radius=50.0)
    (pair,) = pair_metrics(fly((agent,), (tower,)))
    assert pair.protected_radius == 50.0
    assert pair.violated  # 40 m < 50 m


def two_passing_agents(radius1: float, radius2: float, offset: float = 40.0) -> Trajectory:
    """Two straight-flying agents on opposite courses, passing ``offset`` m apart."""
    return fly(
        (
            straight_agent("uav1", (0.0, 0.0), (1000.0, 0.0), radius=radius1),
            straight_agent("uav2", (1000.0, offset), (0.0, offset), radius=radius2),
        )
    )


def test_pair_metrics_agent_pair_uses_the_larger_protected_radius() -> None:
    # 40 m apart: inside uav2's 50 m, outside uav1's 20 m
    pairs = pair_metrics(two_passing_agents(20.0, 50.0))
    assert len(pairs) == 1
    (pair,) = pairs
    assert pair.protected_radius == 50.0
    assert pair.min_distance == pytest.approx(40.0, abs=1e-6)
    assert pair.time_of_min_distance == pytest.approx(1000.0 / (2 * SPEED), abs=1e-6)
    assert pair.violated
    # the same with the radii swapped between the agents
    (swapped,) = pair_metrics(two_passing_agents(50.0, 20.0))
    assert swapped.protected_radius == 50.0
    assert swapped.violated


def test_pair_metrics_lists_each_agent_pair_once_and_each_obstacle_pair() -> None:
    agents = (
        straight_agent("a", (0.0, 0.0), (1000.0, 0.0)),
        straight_agent("b", (0.0, 300.0), (1000.0, 300.0)),
        straight_agent("c", (0.0, 600.0), (1000.0, 600.0)),
    )
    obstacles = (
        ObstacleSpec(id="t1", position=(500.0, 150.0), protected_radius=10.0),
        ObstacleSpec(id="t2", position=(500.0, 450.0), protected_radius=10.0),
    )
    pairs = pair_metrics(fly(agents, obstacles))
    ids = [(p.first, p.second) for p in pairs]
    assert len(ids) == len(set(ids))
    unordered = {frozenset(pair) for pair in ids}
    assert len(unordered) == len(ids)
    expected = {frozenset(p) for p in [("a", "b"), ("a", "c"), ("b", "c")]}
    expected |= {frozenset((agent, obstacle)) for agent in "abc" for obstacle in ("t1", "t2")}
    assert unordered == expected
    # agent ids come first
    assert all(p.first in {"a", "b", "c"} for p in pairs)
    by_ids = {(p.first, p.second): p for p in pairs}
    assert by_ids[("a", "b")].min_distance == pytest.approx(300.0, abs=1e-6)
    assert by_ids[("a", "c")].min_distance == pytest.approx(600.0, abs=1e-6)
    assert by_ids[("b", "t2")].min_distance == pytest.approx(150.0, abs=1e-6)


@pytest.mark.parametrize(("radius", "violated"), [(39.0, False), (41.0, True)])
def test_pair_metrics_violated_iff_min_distance_below_radius(
    radius: float, violated: bool
) -> None:
    (pair,) = pair_metrics(two_passing_agents(radius, radius))
    assert pair.min_distance == pytest.approx(40.0, abs=1e-6)
    assert pair.violated is violated
    assert pair.violated == (pair.min_distance < pair.protected_radius)


# --- agent_metrics -------------------------------------------------------------------------


def test_agent_metrics_of_straight_flight() -> None:
    goal_radius = 40.0
    trajectory = fly((straight_agent("uav1", (0.0, 0.0), (600.0, 0.0), goal_radius=goal_radius),))
    (agent,) = agent_metrics(trajectory)
    step = SPEED * trajectory.dt
    assert agent.id == "uav1"
    assert agent.reached_goal
    # it enters the goal radius at 560 m / 15 m/s, reported no later than the step's end
    entry = (600.0 - goal_radius) / SPEED
    assert agent.time_to_goal is not None
    assert entry - 1e-9 <= agent.time_to_goal <= entry + trajectory.dt + 1e-9
    # it stops at the sample after it came within the goal radius
    assert 600.0 - goal_radius <= agent.path_length <= 600.0 - goal_radius + step + 1e-9
    assert agent.extra_path_length == pytest.approx(0.0, abs=1e-6)
    assert agent.max_cross_track == pytest.approx(0.0, abs=1e-9)
    assert agent.rms_cross_track == pytest.approx(0.0, abs=1e-9)
    assert agent.max_bank == pytest.approx(0.0, abs=1e-12)
    assert agent.fraction_at_bank_limit == 0.0
    assert agent.bank_reversals_per_min == 0.0
    assert agent.rms_roll_rate == pytest.approx(0.0, abs=1e-12)


def test_time_to_goal_is_interpolated_to_the_goal_radius_crossing() -> None:
    trajectory = fly((straight_agent("uav1", (0.0, 0.0), (600.0, 0.0), goal_radius=40.0),), dt=1.0)
    (agent,) = agent_metrics(trajectory)
    assert agent.time_to_goal == pytest.approx(560.0 / SPEED, abs=1e-6)


def test_agent_metrics_of_a_diagonal_straight_flight_has_no_cross_track() -> None:
    trajectory = fly((straight_agent("uav1", (100.0, -50.0), (500.0, 250.0)),))
    (agent,) = agent_metrics(trajectory)
    assert agent.reached_goal
    assert agent.path_length == pytest.approx(500.0 - 40.0, abs=SPEED * trajectory.dt)
    assert agent.max_cross_track == pytest.approx(0.0, abs=1e-6)
    assert agent.extra_path_length == pytest.approx(0.0, abs=1e-6)


def test_agent_metrics_of_an_unreached_agent() -> None:
    trajectory = fly((straight_agent("uav1", (0.0, 0.0), (1000.0, 0.0)),), duration=5.0)
    (agent,) = agent_metrics(trajectory)
    assert not agent.reached_goal
    assert agent.time_to_goal is None
    assert agent.path_length == pytest.approx(5.0 * SPEED, rel=1e-9)


def test_agent_metrics_sees_the_turn_around_a_tower() -> None:
    # with the default Cauchy law the agent deviates: the figures must move off zero
    agent = avoiding_agent("uav1", (0.0, 0.0), (1000.0, 0.0))
    tower = ObstacleSpec(id="tower", position=(500.0, 5.0), protected_radius=30.0)
    (metrics,) = agent_metrics(fly((agent,), (tower,)))
    assert metrics.max_cross_track > 30.0
    assert metrics.extra_path_length > 1.0
    assert metrics.max_bank > math.radians(1.0)
    assert metrics.rms_cross_track < metrics.max_cross_track


# --- scenario_metrics ----------------------------------------------------------------------


def test_scenario_metrics_totals() -> None:
    agents = (
        # passes tower "near" at 30 m (radius 10): ratio 3
        straight_agent("a", (0.0, 0.0), (1000.0, 0.0), radius=5.0),
        # passes tower "big" at 40 m (radius 50): ratio 0.8, violated
        straight_agent("b", (0.0, 500.0), (1000.0, 500.0), radius=5.0),
    )
    obstacles = (
        ObstacleSpec(id="near", position=(500.0, 30.0), protected_radius=10.0),
        ObstacleSpec(id="big", position=(500.0, 460.0), protected_radius=50.0),
    )
    summary = scenario_metrics(fly(agents, obstacles))
    assert summary.scenario == "hand-built"
    assert summary.method == "none"
    assert summary.all_reached
    assert len(summary.agents) == 2
    assert len(summary.pairs) == 5  # a-b, a-near, a-big, b-near, b-big
    assert summary.violations == sum(p.violated for p in summary.pairs) == 1
    assert summary.min_separation == pytest.approx(30.0, abs=1e-6)
    assert summary.min_separation == min(p.min_distance for p in summary.pairs)
    # the smallest ratio belongs to a different pair than the smallest distance
    assert summary.min_separation_ratio == pytest.approx(0.8, abs=1e-6)
    closest, tightest = summary.min_separation_pair, summary.min_separation_ratio_pair
    assert closest is not None and tightest is not None
    assert (closest.first, closest.second) == ("a", "near")
    assert (tightest.first, tightest.second) == ("b", "big")
    assert closest.min_distance == summary.min_separation
    assert tightest.min_distance / tightest.protected_radius == summary.min_separation_ratio


def test_scenario_metrics_reports_mixed_methods_and_unreached_agents() -> None:
    agents = (
        straight_agent("a", (0.0, 0.0), (1000.0, 0.0)),
        avoiding_agent("b", (0.0, 500.0), (1000.0, 500.0)),
    )
    summary = scenario_metrics(fly(agents, duration=10.0))
    assert summary.method == "mixed"
    assert not summary.all_reached
    assert summary.violations == 0


def test_scenario_metrics_without_pairs_has_infinite_separation() -> None:
    summary = scenario_metrics(fly((straight_agent("solo", (0.0, 0.0), (300.0, 0.0)),)))
    assert summary.pairs == ()
    assert summary.violations == 0
    assert summary.min_separation == math.inf
    assert summary.min_separation_ratio == math.inf
    assert summary.min_separation_pair is None and summary.min_separation_ratio_pair is None


def test_fleet_reversals_count_every_agent_over_its_own_flight_time() -> None:
    agents = (
        avoiding_agent("a", (0.0, 0.0), (1000.0, 0.0)),
        avoiding_agent("b", (1000.0, 30.0), (0.0, 30.0)),
    )
    summary = scenario_metrics(fly(agents, duration=120.0))
    total = sum(agent.bank_reversals for agent in summary.agents)
    minutes = sum(agent.flight_time for agent in summary.agents) / 60.0
    assert total > 0
    assert summary.fleet_reversals_per_min == pytest.approx(total / minutes)
    worst = max(summary.agents, key=lambda agent: agent.bank_reversals_per_min)
    assert summary.worst_agent_reversals_per_min == worst.bank_reversals_per_min
    assert summary.worst_agent_reversals_id == worst.id
    for agent in summary.agents:
        assert agent.bank_reversals_per_min == pytest.approx(
            agent.bank_reversals / (agent.flight_time / 60.0)
        )
        assert summary.worst_agent_reversals_per_min >= agent.bank_reversals_per_min
    assert min(a.bank_reversals_per_min for a in summary.agents) <= (
        summary.fleet_reversals_per_min
    )


# --- metrics_to_dict -----------------------------------------------------------------------


def test_metrics_to_dict_is_strict_json_even_for_an_unreached_agent_without_pairs() -> None:
    summary = scenario_metrics(
        fly((straight_agent("solo", (0.0, 0.0), (1000.0, 0.0)),), duration=5.0)
    )
    data = metrics_to_dict(summary)
    text = json.dumps(data, allow_nan=False)
    back = json.loads(text)
    assert back["all_reached"] is False
    assert back["agents"][0]["reached_goal"] is False
    assert back["agents"][0]["time_to_goal_s"] is None
    for key in (
        "min_separation_m",
        "min_separation_ids",
        "min_separation_ratio",
        "min_separation_ratio_ids",
    ):
        assert back[key] is None, key
    assert back["worst_agent_bank_reversals_id"] == "solo"
    assert back["pairs"] == []


def test_metrics_to_dict_uses_file_units() -> None:
    agent = avoiding_agent("uav1", (0.0, 0.0), (1000.0, 0.0))
    tower = ObstacleSpec(id="tower", position=(500.0, 5.0), protected_radius=30.0)
    summary = scenario_metrics(fly((agent,), (tower,)))
    data = json.loads(json.dumps(metrics_to_dict(summary), allow_nan=False))
    (agent_data,) = data["agents"]
    assert agent_data["max_bank_deg"] == pytest.approx(
        math.degrees(summary.agents[0].max_bank), abs=1e-5
    )
    assert agent_data["rms_roll_rate_deg_s"] == pytest.approx(
        math.degrees(summary.agents[0].rms_roll_rate), abs=1e-5
    )
    (pair_data,) = data["pairs"]
    assert pair_data["ids"] == ["uav1", "tower"]
    assert pair_data["min_distance_m"] == pytest.approx(summary.pairs[0].min_distance, abs=1e-5)
    assert data["violations"] == summary.violations
    assert data["method"] == "cauchy"


# --- write_trajectory ----------------------------------------------------------------------


def test_write_trajectory_csv_round_trip(tmp_path: Path) -> None:
    agents = (
        straight_agent("uav1", (0.0, 0.0), (300.0, 0.0)),
        straight_agent("uav2", (0.0, 400.0), (600.0, 400.0)),
    )
    intruder = ObstacleSpec(
        id="intruder", position=(200.0, 200.0), velocity=(0.0, -5.0), protected_radius=10.0
    )
    trajectory = fly(agents, (intruder,))
    path = write_trajectory(trajectory, tmp_path / "sub" / "t.csv")
    assert path == tmp_path / "sub" / "t.csv"
    header, rows = read_csv(path)
    assert header == list(TRAJECTORY_COLUMNS)
    assert all(None not in row for row in rows)  # no row has more fields than the header

    by_id: dict[str, list[dict[str, str]]] = {}
    for row in rows:
        by_id.setdefault(row["id"], []).append(row)
    assert list(by_id) == ["uav1", "uav2", "intruder"]
    assert {row["kind"] for row in by_id["uav1"] + by_id["uav2"]} == {"agent"}
    assert {row["kind"] for row in by_id["intruder"]} == {"obstacle"}

    samples = trajectory.time.size
    # uav1 arrives first: its rows stop at the sample where it arrived; uav2 flies to the end
    first_stop = int(np.flatnonzero(trajectory.active[:, 0])[-1]) + 1
    assert first_stop < samples - 1
    assert len(by_id["uav1"]) == first_stop + 1
    assert len(by_id["uav2"]) == samples
    assert len(by_id["intruder"]) == samples
    assert by_id["uav1"][-1]["active"] == "false"
    assert {row["active"] for row in by_id["uav1"][:-1]} == {"true"}

    numeric = [c for c in TRAJECTORY_COLUMNS if c not in ("id", "kind", "active")]
    for row in by_id["uav1"] + by_id["uav2"]:
        assert all(math.isfinite(float(row[column])) for column in numeric)
    for row in by_id["intruder"]:
        assert row["bank_deg"] == row["bank_command_deg"] == row["roll_rate_deg_s"] == ""
        assert math.isfinite(float(row["x_m"]))
        assert float(row["course_deg"]) == pytest.approx(-90.0)

    x_back = np.array([float(row["x_m"]) for row in by_id["uav2"]])
    np.testing.assert_allclose(x_back, trajectory.position[:, 1, 0], rtol=1e-10, atol=1e-9)
    t_back = np.array([float(row["time_s"]) for row in by_id["intruder"]])
    np.testing.assert_allclose(t_back, trajectory.time, atol=1e-9)
    y_back = np.array([float(row["y_m"]) for row in by_id["intruder"]])
    np.testing.assert_allclose(y_back, trajectory.obstacle_position[:, 0, 1], atol=1e-9)


def test_write_trajectory_rejects_an_unknown_format_and_writes_nothing(tmp_path: Path) -> None:
    trajectory = fly((straight_agent("uav1", (0.0, 0.0), (300.0, 0.0)),))
    with pytest.raises(ValueError, match="file_format"):
        write_trajectory(trajectory, tmp_path / "t.xlsx", file_format="xlsx")
    assert list(tmp_path.iterdir()) == []


def test_write_trajectory_replaces_an_existing_file(tmp_path: Path) -> None:
    target = tmp_path / "t.csv"
    target.write_text("old\n", encoding="utf-8")
    write_trajectory(fly((straight_agent("uav1", (0.0, 0.0), (300.0, 0.0)),)), target)
    assert target.read_text(encoding="utf-8").startswith("time_s,id,kind,")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["t.csv"]


def test_atomic_path_failing_writer_leaves_target_and_no_temporary_files(tmp_path: Path) -> None:
    target = tmp_path / "summary.json"
    target.write_text("precious\n", encoding="utf-8")
    seen: list[Path] = []
    with pytest.raises(RuntimeError, match="disk on fire"), atomic_path(target) as temporary:
        seen.append(temporary)
        assert temporary.parent == target.parent
        assert temporary != target
        temporary.write_text("half a fi", encoding="utf-8")
        raise RuntimeError("disk on fire")
    assert target.read_text(encoding="utf-8") == "precious\n"
    assert not seen[0].exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["summary.json"]


def test_atomic_path_failing_writer_without_target_leaves_nothing(tmp_path: Path) -> None:
    target = tmp_path / "new" / "data.csv"
    with pytest.raises(OSError), atomic_path(target):
        raise OSError("no space left")
    assert not target.exists()
    assert list(target.parent.iterdir()) == []


def test_atomic_path_success_moves_into_place_with_umask_permissions(tmp_path: Path) -> None:
    target = tmp_path / "out.txt"
    old_mask = os.umask(0o022)
    try:
        written = write_text_atomic(target, "hello\n")
    finally:
        os.umask(old_mask)
    assert written == target
    assert target.read_text(encoding="utf-8") == "hello\n"
    assert target.stat().st_mode & 0o777 == 0o644
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.txt"]


@pytest.mark.parametrize("body_id", ["uav,1", '"uav1"'])
def test_write_trajectory_csv_quotes_ids_that_need_it(tmp_path: Path, body_id: str) -> None:
    trajectory = fly((straight_agent(body_id, (0.0, 0.0), (300.0, 0.0)),))
    header, rows = read_csv(write_trajectory(trajectory, tmp_path / "t.csv"))
    assert header == list(TRAJECTORY_COLUMNS)
    assert {row["id"] for row in rows} == {body_id}
    assert all(None not in row for row in rows)
