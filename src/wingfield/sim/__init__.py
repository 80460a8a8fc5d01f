"""Simulation: scenarios and worlds in, trajectories and step records out.

- :mod:`~wingfield.sim.scenario`: :class:`Scenario`, :class:`AgentSpec`,
  :class:`ObstacleSpec`, validated;
- :mod:`~wingfield.sim.world`: the :class:`World` every engine flies (a scenario, or a
  batch of campaign encounters);
- :mod:`~wingfield.sim.perception`: what the UAVs perceive (the truth, or faulty tracks);
- :mod:`~wingfield.sim.flight`: the one two-phase step on the numpy engine;
- :mod:`~wingfield.sim.compiled`: the same step on the compiled backend;
- :mod:`~wingfield.sim.simulate`: :func:`simulate`, which flies a scenario on an engine
  and records its :class:`Trajectory`.
"""

from wingfield.sim.flight import NumpyFlight, StepRecord
from wingfield.sim.scenario import DEFAULT_DT, AgentSpec, ObstacleSpec, Scenario
from wingfield.sim.simulate import ENGINES, EngineError, choose_engine, simulate, start_flight
from wingfield.sim.trajectory import Trajectory
from wingfield.sim.world import World

__all__ = [
    "DEFAULT_DT",
    "ENGINES",
    "AgentSpec",
    "EngineError",
    "NumpyFlight",
    "ObstacleSpec",
    "Scenario",
    "StepRecord",
    "Trajectory",
    "World",
    "choose_engine",
    "simulate",
    "start_flight",
]
