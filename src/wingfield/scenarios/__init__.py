"""The built-in scenarios: one ``<name>.toml`` scenario file each.

Load them by name with :func:`wingfield.io.load_scenario`; list them with
:func:`wingfield.io.list_builtin_scenarios`. The format is described in
:mod:`wingfield.io.scenario_file`.
"""
