"""The fin as a flexible body: beam, thrust section, magnet and fluid as one structure.

The one-coordinate model (:mod:`magfin.fluid.hydrodynamics`) moves the fin in its static shape
and the thrust section as the rigid continuation of the support's slope. Here the span between
the supports and the thrust section beyond are one Euler–Bernoulli beam
(:mod:`magfin.structure.febeam`), the section with its own E, thickness, chord and density; the
fin magnet is a point mass (with its rotary inertia) and the magnets a point spring at its node;
the fluid's added mass is either 3-D potential flow on the whole plate
(:mod:`magfin.fluid.added_mass3d`, the default where the fluid asks for a finite plate) or 2-D
strips. The one-coordinate model is the one-mode Rayleigh–Ritz reduction of this structure on the
static shape (tested: its K and strip mass come out exactly); the first FE mode is the better
single mode, and the report compares the two.

The magnets' force is nonlinear. At amplitude A at the magnet it enters as its harmonic-balance
(describing-function) stiffness ``k_m(A) = -(1/(pi A)) ∫ F(x_c + A cos th) cos th dth``, which
tends to the linearised ``-m (k - Det)`` at the center as A -> 0; the caller supplies it. The
modes are then those of the linear structure with that spring. The multi-mode motion with the
magnets' force kept nonlinear is integrated in time by :mod:`magfin.structure.modal_dynamics`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import scipy.linalg
from numpy.typing import NDArray

from magfin.core.errors import MagfinError, check_finite
from magfin.fluid.added_mass3d import extrapolated_added_mass
from magfin.fluid.hydrodynamics import Fluid, ThrustSection, fluid_terms, magnet_mass
from magfin.fluid.panel_lattice import PanelLattice, rectangle_lattice
from magfin.parts.beam import Beam
from magfin.parts.magnets import CylinderMagnet
from magfin.structure.beamshape import deflection_shape
from magfin.structure.febeam import FEBeam, PointMass, PointSpring, Segment

FloatArray = NDArray[np.floating[Any]]

#: Modes a study may ask for.
MAX_MODES = 12
#: First root of the cantilever's characteristic equation cos(b) cosh(b) = -1.
CANTILEVER_ROOT = 1.8751040687119611
#: The thrust section counts as rigid when its own first cantilever frequency (clamped at the
#: support, in the fluid with strip added mass) is at least this many times the fin's first
#: frequency. A base-driven cantilever below resonance moves its tip beyond the rigid motion by
#: about r^2/(1 - r^2) of it (one mode, frequency ratio r), 12.5 % at r = 1/3.
RIGID_FREQUENCY_RATIO = 3.0
#: The coarse panel lattice's panels across the fin (the fine one has twice as many).
PANELS_ACROSS = 8
ADDED_MASS_METHODS = ("panel", "strip", "none")


@dataclass(frozen=True)
class FlexibleFin:
    """The fin as one flexible structure, against the one-coordinate (rigid-section) model (SI).

    Parameters
    ----------
    frequencies_hz : tuple of float
        The FE modes' frequencies at small amplitude (magnets linearised at the center), (n,).
    rigid_frequency_hz : float, Hz
        The one-coordinate model's sqrt(Det)/(2 pi) with its moving mass (Hz).
    frequency_difference : float, -
        frequencies_hz[0]/rigid_frequency_hz - 1 (-).
    modal_mass, modal_added_mass : float, kg
        Mode 1's mass and the fluid's part of it, referred to the magnet (kg): ``v^T M v`` with
        the mode scaled to 1 at the magnet.
    modal_stiffness : float, N/m
        Mode 1's beam stiffness at the magnet, magnets excluded (N/m): the analogue of K.
    rigid_mass, rigid_added_mass, rigid_stiffness : float
        The one-coordinate model's m, its added mass (rigid-plate factor or strips) and K.
    static_shape_added_mass : float, kg
        This added-mass method applied to the one-coordinate model's static shape (kg): against
        ``rigid_added_mass`` it isolates the added-mass method from the change of shape.
    magnet_stiffness : float, N/m
        The magnets' linearised stiffness at the center, -m (k - Det) (N/m; negative).
    amplitude : float, m
        A at the magnet (m).
    magnet_stiffness_at_amplitude : float, N/m
        Its describing-function value at A (N/m).
    frequency_at_amplitude_hz, rigid_frequency_at_amplitude_hz : float, Hz
        Mode 1 and the one-coordinate model with that stiffness (harmonic balance, Hz).
    trailing_edge_amplitude, rigid_trailing_edge_amplitude : float, m
        Amplitude of the trailing edge (the thrust section's end; m) in mode 1 at A, and in the
        rigid-section model; 0 without a thrust section (the support does not move).
    trailing_edge_ratio : float or None, -
        Their ratio (-), None without a thrust section.
    section_cantilever_hz : float or None, Hz
        The thrust section's first frequency clamped at the support in the fluid (Hz), or None.
    rigid_ok : bool
        section_cantilever_hz >= RIGID_FREQUENCY_RATIO x frequencies_hz[0] (True without a
        section).
    added_mass_method : str
        "panel", "strip" or "none".
    added_mass_error : float, -
        The panel method's error estimate for the static shape (-; the extrapolation's change
        from panels (n/2, n) to (n, 2n), generous), 0 for strips.
    elements : int
        Finite elements used.
    nodes, shapes : tuple of float, tuple of tuple of float
        Node positions (m) and the modes' deflections scaled to 1 at the magnet, (p,), (n, p).
    """

    frequencies_hz: tuple[float, ...]
    rigid_frequency_hz: float
    frequency_difference: float
    modal_mass: float
    modal_added_mass: float
    modal_stiffness: float
    rigid_mass: float
    rigid_added_mass: float
    rigid_stiffness: float
    static_shape_added_mass: float
    magnet_stiffness: float
    amplitude: float
    magnet_stiffness_at_amplitude: float
    frequency_at_amplitude_hz: float
    rigid_frequency_at_amplitude_hz: float
    trailing_edge_amplitude: float
    rigid_trailing_edge_amplitude: float
    trailing_edge_ratio: float | None
    section_cantilever_hz: float | None
    rigid_ok: bool
    added_mass_method: str
    added_mass_error: float
    elements: int
    nodes: tuple[float, ...]
    shapes: tuple[tuple[float, ...], ...]

    def to_dict(self) -> dict[str, Any]:
        """Every field as plain JSON data, with the rigid-section criterion as text.

        Returns
        -------
        dict of str to Any
            The fields in their units (Hz, kg, N/m, m, -), ``rigid_criterion`` a sentence.
        """
        d = {f: getattr(self, f) for f in self.__dataclass_fields__}
        d["frequencies_hz"] = list(self.frequencies_hz)
        d["nodes"] = list(self.nodes)
        d["shapes"] = [list(s) for s in self.shapes]
        d["rigid_criterion"] = (f"thrust section's cantilever frequency >= "
                                f"{RIGID_FREQUENCY_RATIO:g} x the fin's first")
        return d


@dataclass(frozen=True)
class FinStructure:
    """The fin's FE beam and the fluid's added mass on it (SI).

    Parameters
    ----------
    beam : FEBeam
        The FE beam (body masses, the magnets' spring at the magnet's node).
    added_mass : ndarray or None
        Strips: the (d, d) matrix on the free degrees of freedom. Panels: (b, b) on ``basis``.
        None without a fluid.
    basis : ndarray or None
        (d, b) Ritz vectors the panel added mass is computed on (the static shape and the
        lowest modes with strip added mass), or None for strips.
    added_mass_error : float, -
        The panel method's error estimate (-), 0 for strips.
    magnet_position, tip : float, m
        s of the fin magnet and of the trailing edge (m).
    """

    beam: FEBeam
    added_mass: FloatArray | None
    basis: FloatArray | None
    added_mass_error: float
    magnet_position: float
    tip: float

    def solve(self, stiffness: FloatArray, n: int) -> tuple[FloatArray, FloatArray, FloatArray]:
        """The ``n`` lowest ``omega^2`` (s^-2), their vectors on the free dofs (d, n), and each
        vector's added mass (kg, mass-normalised modes: its share of the unit modal mass).

        Parameters
        ----------
        stiffness : ndarray, shape (d, d)
            Stiffness matrix on the free degrees of freedom (the beam's plus the magnets' spring).
        n : int
            Modes wanted, >= 1.

        Returns
        -------
        omega2 : ndarray, shape (n,), s^-2
        vectors : ndarray, shape (d, n)
            Mass-normalised (beam plus added mass).
        added_mass : ndarray, shape (n,), kg
        """
        m = self.beam.matrices()[1]
        if self.basis is None:
            ma = np.zeros_like(m) if self.added_mass is None else self.added_mass
            lam, vec = scipy.linalg.eigh(stiffness, m + ma, subset_by_index=[0, n - 1])
            return lam, vec, np.einsum("in,ij,jn->n", vec, ma, vec)
        phi = self.basis
        assert self.added_mass is not None
        lam, vr = scipy.linalg.eigh(phi.T @ stiffness @ phi, phi.T @ m @ phi + self.added_mass,
                                    subset_by_index=[0, n - 1])
        return lam, phi @ vr, np.einsum("in,ij,jn->n", vr, self.added_mass, vr)

    def added_mass_of(self, vector: FloatArray) -> float:
        """Added mass ``v^T M_a v`` (kg) of a free-dof vector (for panels: of its M-orthogonal
        projection on the basis, exact for the basis' own vectors).

        Parameters
        ----------
        vector : ndarray, shape (d,)
            Free degrees of freedom of a shape (deflections m, slopes -).

        Returns
        -------
        float, kg
        """
        if self.added_mass is None:
            return 0.0
        if self.basis is None:
            return float(vector @ self.added_mass @ vector)
        m = self.beam.matrices()[1]
        q = np.linalg.lstsq(self.basis.T @ m @ self.basis, self.basis.T @ m @ vector,
                            rcond=None)[0]
        return float(q @ self.added_mass @ q)


#: Ritz vectors for the panel added mass beyond the modes asked for: the lowest strip-theory
#: modes are smooth enough for the panel lattice, and mode 1 moves by < 1e-4 between 8 and 12.
EXTRA_BASIS = 6


def _geometry(fin: Beam) -> tuple[float, float, float, float, float]:
    if fin.length is None or fin.width is None or fin.thickness is None \
            or fin.magnet_position is None or fin.youngs_modulus is None:
        raise MagfinError("fin.stiffness", fin.stiffness, "a fin given by its geometry "
                          "(youngs_modulus, length, width, thickness) for its modes")
    return fin.youngs_modulus, fin.length, fin.width, fin.thickness, fin.magnet_position


def _section(fin: Beam, sec: ThrustSection) -> tuple[float, float, float, float]:
    e, _, w, t, _ = _geometry(fin)
    return ((e if sec.youngs_modulus is None else sec.youngs_modulus),
            (w if sec.chord is None else sec.chord), (t if sec.thickness is None
                                                       else sec.thickness),
            sec.density or 0.0)


def magnet_rotary_inertia(fin_magnet: CylinderMagnet, mass: float) -> float:
    """m (3 R^2 + l^2)/12 (kg m^2): the fin magnet, a solid cylinder whose axis is the direction
    of motion, turning with the beam's slope about a diameter.

    Parameters
    ----------
    fin_magnet : CylinderMagnet
        The fin's magnet, radius R and length l (m).
    mass : float, kg
        Its mass m.

    Returns
    -------
    float, kg m^2
    """
    return mass * (3 * fin_magnet.radius**2 + fin_magnet.length**2) / 12


def fin_structure(fin: Beam, fin_magnet: CylinderMagnet, *, fin_density: float,
                  magnet_density: float, magnet_stiffness: float, fluid: Fluid | None,
                  thrust_section: ThrustSection | None, added_mass: str = "panel",
                  elements: int = 40, panels_across: int = PANELS_ACROSS,
                  n_basis: int = 8, magnet_added_mass: float = 0.0,
                  wall: bool = False) -> FinStructure:
    """The fin's FE beam, magnet and magnets' spring, and the fluid's added mass on it.

    Parameters
    ----------
    fin, fin_magnet : Beam, CylinderMagnet
        The beam (by its geometry) and the magnet on it.
    fin_density, magnet_density : float, kg/m^3
        rho (kg/m^3), > 0; the thrust section's density defaults to the fin's.
    magnet_stiffness : float, N/m
        The magnets' stiffness at the magnet (N/m), negative when they destabilise.
    fluid : Fluid or None
        The fluid, or None (vacuum).
    thrust_section : ThrustSection or None
        The plate beyond the second support (own E, chord, thickness, density), or None.
    added_mass : str
        "panel" (3-D, :mod:`magfin.fluid.added_mass3d`), "strip" (rho pi w^2/4 per length) or
        "none"; ignored without a fluid.
    elements : int
        Finite elements in all (>= 4).
    panels_across : int
        Panels across the coarse lattice (even, >= 2); the fine one has twice as many.
    n_basis : int
        Strip-theory modes in the panel method's Ritz basis (with the static shape).
    magnet_added_mass : float, kg
        The fin magnet's own added mass (kg), >= 0, at its node
        (:func:`magfin.fluid.body_added_mass.magnet_added_mass`); 0 by default.
    wall : bool
        Confine the fluid by the hull's wall at the first support (the plane s = 0 normal to
        the plate, by images in the panel lattice: :mod:`magfin.fluid.added_mass3d`); panel
        added mass only. Off by default.

    Returns
    -------
    FinStructure
    """
    e, L, w, t, y = _geometry(fin)
    m_added = check_finite("magnet_added_mass", magnet_added_mass, nonnegative=True, unit="kg")
    rho_f = check_finite("fin.density", fin_density, positive=True, unit="kg/m^3")
    m_mag = magnet_mass(fin_magnet, magnet_density)
    if added_mass not in ADDED_MASS_METHODS:
        raise MagfinError("added_mass", added_mass, 'one of "panel", "strip", "none"')
    method = "none" if fluid is None else added_mass
    if wall and method != "panel":
        raise MagfinError("wall", wall, 'the "panel" added mass in a fluid (the hull wall is a '
                          "3-D effect strips do not see)")
    segs = [Segment(L, e * w * t**3 / 12, rho_f * w * t)]
    patches = [(0.0, L, w)]
    if thrust_section is not None:
        ec, c, tc, rc = _section(fin, thrust_section)
        lc = thrust_section.length
        segs.append(Segment(lc, ec * c * tc**3 / 12, (rc or rho_f) * c * tc))
        patches.append((L, L + lc, c))
    beam = FEBeam(tuple(segs), supports=(0.0, L),
                  point_masses=(PointMass(y, m_mag + m_added,
                                          magnet_rotary_inertia(fin_magnet, m_mag)),),
                  point_springs=(PointSpring(y, magnet_stiffness),), elements=elements)
    ma, basis, err = None, None, 0.0
    if fluid is not None and method != "none":
        # the same mesh with only the strips' rho pi w^2/4 per length: its consistent mass matrix
        strips = FEBeam(tuple(Segment(sg.length, sg.bending_stiffness,
                                      fluid.density * math.pi * p[2] ** 2 / 4)
                              for sg, p in zip(segs, patches, strict=True)),
                        supports=(0.0, L), point_springs=(PointSpring(y, 0.0),),
                        point_masses=(PointMass(y, 0.0),), elements=elements)
        ma = strips.matrices()[1]
    if fluid is not None and method == "panel":
        assert ma is not None
        k, m = beam.matrices()
        nb = min(len(k) - 1, n_basis)
        _, vec = scipy.linalg.eigh(k, m + ma, subset_by_index=[0, nb - 1])
        raw = np.column_stack([_static_vector(beam, L, y), vec])
        chol = np.linalg.cholesky(raw.T @ (m + ma) @ raw)
        basis = np.linalg.solve(chol, raw.T).T  # M-orthonormal: basis^T (m + ma) basis = I
        narrow = min(p[2] for p in patches)
        total = patches[-1][1]

        def build(n: int) -> tuple[PanelLattice, FloatArray]:
            # at least (nb + 1)/4 panels along per panel across: the basis' highest mode keeps
            # ~3 coarse panels a half-wave (fewer made the extrapolated matrix indefinite for
            # 10 and 12 modes); the default bases (nb <= 10) keep square panels
            lat = rectangle_lattice(patches, along=max(4, round(n * total / narrow),
                                                       round(n * (nb + 1) / 4)), across=n)
            return lat, beam.shape_matrix(lat.centres[:, 0]) @ basis

        ext = extrapolated_added_mass(build, fluid.density, panels_across,
                                      wall_x=0.0 if wall else None)
        ma = ext.extrapolated
        # the estimate for the static shape (basis vector 0), the shape mode 1 is near
        if ext.previous is not None:
            err = abs(float(ext.previous[0, 0] - ma[0, 0]) / float(ma[0, 0]))
    return FinStructure(beam=beam, added_mass=ma, basis=basis, added_mass_error=err,
                        magnet_position=y, tip=beam.length)


def _static_vector(beam: FEBeam, length: float, magnet_position: float) -> FloatArray:
    """The one-coordinate model's static shape on the free dofs (exact: cubic between the magnet
    and the supports, straight beyond, and the magnet and supports are nodes)."""
    x = beam.nodes()
    full = np.empty(2 * len(x))
    full[0::2] = deflection_shape(x, length, magnet_position)
    full[1::2] = deflection_shape(x, length, magnet_position, derivative=1)
    keep = np.ones(2 * len(x), dtype=bool)
    keep[[2 * int(np.argmin(np.abs(x - s))) for s in beam.supports]] = False
    return np.asarray(full[keep])


def reduce_fin(fin: Beam, fin_magnet: CylinderMagnet, *, fin_density: float,
               magnet_density: float, fluid: Fluid | None, thrust_section: ThrustSection | None,
               magnet_stiffness: Callable[[float], float], amplitude: float, n_modes: int = 2,
               added_mass: str = "panel", elements: int = 40) -> FlexibleFin:
    """Modes of the flexible fin and their one-mode reduction against the one-coordinate model.

    Parameters
    ----------
    fin, fin_magnet, fin_density, magnet_density, fluid, thrust_section, added_mass, elements
        As :func:`fin_structure`.
    magnet_stiffness : callable
        ``A -> k_m(A)`` (N/m): the magnets' describing-function stiffness at amplitude A (m);
        ``A = 0`` gives the linearised value at the center.
    amplitude : float, m
        A at the magnet (m), > 0.
    n_modes : int
        Modes reported, 2 to :data:`MAX_MODES`.

    Returns
    -------
    FlexibleFin
    """
    if isinstance(n_modes, bool) or not isinstance(n_modes, (int, np.integer)) \
            or not 2 <= n_modes <= MAX_MODES:
        raise MagfinError("n_modes", n_modes, f"an integer from 2 to {MAX_MODES}")
    if isinstance(elements, bool) or not isinstance(elements, (int, np.integer)) \
            or not 4 <= elements <= 400:
        raise MagfinError("elements", elements, "an integer from 4 to 400")
    a = check_finite("amplitude", amplitude, positive=True, unit="m")
    k0 = check_finite("magnet_stiffness", magnet_stiffness(0.0), unit="N/m")
    ka = check_finite("magnet_stiffness", magnet_stiffness(a), unit="N/m")
    st = fin_structure(fin, fin_magnet, fin_density=fin_density, magnet_density=magnet_density,
                       magnet_stiffness=k0, fluid=fluid, thrust_section=thrust_section,
                       added_mass=added_mass, elements=elements,
                       n_basis=max(8, n_modes + EXTRA_BASIS))
    k, m = st.beam.matrices()
    # the magnet's deflection as a row of the free dofs: the magnets' spring is k0 col col^T
    col = st.beam.shape_matrix([st.magnet_position])[0]
    tip = st.beam.shape_matrix([st.tip])[0]
    k_beam = k - k0 * np.outer(col, col)
    lam, vec, _ = st.solve(k, n_modes)
    if lam[0] <= 0:
        raise MagfinError("design", float(lam[0]), "a fin stable about its center (the lowest "
                          "eigenvalue of the beam with the magnets > 0 s^-2)")
    vec = vec / (col @ vec)  # every mode 1 at the magnet
    v1 = vec[:, 0]
    ma1 = st.added_mass_of(v1)
    rigid_fluid = None if fluid is None else replace(
        fluid, added_mass_model="strip" if added_mass == "strip" else fluid.added_mass_model)
    terms = fluid_terms(fin, fin_magnet, fin_density=fin_density, magnet_density=magnet_density,
                        fluid=rigid_fluid, thrust_section=thrust_section)
    m_rigid, K = terms.mass.total, fin.K
    f_rigid = math.sqrt((K + k0) / m_rigid) / (2 * math.pi)
    _, L, _, _, y = _geometry(fin)
    ma_static = st.added_mass_of(_static_vector(st.beam, L, y))
    # at amplitude A: the same structure with the describing-function spring
    lam_a, vec_a, _ = st.solve(k_beam + ka * np.outer(col, col), 1)
    if lam_a[0] <= 0:
        raise MagfinError("amplitude", a, "an amplitude at which the fin still oscillates about "
                          "its center (the magnets' describing-function stiffness below the "
                          "beam's)")
    f_a = math.sqrt(lam_a[0]) / (2 * math.pi)
    f_rigid_a = math.sqrt(max(K + ka, 0.0) / m_rigid) / (2 * math.pi)
    te = abs(float(tip @ vec_a[:, 0]) / float(col @ vec_a[:, 0])) * a \
        if thrust_section is not None else 0.0
    te_rigid = abs(terms.shape.tip) * a
    f1 = math.sqrt(lam[0]) / (2 * math.pi)
    cant = None
    ok = True
    if thrust_section is not None:
        ec, c, tc, rc = _section(fin, thrust_section)
        mu = (rc or fin_density) * c * tc + (0.0 if fluid is None
                                             else fluid.density * math.pi * c * c / 4)
        cant = CANTILEVER_ROOT**2 / (2 * math.pi * thrust_section.length**2) * math.sqrt(
            ec * c * tc**3 / 12 / mu)
        ok = bool(cant >= RIGID_FREQUENCY_RATIO * f1)
    dfl, _ = st.beam.expand(vec)
    shapes = tuple(tuple(float(v) for v in dfl[:, i]) for i in range(n_modes))
    nodes = st.beam.nodes()
    return FlexibleFin(
        frequencies_hz=tuple(float(f) for f in np.sqrt(lam) / (2 * math.pi)),
        rigid_frequency_hz=f_rigid, frequency_difference=f1 / f_rigid - 1,
        modal_mass=float(v1 @ m @ v1) + ma1, modal_added_mass=ma1,
        modal_stiffness=float(v1 @ k_beam @ v1), rigid_mass=m_rigid,
        rigid_added_mass=terms.mass.added, rigid_stiffness=K, static_shape_added_mass=ma_static,
        magnet_stiffness=k0, amplitude=a, magnet_stiffness_at_amplitude=ka,
        frequency_at_amplitude_hz=f_a, rigid_frequency_at_amplitude_hz=f_rigid_a,
        trailing_edge_amplitude=te, rigid_trailing_edge_amplitude=te_rigid,
        trailing_edge_ratio=te / te_rigid if thrust_section is not None and te_rigid else None,
        section_cantilever_hz=cant, rigid_ok=ok,
        added_mass_method="none" if fluid is None else added_mass,
        added_mass_error=st.added_mass_error, elements=len(nodes) - 1,
        nodes=tuple(float(s) for s in nodes), shapes=shapes)

