"""Tests of the figures in wingfield.viz: what they draw, not how it looks."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from wingfield.guidance import build_law
from wingfield.metrics import scenario_metrics
from wingfield.sim import AgentSpec, ObstacleSpec, Scenario, Trajectory, simulate
from wingfield.viz import plot_field, plot_roll, plot_trajectories, save_figure

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def _last_flown(trajectory: Trajectory, index: int) -> int:
    flying = np.flatnonzero(trajectory.active[:, index])
    return min(int(flying[-1]) + 1, trajectory.time.size - 1)


@pytest.fixture(scope="module")
def crossing() -> Trajectory:
    """Two agents, a building and an intruder crossing their path; nobody is hit."""
    scenario = Scenario(
        name="crossing",
        duration=60.0,
        agents=(
            AgentSpec(
                id="east",
                start=(0.0, 0.0),
                goal=(600.0, 0.0),
                airspeed=15.0,
                protected_radius=20.0,
            ),
            AgentSpec(
                id="north",
                start=(300.0, -400.0),
                goal=(300.0, -100.0),
                airspeed=15.0,
                protected_radius=20.0,
            ),
        ),
        obstacles=(
            ObstacleSpec(id="building", position=(150.0, 60.0), protected_radius=25.0),
            ObstacleSpec(
                id="intruder",
                position=(450.0, 250.0),
                velocity=(0.0, -10.0),
                protected_radius=20.0,
            ),
        ),
    )
    return simulate(scenario)


@pytest.fixture(scope="module")
def unmitigated() -> Trajectory:
    """An agent that ignores everything flies straight through a building."""
    scenario = Scenario(
        name="unmitigated",
        duration=60.0,
        agents=(
            AgentSpec(
                id="blind",
                start=(0.0, 0.0),
                goal=(600.0, 0.0),
                airspeed=15.0,
                protected_radius=20.0,
                guidance=build_law("none"),
            ),
        ),
        obstacles=(ObstacleSpec(id="tower", position=(300.0, 5.0), protected_radius=30.0),),
    )
    return simulate(scenario)


def _obstacle_circles(figure: object) -> dict[str, object]:
    (ax,) = figure.axes  # type: ignore[attr-defined]
    return {
        patch.get_gid().removeprefix("obstacle:"): patch
        for patch in ax.patches
        if (patch.get_gid() or "").startswith("obstacle:")
    }


def _violation_markers(figure: object) -> list[object]:
    (ax,) = figure.axes  # type: ignore[attr-defined]
    return [line for line in ax.get_lines() if line.get_gid() == "violation"]


# ------------------------------------------------------------------ trajectory map


def test_plot_trajectories_draws_each_agent_path_up_to_arrival(crossing: Trajectory) -> None:
    figure = plot_trajectories(crossing)
    assert len(figure.axes) == 1
    (ax,) = figure.axes
    lines = ax.get_lines()
    for index in range(crossing.n_agents):
        path = crossing.position[: _last_flown(crossing, index) + 1, index]
        assert any(
            line.get_xydata().shape == path.shape and np.allclose(line.get_xydata(), path)
            for line in lines
        ), f"no line equals the path of agent {index}"
    assert ax.get_aspect() == 1.0
    assert "[m]" in ax.get_xlabel() and "[m]" in ax.get_ylabel()


def test_plot_trajectories_draws_desired_path_and_goal_circle(crossing: Trajectory) -> None:
    (ax,) = plot_trajectories(crossing).axes
    for agent in crossing.scenario.agents:
        straight = np.array([agent.start, agent.goal])
        assert any(
            np.allclose(line.get_xydata(), straight) and line.get_linestyle() == "--"
            for line in ax.get_lines()
            if line.get_xydata().shape == straight.shape
        )
        (goal,) = [p for p in ax.patches if p.get_gid() == f"goal:{agent.id}"]
        assert np.allclose(goal.center, agent.goal)
        assert goal.radius == pytest.approx(agent.resolved_goal_radius())


def test_plot_trajectories_draws_one_true_scale_circle_per_obstacle(
    crossing: Trajectory,
) -> None:
    metrics = scenario_metrics(crossing)
    circles = _obstacle_circles(plot_trajectories(crossing, metrics=metrics))
    assert sorted(circles) == sorted(o.id for o in crossing.scenario.obstacles)
    building = crossing.scenario.obstacles[0]
    assert np.allclose(circles["building"].center, building.position)
    assert circles["building"].radius == pytest.approx(building.protected_radius)
    # the moving obstacle's circle is where it was at its closest approach to any agent
    intruder = crossing.scenario.obstacles[1]
    closest = min(
        (pair for pair in metrics.pairs if pair.second == "intruder"),
        key=lambda pair: pair.min_distance,
    )
    expected = np.add(
        intruder.position, np.multiply(intruder.velocity, closest.time_of_min_distance)
    )
    assert np.allclose(circles["intruder"].center, expected)
    assert circles["intruder"].radius == pytest.approx(intruder.protected_radius)


def test_plot_trajectories_without_metrics_places_circles_the_same(crossing: Trajectory) -> None:
    given = _obstacle_circles(plot_trajectories(crossing, metrics=scenario_metrics(crossing)))
    computed = _obstacle_circles(plot_trajectories(crossing))
    for name, circle in given.items():
        assert np.allclose(circle.center, computed[name].center)


def test_plot_trajectories_draws_moving_obstacle_track_dashed(crossing: Trajectory) -> None:
    (ax,) = plot_trajectories(crossing).axes
    track = crossing.obstacle_position[:, 1]
    assert any(
        np.allclose(line.get_xydata(), track) and line.get_linestyle() == "--"
        for line in ax.get_lines()
        if line.get_xydata().shape == track.shape
    )


def test_plot_trajectories_marks_no_violation_when_separation_is_kept(
    crossing: Trajectory,
) -> None:
    metrics = scenario_metrics(crossing)
    assert metrics.violations == 0  # precondition: the Cauchy field keeps everyone clear
    assert _violation_markers(plot_trajectories(crossing, metrics=metrics)) == []


def test_plot_trajectories_marks_each_violated_pair(unmitigated: Trajectory) -> None:
    metrics = scenario_metrics(unmitigated)
    violated = [pair for pair in metrics.pairs if pair.violated]
    assert len(violated) == 1
    (marker,) = _violation_markers(plot_trajectories(unmitigated, metrics=metrics))
    points = marker.get_xydata()
    assert points.shape == (1, 2)
    assert marker.get_marker() == "X"
    # at the agent's position at the closest approach: within b of the tower
    tower = unmitigated.scenario.obstacles[0]
    assert math.dist(points[0], tower.position) == pytest.approx(
        violated[0].min_distance, abs=1e-6
    )
    assert math.dist(points[0], tower.position) < tower.protected_radius


def test_plot_trajectories_uses_the_given_title(unmitigated: Trajectory) -> None:
    (ax,) = plot_trajectories(unmitigated, title="through the tower").axes
    assert ax.get_title().startswith("through the tower")
    (ax,) = plot_trajectories(unmitigated).axes
    assert ax.get_title().startswith("unmitigated")


def test_plot_trajectories_dense_traffic_is_unlabelled_and_complete() -> None:
    rng = np.random.default_rng(7)
    obstacles = tuple(
        ObstacleSpec(
            id=f"traffic-{k}",
            position=tuple(rng.uniform(-400.0, 400.0, 2)),
            velocity=tuple(rng.uniform(-10.0, 10.0, 2)),
            protected_radius=10.0,
        )
        for k in range(40)
    )
    scenario = Scenario(
        name="dense",
        duration=20.0,
        agents=(
            AgentSpec(
                id="uav",
                start=(-300.0, 0.0),
                goal=(300.0, 0.0),
                airspeed=15.0,
                protected_radius=10.0,
            ),
        ),
        obstacles=obstacles,
    )
    figure = plot_trajectories(simulate(scenario))
    (ax,) = figure.axes
    assert len(_obstacle_circles(figure)) == len(obstacles)
    assert not any(text.get_text().startswith("traffic-") for text in ax.texts)
    labels = [text.get_text() for legend in figure.legends for text in legend.get_texts()]
    assert not any("traffic-" in label for label in labels)


# ---------------------------------------------------------------------- roll plot


def test_plot_roll_y_data_is_bank_in_degrees_while_flying(crossing: Trajectory) -> None:
    figure = plot_roll(crossing)
    assert len(figure.axes) == 1
    (ax,) = figure.axes
    lines = {line.get_gid(): line for line in ax.get_lines()}
    for index, agent in enumerate(crossing.scenario.agents):
        last = _last_flown(crossing, index)
        bank = lines[f"bank:{agent.id}"]
        assert np.allclose(bank.get_xdata(), crossing.time[: last + 1])
        assert np.allclose(bank.get_ydata(), np.degrees(crossing.bank[: last + 1, index]))
        command = lines[f"bank_command:{agent.id}"]
        assert np.allclose(
            command.get_ydata(), np.degrees(crossing.bank_command[: last + 1, index])
        )
        assert command.get_linestyle() == "--"
        assert command.get_color() == bank.get_color()
    assert "[s]" in ax.get_xlabel() and "[deg]" in ax.get_ylabel()


def test_plot_roll_draws_the_bank_limits(crossing: Trajectory) -> None:
    (ax,) = plot_roll(crossing).axes
    limits = sorted(
        float(line.get_ydata()[0]) for line in ax.get_lines() if line.get_gid() == "bank_limit"
    )
    limit = math.degrees(crossing.scenario.agents[0].vehicle.max_bank)
    assert limits == pytest.approx([-limit, limit])


def test_plot_roll_draws_the_bank_limits_of_each_distinct_vehicle() -> None:
    default = AgentSpec(id="default", start=(0.0, 0.0), goal=(300.0, 0.0))
    gentle = AgentSpec(id="gentle", start=(0.0, 500.0), goal=(300.0, 500.0)).with_guidance(
        {"max_bank": 0.5}
    )
    scenario = Scenario(name="two vehicles", duration=2.0, agents=(default, gentle))
    (ax,) = plot_roll(simulate(scenario)).axes
    limits = sorted(
        float(line.get_ydata()[0]) for line in ax.get_lines() if line.get_gid() == "bank_limit"
    )
    wide, narrow = math.degrees(default.vehicle.max_bank), math.degrees(0.5)
    assert wide > narrow
    assert limits == pytest.approx([-wide, -narrow, narrow, wide])


# ------------------------------------------------------------------------- field


def test_plot_field_has_a_surface_and_a_map() -> None:
    figure = plot_field(60.0, 30.0, theta=math.radians(30.0), resolution=41)
    assert len(figure.axes) == 2
    assert sorted(ax.name for ax in figure.axes) == ["3d", "rectilinear"]
    (surface_ax,) = [ax for ax in figure.axes if ax.name == "3d"]
    assert surface_ax.collections, "no surface drawn"
    assert "a = 60" in figure.get_suptitle() and "30\u00b0" in figure.get_suptitle()


def test_plot_field_map_has_arrows_the_ellipse_and_the_obstacle() -> None:
    a, b, theta = 60.0, 30.0, math.radians(30.0)
    figure = plot_field(a, b, theta=theta, resolution=41)
    (map_ax,) = [ax for ax in figure.axes if ax.name != "3d"]
    from matplotlib.quiver import Quiver

    (arrows,) = [c for c in map_ax.collections if isinstance(c, Quiver)]
    assert arrows.N == 21 * 21
    # unit arrows pointing away from the obstacle for the gradient form
    directions = np.column_stack((arrows.U, arrows.V))
    lengths = np.hypot(directions[:, 0], directions[:, 1])
    assert np.allclose(lengths[lengths > 0], 1.0)
    assert np.all(np.sum(directions * arrows.XY, axis=1) >= -1e-9)
    # the ellipse (X/a)^2 + (Y/b)^2 = 1 in the frame at theta
    ellipse = max(map_ax.get_lines(), key=lambda line: len(line.get_xdata()))
    x, y = ellipse.get_xdata(), ellipse.get_ydata()
    along = x * math.cos(theta) + y * math.sin(theta)
    across = x * math.sin(theta) - y * math.cos(theta)
    assert np.allclose((along / a) ** 2 + (across / b) ** 2, 1.0)
    assert any(np.allclose(line.get_xydata(), [[0.0, 0.0]]) for line in map_ax.get_lines()), (
        "obstacle not marked"
    )
    assert map_ax.get_xlim() == pytest.approx((-3 * a, 3 * a))


def test_plot_field_paper_form_and_extent() -> None:
    figure = plot_field(60.0, 30.0, form="paper", extent=100.0, resolution=21)
    (map_ax,) = [ax for ax in figure.axes if ax.name != "3d"]
    assert map_ax.get_xlim() == pytest.approx((-100.0, 100.0))


@pytest.mark.parametrize(
    "kwargs",
    [
        {"a": 0.0, "b": 30.0},
        {"a": 60.0, "b": -1.0},
        {"a": 60.0, "b": 30.0, "form": "other"},
        {"a": 60.0, "b": 30.0, "resolution": 2},
        {"a": 60.0, "b": 30.0, "extent": 0.0},
    ],
)
def test_plot_field_rejects_bad_input(kwargs: dict[str, object]) -> None:
    with pytest.raises(ValueError):
        plot_field(**kwargs)  # type: ignore[arg-type]


# --------------------------------------------------------------------------- saving


def test_save_figure_writes_a_png_atomically(tmp_path: Path, unmitigated: Trajectory) -> None:
    target = tmp_path / "deep" / "folder" / "map.png"
    written = save_figure(plot_trajectories(unmitigated), target)
    assert written == target
    data = target.read_bytes()
    assert data.startswith(PNG_SIGNATURE)
    assert len(data) > 1000
    assert sorted(p.name for p in target.parent.iterdir()) == ["map.png"]


def test_save_figure_replaces_an_existing_file(tmp_path: Path, unmitigated: Trajectory) -> None:
    target = tmp_path / "roll.png"
    target.write_bytes(b"old")
    save_figure(plot_roll(unmitigated), target)
    assert target.read_bytes().startswith(PNG_SIGNATURE)
    assert [p.name for p in tmp_path.iterdir()] == ["roll.png"]


def test_save_figure_format_follows_the_suffix(tmp_path: Path) -> None:
    target = save_figure(plot_field(60.0, 30.0, resolution=21), tmp_path / "field.svg")
    assert b"<svg" in target.read_bytes()[:2000]


def test_save_figure_rejects_an_unknown_suffix(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="cannot save"):
        save_figure(plot_field(60.0, 30.0, resolution=21), tmp_path / "field.nope")
    assert list(tmp_path.iterdir()) == []


def test_import_viz_does_not_import_matplotlib() -> None:
    result = subprocess.run(
        [sys.executable, "-c", "import wingfield.viz, sys; print('matplotlib' in sys.modules)"],
        capture_output=True,
        text=True,
        check=True,
    )
    assert result.stdout.strip() == "False"
