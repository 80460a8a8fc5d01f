"""Gain sensitivity grid (reports.sensitivity) and its figure (viz.sensitivity_plot)."""

from __future__ import annotations

import math
import subprocess
import sys
from types import SimpleNamespace

import numpy as np
import pytest

from wingfield.guidance import build_law
from wingfield.reports.sensitivity import (
    DEFAULT_ENCOUNTERS,
    PAPER_K_REP0,
    PAPER_PROTECTED_RADIUS,
    CrossingEncounter,
    SensitivityResult,
    sensitivity_grid,
)
from wingfield.sim import simulate

#: Two true collision courses of the default family.
COLLISION_COURSES = tuple(e for e in DEFAULT_ENCOUNTERS if e.miss_fraction == 0.0)[:2]
#: Practically no repulsion, and the paper's gain.
K_VALUES = (0.01, PAPER_K_REP0)
RADII = (20.0, PAPER_PROTECTED_RADIUS)


@pytest.fixture(scope="module")
def small_grid() -> SensitivityResult:
    return sensitivity_grid(K_VALUES, RADII, encounters=COLLISION_COURSES)


def test_default_family_spans_head_on_to_oblique_with_collision_courses_and_offsets() -> None:
    angles = np.degrees([abs(e.crossing_angle) for e in DEFAULT_ENCOUNTERS])
    assert angles.max() == pytest.approx(180.0)
    assert angles.min() < 90.0
    assert {e.miss_fraction == 0.0 for e in DEFAULT_ENCOUNTERS} == {True, False}
    assert all(e.intruder_speed <= e.uav_speed for e in DEFAULT_ENCOUNTERS)
    assert all(30.0 <= e.time_to_closest_approach <= 40.0 for e in DEFAULT_ENCOUNTERS)
    assert len(COLLISION_COURSES) == 2


@pytest.mark.parametrize("encounter", DEFAULT_ENCOUNTERS, ids=lambda e: e.name)
def test_encounter_straight_tracks_meet_at_the_stated_time_and_miss(
    encounter: CrossingEncounter,
) -> None:
    radius = 25.0
    scenario = encounter.scenario(radius)
    (uav,), (intruder,) = scenario.agents, scenario.obstacles
    uav_velocity = np.array([encounter.uav_speed, 0.0])
    relative_start = np.asarray(uav.start) - np.asarray(intruder.position)
    relative_velocity = uav_velocity - np.asarray(intruder.velocity)
    when = -relative_start @ relative_velocity / (relative_velocity @ relative_velocity)
    closest = relative_start + when * relative_velocity
    assert when == pytest.approx(encounter.time_to_closest_approach)
    assert np.hypot(*closest) == pytest.approx(abs(encounter.miss_fraction) * radius, abs=1e-9)
    if encounter.miss_fraction != 0.0:
        # positive: the UAV lies left of its relative track, the intruder on its right
        side = relative_velocity[0] * closest[1] - relative_velocity[1] * closest[0]
        assert np.sign(side) == np.sign(encounter.miss_fraction)
    assert intruder.protected_radius == uav.protected_radius == radius
    assert scenario.duration > encounter.goal_distance() / encounter.uav_speed


#: A true collision course and a nominal miss of half b.
UNMITIGATED_FAMILY = (DEFAULT_ENCOUNTERS[0], DEFAULT_ENCOUNTERS[1])


def _assert_passes_at_the_nominal_miss_distance(result: SensitivityResult) -> None:
    expected = [abs(e.miss_fraction) for e in UNMITIGATED_FAMILY]
    # within the distance the two close in one step, over b
    assert result.separation_ratio[0, 0] == pytest.approx(expected, abs=0.05)
    assert result.reached.all()
    assert not result.succeeded.any()


def test_grid_with_zero_gain_flies_straight_past_at_the_nominal_miss_distance() -> None:
    # k_rep0 = 0 is the Cauchy law without repulsion: an unmitigated flight
    result = sensitivity_grid([0.0], [30.0], encounters=UNMITIGATED_FAMILY)
    _assert_passes_at_the_nominal_miss_distance(result)


@pytest.mark.parametrize("method", ["none", "khatib"])
def test_grid_refuses_a_law_without_the_gain_it_varies(method: str) -> None:
    with pytest.raises(ValueError, match=f"varies k_rep0, which the law '{method}' does not have"):
        sensitivity_grid([PAPER_K_REP0], [30.0], guidance=build_law(method))


def test_small_grid_shapes_and_ranges(small_grid: SensitivityResult) -> None:
    shape = (len(K_VALUES), len(RADII))
    for summary in (
        small_grid.success_rate,
        small_grid.reach_rate,
        small_grid.min_separation_ratio,
        small_grid.mean_extra_path_length,
        small_grid.max_extra_path_length,
    ):
        assert summary.shape == shape
        assert np.all(np.isfinite(summary))
    for per_encounter in (
        small_grid.reached,
        small_grid.separation_ratio,
        small_grid.extra_path_length,
    ):
        assert per_encounter.shape == (*shape, len(COLLISION_COURSES))
    assert np.all((small_grid.success_rate >= 0.0) & (small_grid.success_rate <= 1.0))
    assert np.all(small_grid.separation_ratio >= 0.0)
    assert np.all(small_grid.extra_path_length >= -1e-6)
    assert np.all(small_grid.max_extra_path_length >= small_grid.mean_extra_path_length)
    with pytest.raises(ValueError):
        small_grid.separation_ratio[0, 0, 0] = 9.0


def test_practically_no_repulsion_fails_collision_courses_where_the_default_succeeds(
    small_grid: SensitivityResult,
) -> None:
    tiny, default = 0, 1
    assert small_grid.k_rep0_values[tiny] < 0.1
    # straight through: well inside b on every collision course
    assert np.all(small_grid.separation_ratio[tiny] < 0.5)
    assert not small_grid.succeeded[tiny].any()
    assert np.all(small_grid.success_rate[tiny] == 0.0)
    assert small_grid.succeeded[default].all()
    assert np.all(small_grid.min_separation_ratio[default] >= 1.0)
    # avoiding costs path
    assert np.all(
        small_grid.mean_extra_path_length[default] > small_grid.mean_extra_path_length[tiny]
    )


def test_parallel_workers_give_the_serial_result(small_grid: SensitivityResult) -> None:
    # the first column only: two cells, one per worker
    parallel = sensitivity_grid(K_VALUES, RADII[:1], encounters=COLLISION_COURSES, workers=2)
    assert np.array_equal(parallel.k_rep0_values, small_grid.k_rep0_values)
    assert np.array_equal(parallel.radius_values, small_grid.radius_values[:1])
    for name in ("reached", "separation_ratio", "extra_path_length"):
        assert np.array_equal(getattr(parallel, name), getattr(small_grid, name)[:, :1]), name
    assert parallel.encounters == small_grid.encounters


def test_cell_matches_a_direct_simulation(small_grid: SensitivityResult) -> None:
    encounter = COLLISION_COURSES[1]
    scenario = encounter.scenario(RADII[0], build_law("cauchy", {"k_rep0": K_VALUES[1]}))
    trajectory = simulate(scenario)
    assert bool(trajectory.reached[0]) == bool(small_grid.reached[1, 0, 1])
    distance = np.hypot(*(trajectory.position[:, 0] - trajectory.obstacle_position[:, 0]).T)
    # the grid measures within steps, so never more than at the samples
    assert small_grid.separation_ratio[1, 0, 1] <= distance.min() / RADII[0] + 1e-12
    assert small_grid.separation_ratio[1, 0, 1] == pytest.approx(
        distance.min() / RADII[0], rel=0.02
    )


def test_records_follow_the_arrays(small_grid: SensitivityResult) -> None:
    records = small_grid.to_records()
    assert len(records) == len(K_VALUES) * len(RADII)
    assert [(r["k_rep0"], r["protected_radius"]) for r in records] == [
        (k, b) for k in K_VALUES for b in RADII
    ]
    last = records[-1]
    assert last["success_rate"] == small_grid.success_rate[-1, -1]
    assert last["min_separation_ratio"] == small_grid.min_separation_ratio[-1, -1]
    assert last["mean_extra_path_length"] == small_grid.mean_extra_path_length[-1, -1]
    assert set(last) == {
        "k_rep0",
        "protected_radius",
        "success_rate",
        "reach_rate",
        "min_separation_ratio",
        "mean_extra_path_length",
        "max_extra_path_length",
    }


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        ({"k_rep0_values": []}, "k_rep0_values must be a non-empty"),
        ({"k_rep0_values": [30.0, -1.0]}, "k_rep0_values must be finite and non-negative"),
        ({"radius_values": [30.0, math.nan]}, "radius_values must be finite and positive"),
        ({"radius_values": [0.0]}, "radius_values must be finite and positive"),
        ({"radius_values": "wide"}, "radius_values must be a sequence of numbers"),
        ({"encounters": ()}, "encounters must hold at least one"),
        ({"workers": 0}, "workers must be a positive integer"),
        ({"dt": math.inf}, "dt must be finite and positive"),
    ],
)
def test_bad_grid_arguments_are_rejected(arguments: dict[str, object], message: str) -> None:
    with pytest.raises(ValueError, match=message):
        sensitivity_grid(**arguments)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("fields", "message"),
    [
        ({"crossing_angle": 0.0, "intruder_speed": 15.0}, "never closes"),
        ({"crossing_angle": 4.0, "intruder_speed": 10.0}, "crossing_angle must lie"),
        ({"crossing_angle": 1.0, "intruder_speed": 0.0}, "intruder_speed must be finite"),
        (
            {"crossing_angle": 1.0, "intruder_speed": 10.0, "miss_fraction": math.inf},
            "miss_fraction must be finite",
        ),
    ],
)
def test_bad_encounters_are_rejected(fields: dict[str, float], message: str) -> None:
    with pytest.raises(ValueError, match=message):
        CrossingEncounter(name="bad", **fields)


def test_overtaking_encounter_is_accepted_and_finite() -> None:
    overtaking = CrossingEncounter(name="overtaking", crossing_angle=0.0, intruder_speed=10.0)
    scenario = overtaking.scenario(30.0)
    assert all(math.isfinite(value) for value in scenario.obstacles[0].position)


PAPER_CELL = (PAPER_K_REP0, PAPER_PROTECTED_RADIUS)


def _outlines(figure: object) -> list[object]:
    return [
        patch
        for ax in figure.axes  # type: ignore[attr-defined]
        for patch in ax.patches
        if patch.get_gid() == "paper_default"
    ]


def test_figure_has_two_labelled_annotated_heat_maps_with_the_marked_cell_outlined(
    small_grid: SensitivityResult,
) -> None:
    from wingfield.viz.sensitivity_plot import plot_sensitivity

    figure = plot_sensitivity(small_grid, marked=PAPER_CELL)
    heat_maps = {ax.get_gid(): ax for ax in figure.axes if ax.get_gid()}
    assert set(heat_maps) == {"success_rate", "min_separation_ratio"}
    for gid, values in (
        ("success_rate", small_grid.success_rate),
        ("min_separation_ratio", small_grid.min_separation_ratio),
    ):
        ax = heat_maps[gid]
        assert "[m]" in ax.get_xlabel() and "b" in ax.get_xlabel()
        assert "[m]" in ax.get_ylabel() and "k_{rep0}" in ax.get_ylabel()
        assert [t.get_text() for t in ax.get_xticklabels()] == ["20", "30"]
        assert [t.get_text() for t in ax.get_yticklabels()] == ["0.01", "30"]
        cells = {t.get_gid(): t.get_text() for t in ax.texts}
        assert len(cells) == values.size
        assert cells["cell:1:0"] == f"{values[1, 0]:.2f}"
        marks = [p for p in ax.patches if p.get_gid() == "paper_default"]
        assert len(marks) == 1
        # the outline sits on the (k_rep0 = 30, b = 30) cell: row 1, column 1
        assert marks[0].get_xy() == pytest.approx((0.5, 0.5))
    assert "2 crossing encounters" in figure.get_suptitle()
    assert "outlined" in figure.get_suptitle()
    figure.canvas.draw()


def test_figure_outlines_nothing_unless_the_caller_marks_a_cell(
    small_grid: SensitivityResult,
) -> None:
    from wingfield.viz.sensitivity_plot import plot_sensitivity

    figure = plot_sensitivity(small_grid)
    assert _outlines(figure) == []
    assert "outlined" not in figure.get_suptitle()


def test_figure_marks_nothing_when_the_grid_lacks_the_marked_cell(
    small_grid: SensitivityResult,
) -> None:
    from wingfield.viz.sensitivity_plot import plot_sensitivity

    figure = plot_sensitivity(small_grid, marked=(45.0, 30.0), title="sweep")
    assert _outlines(figure) == []
    assert figure.get_suptitle() == "sweep"


def test_figure_draws_any_gain_grid_with_the_protocol_attributes() -> None:
    from wingfield.viz.sensitivity_plot import plot_sensitivity

    # three gains by one radius, three encounters: not a SensitivityResult
    grid = SimpleNamespace(
        k_rep0_values=np.array([10.0, 20.0, 40.0]),
        radius_values=np.array([25.0]),
        encounters=("first", "second", "third"),
        success_rate=np.array([[0.0], [2.0 / 3.0], [1.0]]),
        min_separation_ratio=np.array([[0.25], [0.9], [1.5]]),
    )
    figure = plot_sensitivity(grid, marked=(40.0, 25.0))
    heat_maps = {ax.get_gid(): ax for ax in figure.axes if ax.get_gid()}
    success = {t.get_gid(): t.get_text() for t in heat_maps["success_rate"].texts}
    assert success == {"cell:0:0": "0.00", "cell:1:0": "0.67", "cell:2:0": "1.00"}
    separation = {t.get_gid(): t.get_text() for t in heat_maps["min_separation_ratio"].texts}
    assert separation["cell:0:0"] == "0.25"
    assert [t.get_text() for t in heat_maps["success_rate"].get_yticklabels()] == [
        "10",
        "20",
        "40",
    ]
    (first, second) = _outlines(figure)
    assert first.get_xy() == pytest.approx((-0.5, 1.5)) == second.get_xy()
    assert "3 crossing encounters" in figure.get_suptitle()


def test_modules_do_not_import_matplotlib_until_a_figure_is_drawn() -> None:
    code = (
        "import sys, wingfield.reports.sensitivity, wingfield.viz.sensitivity_plot; "
        "print('matplotlib' in sys.modules)"
    )
    output = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout
    assert output.strip() == "False"


def test_figure_module_does_not_import_the_reports_layer() -> None:
    code = (
        "import sys, wingfield.viz.sensitivity_plot; "
        "print(any(name.startswith('wingfield.reports') for name in sys.modules))"
    )
    output = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout
    assert output.strip() == "False"
