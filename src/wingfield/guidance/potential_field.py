"""Potential-field laws: attraction plus repulsion, the course along the net force.

One guidance call turns a snapshot of the world into a course command (eqs. 2-3 of the
paper):

1. the net force ``F = F_att + sum_i F_rep,i`` on each UAV, from the attraction toward its
   goal (:mod:`wingfield.guidance.attraction`) and the repulsion of every other body
   (:mod:`wingfield.guidance.repulsion`; other UAVs are moving obstacles);
2. the course command ``psi_cmd = atan2(F_y, F_x)`` (the current course where the net
   force is exactly zero); the airspeed stays constant;
3. the authority of that command from the turn-confidence stage
   (:mod:`wingfield.guidance.confidence`), whose low-passed force direction is the law's
   only memory.

Three laws are built this way and registered (:mod:`wingfield.guidance.registry`):
``"cauchy"`` (the paper's field, the default), ``"khatib"`` (the classic field the paper
compares against) and ``"none"`` (no repulsion: the unmitigated flight of a campaign).
The heading-to-bank stage that turns the course command into a bank command belongs to
the vehicle (:mod:`wingfield.models.autopilot`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from wingfield.geometry import FloatArray, as_vectors, norm
from wingfield.guidance.attraction import Attraction
from wingfield.guidance.confidence import ForceDirection, TurnConfidence
from wingfield.guidance.protocol import GuidanceCommand, Observation, checked_observation
from wingfield.guidance.repulsion import CauchyRepulsion, KhatibRepulsion, NoRepulsion

__all__ = ["PotentialFieldLaw", "course_command"]


def course_command(force: FloatArray, course: FloatArray) -> FloatArray:
    """The course along the net force, eq. 3.

    Parameters
    ----------
    force : ndarray, shape (..., 2)
        Net force.
    course : ndarray, shape (...)
        Current course [rad]; kept where the net force is exactly zero.

    Returns
    -------
    ndarray, shape (...)
        ``atan2(F_y, F_x)`` [rad].
    """
    net = as_vectors(force, "force")
    along = np.arctan2(net[..., 1], net[..., 0])
    return np.where(norm(net) > 0.0, along, np.asarray(course, dtype=np.float64))


@dataclass(frozen=True, kw_only=True)
class PotentialFieldLaw:
    """A potential-field guidance law (see the module docstring).

    Parameters
    ----------
    method : str
        The name it is registered under (``"cauchy"``, ``"khatib"``, ``"none"``).
    attraction : Attraction
    repulsion : CauchyRepulsion or KhatibRepulsion or NoRepulsion
    confidence : TurnConfidence
    """

    method: str = "cauchy"
    attraction: Attraction = field(default_factory=Attraction)
    repulsion: CauchyRepulsion | KhatibRepulsion | NoRepulsion = field(
        default_factory=CauchyRepulsion
    )
    confidence: TurnConfidence = field(default_factory=TurnConfidence)

    @property
    def name(self) -> str:
        """The registered name: :attr:`method`."""
        return self.method

    def initial_memory(self, shape: tuple[int, ...]) -> ForceDirection:
        """No force direction yet (NaN)."""
        return ForceDirection.empty(shape)

    def forces(self, observation: Observation) -> tuple[FloatArray, FloatArray]:
        """The net force on each UAV and its attraction part, both ``(..., 2)``."""
        observation = checked_observation(observation)
        position = observation.position
        rel_pos = position[..., None, :] - observation.body_position
        rel_vel = observation.velocity[..., None, :] - observation.body_velocity
        radius = np.broadcast_to(observation.body_radius, rel_pos.shape[:-1])
        pull = self.attraction.force(position, observation.goal, observation.path_start)
        push = self.repulsion.force(rel_pos, rel_vel, radius, observation.body_mask)
        return pull + push, pull

    def command(
        self, observation: Observation, memory: ForceDirection, dt: float
    ) -> tuple[GuidanceCommand, ForceDirection]:
        """The course along the net force, with the authority of the confidence stage.

        Parameters
        ----------
        observation : Observation
        memory : ForceDirection
            From the previous call (or :meth:`initial_memory`).
        dt : float
            [s] How long the command will be held.

        Returns
        -------
        command : GuidanceCommand
        memory : ForceDirection
        """
        force, pull = self.forces(observation)
        velocity = as_vectors(observation.velocity, "velocity")
        course = course_command(force, np.arctan2(velocity[..., 1], velocity[..., 0]))
        steadiness, memory = self.confidence.track(force, memory, dt)
        authority = self.confidence.authority(force, pull, steadiness)
        return GuidanceCommand(course, authority), memory
