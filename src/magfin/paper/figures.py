"""The paper's figures by name: each entry computes its data and hands it to a plot function.

``DRAW[name](design)`` returns a :class:`Drawn`: the matplotlib Figure, the data drawn (curves
and points, for ``NAME.json`` beside the figure) and a sentence on what the figure shows for the
design. ``FIGURES[name](design)`` is its Figure alone. :func:`write_figure` saves a figure as PNG
and SVG. Computation lives in the analysis modules, drawing in :mod:`magfin.plotting`; this
module only connects them.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

import numpy as np

from magfin.design import Design

if TYPE_CHECKING:
    from matplotlib.figure import Figure  # only drawn figures are typed; matplotlib loads late


@dataclass(frozen=True, eq=False)
class Drawn:
    """A figure, the data it draws (JSON-ready, SI units) and what it says about the design.

    Parameters
    ----------
    figure : matplotlib.figure.Figure
        The figure.
    data : dict of str to Any
        The data it draws, JSON-ready, SI.
    says : str
        What it says about the design.
    amplitudes : tuple of float, m
        The release amplitudes drawn, if any.
    """

    figure: Figure
    data: dict[str, Any]
    says: str = ""
    amplitudes: tuple[float, ...] = ()


Maker = Callable[[Design], Drawn]


def write_figure(fig: Figure, out_dir: Path, name: str, *, option: str = "--out") -> list[Path]:
    """Save ``fig`` as ``name.png`` and ``name.svg`` in ``out_dir`` (created if missing), each
    through :func:`magfin.io.writers.write_file`; return the paths. Both come from one layout
    (:func:`magfin.plotting.render.render`).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.
    out_dir : Path
        Folder to write into.
    name : str
        File stem.
    option : str
        The option that named the folder, for messages.

    Returns
    -------
    list of Path
    """
    from magfin.io.writers import write_file
    from magfin.plotting.render import render

    out_dir.mkdir(parents=True, exist_ok=True)
    png, svg = render(fig)
    return [write_file(out_dir / f"{name}.png", png, option=option),
            write_file(out_dir / f"{name}.svg", svg, option=option)]


def _list(a: Any) -> Any:
    return np.asarray(a, dtype=float).tolist()


def draw_fig1(design: Design) -> Drawn:
    """The set-up drawn from the design: beam, supports, fin magnet, fixed magnets and coils.

    Parameters
    ----------
    design : Design
        The design.

    Returns
    -------
    Drawn
    """
    import dataclasses

    from magfin.dynamics.equilibria import analyse
    from magfin.plotting.fig1 import plot_schematic
    from magfin.studies.schematic import schematic

    g = schematic(design, analyse(design.model()))
    return Drawn(plot_schematic(g), dataclasses.asdict(g))


def draw_fig2(design: Design) -> Drawn:
    """The fixed-point polynomial (eq. (6); F(x)/k for an asymmetric design or alpha != 4) and
    phase portraits for three c/k.

    Parameters
    ----------
    design : Design
        The design.

    Returns
    -------
    Drawn
    """
    from magfin.plotting.fig2 import plot_fig2
    from magfin.studies.portraits import fig2_data

    model = design.model()
    data = fig2_data(model)
    out = data.to_dict()
    for p, d in zip(data.panels, out["panels"], strict=True):
        d["x"], d["polynomial_over_k"] = _list(p.x), _list(p.poly)
    own = data.panels[0]
    kinds = ", ".join(f"{fp.kind} at {1e3 * fp.x:+.3g} mm" for fp in own.fixed)
    crit = "x0^5/8" if data.paper_form else "(where the center disappears, magnets scaled together)"
    says = f"its own c/k is {own.relative:.3g} of the critical ratio {crit} (panel b): {kinds}."
    return Drawn(plot_fig2(data), out, says)


def draw_fig3(design: Design) -> Drawn:
    """Undamped orbits released at rest from 1, 2 and 3 mm off the center (or from 0.3, 0.6, 0.9
    of the largest release that stays bounded and clear of the magnets).

    Parameters
    ----------
    design : Design
        The design.

    Returns
    -------
    Drawn
    """
    from magfin.paper.document import trend
    from magfin.studies.orbit_sets import fig3_data, figure_amplitudes

    model = design.model()
    amps = figure_amplitudes(model, design.contact)
    d = fig3_data(model, amps, contact_distance=design.contact)
    data = {"center": d.center, "saddles": list(d.saddles), "amplitudes": _list(d.amplitudes),
            "frequency_hz": _list(d.frequency_hz), "t": _list(d.t), "x": _list(d.x),
            "v": _list(d.v), "separatrix_x": _list(d.separatrix_x),
            "separatrix_v": _list(d.separatrix_v)}
    says = (trend(list(d.frequency_hz), "the frequency", "Hz") + " as the release grows from "
            f"{1e3 * d.amplitudes[0]:.3g} to {1e3 * d.amplitudes[-1]:.3g} mm off the center "
            f"x* = {1e3 * d.center:+.3g} mm.")
    from magfin.plotting.fig3 import plot_fig3

    return Drawn(plot_fig3(d), data, says, tuple(amps))


def draw_fig4(design: Design) -> Drawn:
    """Power spectra of the Fig. 3 orbits (20 s records), backbone inset.

    Parameters
    ----------
    design : Design
        The design.

    Returns
    -------
    Drawn
    """
    from magfin.studies.orbit_sets import fig4_data, figure_amplitudes

    model = design.model()
    amps = figure_amplitudes(model, design.contact)
    d = fig4_data(model, amps, contact_distance=design.contact)
    sp = d.spectra
    keep = sp.freqs <= 4.5 * float(np.max(sp.exact_hz))
    data = {"amplitudes": _list(sp.amplitude), "main_frequency_hz": _list(sp.frequency_hz),
            "exact_frequency_hz": _list(sp.exact_hz), "resolution_hz": sp.resolution_hz,
            "freqs_hz": _list(sp.freqs[keep]), "psd_m2_per_hz": _list(sp.power[:, keep]),
            "inset_amplitudes": _list(d.inset.amplitude),
            "inset_frequency_hz": _list(d.inset.frequency_hz),
            "backbone_amplitudes": _list(d.backbone.amplitude),
            "backbone_frequency_hz": _list(d.backbone.frequency_hz),
            "separatrix_limits": list(d.limits)}
    err = np.max(np.abs(sp.frequency_hz - sp.exact_hz))
    says = ("main components " + ", ".join(f"{f:.3f}" for f in sp.frequency_hz)
            + f" Hz, within {err:.2g} Hz of the exact frequencies (bin {sp.resolution_hz:.3g} "
            "Hz).")
    from magfin.plotting.fig4 import plot_fig4

    return Drawn(plot_fig4(d), data, says, tuple(amps))


def draw_fig5(design: Design) -> Drawn:
    """Center and saddles against Delta c and against a constant solenoid bias.

    Parameters
    ----------
    design : Design
        The design.

    Returns
    -------
    Drawn
    """
    from magfin.plotting.fig5 import plot_fig5
    from magfin.studies.branches import fig5_data

    d = fig5_data(design.model())
    data = d.to_dict()
    folds = ", ".join(f"{f['sweep']} = {f['value']:+.3f} (x* = {1e3 * f['x']:+.3g} mm)"
                      for f in data["folds"])
    says = ("the center meets a saddle at " + folds + "." if folds else
            "the center meets no saddle in the range drawn.")
    return Drawn(plot_fig5(d), data, says)


def draw_fig6(design: Design) -> Drawn:
    """The PID from x(0) in {A, 0.5 A, 1.25 A} at rest, Q = 0 and Q = 0.5.

    Parameters
    ----------
    design : Design
        The design.

    Returns
    -------
    Drawn
    """
    from magfin.control import DEFAULT_AMPLITUDE
    from magfin.paper.tables import PAPER_DAMPING_RATIOS
    from magfin.studies.solenoid import turns_versus_damping

    table = turns_versus_damping(design, DEFAULT_AMPLITUDE,
                                 damping_ratios=PAPER_DAMPING_RATIOS)
    return fig6_from_rows([(r.damping_ratio, r.runs) for r in table.rows])


def fig6_from_rows(rows: list[tuple[float, Any]]) -> Drawn:
    """Fig. 6 from closed-loop runs already made, ``(damping_ratio, runs)`` per row.

    Parameters
    ----------
    rows : list of (float, sequence of ControlRun)
        Damping ratio (-) and its runs, per row.

    Returns
    -------
    Drawn
    """
    from magfin.plotting.fig6 import plot_fig6

    data = {"rows": [{"damping_ratio": q, "runs": [
        {"t": _list(r.t[::4]), "x": _list(r.x[::4]), "v": _list(r.v[::4]),
         "x_d": _list(r.x_d[::4]), "v_d": _list(r.v_d[::4]),
         "max_error_last": r.metrics.max_error_last} for r in runs]} for q, runs in rows]}
    says = "; ".join(f"Q = {q:g}: steady error at most "
                     f"{1e3 * max(r.metrics.max_error_last for r in runs):.3g} mm"
                     for q, runs in rows) + " (last reference periods)."
    return Drawn(plot_fig6(rows), data, says)


def draw_stability_map(design: Design) -> Drawn:
    """Regions of fixed points in (x0, c/k), (fin thickness, x0) and (Delta c/c, b/c), with the
    fold and pitchfork curves of two-parameter continuation and the design's own point.

    Parameters
    ----------
    design : Design
        The design.

    Returns
    -------
    Drawn
    """
    from magfin.plotting.stability_figs import plot_stability_map
    from magfin.studies.maps import stability_figure

    d = stability_figure(design)
    m = d.margins
    parts = []
    if m.strength is not None:
        parts.append(f"the center is lost when the magnets grow {m.strength:.4g}x stronger (or "
                     "the spring as much softer)")
    if m.gap is not None:
        parts.append(f"or when the magnets close in to {m.gap:.4g} of their distance from the "
                     "fin")
    if m.thickness is not None:
        parts.append(f"or the fin is thinner than {1e3 * m.thickness:.4g} mm (it is "
                     f"{1e3 * (design.fin.thickness or 0.0):.4g} mm)")
    if not m.has_center:
        says = ("the design (star) has no center: it lies outside the region with a center and "
                "two saddles, and the map shows which way to move it.")
    else:
        says = (", ".join(parts) + "." if parts else
                "the center survives over the ranges drawn.")
    if d.skipped:
        says += " Left out: " + "; ".join(d.skipped) + "."
    return Drawn(plot_stability_map(d.panels), d.to_dict(), says)


def draw_forced_response(design: Design) -> Drawn:
    """Steady amplitude (mm) against drive frequency (Hz) for three drive forces, stable solid,
    unstable dashed, folds and jumps marked, over the backbone.

    Parameters
    ----------
    design : Design
        The design (with a center).

    Returns
    -------
    Drawn
    """
    from magfin.plotting.response_figs import plot_response
    from magfin.studies.response_curves import designer_text, response_figure

    d = response_figure(design)
    return Drawn(plot_response(d.curves, d.backbone, reach=d.reach), d.to_dict(),
                 designer_text(d))


#: The paper's figures by name: each maker takes a design and returns figure, data and summary.
DRAW: Mapping[str, Maker] = MappingProxyType({
    "fig1": draw_fig1, "fig2": draw_fig2, "fig3": draw_fig3, "fig4": draw_fig4,
    "fig5": draw_fig5, "fig6": draw_fig6, "stability_map": draw_stability_map,
    "forced_response": draw_forced_response})


def _figure_only(maker: Maker) -> Callable[[Design], Figure]:
    def make(design: Design) -> Figure:
        return maker(design).figure
    make.__doc__ = maker.__doc__
    return make


#: The paper's figures by name, for ``magfin figure NAME``: each maker returns the Figure.
FIGURES: Mapping[str, Callable[[Design], Figure]] = MappingProxyType(
    {name: _figure_only(m) for name, m in DRAW.items()})
