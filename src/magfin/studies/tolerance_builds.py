"""Many builds of one design at once: the model constants of each, and its fixed points.

A build is the design with each spread dimension set to its sampled value through the one design
path (:func:`magfin.studies.tolerance_dimensions.build`, through
:func:`~magfin.design.families.design_family` and :meth:`Design.override`). Building a million
designs one by one costs minutes, so the constants are composed instead: each dimension moves the
model in one way that the one path is asked about on a Chebyshev grid of its sampled range
(:func:`magfin.studies.tolerance_tables.table`) -- the logarithm of k, the logarithm of each magnet
term's strength, each term's position and the two contact distances. A build's constants are the
nominal ones with every dimension's change added (logarithms: products). That holds where the
parameters act on separate factors (a magnet's remanence, radius and length on its own constant, the
beam's dimensions on K, the mass on both): :func:`magfin.studies.tolerance.tolerance`'s check
builds some samples through the one path and refuses the study where the composition is not
exact.

The fixed points of all builds follow from F(x) = sum_t s_t f_t(x - x_t) - k x with F''' > 0 (every
term attracting): F'' rises through one zero, so F' has at most two, and F at most three; the
center is F's root between F''s zeros when F changes sign there, the saddles its roots outside
them. Each root is found by a safeguarded Newton iteration (bisection when a step leaves the
bracket) on arrays of builds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from magfin.core.errors import MagfinError
from magfin.dynamics.equilibria import SEARCH_MARGIN
from magfin.physics.forcelaw import ForceLaw, PowerLaw

if TYPE_CHECKING:
    from magfin.design import Design
    from magfin.physics.model import Model
    from magfin.studies.tolerance_banks import LawBank
    from magfin.studies.tolerance_tables import _Table

FloatArray = NDArray[np.float64]


def _term_strength(law: ForceLaw) -> float:
    c = getattr(law, "c", None)
    if not isinstance(c, float) or c == 0:
        raise MagfinError("--force-law", type(law).__name__, "a force law with a nonzero magnet "
                          "constant c (dipole or exact), or magpylib's (through its dipole "
                          "proxy, magfin.studies.tolerance_magpylib), for a tolerance study")
    return c


#: Measured cost (s) of one exact-law table (:class:`magfin.magnetics.cylinder.CylinderLaw` of
#: a new geometry, the paper's magnets, process time): every build of a radius or length spread
#: has its own.
CYLINDER_TABLE_S = 0.031


def _laws(m: Model) -> tuple[ForceLaw, ...]:
    """One law per fixed magnet, without the coil's bias (kept apart: it does not scale)."""
    if m.laws is not None:
        return tuple(m.laws)
    return tuple(PowerLaw(c, m.alpha) for c in m.c)


def _log_ratio(v: float, v0: float) -> float:
    """log(v/v0), 0 where both are 0 (a damping or drag the design does not have)."""
    if v0 == 0:
        return 0.0 if v == 0 else math.inf
    return math.log(v / v0)


@dataclass(frozen=True)
class Nominal:
    """The nominal design's model as arrays: terms, positions, contact distances, bias.

    The coil's bias ``b`` (:attr:`magfin.physics.model.Model.bias`, per unit mass, a dipole-law
    term ``-b`` at the left magnet and ``+b`` at the right) is kept apart from the magnets'
    laws: no spread changes it, so it is the same in every build. Per-unit-mass constants as in
    :class:`~magfin.physics.model.Model`.

    Parameters
    ----------
    k : float, s^-2
        The spring constant per unit mass, K/m.
    laws : tuple of ForceLaw
        One force law per fixed magnet, the coil's bias left out.
    c : ndarray, shape (T,), m^(alpha+1) s^-2
        Each law's magnet constant c (its strength, per unit mass).
    positions : ndarray, shape (T,), m
        The magnets' positions.
    contact : ndarray, shape (2,), m
        The contact distances (left, right).
    left, right : int
        Indices of the magnets next to the fin, on either side of it.
    bias : float, m^(alpha+1) s^-2
        The coil's bias b per unit mass.
    alpha : float, -
        The dipole-law exponent of the bias term.
    gamma : float, s^-1
        The stated linear damping (``damping_ratio`` or ``gamma``), without the wake's.
    wake : float, s^-1
        The wake's damping.
    loss_factor : float, -
        The fin's material loss factor eta (structural damping eta k / omega_0).
    drag : float, 1/m
        The quadratic drag per unit mass.
    mass : float, kg
        The moving mass.
    remanence_fin : float, T
        The fin magnet's remanence.
    magpylib : bool
        The laws are magpylib's; the strengths ``c`` and the builds' features are the dipole
        proxy's (:mod:`magfin.studies.tolerance_magpylib`).
    """

    k: float
    laws: tuple[ForceLaw, ...]
    c: FloatArray
    positions: FloatArray
    contact: FloatArray
    left: int
    right: int
    bias: float = 0.0
    alpha: float = 4.0
    gamma: float = 0.0
    wake: float = 0.0
    loss_factor: float = 0.0
    drag: float = 0.0
    mass: float = 1.0
    remanence_fin: float = 1.0
    magpylib: bool = False

    @classmethod
    def of(cls, design: Design) -> Nominal:
        """The nominal model of ``design`` as arrays.

        Parameters
        ----------
        design : Design
            The nominal design, under any force law. Under magpylib's the laws are the
            design's magpylib tables and the strengths ``c`` (and every build's features) come
            from the design under the dipole law (:mod:`magfin.studies.tolerance_magpylib`).

        Returns
        -------
        Nominal
        """
        m = design.model()
        magpylib = design.force_law == "magpylib"
        pos = np.array(m.positions, dtype=float)
        laws = _laws(m)
        if magpylib:
            from magfin.studies.tolerance_magpylib import proxy

            c = np.array([_term_strength(w) for w in _laws(proxy(design).model())])
        else:
            c = np.array([_term_strength(w) for w in laws])
        lo, hi = m.domain
        return cls(m.k, laws, c, pos, np.array(design.contact_sides, dtype=float),
                   int(np.flatnonzero(pos == lo)[0]), int(np.flatnonzero(pos == hi)[0]),
                   float(m.bias), float(m.alpha), float(design.damping[0]),
                   float(design.wake_gamma), float(design.loss_factor), float(m.drag),
                   float(design.mass), float(design.fin_magnet.remanence), magpylib)

    @property
    def size(self) -> int:
        """Length of :meth:`features`."""
        return 1 + 2 * len(self.laws) + 2 + 5

    def features(self, design: Design, free: tuple[int, ...] = ()) -> FloatArray:
        """What a build changes, as one vector: log k ratio, log strength ratios, positions,
        contact distances, log ratios of the stated damping (``damping_ratio`` or ``gamma``)
        and the wake's, the drag, the mass and the fin magnet's remanence (the coil's force per
        ampere is proportional to it). The fin's structural damping ``eta k / omega_0`` is not
        composed: it depends on the build's center (:meth:`Builds.damping`). The terms ``free``
        may change shape (a :class:`~magfin.studies.tolerance_banks.LawBank` follows them):
        their strength ratio is left to the bank (0 here).

        Under the magpylib law ``design`` is a build of the dipole proxy
        (:func:`magfin.studies.tolerance_magpylib.proxy`): its strength ratios are the magpylib
        laws' factors, and the shape changes are found from the parts
        (:func:`magfin.studies.tolerance_magpylib.shape_terms`), not here.

        Parameters
        ----------
        design : Design
            A build with the nominal design's magnets (under the magpylib law: of its proxy).
        free : tuple of int
            Indices of the terms whose shape a law bank follows.

        Returns
        -------
        ndarray, shape (size,)
            The log ratios (-), positions (m) and contact distances (m) in the order above.
        """
        m = design.model()
        if len(m.positions) != len(self.laws):
            raise MagfinError("--spread", design.name, "builds with the nominal design's magnets")
        laws = _laws(m)
        c = np.array([_term_strength(w) for w in laws])
        for t, (p, w, w0, s) in enumerate(zip(m.positions, laws, self.laws, c / self.c,
                                              strict=True)):
            if t in free or self.magpylib:
                continue
            gaps = -p * np.array([1.0, 0.6, 0.3])
            f, f0 = w.force(gaps), s * w0.force(gaps)
            if not np.all(np.abs(f - f0) <= 1e-11 * np.abs(f)):
                raise MagfinError("--spread", "a parameter of the magnets' shape",
                                  "parameters that scale the force law (remanence, mass, beam) "
                                  "or move the magnets under this force law; their shape "
                                  "(radius, length) only under force_law = \"dipole\" (the "
                                  f"exact law's table costs ~{CYLINDER_TABLE_S:g} s per "
                                  "geometry: ~20 min for 20,000 builds of two magnets)")
        with np.errstate(divide="ignore", invalid="ignore"):
            logs = np.log(c / self.c)
        logs[list(free)] = 0.0
        return np.concatenate([[math.log(m.k / self.k)], logs, np.array(m.positions),
                               self.contact,  # per build: tolerance_fail.Geometry
                               [_log_ratio(design.damping[0], self.gamma),
                                _log_ratio(design.wake_gamma, self.wake),
                                _log_ratio(m.drag, self.drag),
                                math.log(design.mass / self.mass),
                                math.log(design.fin_magnet.remanence / self.remanence_fin)]])


@dataclass
class Builds:
    """The model constants of ``n`` builds as arrays (SI, per unit mass); the bias is the
    nominal's.

    Parameters
    ----------
    nominal : Nominal
        The nominal design's model.
    k : ndarray, shape (n,), s^-2
        The spring constant per unit mass.
    scale : ndarray, shape (n, T), -
        Each term's strength relative to the nominal law.
    pos : ndarray, shape (n, T), m
        The terms' positions.
    contact : ndarray, shape (n, 2), m
        The contact distances (left, right).
    gamma : ndarray, shape (n,), s^-1
        The stated and the wake's damping, without the structural (:meth:`damping`).
    drag : ndarray, shape (n,), 1/m
        The quadratic drag per unit mass.
    mass : ndarray, shape (n,), kg
        The moving mass.
    kf_scale : ndarray, shape (n,), -
        The fin magnet's remanence over the nominal's.
    banks : tuple of LawBank
        Law banks for the terms whose shape changes (:mod:`magfin.studies.tolerance_banks`).
    weights : tuple of ndarray
        Each bank's weights of every build, shape (n, ...).
    """

    nominal: Nominal
    k: FloatArray
    scale: FloatArray
    pos: FloatArray
    contact: FloatArray
    gamma: FloatArray
    drag: FloatArray
    mass: FloatArray
    kf_scale: FloatArray
    banks: tuple[LawBank, ...] = ()
    weights: tuple[FloatArray, ...] = ()

    def _term(self, t: int, x: FloatArray, rows: NDArray[np.intp], order: int) -> FloatArray:
        """Term t's d^order f at ``x`` for builds ``rows``, strength included."""
        d = x - self.pos[rows, t]
        for bank, w in zip(self.banks, self.weights, strict=True):
            if bank.term == t:
                return np.asarray(self.scale[rows, t] * bank.force(w[rows], d, order))
        return np.asarray(self.scale[rows, t] * self.nominal.laws[t].force(d, order))

    def deriv(self, x: FloatArray, rows: NDArray[np.intp], order: int) -> FloatArray:
        """d^order F at ``x`` (m) for builds ``rows`` (m s^-2 m^-order).

        Parameters
        ----------
        x : ndarray, m
            Positions, one per row of ``rows`` (or broadcastable to them).
        rows : ndarray of int
            The builds.
        order : int
            Derivative order n >= 0.

        Returns
        -------
        ndarray, m s^-2 m^-order
            d^n F (spring, magnets and bias), the shape of ``x``.
        """
        out = (-self.k[rows] * x if order == 0 else -self.k[rows] if order == 1
               else np.zeros_like(x))
        n = self.nominal
        for t in range(len(n.laws)):
            out = out + self._term(t, x, rows, order)
        if n.bias != 0:  # the coil's dipole-law bias: -b at the left magnet, +b at the right
            unit = PowerLaw(n.bias, n.alpha)
            out = out + unit.force(x - self.pos[rows, n.right], order) \
                - unit.force(x - self.pos[rows, n.left], order)
        return np.asarray(out)

    def magnitude(self, x: FloatArray, rows: NDArray[np.intp], order: int) -> FloatArray:
        """Sum of the magnitudes of d^order F's terms at ``x`` (what analyse() calls a fixed
        point's scale for order 1).

        Parameters
        ----------
        x : ndarray, m
            Positions, one per row of ``rows`` (or broadcastable to them).
        rows : ndarray of int
            The builds.
        order : int
            Derivative order n >= 0.

        Returns
        -------
        ndarray, m s^-2 m^-order
            The sum of |k x| (or k) and each term's |d^n f|, the shape of ``x``.
        """
        n = self.nominal
        out = self.k[rows] * (np.abs(x) if order == 0 else 1.0 if order == 1 else 0.0)
        for t in range(len(n.laws)):
            out = out + np.abs(self._term(t, x, rows, order))
        if n.bias != 0:
            unit = PowerLaw(abs(n.bias), n.alpha)
            out = out + np.abs(unit.force(x - self.pos[rows, n.right], order)) \
                + np.abs(unit.force(x - self.pos[rows, n.left], order))
        return np.asarray(out)

    def damping(self, rows: NDArray[np.intp], det: FloatArray) -> FloatArray:
        """The model's gamma (s^-1) of builds ``rows`` with Det ``det`` at their center (NaN:
        none): the composed part plus the fin's structural ``eta k / omega_0``
        (:func:`magfin.structure.material_damping.structural_gamma`, omega_0 = sqrt(Det), or
        sqrt(k) without a center).

        Parameters
        ----------
        rows : ndarray of int
            The builds.
        det : ndarray, shape (len(rows),), s^-2
            -F'(center) of each build (NaN or <= 0: no center).

        Returns
        -------
        ndarray, shape (len(rows),), s^-1
            The damping rate gamma of each build.
        """
        k = self.k[rows]
        w0 = np.where(np.isfinite(det) & (det > 0), np.sqrt(np.abs(det)), np.sqrt(k))
        return np.asarray(self.gamma[rows] + self.nominal.loss_factor * k / w0)

    def part(self, a: int, b: int) -> Builds:
        """Builds ``a`` to ``b`` (a slice).

        Parameters
        ----------
        a, b : int
            First build and one past the last.

        Returns
        -------
        Builds
        """
        return Builds(self.nominal, self.k[a:b], self.scale[a:b], self.pos[a:b],
                      self.contact[a:b], self.gamma[a:b], self.drag[a:b], self.mass[a:b],
                      self.kf_scale[a:b], self.banks, tuple(w[a:b] for w in self.weights))

    def domain(self, rows: NDArray[np.intp]) -> tuple[FloatArray, FloatArray]:
        """The search interval of each build, as :func:`~magfin.dynamics.equilibria.analyse`'s.

        Parameters
        ----------
        rows : ndarray of int
            The builds.

        Returns
        -------
        lo, hi : ndarray, shape (len(rows),), m
            The magnets' positions moved in by SEARCH_MARGIN of the gap.
        """
        lo, hi = self.pos[rows, self.nominal.left], self.pos[rows, self.nominal.right]
        w = SEARCH_MARGIN * (hi - lo)
        return lo + w, hi - w


def compose(nominal: Nominal, tables: list[_Table], values: FloatArray,
            banks: tuple[LawBank, ...] = ()) -> Builds:
    """The builds of ``values`` (n, dims) from the dimensions' tables and the shape banks.

    Parameters
    ----------
    nominal : Nominal
        The nominal design's model.
    tables : list of _Table
        Each dimension's table of :meth:`Nominal.features` changes
        (:func:`magfin.studies.tolerance_tables.table`), in the columns' order.
    values : ndarray, shape (n, dims), SI
        Each build's value of each dimension (clipped to its table's range).
    banks : tuple of LawBank
        Law banks for the terms whose shape changes.

    Returns
    -------
    Builds
    """
    n, t = values.shape[0], len(nominal.laws)
    f = np.zeros((n, nominal.size))
    for j, tab in enumerate(tables):
        f += tab(np.clip(values[:, j], tab.lo, tab.hi))
    g = 1 + 2 * t + 2
    return Builds(nominal, nominal.k * np.exp(f[:, 0]), np.exp(f[:, 1:1 + t]),
                  nominal.positions + f[:, 1 + t:1 + 2 * t], nominal.contact + f[:, 1 + 2 * t:g],
                  nominal.gamma * np.exp(f[:, g]) + nominal.wake * np.exp(f[:, g + 1]),
                  nominal.drag * np.exp(f[:, g + 2]), nominal.mass * np.exp(f[:, g + 3]),
                  np.exp(f[:, g + 4]), banks, tuple(bk.weights(values) for bk in banks))
