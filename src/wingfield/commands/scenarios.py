"""``wingfield scenarios``: list the built-in scenarios."""

from __future__ import annotations

import argparse
from typing import Any

from wingfield.commands.common import print_json

__all__ = ["add_parser"]


def _command(arguments: argparse.Namespace) -> int:
    from wingfield.io import list_builtin_scenarios

    scenarios = list_builtin_scenarios()
    if arguments.json:
        print_json(scenarios)
    else:
        width = max(len(entry["name"]) for entry in scenarios)
        for entry in scenarios:
            print(f"{entry['name'].ljust(width)}  {entry['description']}")
    return 0


def add_parser(commands: Any) -> None:
    """Add the ``scenarios`` subcommand."""
    listing = commands.add_parser(
        "scenarios",
        help="list the built-in scenarios",
        description="List the built-in scenarios, by name with a line of description each; "
        "any of the names can be given to wingfield run.",
    )
    listing.add_argument(
        "--json", action="store_true", help="print a JSON list of {name, description}"
    )
    listing.set_defaults(handler=_command)
