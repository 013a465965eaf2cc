"""The paper's figures by name: each entry computes its data and hands it to a plot function.

``FIGURES[name](design, model)`` returns a matplotlib Figure; :func:`write_figure` saves it as PNG and SVG.
Computation lives in the analysis modules, drawing in :mod:`magfin.plotting`; this module only
connects them.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from matplotlib.figure import Figure

from magfin.design import Design
from magfin.model import Model
from magfin.plotting.style import style

FigureMaker = Callable[[Design, Model], Figure]

FIGURES: dict[str, FigureMaker] = {}


def register(name: str) -> Callable[[FigureMaker], FigureMaker]:
    """Decorator adding a figure maker under ``name``."""
    def deco(f: FigureMaker) -> FigureMaker:
        FIGURES[name] = f
        return f
    return deco


def write_figure(fig: Figure, out_dir: Path, name: str) -> list[Path]:
    """Save ``fig`` as ``name.png`` and ``name.svg`` in ``out_dir``; return the paths."""
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    with style():
        for ext in ("png", "svg"):
            p = out_dir / f"{name}.{ext}"
            fig.savefig(p)
            paths.append(p)
    return paths


@register("fig3")
def fig3(design: Design, model: Model) -> Figure:
    """Paper Fig. 3: undamped orbits released at rest from 1, 2 and 3 mm off the center (or from
    0.3, 0.6, 0.9 of the separatrix distance where 3 mm does not fit)."""
    from magfin.backbone import fig3_data, figure_amplitudes

    return fig3_data(model, figure_amplitudes(model), contact_distance=design.contact).plot()


@register("fig4")
def fig4(design: Design, model: Model) -> Figure:
    """Paper Fig. 4: power spectra of the Fig. 3 orbits (20 s records), backbone inset."""
    from magfin.backbone import fig4_data, figure_amplitudes

    return fig4_data(model, figure_amplitudes(model), contact_distance=design.contact).plot()
