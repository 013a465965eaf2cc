"""Design under uncertainty: the spread of f0, saddles, barrier (and f(A), coil turns) and the
yield of a design built with manufacturing tolerances.

:func:`tolerance` draws ``samples`` builds of a design from the spreads
(:mod:`magfin.studies.tolerance_sampling`), composes their model constants through the one design
path and finds all builds' fixed points at once (:mod:`magfin.studies.tolerance_builds`). It reports
the yield (builds with a center between the magnets), the builds the design path refuses (a fin
inside a magnet, a negative thickness; counted apart), quantiles of each quantity, and first-order
and total Sobol indices of each spread for each quantity (:mod:`magfin.studies.sobol`, from the
extra Saltelli matrices B and AB_u). With an amplitude it adds the exact frequency of the free orbit
released at ``center + A`` (the period integral of :mod:`magfin.dynamics.period`, on arrays of
builds) and, on a subsample built through the one path, the coil turns that hold A within the
current limit (:mod:`magfin.studies.sweep_points`' turns, the paper's PID and the real winding).

Before returning, a few builds are made and analysed one by one (:func:`magfin.design` path and
:func:`magfin.dynamics.equilibria.analyse`); the study is refused if the composed constants or
the vectorised fixed points disagree with them (``check`` in the result says by how much).
The result and its convergence are :mod:`magfin.studies.tolerance_result`. Under the magpylib
law the constants come from the design's dipole proxy and the forces from its magpylib tables
(:mod:`magfin.studies.tolerance_magpylib`); where no bank of tables follows the spreads every
build goes through the one path (:mod:`magfin.studies.tolerance_direct`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from magfin.core.errors import MagfinError
from magfin.dynamics.budget import Limits, Work
from magfin.dynamics.equilibria import analyse
from magfin.studies import tolerance_builds as tb
from magfin.studies import tolerance_dimensions as tdim
from magfin.studies import tolerance_direct as tdir
from magfin.studies import tolerance_fail as tf
from magfin.studies import tolerance_magpylib as tmag
from magfin.studies import tolerance_orbit as to
from magfin.studies import tolerance_roots as tr
from magfin.studies import tolerance_tables as tt
from magfin.studies.sobol import SobolIndex, sobol_index
from magfin.studies.tolerance_banks import (
    BANK_NODES,
    BANK_RTOL,
    BankError,
    LawBank,
    make_bank,
    shape_terms,
)
from magfin.studies.tolerance_result import QUANTITIES, ToleranceResult
from magfin.studies.tolerance_sampling import DISTRIBUTIONS, SAMPLINGS, Spread, draw

if TYPE_CHECKING:
    from magfin.design import Design

FloatArray = NDArray[np.float64]

#: Builds checked one by one against the one design path and analyse() (with a bank of
#: exact-law tables, 10 x its BANK_RTOL instead).
CHECK_BUILDS = 12
#: Allowed disagreement of the check: model constants (relative), positions (relative to the
#: gap), f0 and barrier (relative). The composition is exact to ~1e-15 and both root finders
#: reach ~1e-15 of the gap; the bound leaves room for the barrier's potential differences.
CHECK_RTOL = 1e-9
#: Rows of builds evaluated together (bounds the period quadrature's temporary arrays).
CHUNK = 8192
#: Memory per evaluated build (bytes): inputs, outputs and their temporaries, measured ~600.
BYTES_PER_BUILD = 1200.0
#: Rows of A and B the Sobol indices use by default: their intervals are then ~0.01 wide.
SENSITIVITY_ROWS = 2**15


#: What the ``turns`` of every build are (the PID subsample is ``turns_pid``).
TURNS_METHOD = ("steady orbit at the amplitude held by an ideal bang-bang force u_min sign(v) "
                "(the least that holds it against damping and drag), at the current limit "
                "anywhere on the orbit, with the design's winding: N_w m u_min / (I_lim "
                "min|k_f|); a lower bound of the paper's PID start-up turns (turns_pid)")

#: Builds per task when the study runs on a process pool or a Dask cluster.
CHUNK_ROWS = 50_000

def tolerance_work(samples: int, n_dims: int, n_spreads: int, *, sensitivity: bool,
                   sensitivity_samples: int = 0, turns_samples: int = 0,
                   limits: Limits | None = None) -> Work:
    """Refuse, before any work, a study beyond budgets: ``samples`` against MAGFIN_MAX_SAMPLES,
    the builds evaluated (``samples`` + ``sensitivity_samples`` x (spreads + 1), for the Sobol
    indices) against MAGFIN_MAX_MEMORY, the turns subsample against MAGFIN_MAX_EVALUATIONS.

    Parameters
    ----------
    samples : int
        Builds drawn, >= 2.
    n_dims : int
        Sample dimensions (the memory per build grows with them).
    n_spreads : int
        Spreads (the Sobol indices evaluate ``sensitivity_samples`` builds per spread, and one
        more set).
    sensitivity : bool
        Whether the Sobol indices are computed.
    sensitivity_samples : int
        Rows of the Saltelli matrices A and B.
    turns_samples : int
        Builds of the PID turns subsample (each a run through the one design path).
    limits : Limits or None
        The budgets; None: from the environment (:mod:`magfin.dynamics.budget`).

    Returns
    -------
    Work
        The work checked (MagfinError naming the option when a budget is exceeded).
    """
    if isinstance(samples, bool) or not isinstance(samples, int) or samples < 2:
        raise MagfinError("--samples", samples, "an integer >= 2 (builds drawn)")
    evals = samples + (sensitivity_samples * (n_spreads + 1) if sensitivity else 0)
    why = f" ({evals} builds evaluated, {BYTES_PER_BUILD:g} bytes each)"
    work = Work(samples=float(samples), memory=evals * BYTES_PER_BUILD * (1 + n_dims / 8),
                evaluations=float(turns_samples),
                blame={"samples": ("--samples", samples, " (builds drawn)"),
                       "memory": ("--samples", samples, why),
                       "evaluations": ("--turns-samples", turns_samples,
                                       " (each a PID run through the one design path, ~0.7 s)")})
    return work.check(limits)


def _evaluate(builds: tb.Builds, values: FloatArray, amplitude: float | None,
              coil: to.CoilTable | None, guess: dict[str, float], *,
              skip: NDArray[np.bool_]) -> dict[str, FloatArray]:
    """Quantities of ``builds`` (rows ``values``), :data:`CHUNK` rows a time; NaN at ``skip``."""
    parts: list[dict[str, FloatArray]] = []
    for a in range(0, builds.k.size, CHUNK):
        b = builds.part(a, a + CHUNK)
        keep = np.flatnonzero(~skip[a:a + CHUNK])
        out = _quantities(b, keep, values[a:a + CHUNK], amplitude, coil, guess)
        parts.append(out)
    return {q: np.concatenate([p[q] for p in parts]) for q in parts[0]}


def _quantities(b: tb.Builds, keep: NDArray[np.intp], values: FloatArray,
                amplitude: float | None, coil: to.CoilTable | None, guess: dict[str, float]
                ) -> dict[str, FloatArray]:
    """The quantities of builds ``keep`` of ``b``, NaN (``has_center`` 0) for the others."""
    full: dict[str, FloatArray] = {}
    rows = keep
    out = tr.fixed_points(b, rows, guess)
    if amplitude is not None:
        orb = to.orbit(b, rows, out, amplitude)
        out["frequency_hz"] = orb["frequency_hz"]
        if coil is not None:
            u = to.holding_accel(b, rows, out, orb, amplitude)
            out["turns"] = to.holding_turns(b, rows, u, orb, coil, values[rows])
    for q, v in out.items():
        full[q] = np.full(b.k.size, 0.0 if q in ("has_center", "general") else np.nan)
        full[q][rows] = v
    return full


def turns_pid(design: Design, dims: tuple[tdim.Dimension, ...], values: FloatArray,
              amplitude: float) -> FloatArray:
    """Coil turns of each build (rows of ``values``) through the one path: the sweep's ``turns``
    (the paper's PID start-up, the design's winding), the check of every build's ``turns``.

    Parameters
    ----------
    design : Design
        The nominal design.
    dims : tuple of Dimension
        The sampled dimensions, the columns of ``values``.
    values : ndarray, shape (n, len(dims)), SI
        The builds' dimension values.
    amplitude : float, m
        The amplitude the PID start-up holds (``control_amplitude``).

    Returns
    -------
    ndarray, shape (n,)
        Turns of each build; NaN where the design path refuses it.
    """
    from magfin.studies.sweep_points import PointSettings, point_quantities

    settings = PointSettings(control_amplitude=amplitude)
    out = np.full(values.shape[0], np.nan)
    for j, row in enumerate(values):
        try:
            d = tdim.build(design, dims, row)
        except MagfinError:
            continue
        _, q = point_quantities(d.model(), d, ("turns",), settings)
        out[j] = q["turns"]
    return out


def _check(design: Design, dims: tuple[tdim.Dimension, ...], nominal: tb.Nominal,
           values: FloatArray, got: dict[str, FloatArray], failed: NDArray[np.bool_], *,
           banks: bool = False) -> dict[str, Any]:
    """Build and analyse :data:`CHECK_BUILDS` samples one by one (under the magpylib law
    :data:`magfin.studies.tolerance_magpylib.CHECK_BUILDS`, each with its own tables); refuse on
    disagreement."""
    worst = 0.0
    gap = float(np.ptp(nominal.positions))
    n_check = tmag.CHECK_BUILDS if nominal.magpylib else CHECK_BUILDS
    picks = list(np.flatnonzero(~failed)[:n_check]) + list(np.flatnonzero(failed)[:4])
    for j in picks:
        try:
            d = tdim.build(design, dims, values[j])
        except MagfinError:
            ok_path = False
        else:
            ok_path = True
        if ok_path == bool(failed[j]):
            raise MagfinError("--spread", [dm.label for dm in dims], "spreads whose builds the "
                              "composed model and the design path agree on (build "
                              f"{int(j)} is {'accepted' if ok_path else 'refused'} by the "
                              "design path only); report this design")
        if not ok_path:
            continue
        an = analyse(d.model())
        pairs = [("small_amplitude_frequency_hz", None if an.center is None
                  else math.sqrt(an.center.det) / (2 * math.pi), 1.0),
                 ("saddle_left", None if an.saddle_left is None else an.saddle_left.x, gap),
                 ("saddle_right", None if an.saddle_right is None else an.saddle_right.x, gap),
                 ("barrier", an.barrier, 1.0)]
        for q, ref, scale in pairs:
            v = float(got[q][j])
            if (ref is None) != (not math.isfinite(v)):
                raise MagfinError("--spread", [dm.label for dm in dims], f"builds whose {q} the "
                                  f"vectorised search and analyse() agree on (build {int(j)}: "
                                  f"{v} against {ref}); report this design")
            if ref is not None:
                err = abs(v - ref) / (scale * (abs(ref) if scale == 1.0 else 1.0))
                worst = max(worst, err)
    rtol = CHECK_RTOL if not banks else max(CHECK_RTOL, 10 * BANK_RTOL)
    if nominal.magpylib:
        rtol = max(tmag.CHECK_RTOL, 10 * tmag.BANK_RTOL) if banks else tmag.CHECK_RTOL
    if worst > rtol:
        raise MagfinError("--spread", [dm.label for dm in dims], f"builds the vectorised path "
                          f"reproduces (worst relative difference {worst:.3g} from analyse() "
                          f"> {rtol:g}); report this design")
    return {"builds": len(picks), "worst_relative_difference": worst, "tolerance": rtol}


def tolerance(design: Design, spreads: Sequence[Spread], *, samples: int = 20_000,
              seed: int = 0, sampling: str = "random", distribution: str = "normal",
              amplitude: float | None = None, turns_samples: int = 32,
              sensitivity: bool = True, sensitivity_samples: int = SENSITIVITY_ROWS,
              limits: Limits | None = None, client: Any = None,
              chunk_size: int = CHUNK_ROWS) -> ToleranceResult:
    """The design built ``samples`` times with the spreads' errors.

    Parameters
    ----------
    design : Design
        The nominal design.
    spreads : sequence of Spread
        The spreads (:func:`magfin.studies.tolerance_sampling.parse_spreads`).
    samples : int
        Builds drawn (the matrix A; the Sobol indices evaluate B and one AB per spread too).
    seed : int
        Seed of the draws (and of the nets' scrambling, the bootstrap).
    sampling, distribution : str
        :data:`~magfin.studies.tolerance_sampling.SAMPLINGS`,
        :data:`~magfin.studies.tolerance_sampling.DISTRIBUTIONS`.
    amplitude : float or None, m
        Release displacement A (m) from the center for ``frequency_hz`` and ``turns``; None:
        neither.
    turns_samples : int
        Builds (the first of A with a center) whose turns are computed (each ~0.7 s).
    sensitivity : bool
        Compute the Sobol indices.
    sensitivity_samples : int
        Rows of A and B the indices use (at most ``samples``): their cost is this times the
        number of spreads plus one, in builds.
    limits : Limits or None
        The budget (default from the environment).
    client : Any
        Where the builds are evaluated: None, here (vectorised); a ``concurrent.futures``
        executor or a Dask client (:func:`magfin.studies.schedulers.scheduler_client`), in chunks
        of ``chunk_size`` builds, each evaluated as here (the numbers do not depend on it).
    chunk_size : int
        Builds per task on a client.

    Returns
    -------
    ToleranceResult
    """
    if sampling not in SAMPLINGS:
        raise MagfinError("--sampling", sampling, "one of " + ", ".join(SAMPLINGS))
    if distribution not in DISTRIBUTIONS:
        raise MagfinError("--distribution", distribution, "one of " + ", ".join(DISTRIBUTIONS))
    spreads = tuple(spreads)
    if amplitude is not None and not (math.isfinite(amplitude) and amplitude != 0):
        raise MagfinError("--amplitude", amplitude, "a finite nonzero displacement (m)")
    n_turns = 0 if amplitude is None else int(turns_samples)
    dims = tdim.dimensions(design, spreads)
    if isinstance(sensitivity_samples, bool) or not isinstance(sensitivity_samples, int) \
            or sensitivity_samples < 2:
        raise MagfinError("--sensitivity-samples", sensitivity_samples, "an integer >= 2")
    m_sens = min(samples, sensitivity_samples) if isinstance(samples, int) else 0
    tolerance_work(samples, len(dims), len(spreads), sensitivity=sensitivity,
                   sensitivity_samples=m_sens, turns_samples=n_turns, limits=limits)
    magpylib = design.force_law == "magpylib"
    evaluated = samples + (m_sens * (len(spreads) + 1) if sensitivity else 0)
    direct = tdir.needs_direct(design, dims)  # no bank follows: build by build (its cost)
    if direct:
        tdir.direct_seconds(design, samples, evaluated, amplitude=amplitude is not None)
    elif magpylib:  # the CPU time, before any table is built
        tmag.study_seconds(design, dims, samples, evaluated, n_turns)
    nominal = tb.Nominal.of(design)
    za, zb = draw(samples, len(dims), sampling=sampling, distribution=distribution, seed=seed,
                  pairs=sensitivity)
    va = np.column_stack([d.value(za[:, j]) for j, d in enumerate(dims)])
    vb = None if zb is None else np.column_stack([d.value(zb[:, j]) for j, d in enumerate(dims)])
    every = va if vb is None else np.vstack([va, vb])
    # what every path's result states about the study
    stated = {"seed": seed, "sampling": sampling, "distribution": distribution,
              "force_law": design.force_law, "design": design.name, "amplitude": amplitude,
              "turns_samples": n_turns if n_turns else None,
              "turns_method": None if amplitude is None else TURNS_METHOD}
    if direct:
        return _direct(design, spreads, dims, va, vb, m_sens, seed, amplitude, n_turns, stated)
    tables, failed, reasons = [], np.zeros(samples, dtype=bool), {}
    # under magpylib's law the tables are the dipole proxy's, the banks magpylib's own
    loose = tdim.relaxed(tmag.proxy(design) if magpylib else design)
    probe = [d.nominal + (1e-3 * d.nominal if d.spread.relative else 1e-6) for d in dims]
    free = [tmag.shape_terms(loose, d, v) if magpylib else shape_terms(loose, nominal, d, v)
            for d, v in zip(dims, probe, strict=True)]
    for j, d in enumerate(dims):
        tab, lo, hi, why_lo, why_hi = tt.table(loose, nominal, d, every[:, j], free[j])
        tables.append(tab)
        for bad, why in ((va[:, j] < lo, why_lo), (va[:, j] > hi, why_hi)):
            if np.any(bad & ~failed):
                reasons[str(why)] = int(np.sum(bad & ~failed))
            failed |= bad
    bank_design = tdim.relaxed(design) if magpylib else loose
    nodes, rtol = (tmag.BANK_NODES, tmag.BANK_RTOL) if magpylib else (BANK_NODES, BANK_RTOL)
    try:
        banks = tuple(
            make_bank(bank_design, dims, t, cols, [(tables[j].lo, tables[j].hi) for j in cols],
                      float(nominal.positions[t]), _contact(nominal, t), nodes=nodes, rtol=rtol)
            for t in range(len(nominal.laws))
            if (cols := tuple(j for j in range(len(dims)) if t in free[j])))
    except BankError:
        # shape spreads too wide for a bank to follow: build by build instead, if it fits
        tdir.direct_seconds(design, samples, evaluated, amplitude=amplitude is not None)
        return _direct(design, spreads, dims, va, vb, m_sens, seed, amplitude, n_turns, {
            **stated, "bank": "no bank of tables follows these spreads: build by build"})
    geo = tf.Geometry.of(design, dims)
    nom = tr.fixed_points(tb.compose(nominal, tables, np.array([[d.nominal for d in dims]]),
                                     banks), np.arange(1), keep_roots=True)
    guess = tr.roots_guess(nom)
    coil = None if amplitude is None else to.CoilTable.of(design, dims, every)

    if isinstance(chunk_size, bool) or not isinstance(chunk_size, int) or chunk_size < 1:
        raise MagfinError("chunk_size", chunk_size, "an integer >= 1")

    def evaluate(v: FloatArray) -> tuple[dict[str, FloatArray], list[Any]]:
        task = (nominal, tables, banks, geo, amplitude, coil, guess)
        if client is None or len(v) <= chunk_size:
            return _evaluate_rows(v, *task)
        from magfin.studies.schedulers import map_tasks

        parts = [(v[i:i + chunk_size], *task) for i in range(0, len(v), chunk_size)]
        done = map_tasks(_evaluate_rows, parts, {}, client)
        outs = [o for o, _ in done]
        fails = [(why, np.concatenate([f[k][1] for _, f in done]))
                 for k, (why, _) in enumerate(done[0][1])]
        return {q: np.concatenate([o[q] for o in outs]) for q in outs[0]}, fails
    out, fails = evaluate(va)
    for why, bad in fails:
        if np.any(bad & ~failed):
            reasons[why] = reasons.get(why, 0) + int(np.sum(bad & ~failed))
        failed |= bad
    for q in out:
        if q != "has_center":
            out[q][failed] = np.nan
    out["has_center"][failed] = 0.0
    out["failed"] = failed.astype(float)
    check = _check(design, dims, nominal, va, out, failed, banks=bool(banks))
    if n_turns:
        assert amplitude is not None
        pick = np.flatnonzero(np.isfinite(out["frequency_hz"]))[:n_turns]
        out["turns_pid"] = np.full(samples, np.nan)
        out["turns_pid"][pick] = turns_pid(design, dims, va[pick], amplitude)
    sens: dict[str, dict[str, SobolIndex]] = {}
    if vb is not None:
        fa = {q: v[:m_sens] for q, v in out.items()}
        sens = _sensitivity(dims, spreads, va[:m_sens], vb[:m_sens], fa, evaluate,
                            [(t.lo, t.hi) for t in tables], seed)
    nominal_q = {q: float(nom[q][0]) for q in ("small_amplitude_frequency_hz", "saddle_left",
                                               "saddle_right", "barrier", "center")}
    settings = {**stated,
                "general_search_builds": int(np.nansum(out.pop("general"))),
                "sensitivity_rows": m_sens if vb is not None else 0, "check": check}
    return ToleranceResult(spreads, tuple(d.label for d in dims), va, out, reasons, sens,
                           nominal_q, settings)


def _direct(design: Design, spreads: tuple[Spread, ...], dims: tuple[tdim.Dimension, ...],
            va: FloatArray, vb: FloatArray | None, m_sens: int, seed: int,
            amplitude: float | None, n_turns: int, settings: dict[str, Any]) -> ToleranceResult:
    """The study with every build made and analysed through the one path
    (:mod:`magfin.studies.tolerance_direct`)."""
    def evaluate(v: FloatArray) -> tuple[dict[str, FloatArray], list[Any]]:
        return tdir.evaluate(design, dims, v, amplitude)
    out, fails = evaluate(va)
    failed = np.zeros(va.shape[0], dtype=bool)
    reasons: dict[str, int] = {}
    for why, bad in fails:
        reasons[why] = int(np.sum(bad))
        failed |= bad
    out["failed"] = failed.astype(float)
    if n_turns:
        assert amplitude is not None
        pick = np.flatnonzero(np.isfinite(out["frequency_hz"]))[:n_turns]
        out["turns_pid"] = np.full(va.shape[0], np.nan)
        out["turns_pid"][pick] = turns_pid(design, dims, va[pick], amplitude)
    sens: dict[str, dict[str, SobolIndex]] = {}
    if vb is not None:
        fa = {q: v[:m_sens] for q, v in out.items()}
        sens = _sensitivity(dims, spreads, va[:m_sens], vb[:m_sens], fa, evaluate,
                            [(-math.inf, math.inf)] * len(dims), seed)
    settings.update(general_search_builds=int(out.pop("general").sum()),
                    sensitivity_rows=m_sens if vb is not None else 0,
                    check={"builds": 0, "worst_relative_difference": 0.0, "tolerance": 0.0,
                           "direct": "every build through the one path and analyse()"})
    return ToleranceResult(spreads, tuple(d.label for d in dims), va, out, reasons, sens,
                           tdir.nominal_quantities(design), settings)


def _contact(nominal: tb.Nominal, t: int) -> float:
    """Term t's contact distance (m): its law's (the exact law), else its side's."""
    c = getattr(nominal.laws[t], "contact", None)
    if c is not None:
        return float(c)
    return float(nominal.contact[0] if nominal.positions[t] < 0 else nominal.contact[1])


def _evaluate_rows(v: FloatArray, nominal: tb.Nominal, tables: list[Any],
                   banks: tuple[LawBank, ...], geo: tf.Geometry,
                   amplitude: float | None, coil: to.CoilTable | None, guess: Any
                   ) -> tuple[dict[str, FloatArray], list[tuple[str, NDArray[np.bool_]]]]:
    """The quantities of builds ``v`` (rows of dimension values) and the design path's refusals
    of them (:mod:`magfin.studies.tolerance_fail`): one task on a scheduler, or the whole study."""
    b = tb.compose(nominal, tables, v, banks)
    p = geo.parameters(v)
    b.contact = geo.contact_sides(p)
    fails = geo.failures(b, p)
    bad = np.zeros(v.shape[0], dtype=bool)
    for _, m in fails:
        bad |= m
    out = _evaluate(b, v, amplitude, coil, guess, skip=bad)
    return out, fails


def _sensitivity(dims: tuple[tdim.Dimension, ...], spreads: tuple[Spread, ...], va: FloatArray,
                 vb: FloatArray, fa: dict[str, FloatArray], evaluate: Any,
                 ranges: list[tuple[float, float]], seed: int
                 ) -> dict[str, dict[str, SobolIndex]]:
    """Sobol indices of each spread (its dimensions as one group) for each quantity and for
    the yield's indicator, from A, B and one AB per spread."""
    def run(v: FloatArray) -> dict[str, FloatArray]:
        o, fails = evaluate(v)
        bad = np.zeros(v.shape[0], dtype=bool)
        for _, m in fails:
            bad |= m
        for j, (lo, hi) in enumerate(ranges):
            bad |= (v[:, j] < lo) | (v[:, j] > hi)
        for q in o:
            o[q][bad] = np.nan if q != "has_center" else 0.0
        return o
    fb = run(vb)
    names = [q for q in QUANTITIES if q in fa and q != "turns_pid"] + ["has_center"]
    out: dict[str, dict[str, SobolIndex]] = {q: {} for q in names}
    for s in spreads:
        cols = [j for j, d in enumerate(dims) if d.spread is s]
        ab = va.copy()
        ab[:, cols] = vb[:, cols]
        fab = run(ab)
        for q in names:
            out[q][s.name] = sobol_index(fa[q], fb[q], fab[q], seed=seed)
    return out
