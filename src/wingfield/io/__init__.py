"""Files at the edge: scenario files parsed into validated objects."""

from wingfield.io.scenario_file import (
    DEFAULT_AGENT_RADIUS,
    DEFAULT_AIRSPEED,
    ScenarioError,
    apply_overrides,
    builtin_scenario_names,
    builtin_scenario_path_text,
    guidance_defaults,
    list_builtin_scenarios,
    load_scenario,
    parse_scenario,
)

__all__ = [
    "DEFAULT_AGENT_RADIUS",
    "DEFAULT_AIRSPEED",
    "ScenarioError",
    "apply_overrides",
    "builtin_scenario_names",
    "builtin_scenario_path_text",
    "guidance_defaults",
    "list_builtin_scenarios",
    "load_scenario",
    "parse_scenario",
]
