"""Lazy access to matplotlib: nothing here imports it until a figure is asked for.

Figures are created as plain :class:`matplotlib.figure.Figure` objects with an Agg
(non-interactive, file-only) canvas. They never go through :mod:`matplotlib.pyplot`, so
plotting works headless, in threads and on servers, and never switches the backend a user
chose for their own session. A notebook still shows a returned figure inline.
"""

from __future__ import annotations

from types import ModuleType
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["new_figure", "require_matplotlib"]

_INSTALL_HINT = "wingfield.viz needs matplotlib: pip install 'matplotlib>=3.8'"


def require_matplotlib() -> ModuleType:
    """Import and return :mod:`matplotlib`, or fail with a one-line install hint.

    Raises
    ------
    ModuleNotFoundError
        If matplotlib is not installed.
    """
    try:
        import matplotlib
    except ModuleNotFoundError as error:  # pragma: no cover - matplotlib is a dependency
        raise ModuleNotFoundError(_INSTALL_HINT) from error
    return matplotlib


def new_figure(**kwargs: Any) -> Figure:
    """A new figure on an Agg canvas; keyword arguments go to ``matplotlib.figure.Figure``."""
    require_matplotlib()
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    figure = Figure(**kwargs)
    FigureCanvasAgg(figure)
    return figure
