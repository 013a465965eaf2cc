"""The controllers compared: amplitude error, peak force and coil turns against the damping."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from magfin.plotting.style import CYCLE, PAGE, new_figure, styled

if TYPE_CHECKING:
    from magfin.studies.controller_comparison import ComparisonRow, ComparisonTable

#: Amplitude errors below this (%) are drawn on the axis: a log axis has no zero, and the
#: feedback-linearising laws reach rounding level.
ERROR_FLOOR = 1e-4

MARKERS = ("o", "s", "^", "D", "v", "P")

#: One colour per law (the style's five and a sixth), so that no two laws share one.
COLOURS = (*CYCLE, "#7f7f7f")


def _figures(r: ComparisonRow) -> tuple[float, float, float]:
    """A row's three plotted figures: amplitude error (%, floored), peak force (mN), turns."""
    return (max(100 * r.amplitude_error, ERROR_FLOOR), 1e3 * r.max_force, r.sizing.turns_safe)


def _lines(table: ComparisonTable, axes: tuple[Axes, Axes, Axes]) -> None:
    """One line per controller against Q."""
    qs = table.damping_ratios
    for i, name in enumerate(table.names):
        values = np.array([_figures(table.row(name, q)) for q in qs])
        for k, ax in enumerate(axes):
            ax.plot(qs, values[:, k], color=COLOURS[i % len(COLOURS)],
                    marker=MARKERS[i % len(MARKERS)], ms=3.5, label=name)
    for ax in axes:
        ax.set_xlabel("damping ratio Q (–)")


def _bars(table: ComparisonTable, axes: tuple[Axes, Axes, Axes]) -> None:
    """One damping ratio: one bar per controller, named on the axis, its value on top."""
    q = table.damping_ratios[0]
    names = table.names
    values = np.array([_figures(table.row(name, q)) for name in names])
    x = np.arange(len(names))
    colours = [COLOURS[i % len(COLOURS)] for i in range(len(names))]
    for k, ax in enumerate(axes):
        ax.bar(x, values[:, k], width=0.6, color=colours)
        for xi, v in zip(x, values[:, k], strict=True):
            text = (f"{v:.0f}" if k == 2 else f"≤ {ERROR_FLOOR:g}" if k == 0 and
                    v <= ERROR_FLOOR else f"{v:.3g}")
            ax.annotate(text, (xi, v), xytext=(0, 1.5), textcoords="offset points",
                        ha="center", va="bottom", fontsize=6)
        ax.set_xticks(x, list(names), rotation=35, ha="right")
        ax.set_xlim(-0.6, len(names) - 0.4)
        ax.set_xlabel(f"controller (damping ratio $Q$ = {q:g})")
        ax.grid(axis="x", visible=False)
        ax.margins(y=0.15)


@styled
def plot_controller_comparison(table: ComparisonTable) -> Figure:
    """Three panels, amplitude error (%, log), peak control force (mN, start-up included) and
    turns per coil at the current limit (log): against Q, one line per controller, or, for a
    single damping ratio, one bar per controller.

    Parameters
    ----------
    table : ComparisonTable
        :func:`magfin.studies.controller_comparison.compare_controllers`'s result.

    Returns
    -------
    matplotlib.figure.Figure
    """
    single = len(table.damping_ratios) == 1
    fig = new_figure(PAGE, 2.9 if single else 2.8)
    ax_e, ax_f, ax_n = fig.subplots(1, 3)
    axes = (ax_e, ax_f, ax_n)
    if single:
        _bars(table, axes)
    else:
        _lines(table, axes)
    ax_e.set_yscale("log")
    ax_e.set_ylabel(f"amplitude error (%, drawn ≥ {ERROR_FLOOR:g})")
    ax_e.set_title(f"steady orbit against A = {1e3 * table.amplitude:g} mm")
    ax_f.set_ylabel("peak control force (mN)")
    ax_f.set_title("peak force, start-up included")
    ax_n.set_yscale("log")
    ax_n.set_ylabel("turns per coil at the current limit")
    ax_n.set_title("coil turns needed")
    if not single:
        # beside the panels, not over the lines
        fig.legend(*ax_f.get_legend_handles_labels(), loc="outside right center")
    return fig
