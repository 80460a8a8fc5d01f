"""Figures of results: trajectory maps, bank-angle histories and the Cauchy field.

Plots are functions of results; each returns a :class:`matplotlib.figure.Figure` and
saves nothing (use :func:`save_figure`). matplotlib is imported only when a function
runs, never when this package is imported.
"""

from wingfield.viz.plots import plot_field, plot_roll, plot_trajectories, save_figure

__all__ = ["plot_field", "plot_roll", "plot_trajectories", "save_figure"]
