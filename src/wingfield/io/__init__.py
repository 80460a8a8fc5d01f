"""Files at the edge: scenario and campaign files parsed into validated objects, results
written out.

- :mod:`~wingfield.io.schema`: the file keys, units and errors, from the classes'
  declarations;
- :mod:`~wingfield.io.scenario_file`, :mod:`~wingfield.io.campaign_file`: the two file
  kinds, and the built-in scenarios;
- :mod:`~wingfield.io.results`: metrics as JSON, trajectories as CSV or Parquet.
"""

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
    vehicle_defaults,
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
    "vehicle_defaults",
]
