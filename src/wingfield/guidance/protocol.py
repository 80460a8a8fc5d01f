"""What a guidance law is: a pure map from an observation and a memory to a course command.

A law sees, for each UAV it guides, the UAV's own position, velocity, goal and the start
of its desired path, and every body around it (other UAVs and obstacles: positions,
velocities, protected radii, and a mask of those that count). It answers with a
:class:`GuidanceCommand`: the course to fly and the authority of that command (how far
the heading-to-bank stage of the vehicle should act on it, from 0 to 1), and the memory it
keeps for the next step. The law knows nothing of how the vehicle turns: banking, bank
limits and roll dynamics belong to the vehicle model (:mod:`wingfield.models`).

Shapes: the own quantities have batch axes ``(...)`` and the vector last,
``position (..., 2)``; the bodies add one axis before the vector, ``body_position
(..., K, 2)``, broadcastable against the batch axes (one shared snapshot of K bodies
may serve N UAVs as ``(1, K, 2)`` against ``(N, 2)``). Every leading axis is a batch
axis: a law must give each UAV the command it would give it alone.

:func:`check_guidance_law` is the conformance check every law of the package passes.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple, Protocol, runtime_checkable

import numpy as np

from wingfield.geometry import BoolArray, FloatArray, as_vectors, wrap_angle

__all__ = [
    "GuidanceCommand",
    "GuidanceLaw",
    "Observation",
    "check_guidance_law",
    "checked_observation",
    "memory_shapes",
]


class Observation(NamedTuple):
    """What a law sees of the world at one step (SI units, ENU frame).

    Attributes
    ----------
    position, velocity : ndarray, shape (..., 2)
        The guided UAVs' positions [m] and velocities [m/s].
    goal, path_start : ndarray, shape (..., 2)
        Their goals, and where their desired straight paths begin [m].
    body_position, body_velocity : ndarray, shape (..., K, 2)
        The bodies around them [m], [m/s].
    body_radius : ndarray, shape (..., K)
        The bodies' protected radii ``b`` [m], positive.
    body_mask : ndarray of bool, shape (..., K)
        Which bodies count for each UAV (false on the UAV itself, on UAVs that have
        arrived, on bodies not perceived).
    """

    position: FloatArray
    velocity: FloatArray
    goal: FloatArray
    path_start: FloatArray
    body_position: FloatArray
    body_velocity: FloatArray
    body_radius: FloatArray
    body_mask: BoolArray


class GuidanceCommand(NamedTuple):
    """A law's answer for each UAV.

    Attributes
    ----------
    course : ndarray, shape (...)
        The commanded course [rad], from east counter-clockwise.
    authority : ndarray, shape (...)
        In [0, 1]: the factor the heading-to-bank stage puts on the heading error (1:
        full authority; less where the law trusts its own course little, for example a
        net force that the repulsion has almost cancelled).
    """

    course: FloatArray
    authority: FloatArray


@runtime_checkable
class GuidanceLaw(Protocol):
    """The protocol of every guidance law.

    A law is an immutable, hashable value (a frozen dataclass): the simulator groups the
    UAVs that run equal laws and commands each group at once.
    """

    @property
    def name(self) -> str:
        """The registered name of the law (``"cauchy"``, ``"velocity-obstacle"``)."""
        ...  # pragma: no cover

    def initial_memory(self, shape: tuple[int, ...]) -> Any:
        """The memory of UAVs not commanded yet: a named tuple of arrays of ``shape``."""
        ...  # pragma: no cover

    def command(
        self, observation: Observation, memory: Any, dt: float
    ) -> tuple[GuidanceCommand, Any]:
        """The commands of one step and the memory for the next (``dt`` [s]: how long
        the commands will be held)."""
        ...  # pragma: no cover


def checked_observation(observation: Observation) -> Observation:
    """The observation with its vectors and radii as float64 arrays, refused if any holds
    NaN or infinity (every law reads its observation through this first: a non-finite
    input is an error, never a silent zero).

    Raises
    ------
    ValueError
        Naming the field, the first bad index and its value.
    """
    position = as_vectors(observation.position, "position")
    velocity = as_vectors(observation.velocity, "velocity")
    goal = as_vectors(observation.goal, "goal")
    path_start = as_vectors(observation.path_start, "path_start")
    body_position = as_vectors(observation.body_position, "body_position")
    body_velocity = as_vectors(observation.body_velocity, "body_velocity")
    radius = np.asarray(observation.body_radius, dtype=np.float64)
    if not np.isfinite(radius).all():
        where = tuple(int(i) for i in np.argwhere(~np.isfinite(radius))[0])
        raise ValueError(f"body_radius must be finite, got {radius[where]} at index {where}")
    return Observation(
        position, velocity, goal, path_start, body_position, body_velocity, radius,
        observation.body_mask,
    )  # fmt: skip


def memory_shapes(memory: tuple[Any, ...]) -> list[tuple[int, ...]]:
    """The shape of every array of a memory."""
    return [np.shape(value) for value in memory]


def _scene(rng: np.random.Generator, batch: int, bodies: int) -> Observation:
    position = rng.uniform(-400.0, 400.0, (batch, 2))
    heading = rng.uniform(-math.pi, math.pi, batch)
    velocity = 15.0 * np.stack((np.cos(heading), np.sin(heading)), axis=-1)
    goal = position + rng.uniform(300.0, 900.0, (batch, 1)) * np.stack(
        (np.cos(heading + 0.3), np.sin(heading + 0.3)), axis=-1
    )
    body_position = position[:, None, :] + rng.uniform(-250.0, 250.0, (batch, bodies, 2))
    body_velocity = rng.normal(0.0, 10.0, (batch, bodies, 2))
    return Observation(
        position=position,
        velocity=velocity,
        goal=goal,
        path_start=position - 50.0 * velocity / 15.0,
        body_position=body_position,
        body_velocity=body_velocity,
        body_radius=rng.uniform(10.0, 40.0, (batch, bodies)),
        body_mask=rng.random((batch, bodies)) < 0.85,
    )


def _rotated(observation: Observation, angle: float, shift: FloatArray) -> Observation:
    rotation = np.array([[math.cos(angle), -math.sin(angle)], [math.sin(angle), math.cos(angle)]])

    def turn(vectors: FloatArray) -> FloatArray:
        result: FloatArray = vectors @ rotation.T
        return result

    return observation._replace(
        position=turn(observation.position) + shift,
        velocity=turn(observation.velocity),
        goal=turn(observation.goal) + shift,
        path_start=turn(observation.path_start) + shift,
        body_position=turn(observation.body_position) + shift,
        body_velocity=turn(observation.body_velocity),
    )


def _take(observation: Observation, index: int) -> Observation:
    return Observation._make(np.asarray(item)[index : index + 1] for item in observation)


def check_guidance_law(
    law: GuidanceLaw,
    *,
    seed: int = 0,
    batch: int = 16,
    bodies: int = 5,
    steps: int = 4,
    equivariant: bool = True,
    dt: float = 0.05,
) -> None:
    """Run a law through the checks every law must pass; raise ``AssertionError`` if not.

    - the memory is a tuple of arrays of the batch shape, before and after each step;
    - every output is finite for finite inputs (random scenes, coincident bodies, a body
      flying with the UAV, no body at all), with the authority in [0, 1];
    - batch axes are batch axes: each UAV of a batch gets the command it gets alone, and
      an extra leading axis changes nothing;
    - with ``equivariant`` (laws that do not prefer a direction of the frame): rotating
      and translating the scene rotates the course and leaves the authority alone, to
      1e-9 rad.

    Parameters
    ----------
    law : GuidanceLaw
    seed : int
        Seed of the random scenes.
    batch, bodies : int
        UAVs per scene, bodies around each.
    steps : int
        Steps flown with the memory carried over.
    equivariant : bool
        Check rotation and translation equivariance (false for a law that is not, such
        as the paper's printed force form).
    dt : float
        [s]
    """
    rng = np.random.default_rng(seed)
    scene = _scene(rng, batch, bodies)
    memory = law.initial_memory((batch,))
    assert isinstance(memory, tuple), f"{law.name}: the memory must be a tuple of arrays"
    assert all(shape == (batch,) for shape in memory_shapes(memory)), (
        f"{law.name}: initial memory of shape {memory_shapes(memory)}, expected ({batch},)"
    )
    alone = [law.initial_memory((1,)) for _ in range(batch)]
    for _ in range(steps):
        command, new_memory = law.command(scene, memory, dt)
        assert np.shape(command.course) == (batch,), f"{law.name}: course shape"
        assert np.shape(command.authority) == (batch,), f"{law.name}: authority shape"
        assert np.all(np.isfinite(command.course)), f"{law.name}: course not finite"
        assert np.all((command.authority >= 0.0) & (command.authority <= 1.0)), (
            f"{law.name}: authority outside [0, 1]"
        )
        assert all(shape == (batch,) for shape in memory_shapes(new_memory)), (
            f"{law.name}: memory of shape {memory_shapes(new_memory)}"
        )
        for index in range(batch):
            single, alone[index] = law.command(_take(scene, index), alone[index], dt)
            assert all(
                np.allclose(mine, theirs[index], atol=1e-12, rtol=0.0)
                for mine, theirs in zip(single, command, strict=True)
            ), f"{law.name}: UAV {index} is commanded differently alone than in its batch"
        nested, _ = law.command(
            Observation._make(np.asarray(item)[None] for item in scene),
            type(memory)(*(np.asarray(item)[None] for item in memory)),
            dt,
        )
        assert all(
            np.allclose(deeper[0], flat, atol=1e-12, rtol=0.0)
            for deeper, flat in zip(nested, command, strict=True)
        ), f"{law.name}: an extra leading axis changes the command"
        if equivariant:
            # from a fresh memory, which holds nothing tied to the frame
            angle = float(rng.uniform(-math.pi, math.pi))
            shift = rng.uniform(-1e3, 1e3, 2)
            fresh, _ = law.command(scene, law.initial_memory((batch,)), dt)
            turned, _ = law.command(
                _rotated(scene, angle, shift), law.initial_memory((batch,)), dt
            )
            difference = wrap_angle(turned.course - fresh.course - angle)
            assert np.all(np.abs(difference) < 1e-9), (
                f"{law.name}: rotating the scene by {angle:.3f} rad does not rotate the course"
            )
            assert np.allclose(turned.authority, fresh.authority, atol=1e-9, rtol=0.0), (
                f"{law.name}: rotating the scene changes the authority"
            )
        memory = new_memory
    # degenerate geometry: a body on the UAV, a body flying with it, no body at all
    own = scene.position[:1]
    velocity = scene.velocity[:1]
    degenerate = Observation(
        position=np.repeat(own, 3, axis=0),
        velocity=np.repeat(velocity, 3, axis=0),
        goal=np.repeat(scene.goal[:1], 3, axis=0),
        path_start=np.repeat(scene.path_start[:1], 3, axis=0),
        body_position=np.stack((own, own + np.array([0.0, 60.0]), own)),
        body_velocity=np.stack((velocity, velocity, -velocity)),
        body_radius=np.full((3, 1), 30.0),
        body_mask=np.array([[True], [True], [False]]),
    )
    command, _ = law.command(degenerate, law.initial_memory((3,)), dt)
    assert np.all(np.isfinite(command.course)), f"{law.name}: degenerate scene not finite"
    assert np.all(np.isfinite(command.authority)), f"{law.name}: degenerate authority"
