"""3-D added mass of a thin flat plate whose normal velocity varies over it (potential flow).

A plate in the plane z = 0, in an infinite fluid at rest, moves normal to itself with the normal
velocity ``w(x, y)`` (a rigid translation, a rotation, a bending mode). In potential flow the plate
is a doublet sheet whose strength vanishes at its free edges; discretised into constant-strength
doublet panels it is a lattice of vortex rings (the vortex-lattice method at zero frequency, with
no wake: the flow is acyclic and nothing is shed; J. Katz & A. Plotkin, *Low-Speed Aerodynamics*,
2nd ed., 2001, sections 10.4 and 12.3). The ring strengths Gamma follow from the normal-velocity
condition at the panel centres, ``A Gamma = w``, and the fluid's kinetic energy is
``T = rho/2 sum_p Gamma_p w_p S_p`` (Green's theorem over both faces; the jump in potential
across the sheet is -Gamma). For several shapes ``w = W q`` that is ``T = 1/2 q^T M_a q`` with the
added-mass matrix::

    M_a = rho sym(W^T diag(S) A^-1 W)

Constant-strength panels miss the square-root edge singularity of the doublet sheet, so the
added mass converges like 1/n in the panel count per side (measured in the tests: 0.6383, 0.6086,
0.5987 for the square plate at 16, 32, 48 panels a side, with cosine spacing). Two resolutions
n and 2n and one Richardson step for that order (``2 M(2n) - M(n)``) give the square plate's
0.5789 and the 3:1 plate's 0.8319 (n = 16) against Brennen's 0.579 and 0.830 (C. E. Brennen,
NCEL CR 82.010, 1982; :data:`magfin.fluid.hydrodynamics.PLATE_ALPHA`), and a disk's
translational and rotational added mass within 0.3 % and 1 % of Lamb's exact 8/3 rho a^3 and
16/45 rho a^5 (H. Lamb, *Hydrodynamics*, 6th ed., 1932, sections 102 and 108).

A wall (optional): the plane ``x = x_w`` normal to the plate (the hull at the fin's root). No
flow through it is the method of images: each ring has a mirror ring in the wall of the same
strength (a doublet normal to the plate reflected in a plane normal to the plate is the same
doublet, so the potential is even about the wall; Milne-Thomson, *Theoretical Hydrodynamics*,
5th ed., 1968, sec. 8.60; Katz & Plotkin, sec. 13.1 for walls in panel methods). The flow
on the plate's side is then that of the plate and its image moving together, and the fluid
there has half their kinetic energy: the plate at the wall has half the added mass of the
doubled plate with the even extension of its shapes (tested with the lattice on the doubled
plate, and against Brennen's rigid 2:1 plate for a square against a wall).

The lattices (the fin's rectangles, a disk, a wall's image) are :mod:`magfin.fluid.panel_lattice`
(re-exported here).

Assumptions: inviscid, irrotational flow; a thin plate (thickness ignored); small motions (the
plate stays in its plane); infinite fluid, no free surface; a wall only where one is given,
and then a plane one, infinite, normal to the plate.
"""

from __future__ import annotations

import math
import threading
from collections import OrderedDict
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from magfin.core.errors import MagfinError, check_finite
from magfin.fluid.panel_lattice import (
    MAX_PANELS,
    PanelLattice,
    checked_count,
    disk_lattice,
    mirror_index,
    rectangle_lattice,
    wall_image,
)

__all__ = ["MAX_PANELS", "ExtrapolatedAddedMass", "PanelLattice", "added_mass_matrix",
           "disk_lattice", "extrapolated_added_mass", "influence_matrix", "rectangle_lattice",
           "rigid_plate_factor", "wall_image"]

FloatArray = NDArray[np.floating[Any]]

#: Rows of the influence matrix computed at once (bounds the temporaries; 32-64 rows kept the
#: grid path in cache on the fin's lattices, 192 was 30 % slower).
_CHUNK = 64
def _segment_w(px: FloatArray, py: FloatArray, a: FloatArray, b: FloatArray) -> FloatArray:
    """Normal velocity at in-plane points of unit-circulation straight segments a -> b.

    Biot–Savart for a finite segment (Katz & Plotkin eq. 10.115) in the plane of the segment:
    ``w = (r0 . (r1/|r1| - r2/|r2|)) / (4 pi (r1 x r2)_z)``; on the segment's own line and
    outside it the limit is 0 (numerator and denominator both vanish).
    """
    r1x, r1y = px - a[:, 0], py - a[:, 1]
    r2x, r2y = px - b[:, 0], py - b[:, 1]
    n1, n2 = np.hypot(r1x, r1y), np.hypot(r2x, r2y)
    cz = r1x * r2y - r1y * r2x
    num = (b[:, 0] - a[:, 0]) * (r1x / n1 - r2x / n2) + (b[:, 1] - a[:, 1]) * (r1y / n1
                                                                             - r2y / n2)
    small = np.abs(cz) <= 1e-12 * n1 * n2
    return np.asarray(np.where(small, 0.0, num / np.where(small, 1.0, cz)) / (4 * math.pi))


def _grid_w(px: FloatArray, py: FloatArray, xe: FloatArray, ye: FloatArray, factor: float,
            out: FloatArray) -> None:
    """:func:`_segment_w` summed over the rings of the grid ``xe`` x ``ye`` (sense +1) times
    ``factor``, at the points (px, py) (m, columns (k, 1)), written to ``out`` (k, nx, ny).

    On a grid every side is parallel to an axis, where Katz & Plotkin's eq. 10.115 reduces to
    ``(u_x(a) - u_x(b)) / (4 pi (p_y - y))`` for the side a -> b along x at height y, and
    ``-(u_y(a) - u_y(b)) / (4 pi (p_x - x))`` along y, u the unit vector from a vertex to the
    point; each vertex's u and each side are then evaluated once for the rings that share them.
    On a side's own line (within 1e-12 of the patch's size, the rounding of its edges) the
    limit is 0, and a point on a vertex gives 0 there (as there).
    """
    dx, dy = px - xe, py - ye  # (k, nx + 1), (k, ny + 1)
    r = np.sqrt(np.square(dx)[:, :, None] + np.square(dy)[:, None, :])
    inv = np.divide(1.0, r, out=np.zeros_like(r), where=r > 0)
    tol = 1e-12 * max(np.ptp(xe), np.ptp(ye))
    idx = np.divide(factor / (4 * math.pi), dx, out=np.zeros_like(dx), where=np.abs(dx) > tol)
    idy = np.divide(factor / (4 * math.pi), dy, out=np.zeros_like(dy), where=np.abs(dy) > tol)
    u = np.multiply(dx[:, :, None], inv, out=r)  # u_x at each vertex
    along_x = u[:, :-1, :] - u[:, 1:, :]  # side (i, j) -> (i + 1, j)
    along_x *= idy[:, None, :]
    np.subtract(along_x[:, :, :-1], along_x[:, :, 1:], out=out)
    u = np.multiply(dy[:, None, :], inv, out=u)  # u_y at each vertex
    along_y = u[:, :, 1:] - u[:, :, :-1]  # side (i, j) -> (i, j + 1)
    along_y *= idx[:, :, None]
    out += along_y[:, 1:, :]
    out -= along_y[:, :-1, :]


def influence_matrix(lattice: PanelLattice, points: ArrayLike) -> FloatArray:
    """Normal velocity (m/s) at in-plane ``points`` (m, shape (m, 2)) of unit ring strengths:
    shape (m, n). Positive circulation (counterclockwise) induces +z inside its ring.

    Each ring is its four straight sides (:func:`_segment_w`); on a lattice of tensor-product
    patches (``lattice.grids``) by :func:`_grid_w`, the same expression with each shared vertex
    and side evaluated once (the result agrees to rounding: tested).

    Parameters
    ----------
    lattice : PanelLattice
        The n vortex-ring panels.
    points : array_like, shape (m, 2), m
        Points (x, y) in the plate's plane.

    Returns
    -------
    ndarray, shape (m, n), (m/s) per (m^2/s)
        Normal velocity at each point per unit circulation of each ring.
    """
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    c = lattice.corners
    out = np.empty((len(p), len(c)))
    for i in range(0, len(p), _CHUNK):
        px, py = p[i:i + _CHUNK, 0:1], p[i:i + _CHUNK, 1:2]
        if lattice.grids is None:
            out[i:i + _CHUNK] = sum(_segment_w(px, py, c[:, k], c[:, (k + 1) % 4])
                                    for k in range(4))
            continue
        j = 0
        for xe, ye, sense in lattice.grids:
            nx, ny = len(xe) - 1, len(ye) - 1
            block = out[i:i + _CHUNK, j:j + nx * ny].reshape(len(px), nx, ny)  # a view
            _grid_w(px, py, xe, ye, float(sense), block)
            j += nx * ny
    return out


def _influence(lattice: PanelLattice, points: ArrayLike, wall_x: float | None) -> FloatArray:
    a = influence_matrix(lattice, points)
    return a if wall_x is None else a + influence_matrix(wall_image(lattice, wall_x), points)


_FACTORED: OrderedDict[tuple[bytes, float | None, bool], tuple[FloatArray, NDArray[np.intc]]] = (
    OrderedDict())
_FACTORED_KEEP = 8  # lattices whose factorisation is kept (a fin's coarse, fine and half)
_FACTORED_LOCK = threading.Lock()


def _factored(lattice: PanelLattice, wall_x: float | None, folded: bool
              ) -> tuple[FloatArray, NDArray[np.intc]]:
    """The LU factors of the lattice's influence matrix (folded onto the half plate if
    ``folded``), kept for the last few lattices: the matrix depends on the panels alone, so
    the same fin's added mass for another set of shapes (another basis, the same mesh) reuses
    it and costs two triangular solves."""
    import scipy.linalg

    key = (lattice.corners.tobytes(), wall_x, folded)
    with _FACTORED_LOCK:
        hit = _FACTORED.get(key)
        if hit is not None:
            _FACTORED.move_to_end(key)
            return hit
    if folded:
        mirror = mirror_index(lattice)
        assert mirror is not None
        half = np.flatnonzero(lattice.centres[:, 1] > 0)
        a = _influence(lattice, lattice.centres[half], wall_x)
        a = a[:, half] + a[:, mirror[half]]
    else:
        a = _influence(lattice, lattice.centres, wall_x)
    lu = scipy.linalg.lu_factor(a, overwrite_a=True, check_finite=False)
    with _FACTORED_LOCK:
        _FACTORED[key] = lu
        if len(_FACTORED) > _FACTORED_KEEP:
            _FACTORED.popitem(last=False)
    return lu


def added_mass_matrix(lattice: PanelLattice, shapes: ArrayLike, density: float, *,
                      wall_x: float | None = None) -> FloatArray:
    """Added-mass matrix (kg, or kg m^2 for rotations) of normal-velocity shapes.

    Parameters
    ----------
    lattice : PanelLattice
        The plate's panels.
    shapes : array_like
        Normal velocity per unit generalised velocity at each panel centre: shape (n,) for one
        shape or (n, k) for k.
    density : float, kg/m^3
        rho of the fluid (kg/m^3), > 0.
    wall_x : float or None, m
        A wall in the plane x = wall_x (m), normal to the plate, by images (module docstring);
        the plate must lie on one side of it. None (default): no wall.

    Returns
    -------
    ndarray
        (k, k) symmetric ``M_a``: the fluid's kinetic energy is ``1/2 qdot^T M_a qdot``.

    Notes
    -----
    Where the lattice and every shape are symmetric about y = 0 (a fin bending along its
    length), the problem is folded onto the half plate (half the rows, an 8 times cheaper solve).
    """
    import scipy.linalg

    rho = check_finite("fluid.density", density, positive=True, unit="kg/m^3")
    w = np.asarray(shapes, dtype=float)
    one = w.ndim == 1
    w = w.reshape(len(lattice), -1)
    if not np.all(np.isfinite(w)):
        raise MagfinError("shapes", "non-finite", "finite normal velocities (m/s per unit)")
    s = lattice.areas
    if wall_x is not None:
        xs = lattice.corners[..., 0]
        if not (np.all(xs >= wall_x) or np.all(xs <= wall_x)):
            raise MagfinError("wall_x", wall_x, "a wall the plate lies on one side of (m)")
    mirror = mirror_index(lattice)
    if mirror is not None and np.allclose(w, w[mirror], rtol=1e-12, atol=0.0):
        half = np.flatnonzero(lattice.centres[:, 1] > 0)
        g = scipy.linalg.lu_solve(_factored(lattice, wall_x, True), w[half])
        m = 2 * rho * (w[half] * s[half, None]).T @ g
    else:
        g = scipy.linalg.lu_solve(_factored(lattice, wall_x, False), w)
        m = rho * (w * s[:, None]).T @ g
    m = 0.5 * (m + m.T)
    return np.asarray(m[0, 0] if one else m)


@dataclass(frozen=True)
class ExtrapolatedAddedMass:
    """An added-mass matrix at two resolutions and its Richardson extrapolation (SI).

    Parameters
    ----------
    coarse, fine : ndarray, kg
        M_a at n and 2n panels a side (kg), shape (k, k).
    extrapolated : ndarray
        ``2 fine - coarse``: the 1/n error of constant-strength panels removed.
    previous : ndarray or None, kg
        The extrapolation from n/2 and n (kg), or None when n is not a multiple of 4: its
        difference from ``extrapolated`` bounds the coarser extrapolation's error, so it is a
        generous estimate of this one's.
    error_estimate : float, -
        That difference's largest entry relative to the largest of ``extrapolated`` (-), 0
        without ``previous``.
    panels : int
        Panels of the fine lattice.
    """

    coarse: FloatArray
    fine: FloatArray
    extrapolated: FloatArray
    previous: FloatArray | None
    error_estimate: float
    panels: int


def extrapolated_added_mass(build: Callable[[int], tuple[PanelLattice, FloatArray]],
                            density: float, resolution: int, *,
                            wall_x: float | None = None) -> ExtrapolatedAddedMass:
    """M_a from ``build(n)`` and ``build(2n)`` with one Richardson step for a 1/n error.

    Parameters
    ----------
    build : callable
        ``n -> (lattice, shapes)`` with ``n`` a resolution (e.g. panels across); the shapes are
        the same generalised coordinates at every ``n``.
    density : float, kg/m^3
        rho (kg/m^3).
    resolution : int
        n of the coarse lattice, >= 2 (even and >= 4 for an error estimate from n/2).
    wall_x : float or None, m
        A wall at x = wall_x (m) (:func:`added_mass_matrix`), or None.

    Returns
    -------
    ExtrapolatedAddedMass
        The coarse, fine and extrapolated matrices (kg) and the error estimate.
    """
    n = checked_count("resolution", resolution, 2)

    def at(r: int) -> tuple[FloatArray, int]:
        lat, w = build(r)
        return np.atleast_2d(added_mass_matrix(lat, w, density, wall_x=wall_x)), len(lat)

    (mc, _), (mf, panels) = at(n), at(2 * n)
    ext = 2 * mf - mc
    err, prev = 0.0, None
    if n >= 4 and n % 4 == 0:
        prev = 2 * mc - at(n // 2)[0]
        scale = float(np.max(np.abs(ext)))
        err = float(np.max(np.abs(prev - ext))) / scale if scale else 0.0
    return ExtrapolatedAddedMass(coarse=mc, fine=mf, extrapolated=ext, previous=prev,
                                 error_estimate=err, panels=panels)


def rigid_plate_factor(length: float, width: float, *, across: int = 16,
                       wall: bool = False) -> float:
    """Added mass of a rigid ``length x width`` plate translating normal to itself over strip
    theory's ``rho pi width^2 length/4`` (-), by the panel method with Richardson extrapolation
    (``across`` panels across the coarse lattice, ``across * length/width`` along); ``wall``:
    with a wall normal to the plate along its edge x = 0 (one of its ``width`` edges).

    Parameters
    ----------
    length, width : float, m
        Plate sides, > 0.
    across : int
        Panels across the coarse lattice, >= 2.
    wall : bool
        A wall along the edge x = 0 (images in the lattice).

    Returns
    -------
    float, -
    """
    ln = check_finite("length", length, positive=True, unit="m")
    wd = check_finite("width", width, positive=True, unit="m")

    def build(n: int) -> tuple[PanelLattice, FloatArray]:
        lat = rectangle_lattice([(0.0, ln, wd)], along=max(2, round(n * ln / wd)), across=n)
        return lat, np.ones(len(lat))

    m = extrapolated_added_mass(build, 1.0, across, wall_x=0.0 if wall else None)
    return float(m.extrapolated[0, 0]) / (math.pi * wd * wd * ln / 4)
