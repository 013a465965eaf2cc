"""Paper Fig. 4: power spectra of the undamped orbits and the backbone (inset)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from matplotlib.figure import Figure

from magfin.plotting.style import CYCLE, MM, PAGE, REFERENCE, new_figure, style, styled

if TYPE_CHECKING:
    from magfin.studies.orbit_sets import Fig4Data

#: Power spectral density axis unit: mm^2/Hz.
_PSD = MM * MM


@styled
def plot_fig4(data: Fig4Data) -> Figure:
    """Power spectra of the Fig. 3 orbits; inset: main frequency against amplitude.

    Parameters
    ----------
    data : Fig4Data
        Output of :func:`magfin.dynamics.backbone.fig4_data`.

    Returns
    -------
    Figure
        Two axes: the spectra (PSD in mm^2/Hz against Hz, log scale) and, beside them rather
        than inset (so that it can never hide a harmonic), the paper's inset: main frequency
        against amplitude.
    """
    sp = data.spectra
    fig = new_figure(PAGE, 3.1)
    with style():
        ax, ins = fig.subplots(1, 2, gridspec_kw={"width_ratios": [1.7, 1]})
        f_top = 4.5 * float(np.max(sp.exact_hz))
        keep = sp.freqs <= f_top
        for i, (a, f) in enumerate(zip(sp.amplitude, sp.frequency_hz, strict=True)):
            c = CYCLE[i % len(CYCLE)]
            ax.semilogy(sp.freqs[keep], _PSD * sp.power[i, keep], color=c,
                        label=f"A = {MM * a:.3g} mm: main component {f:.3f} Hz")
            ax.axvline(f, color=c, lw=0.5, ls=":")
        peak = float(np.max(sp.power))
        ax.set_ylim(_PSD * peak * 1e-9, _PSD * peak * 5)
        ax.set_xlim(0, f_top)
        ax.set_xlabel("frequency (Hz)")
        ax.set_ylabel("power spectral density of x (mm²/Hz)")
        ax.set_title(f"power spectra of x(t): Hann window, {sp.t_sim:.3g} s record, "
                     f"bin {sp.resolution_hz:.3g} Hz")
        ax.legend(loc="upper center", fontsize=6, ncol=1, bbox_to_anchor=(0.5, -0.2))

        bb = data.backbone
        ins.plot(MM * bb.amplitude, bb.frequency_hz, color=REFERENCE, lw=1.0,
                 label="exact (quadrature)")
        ins.errorbar(MM * data.inset.amplitude, data.inset.frequency_hz,
                     yerr=data.inset.resolution_hz / 2, fmt="s", ms=2.5, color="k", mfc="white",
                     mew=0.7, elinewidth=0.6, capsize=1.5,
                     label="spectral peak (± half bin)")
        for i, (a, f) in enumerate(zip(sp.amplitude, sp.frequency_hz, strict=True)):
            ins.plot([MM * a], [f], "o", color=CYCLE[i % len(CYCLE)], ms=3.5,
                     label="the spectra on the left" if i == 0 else None)
        for i, lim in enumerate(data.limits):
            ins.axvline(MM * lim, color=REFERENCE, lw=0.5, ls="--",
                        label="separatrix (bounded releases)" if i == 0 else None)
        ins.set_xlabel("release A from the center (mm)")
        ins.set_ylabel("main frequency (Hz)")
        ins.set_title("the paper's inset: backbone")
        ins.set_ylim(0, 1.1 * float(np.max(bb.frequency_hz)))
        ins.legend(loc="upper center", fontsize=6, bbox_to_anchor=(0.5, -0.2))
    return fig
