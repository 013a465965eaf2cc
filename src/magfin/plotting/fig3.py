"""Paper Fig. 3: phase-space trajectories and time series of the undamped fin."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
from matplotlib.figure import Figure
from numpy.typing import NDArray

from magfin.plotting.style import (
    CENTER,
    CYCLE,
    MM,
    PAGE,
    REFERENCE,
    SADDLE,
    new_figure,
    style,
    styled,
)

if TYPE_CHECKING:
    from magfin.studies.orbit_sets import Fig3Data


def _trend(freqs: Sequence[float] | NDArray[np.float64]) -> str:
    """What the frequencies drawn do as the amplitude grows (the paper's design softens; a
    repelling design stiffens; an almost linear one does neither)."""
    lo, hi = float(freqs[0]), float(freqs[-1])
    if abs(hi - lo) <= 5e-3 * abs(lo):
        return "frequency nearly independent of amplitude (within 0.5 %)"
    return "higher amplitude, " + ("lower" if hi < lo else "higher") + " frequency"


@styled
def plot_fig3(data: Fig3Data) -> Figure:
    """Phase portrait (x, v) with the separatrix, and x(t), for each release amplitude.

    Parameters
    ----------
    data : Fig3Data
        Output of :func:`magfin.dynamics.backbone.fig3_data`.

    Returns
    -------
    Figure
        Two axes: phase space (mm, mm/s) and time series (s, mm).
    """
    fig = new_figure(PAGE, 2.5)
    with style():
        ax_ph, ax_t = fig.subplots(1, 2, gridspec_kw={"width_ratios": [1, 1.4]})
        if data.separatrix_x.size:
            ax_ph.plot(MM * data.separatrix_x, MM * data.separatrix_v, color=REFERENCE, ls="--",
                       lw=0.8, label="separatrix")
            ax_ph.plot(MM * data.separatrix_x, -MM * data.separatrix_v, color=REFERENCE,
                       ls="--", lw=0.8)
        for i, (a, f) in enumerate(zip(data.amplitudes, data.frequency_hz, strict=True)):
            c = CYCLE[i % len(CYCLE)]
            label = f"A = {MM * a:.3g} mm, {f:.3f} Hz"
            ax_ph.plot(MM * data.x[i], MM * data.v[i], color=c)
            ax_ph.plot([MM * (data.center + a)], [0.0], "o", color=c, ms=3)
            ax_t.plot(data.t, MM * data.x[i], color=c, label=label)
        if data.saddles:  # a design without saddles (repelling magnets) has no such entry
            ax_ph.plot([MM * s for s in data.saddles], [0.0] * len(data.saddles), "x",
                       color=SADDLE, ms=5, mew=1.2, label="saddles")
        ax_ph.plot([MM * data.center], [0.0], "+", color=CENTER, ms=6, mew=1.2, label="center")
        ax_ph.set_xlabel("fin displacement x (mm)")
        ax_ph.set_ylabel("velocity v (mm/s)")
        ax_ph.set_title("phase space (released at rest)")
        ax_ph.legend(loc="upper center", ncol=3, fontsize=6, bbox_to_anchor=(0.5, -0.2))
        ax_t.axhline(MM * data.center, color=REFERENCE, lw=0.5)
        ax_t.set_xlabel("time t (s)")
        ax_t.set_ylabel("fin displacement x (mm)")
        ax_t.set_xlim(data.t[0], data.t[-1])
        ax_t.set_title(f"time series: {_trend(data.frequency_hz)}")
        ax_t.legend(loc="upper center", ncol=3, fontsize=6, bbox_to_anchor=(0.5, -0.2))
    return fig
