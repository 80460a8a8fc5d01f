"""The compiled two-phase step: the twin of :class:`wingfield.sim.flight.NumpyFlight`.

:func:`fly_steps` advances B independent runs of N UAVs (and M constant-velocity
obstacles each), flattened into U = B N UAV slots, by a number of steps in one compiled
call: every UAV's command from one snapshot (the law of :mod:`~wingfield.kernels.law`,
the autopilot of :mod:`~wingfield.kernels.autopilot`), then the model of
:mod:`~wingfield.kernels.vehicle` and arrival, in parallel over blocks of UAVs; then the
metrics of each run (:mod:`~wingfield.kernels.metrics`) where asked for.

Which bodies a UAV considers (:class:`Search`):

- ``RUNS``: every UAV of its run and every obstacle of its run (the exact law; the
  campaigns' batches, and small scenarios);
- ``GRID``: one run with a cutoff: the UAVs within its 3 x 3 cells of a grid of side at
  least the cutoff, built each step (small swarms); the sums follow the cells' order;
- ``RANGES``: one run with a cutoff: each UAV's slots in three rows of neighbour ranges,
  built with a skin and rebuilt once a UAV has moved half of it (large swarms);
- ``PAIRS``: ``RANGES`` where every UAV has the same radius and repulsion: each pair is
  evaluated once (the guided pair is odd: the force on the body in the later slot is minus
  the force on the earlier one), grid row by grid row: first the even rows, each with the
  pairs inside it and with the row north of it, then the odd rows. Rows of one phase write
  to disjoint slots, and each row is summed in slot order by one thread, so the result
  does not depend on the number of threads.

With :class:`Perceived` bodies (the campaigns' fault models) each UAV considers its own
tracks of its run's bodies instead, one step per call.

Runs never interact: a run's arithmetic depends only on its own arrays, in the same order
whatever the batch and the number of threads.
"""

from __future__ import annotations

from enum import IntEnum
from typing import NamedTuple

import numpy as np
from numba import prange
from numpy.typing import NDArray

from wingfield.geometry import FloatArray
from wingfield.kernels.arithmetic import RecordArray, kernel
from wingfield.kernels.autopilot import bank_command
from wingfield.kernels.law import (
    Motion,
    attraction_force,
    guidance_command,
    obstacle_repulsion,
    pair_parameters,
    repulsion_range,
)
from wingfield.kernels.metrics import StepMetrics, accumulate_run
from wingfield.kernels.neighbours import CellGrid, build_cell_grid, build_neighbour_ranges
from wingfield.kernels.pair import PairParameters, guided_pair
from wingfield.kernels.separation import SeparationCheck, separation_block
from wingfield.kernels.vehicle import Airframe, VehicleArrays, advance_block

__all__ = [
    "BLOCK",
    "LANES",
    "Fleet",
    "FleetStatus",
    "LawMemory",
    "ObstacleTracks",
    "Perceived",
    "RangeBook",
    "Runs",
    "Search",
    "SearchMode",
    "fly_steps",
]

IntArray = NDArray[np.int64]
BoolArray = NDArray[np.bool_]

#: UAVs per block of the parallel step (the model step vectorises across a block).
BLOCK = 256
#: Doubles per vector in the compiled loops (256-bit registers): the pair-once pass runs
#: its loops over whole vectors.
LANES = 4


class SearchMode(IntEnum):
    """Which bodies a UAV considers (see the module docstring)."""

    RUNS = 0
    GRID = 1
    RANGES = 2
    PAIRS = 3


class Runs(NamedTuple):
    """The shape and length of the runs: ``n_agents`` (N) and ``n_obstacles`` (M) per run,
    ``n_steps`` ``(B,)``, the steps each lasts at most, ``steps_flown`` ``(B,)``, the steps
    each flew (counted while any of its UAVs flies), and ``dt`` [s]."""

    n_agents: int
    n_obstacles: int
    n_steps: IntArray
    steps_flown: IntArray
    dt: float


class Fleet(NamedTuple):
    """What stays the same about the U UAVs: their compiled ``law`` and ``autopilot``
    (records), protected ``radius`` [m], ``cutoff_squared`` [m^2] (beyond it, the others
    ignore the UAV), ``goal`` ``(U, 2)`` and ``goal_radius`` [m]."""

    law: RecordArray
    autopilot: RecordArray
    radius: FloatArray
    cutoff_squared: FloatArray
    goal: FloatArray
    goal_radius: FloatArray


class LawMemory(NamedTuple):
    """The compiled laws' memory: the low-passed unit vector along each UAV's net force,
    ``east`` and ``north`` ``(U,)`` (NaN before the first step)."""

    east: FloatArray
    north: FloatArray


class FleetStatus(NamedTuple):
    """Which UAVs fly: ``active``, ``reached`` and ``time_to_goal`` [s] ``(U,)``;
    ``moving`` ``(U,)``: those that fly (or flew) the step; ``arrived`` and ``entry``
    ``(U,)``: which arrived within the step, and where in it (the fraction)."""

    active: BoolArray
    reached: BoolArray
    time_to_goal: FloatArray
    moving: BoolArray
    arrived: BoolArray
    entry: FloatArray


class ObstacleTracks(NamedTuple):
    """The obstacles of B runs (run ``r``'s at rows ``r M .. r M + M``): their ``start``
    ``(B M, 2)`` [m], ``velocity`` [m/s], ``radius`` [m] and ``cutoff_squared`` [m^2], and
    buffers for their positions at the start (``now``) and end (``next``) of a step."""

    start: FloatArray
    velocity: FloatArray
    radius: FloatArray
    cutoff_squared: FloatArray
    now: FloatArray
    next: FloatArray


class RangeBook(NamedTuple):
    """When the neighbour ranges of ``RANGES`` and ``PAIRS`` were built: at the positions
    ``reference`` ``(U, 2)``, with a ``skin`` [m] and a search ``radius`` [m] (cutoff plus
    skin); ``counters`` ``(2,)``: whether they are built (0 or 1) and how many times they
    were."""

    reference: FloatArray
    skin: float
    radius: float
    counters: IntArray


class Search(NamedTuple):
    """How UAVs find their bodies (:class:`SearchMode`) and the buffers it needs: the
    ``cell_size`` of ``GRID`` [m]; the neighbour ranges of ``RANGES`` and ``PAIRS``
    (``order``, ``ranges``, ``row_start`` as
    :func:`~wingfield.kernels.neighbours.build_neighbour_ranges` returns them, kept from
    step to step); the snapshot (``bodies``, rows x, y, vx, vy, radius, cutoff squared,
    ``(6, U + LANES - 1)``); and the pair sums and slots of ``PAIRS`` (``pair_sums``
    ``(2, U)``, ``slot_of`` ``(U,)``)."""

    mode: int
    cell_size: float
    order: IntArray
    ranges: IntArray
    row_start: IntArray
    bodies: FloatArray
    pair_sums: FloatArray
    slot_of: IntArray


class Perceived(NamedTuple):
    """What each UAV perceives this step (``enabled``: instead of the truth): its tracks
    of every body of its run, ``position`` and ``velocity`` ``(U, K, 2)`` and ``seen``
    ``(U, K)``, with the bodies' protected radii ``radius`` ``(B, K)``."""

    enabled: bool
    position: FloatArray
    velocity: FloatArray
    seen: BoolArray
    radius: FloatArray


class World(NamedTuple):
    """What a flight needs beside its state: ``runs``, the ``airframe``, the ``fleet`` and
    the ``obstacles``."""

    runs: Runs
    airframe: Airframe
    fleet: Fleet
    obstacles: ObstacleTracks


class State(NamedTuple):
    """What changes: the ``vehicles``, the laws' ``memory``, the ``status``."""

    vehicles: VehicleArrays
    memory: LawMemory
    status: FleetStatus


@kernel(inline=True)
def _slot_pair(
    own: Motion,
    own_cutoff_squared: float,
    span: tuple[int, int],
    index: int,
    other: Motion,
    other_cutoff_squared: float,
    b: float,
    pair: PairParameters,
) -> tuple[float, float]:
    """The guided pair force of a body on a UAV in the pair-once pass, or zero where the
    body lies beyond either's cutoff or its slot ``index`` outside ``span`` (the UAV's own
    range within the union the loop runs over)."""
    dx = own.x - other.x
    dy = own.y - other.y
    # fused: the pass waits on each pair's chain of operations more than on their number
    fx, fy = guided_pair(dx, dy, own.vx - other.vx, own.vy - other.vy, b, pair, True)
    distance_squared = dx * dx + dy * dy
    near = (
        (distance_squared <= other_cutoff_squared)
        & (distance_squared <= own_cutoff_squared)
        & (index >= span[0])
        & (index < span[1])
    )
    return (fx if near else 0.0), (fy if near else 0.0)


@kernel()
def _pair_row(grid_row: int, search: Search, pair: PairParameters, shared_radius: float) -> None:
    """The pair-once pass over one grid row: the pairs of its UAVs with the later slots of
    their row and with the row north of it, summed into ``search.pair_sums``.

    Two UAVs at a time (slots ``first_slot`` and the next one of the row): each body is
    loaded once for both, and each loop has twice the pairs to spread its fixed cost
    over. The pair forces on the two, then subtracted from the bodies: two loops, because
    a loop that both sums and scatters does not vectorise.
    """
    order = search.order
    row_start = search.row_start
    ranges = search.ranges
    body_x = search.bodies[0]
    body_y = search.bodies[1]
    body_vx = search.bodies[2]
    body_vy = search.bodies[3]
    body_cutoff_squared = search.bodies[5]
    sum_x = search.pair_sums[0]
    sum_y = search.pair_sums[1]
    # a loop's slots lie in one grid row: its scratch need not be longer than that
    longest_row = 0
    for row in range(row_start.shape[0] - 1):
        longest_row = max(longest_row, row_start[row + 1] - row_start[row])
    scratch_x = np.empty(longest_row + LANES - 1)
    scratch_y = np.empty(longest_row + LANES - 1)
    row_first = row_start[grid_row]
    row_last = row_start[grid_row + 1]
    for first_slot in range(row_first, row_last, 2):
        # a row of odd length ends with a lone UAV: the second one is the same, with
        # nothing in its ranges
        lone = first_slot + 1 == row_last
        second_slot = first_slot if lone else first_slot + 1
        agent_a = order[first_slot]
        agent_b = order[second_slot]
        own_a = Motion(
            body_x[first_slot], body_y[first_slot], body_vx[first_slot], body_vy[first_slot]
        )
        a_cutoff_squared = body_cutoff_squared[first_slot]
        own_b = Motion(
            body_x[second_slot], body_y[second_slot], body_vx[second_slot], body_vy[second_slot]
        )
        b_cutoff_squared = body_cutoff_squared[second_slot]
        push_ax = 0.0
        push_ay = 0.0
        push_bx = 0.0
        push_by = 0.0
        # the later slots of the own row, then the row to the north
        for near_row in range(1, 3):
            a_first = ranges[agent_a, near_row, 0]
            a_last = ranges[agent_a, near_row, 1]
            b_first = ranges[agent_b, near_row, 0]
            b_last = ranges[agent_b, near_row, 1]
            if near_row == 1:
                a_first = max(a_first, first_slot + 1)
                b_first = max(b_first, second_slot + 1)
            if lone:
                b_last = b_first
            a_last = max(a_last, a_first)
            b_last = max(b_last, b_first)
            # the union of the two ranges (an empty one adds nothing)
            first = min(a_first, b_first)
            last = max(a_last, b_last)
            if a_first == a_last:
                first = b_first
                last = b_last
            if b_first == b_last:
                first = a_first
                last = a_last
            a_span = (a_first - first, a_last - first)
            b_span = (b_first - first, b_last - first)
            span = max(0, last - first)
            # whole vectors only: the slots past the union are masked (``index >= high``),
            # and cheaper than a scalar remainder
            padded = (span + LANES - 1) // LANES * LANES
            # indices into the whole arrays: slices would cost a reference count each
            # (atomic, and shared by the threads)
            for index in range(padded):
                # unsigned: no negative-index wraparound, so the loads stay contiguous
                other = np.uint64(first + index)
                body = Motion(body_x[other], body_y[other], body_vx[other], body_vy[other])
                other_cutoff_squared = body_cutoff_squared[other]
                ax, ay = _slot_pair(
                    own_a, a_cutoff_squared, a_span, index, body, other_cutoff_squared,
                    shared_radius, pair,
                )  # fmt: skip
                bx, by = _slot_pair(
                    own_b, b_cutoff_squared, b_span, index, body, other_cutoff_squared,
                    shared_radius, pair,
                )  # fmt: skip
                push_ax += ax
                push_ay += ay
                push_bx += bx
                push_by += by
                scratch_x[index] = ax + bx
                scratch_y[index] = ay + by
            for index in range(span):
                sum_x[first + index] -= scratch_x[index]
                sum_y[first + index] -= scratch_y[index]
        sum_x[first_slot] += push_ax
        sum_y[first_slot] += push_ay
        if not lone:
            sum_x[second_slot] += push_bx
            sum_y[second_slot] += push_by


@kernel()
def _gather(fleet: Fleet, vehicles: VehicleArrays, status: FleetStatus, search: Search) -> None:
    """The snapshot of the bodies ``search.order`` into ``search.bodies``, and for ``PAIRS``
    the slot of each UAV and zeroed pair sums (UAVs that arrived are no longer seen)."""
    order = search.order
    bodies = search.bodies
    for slot in range(order.shape[0]):
        other = order[slot]
        bodies[0, slot] = vehicles.position[other, 0]
        bodies[1, slot] = vehicles.position[other, 1]
        bodies[2, slot] = vehicles.velocity[other, 0]
        bodies[3, slot] = vehicles.velocity[other, 1]
        bodies[4, slot] = fleet.radius[other]
        bodies[5, slot] = fleet.cutoff_squared[other] if status.active[other] else -1.0
    if search.mode == SearchMode.PAIRS:
        for slot in range(order.shape[0]):
            search.slot_of[order[slot]] = slot
            search.pair_sums[0, slot] = 0.0
            search.pair_sums[1, slot] = 0.0


@kernel()
def _block(
    block: int,
    fleet: Fleet,
    frame: Airframe,
    vehicles: VehicleArrays,
    memory: LawMemory,
    runs: Runs,
    tracks: ObstacleTracks,
    status: FleetStatus,
    search: Search,
    cells: CellGrid,
    perceived: Perceived,
) -> None:
    """The commands of one block of UAVs, then their move: a block reads only its own
    UAVs' state and the snapshot, so it can move before the others have their commands.

    Every array the loop reads is taken out of its tuple here, once: a tuple of arrays
    taken apart inside the loop would cost atomic reference counts on every UAV, shared
    by the threads. The sums follow the search mode, as the numpy law's do to rounding:
    with neighbour ranges ``((F_att + F_obstacles) + F_row0) + F_row1 + F_row2`` (or
    ``+ F_pairs``), otherwise ``F_att + (F_uavs + F_obstacles)``; perceived bodies,
    obstacles among them, ``F_att + F_perceived``.
    """
    count = status.active.shape[0]
    first = block * BLOCK
    last = min(count, first + BLOCK)
    laws = fleet.law
    autopilots = fleet.autopilot
    goal = fleet.goal
    position = vehicles.position
    velocity = vehicles.velocity
    course = vehicles.course
    airspeed = vehicles.airspeed
    bank_commands = vehicles.bank_command
    east_memory = memory.east
    north_memory = memory.north
    moving = status.moving
    active = status.active
    mode = search.mode
    ranges = search.ranges
    pair_sums = search.pair_sums
    slot_of = search.slot_of
    snapshot = search.bodies
    obstacle_position = tracks.now
    obstacle_velocity = tracks.velocity
    obstacle_radius = tracks.radius
    obstacle_cutoff_squared = tracks.cutoff_squared
    n_agents = runs.n_agents
    n_obstacles = runs.n_obstacles
    gravity = frame.gravity
    cell_start = cells.cell_start
    columns = cells.columns
    rows = cells.rows
    sensing = perceived.enabled
    seen_position = perceived.position
    seen_velocity = perceived.velocity
    seen = perceived.seen
    seen_radius = perceived.radius
    # the bodies a UAV perceives, gathered (UAVs first, arrived ones no longer seen)
    perceivable = seen_position.shape[1]
    gathered = np.empty((6, perceivable))
    gathered[5, :] = np.inf
    span_first = np.zeros(3, dtype=np.int64)
    span_last = np.zeros(3, dtype=np.int64)
    ranged = mode == SearchMode.RANGES or mode == SearchMode.PAIRS
    for agent in range(first, last):
        if not moving[agent]:
            continue
        law = laws[agent]
        own = Motion(
            position[agent, 0], position[agent, 1], velocity[agent, 0], velocity[agent, 1]
        )
        pull_x, pull_y = attraction_force(own, goal[agent, 0], goal[agent, 1], law)
        force_x = pull_x
        force_y = pull_y
        if law.repel:
            pair = pair_parameters(law)
            run = agent // n_agents
            low = run * n_obstacles
            obstacle_x = 0.0
            obstacle_y = 0.0
            if n_obstacles > 0 and not sensing:
                obstacle_x, obstacle_y = obstacle_repulsion(
                    own, low, low + n_obstacles, obstacle_position, obstacle_velocity,
                    obstacle_radius, obstacle_cutoff_squared, pair,
                )  # fmt: skip
            if ranged and not sensing:
                force_x += obstacle_x
                force_y += obstacle_y
            if mode == SearchMode.PAIRS and not sensing:
                force_x += pair_sums[0, slot_of[agent]]
                force_y += pair_sums[1, slot_of[agent]]
            else:
                bodies = snapshot
                spans = 1
                if sensing:
                    found = 0
                    here = agent - run * n_agents
                    for body in range(perceivable):
                        if body == here or not seen[agent, body]:
                            continue
                        if body < n_agents and not active[run * n_agents + body]:
                            continue
                        gathered[0, found] = seen_position[agent, body, 0]
                        gathered[1, found] = seen_position[agent, body, 1]
                        gathered[2, found] = seen_velocity[agent, body, 0]
                        gathered[3, found] = seen_velocity[agent, body, 1]
                        gathered[4, found] = seen_radius[run, body]
                        found += 1
                    bodies = gathered
                    span_first[0] = 0
                    span_last[0] = found
                elif mode == SearchMode.RANGES:
                    spans = ranges.shape[1]
                    for near_row in range(spans):
                        span_first[near_row] = ranges[agent, near_row, 0]
                        span_last[near_row] = ranges[agent, near_row, 1]
                elif mode == SearchMode.GRID:
                    column = min(
                        columns - 1, max(0, int((own.x - cells.origin_x) / cells.cell_size))
                    )
                    cell_row = min(
                        rows - 1, max(0, int((own.y - cells.origin_y) / cells.cell_size))
                    )
                    spans = 0
                    # the cells of one grid row are contiguous in the sorted bodies
                    for near_row in range(max(0, cell_row - 1), min(rows, cell_row + 2)):
                        span_first[spans] = cell_start[near_row * columns + max(0, column - 1)]
                        span_last[spans] = cell_start[
                            near_row * columns + min(columns, column + 2)
                        ]
                        spans += 1
                else:
                    span_first[0] = run * n_agents
                    span_last[0] = (run + 1) * n_agents
                push_x = 0.0
                push_y = 0.0
                for span in range(spans):
                    fx, fy = repulsion_range(
                        own, span_first[span], span_last[span], bodies[0], bodies[1],
                        bodies[2], bodies[3], bodies[4], bodies[5], pair,
                    )  # fmt: skip
                    if ranged:
                        force_x += fx
                        force_y += fy
                    else:
                        push_x += fx
                        push_y += fy
                if not ranged:
                    force_x = pull_x + (push_x + obstacle_x)
                    force_y = pull_y + (push_y + obstacle_y)
        course_command, authority, east, north = guidance_command(
            (force_x, force_y),
            (pull_x, pull_y),
            own,
            law,
            (east_memory[agent], north_memory[agent]),
        )
        bank_commands[agent] = bank_command(
            (course_command, authority),
            course[agent],
            airspeed[agent],
            autopilots[agent],
            bank_commands[agent],
            gravity,
        )
        east_memory[agent] = east
        north_memory[agent] = north
    advance_block(
        (first, last),
        vehicles,
        (fleet.goal, fleet.goal_radius),
        frame,
        (status.moving, status.arrived, status.entry),
    )


@kernel(parallel=True)
def _parallel_step(
    fleet: Fleet,
    frame: Airframe,
    vehicles: VehicleArrays,
    memory: LawMemory,
    runs: Runs,
    tracks: ObstacleTracks,
    status: FleetStatus,
    search: Search,
    cells: CellGrid,
    perceived: Perceived,
    check: SeparationCheck,
) -> None:
    """One step's commands and moves, in parallel; with ``check.enabled``, the separation
    over the previous step is scanned in the same pass.

    (The parallel loops take named tuples of arrays one level deep only, as arguments:
    the surroundings of a command are packed inside the loop.)
    """
    count = status.active.shape[0]
    if search.mode == SearchMode.PAIRS and search.order.shape[0] > 0:
        leader = search.order[0]
        if fleet.law[leader].repel:
            # one law and one radius for all: the pair's constants leave the loops
            pair = pair_parameters(fleet.law[leader])
            shared_radius = fleet.radius[leader]
            grid_rows = search.row_start.shape[0] - 1
            for phase in range(2):
                for pair_of_rows in prange((grid_rows - phase + 1) // 2):
                    _pair_row(phase + 2 * pair_of_rows, search, pair, shared_radius)
    blocks = (count + BLOCK - 1) // BLOCK
    for block in prange(blocks):
        if check.enabled:
            separation_block(
                (block * BLOCK, min(count, (block + 1) * BLOCK)),
                check,
                fleet.radius,
                tracks.radius,
            )
        _block(
            block, fleet, frame, vehicles, memory, runs, tracks, status, search, cells, perceived
        )


@kernel()
def _largest_displacement_squared(
    position: FloatArray, reference: FloatArray, active: BoolArray
) -> float:
    """``max |position - reference|^2`` over the active UAVs [m^2] (0 if none)."""
    largest = 0.0
    for agent in range(position.shape[0]):
        if active[agent]:
            dx = position[agent, 0] - reference[agent, 0]
            dy = position[agent, 1] - reference[agent, 1]
            largest = max(largest, dx * dx + dy * dy)
    return largest


@kernel()
def _searched(
    vehicles: VehicleArrays, status: FleetStatus, search: Search, book: RangeBook
) -> tuple[Search, CellGrid]:
    """The search of this step: stale ranges rebuilt (or the cell grid built), and the
    snapshot's order."""
    active = status.active
    cells = CellGrid(np.zeros(2, dtype=np.int64), np.zeros(0, dtype=np.int64), 0.0, 0.0, 1.0, 1, 1)
    if search.mode == SearchMode.RANGES or search.mode == SearchMode.PAIRS:
        stale = book.counters[0] == 0 or (
            4.0 * _largest_displacement_squared(vehicles.position, book.reference, active)
            > book.skin * book.skin
        )
        if not stale:
            return search, cells
        order, ranges, row_start = build_neighbour_ranges(
            np.ascontiguousarray(vehicles.position[:, 0]),
            np.ascontiguousarray(vehicles.position[:, 1]),
            active,
            book.radius,
        )
        book.reference[:] = vehicles.position
        book.counters[0] = 1
        book.counters[1] += 1
        fresh = Search(
            search.mode, search.cell_size, order, ranges, row_start, search.bodies,
            search.pair_sums, search.slot_of,
        )  # fmt: skip
        return fresh, cells
    if search.mode == SearchMode.GRID:
        cells = build_cell_grid(
            np.ascontiguousarray(vehicles.position[:, 0]),
            np.ascontiguousarray(vehicles.position[:, 1]),
            active,
            search.cell_size,
        )
        fresh = Search(
            search.mode, search.cell_size, cells.order, search.ranges, search.row_start,
            search.bodies, search.pair_sums, search.slot_of,
        )  # fmt: skip
        return fresh, cells
    return search, cells


@kernel()
def _start_step(step: int, world: World, status: FleetStatus) -> bool:
    """Which UAVs fly ``step`` (``status.moving``), the runs' step counts, and the
    obstacles' positions at its start and end; false when nothing flies any more."""
    runs = world.runs
    any_moving = False
    for run in range(runs.n_steps.shape[0]):
        running = False
        for agent in range(run * runs.n_agents, (run + 1) * runs.n_agents):
            status.moving[agent] = status.active[agent] and step < runs.n_steps[run]
            running = running or status.moving[agent]
        if running:
            runs.steps_flown[run] += 1
            any_moving = True
    tracks = world.obstacles
    now = step * runs.dt
    following = (step + 1) * runs.dt
    for obstacle in range(tracks.start.shape[0]):
        tracks.now[obstacle, 0] = tracks.start[obstacle, 0] + tracks.velocity[obstacle, 0] * now
        tracks.now[obstacle, 1] = tracks.start[obstacle, 1] + tracks.velocity[obstacle, 1] * now
        tracks.next[obstacle, 0] = (
            tracks.start[obstacle, 0] + tracks.velocity[obstacle, 0] * following
        )
        tracks.next[obstacle, 1] = (
            tracks.start[obstacle, 1] + tracks.velocity[obstacle, 1] * following
        )
    return any_moving


@kernel()
def _finish_step(
    step: int, world: World, state: State, metrics: StepMetrics, before: FloatArray
) -> None:
    """The step's metrics of every run (with ``metrics.enabled``), then its arrivals."""
    runs = world.runs
    status = state.status
    vehicles = state.vehicles
    if metrics.enabled:
        shape = (runs.n_agents, runs.n_obstacles)
        for run in range(runs.n_steps.shape[0]):
            accumulate_run(
                run,
                shape,
                (before, vehicles.position),
                (world.obstacles.now, world.obstacles.next),
                status.moving,
                (vehicles.bank, vehicles.bank_command),
                metrics,
            )
    for agent in range(status.active.shape[0]):
        if status.moving[agent] and status.arrived[agent]:
            status.time_to_goal[agent] = step * runs.dt + status.entry[agent] * runs.dt
            status.reached[agent] = True
            status.active[agent] = False


@kernel()
def fly_steps(
    steps: tuple[int, int],
    world: World,
    state: State,
    search: tuple[Search, RangeBook],
    perceived: Perceived,
    metrics: StepMetrics,
    check: SeparationCheck,
) -> tuple[int, Search]:
    """Fly ``steps = (first, count)``: steps ``first .. first + count`` of every run, in
    place (stopping early once no UAV flies).

    ``perceived.enabled`` (the bodies as each UAV's tracks give them) and
    ``check.enabled`` (the separation over the step before ``first``) each require
    ``count = 1``. Returns the first step not flown and the search as it stands (its
    neighbour ranges are kept for the next call).
    """
    first, count = steps
    current, book = search
    before = np.empty_like(state.vehicles.position)
    for step in range(first, first + count):
        if not _start_step(step, world, state.status):
            return step, current
        current, cells = _searched(state.vehicles, state.status, current, book)
        _gather(world.fleet, state.vehicles, state.status, current)
        before[:, :] = state.vehicles.position
        _parallel_step(
            world.fleet, world.airframe, state.vehicles, state.memory, world.runs,
            world.obstacles, state.status, current, cells, perceived, check,
        )  # fmt: skip
        _finish_step(step, world, state, metrics, before)
    return first + count, current
