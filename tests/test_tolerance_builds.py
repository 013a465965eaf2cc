"""magfin tolerance on designs the fast search does not cover (repelling magnets, a coil bias, a
lopsided design), the steady-orbit turns of every build, and failures of combinations: each
against the per-build reference (the one design path, analyse(), exact_period, orbit_loss)."""

from __future__ import annotations

import dataclasses
import math
import os

import numpy as np
import pytest

from magfin.core.errors import MagfinError
from magfin.design import Design
from magfin.design.files import load_design
from magfin.dynamics.equilibria import analyse
from magfin.dynamics.orbit_loss import holding_accel, loss_integrals
from magfin.dynamics.period import exact_period
from magfin.hardware.electrics import turns_for_force
from magfin.studies import tolerance_dimensions as tdim
from magfin.studies.tolerance import tolerance
from magfin.studies.tolerance_sampling import parse_spreads

ROOT = __import__("pathlib").Path(__file__).resolve().parents[1]
SPREADS = ("magnets.remanence=0.05", "fin.thickness=0.08", "magnets.position=3e-4")

#: The soak (MAGFIN_SLOW=1) adds the two-dimensional bank of exact-law tables.
SLOW = os.environ.get("MAGFIN_SLOW") == "1"


def _repelling(paper: Design) -> Design:
    """Both magnets repel the fin magnet: one center at 0, no saddles."""
    return paper.replace(magnets=tuple(dataclasses.replace(m, polarity=-1)
                                       for m in paper.magnets))


def _mixed(paper: Design) -> Design:
    """The left magnet repels, the right attracts: a center and a right saddle only."""
    return paper.replace(magnets=(dataclasses.replace(paper.magnets[0], polarity=-1),
                                  paper.magnets[1]))


def _biased(paper: Design) -> Design:
    """A 20 % thicker beam with a coil bias of 1.02 c: the left term's effective constant
    turns negative in most builds (general search), the center moves right and is lost in
    about half of them, the left saddle in most of the rest."""
    stiff = paper.replace(fin=dataclasses.replace(paper.fin, thickness=1.2 * paper.fin.thickness))
    return stiff.replace(bias=1.02 * stiff.model().c[0])


def _lopsided(paper: Design) -> Design:
    """Magnets at -9 and +11.5 mm, the left one weaker (1.1 T): off-centre fixed points."""
    mags = list(paper.magnets)
    mags[0] = dataclasses.replace(mags[0], position=-0.009, remanence=1.1)
    mags[1] = dataclasses.replace(mags[1], position=0.0115)
    return paper.replace(magnets=tuple(mags))


def _outer_repelling(paper: Design) -> Design:
    """The paper's pair and two repelling magnets at -+20 mm: F''' > 0 still (the fast search,
    proven by third_derivative_positive), though two terms repel."""
    outer = tuple(dataclasses.replace(m, position=2 * m.position, polarity=-1)
                  for m in paper.magnets)
    return paper.replace(magnets=paper.magnets + outer)


DESIGNS = {"repelling": _repelling, "mixed": _mixed, "biased": _biased, "lopsided": _lopsided,
           "outer_repelling": _outer_repelling}


@pytest.mark.parametrize("name", list(DESIGNS))
def test_odd_designs_against_analyse(paper: Design, name: str) -> None:
    """300 builds of each design made one by one (design path, analyse()) against the
    vectorised search: the same centers and the same saddles present or absent, and their
    values. Both root finders reach ~1e-15 of the gap (the composed constants are within 1e-12,
    TABLE_RTOL); 1e-9 bounds the barrier's potential differences too."""
    d = DESIGNS[name](paper)
    r = tolerance(d, parse_spreads(SPREADS), samples=1000, seed=5, amplitude=1e-3,
                  turns_samples=0, sensitivity=False)
    dims = tdim.dimensions(d, r.spreads)
    worst, centers, saddles = 0.0, 0, 0
    for j in range(300):
        an = analyse(tdim.build(d, dims, r.inputs[j]).model())
        assert (an.center is not None) == (r.outputs["has_center"][j] == 1), j
        if an.center is None:
            continue
        centers += 1
        f0 = math.sqrt(an.center.det) / (2 * math.pi)
        worst = max(worst, abs(r.outputs["small_amplitude_frequency_hz"][j] / f0 - 1))
        for side in ("saddle_left", "saddle_right"):
            s, v = getattr(an, side), r.outputs[side][j]
            assert (s is None) == (not np.isfinite(v)), (j, side)
            if s is not None:
                saddles += 1
                worst = max(worst, abs(v - s.x) / 0.02)
        if an.barrier is None:
            assert not np.isfinite(r.outputs["barrier"][j])
        else:
            worst = max(worst, abs(r.outputs["barrier"][j] / an.barrier - 1))
    assert worst < 1e-9
    assert centers > 30  # the comparison covers builds with a center
    q = r.to_dict()["quantiles"]
    if name == "repelling":  # a center in every build, never a saddle
        assert r.yield_ == 1.0 and q["saddle_left"]["count"] == q["saddle_right"]["count"] == 0
        assert q["saddle_left"]["0.5"] is None
    if name == "mixed":
        assert q["saddle_left"]["count"] == 0 and q["saddle_right"]["count"] > 0
    if name in ("repelling", "mixed", "biased"):
        assert r.settings["general_search_builds"] > 0
    if name == "outer_repelling":  # every build proven to have F''' > 0: the fast search
        assert r.settings["general_search_builds"] == 0


@pytest.mark.parametrize("name", ["repelling", "mixed", "lopsided"])
def test_odd_designs_frequency_against_exact_period(paper: Design, name: str) -> None:
    """f(A = 1 mm) of the vectorised period integral against exact_period on 40 builds (a
    side without a saddle is bounded by the magnet's rising potential); 1e-10 as in
    test_tolerance (both quadratures reach ~1e-13)."""
    d = DESIGNS[name](paper)
    r = tolerance(d, parse_spreads(SPREADS), samples=400, seed=7, amplitude=1e-3,
                  turns_samples=0, sensitivity=False)
    dims = tdim.dimensions(d, r.spreads)
    seen, worst = 0, 0.0
    for j in np.flatnonzero(np.isfinite(r.outputs["frequency_hz"]))[:40]:
        m = tdim.build(d, dims, r.inputs[j]).model()
        ref = float(exact_period(m, [1e-3]).frequency_hz[0])
        worst = max(worst, abs(r.outputs["frequency_hz"][j] / ref - 1))
        seen += 1
    assert seen >= 15
    assert worst < 1e-10


@pytest.fixture(scope="module")
def pet() -> Design:
    return load_design(ROOT / "examples" / "pet_fin.toml")


def test_steady_orbit_turns_against_a_direct_computation(pet: Design) -> None:
    """Every build's turns against orbit_loss.holding_accel (exact_period's turning points,
    its own quadrature) and hardware.electrics.turns_for_force on 2001 points of the orbit with
    the build's own CoilPair. The min of |k_f| on that grid is within ~1e-8 of the true one
    (spacing 1e-6 m, k_f's curvature scale ~mm); the quadratures agree to ~1e-12: 1e-6."""
    a = 1e-3
    r = tolerance(pet, parse_spreads(SPREADS), samples=300, seed=3, amplitude=a,
                  turns_samples=2, sensitivity=False)
    dims = tdim.dimensions(pet, r.spreads)
    worst = 0.0
    for j in range(12):
        d = tdim.build(pet, dims, r.inputs[j])
        m = d.model()
        u = holding_accel(m, a)
        _, _, lo, hi = loss_integrals(m, a)
        x = np.linspace(lo, hi, 2001)
        ref = turns_for_force(d.coil_pair(), x, np.full(x.size, d.mass * u),
                              d.coil.current_limit)
        worst = max(worst, abs(r.outputs["turns"][j] / ref - 1))
    assert worst < 1e-6
    # the PID start-up needs more than the least force that holds the steady orbit
    pid = np.flatnonzero(np.isfinite(r.outputs["turns_pid"]))
    assert pid.size == 2
    assert np.all(r.outputs["turns"][pid] < r.outputs["turns_pid"][pid])
    assert "bang-bang" in r.settings["turns_method"]


def test_turns_sobol_indices(pet: Design) -> None:
    """With one spread the whole variance is its own: S1 = ST = 1 for every quantity, the
    turns too (Saltelli/Jansen estimators at 2000 rows: a few 0.01); with two, each index of
    the turns lies in [0, 1] and the first-order ones sum to at most ~1."""
    one = tolerance(pet, parse_spreads(["fin.thickness=0.05"]), samples=2000, seed=2,
                    amplitude=1e-3, turns_samples=0, sensitivity_samples=2000)
    ix = one.sensitivity["turns"]["fin.thickness"]
    assert ix.first == pytest.approx(1.0, abs=0.06)
    assert ix.total == pytest.approx(1.0, abs=0.06)
    assert ix.first_ci[0] <= ix.first <= ix.first_ci[1]
    two = tolerance(pet, parse_spreads(["fin.thickness=0.05", "magnets.position=2e-4"]),
                    samples=2000, seed=2, amplitude=1e-3, turns_samples=0,
                    sensitivity_samples=2000).to_dict()
    row = two["sensitivity"]["turns"]
    assert set(row) == {"fin.thickness", "magnets.position"}
    for v in row.values():
        assert -0.05 < v["first"] <= v["total"] + 0.05 and v["total"] < 1.05
        assert v["first_ci"][0] <= v["first"] <= v["first_ci"][1]
    assert sum(v["first"] for v in row.values()) < 1.05
    assert set(two["quantiles"]["turns"]) == {"0.05", "0.5", "0.95", "count"}


def test_combination_failures_against_the_design_path(paper: Design) -> None:
    """Positions, lengths and radii spread together wide enough that combinations fail, on a
    design with 9 mm magnets (contact (9 + 3)/2 = 6 mm), a 2.5 mm fin magnet that cannot pass
    the 2 mm bore and a winding moved 4 mm towards the fin (it stops the fin at 4 + 1.5 + l/2 =
    7 mm): a magnet moved nearer the fin touches it or its winding does, depending on both
    magnets' lengths; a wider magnet no longer fits the bore. Every one of 600 builds made one
    by one (all its parts changed in one validated Design): the design path refuses exactly the
    failed ones, each reason is counted, and combinations matter both ways (refused builds
    whose every parameter is fine alone, accepted ones with a parameter that alone fails)."""
    d = paper.replace(magnets=tuple(dataclasses.replace(m, length=0.009) for m in paper.magnets),
                      fin_magnet=dataclasses.replace(paper.fin_magnet, radius=0.0025),
                      coil=dataclasses.replace(paper.coil, offset=0.004, inner_radius=0.002))
    spreads = parse_spreads(["magnets.position=1.5e-3", "magnets.length=0.2",
                             "fin_magnet.length=0.3", "magnets.radius=0.15"])
    r = tolerance(d, spreads, samples=600, seed=11, sensitivity=False)
    dims = tdim.dimensions(d, r.spreads)
    refused, alone = np.zeros(600, dtype=bool), np.zeros(600, dtype=bool)
    for j in range(600):
        try:
            tdim.build(d, dims, r.inputs[j])
        except MagfinError:
            refused[j] = True
        for dim, v in zip(dims, r.inputs[j], strict=True):
            try:
                dim.setter(d, float(v))
            except MagfinError:
                alone[j] = True
    failed = r.outputs["failed"] == 1
    assert np.array_equal(refused, failed)
    assert np.any(refused & ~alone) and np.any(alone & ~refused)
    out = r.to_dict()
    assert out["builds_failed"] == int(refused.sum()) > 20
    assert sum(out["failed_reasons"].values()) == out["builds_failed"]
    text = " ".join(out["failed_reasons"])
    assert "inside a magnet" in text and "winding clear of the fin" in text and "bore" in text


@pytest.mark.parametrize("shape", [
    ["magnets.radius=0.02"],
    pytest.param(["magnets.radius=0.02", "magnets.length=0.02"], marks=pytest.mark.skipif(
        not SLOW, reason="a two-dimensional bank of exact-law tables, ~14 s; MAGFIN_SLOW=1"))])
def test_exact_law_shape_spreads_against_analyse(paper: Design, shape: list[str]) -> None:
    """Under the exact law, spreads of the magnets' radius (and, in the soak, length; each a
    new table per geometry) through the bank of laws: 30 builds made one by one (their own
    CylinderLaw tables, analyse()) agree with the vectorised builds. The bank is checked to
    1e-8 of the law (BANK_RTOL); the fixed points and f0 move by about that: 1e-7."""
    d = paper.replace(force_law="exact")
    spreads = parse_spreads([*shape, "magnets.position=2e-4"])
    r = tolerance(d, spreads, samples=100, seed=4, sensitivity=False)
    dims = tdim.dimensions(d, r.spreads)
    worst, centers = 0.0, 0
    for j in range(30):
        an = analyse(tdim.build(d, dims, r.inputs[j]).model())
        assert (an.center is not None) == (r.outputs["has_center"][j] == 1)
        if an.center is None or an.saddle_right is None or an.barrier is None:
            continue
        centers += 1
        f0 = math.sqrt(an.center.det) / (2 * math.pi)
        worst = max(worst, abs(r.outputs["small_amplitude_frequency_hz"][j] / f0 - 1),
                    abs(r.outputs["saddle_right"][j] - an.saddle_right.x) / 0.02,
                    abs(r.outputs["barrier"][j] / an.barrier - 1))
    assert centers > 15
    assert worst < 1e-7


def test_the_proof_of_a_rising_curvature_is_sound(paper: Design) -> None:
    """third_derivative_positive against F''' sampled on 40,001 points of each build's domain
    (Builds.deriv: the force laws' own derivatives, not the proof's closed form). 400 builds
    of the four-magnet design, the outer magnets' strength 0.02 to 1000 times the inner ones' and
    their positions 12 to 30 mm out: where the proof says F''' > 0 the samples' minimum is > 0
    (the proof is never wrong), it says so for most builds with weak outer magnets, and both
    outcomes occur."""
    from magfin.studies.tolerance_builds import Builds, Nominal
    from magfin.studies.tolerance_roots import third_derivative_positive

    nominal = Nominal.of(_outer_repelling(paper))
    rng = np.random.default_rng(11)
    n = 400
    strength = np.exp(rng.uniform(np.log(0.02), np.log(1000.0), n))
    gap = rng.uniform(0.012, 0.030, n)
    scale = np.column_stack([np.ones(n), np.ones(n), strength, strength])
    pos = np.column_stack([np.full(n, -0.01), np.full(n, 0.01), -gap, gap])
    b = Builds(nominal, k=np.full(n, nominal.k), scale=scale, pos=pos,
               contact=np.tile(nominal.contact, (n, 1)), gamma=np.zeros(n), drag=np.zeros(n),
               mass=np.full(n, nominal.mass), kf_scale=np.ones(n))
    rows = np.arange(n)
    proven = third_derivative_positive(b, rows)
    lo, hi = b.domain(rows)
    s = (np.cos(np.linspace(np.pi, 0.0, 40_001)) + 1) / 2
    xs = lo[:, None] + (hi - lo)[:, None] * s[None, :]
    lowest = np.min(b.deriv(xs, np.broadcast_to(rows[:, None], xs.shape), 3), axis=1)
    assert np.all(lowest[proven] > 0)
    assert 0.2 * n < proven.sum() < n and (lowest <= 0).sum() > 0.1 * n
    assert proven[strength < 0.1].mean() > 0.9
