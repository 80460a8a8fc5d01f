"""Recorded tracks: intruders that replay a time-sampled path, on the numpy engine."""

from __future__ import annotations

import numpy as np
import pytest

from wingfield.sim import AgentSpec, EngineError, ObstacleSpec, Scenario, World, simulate
from wingfield.sim.simulate import choose_engine
from wingfield.sim.track import RecordedTrack
from wingfield.validation import FieldError


def _turning_track() -> RecordedTrack:
    # south at 10 m/s for 20 s, then east at 10 m/s (a right-angle turn at (400, 300))
    return RecordedTrack(
        time=np.array([0.0, 20.0, 60.0]),
        position=np.array([[400.0, 500.0], [400.0, 300.0], [800.0, 300.0]]),
        start_velocity=(0.0, -10.0),
        end_velocity=(10.0, 0.0),
    )


def _scenario(track: RecordedTrack | None, *, method: str = "cauchy") -> Scenario:
    agent = AgentSpec(id="own", start=(0.0, 0.0), goal=(900.0, 0.0))
    agent = agent.with_guidance({"method": method})
    if track is None:
        obstacle = ObstacleSpec(
            id="intruder", position=(400.0, 270.0), velocity=(0.0, -10.0), protected_radius=30.0
        )
    else:
        start = track.position_at(0.0)
        velocity = track.velocity_at(0.0)
        obstacle = ObstacleSpec(
            id="intruder",
            position=(float(start[0]), float(start[1])),
            velocity=(float(velocity[0]), float(velocity[1])),
            protected_radius=30.0,
            track=track,
        )
    return Scenario(name="t", duration=40.0, agents=(agent,), obstacles=(obstacle,), dt=0.1)


def test_recorded_track_passes_through_its_samples_and_moves_straight_between() -> None:
    track = _turning_track()
    np.testing.assert_array_equal(track.position_at(track.time), track.position)
    # halfway between two samples lies halfway between their positions
    middle = 0.5 * (track.time[1:] + track.time[:-1])
    np.testing.assert_allclose(
        track.position_at(middle), 0.5 * (track.position[1:] + track.position[:-1])
    )
    # the velocity of a segment carries the body from one sample to the next
    steps = np.diff(track.time)[:, None] * track.velocity_at(track.time[:-1])
    np.testing.assert_allclose(track.position[:-1] + steps, track.position[1:])


def test_recorded_track_refuses_times_that_do_not_increase() -> None:
    with pytest.raises(ValueError, match="increase"):
        RecordedTrack(
            time=np.array([0.0, 2.0, 1.0]),
            position=np.zeros((3, 2)),
            start_velocity=(0.0, 0.0),
            end_velocity=(0.0, 0.0),
        )


def test_obstacle_position_must_be_its_tracks_at_time_zero() -> None:
    with pytest.raises(FieldError, match="position"):
        ObstacleSpec(
            id="x",
            position=(0.0, 0.0),
            velocity=(0.0, -10.0),
            protected_radius=30.0,
            track=_turning_track(),
        )


def test_simulate_replays_a_turning_track_not_its_first_velocity() -> None:
    track = _turning_track()
    trajectory = simulate(_scenario(track), engine="numpy")
    expected = track.position_at(trajectory.time)
    np.testing.assert_allclose(trajectory.obstacle_position[:, 0], expected, atol=1e-9)
    # after the turn it is far from where its first velocity would have taken it
    late = trajectory.time > 30.0
    straight = np.array([400.0, 500.0]) + np.multiply.outer(trajectory.time[late], [0.0, -10.0])
    assert np.min(np.hypot(*(trajectory.obstacle_position[late, 0] - straight).T)) > 100.0
    # and the bodies' velocities (what the well-clear figures use) turn with it
    velocity = trajectory.body_velocity[:, 1]
    np.testing.assert_allclose(velocity[trajectory.time < 19.9], [[0.0, -10.0]] * 199)
    np.testing.assert_allclose(velocity[late], np.tile([10.0, 0.0], (int(late.sum()), 1)))


def test_straight_recorded_track_flies_as_the_constant_velocity_obstacle() -> None:
    straight = RecordedTrack(
        time=np.array([0.0, 50.0]),
        position=np.array([[400.0, 270.0], [400.0, -230.0]]),
        start_velocity=(0.0, -10.0),
        end_velocity=(0.0, -10.0),
    )
    replayed = simulate(_scenario(straight), engine="numpy")
    constant = simulate(_scenario(None), engine="numpy")
    assert replayed.time.size == constant.time.size
    np.testing.assert_allclose(replayed.position, constant.position, atol=1e-6)
    # on a collision course: the law did something, the unmitigated flight is elsewhere
    plain = simulate(_scenario(straight, method="none"), engine="numpy")
    assert np.max(np.abs(plain.position[: replayed.time.size] - replayed.position)) > 1.0


def test_compiled_engine_refuses_recorded_tracks_and_auto_flies_numpy() -> None:
    scenario = _scenario(_turning_track())
    world = World.from_scenario(scenario)
    assert choose_engine("auto", world) == "numpy"
    with pytest.raises(EngineError, match="recorded tracks"):
        simulate(scenario, engine="compiled")


def test_stacked_and_selected_worlds_keep_each_runs_obstacle_path() -> None:
    tracked = World.from_scenario(_scenario(_turning_track()))
    constant = World.from_scenario(_scenario(None))
    both = World.stack([tracked, constant])
    for step in (0, 150, 399, 500):
        np.testing.assert_allclose(
            both.obstacle_position(step)[0], tracked.obstacle_position(step)[0], atol=1e-9
        )
        np.testing.assert_allclose(
            both.obstacle_position(step)[1], constant.obstacle_position(step)[0], atol=1e-9
        )
        np.testing.assert_allclose(
            both.select(np.array([1])).obstacle_velocity_at(step)[0],
            constant.obstacle_velocity[0],
        )
