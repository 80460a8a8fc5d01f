"""The result of a simulation: every sample of every body, as arrays."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from wingfield.geometry import FloatArray
from wingfield.sim.scenario import Scenario

__all__ = ["Trajectory"]


@dataclass(frozen=True)
class Trajectory:
    """Samples of one simulated scenario, T samples of N agents and M obstacles.

    Sample ``k`` is at ``time[k] = k dt``. The bank command at sample ``k`` is the one held
    from ``time[k]`` to ``time[k + 1]`` (the last one repeats the one before). An agent that
    reached its goal stays where it arrived with ``active`` false from the next sample on,
    and no longer counts as an obstacle for the others.

    Attributes
    ----------
    scenario : Scenario
        What was flown.
    time : ndarray, shape (T,)
        [s]
    position : ndarray, shape (T, N, 2)
        Agents' ENU positions [m].
    course : ndarray, shape (T, N)
        [rad]
    bank : ndarray, shape (T, N)
        [rad], positive for a counter-clockwise turn.
    roll_rate : ndarray, shape (T, N)
        [rad/s]
    bank_command : ndarray, shape (T, N)
        [rad]
    active : ndarray of bool, shape (T, N)
        Whether each agent is still flying toward its goal at each sample.
    obstacle_position : ndarray, shape (T, M, 2)
        [m]
    reached : ndarray of bool, shape (N,)
        Whether each agent reached its goal.
    time_to_goal : ndarray, shape (N,)
        Arrival time [s] (interpolated within the step); NaN where not reached.
    """

    scenario: Scenario
    time: FloatArray
    position: FloatArray
    course: FloatArray
    bank: FloatArray
    roll_rate: FloatArray
    bank_command: FloatArray
    active: NDArray[np.bool_]
    obstacle_position: FloatArray
    reached: NDArray[np.bool_]
    time_to_goal: FloatArray

    @property
    def n_agents(self) -> int:
        """Number of agents N."""
        return int(self.position.shape[1])

    @property
    def n_obstacles(self) -> int:
        """Number of obstacles M."""
        return int(self.obstacle_position.shape[1])

    @property
    def dt(self) -> float:
        """Simulation step [s]."""
        return self.scenario.dt

    @property
    def velocity(self) -> FloatArray:
        """Agents' velocities ``(T, N, 2)`` [m/s]."""
        speed = np.array([agent.airspeed for agent in self.scenario.agents])
        direction = np.stack((np.cos(self.course), np.sin(self.course)), axis=-1)
        result: FloatArray = speed[None, :, None] * direction
        return result

    def last_flown_sample(self, index: int) -> int:
        """Index of agent ``index``'s last sample of flight: its arrival sample, if any.

        The sample after its last active one (where it arrived), or the last sample of
        the run if it never arrived.
        """
        flying = np.flatnonzero(self.active[:, index])
        if flying.size == 0:
            return 0
        return min(int(flying[-1]) + 1, self.time.size - 1)

    @property
    def body_velocity(self) -> FloatArray:
        """Velocities of all bodies, agents first, ``(T, N + M, 2)`` [m/s]."""
        samples = self.time.size
        obstacles = np.zeros((samples, self.n_obstacles, 2))
        for index, obstacle in enumerate(self.scenario.obstacles):
            obstacles[:, index] = obstacle.velocity_at(self.time)
        return np.concatenate((self.velocity, obstacles), axis=1)

    @property
    def body_position(self) -> FloatArray:
        """Positions of all bodies, agents first, ``(T, N + M, 2)`` [m]."""
        return np.concatenate((self.position, self.obstacle_position), axis=1)
