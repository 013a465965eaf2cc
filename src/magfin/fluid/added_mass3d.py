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

Assumptions: inviscid, irrotational flow; a thin plate (thickness ignored); small motions (the
plate stays in its plane); infinite fluid, no free surface; a wall only where one is given,
and then a plane one, infinite, normal to the plate.
"""

from __future__ import annotations

import math
import threading
from collections import OrderedDict
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from magfin.core.errors import MagfinError, check_finite

FloatArray = NDArray[np.floating[Any]]

#: Rows of the influence matrix computed at once (bounds the temporaries to ~50 MB).
_CHUNK = 192
#: Largest number of panels accepted (the dense solve grows with its cube).
MAX_PANELS = 8000


@dataclass(frozen=True)
class PanelLattice:
    """Planar quadrilateral panels in z = 0, each a vortex ring (SI).

    Parameters
    ----------
    corners : ndarray, m
        (n, 4, 2) corner coordinates (m), counterclockwise seen from +z.
    """

    corners: FloatArray

    def __post_init__(self) -> None:
        c = np.asarray(self.corners, dtype=float)
        if c.ndim != 3 or c.shape[1:] != (4, 2) or not np.all(np.isfinite(c)):
            raise MagfinError("corners", c.shape, "an (n, 4, 2) array of finite corners (m)")
        if len(c) > MAX_PANELS:
            raise MagfinError("panels", len(c), f"at most {MAX_PANELS} panels")
        object.__setattr__(self, "corners", c)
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
    na = _count("along", along, 2)
    nc = _count("across", across, 2)
    if nc % 2:
        raise MagfinError("across", across, "an even number of panels (symmetric about y = 0)")
    total = sum(float(p[1]) - float(p[0]) for p in patches)
    quads = []
    for x0, x1, width in patches:
        x0 = check_finite("patch.x_start", x0, unit="m")
        x1 = check_finite("patch.x_end", x1, unit="m")
        width = check_finite("patch.width", width, positive=True, unit="m")
        if not x1 > x0:
            raise MagfinError("patch.x_end", x1, f"an end beyond its start {x0} m")
        nx = max(2, round(na * (x1 - x0) / total))
        xe, ye = _cosine_edges(nx, x0, x1), _cosine_edges(nc, -width / 2, width / 2)
        xa, ya = np.meshgrid(xe[:-1], ye[:-1], indexing="ij")
        xb, yb = np.meshgrid(xe[1:], ye[1:], indexing="ij")
        q = np.stack([np.stack([xa, ya], -1), np.stack([xb, ya], -1), np.stack([xb, yb], -1),
                      np.stack([xa, yb], -1)], axis=2)
        quads.append(q.reshape(-1, 4, 2))
    return PanelLattice(np.concatenate(quads))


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
    nr, ns = _count("rings", rings, 1), _count("sectors", sectors, 4)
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


def _count(name: str, value: Any, low: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < low:
        raise MagfinError(name, value, f"an integer >= {low}")
    if value > MAX_PANELS:
        raise MagfinError(name, value, f"at most {MAX_PANELS} panels")
    return int(value)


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


def influence_matrix(lattice: PanelLattice, points: ArrayLike) -> FloatArray:
    """Normal velocity (m/s) at in-plane ``points`` (m, shape (m, 2)) of unit ring strengths:
    shape (m, n). Positive circulation (counterclockwise) induces +z inside its ring.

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
        out[i:i + _CHUNK] = sum(_segment_w(px, py, c[:, k], c[:, (k + 1) % 4])
                                for k in range(4))
    return out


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
    return PanelLattice(c)


def _influence(lattice: PanelLattice, points: ArrayLike, wall_x: float | None) -> FloatArray:
    a = influence_matrix(lattice, points)
    return a if wall_x is None else a + influence_matrix(wall_image(lattice, wall_x), points)


def _mirror_index(lattice: PanelLattice) -> NDArray[np.intp] | None:
    """Index of each panel's mirror image in y = 0, or None if the lattice is not symmetric."""
    cen = lattice.centres
    scale = float(np.max(np.abs(lattice.corners)))
    key = np.round(cen / (1e-9 * scale)).astype(np.int64)
    lookup = {(int(x), int(y)): j for j, (x, y) in enumerate(key)}
    mirror = [lookup.get((int(x), -int(y))) for x, y in key]
    if any(m is None for m in mirror) or np.any(key[:, 1] == 0):
        return None
    return np.asarray(mirror, dtype=np.intp)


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
        mirror = _mirror_index(lattice)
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
    mirror = _mirror_index(lattice)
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
    n = _count("resolution", resolution, 2)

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
