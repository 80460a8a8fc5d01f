"""The gain-sensitivity figure: success rate and smallest separation over a grid of
``k_rep0`` and the protected radius ``b`` (see :mod:`wingfield.reports.sensitivity`).

matplotlib is imported only when the function runs.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from wingfield.geometry import FloatArray
from wingfield.viz.backend import new_figure, require_matplotlib

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.colors import Normalize
    from matplotlib.figure import Figure

__all__ = ["GainGrid", "plot_sensitivity"]


class GainGrid(Protocol):
    """What the figure shows of a gain grid (K values of ``k_rep0``, B radii, E
    encounters per cell), as :class:`wingfield.reports.sensitivity.SensitivityResult`
    holds it."""

    @property
    def k_rep0_values(self) -> FloatArray:
        """``(K,)`` [m]."""
        ...  # pragma: no cover

    @property
    def radius_values(self) -> FloatArray:
        """``(B,)`` [m]."""
        ...  # pragma: no cover

    @property
    def encounters(self) -> tuple[Any, ...]:
        """The E encounters."""
        ...  # pragma: no cover

    @property
    def success_rate(self) -> FloatArray:
        """``(K, B)``."""
        ...  # pragma: no cover

    @property
    def min_separation_ratio(self) -> FloatArray:
        """``(K, B)``."""
        ...  # pragma: no cover


#: Cell values whose colour is darker than this luminance get white text.
_DARK_LUMINANCE = 0.45
_K_LABEL = "base repulsion gain $k_{rep0}$ [m]"
_B_LABEL = "protected radius $b$ [m]"


def _luminance(colour: Any) -> float:
    red, green, blue = colour[:3]
    return float(0.2126 * red + 0.7152 * green + 0.0722 * blue)


def _heat_map(
    figure: Figure,
    ax: Axes,
    values: FloatArray,
    result: GainGrid,
    *,
    cmap: str,
    norm: Normalize,
    text_format: str,
    colourbar_label: str,
) -> None:
    matplotlib = require_matplotlib()
    colour_map = matplotlib.colormaps[cmap]
    image = ax.imshow(
        values, origin="lower", cmap=colour_map, norm=norm, aspect="auto", interpolation="nearest"
    )
    for row in range(values.shape[0]):
        for column in range(values.shape[1]):
            value = float(values[row, column])
            dark = _luminance(colour_map(norm(value))) < _DARK_LUMINANCE
            ax.text(
                column,
                row,
                format(value, text_format),
                ha="center",
                va="center",
                fontsize=8,
                color="white" if dark else "black",
                gid=f"cell:{row}:{column}",
            )
    ax.set_xticks(range(result.radius_values.size))
    ax.set_xticklabels([f"{value:g}" for value in result.radius_values])
    ax.set_yticks(range(result.k_rep0_values.size))
    ax.set_yticklabels([f"{value:g}" for value in result.k_rep0_values])
    ax.set_xlabel(_B_LABEL)
    ax.set_ylabel(_K_LABEL)
    figure.colorbar(image, ax=ax, label=colourbar_label, shrink=0.9)


def _mark(ax: Axes, result: GainGrid, k_rep0: float, radius: float) -> bool:
    """Outline the cell at (``k_rep0``, ``radius``) if the grid has it."""
    from matplotlib.patches import Rectangle

    rows = np.flatnonzero(np.isclose(result.k_rep0_values, k_rep0))
    columns = np.flatnonzero(np.isclose(result.radius_values, radius))
    if rows.size == 0 or columns.size == 0:
        return False
    ax.add_patch(
        Rectangle(
            (columns[0] - 0.5, rows[0] - 0.5),
            1.0,
            1.0,
            fill=False,
            edgecolor="black",
            linewidth=2.2,
            gid="paper_default",
        )
    )
    return True


def plot_sensitivity(
    result: GainGrid,
    *,
    marked: tuple[float, float] | None = None,
    title: str | None = None,
) -> Figure:
    """Two heat maps of a gain grid: success rate, and smallest separation over ``b``.

    Rows are the values of ``k_rep0``, columns the protected radii, in the order of the
    grid (evenly spaced cells, labelled with their values); every cell carries its value.
    The separation map is coloured diverging about 1 (red: inside ``b``).

    Parameters
    ----------
    result : GainGrid
    marked : tuple of float, optional
        ``(k_rep0 [m], b [m])`` of the cell to outline (the paper's, for the
        reproduction); nothing is outlined if the grid does not hold it.
    title : str, optional
        Default: a title naming the number of encounters per cell.

    Returns
    -------
    matplotlib.figure.Figure
        Two heat-map axes with the gids ``"success_rate"`` and ``"min_separation_ratio"``
        (each with its colour bar); the outlined cells carry the gid ``"paper_default"``.
    """
    require_matplotlib()
    from matplotlib.colors import Normalize, TwoSlopeNorm

    n_columns = result.radius_values.size
    n_rows = result.k_rep0_values.size
    width = 2.0 * (1.6 + 0.75 * n_columns) + 1.4
    height = 2.2 + 0.45 * n_rows
    figure = new_figure(figsize=(width, height), layout="constrained")
    success_ax, separation_ax = figure.subplots(1, 2)
    success_ax.set_gid("success_rate")
    separation_ax.set_gid("min_separation_ratio")

    _heat_map(
        figure,
        success_ax,
        result.success_rate,
        result,
        cmap="RdYlGn",
        norm=Normalize(vmin=0.0, vmax=1.0),
        text_format=".2f",
        colourbar_label="success rate",
    )
    success_ax.set_title("success rate (goal reached, never inside b)", fontsize=10)

    separation = result.min_separation_ratio
    finite = separation[np.isfinite(separation)]
    high = max(2.0, float(finite.max()) if finite.size else 2.0)
    low = min(0.0, float(finite.min()) if finite.size else 0.0)
    _heat_map(
        figure,
        separation_ax,
        separation,
        result,
        cmap="RdYlGn",
        norm=TwoSlopeNorm(vcenter=1.0, vmin=low, vmax=high),
        text_format=".2f",
        colourbar_label="min separation / b",
    )
    separation_ax.set_title("min separation / b over the encounters", fontsize=10)

    k_rep0, radius = marked if marked is not None else (math.nan, math.nan)
    outlined = [_mark(ax, result, k_rep0, radius) for ax in (success_ax, separation_ax)]
    heading = (
        title
        if title is not None
        else f"Gain sensitivity over {len(result.encounters)} crossing encounters per cell"
    )
    if all(outlined):
        heading += f"\n(outlined: the paper's default k_rep0 = {k_rep0:g}, b = {radius:g} m)"
    figure.suptitle(heading, fontsize=11)
    return figure
