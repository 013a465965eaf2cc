"""Data of the stability-map figure: where a design keeps its center, in two parameters at once.

Each panel is a :class:`magfin.studies.stabilitymap.StabilityMap`: its regions labelled on a grid
(:func:`magfin.dynamics.equilibria.fixed_points` per cell) and its fold and pitchfork curves traced
by two-parameter continuation. The curves are exact; the grid is coarse (each cell is a fixed-point
search). :func:`region_raster` shades the regions on a finer raster without further searches:
the curves are walls, each connected piece between them takes the label of the grid points that
fall in it, so the shading ends on the curves and not on the grid's cells.

The report's panels, for any design with two magnets next to the fin: (a) c/k against the half
gap x0 (the paper's trade-off: the pitchfork x0^5/8 of a symmetric design), (b) the fin's
thickness (beam stiffness and mass follow) against x0, (c) Delta c/c against a bias b/c.
"""

from __future__ import annotations

import functools
import re
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from magfin.core.errors import MagfinError
from magfin.core.jsonutil import clean
from magfin.design.families import DESIGN_PARAMETERS, design_family
from magfin.dynamics.equilibria import analyse
from magfin.physics.model import Model, critical_ratio
from magfin.studies.continuation import continue_fixed_points
from magfin.studies.stabilitymap import CodimOneCurve, StabilityMap, stability_map

if TYPE_CHECKING:
    from magfin.design import Design

#: Grid points per axis of each report panel: 9 x 9 fixed-point searches (under 1 s a panel on
#: the paper's design); the curves, which bound the regions and the shading, do not depend on it.
REPORT_GRID = 9
#: Pixels per axis of the shaded raster.
RASTER = 240
#: How far (pixels) a curve's ends are carried on for the walls.
_REACH = 8.0


@dataclass(frozen=True)
class RegionRaster:
    """Region index (into the map's ``regions``) on a fine raster of pixel centres ``x`` by ``y``.

    Parameters
    ----------
    x : ndarray, shape (nx,)
        Pixel centres along the map's x parameter (its SI unit).
    y : ndarray, shape (ny,)
        Pixel centres along its y parameter.
    index : ndarray of int, shape (ny, nx)
        Region index of each pixel.
    """

    x: NDArray[np.float64]
    y: NDArray[np.float64]
    index: NDArray[np.int64]


@dataclass(frozen=True)
class Reference:
    """A curve known in closed form, drawn over the continued ones as a check (SI).

    Parameters
    ----------
    label : str
        Legend text.
    x, y : ndarray, shape (n,)
        The curve's points, in the map parameters' SI units.
    """

    label: str
    x: NDArray[np.float64]
    y: NDArray[np.float64]


@dataclass(frozen=True)
class MapPanel:
    """One stability map as drawn: the map, its axes, the shaded raster, the design's point.

    Parameters
    ----------
    map : StabilityMap
        The map.
    title, x_label, y_label : str
        Panel title and axis labels (with the unit shown).
    x_scale, y_scale : float
        Factors from SI to the unit shown (e.g. 1e3 for mm).
    raster : RegionRaster
        The shaded regions.
    design_point : (float, float) or None
        The design's own (x, y), SI; None when off the map.
    references : tuple of Reference
        Closed-form curves drawn as checks.
    """

    map: StabilityMap
    title: str
    x_label: str
    y_label: str
    x_scale: float
    y_scale: float
    raster: RegionRaster
    design_point: tuple[float, float] | None = None
    references: tuple[Reference, ...] = ()

    def to_dict(self) -> dict[str, Any]:
        """The panel as plain JSON data.

        Returns
        -------
        dict of str to Any
            Title and axis labels, the map's data, the design's point (SI) and the reference curves.
        """
        return {"title": self.title, "x_label": self.x_label, "y_label": self.y_label,
                **self.map.to_dict(),
                "design_point": None if self.design_point is None else list(self.design_point),
                "references": [{"label": r.label, "x": r.x.tolist(), "y": r.y.tolist()}
                               for r in self.references]}


@dataclass(frozen=True)
class StabilityFigure:
    """The report's stability maps, the panels left out (and why), the design's :class:`Margins`.

    Parameters
    ----------
    panels : tuple of MapPanel
        The maps drawn.
    skipped : tuple of str
        A sentence for each panel left out.
    margins : Margins
        The design's margins.
    """

    panels: tuple[MapPanel, ...]
    skipped: tuple[str, ...]
    margins: Margins

    def to_dict(self) -> dict[str, Any]:
        """The figure as plain JSON data (NaN as None).

        Returns
        -------
        dict of str to Any
            ``panels``, ``skipped`` and ``margins``.
        """
        return clean({"panels": [p.to_dict() for p in self.panels],
                      "skipped": list(self.skipped), "margins": self.margins.to_dict()})


@dataclass(frozen=True)
class Margins:
    """How far the design is from losing its center, each from a one-parameter continuation.

    Parameters
    ----------
    strength : float or None
        Factor on every magnet constant (equivalently 1/factor on k) at the first fold or
        pitchfork above 1, or None if none below 4.
    gap : float or None
        Factor on every magnet position at the first one below 1, or None if none above 0.4.
    thickness : float or None, m
        The thinnest fin (m) that keeps the center (the first fold or pitchfork below the
        design's thickness, down to 0.3 of it), or None (none, or a fin not given by its beam).
    has_center : bool
        Whether the design has a center at all (the others are None without one).
    """

    strength: float | None
    gap: float | None
    thickness: float | None = None
    has_center: bool = True

    def to_dict(self) -> dict[str, Any]:
        """The margins as plain JSON data.

        Returns
        -------
        dict of str to Any
            strength_factor and gap_factor (-), thinnest_fin (m), has_center.
        """
        return {"strength_factor": self.strength, "gap_factor": self.gap,
                "thinnest_fin": self.thickness, "has_center": self.has_center}


def region_name(label: str) -> str:
    """A region's label ("saddle, center, saddle") as a legend reads ("center and 2 saddles").

    Parameters
    ----------
    label : str
        The kinds of the region's fixed points, comma-separated, or "none".

    Returns
    -------
    str
    """
    if label == "none":
        return "no fixed point"
    kinds = label.split(", ")
    parts = []
    for kind in sorted(dict.fromkeys(kinds), key=lambda k: k == "saddle"):  # center first
        n = kinds.count(kind)
        parts.append(kind if n == 1 else f"{n} {kind}s")
    text = " and ".join(parts)
    return text + (" only" if len(parts) == 1 else "")


def region_raster(sm: StabilityMap, n: int = RASTER) -> RegionRaster:
    """Shade ``sm``'s regions on an n x n raster bounded by its fold and pitchfork curves.

    The curves, sampled every 0.3 pixel, mark wall pixels (an 8-connected line, which no
    4-connected piece crosses). Each piece takes the label of the grid points inside it; a piece
    with grid points of several labels (a curve that stops inside the box leaves a gap) or none
    takes, pixel by pixel, the label of the nearest grid point in it (of the whole grid if it
    holds none); a wall pixel its nearest neighbour's. A boundary that is no bifurcation (a fixed
    point leaving the search domain at a magnet) is resolved only to the grid.

    Parameters
    ----------
    sm : StabilityMap
        The map.
    n : int
        Pixels per side.

    Returns
    -------
    RegionRaster
    """
    x0, x1, y0, y1 = sm.x[0], sm.x[-1], sm.y[0], sm.y[-1]
    xs, ys = np.linspace(x0, x1, n), np.linspace(y0, y1, n)

    def pixel(px: NDArray[np.float64], py: NDArray[np.float64]) -> tuple[Any, Any]:
        return (np.rint((px - x0) / (x1 - x0) * (n - 1)).astype(int),
                np.rint((py - y0) / (y1 - y0) * (n - 1)).astype(int))

    wall = np.zeros((n, n), dtype=bool)
    for cv in sm.curves:
        u = (cv.p - x0) / (x1 - x0) * (n - 1)
        v = (cv.q - y0) / (y1 - y0) * (n - 1)
        # a trace stops at its last point inside the box, short of the edge it leaves by: each end
        # is carried on along its last step for _REACH pixels (clipped), so the wall meets the edge
        u, v = _extend(u, v)
        for k in range(len(u) - 1):
            steps = int(np.ceil(np.hypot(u[k + 1] - u[k], v[k + 1] - v[k]) / 0.3)) + 1
            t = np.linspace(0.0, 1.0, steps)
            i = np.rint(v[k] + t * (v[k + 1] - v[k])).astype(int)
            j = np.rint(u[k] + t * (u[k + 1] - u[k])).astype(int)
            ok = (i >= 0) & (i < n) & (j >= 0) & (j < n)
            wall[i[ok], j[ok]] = True
    pieces, count = ndimage.label(~wall)
    gj, gi = pixel(*np.meshgrid(sm.x, sm.y))
    grid_piece = pieces[gi, gj]
    # nearest grid point of every pixel, in axis-normalised distance (the grid is regular)
    nj = np.clip(np.rint(np.linspace(0, len(sm.x) - 1, n)).astype(int), 0, len(sm.x) - 1)
    ni = np.clip(np.rint(np.linspace(0, len(sm.y) - 1, n)).astype(int), 0, len(sm.y) - 1)
    index = sm.region[np.ix_(ni, nj)].copy()
    pu, pv = np.meshgrid(np.arange(n), np.arange(n))
    for piece in range(1, count + 1):
        here = grid_piece == piece
        inside = sm.region[here]
        if inside.size and np.all(inside == inside[0]):
            index[pieces == piece] = inside[0]
        elif inside.size:  # several labels: the nearest grid point of this piece, per pixel
            mask = pieces == piece
            from scipy.spatial import cKDTree

            tree = cKDTree(np.column_stack([gj[here], gi[here]]))
            index[mask] = inside[tree.query(np.column_stack([pu[mask], pv[mask]]))[1]]
    if wall.any():
        _, (wi, wj) = ndimage.distance_transform_edt(wall, return_indices=True)
        index = index[wi, wj]
    return RegionRaster(xs, ys, index.astype(np.int64))


def _extend(u: NDArray[np.float64], v: NDArray[np.float64]
            ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """A pixel-coordinate curve with each end carried on along its last step by _REACH pixels."""
    if len(u) < 2:
        return u, v
    ends = []
    for i, j in ((0, 1), (-1, -2)):
        d = np.array([u[i] - u[j], v[i] - v[j]])
        d *= _REACH / max(float(np.hypot(*d)), 1e-12)
        ends.append((u[i] + d[0], v[i] + d[1]))
    return (np.concatenate([[ends[0][0]], u, [ends[1][0]]]),
            np.concatenate([[ends[0][1]], v, [ends[1][1]]]))


def _panel(family: Callable[[float, float], Model], x: NDArray[np.float64],
           y: NDArray[np.float64], names: tuple[str, str], title: str,
           labels: tuple[str, str], scales: tuple[float, float],
           point: tuple[float, float] | None, refs: tuple[Reference, ...] = ()) -> MapPanel:
    sm = stability_map(family, x, y, names=names)
    return MapPanel(sm, title, labels[0], labels[1], scales[0], scales[1], region_raster(sm),
                    point, refs)


def _first_loss(family: Callable[[float], Model], start: float, end: float) -> float | None:
    """The fold or pitchfork nearest ``start`` between ``start`` and ``end``, or None."""
    res = continue_fixed_points(family, start, end)
    hits = [b.value for b in res.bifurcations if b.kind in ("fold", "pitchfork")
            and abs(b.value - start) > 1e-9 * abs(end - start)]
    return min(hits, key=lambda v: abs(v - start)) if hits else None


def _thinnest(design: Design) -> float | None:
    """:attr:`Margins.thickness`: continuation in the fin's thickness through the design."""
    t = design.fin.thickness
    if t is None or design.fin.stiffness is not None:
        return None
    fam = design_family(design, "fin.thickness")
    return _first_loss(lambda v: fam(v).model().replace(gamma=0.0), t, 0.3 * t)


def scaled(model: Model, strength: float, gap: float) -> Model:
    """``model`` with every magnet constant (and the bias) times ``strength`` and every magnet
    position times ``gap``: the paper's c and x0 for a symmetric design.

    Parameters
    ----------
    model : Model
        The model.
    strength : float, -
        Factor on the magnet constants and the bias.
    gap : float, -
        Factor on the magnet positions.

    Returns
    -------
    Model
    """
    return model.replace(c=tuple(strength * c for c in model.c), bias=strength * model.bias,
                         positions=tuple(gap * p for p in model.positions))


def stability_figure(design: Design, *, grid: int = REPORT_GRID) -> StabilityFigure:
    """The report's three stability maps of ``design`` (undamped: the kinds are center and
    saddle) and its margins; a panel the design cannot vary is left out with the reason.

    Parameters
    ----------
    design : Design
        The design.
    grid : int
        Grid points per axis of each map.

    Returns
    -------
    StabilityFigure
    """
    model = design.model().replace(gamma=0.0)
    li, ri = model.left_index, model.right_index
    x0 = 0.5 * (model.positions[ri] - model.positions[li])
    c = 0.5 * (model.c[li] + model.c[ri])
    ck = c / model.k
    if analyse(model).center is None:
        strength = gap = None
        margins = Margins(None, None, has_center=False)
    else:
        strength = _first_loss(lambda s: scaled(model, s, 1.0), 1.0, 4.0)
        gap = _first_loss(lambda g: scaled(model, 1.0, g), 1.0, 0.4)
        margins = Margins(strength, gap, _thinnest(design))
    panels, skipped = [], []

    # (a) c/k against x0: the magnets scaled together, the gap opened or closed about its centre
    top = 2.5 * (strength if strength is not None and strength > 1 else 1.5) * ck
    xs = np.linspace(0.7 * x0, 1.3 * x0, grid)
    ys = np.linspace(0.04 * top, top, grid)

    def strength_gap(p: float, q: float) -> Model:
        return scaled(model, q / ck, p / x0)

    refs: tuple[Reference, ...] = ()
    if model.is_symmetric and model.bias == 0 and len(model.c) == 2:
        rx = np.linspace(xs[0], xs[-1], 200)
        ry = np.array([critical_ratio(float(v), model.alpha) for v in rx])
        keep = ry <= ys[-1]
        refs = (Reference(rf"$c/k = x_0^{{{model.alpha + 1:g}}}/{2 * model.alpha:g}$ "
                          "(closed form)", rx[keep], ry[keep]),)
    panels.append(_panel(strength_gap, xs, ys, ("x0", "c/k"), "(a) magnets and spring",
                         (r"half gap $x_0$ (mm)", r"$c/k$ (mm$^5$)" if model.alpha == 4 else
                          rf"$c/k$ (mm$^{{{model.alpha + 1:g}}}$)"),
                         (1e3, 1e3 ** (model.alpha + 1)), (x0, ck), refs))

    # (b) the fin's thickness (on x) against x0, through the design (stiffness and mass follow):
    # curves seeded on the y edges (codim_one_curves); the pitchfork spans x0 at every thickness
    try:
        thick = design.fin.thickness
        fy = design_family(design, "fin.thickness")
        if thick is None:
            raise MagfinError("fin.thickness", None, "a fin given by its beam")
        by_thickness = functools.lru_cache(64)(lambda p: design_family(fy(p), "x0"))  # shared

        def thickness_gap(p: float, q: float) -> Model:
            return by_thickness(p)(q).model().replace(gamma=0.0)

        panels.append(_panel(thickness_gap, np.linspace(0.5 * thick, 1.6 * thick, grid), xs,
                             ("fin.thickness", "x0"), "(b) fin and magnet gap",
                             ("fin thickness (mm)", r"half gap $x_0$ (mm)"), (1e3, 1e3),
                             (thick, x0)))
    except MagfinError as exc:
        skipped.append(f"(b) fin and magnet gap: it needs {exc.allowed}")

    # (c) Delta c/c against the bias b/c (the bias lowers c1 and raises c2 by b)
    def delta_bias(p: float, q: float) -> Model:
        cs = list(model.c)
        cs[li], cs[ri] = c * (1 - p / 2), c * (1 + p / 2)
        return model.replace(c=tuple(cs), bias=q * c)

    dc = (model.c[ri] - model.c[li]) / c
    # |Delta c/c|/2 + |b/c| < 1 in the box: beyond, a magnet repels and the fin has no well
    panels.append(_panel(delta_bias, np.linspace(-1.2, 1.2, grid), np.linspace(-0.38, 0.38, grid),
                         ("delta_c", "bias"), "(c) unequal magnets and bias",
                         (r"$\Delta c/c = (c_2 - c_1)/c$", r"bias $b/c = c_s I/c$"), (1.0, 1.0),
                         (dc, model.bias / c)))
    return StabilityFigure(tuple(panels), tuple(skipped), margins)


def map_from_dict(d: dict[str, Any]) -> StabilityMap:
    """The :class:`StabilityMap` of its ``to_dict()`` (e.g. ``stability_map_command``'s).

    Parameters
    ----------
    d : dict of str to Any
        A :meth:`StabilityMap.to_dict` result.

    Returns
    -------
    StabilityMap
    """
    curves = tuple(CodimOneCurve(c["kind"], np.asarray(c["x_values"], dtype=float),
                                 np.asarray(c["y_values"], dtype=float),
                                 np.asarray(c["position"], dtype=float), tuple(c["ends"]))
                   for c in d["curves"])
    return StabilityMap(d["x_name"], d["y_name"], np.asarray(d["x"], dtype=float),
                        np.asarray(d["y"], dtype=float), tuple(d["regions"]),
                        np.asarray(d["region"], dtype=np.int64), curves)


def _axis(name: str) -> tuple[str, float]:
    """Axis label and factor from SI: lengths in mm, other units as SI with exponents raised."""
    unit = DESIGN_PARAMETERS.get(name, "")
    if unit == "m":
        return f"{name} (mm)", 1e3
    shown = re.sub(r"\^(-?\w+)", r"$^{\1}$", unit).replace("{alpha}", r"{\alpha}")
    return (f"{name} ({shown})" if unit and unit != "1" else name), 1.0


def command_panel(d: dict[str, Any], design: Design) -> MapPanel:
    """The panel of ``magfin stability-map --out``: the command's map, lengths in mm, the
    design's own point when it lies on the map.

    Parameters
    ----------
    d : dict of str to Any
        The command's map, a :meth:`StabilityMap.to_dict` result (SI).
    design : Design
        The design the map is of: the panel's title, and its own point when it states both.

    Returns
    -------
    MapPanel
        The map, lengths shown in mm, its region raster and the design's point (SI).
    """
    sm = map_from_dict(d)
    (xl, xs), (yl, ys) = _axis(sm.x_name), _axis(sm.y_name)
    point = None
    own = _own_value(design, sm.x_name), _own_value(design, sm.y_name)
    if own[0] is not None and own[1] is not None:
        point = (own[0], own[1])
    return MapPanel(sm, f"{design.name}: {sm.y_name} against {sm.x_name}", xl, yl, xs, ys,
                    region_raster(sm), point)


def _own_value(design: Design, name: str) -> float | None:
    """The design's own value of a :data:`DESIGN_PARAMETERS` name, if it states one."""
    model = design.model()
    li, ri = model.left_index, model.right_index
    by_model: dict[str, float] = {
        "c": 0.5 * (model.c[li] + model.c[ri]), "c1": model.c[li], "c2": model.c[ri],
        "x0": 0.5 * (model.positions[ri] - model.positions[li]), "x1": model.positions[li],
        "x2": model.positions[ri], "k": model.k, "gamma": model.gamma, "bias": model.bias,
        "alpha": model.alpha, "damping_ratio": design.damping[1], "mass": design.mass}
    if name in by_model:
        return by_model[name]
    part, _, key = name.partition(".")
    if part == "magnets":
        value = getattr(design.magnets[li], key, None)
    else:
        value = getattr(getattr(design, part, None), key, None)
    return None if value is None else float(value)
