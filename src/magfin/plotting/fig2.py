"""Fig. 2: the fixed-point polynomial for three c/k beside the phase portraits."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from magfin.dynamics.equilibria import FixedPoint
from magfin.plotting.style import (
    CENTER,
    MM,
    PAGE,
    REFERENCE,
    SADDLE,
    new_figure,
    styled,
    superscript,
)
from magfin.studies.portraits import Fig2Data

_MULTIPLE = {2: "double", 3: "triple", 4: "quadruple"}


def _what(fixed: tuple[FixedPoint, ...]) -> str:
    """The panel's fixed points in words: "saddle, center, saddle" counts, a multiple root named."""
    multiple = [fp for fp in fixed if fp.multiplicity > 1]
    if len(fixed) == 1 and multiple:
        return f"one {_MULTIPLE.get(fixed[0].multiplicity, 'multiple')} fixed point"
    kinds = sorted((fp.kind for fp in fixed), key=lambda k: k != "center")
    counts = {k: kinds.count(k) for k in kinds}
    return ", ".join((f"{n} {k}s" if n > 1 else k) for k, n in counts.items())


_MARK = {"center": ("*", CENTER), "saddle": ("*", SADDLE), "degenerate": ("*", "k")}


def _sense(data: Fig2Data, relative: float) -> str:
    """' (repelling)' / ' (attracting)' when a repelling design is drawn beside attracting
    cases (the critical ratio exists only for attracting magnets), else ''."""
    if all(p.relative > 0 for p in data.panels):
        return ""
    return " (repelling)" if relative < 0 else " (attracting)"


@styled
def plot_fig2(data: Fig2Data) -> Figure:
    """Left: x [8 c x0 (x^2 + x0^2) - k (x^2 - x0^2)^4]/k against x, one curve per c/k, fixed
    points starred. Right: one phase portrait per c/k; the separatrix (bold) bounds the closed
    orbits.

    Parameters
    ----------
    data : Fig2Data
        :func:`magfin.studies.portraits.fig2_data`'s result.

    Returns
    -------
    matplotlib.figure.Figure
    """
    n = len(data.panels)
    fig = new_figure(PAGE, 1.55 * n + 0.4)
    grid = fig.add_gridspec(n, 2, width_ratios=(1.0, 1.0))
    poly_ax = fig.add_subplot(grid[:, 0])
    # eq. (6)/k in units of x0^9; the force balance F(x)/k in mm
    scale = data.x0**9 if data.paper_form else 1.0 / MM
    unit = "m" + superscript(f"{data.alpha + 1:g}")
    for i, p in enumerate(data.panels):
        color = f"C{i}"
        label = f"{p.relative:.2f}× crit.{_sense(data, p.relative)} ({p.c_over_k:.3g} {unit})"
        poly_ax.plot(p.x * MM, p.poly / scale, color=color, label=label)
        for fp in p.fixed:
            # every curve has a fixed point at the origin: nested stars of clearly different
            # sizes (largest first, underneath) keep all three visible
            at_origin = abs(fp.x) <= 1e-9 * data.x0
            poly_ax.plot(fp.x * MM, 0.0, marker="*", ms=(17 - 5 * i) if at_origin else 10,
                         color=color, mec="k", mew=0.4, zorder=5 + i, ls="none")
        ax = fig.add_subplot(grid[i, 1])
        x_mm, v_mm = p.x * MM, p.v * MM
        if len(p.levels):
            ax.contour(x_mm, v_mm, p.energy_well, levels=np.sort(p.levels), colors=color,
                       linewidths=0.7, negative_linestyles="solid")
        if p.separatrix is not None:
            ax.contour(x_mm, v_mm, p.energy, levels=[p.separatrix], colors="k", linewidths=1.3,
                       negative_linestyles="solid")
        # orbits outside the separatrix: the fin leaves towards a magnet
        if p.separatrix is not None:
            hi = np.nanmax(p.energy)
            outer = p.separatrix + (hi - p.separatrix) * np.array([0.15, 0.4])
            ax.contour(x_mm, v_mm, p.energy, levels=outer, colors=REFERENCE, linewidths=0.5,
                       linestyles="dotted", negative_linestyles="dotted")
        for fp in p.fixed:
            mk, col = _MARK.get(fp.kind, ("*", "k"))
            ax.plot(fp.x * MM, 0.0, marker=mk, ms=8, color=col, mec="k", mew=0.4, ls="none",
                    zorder=5)
        what = _what(p.fixed)
        if not data.paper_form and abs(p.relative - 1) < 1e-6 and len(p.fixed) > 1:
            # at the fold the center and a saddle coincide to the bisection's precision
            what = "the center meets a saddle (fold)"
        ax.set_title(f"({'bcdefg'[i]}) {p.relative:.2f}× crit.{_sense(data, p.relative)}: {what}",
                     loc="left")
        ax.set_ylabel("v (mm/s)")
        if i == n - 1:
            ax.set_xlabel("x (mm)")
        else:
            ax.tick_params(labelbottom=False)
    poly_ax.axhline(0.0, color=REFERENCE, lw=0.6)
    poly_ax.set_xlabel("fin-magnet displacement x (mm)")
    if data.paper_form:
        poly_ax.set_ylabel(r"$x\,[8(c/k)x_0(x^2+x_0^2)-(x^2-x_0^2)^4]\;/\;x_0^9$")
    else:
        poly_ax.set_ylabel("force balance F(x)/k (mm)")
    poly_ax.plot([], [], "*", color="0.6", mec="k", mew=0.4, ms=8, ls="none",
                 label="fixed points (nested at x = 0)" if data.paper_form else "fixed points")
    poly_ax.legend(loc="lower right", frameon=False,
                   title="c/k" if data.varied == "c/k" else "magnet strength (dipole-equiv. c/k)")
    if data.paper_form:
        lim = np.nanmax(np.abs([p.poly / scale for p in data.panels]))
    else:  # F/k blows up at the magnets; the zeros lie where it is of the order of x
        lim = 0.6 * MM * float(np.max(np.abs(data.panels[0].x)))
    poly_ax.set_ylim(-lim * 1.05, lim * 1.05)
    poly_ax.set_title("(a) fixed-point polynomial, eq. (6)" if data.paper_form else
                      "(a) F(x)/k: its zeros are the roots of eq. (3)", loc="left")
    return fig
