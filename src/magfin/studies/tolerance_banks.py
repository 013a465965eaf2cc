"""The exact law of builds whose magnets change shape: a bank of laws in the shape parameters.

Under the exact coaxial law (:class:`magfin.magnetics.cylinder.CylinderLaw`) a magnet's radius or
length (or the fin magnet's) changes the law's shape, not only its strength: each geometry has its
own table, ~0.03 s to build (:data:`magfin.studies.tolerance_builds.CYLINDER_TABLE_S`), too slow
for one per build. The force at a fixed gap is analytic in the magnets' sizes, so a term's law
over the sampled sizes is interpolated instead: the laws at the Chebyshev points of each shape
dimension that changes it (a tensor grid when several do), combined with each build's barycentric
weights, ``f_t(d; v) = sum_k w_k(v) f_t(d; v_k)``. The number of points per dimension is doubled
(from :data:`BANK_NODES`) until the bank is within :data:`BANK_RTOL` of the law built at random
points of the sampled box, at gaps from the contact to the rest position. Each law is evaluated
at the build's distance from the touching point (:meth:`LawBank.force`), where it is analytic
in the sizes.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import product
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from magfin.core.errors import MagfinError
from magfin.physics.forcelaw import ForceLaw, PowerLaw

if TYPE_CHECKING:
    from magfin.design import Design

#: A sample dimension (:class:`magfin.studies.tolerance_dimensions.Dimension`: ``label``,
#: ``nominal``, ``setter(design, value)``), and the nominal model
#: (:class:`~magfin.studies.tolerance_builds.Nominal`); not imported (that module uses this one).
Dimension = Any
Nominal = Any

FloatArray = NDArray[np.float64]

#: Chebyshev points per shape dimension tried, in turn (9 reach ~1e-12 for spreads of a few
#: per cent; the points of two sizes are not nested, so each try builds its tables anew).
BANK_NODES = (9, 13, 17)


class BankError(MagfinError):
    """No bank of at most :data:`MAX_BANK` tables follows the spreads to the tolerance (the
    study then evaluates its builds one by one, :mod:`magfin.studies.tolerance_direct`).

    Parameters
    ----------
    parameter : str
        ``"--spread"``.
    value : Any
        The spreads' labels.
    allowed : str
        What a bank would need, in words.
    """


#: Largest relative disagreement of a bank with the law it stands for (its rounding is ~1e-14;
#: the fixed points then move by about this relative amount). Every law of a bank is evaluated
#: at every step, so the bank's size sets the cost: 1e-8 takes 9 points a dimension for spreads
#: of ~3 % (81 laws a magnet), 1e-9 takes 17 (289 laws, 3.5 times slower).
BANK_RTOL = 1e-8
#: The bank is checked (and holds) from this fraction of the way from the contact to the rest
#: position outwards (0.7 mm for the paper's magnets). Nearer the contact the force is not
#: analytic in the radii uniformly (equal radii: F' ~ log of the distance, the rims touch;
#: unequal: a feature on the scale of their difference), and the bank is less accurate there:
#: orbits reaching that close (f(A), turns) carry that error; the fixed points lie farther out.
NEAR_CONTACT = 0.1
#: Largest number of laws in one bank (17^2: a magnet's radius and length together; three shape
#: dimensions of one magnet need 9^3 = 729 tables, ~25 s to build, and are refused).
MAX_BANK = 300


def cheb_points(lo: float, hi: float, n: int) -> FloatArray:
    """n Chebyshev points of the first kind on [lo, hi] (one point if lo == hi).

    Parameters
    ----------
    lo, hi : float
        The interval's ends (the dimension's unit, SI), lo <= hi.
    n : int
        Number of points, >= 1.

    Returns
    -------
    ndarray, shape (n,) or (1,)
        The points, from hi down to lo, in the unit of ``lo``.
    """
    t = np.cos(np.pi * (np.arange(n) + 0.5) / n)
    return np.asarray(lo + (hi - lo) * (t + 1) / 2) if hi > lo else np.array([lo])


def bary(nodes: FloatArray, v: FloatArray) -> FloatArray:
    """Barycentric weights (rows, nodes) of Chebyshev points of the first kind at ``v``.

    Parameters
    ----------
    nodes : ndarray, shape (n,)
        Chebyshev points of the first kind (:func:`cheb_points`), in the unit of ``v``.
    v : ndarray, shape (rows,)
        Where to interpolate, within the points' interval.

    Returns
    -------
    ndarray, shape (rows, n)
        Weights summing to 1 in each row (exactly 1 on a node that ``v`` hits).
    """
    n = nodes.size
    if n == 1:
        return np.ones((v.size, 1))
    t = np.arange(n)
    lam = (-1.0) ** t * np.sin((2 * t + 1) * np.pi / (2 * n))
    diff = v[:, None] - nodes[None, :]
    exact = diff == 0
    with np.errstate(divide="ignore", invalid="ignore"):
        q = lam / diff
    q = np.where(np.any(exact, axis=1)[:, None], exact.astype(float), q)
    return np.asarray(q / np.sum(q, axis=1)[:, None])


@dataclass(frozen=True)
class LawBank:
    """The laws of term ``term`` at the tensor grid of ``nodes`` in the dimensions ``cols``.

    Parameters
    ----------
    term : int
        Index of the magnet term (the model's ``laws``) the bank stands for.
    cols : tuple of int
        The sample dimensions (columns of the builds' values) that change its shape.
    nodes : tuple of ndarray
        The Chebyshev points of each dimension of ``cols`` (SI).
    laws : tuple of ForceLaw
        The law at each point of the tensor grid of ``nodes`` (C order).
    ranges : tuple of (float, float)
        Each dimension's valid range (SI); values outside are clipped to it.
    touch : ndarray, shape (laws,), m
        The distance at which each law's magnets' faces touch.
    contact : ndarray, shape (laws,), m
        Each law's contact distance, its table's inner end.
    inner : ndarray, shape (laws,), m^5 s^-2
        The constant c g(1) of each law's continuation inside its contact.
    """

    term: int
    cols: tuple[int, ...]
    nodes: tuple[FloatArray, ...]
    laws: tuple[ForceLaw, ...]
    ranges: tuple[tuple[float, float], ...]
    touch: FloatArray  # (laws,) the distance (m) at which each law's magnets' faces touch
    contact: FloatArray  # (laws,) each law's contact distance (m): its table's inner end
    inner: FloatArray  # (laws,) the constant c g(1) (m^5 s^-2) of each law inside its contact

    def weights(self, values: FloatArray) -> FloatArray:
        """(rows, laws) weights of each build (its dimension values ``values``).

        Parameters
        ----------
        values : ndarray, shape (rows, dimensions), SI
            The builds' dimension values (the columns ``cols`` are used).

        Returns
        -------
        ndarray, shape (rows, len(laws))
            Each build's tensor-product barycentric weights of the laws.
        """
        out = np.ones((values.shape[0], 1))
        for j, nd, (lo, hi) in zip(self.cols, self.nodes, self.ranges, strict=True):
            w = bary(nd, np.clip(values[:, j], lo, hi))
            out = (out[:, :, None] * w[:, None, :]).reshape(values.shape[0], -1)
        return out

    def force(self, w: FloatArray, d: FloatArray, order: int) -> FloatArray:
        """The interpolated law's d^order f at gaps ``d`` (m), ``w`` the weights of those
        builds broadcast to ``d.shape + (laws,)``.

        Each law is taken at the same distance from its own touching point (|d| - t + t_k,
        the build's t = sum w_k t_k, exact: t is linear in the lengths): there the law is
        analytic in the sizes, while at a fixed d it is not (F' grows like log(|d| - t) at
        contact where the rims of equal discs touch, and t moves with the lengths).

        Parameters
        ----------
        w : ndarray, shape d.shape + (laws,)
            The builds' weights (:meth:`weights`), broadcast to the gaps.
        d : ndarray, m
            Signed gaps x - x_i.
        order : int
            Derivative order n >= 0 (0: the force itself).

        Returns
        -------
        ndarray, m s^-2 m^-order
            The derivative, the shape of ``d``.
        """
        out = np.zeros_like(d)
        ad = np.abs(d)
        shift = ad - np.sum(w * self.touch, axis=-1)
        sign = np.sign(d)
        for k, law in enumerate(self.laws):
            out = out + w[..., k] * law.force(sign * (shift + self.touch[k]), order)
        # inside the build's contact the law is its continuation c g(1) |d|^-4 (CylinderLaw's;
        # magpylib's A/d^4 matched at its table's near end)
        inside = ad < np.sum(w * self.contact, axis=-1)
        if np.any(inside):
            q = np.sum(w * self.inner, axis=-1)
            cont = PowerLaw(1.0, 4.0).force(d, order)
            out = np.where(inside, q * cont, out)
        return out


def _law(design: Design, dims: tuple[Dimension, ...], cols: tuple[int, ...],
         point: tuple[float, ...], term: int) -> ForceLaw:
    out = design
    for j, v in zip(cols, point, strict=True):
        out = dims[j].setter(out, float(v))
    laws = out.model().laws
    assert laws is not None
    return laws[term]


def shape_terms(design: Design, nominal: Nominal, dim: Dimension, v: float) -> tuple[int, ...]:
    """The terms whose law ``dim`` at ``v`` changes other than by a factor.

    Parameters
    ----------
    design : Design
        The design the dimension's setter changes (the relaxed nominal one).
    nominal : Nominal
        The nominal model's laws and positions.
    dim : Dimension
        The sample dimension.
    v : float
        A value of it other than the nominal (SI, its unit).

    Returns
    -------
    tuple of int
        Indices of the terms whose law changes shape (empty for power laws only).
    """
    if all(isinstance(w, PowerLaw) for w in nominal.laws) or v == dim.nominal:
        return ()
    laws = dim.setter(design, v).model().laws
    assert laws is not None
    out = []
    for t, (w, w0, p) in enumerate(zip(laws, nominal.laws, nominal.positions, strict=True)):
        gaps = -p * np.array([1.0, 0.6, 0.3])
        f = w.force(gaps)
        s = f[0] / w0.force(gaps[:1])[0]
        if not np.all(np.abs(f - s * w0.force(gaps)) <= 1e-11 * np.abs(f)):
            out.append(t)
    return tuple(out)


def _touch(law: ForceLaw) -> float:
    """The centre distance (m) at which a law's coaxial magnets' faces touch (0: point laws)."""
    fixed, fin = getattr(law, "fixed", None), getattr(law, "fin", None)  # MagpylibLaw's shapes
    if fixed is not None and fin is not None:
        return (float(getattr(fixed, "length", 0.0)) + float(getattr(fin, "length", 0.0))) / 2
    return (getattr(law, "length", 0.0) + getattr(law, "length_fin", 0.0)) / 2


def _contact(law: ForceLaw) -> float:
    """A law's contact distance (m): the exact law's, or the near end of magpylib's table (its
    span's end nearest the magnet; it continues as A/d^4 inside it); 0 for point laws."""
    c = getattr(law, "contact", None)
    if c is not None:
        return float(c)
    span, pos = getattr(law, "span", None), getattr(law, "position", None)
    if span is None or pos is None:
        return 0.0
    return float(min(abs(s - pos) for s in span))


def make_bank(design: Design, dims: tuple[Dimension, ...], term: int, cols: tuple[int, ...],
              ranges: list[tuple[float, float]], position: float, contact: float,
              seed: int = 0, *, nodes: tuple[int, ...] = BANK_NODES,
              rtol: float = BANK_RTOL) -> LawBank:
    """The bank of ``term`` over ``cols`` (their valid ranges ``ranges``), checked at gaps from
    ``contact`` to ``|position|`` (m).

    Parameters
    ----------
    design : Design
        The design the dimensions' setters change.
    dims : tuple of Dimension
        All sample dimensions.
    term : int
        Index of the magnet term.
    cols : tuple of int
        The dimensions that change its law's shape.
    ranges : list of (float, float)
        Each one's valid range (SI).
    position : float, m
        The term's magnet position (the rest gap is ``|position|``).
    contact : float, m
        The term's nominal contact distance.
    seed : int
        Seed of the random probe points of the check.
    nodes : tuple of int
        Chebyshev points per dimension, tried in turn (:data:`BANK_NODES`).
    rtol : float
        Largest relative difference from the probes' laws (:data:`BANK_RTOL`).

    Returns
    -------
    LawBank
        The smallest bank of ``nodes`` within ``rtol`` of the probes.
    """
    rng = np.random.default_rng(seed)
    box = np.array(ranges)
    probe = box[:, 0] + (box[:, 1] - box[:, 0]) * rng.random((6, len(cols)))
    refs = [_law(design, dims, cols, tuple(p), term) for p in probe]
    # from NEAR_CONTACT of the way from each probe's contact to the rest position, to it
    span = abs(position) - contact
    rel = np.geomspace(NEAR_CONTACT * span, span, 7)
    err = np.inf
    for n in nodes:
        if n ** len(cols) > MAX_BANK:
            break
        points = tuple(cheb_points(lo, hi, n) for lo, hi in ranges)
        laws = tuple(_law(design, dims, cols, p, term) for p in product(*points))
        touch = np.array([_touch(w) for w in laws])
        cont = np.array([_contact(w) for w in laws])
        inner = np.array([-float(w.force(np.sign(-position) * c)) * c**4 * np.sign(-position)
                          if c > 0 else 0.0 for w, c in zip(laws, cont, strict=True)])
        bank = LawBank(term, cols, points, laws, tuple(ranges), touch, cont, inner)
        values = np.zeros((len(probe), max(cols) + 1))
        values[:, list(cols)] = probe
        w = bank.weights(values)
        err = 0.0
        for k, ref in enumerate(refs):
            gaps = np.sign(-position) * ((_contact(ref) or contact) + rel)
            for order in (0, 1, 2):
                f = bank.force(np.broadcast_to(w[k], (gaps.size, w.shape[1])), gaps, order)
                g = ref.force(gaps, order)
                # relative to the law's size at each gap (a derivative may cross 0)
                size = np.abs(ref.magnitude(gaps, order)) + np.abs(g)
                err = max(err, float(np.max(np.abs(f - g) / size)))
        if err <= rtol:
            return bank
    raise BankError("--spread", [dims[j].label for j in cols], "shape spreads whose "
                    f"tabulated law a bank of at most {MAX_BANK} tables ({nodes[-1]} points a "
                    f"dimension) follows to {rtol:g} (off by {err:.2g}); narrower spreads, "
                    "or force_law = \"dipole\"")
