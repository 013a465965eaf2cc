"""The dipole law against the exact coaxial force: force and relative error against position."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from matplotlib.figure import Figure

from magfin.plotting.style import CYCLE, MM, PAGE, REFERENCE, new_figure, styled

if TYPE_CHECKING:
    from magfin.studies.forces import ForceComparison


@styled
def plot_dipole_error(data: ForceComparison) -> Figure:
    """Two panels over the fin position (mm): both forces (mN), and dipole/exact - 1 (%).

    The force axis is symmetric-logarithmic (the force spans four decades between the center and
    contact). The ratio is drawn only where the total is at least a tenth of the sum of the
    magnets' own forces: where their pulls cancel (about the center) it means nothing.

    Parameters
    ----------
    data : ForceComparison
        :func:`magfin.studies.forces.force_comparison`'s result (positions m, forces N).

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig = new_figure(PAGE, 2.8)
    ax_f, ax_e = fig.subplots(1, 2)
    ax_f.plot(MM * data.x, 1e3 * data.exact, color=CYCLE[0], label="exact (coaxial cylinders)")
    ax_f.plot(MM * data.x, 1e3 * data.dipole, color=CYCLE[1], ls="--",
              label="point dipoles (paper eq. 2)")
    ax_f.axhline(0, color=REFERENCE, lw=0.5)
    ax_f.set_yscale("symlog", linthresh=1.0)
    ax_f.set_xlabel("fin position x (mm)")
    ax_f.set_ylabel("magnets' axial force on the fin (mN)")
    ax_f.set_title("the fixed magnets' force on the fin magnet")
    ax_f.legend(loc="upper left")
    err = np.where(np.abs(data.exact) >= 0.1 * data.magnitude, data.relative_error, np.nan)
    ax_e.plot(MM * data.x, 100 * err, color=CYCLE[2])
    ax_e.axhline(0, color=REFERENCE, lw=0.5)
    ax_e.set_xlabel("fin position x (mm)")
    ax_e.set_ylabel("dipole / exact − 1 (%)")
    ax_e.set_title(f"the dipole law's error (range ends at contact, {MM * data.contact:g} mm)")
    return fig
