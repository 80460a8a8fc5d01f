"""Subcommands that live outside ``cli.py``, each in a module of its own.

Each module named in :data:`COMMAND_MODULES` defines ``add_parser(commands)``, which adds
its subparser to the ``argparse`` sub-parsers action ``commands`` and sets a ``handler``
default (a function of the parsed arguments returning the exit code). These modules
import only the standard library at the top, so that ``wingfield --help`` stays fast;
heavy work is imported inside the handlers.
"""

from __future__ import annotations

import argparse

__all__ = ["COMMAND_MODULES", "worker_count"]

#: Modules (under ``wingfield.commands``) whose subcommands the CLI registers, in order.
COMMAND_MODULES: tuple[str, ...] = ("reproduce", "campaign", "bench")


def worker_count(text: str) -> int:
    """``argparse`` type of a ``--workers`` option: a whole number, at least 1."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a whole number: {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {text!r}")
    return value
