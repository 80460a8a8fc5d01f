"""``wingfield field``: draw the repulsive field of one obstacle."""

from __future__ import annotations

import argparse
import math
from typing import Any

from wingfield.commands.common import check_output_file, finite_float, positive_float

__all__ = ["add_parser"]


def _command(arguments: argparse.Namespace) -> int:
    from wingfield.viz import plot_field, save_figure

    check_output_file(arguments.out)
    figure = plot_field(
        arguments.a,
        arguments.b,
        theta=math.radians(arguments.theta_deg),
        k_rep=arguments.k_rep,
        gamma=arguments.gamma,
        form=arguments.form,
    )
    path = save_figure(figure, arguments.out)
    print(f"wrote {path}")
    return 0


def add_parser(commands: Any) -> None:
    """Add the ``field`` subcommand."""
    field = commands.add_parser(
        "field",
        help="draw the repulsive field (surface, contours, force arrows)",
        description="Draw the Cauchy repulsive field of one obstacle with a fixed ellipse, "
        "like the paper's Figs. 1-2.",
    )
    field.add_argument(
        "--a",
        type=positive_float,
        default=14.0,
        help="half-axis along the direction theta [m], the paper's a (default 14, as in its "
        "Figs. 1-2, where it is the shorter axis)",
    )
    field.add_argument(
        "--b",
        type=positive_float,
        default=34.0,
        help="half-axis across theta [m], the paper's b: the protected radius (default 34)",
    )
    field.add_argument(
        "--theta-deg",
        type=finite_float,
        default=0.0,
        help="direction of the a axis, the relative velocity's [deg] (default 0)",
    )
    field.add_argument("--k-rep", type=positive_float, default=30.0, help="amplitude (default 30)")
    field.add_argument(
        "--gamma", type=positive_float, default=0.34, help="Gamma of eq. 9 (default 0.34)"
    )
    field.add_argument(
        "--form",
        choices=("gradient", "paper"),
        default="gradient",
        help="force form (default gradient)",
    )
    field.add_argument(
        "--out", default="field.png", metavar="FILE", help="image file (default field.png)"
    )
    field.set_defaults(handler=_command)
