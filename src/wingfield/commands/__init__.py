"""The subcommands of the ``wingfield`` command line, each in a module of its own.

Each module named in :data:`COMMAND_MODULES` defines ``add_parser(commands)``, which adds
its subparser to the ``argparse`` sub-parsers action ``commands`` and sets a ``handler``
default (a function of the parsed arguments returning the exit code). These modules
import only the standard library at the top, so that ``wingfield --help`` stays fast;
heavy work is imported inside the handlers. :mod:`~wingfield.commands.common` holds what
they share.
"""

from __future__ import annotations

__all__ = ["COMMAND_MODULES"]

#: Modules (under ``wingfield.commands``) whose subcommands the CLI registers, in order.
COMMAND_MODULES: tuple[str, ...] = (
    "scenarios",
    "run",
    "field",
    "demo",
    "reproduce",
    "campaign",
    "bench",
)
