"""Simulation: scenarios in, trajectories out."""

from wingfield.sim.scenario import DEFAULT_DT, AgentSpec, ObstacleSpec, Scenario
from wingfield.sim.simulate import closest_point_on_segment, simulate
from wingfield.sim.trajectory import Trajectory

__all__ = [
    "DEFAULT_DT",
    "AgentSpec",
    "ObstacleSpec",
    "Scenario",
    "Trajectory",
    "closest_point_on_segment",
    "simulate",
]
