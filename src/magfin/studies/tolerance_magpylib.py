"""A tolerance study under the magpylib force law: what each build's magpylib forces are made of.

Under ``force_law = "magpylib"`` every fixed magnet's law is a table of getFT forces
(:class:`magfin.magnetics.offaxis.MagpylibLaw`), ~:data:`MAGPYLIB_TABLE_S` of CPU per geometry:
a table per build would cost hours for 20,000 builds. The study does not need one, because of
how getFT's force depends on the parameters (:func:`magfin.magnetics.magpylib_table.axial_force`):

* it is bilinear in the two polarisations (the source's field is linear in its polarisation, the
  force on each cell of the fin magnet linear in the cell's moment) and the law is per unit
  mass: a remanence or the mass (and whatever the beam's parts do to it) scales a term's law by a
  factor, the same factor as the dipole law's strength ``c_i = 3 mu0 m_i m_f / (2 pi m)``
  (Griffiths, *Introduction to Electrodynamics*, 4th ed., problem 6.3);
* it depends on a magnet's position x_i only through the fin magnet's tilt ``theta = tilt_rate x``
  (the beam's static slope at the magnet, :func:`magfin.design.adapters.tilt_rate`); where the
  tilt is negligible (a magnet at midspan: ``tilt_rate`` is 0 up to rounding) the law is a
  function of the gap ``d = x - x_i`` alone, and a moved magnet moves its law;
* the fixed magnet's radius and length change the law's shape, smoothly (its field is analytic
  in them): those terms follow a bank of magpylib tables at Chebyshev points of the sizes
  (:mod:`magfin.studies.tolerance_banks`), each table built through the one design path;
* the fin magnet's radius and length change getFT's mesh of the fin magnet (its cells are
  ``round(side / h)`` divisions of each side), so the force jumps by getFT's discretisation
  error (~1e-4) between neighbouring sizes: no interpolation follows it, and those spreads (and
  a spread of the beam's geometry that moves the tilt) are evaluated build by build, each with
  its own tables (:mod:`magfin.studies.tolerance_direct`, ~7 s a build).

So the model constants of every build (k, the strength factors, positions, damping, drag, mass)
are composed exactly as under the dipole law, from the one path of the same design under
``force_law = "dipole"`` (:func:`proxy`: cheap, no table), and the magnets' forces are the
nominal magpylib laws scaled and moved, or a bank. :func:`magfin.studies.tolerance.tolerance`
checks a few builds made through the one path, each with its own magpylib tables, against that.
"""

from __future__ import annotations

import math
import os
from typing import TYPE_CHECKING, Any

from magfin.core.errors import MagfinError

if TYPE_CHECKING:
    from magfin.design import Design

#: A sample dimension (:class:`magfin.studies.tolerance_dimensions.Dimension`); not imported.
Dimension = Any

#: Measured CPU time (s) of one magpylib table of a new geometry (one of the paper's magnets,
#: meshing 2000: 191 getFT positions, ``time.process_time``, 2026-12-21; 1.4 s for the smaller
#: magnets of examples/pet_fin.toml).
MAGPYLIB_TABLE_S = 3.4
#: CPU time (s) of one build's evaluation (fixed points, barrier) per magpylib law evaluated (a
#: bank counts each of its laws), on the large side: measured 2.7e-5 on the paper's design (the
#: fast search) and 2.6e-4 on examples/pet_fin.toml (its builds go to the general search),
#: 20,000 samples and 8,192 Sobol rows of three spreads, 2026-12-21.
MAGPYLIB_BUILD_S = 3e-4
#: A tilt is negligible when it turns the fin magnet by less than this (rad) over the whole gap:
#: the force then moves by about that relative amount, far below getFT's ~1e-4 meshing error.
TILT_NEGLIGIBLE = 1e-12
#: Builds the study makes through the one path (each with its own tables) to check the composed
#: ones (:func:`magfin.studies.tolerance.tolerance`); the other laws' studies check 12.
CHECK_BUILDS = 3
#: Chebyshev points per shape dimension of a magpylib bank, tried in turn (a length spread of
#: 1 % on examples/pet_fin.toml, +-4 sigma: 3 points are 1.1e-6 off, 5 points 2.2e-8, 7 points
#: 3.7e-8, the floor set by the tables' own interpolation).
BANK_NODES = (5, 9)
#: Largest relative difference of a magpylib bank from the magpylib table it stands for (force
#: and its first two derivatives, each relative to its size): 25 times the tables' floor above,
#: 100 times below getFT's own error against the exact law (1e-4).
BANK_RTOL = 1e-6
#: Allowed relative disagreement of the check (f0, barrier; saddles relative to the gap): the
#: composed builds use the nominal tables scaled and moved (or a bank), each checked build its
#: own tables; two tables of one getFT force differ by their interpolation, ~1e-9 in the force
#: and up to ~1e-7 in its derivatives; f0 takes a derivative, the barrier an integral.
CHECK_RTOL = 1e-6
#: CPU-seconds a magpylib study may take, estimated before it starts; env
#: ``MAGFIN_MAX_TOLERANCE_SECONDS``.
MAX_SECONDS = 900.0

#: Dimensions whose change of the magpylib law getFT's mesh of the fin magnet makes
#: discontinuous.
FIN_SHAPE = ("fin_magnet.radius", "fin_magnet.length")


def proxy(design: Design) -> Design:
    """``design`` under the dipole law: the same model constants but the magnets' laws, built
    without a table, whose strength factors are the magpylib laws' (module docstring).

    Parameters
    ----------
    design : Design
        The design (any force law).

    Returns
    -------
    Design
        ``design.replace(force_law="dipole")``.
    """
    return design.replace(force_law="dipole")


def _tilt(design: Design) -> float:
    from magfin.design.adapters import tilt_rate

    rate = tilt_rate(design)
    gap = max(abs(m.position) for m in design.magnets)
    return 0.0 if abs(rate) * 2 * gap < TILT_NEGLIGIBLE else rate


def shape_key(design: Design, term: int) -> tuple[Any, ...]:
    """What the magpylib law of magnet ``term`` depends on other than by a factor or a shift.

    Parameters
    ----------
    design : Design
        A design (under any law: only its parts are read).
    term : int
        Index of the fixed magnet.

    Returns
    -------
    tuple
        The magnet's radius and length (m), the fin magnet's (m), the magnet's lateral offset
        (m), the fin magnet's tilt rate (rad/m, 0 when negligible) and, with a tilt, the
        magnet's position (m).
    """
    m, fm = design.magnets[term], design.fin_magnet
    rate = _tilt(design)
    return (m.radius, m.length, fm.radius, fm.length, m.offset, rate,
            m.position if rate else None)


def shape_terms(design: Design, dim: Dimension, v: float) -> tuple[int, ...]:
    """The magnets whose magpylib law ``dim`` at ``v`` changes other than by a factor or a
    shift (from their :func:`shape_key`; no table is built). Refuses the dimensions no bank
    follows (module docstring; the study then goes build by build).

    Parameters
    ----------
    design : Design
        The design the dimension's setter changes (the relaxed proxy, any law).
    dim : Dimension
        The sample dimension.
    v : float
        A value of it other than the nominal (SI, its unit).

    Returns
    -------
    tuple of int
        Indices of the magnets whose law's shape changes.
    """
    other = dim.setter(design, v)
    out = []
    for t in range(len(design.magnets)):
        a, b = shape_key(design, t), shape_key(other, t)
        if a == b:
            continue
        if a[2:4] != b[2:4] or a[4:6] != b[4:6]:
            why = ("getFT's mesh of the fin magnet changes with its size (the force jumps by "
                   "its ~1e-4 discretisation error between builds)" if a[2:4] != b[2:4]
                   else "it turns the fin magnet's tilt (the beam's slope at the magnet)")
            raise MagfinError("--spread", dim.label, "spreads the magpylib law follows: the "
                              "remanences, the mass, the beam's stiffness, the magnets' "
                              "positions (with a negligible tilt) and their radius and length; "
                              f"not {dim.label}: {why}; use force_law = \"exact\" for it")
        out.append(t)
    return tuple(out)


def max_seconds() -> float:
    """The CPU-second budget of a magpylib study (:data:`MAX_SECONDS`, or the environment's
    ``MAGFIN_MAX_TOLERANCE_SECONDS``).

    Returns
    -------
    float, s
    """
    text = os.environ.get("MAGFIN_MAX_TOLERANCE_SECONDS", "").strip()
    if not text:
        return MAX_SECONDS
    try:
        v = float(text)
    except ValueError:
        v = math.nan
    if not (math.isfinite(v) and v > 0):
        raise MagfinError("MAGFIN_MAX_TOLERANCE_SECONDS", text, "a finite number of seconds > 0")
    return v


def study_seconds(design: Design, dims: tuple[Dimension, ...], samples: int, evaluated: int,
                  turns_samples: int, *, budget: float | None = None) -> dict[str, float]:
    """Refuse, before any table is built, a magpylib study estimated to take more CPU time than
    ``budget``: the banks' tables (their first try and the 6 probes of each), the check's builds,
    the turns' builds (two tables and a PID run each) and the ``evaluated`` builds (each law of
    each term evaluated, :data:`MAGPYLIB_BUILD_S`).

    Parameters
    ----------
    design : Design
        The nominal design (magpylib law).
    dims : tuple of Dimension
        The sample dimensions.
    samples : int
        Builds drawn (``--samples``).
    evaluated : int
        Builds evaluated in all (``samples`` plus the Sobol matrices').
    turns_samples : int
        Builds whose PID turns are computed through the one path.
    budget : float or None, s
        The budget; None: :func:`max_seconds`.

    Returns
    -------
    dict of str to float
        ``tables`` (their number), ``fixed_s`` (s: tables and PID runs), ``per_build_s`` (s) and
        ``seconds`` (s, the estimate).
    """
    from magfin.studies.tolerance_dimensions import relaxed

    cap = max_seconds() if budget is None else budget
    loose = relaxed(proxy(design))
    n = len(design.magnets)
    cols: dict[int, int] = {}
    for d in dims:
        v = d.nominal + (1e-3 * d.nominal if d.spread.relative else 1e-6)
        for t in shape_terms(loose, d, v):
            cols[t] = cols.get(t, 0) + 1
    laws = n + sum(BANK_NODES[0] ** c - 1 for c in cols.values())
    tables = sum(BANK_NODES[0] ** c + 6 for c in cols.values()) + 2 * (CHECK_BUILDS + turns_samples)
    fixed = tables * MAGPYLIB_TABLE_S + 0.7 * turns_samples
    per = MAGPYLIB_BUILD_S * laws
    total = fixed + per * evaluated
    if total > cap:
        extra = evaluated - samples  # the Sobol matrices' builds, at most (spreads + 1) x rows
        most = int((cap - fixed) / per) - extra
        why = (f"a magpylib study within the CPU budget: ~{total:.3g} s estimated ({tables} "
               f"magpylib tables of ~{MAGPYLIB_TABLE_S:g} s, {evaluated} builds of "
               f"~{per * 1e3:.2g} ms) > {cap:g} s; ")
        if most >= 2:
            raise MagfinError("--samples", samples, why + f"at most {most} samples fit (or raise "
                              "MAGFIN_MAX_TOLERANCE_SECONDS)")
        raise MagfinError("--spread", [d.label for d in dims], why + "the tables alone do not "
                          "fit: fewer shape spreads or --turns-samples, or raise "
                          "MAGFIN_MAX_TOLERANCE_SECONDS")
    return {"tables": float(tables), "fixed_s": fixed, "per_build_s": per, "seconds": total}
