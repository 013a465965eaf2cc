"""Flat panel lattices for the 3-D added mass (:mod:`magfin.fluid.added_mass3d`): quadrilateral
vortex-ring panels in the plate's plane z = 0, the fin's rectangles with cosine spacing, a disk,
a lattice's image in a wall and its mirror symmetry about y = 0 (SI, metres).

A rectangle lattice also records its tensor-product patches (``PanelLattice.grids``), on which
the influence matrix evaluates each vertex and side once.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from magfin.core.errors import MagfinError, check_finite

FloatArray = NDArray[np.floating[Any]]

#: Largest number of panels accepted (the dense solve grows with its cube).
MAX_PANELS = 8000


@dataclass(frozen=True)
class PanelLattice:
    """Planar quadrilateral panels in z = 0, each a vortex ring (SI).

    Parameters
    ----------
    corners : ndarray, m
        (n, 4, 2) corner coordinates (m), counterclockwise seen from +z.
    grids : tuple of (ndarray, ndarray, int), or None
        The same panels as tensor-product patches, in their order: per patch its x edges (m),
        its y edges (m) and a sense, +1 where panel (i, j) (i along x, the major index) has the
        corners ``(x_i, y_j), (x_i+1, y_j), (x_i+1, y_j+1), (x_i, y_j+1)`` and -1 where they run
        the other way (a mirror image). It must rebuild ``corners`` exactly; it lets
        :func:`influence_matrix` evaluate each vertex and each edge once. None: any quads.
    """

    corners: FloatArray
    grids: tuple[tuple[FloatArray, FloatArray, int], ...] | None = None

    def __post_init__(self) -> None:
        c = np.asarray(self.corners, dtype=float)
        if c.ndim != 3 or c.shape[1:] != (4, 2) or not np.all(np.isfinite(c)):
            raise MagfinError("corners", c.shape, "an (n, 4, 2) array of finite corners (m)")
        if len(c) > MAX_PANELS:
            raise MagfinError("panels", len(c), f"at most {MAX_PANELS} panels")
        object.__setattr__(self, "corners", c)
        if self.grids is not None:
            grids = tuple((np.asarray(x, dtype=float), np.asarray(y, dtype=float), int(sense))
                          for x, y, sense in self.grids)
            if not np.array_equal(np.concatenate([_grid_corners(*g) for g in grids]), c):
                raise MagfinError("grids", "not the corners", "the tensor-product patches "
                                  "that rebuild the lattice's corners exactly")
            object.__setattr__(self, "grids", grids)
        if np.any(self.areas <= 0):
            raise MagfinError("corners", "clockwise or degenerate panel",
                              "counterclockwise quadrilaterals of positive area")

    @property
    def areas(self) -> FloatArray:
        """Panel areas S (m^2), shape (n,) (shoelace formula)."""
        x, y = self.corners[..., 0], self.corners[..., 1]
        return np.asarray(0.5 * np.sum(x * np.roll(y, -1, axis=1) - np.roll(x, -1, axis=1) * y,
                                       axis=1))

    @property
    def centres(self) -> FloatArray:
        """Collocation points (m), shape (n, 2): the mean of each panel's corners."""
        return np.asarray(self.corners.mean(axis=1))

    def __len__(self) -> int:
        return len(self.corners)


def _grid_corners(xe: FloatArray, ye: FloatArray, sense: int) -> FloatArray:
    """Corners (nx ny, 4, 2) of the panels of the grid ``xe`` x ``ye`` (m), panel (i, j) at
    ``i ny + j``, in the sense ``sense`` (+1 as :class:`PanelLattice` says, -1 reversed)."""
    xa, ya = np.meshgrid(xe[:-1], ye[:-1], indexing="ij")
    xb, yb = np.meshgrid(xe[1:], ye[1:], indexing="ij")
    q = np.stack([np.stack([xa, ya], -1), np.stack([xb, ya], -1), np.stack([xb, yb], -1),
                  np.stack([xa, yb], -1)], axis=2).reshape(-1, 4, 2)
    return q if sense > 0 else q[:, ::-1]


def _cosine_edges(n: int, a: float, b: float) -> FloatArray:
    t = np.linspace(0.0, math.pi, n + 1)
    return np.asarray(a + (b - a) * (1 - np.cos(t)) / 2)


def rectangle_lattice(patches: Sequence[tuple[float, float, float]], *, along: int,
                      across: int) -> PanelLattice:
    """Rectangular patches end to end along x, each centred on y = 0, with cosine spacing.

    Parameters
    ----------
    patches : sequence of (float, float, float)
        ``(x_start, x_end, width)`` of each patch (m), x_end > x_start, width > 0; the fin's span
        and its thrust section are two patches (they may differ in width).
    along : int
        Panels along the whole length, >= 2; shared between the patches by length (>= 2 each).
        Cosine spacing clusters them at each patch's ends.
    across : int
        Panels across each patch, even and >= 2 (cosine spacing, symmetric about y = 0).

    Returns
    -------
    PanelLattice
    """
    if not patches:
        raise MagfinError("patches", patches, "at least one (x_start, x_end, width) patch")
    na = checked_count("along", along, 2)
    nc = checked_count("across", across, 2)
    if nc % 2:
        raise MagfinError("across", across, "an even number of panels (symmetric about y = 0)")
    total = sum(float(p[1]) - float(p[0]) for p in patches)
    grids = []
    for x0, x1, width in patches:
        x0 = check_finite("patch.x_start", x0, unit="m")
        x1 = check_finite("patch.x_end", x1, unit="m")
        width = check_finite("patch.width", width, positive=True, unit="m")
        if not x1 > x0:
            raise MagfinError("patch.x_end", x1, f"an end beyond its start {x0} m")
        nx = max(2, round(na * (x1 - x0) / total))
        grids.append((_cosine_edges(nx, x0, x1), _cosine_edges(nc, -width / 2, width / 2), 1))
    return PanelLattice(np.concatenate([_grid_corners(*g) for g in grids]), tuple(grids))


def disk_lattice(radius: float, *, rings: int, sectors: int) -> PanelLattice:
    """A disk of ``radius`` (m) in polar panels: ``rings`` (cosine-spaced towards the rim) by
    ``sectors`` (even, >= 4); the centre is a fan of triangles (quads with a repeated corner).

    Parameters
    ----------
    radius : float, m
        Disk radius, > 0.
    rings : int
        Panels along the radius, >= 1.
    sectors : int
        Panels around, even and >= 4.

    Returns
    -------
    PanelLattice
    """
    a = check_finite("radius", radius, positive=True, unit="m")
    nr, ns = checked_count("rings", rings, 1), checked_count("sectors", sectors, 4)
    if ns % 2:
        raise MagfinError("sectors", sectors, "an even number (symmetric about y = 0)")
    r = a * np.sin(np.linspace(0.0, math.pi / 2, nr + 1))
    t = np.linspace(0.0, 2 * math.pi, ns + 1) + math.pi / ns
    ri, ro = np.meshgrid(r[:-1], r[1:], indexing="ij")
    ri, ro = np.diag(ri)[:, None], np.diag(ro)[:, None]
    ta, tb = t[None, :-1], t[None, 1:]

    def pt(rr: FloatArray, tt: FloatArray) -> FloatArray:
        return np.stack(np.broadcast_arrays(rr * np.cos(tt), rr * np.sin(tt)), -1)

    q = np.stack([pt(ri, ta), pt(ro, ta), pt(ro, tb), pt(ri, tb)], axis=2)
    return PanelLattice(q.reshape(-1, 4, 2))


def checked_count(name: str, value: Any, low: int) -> int:
    """``value`` as an int from ``low`` to :data:`MAX_PANELS`, else :class:`MagfinError` naming
    ``name`` (a count of panels or a resolution).

    Parameters
    ----------
    name : str
        The parameter named in the refusal.
    value : Any
        The count given.
    low : int
        The smallest count allowed.

    Returns
    -------
    int
        ``value`` as an int.
    """
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < low:
        raise MagfinError(name, value, f"an integer >= {low}")
    if value > MAX_PANELS:
        raise MagfinError(name, value, f"at most {MAX_PANELS} panels")
    return int(value)


def wall_image(lattice: PanelLattice, wall_x: float) -> PanelLattice:
    """The lattice mirrored in the wall ``x = wall_x`` (m), each image ring counterclockwise (its
    corners reversed) so that the same strength is the image doublet of the same sign.

    Parameters
    ----------
    lattice : PanelLattice
        The plate's panels.
    wall_x : float, m
        Position of the wall plane x = wall_x.

    Returns
    -------
    PanelLattice
        The image panels, mirrored in the wall.
    """
    xw = check_finite("wall_x", wall_x, unit="m")
    c = lattice.corners[:, ::-1].copy()
    c[..., 0] = 2 * xw - c[..., 0]
    grids = None if lattice.grids is None else tuple((2 * xw - xe, ye, -sense)
                                                     for xe, ye, sense in lattice.grids)
    return PanelLattice(c, grids)


def mirror_index(lattice: PanelLattice) -> NDArray[np.intp] | None:
    """Index of each panel's mirror image in y = 0, or None if the lattice is not symmetric.

    Parameters
    ----------
    lattice : PanelLattice
        The plate's panels (centres matched to 1e-9 of the lattice's size).

    Returns
    -------
    ndarray of int or None
        ``index[i]``: the panel whose centre is panel i's mirrored in y = 0; None if some
        panel has none (or lies on y = 0).
    """
    cen = lattice.centres
    scale = float(np.max(np.abs(lattice.corners)))
    key = np.round(cen / (1e-9 * scale)).astype(np.int64)  # |key| <= 1e9
    if np.any(key[:, 1] == 0):
        return None
    # (x, y) keys as one integer each, and the index of the last panel with (x, -y)'s
    code = key[:, 0] * _KEY_BASE + key[:, 1]
    order = np.argsort(code, kind="stable")
    target = key[:, 0] * _KEY_BASE - key[:, 1]
    pos = np.searchsorted(code[order], target, side="right") - 1
    found = (pos >= 0) & (code[order][np.maximum(pos, 0)] == target)
    return np.asarray(order[pos], dtype=np.intp) if np.all(found) else None


#: Base of the centres' combined integer keys: above twice their largest |y| key (1e9).
_KEY_BASE = 2 * 10**9 + 3
