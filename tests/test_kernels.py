"""The compiled engine: the field kernels and the simulator step against the numpy library.

Tolerances. The kernels evaluate the same formulas in the same order on scalars; they
differ from numpy only by rounding (frame trigonometry from the velocity instead of
``cos(atan2(...))``, ``sqrt`` instead of ``hypot``, a polynomial ``sin(pi xi / 2)``,
reordered sums over bodies, polynomial sin/cos/tan in the model step). Field values
agree to 1e-12 relative. One step from the same state agrees to 1e-9 m (measured:
about 1e-13 m), and whole flights of a few agents to 1e-9 m (measured: 1e-12 m).

Whole flights of dense crowds are not compared to 1e-9 m, on purpose: the law has
thresholds (the edges of the head-on band, the bank limit, the course wrap at half a
turn), and where many UAVs converge the flight is chaotic, so ulp-level differences
grow (measured: 1e-13 m becomes 1e-10 m after 14 s in a 12-UAV crowd, and a different
side of a threshold later). For those the tests restart every step from the numpy
trajectory's state and compare that one step, which checks the same arithmetic
without the chaos.
"""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from wingfield.fields.cauchy import cauchy_force
from wingfield.guidance import (
    GuidanceMemory,
    GuidanceParams,
    guidance_step,
    initial_guidance_memory,
    repulsive_force,
)
from wingfield.io import load_scenario
from wingfield.metrics import scenario_metrics
from wingfield.sim import AgentSpec, ObstacleSpec, Scenario, simulate

kernels_field = pytest.importorskip("wingfield.kernels.field")
stepper = pytest.importorskip("wingfield.kernels.stepper")
M_BANK = pytest.importorskip("wingfield.kernels._step").M_BANK

TRAJECTORY_TOLERANCE = 1e-9  # [m]


def _random_pairs(rng: np.random.Generator, count: int) -> tuple[np.ndarray, ...]:
    rel_pos = rng.normal(0.0, 80.0, (count, 2))
    rel_vel = rng.normal(0.0, 15.0, (count, 2))
    b = rng.uniform(5.0, 120.0, count)
    # degenerate geometry: relative velocity zero, coincident, both, far away
    rel_vel[:5] = 0.0
    rel_pos[5:10] = 0.0
    rel_pos[10], rel_vel[10] = 0.0, 0.0
    rel_pos[11] = [1e200, -3e199]
    rel_pos[12] = [-1e-300, 0.0]
    return rel_pos, rel_vel, b


@pytest.mark.parametrize("form", ["gradient", "paper"])
def test_cauchy_force_kernel_equals_numpy_to_1e9(form: str) -> None:
    rel_pos, rel_vel, b = _random_pairs(np.random.default_rng(4), 4000)
    expected = cauchy_force(rel_pos, rel_vel, b, form=form)  # type: ignore[arg-type]
    got = kernels_field.cauchy_force_kernel(rel_pos, rel_vel, b, form=form)
    assert np.all(np.isfinite(got))
    scale = np.maximum(1.0, np.abs(expected))
    assert np.max(np.abs(got - expected) / scale) < 1e-9


def test_cauchy_force_kernel_broadcasts_like_numpy() -> None:
    rel_pos = np.random.default_rng(5).normal(0.0, 50.0, (3, 4, 2))
    expected = cauchy_force(rel_pos, [15.0, 0.0], 30.0, k_rep0=20.0, gamma=0.5)
    got = kernels_field.cauchy_force_kernel(rel_pos, [15.0, 0.0], 30.0, k_rep0=20.0, gamma=0.5)
    assert got.shape == (3, 4, 2)
    np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("bad", [0.0, -1.0, math.nan, math.inf])
def test_kernels_reject_bad_semi_minor_axis(bad: float) -> None:
    with pytest.raises(ValueError, match="semi-minor axis"):
        kernels_field.cauchy_force_kernel([1.0, 0.0], [1.0, 0.0], bad)
    with pytest.raises(ValueError, match="semi-minor axis"):
        kernels_field.all_pairs_force(np.zeros((3, 2)), np.zeros((3, 2)), bad)


def test_kernels_reject_unknown_form() -> None:
    with pytest.raises(ValueError, match="form"):
        kernels_field.cauchy_force_kernel([1.0, 0.0], [1.0, 0.0], 30.0, form="other")


def _guidance_repulsion(
    position: np.ndarray, velocity: np.ndarray, radius: np.ndarray, params: GuidanceParams
) -> np.ndarray:
    n = position.shape[-2]
    rel_pos = position[..., :, None, :] - position[..., None, :, :]
    rel_vel = velocity[..., :, None, :] - velocity[..., None, :, :]
    b = np.broadcast_to(radius[..., None, :], rel_pos.shape[:-1])
    mask = np.broadcast_to(~np.eye(n, dtype=bool), rel_pos.shape[:-1])
    return repulsive_force(rel_pos, rel_vel, b, mask, params)


@pytest.mark.parametrize("tie_break", [False, True])
def test_all_pairs_force_equals_the_guidance_repulsion(tie_break: bool) -> None:
    rng = np.random.default_rng(6)
    position = rng.uniform(-300.0, 300.0, (3, 40, 2))
    velocity = rng.normal(0.0, 15.0, (3, 40, 2))
    radius = rng.uniform(10.0, 90.0, (3, 40))
    # an exactly head-on pair and a coincident pair inside the batch
    position[0, 1] = position[0, 0] + [200.0, 0.0]
    velocity[0, 0], velocity[0, 1] = [15.0, 0.0], [-15.0, 0.0]
    position[1, 3] = position[1, 2]
    # all_pairs_force is the field with the tie-break and the scaling, not the near boost
    params = GuidanceParams(head_on_tie_break=tie_break, near_boost=0.0)
    expected = _guidance_repulsion(position, velocity, radius, params)
    got = kernels_field.all_pairs_force(
        position,
        velocity,
        radius,
        tie_break_band=params.tie_break_band if tie_break else 0.0,
        reference_radius=params.reference_radius,
    )
    np.testing.assert_allclose(got, expected, rtol=1e-10, atol=1e-12)
    single = kernels_field.all_pairs_force(position[2], velocity[2], radius[2])
    plain = cauchy_force(
        position[2][:, None] - position[2][None], velocity[2][:, None] - velocity[2][None],
        radius[2][None, :],
    ).sum(axis=1)  # fmt: skip
    np.testing.assert_allclose(single, plain, rtol=1e-10, atol=1e-12)


def test_cauchy_force_kernel_over_wide_magnitudes() -> None:
    # distances from micrometres to 1e5 km, speeds from 1e-8 to 1e6 m/s, b from 1 cm to 10 km
    rng = np.random.default_rng(12)
    count = 20000
    rel_pos = rng.normal(0.0, 1.0, (count, 2)) * 10.0 ** rng.uniform(-6.0, 8.0, (count, 1))
    rel_vel = rng.normal(0.0, 1.0, (count, 2)) * 10.0 ** rng.uniform(-8.0, 6.0, (count, 1))
    b = 10.0 ** rng.uniform(-2.0, 4.0, count)
    for form in ("gradient", "paper"):
        expected = cauchy_force(rel_pos, rel_vel, b, form=form)  # type: ignore[arg-type]
        got = kernels_field.cauchy_force_kernel(rel_pos, rel_vel, b, form=form)
        assert np.all(np.isfinite(got))
        assert np.max(np.abs(got - expected) / np.maximum(1.0, np.abs(expected))) < 1e-9


def test_cauchy_force_kernel_degenerate_cases_exactly() -> None:
    rel_pos = np.array([[0.0, 0.0], [0.0, 0.0], [40.0, -30.0], [-50.0, 0.0], [3e200, 1e200]])
    rel_vel = np.array([[0.0, 0.0], [12.0, -5.0], [0.0, 0.0], [-15.0, 0.0], [15.0, 0.0]])
    got = kernels_field.cauchy_force_kernel(rel_pos, rel_vel, 30.0)
    # both zero and coincident: exactly zero; far away: zero, as the numpy field
    assert np.all(got[[0, 1, 4]] == 0.0)
    # rel_vel = 0: straight away from the body (along rel_pos), with xi = 0 (k_rep = k_rep0)
    expected = cauchy_force(rel_pos[2], rel_vel[2], 30.0)
    np.testing.assert_allclose(got[2], expected, rtol=1e-13)
    assert abs(got[2, 0] * rel_pos[2, 1] - got[2, 1] * rel_pos[2, 0]) < 1e-12
    assert got[2] @ rel_pos[2] > 0.0
    # flying straight away (xi = -1): k_rep = 0 up to the polynomial's rounding
    assert np.max(np.abs(got[3])) < 1e-13


def test_closing_sine_is_within_1e15_of_the_sine() -> None:
    pair = pytest.importorskip("wingfield.kernels._pair")
    xi = np.linspace(-1.0, 1.0, 20001)
    got = np.array([pair.closing_sine(value) for value in xi])
    assert np.max(np.abs(got - np.sin(0.5 * np.pi * xi))) < 1e-15
    assert pair.closing_sine(0.0) == 0.0
    assert got[0] == -got[-1]


def _degenerate_swarm() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(13)
    position = rng.uniform(-200.0, 200.0, (12, 2))
    velocity = rng.normal(0.0, 15.0, (12, 2))
    radius = rng.uniform(10.0, 90.0, 12)
    position[1], velocity[1] = position[0], velocity[0]  # a duplicate: both zero
    position[2] = position[0]  # coincident, different velocity
    velocity[3] = velocity[0]  # same velocity: rel_vel = 0
    position[4] = [3e200, -1e200]  # far away: overflow
    position[5] = position[6] + 80.0 * velocity[6] / np.linalg.norm(velocity[6])
    velocity[5] = 2.0 * velocity[6]  # 5 flies straight away from 6 (xi = -1)
    return position, velocity, radius


@pytest.mark.parametrize("form", ["gradient", "paper"])
@pytest.mark.parametrize("tie_break", [False, True])
def test_all_pairs_force_degenerate_swarm(form: str, tie_break: bool) -> None:
    position, velocity, radius = _degenerate_swarm()
    params = GuidanceParams(head_on_tie_break=tie_break, form=form, near_boost=0.0)
    expected = _guidance_repulsion(position, velocity, radius, params)
    got = kernels_field.all_pairs_force(
        position,
        velocity,
        radius,
        form=form,
        tie_break_band=params.tie_break_band if tie_break else 0.0,
        reference_radius=params.reference_radius,
    )
    assert np.all(np.isfinite(got))
    assert np.max(np.abs(got - expected) / np.maximum(1.0, np.abs(expected))) < 1e-9
    assert np.all(got[4] == 0.0)  # nothing reaches the far body
    # a duplicate body adds exactly nothing to its twin's sum
    pair = kernels_field.all_pairs_force(position[:2], velocity[:2], radius[:2], form=form)
    assert np.all(pair == 0.0)


@pytest.mark.parametrize(("gamma", "smallest_b"), [(0.0, 10.0), (1e-12, 10.0), (0.34, 2.5e-308)])
def test_all_pairs_force_with_extreme_parameters(gamma: float, smallest_b: float) -> None:
    # gamma near 0 (the field grows with distance), or a body of b = 2.5e-308 m with
    # another as far from it (its force overflows, as in the numpy field): the loop that
    # checks every pair for overflow; the results are the numpy field's
    position, velocity, radius = _degenerate_swarm()
    position[4] = [900.0, -400.0]
    radius[7] = smallest_b
    position[7], position[8] = [0.0, 0.0], [smallest_b, 0.0]
    expected = cauchy_force(
        position[:, None] - position[None], velocity[:, None] - velocity[None],
        radius[None, :], gamma=gamma,
    ).sum(axis=1)  # fmt: skip
    got = kernels_field.all_pairs_force(position, velocity, radius, gamma=gamma)
    assert np.all(np.isfinite(got))
    assert np.max(np.abs(got - expected) / np.maximum(1.0, np.abs(expected))) < 1e-9


def test_compute_bound_probe_returns_a_finite_checksum() -> None:
    first = kernels_field.compute_bound_probe(20, 30)
    assert math.isfinite(first) and first != 0.0
    assert kernels_field.compute_bound_probe(20, 30) == first


def _assert_same_flight(scenario: Scenario, **options: float | None) -> None:
    expected = simulate(scenario)
    got = stepper.simulate_compiled(scenario, **options)
    assert got.time.shape == expected.time.shape
    assert np.max(np.abs(got.position - expected.position)) < TRAJECTORY_TOLERANCE
    assert np.max(np.abs(got.bank - expected.bank)) < 1e-9
    np.testing.assert_array_equal(got.active, expected.active)
    np.testing.assert_array_equal(got.reached, expected.reached)
    np.testing.assert_allclose(got.time_to_goal, expected.time_to_goal, atol=1e-9)
    np.testing.assert_allclose(got.obstacle_position, expected.obstacle_position, atol=1e-9)


@pytest.mark.parametrize("name", ["head-on-uavs", "four-uav-crossing", "narrow-gap"])
def test_compiled_simulation_equals_simulate_on_built_in_scenarios(name: str) -> None:
    _assert_same_flight(load_scenario(name))


def test_wings_level_agents_fly_a_straight_line_and_the_others_still_turn() -> None:
    # two UAVs far apart with their goals straight ahead hold wings level; the third
    # has its goal behind it and turns; all as simulate flies them
    agents = (
        AgentSpec(
            id="a", start=(0.0, 0.0), goal=(3000.0, 0.0), airspeed=15.0, protected_radius=30.0
        ),
        AgentSpec(
            id="b",
            start=(0.0, 20000.0),
            goal=(0.0, 23000.0),
            airspeed=18.0,
            protected_radius=30.0,
        ),
        AgentSpec(
            id="c",
            start=(20000.0, 0.0),
            goal=(19000.0, 0.0),
            airspeed=15.0,
            protected_radius=30.0,
            course=0.0,
        ),
    )
    scenario = Scenario(name="level", duration=30.0, dt=0.1, agents=agents)
    _assert_same_flight(scenario)
    swarm = stepper.CompiledSwarm(scenario, cutoff_tolerance=1e-3)
    start = swarm.position.copy()
    velocity = swarm.velocity.copy()
    for _ in range(50):
        swarm.step()
    np.testing.assert_array_equal(swarm.bank[:2], 0.0)
    np.testing.assert_array_equal(swarm.velocity[:2], velocity[:2])
    np.testing.assert_allclose(swarm.position[:2], start[:2] + 5.0 * velocity[:2], atol=1e-9)
    assert abs(swarm.bank[2]) > 0.1


def _crowd(
    seed: int,
    n_agents: int,
    n_obstacles: int,
    params: GuidanceParams,
    smallest_obstacle: float = 10.0,
    duration: float = 60.0,
) -> Scenario:
    """Agents on a 500 m circle to near their antipodes, obstacles near the centre.

    With ``smallest_obstacle`` >= 25 m every body stays within the 1e-3 cutoff of every
    agent (at least 53 x 25 m) throughout.
    """
    rng = np.random.default_rng(seed)
    angle = rng.uniform(-math.pi, math.pi, n_agents)
    agents = tuple(
        AgentSpec(
            id=f"a{index}",
            start=(500.0 * math.cos(a), 500.0 * math.sin(a)),
            goal=(
                -500.0 * math.cos(a) + rng.normal(0, 30.0),
                -500.0 * math.sin(a) + rng.normal(0, 30.0),
            ),
            airspeed=float(rng.uniform(12.0, 20.0)),
            protected_radius=float(rng.uniform(15.0, 40.0)),
            guidance=params,
        )
        for index, a in enumerate(angle)
    )
    obstacles = tuple(
        ObstacleSpec(
            id=f"o{index}",
            position=(float(rng.uniform(-200, 200)), float(rng.uniform(-200, 200))),
            velocity=(float(rng.normal(0, 3)), float(rng.normal(0, 3))),
            protected_radius=float(rng.uniform(smallest_obstacle, 60.0)),
        )
        for index in range(n_obstacles)
    )
    return Scenario(name="crowd", duration=duration, dt=0.1, agents=agents, obstacles=obstacles)


@pytest.mark.parametrize(
    ("seed", "n_agents", "n_obstacles", "params"),
    [
        (1, 2, 1, GuidanceParams()),
        # without the near boost: with it this crowd is chaotic (ulps grow to metres over
        # the flight); the step-by-step test flies it with the boost
        (
            4,
            6,
            2,
            GuidanceParams(
                form="paper", attraction="linear", head_on_tie_break=False, near_boost=0.0
            ),
        ),
        (5, 5, 2, GuidanceParams(method="none")),
        (7, 4, 1, GuidanceParams(jitter_suppression=False)),
        (8, 4, 2, GuidanceParams(command_filter_time=0.0, reversal_taper=0.5)),
    ],
)
def test_compiled_simulation_equals_simulate_with_and_without_cutoff(
    seed: int, n_agents: int, n_obstacles: int, params: GuidanceParams
) -> None:
    scenario = _crowd(seed, n_agents, n_obstacles, params, smallest_obstacle=25.0)
    _assert_same_flight(scenario)
    # every body lies within the cutoff throughout
    _assert_same_flight(scenario, cutoff_tolerance=1e-3)


def _assert_every_step_equal(scenario: Scenario, tolerance: float | None = None) -> None:
    """Restart the compiled swarm from every state of the numpy flight; compare one step."""
    trajectory = simulate(scenario)
    swarm = stepper.CompiledSwarm(scenario, cutoff_tolerance=tolerance)
    worst = 0.0
    for step in range(trajectory.time.size - 1):
        swarm.position[:] = trajectory.position[step]
        swarm.course[:] = trajectory.course[step]
        swarm.bank[:] = trajectory.bank[step]
        swarm.roll_rate[:] = trajectory.roll_rate[step]
        swarm.active[:] = trajectory.active[step]
        swarm.velocity[:] = swarm.airspeed[:, None] * np.stack(
            (np.cos(swarm.course), np.sin(swarm.course)), axis=-1
        )
        # the last command from numpy; the low-passed force direction is the swarm's own,
        # from forces on the same restored states
        swarm.memory[:, M_BANK] = trajectory.bank_command[step - 1] if step > 0 else np.nan
        if step == 0:
            swarm.memory[:] = np.nan
        swarm.steps_done = step
        swarm.step()
        np.testing.assert_array_equal(swarm.active, trajectory.active[step + 1])
        assert np.max(np.abs(swarm.last_command - trajectory.bank_command[step])) < 1e-9
        worst = max(worst, float(np.max(np.abs(swarm.position - trajectory.position[step + 1]))))
    assert worst < TRAJECTORY_TOLERANCE


@pytest.mark.parametrize(
    ("seed", "n_agents", "n_obstacles", "params", "tolerance"),
    [
        (2, 7, 3, GuidanceParams(), None),
        (3, 12, 4, GuidanceParams(), None),
        (3, 12, 4, GuidanceParams(), 1e-3),
        (6, 6, 3, GuidanceParams(reference_radius=0.0, k_rep0=45.0, gamma=0.5), 1e-3),
        # the near boost with the paper form, and a wider boost
        (
            4,
            6,
            2,
            GuidanceParams(form="paper", attraction="linear", head_on_tie_break=False),
            None,
        ),
        (5, 6, 2, GuidanceParams(near_boost=8.0, near_reach=4.0), 1e-3),
    ],
)
def test_every_compiled_step_equals_the_numpy_step_in_dense_crowds(
    seed: int, n_agents: int, n_obstacles: int, params: GuidanceParams, tolerance: float | None
) -> None:
    scenario = _crowd(seed, n_agents, n_obstacles, params, smallest_obstacle=25.0, duration=45.0)
    _assert_every_step_equal(scenario, tolerance)


def test_compiled_simulation_with_mixed_laws_follows_each_agents_own_law() -> None:
    scenario = _crowd(7, 4, 1, GuidanceParams())
    agents = list(scenario.agents)
    agents[1] = AgentSpec(
        id=agents[1].id,
        start=agents[1].start,
        goal=agents[1].goal,
        airspeed=agents[1].airspeed,
        protected_radius=agents[1].protected_radius,
        guidance=GuidanceParams(form="paper", heading_gain=1.2),
    )
    mixed = Scenario(name="mixed", duration=60.0, dt=0.1, agents=tuple(agents))
    _assert_same_flight(mixed)


def test_cutoff_ignores_bodies_beyond_it() -> None:
    # one UAV flies east; a static obstacle 3 km north cannot reach it within the cutoff
    # (the paper's law: the dead zones of jitter suppression would swallow its pull)
    agent = AgentSpec(id="a", start=(0.0, 0.0), goal=(600.0, 0.0), airspeed=15.0,
                      protected_radius=30.0,
                      guidance=GuidanceParams(jitter_suppression=False))  # fmt: skip
    far = ObstacleSpec(id="far", position=(300.0, 3000.0), protected_radius=30.0)
    with_far = Scenario(name="far", duration=20.0, dt=0.1, agents=(agent,), obstacles=(far,))
    alone = Scenario(name="alone", duration=20.0, dt=0.1, agents=(agent,))
    cut = stepper.simulate_compiled(with_far, cutoff_tolerance=1e-3)
    exact = stepper.simulate_compiled(with_far)
    np.testing.assert_array_equal(cut.position, stepper.simulate_compiled(alone).position)
    assert np.max(np.abs(exact.position - cut.position)) > 0.0


def test_compiled_engine_rejects_laws_it_does_not_implement() -> None:
    scenario = _crowd(8, 2, 0, GuidanceParams(method="khatib"))
    with pytest.raises(ValueError, match="compiled engine supports method"):
        stepper.simulate_compiled(scenario)
    with pytest.raises(ValueError, match="attraction"):
        stepper.simulate_compiled(_crowd(8, 2, 0, GuidanceParams(attraction="path")))
    with pytest.raises(ValueError, match="contours"):
        stepper.simulate_compiled(_crowd(8, 2, 0, GuidanceParams(contours="circular")))


def test_compiled_swarm_counts_violations_like_the_metrics() -> None:
    # unmitigated crossing traffic: violations happen; the counts must agree
    scenario = _crowd(9, 8, 2, GuidanceParams(method="none"))
    trajectory = simulate(scenario)
    expected = scenario_metrics(trajectory)
    swarm = stepper.CompiledSwarm(scenario, count_violations=True)
    while swarm.steps_done < trajectory.time.size - 1:
        swarm.step()
    swarm.finish()
    assert expected.violations > 0
    assert swarm.violations == expected.violations
    assert swarm.min_separation_ratio == pytest.approx(expected.min_separation_ratio, rel=1e-9)
    # each agent's closest approach: to every later agent and every obstacle
    order = {agent.id: index for index, agent in enumerate(scenario.agents)}
    closest = np.full(len(order), np.inf)
    for pair in expected.pairs:
        first = order[pair.first]
        if order.get(pair.second, len(order)) > first:
            ratio = pair.min_distance / pair.protected_radius
            closest[first] = min(closest[first], ratio)
    np.testing.assert_allclose(swarm.closest_ratio, closest, rtol=1e-9)
    assert np.min(swarm.closest_ratio) == swarm.min_separation_ratio


def test_closest_ratio_is_exact_out_to_one_and_a_half_protected_radii() -> None:
    # three UAVs in line abreast, flying straight east: 32 m and 42 m apart (1.07 b and
    # 1.4 b); the second pair lies two cells of the violation search apart
    params = GuidanceParams(method="none")
    agents = tuple(
        AgentSpec(
            id=f"a{index}",
            start=(0.0, north),
            goal=(3000.0, north),
            airspeed=15.0,
            protected_radius=30.0,
            guidance=params,
        )
        for index, north in enumerate((0.0, 32.0, 74.0))
    )
    scenario = Scenario(name="abreast", duration=20.0, dt=0.1, agents=agents, obstacles=())
    swarm = stepper.CompiledSwarm(scenario, count_violations=True)
    swarm.advance(50)
    swarm.finish()
    np.testing.assert_allclose(swarm.closest_ratio[:2], [32.0 / 30.0, 42.0 / 30.0], rtol=1e-9)
    assert swarm.closest_ratio[2] == np.inf  # no higher-numbered body
    assert swarm.violations == 0
    assert stepper.CLOSEST_EXACT > 42.0 / 30.0


def test_fly_encounters_equals_simulate_for_each_encounter() -> None:
    rng = np.random.default_rng(10)
    start = rng.uniform(-500.0, 500.0, (3, 2, 2))
    goal = -start + rng.normal(0.0, 20.0, (3, 2, 2))
    result = stepper.fly_encounters(start, goal, 15.0, 30.0, dt=0.1, max_steps=3000)
    for index in range(3):
        scenario = Scenario(
            name="pair",
            duration=300.0,
            dt=0.1,
            agents=tuple(
                AgentSpec(
                    id=f"u{k}",
                    start=tuple(start[index, k]),
                    goal=tuple(goal[index, k]),
                    airspeed=15.0,
                    protected_radius=30.0,
                )
                for k in range(2)
            ),
        )
        trajectory = simulate(scenario)
        metrics = scenario_metrics(trajectory)
        assert result.steps[index] == trajectory.time.size - 1
        np.testing.assert_array_equal(result.reached[index], trajectory.reached)
        assert result.min_separation_ratio[index] == pytest.approx(
            metrics.min_separation_ratio, rel=1e-9
        )


def test_fly_encounters_rejects_bad_shapes_and_values() -> None:
    with pytest.raises(ValueError, match="shape"):
        stepper.fly_encounters(np.zeros((2, 2)), np.zeros((2, 2)), 15.0, 30.0)
    with pytest.raises(ValueError, match="airspeed"):
        stepper.fly_encounters(np.zeros((1, 2, 2)), np.ones((1, 2, 2)), 0.0, 30.0)


#: Each stage of jitter suppression turned off in turn (the lag, off by default, on).
WITHOUT_EACH_STAGE = {
    "no-course-dead-zone": GuidanceParams(course_dead_zone=0.0),
    "no-force-confidence": GuidanceParams(force_confidence=0.0),
    "confidence-by-force-alone": GuidanceParams(steady_direction=1.0),
    "always-steady": GuidanceParams(steady_direction=0.0),
    "slow-direction-filter": GuidanceParams(direction_filter_time=3.0),
    "no-taper": GuidanceParams(reversal_taper=0.0),
    "no-reversal-hysteresis": GuidanceParams(reversal_hysteresis=0.0),
    "no-bank-dead-zone": GuidanceParams(bank_dead_zone=0.0),
    "with-lag": GuidanceParams(command_filter_time=0.3),
    "off": GuidanceParams(jitter_suppression=False),
}


@pytest.mark.parametrize("stage", sorted(WITHOUT_EACH_STAGE))
def test_compiled_simulation_equals_simulate_with_each_jitter_stage_changed(stage: str) -> None:
    params = WITHOUT_EACH_STAGE[stage]
    scenario = _crowd(15, 5, 2, params, duration=50.0)
    # a crowd: compared step by step (see the module docstring), and whole for 20 s
    _assert_every_step_equal(scenario)
    _assert_same_flight(replace(scenario, duration=20.0))
    # the change matters: the flight differs from the one of the default law
    default = simulate(_crowd(15, 5, 2, GuidanceParams(), duration=50.0))
    flown = simulate(scenario)
    steps = min(default.time.size, flown.time.size)
    assert np.max(np.abs(default.bank_command[:steps] - flown.bank_command[:steps])) > 1e-6


@pytest.mark.parametrize(
    "remembered", [(math.nan, math.nan, math.nan), (0.2, 0.6, -0.3), (-0.1, -0.05, 0.02)]
)
@pytest.mark.parametrize(
    "stage", ["default", "with-lag", "confidence-by-force-alone", "no-reversal-hysteresis", "off"]
)
def test_one_uav_step_equals_the_numpy_guidance_step(
    remembered: tuple[float, float, float], stage: str
) -> None:
    rng = np.random.default_rng(11)
    obstacles = rng.uniform(-400.0, 400.0, (200, 2))
    velocities = rng.normal(0.0, 5.0, (200, 2))
    radii = rng.uniform(10.0, 80.0, 200)
    params = WITHOUT_EACH_STAGE.get(stage, GuidanceParams())
    previous, east, north = remembered
    for course in (-2.0, 0.3, 3.0):
        position = rng.uniform(-100.0, 100.0, 2)
        goal = np.array([2000.0, -300.0])
        velocity = 15.0 * np.array([[math.cos(course), math.sin(course)]])
        expected, memory = guidance_step(
            position[None], velocity, [course], [15.0], goal[None], position[None], obstacles,
            velocities, radii, np.ones((1, 200), dtype=bool), params,
            GuidanceMemory(np.array([previous]), np.array([east]), np.array([north])), 0.02,
        )  # fmt: skip
        got = stepper.one_uav_step(
            position, course, 15.0, goal, obstacles, velocities, radii, params,
            previous_command=previous, previous_force_direction=(east, north), dt=0.02,
        )  # fmt: skip
        assert got[0] == pytest.approx(float(expected[0]), abs=1e-12)
        assert got[1] == pytest.approx(float(memory.force_east[0]), abs=1e-12)
        assert got[2] == pytest.approx(float(memory.force_north[0]), abs=1e-12)
        assert got[0] == stepper.one_uav_command(
            position, course, 15.0, goal, obstacles, velocities, radii, params,
            previous_command=previous, previous_force_direction=(east, north), dt=0.02,
        )  # fmt: skip


def test_one_uav_step_near_a_cancelling_body_weakens_the_turn_like_numpy() -> None:
    # the attraction east, a body ahead pushing back: the net force is short and points
    # off to the side; a swinging remembered direction makes the turn weaker
    position = np.array([0.0, 0.0])
    goal = np.array([3000.0, 0.0])
    body = np.array([[100.0, 5.0]])
    still = np.zeros((1, 2))
    radius = np.array([30.0])
    params = GuidanceParams()
    velocity = 15.0 * np.array([[1.0, 0.0]])
    results = []
    for east, north in ((math.nan, math.nan), (0.0, 0.0)):
        expected, _ = guidance_step(
            position[None], velocity, [0.0], [15.0], goal[None], position[None], body, still,
            radius, np.ones((1, 1), dtype=bool), params,
            replace(initial_guidance_memory(1), force_east=[east], force_north=[north]), 0.1,
        )  # fmt: skip
        got, _, _ = stepper.one_uav_step(
            position, 0.0, 15.0, goal, body, still, radius, params,
            previous_force_direction=(east, north), dt=0.1,
        )  # fmt: skip
        assert got == pytest.approx(float(expected[0]), abs=1e-12)
        results.append(got)
    assert 0.0 < abs(results[1]) < abs(results[0])


def test_compiled_results_are_deterministic() -> None:
    scenario = _crowd(12, 10, 2, GuidanceParams())
    first = stepper.simulate_compiled(scenario, cutoff_tolerance=1e-3)
    second = stepper.simulate_compiled(scenario, cutoff_tolerance=1e-3)
    np.testing.assert_array_equal(first.position, second.position)


def test_compiled_memory_starts_unset_and_freezes_when_an_agent_arrives() -> None:
    scenario = load_scenario("head-on-uavs")
    swarm = stepper.CompiledSwarm(scenario)
    assert np.all(np.isnan(swarm.memory))
    swarm.step()
    assert np.all(np.isfinite(swarm.memory))
    # the first step has no history: the low-passed direction is the force's own
    np.testing.assert_allclose(np.hypot(swarm.memory[:, 1], swarm.memory[:, 2]), 1.0)
    frozen: dict[int, np.ndarray] = {}
    while swarm.active.any() and swarm.steps_done < 10_000:
        swarm.step()
        for agent in np.flatnonzero(~swarm.active):
            remembered = frozen.setdefault(int(agent), swarm.memory[agent].copy())
            np.testing.assert_array_equal(swarm.memory[agent], remembered)
    assert len(frozen) == swarm.n_agents


def _large_swarm(seed: int, n_agents: int, *, mixed: bool = False) -> Scenario:
    """Random traffic of ``n_agents`` (at least ``RANGES_FROM``) in a 5 km square.

    A tenth of the UAVs have their goal 40 m ahead, so they arrive within a few steps
    and must then no longer be seen; ``mixed`` gives them different radii.
    """
    rng = np.random.default_rng(seed)
    start = rng.uniform(0.0, 5000.0, (n_agents, 2))
    goal = rng.uniform(0.0, 5000.0, (n_agents, 2))
    soon = rng.uniform(size=n_agents) < 0.1
    heading = np.arctan2(goal[:, 1] - start[:, 1], goal[:, 0] - start[:, 0])
    goal[soon] = start[soon] + 40.0 * np.stack((np.cos(heading), np.sin(heading)), axis=1)[soon]
    agents = tuple(
        AgentSpec(
            id=f"u{index}",
            start=(float(start[index, 0]), float(start[index, 1])),
            goal=(float(goal[index, 0]), float(goal[index, 1])),
            airspeed=15.0,
            protected_radius=float(rng.uniform(20.0, 40.0)) if mixed else 30.0,
        )
        for index in range(n_agents)
    )
    return Scenario(name="large", duration=600.0, dt=0.1, agents=agents)


def _fly_steps(swarm: object, steps: int) -> tuple[np.ndarray, np.ndarray]:
    commands = []
    for _ in range(steps):
        swarm.step()  # type: ignore[attr-defined]
        commands.append(swarm.last_command.copy())  # type: ignore[attr-defined]
    return swarm.position.copy(), np.array(commands)  # type: ignore[attr-defined]


@pytest.mark.parametrize("mixed", [False, True])
def test_neighbour_ranges_give_the_same_steps_as_the_cell_grid(mixed: bool) -> None:
    scenario = _large_swarm(4, stepper.RANGES_FROM + 88, mixed=mixed)
    grid = stepper.CompiledSwarm(scenario, cutoff_tolerance=1e-3)
    grid.use_ranges = False
    ranged = stepper.CompiledSwarm(scenario, cutoff_tolerance=1e-3)
    assert ranged.use_ranges and ranged.uniform is not mixed
    # a skin of a few metres: the ranges are rebuilt every few steps
    ranged.range_skin = 5.0
    steps = 40
    grid_position, grid_commands = _fly_steps(grid, steps)
    ranged_position, ranged_commands = _fly_steps(ranged, steps)
    assert 5 < ranged.range_builds < steps
    assert 0 < int(ranged.reached.sum()) < ranged.n_agents
    np.testing.assert_array_equal(ranged.active, grid.active)
    # the same bodies, summed in another order: rounding only
    assert np.max(np.abs(ranged_commands - grid_commands)) < 1e-9
    assert np.max(np.abs(ranged_position - grid_position)) < TRAJECTORY_TOLERANCE


def test_each_pair_once_gives_the_same_steps_as_each_agent_its_own_pairs() -> None:
    scenario = _large_swarm(6, stepper.RANGES_FROM + 40)
    once = stepper.CompiledSwarm(scenario, cutoff_tolerance=1e-3)
    twice = stepper.CompiledSwarm(scenario, cutoff_tolerance=1e-3)
    assert once.uniform
    # some pairs start within the near boost's reach: the boost is part of the odd pair
    gap = np.linalg.norm(once.position[:, None] - once.position[None], axis=-1)
    reach = scenario.agents[0].guidance.near_reach * 30.0
    assert scenario.agents[0].guidance.near_boost > 0.0
    assert np.sum(gap[np.triu_indices(gap.shape[0], 1)] < reach) >= 5
    twice.uniform = False
    once_position, once_commands = _fly_steps(once, 30)
    twice_position, twice_commands = _fly_steps(twice, 30)
    assert np.max(np.abs(once_commands - twice_commands)) < 1e-9
    assert np.max(np.abs(once_position - twice_position)) < TRAJECTORY_TOLERANCE
    assert np.any(once_commands != 0.0)


def _swarm_state(swarm: object) -> list[object]:
    names = ("position", "course", "bank", "roll_rate", "velocity", "memory", "active")
    names += ("reached", "time_to_goal", "last_command", "steps_done", "range_builds")
    return [getattr(swarm, name) for name in names]


@pytest.mark.parametrize(
    ("n_agents", "tolerance"),
    [(stepper.RANGES_FROM + 30, 1e-3), (60, 1e-3), (40, None)],
    ids=["ranges", "grid", "exact"],
)
def test_advance_flies_the_same_steps_as_step_to_the_last_bit(
    n_agents: int, tolerance: float | None
) -> None:
    scenario = _large_swarm(8, n_agents)
    stepped = stepper.CompiledSwarm(scenario, cutoff_tolerance=tolerance)
    advanced = stepper.CompiledSwarm(scenario, cutoff_tolerance=tolerance)
    # a few metres of skin: the ranges are rebuilt inside the compiled steps
    stepped.range_skin = advanced.range_skin = 5.0
    for _ in range(45):
        stepped.step()
    advanced.step()
    advanced.advance(0)
    advanced.advance(44)
    assert stepped.use_ranges is (n_agents >= stepper.RANGES_FROM)
    assert 0 < int(advanced.reached.sum()) < n_agents
    if advanced.use_ranges:
        assert advanced.range_builds > 5
    for expected, actual in zip(_swarm_state(stepped), _swarm_state(advanced), strict=True):
        np.testing.assert_array_equal(actual, expected)
    with pytest.raises(ValueError, match="steps must be at least 0, got -1"):
        advanced.advance(-1)


def test_advance_past_every_arrival_leaves_the_swarm_frozen() -> None:
    scenario = _large_swarm(9, 12)
    swarm = stepper.CompiledSwarm(scenario, cutoff_tolerance=1e-3)
    swarm.advance(8000)
    assert swarm.reached.all() and not swarm.active.any()
    frozen = [np.copy(value) for value in _swarm_state(swarm)[:-2]]
    swarm.advance(50)
    assert swarm.steps_done == 8050
    for before, after in zip(frozen, _swarm_state(swarm)[:-2], strict=True):
        np.testing.assert_array_equal(after, before)
    assert np.all(np.isfinite(swarm.time_to_goal))


def test_advance_counts_violations_as_step_does() -> None:
    scenario = _crowd(9, 8, 2, GuidanceParams(method="none"))
    stepped = stepper.CompiledSwarm(scenario, count_violations=True)
    advanced = stepper.CompiledSwarm(scenario, count_violations=True)
    for _ in range(300):
        stepped.step()
    advanced.advance(300)
    stepped.finish()
    advanced.finish()
    assert stepped.violations > 0
    assert advanced.violated_pairs == stepped.violated_pairs
    assert advanced.min_separation_ratio == stepped.min_separation_ratio
    np.testing.assert_array_equal(advanced.position, stepped.position)


def test_large_swarms_give_the_same_results_on_one_thread_and_two() -> None:
    import numba

    scenario = _large_swarm(7, stepper.RANGES_FROM + 10)
    before = numba.get_num_threads()
    results = []
    try:
        for threads in (1, min(2, numba.config.NUMBA_NUM_THREADS)):
            numba.set_num_threads(threads)
            swarm = stepper.CompiledSwarm(scenario, cutoff_tolerance=1e-3)
            results.append(_fly_steps(swarm, 25))
    finally:
        numba.set_num_threads(before)
    np.testing.assert_array_equal(results[0][0], results[1][0])
    np.testing.assert_array_equal(results[0][1], results[1][1])


@pytest.mark.parametrize(
    ("given", "policy"),
    [
        ({}, (None, "3000")),
        ({"OMP_WAIT_POLICY": "PASSIVE"}, ("PASSIVE", None)),
        ({"OMP_WAIT_POLICY": "ACTIVE"}, ("ACTIVE", None)),
        ({"GOMP_SPINCOUNT": "300000"}, (None, "300000")),
    ],
)
def test_kernels_spin_briefly_unless_the_environment_chooses(
    given: dict[str, str], policy: tuple[str | None, str | None]
) -> None:
    import os
    import subprocess
    import sys

    environment = {
        key: value
        for key, value in os.environ.items()
        if key not in ("OMP_WAIT_POLICY", "GOMP_SPINCOUNT")
    }
    environment.update(given)
    code = (
        "import os, wingfield.kernels; "
        "print(os.environ.get('OMP_WAIT_POLICY'), os.environ.get('GOMP_SPINCOUNT'))"
    )
    completed = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=environment, check=True
    )
    assert completed.stdout.split() == [str(value) for value in policy]


def test_a_fresh_compilation_and_the_cached_step_fly_the_same_flight(tmp_path: Path) -> None:
    # numba re-optimises parallel code it loads from its cache; the step must not let that
    # change a rounding (with fused multiply-adds it did, and a crowd flew another flight)
    import os

    from kernel_warmup import fly, warmed_flight

    warmed = warmed_flight()
    if warmed is not None and warmed[1] == 0:
        # the parallel run's warm-up compiled the step into the empty cache: fly it from there
        fresh, fresh_hits = warmed
        cached, cached_hits = fly(dict(os.environ))
    else:
        environment = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path))
        fresh, fresh_hits = fly(environment)
        cached, cached_hits = fly(environment)
    assert fresh_hits == 0 and cached_hits >= 1  # compiled, then loaded
    assert fresh == cached
