"""Subcommands that live outside ``cli.py``, each in a module of its own.

Each module named in :data:`COMMAND_MODULES` defines ``add_parser(commands)``, which adds
its subparser to the ``argparse`` sub-parsers action ``commands`` and sets a ``handler``
default (a function of the parsed arguments returning the exit code). These modules
import only the standard library at the top, so that ``wingfield --help`` stays fast;
heavy work is imported inside the handlers.
"""

from __future__ import annotations

__all__ = ["COMMAND_MODULES"]

#: Modules (under ``wingfield.commands``) whose subcommands the CLI registers, in order.
COMMAND_MODULES: tuple[str, ...] = ("reproduce", "campaign", "bench")
