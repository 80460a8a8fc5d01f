"""The compiled engine: a :class:`~wingfield.sim.world.World` flown by the compiled step.

:class:`CompiledFlight` is :class:`~wingfield.sim.flight.NumpyFlight` on the compiled
backend (:mod:`wingfield.kernels.step`): the same two-phase step, the same step records
and state, agreeing with the numpy engine to rounding (tested: 1e-9 m). It converts the
world's laws, autopilots and airframe into the kernels' records at the start, and the
kernels' arrays back into the simulator's shapes (runs first) as views.

It flies the laws and models that have a compiled twin (:func:`unsupported` says which do
not and why): the ``"cauchy"`` and ``"none"`` laws with the bounded or linear attraction
and elliptic contours, on the kinematic coordinated-turn model (any autopilot per UAV, one
airframe for all).

With ``cutoff_tolerance`` (one run only) each UAV considers only the bodies within the
cutoff of :mod:`wingfield.fields.cutoff`, found with a cell grid (below
:data:`RANGES_FROM` UAVs) or neighbour ranges rebuilt with a skin (from it), and the force
of every ignored body is below that fraction of its peak; ``count_violations`` then
tracks the pairs that come closer than their protected radius, and each UAV's closest
approach (:attr:`CompiledFlight.closest_ratio`).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from wingfield.fields.cauchy import DEFAULT_GAMMA
from wingfield.fields.cutoff import cutoff_radius
from wingfield.geometry import BoolArray, FloatArray
from wingfield.guidance.repulsion import CauchyRepulsion
from wingfield.models.fixed_wing import CoordinatedTurn
from wingfield.models.protocol import FixedWingState
from wingfield.sim.flight import Perception, StepRecord
from wingfield.sim.world import World

__all__ = ["PARALLEL_FROM", "RANGES_FROM", "CompiledFlight", "unsupported"]

#: Flights of fewer UAV slots than this step on one thread (waking the threads costs
#: more than they save).
PARALLEL_FROM = 512
#: Swarms from this size on search neighbour ranges rather than a cell grid every step.
RANGES_FROM = 512
#: The skin of the neighbour ranges, in steps of the fastest UAV: they are rebuilt once
#: some UAV has moved half of it, so about every ``SKIN_STEPS / 2`` steps.
SKIN_STEPS = 20


def unsupported(world: World) -> str | None:
    """Why the compiled engine cannot fly ``world`` (``None``: it can)."""
    from wingfield.kernels.law import UnsupportedError, law_record

    if world.obstacle_path is not None:
        return (
            "its intruders replay recorded tracks, which the compiled step does not move "
            "(only straight constant-velocity ones); fly it on the numpy engine"
        )
    for law, _ in world.laws:
        try:
            law_record(law, world.dt)
        except UnsupportedError as error:
            return str(error)
    airframes = set()
    for model, _ in world.vehicles:
        if not isinstance(model, CoordinatedTurn):
            return f"the vehicle model {model.name!r} has no compiled twin"
        airframes.add((model.roll_stiffness, model.roll_damping, model.max_substep, model.gravity))
    if len(airframes) > 1:
        return "its UAVs fly different airframes (roll loop, sub-step or gravity)"
    return None


def _cutoff(law: Any, b: float, tolerance: float) -> float:
    repulsion = getattr(law, "repulsion", None)
    if isinstance(repulsion, CauchyRepulsion):
        return cutoff_radius(
            b, tolerance=tolerance, gamma=repulsion.gamma, tie_break_band=repulsion.band
        )
    return cutoff_radius(b, tolerance=tolerance, gamma=DEFAULT_GAMMA)


class CompiledFlight:
    """A world in flight on the compiled engine (see the module docstring).

    Parameters
    ----------
    world : World
    perception : Perception, optional
        What the UAVs perceive (``None``: the truth); with one, each step is one call.
    cutoff_tolerance : float, optional
        Ignore bodies whose force is below this fraction of their peak everywhere beyond
        their distance (one run only); ``None``: every body counts (the exact law).
    count_violations : bool
        Track the pairs closer than their protected radius (with ``cutoff_tolerance``).
    threads : int, optional
        Threads of the parallel step (default: one below :data:`PARALLEL_FROM` UAV slots,
        numba's default otherwise).

    Raises
    ------
    wingfield.sim.simulate.EngineError
        For a world the compiled engine cannot fly.
    """

    def __init__(
        self,
        world: World,
        *,
        perception: Perception | None = None,
        cutoff_tolerance: float | None = None,
        count_violations: bool = False,
        threads: int | None = None,
    ) -> None:
        from wingfield.sim.simulate import EngineError

        reason = unsupported(world)
        if reason is not None:
            raise EngineError(f"the compiled engine cannot fly this: {reason}")
        if cutoff_tolerance is not None and world.n_runs != 1:
            raise EngineError("a cutoff needs a world of one run")
        if count_violations and cutoff_tolerance is None:
            raise EngineError("count_violations needs a cutoff_tolerance")
        self.world = world
        self.perception = perception
        self.threads = threads
        self.count_violations = count_violations
        self._build(cutoff_tolerance)

    def _build(self, cutoff_tolerance: float | None) -> None:
        from wingfield.kernels import step as kernel
        from wingfield.kernels.autopilot import AUTOPILOT, autopilot_record
        from wingfield.kernels.law import LAW, law_record
        from wingfield.kernels.metrics import StepMetrics
        from wingfield.kernels.separation import PARTNERS
        from wingfield.kernels.vehicle import (
            Airframe,
            VehicleArrays,
            airframe,
            polynomial_holds,
        )

        world = self.world
        runs, agents, obstacles = world.n_runs, world.n_agents, world.n_obstacles
        slots = runs * agents
        dt = world.dt
        laws = np.zeros((runs, agents), dtype=LAW)
        for law, members in world.laws:
            laws[:, members] = law_record(law, dt)
        autopilots = np.zeros((runs, agents), dtype=AUTOPILOT)
        max_bank = np.zeros(agents)
        for model, members in world.vehicles:
            autopilots[:, members] = autopilot_record(model.autopilot, dt)  # type: ignore[attr-defined]
            max_bank[members] = model.max_bank
        frame: Airframe = airframe(world.vehicles[0][0], dt)
        self.frame = frame
        state = FixedWingState(*(np.array(value, copy=True) for value in _initial(world)))
        airspeed = state.airspeed.reshape(slots)
        polynomial = np.array(
            [
                polynomial_holds(float(speed), float(max_bank[index % agents]), frame)
                for index, speed in enumerate(airspeed.tolist())
            ],
            dtype=bool,
        ).reshape(slots)
        velocity = np.ascontiguousarray(state.velocity.reshape(slots, 2))
        self._vehicles = VehicleArrays(
            np.ascontiguousarray(state.position.reshape(slots, 2)),
            np.ascontiguousarray(state.course.reshape(slots)),
            np.ascontiguousarray(state.bank.reshape(slots)),
            np.ascontiguousarray(state.roll_rate.reshape(slots)),
            velocity,
            np.ascontiguousarray(airspeed),
            np.full(slots, np.nan),
            polynomial,
        )
        radius = np.ascontiguousarray(world.radius[:, :agents].reshape(slots))
        obstacle_radius = np.ascontiguousarray(world.radius[:, agents:].reshape(runs * obstacles))
        if cutoff_tolerance is None:
            agent_cutoff = np.full(slots, np.inf)
            obstacle_cutoff = np.full(runs * obstacles, np.inf)
        else:
            group_laws = [law for law, _ in world.laws]
            # a UAV's own law decides the cutoff of the bodies it sees; take the widest
            widest = max(
                _cutoff(law, float(b), cutoff_tolerance)
                for law in group_laws
                for b in radius.tolist()
            )
            agent_cutoff = np.full(slots, widest)
            obstacle_cutoff = np.array(
                [
                    max(_cutoff(law, float(b), cutoff_tolerance) for law in group_laws)
                    for b in obstacle_radius.tolist()
                ],
                dtype=np.float64,
            ).reshape(runs * obstacles)
        self._fleet = kernel.Fleet(
            laws.reshape(slots),
            autopilots.reshape(slots),
            radius,
            agent_cutoff**2,
            np.ascontiguousarray(world.goal.reshape(slots, 2)),
            np.ascontiguousarray(world.goal_radius.reshape(slots)),
        )
        self._status = kernel.FleetStatus(
            np.ones(slots, dtype=bool),
            np.zeros(slots, dtype=bool),
            np.full(slots, np.nan),
            np.zeros(slots, dtype=bool),
            np.zeros(slots, dtype=bool),
            np.zeros(slots),
        )
        self._memory = kernel.LawMemory(np.full(slots, np.nan), np.full(slots, np.nan))
        self._tracks = kernel.ObstacleTracks(
            np.ascontiguousarray(world.obstacle_start.reshape(runs * obstacles, 2)),
            np.ascontiguousarray(world.obstacle_velocity.reshape(runs * obstacles, 2)),
            obstacle_radius,
            obstacle_cutoff**2,
            np.zeros((runs * obstacles, 2)),
            np.zeros((runs * obstacles, 2)),
        )
        self._runs = kernel.Runs(
            agents, obstacles, world.n_steps.copy(), np.zeros(runs, dtype=np.int64), dt
        )
        # the search
        largest_radius = float(np.max(radius, initial=0.0))
        fastest = float(np.max(airspeed, initial=0.0))
        travel = 2.0 * fastest * dt
        reach = largest_radius + travel
        mode = kernel.SearchMode.RUNS
        cell_size = 1.0
        skin = SKIN_STEPS * fastest * dt
        widest_cutoff = math.sqrt(float(np.max(agent_cutoff**2, initial=0.0)))
        if cutoff_tolerance is not None:
            if agents >= RANGES_FROM:
                pair_columns = [
                    "k_rep0", "gamma", "gradient", "band", "reference_radius", "near_boost",
                    "near_reach_squared", "near_slope", "repel",
                ]  # fmt: skip
                flat = laws.reshape(slots)
                uniform = bool(
                    slots > 0
                    and np.all(radius == radius[0])
                    and all(np.all(flat[column] == flat[column][0]) for column in pair_columns)
                )
                mode = kernel.SearchMode.PAIRS if uniform else kernel.SearchMode.RANGES
            else:
                mode = kernel.SearchMode.GRID
                cell_size = max(reach, widest_cutoff)
        self._book = kernel.RangeBook(
            self._vehicles.position.copy(),
            skin,
            max(widest_cutoff + skin, reach),
            np.zeros(2, dtype=np.int64),
        )
        self._search = kernel.Search(
            int(mode),
            cell_size,
            np.arange(slots, dtype=np.int64),
            np.zeros((slots, 3, 2), dtype=np.int64),
            np.zeros(1, dtype=np.int64),
            # (zeros: the pair-once pass reads up to LANES - 1 slots past the last body)
            np.zeros((6, slots + kernel.LANES - 1)),
            np.zeros((2, slots)),
            np.zeros(slots, dtype=np.int64),
        )
        self._world = kernel.World(self._runs, frame, self._fleet, self._tracks)
        self._state = kernel.State(self._vehicles, self._memory, self._status)
        bodies = agents + obstacles
        self._no_perception = kernel.Perceived(
            False,
            np.zeros((0, bodies, 2)),
            np.zeros((0, bodies, 2)),
            np.zeros((0, bodies), dtype=bool),
            np.zeros((0, bodies)),
        )
        self._metrics = StepMetrics(
            False,
            np.zeros(0, dtype=np.int64),
            np.zeros(0, dtype=np.int64),
            np.zeros((runs, 0)),
            np.zeros(slots),
            np.zeros(slots),
            np.zeros(slots, dtype=np.int64),
            np.zeros(slots),
            0.0,
        )
        # the separation check (count_violations)
        self.check_cell = 1.5 * largest_radius + travel
        self.violated_pairs: set[tuple[int, int]] = set()
        self.closest_ratio = np.full(slots, np.inf)
        self._partners = np.zeros((slots, PARTNERS), dtype=np.int64)
        self._partner_count = np.zeros(slots, dtype=np.int64)
        self._closest = np.full(slots, np.inf)
        self._previous: tuple[FloatArray, BoolArray] | None = None
        self.steps_done = 0
        self._disabled = self._check()
        self.last_command = np.zeros(slots)

    # ------------------------------------------------------------------ state, as views

    @property
    def state(self) -> FixedWingState:
        """Every UAV's state, arrays ``(B, N, ...)`` (views of the kernel's)."""
        runs, agents = self.world.n_runs, self.world.n_agents
        vehicles = self._vehicles
        return FixedWingState(
            vehicles.position.reshape(runs, agents, 2),
            vehicles.course.reshape(runs, agents),
            vehicles.bank.reshape(runs, agents),
            vehicles.roll_rate.reshape(runs, agents),
            vehicles.airspeed.reshape(runs, agents),
            vehicles.bank_command.reshape(runs, agents),
        )

    def _shaped(self, values: NDArray[Any]) -> NDArray[Any]:
        return values.reshape(self.world.n_runs, self.world.n_agents)

    @property
    def active(self) -> BoolArray:
        """``(B, N)``: the UAVs still flying toward their goals."""
        return self._shaped(self._status.active)

    @property
    def reached(self) -> BoolArray:
        """``(B, N)``."""
        return self._shaped(self._status.reached)

    @property
    def time_to_goal(self) -> FloatArray:
        """``(B, N)`` [s], NaN where not reached."""
        return self._shaped(self._status.time_to_goal)

    @property
    def steps_flown(self) -> NDArray[np.int64]:
        """``(B,)``: the steps each run flew."""
        return self._runs.steps_flown

    @property
    def alive(self) -> BoolArray:
        """The UAVs that fly the next step: active, in runs that have not ended."""
        result: BoolArray = self.active & (self.steps_done < self.world.n_steps)[:, None]
        return result

    @property
    def range_builds(self) -> int:
        """How many times the neighbour ranges were built."""
        return int(self._book.counters[1])

    @property
    def violations(self) -> int:
        """Distinct pairs that have come closer than their protected radius."""
        return len(self.violated_pairs)

    @property
    def min_separation_ratio(self) -> float:
        """The closest approach of any pair so far over its protected radius (with
        ``count_violations``; inf before any check): the least of :attr:`closest_ratio`."""
        return float(np.min(self.closest_ratio, initial=np.inf))

    def obstacle_position(self, step: int) -> FloatArray:
        """The obstacles' positions at the start of ``step`` ``(B, M, 2)`` [m]."""
        return self.world.obstacle_position(step)

    # --------------------------------------------------------------------------- flying

    def track_metrics(self, metrics: Any) -> None:
        """Accumulate the running metrics of every run into ``metrics`` (a
        :class:`wingfield.metrics.RunningMetrics` of this flight's shape), in the kernel."""
        from wingfield.kernels.metrics import StepMetrics

        slots = self._status.active.shape[0]
        self._metrics = StepMetrics(
            True,
            np.array([i for i, _ in metrics.pairs], dtype=np.int64),
            np.array([j for _, j in metrics.pairs], dtype=np.int64),
            metrics.separation,
            metrics.path_length.reshape(slots),
            metrics.max_bank.reshape(slots),
            metrics.reversals.reshape(slots),
            metrics.last_sign.reshape(slots),
            float(metrics.deadband),
        )

    def _perceived(self, step: int) -> Any:
        from wingfield.kernels.step import Perceived

        world = self.world
        if self.perception is None:
            return self._no_perception
        state = self.state
        seen = self.perception.observe(
            step,
            world.dt,
            np.concatenate((state.position, world.obstacle_position(step)), axis=1),
            np.concatenate((state.velocity, world.obstacle_velocity), axis=1),
        )
        slots = self._status.active.shape[0]
        bodies = world.n_bodies
        return Perceived(
            True,
            np.ascontiguousarray(seen.position.reshape(slots, bodies, 2)),
            np.ascontiguousarray(seen.velocity.reshape(slots, bodies, 2)),
            np.ascontiguousarray(seen.mask.reshape(slots, bodies)),
            np.ascontiguousarray(world.radius),
        )

    def _check(self) -> Any:
        from wingfield.kernels.neighbours import build_cell_grid
        from wingfield.kernels.separation import SeparationCheck

        step = self.steps_done
        if self._previous is None:
            empty = np.zeros((0, 2))
            grid = build_cell_grid(np.zeros(0), np.zeros(0), np.zeros(0, dtype=bool), 1.0)
            return SeparationCheck(
                False, empty, empty, np.zeros(0, dtype=bool), empty, empty, grid.cell_start,
                grid.order, grid.origin_x, grid.origin_y, grid.cell_size, grid.columns,
                grid.rows, self._partners, self._partner_count, self._closest,
            )  # fmt: skip
        previous, previous_active = self._previous
        grid = build_cell_grid(
            np.ascontiguousarray(previous[:, 0]),
            np.ascontiguousarray(previous[:, 1]),
            previous_active,
            self.check_cell,
        )
        return SeparationCheck(
            True,
            previous,
            self._vehicles.position.copy(),
            previous_active,
            np.ascontiguousarray(self.world.obstacle_position(step - 1)[0]),
            np.ascontiguousarray(self.world.obstacle_position(step)[0]),
            grid.cell_start,
            grid.order,
            grid.origin_x,
            grid.origin_y,
            grid.cell_size,
            grid.columns,
            grid.rows,
            self._partners,
            self._partner_count,
            self._closest,
        )

    def _collect(self, previous_active: BoolArray) -> None:
        counts = self._partner_count
        for agent in np.flatnonzero(counts):
            if counts[agent] > self._partners.shape[1]:
                raise RuntimeError(
                    f"UAV {agent} came within its protected radius of {counts[agent]} "
                    f"bodies in one step; only {self._partners.shape[1]} can be recorded"
                )
            for other in self._partners[agent, : counts[agent]]:
                self.violated_pairs.add((int(agent), int(other)))
        checked = np.where(previous_active, self._closest, np.inf)
        np.minimum(self.closest_ratio, checked, out=self.closest_ratio)

    def _fly(self, steps: int) -> int:
        import numba

        from wingfield.kernels.step import fly_steps

        check = self._check() if self._previous is not None else self._disabled
        perceived = self._perceived(self.steps_done)
        if self.count_violations:
            self._previous = (self._vehicles.position.copy(), self._status.active.copy())
        threads = numba.get_num_threads()
        wanted = self.threads
        if wanted is None and self._status.active.shape[0] < PARALLEL_FROM:
            wanted = 1
        if wanted is not None:
            wanted = min(wanted, numba.config.NUMBA_NUM_THREADS)  # type: ignore[attr-defined]
        # setting the thread count costs microseconds a call: only when it changes
        switch = wanted is not None and wanted != threads
        if wanted is not None and switch:
            numba.set_num_threads(wanted)
        try:
            reached, self._search = fly_steps(
                (self.steps_done, steps),
                self._world,
                self._state,
                (self._search, self._book),
                perceived,
                self._metrics,
                check,
            )
        finally:
            if switch:
                numba.set_num_threads(threads)
        if check.enabled:
            self._collect(check.previous_active)
        flown = int(reached) - self.steps_done
        self.last_command = np.where(self._status.moving, self._vehicles.bank_command, 0.0)
        self.steps_done = int(reached)
        return flown

    def step(self) -> StepRecord:
        """Fly one step of every run; return what it did."""
        world = self.world
        step = self.steps_done
        before = self._vehicles.position.copy().reshape(world.n_runs, world.n_agents, 2)
        self._fly(1)
        moving = self._shaped(self._status.moving).copy()
        return StepRecord(
            step=step,
            alive=moving,
            before=before,
            after=self.state.position.copy(),
            obstacles_before=world.obstacle_position(step),
            obstacles_after=world.obstacle_position(step + 1),
            bank_command=self._shaped(self.last_command).copy(),
            bank=self.state.bank.copy(),
            arrived=self._shaped(self._status.arrived & self._status.moving).copy(),
        )

    def advance(self, steps: int) -> None:
        """Fly ``steps`` steps, as many :meth:`step` calls would, to the last bit: in one
        compiled call, unless a perception or the separation check needs one per step."""
        if steps < 0:
            raise ValueError(f"steps must be at least 0, got {steps}")
        if self.perception is not None or self.count_violations:
            for _ in range(steps):
                self._fly(1)
        elif steps > 0:
            self._fly(steps)

    def finish(self) -> None:
        """Check the separation over the last step flown (each step checks the one before)."""
        if not self.count_violations or self._previous is None:
            return
        from wingfield.kernels.separation import separation_only

        check = self._check()
        separation_only(check, self._fleet.radius, self._tracks.radius)
        self._collect(check.previous_active)
        self._previous = None

    def select(self, rows: NDArray[np.intp]) -> CompiledFlight:
        """The flight of the runs ``rows`` only, as it stands (runs never interact)."""
        world = self.world
        chosen = CompiledFlight(
            world.select(rows),
            perception=None if self.perception is None else self.perception.select(rows),
            threads=self.threads,
        )
        agents = world.n_agents
        slots = (rows[:, None] * agents + np.arange(agents)[None, :]).reshape(-1)
        for mine, theirs in zip(chosen._vehicles, self._vehicles, strict=True):
            mine[...] = theirs[slots]
        for mine, theirs in zip(chosen._memory, self._memory, strict=True):
            mine[...] = theirs[slots]
        chosen._status.active[...] = self._status.active[slots]
        chosen._status.reached[...] = self._status.reached[slots]
        chosen._status.time_to_goal[...] = self._status.time_to_goal[slots]
        chosen._runs.steps_flown[...] = self._runs.steps_flown[rows]
        chosen.steps_done = self.steps_done
        return chosen


def _initial(world: World) -> FixedWingState:
    from wingfield.sim.flight import initial_state

    return initial_state(world)
