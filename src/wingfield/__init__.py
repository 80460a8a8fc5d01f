"""wingfield: reactive collision avoidance for fixed-wing UAVs.

The velocity-adaptive, elliptical (Cauchy-shaped) artificial potential field of
Srivastava and Sujit, flown on a constant-airspeed coordinated-turn model. See
``docs/architecture.md`` for the layers and where new code goes.

Examples
--------
>>> import wingfield
>>> trajectory = wingfield.simulate(wingfield.load_scenario("head-on"))
>>> summary = wingfield.scenario_metrics(trajectory)
>>> summary.all_reached, summary.violations
(True, 0)

The public names load on first use, so that ``import wingfield`` (and the command
line's ``--help``) stays fast.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

_PUBLIC = {
    "wrap_angle": "wingfield.geometry",
    "adaptive_gains": "wingfield.fields",
    "bounded_attraction": "wingfield.fields",
    "cauchy_force": "wingfield.fields",
    "cauchy_potential": "wingfield.fields",
    "khatib_force": "wingfield.fields",
    "khatib_potential": "wingfield.fields",
    "linear_attraction": "wingfield.fields",
    "orbit_course": "wingfield.fields",
    "straight_line_course": "wingfield.fields",
    "GuidanceLaw": "wingfield.guidance",
    "Observation": "wingfield.guidance",
    "GuidanceCommand": "wingfield.guidance",
    "PotentialFieldLaw": "wingfield.guidance",
    "build_law": "wingfield.guidance",
    "check_guidance_law": "wingfield.guidance",
    "VehicleModel": "wingfield.models",
    "CoordinatedTurn": "wingfield.models",
    "FixedWingState": "wingfield.models",
    "HeadingAutopilot": "wingfield.models",
    "build_vehicle": "wingfield.models",
    "check_vehicle_model": "wingfield.models",
    "AgentSpec": "wingfield.sim",
    "ObstacleSpec": "wingfield.sim",
    "Scenario": "wingfield.sim",
    "Trajectory": "wingfield.sim",
    "World": "wingfield.sim",
    "simulate": "wingfield.sim",
    "scenario_metrics": "wingfield.metrics",
    "ScenarioError": "wingfield.io",
    "load_scenario": "wingfield.io",
}

__all__ = [
    "AgentSpec",
    "CoordinatedTurn",
    "FixedWingState",
    "GuidanceCommand",
    "GuidanceLaw",
    "HeadingAutopilot",
    "Observation",
    "ObstacleSpec",
    "PotentialFieldLaw",
    "Scenario",
    "ScenarioError",
    "Trajectory",
    "VehicleModel",
    "World",
    "__version__",
    "adaptive_gains",
    "bounded_attraction",
    "build_law",
    "build_vehicle",
    "cauchy_force",
    "cauchy_potential",
    "check_guidance_law",
    "check_vehicle_model",
    "khatib_force",
    "khatib_potential",
    "linear_attraction",
    "load_scenario",
    "orbit_course",
    "scenario_metrics",
    "simulate",
    "straight_line_course",
    "wrap_angle",
]

if TYPE_CHECKING:
    from wingfield.fields import (
        adaptive_gains,
        bounded_attraction,
        cauchy_force,
        cauchy_potential,
        khatib_force,
        khatib_potential,
        linear_attraction,
        orbit_course,
        straight_line_course,
    )
    from wingfield.geometry import wrap_angle
    from wingfield.guidance import (
        GuidanceCommand,
        GuidanceLaw,
        Observation,
        PotentialFieldLaw,
        build_law,
        check_guidance_law,
    )
    from wingfield.io import ScenarioError, load_scenario
    from wingfield.metrics import scenario_metrics
    from wingfield.models import (
        CoordinatedTurn,
        FixedWingState,
        HeadingAutopilot,
        VehicleModel,
        build_vehicle,
        check_vehicle_model,
    )
    from wingfield.sim import AgentSpec, ObstacleSpec, Scenario, Trajectory, World, simulate


def __getattr__(name: str) -> Any:
    module = _PUBLIC.get(name)
    if module is None:
        raise AttributeError(f"module 'wingfield' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(__all__)
