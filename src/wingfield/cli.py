"""The ``wingfield`` command line: a thin shell over the library.

Every subcommand lives in a module of :mod:`wingfield.commands`; this module builds the
parser from them and runs the chosen one. Heavy modules (numpy, matplotlib) are imported
inside the handlers, so ``--help`` stays fast. Bad input exits with code 2 and one line on
standard error.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence
from importlib import import_module

from wingfield.commands import COMMAND_MODULES
from wingfield.commands.common import EXIT_BAD_INPUT, InputError

__all__ = ["build_parser", "main"]


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``wingfield`` command."""
    parser = argparse.ArgumentParser(
        prog="wingfield",
        description="Reactive collision avoidance for fixed-wing UAVs: the velocity-adaptive "
        "elliptical (Cauchy) potential field, a fixed-wing simulator and the paper's scenarios.",
    )
    parser.add_argument("--version", action="version", version=_version())
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in COMMAND_MODULES:
        import_module(f"wingfield.commands.{name}").add_parser(commands)
    return parser


def _version() -> str:
    from wingfield import __version__

    return f"wingfield {__version__}"


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit code."""
    parser = build_parser()
    arguments = parser.parse_args(argv)
    handler: Callable[[argparse.Namespace], int] = arguments.handler
    from wingfield.io.schema import ScenarioError

    try:
        return handler(arguments)
    except (ScenarioError, InputError, ValueError) as error:
        print(f"wingfield: error: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except BrokenPipeError:
        # the reader went away (``wingfield run X --json | head``): nothing left to say
        sys.stderr.close()
        return 0
    except OSError as error:
        print(
            f"wingfield: error: {error.strerror or error}: {error.filename or ''}".rstrip(": "),
            file=sys.stderr,
        )
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("wingfield: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
