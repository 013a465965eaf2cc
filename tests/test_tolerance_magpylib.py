"""magfin tolerance under the magpylib law, build by build where no bank follows the spreads,
and a mass spread with the beam's parts: each build against a direct computation -- the build's
forces from magpylib.getFT itself at the points needed (no table, no analyse()), or the build
made by hand (dataclasses.replace) and analysed."""

from __future__ import annotations

import dataclasses
import json
import math
import re

import numpy as np
import pytest

from conftest import cli_error, run_cli
from magfin.design import Design
from magfin.design.files import load_design
from magfin.dynamics.equilibria import analyse
from magfin.magnetics.magnetshapes import CylinderShape
from magfin.magnetics.magpylib_table import axial_force
from magfin.studies import tolerance_dimensions as tdim
from magfin.studies import tolerance_magpylib as tmag
from magfin.studies.tolerance import tolerance
from magfin.studies.tolerance_result import ToleranceResult
from magfin.studies.tolerance_sampling import parse_spreads

ROOT = __import__("pathlib").Path(__file__).resolve().parents[1]
#: The soak (MAGFIN_SLOW=1) adds the bank of magpylib tables and the PET fin's builds.
SLOW = __import__("os").environ.get("MAGFIN_SLOW") == "1"
SPREADS = ("magnets.remanence=0.03", "fin.thickness=0.05", "magnets.position=2e-4")
GL_X, GL_W = np.polynomial.legendre.leggauss(16)


@pytest.fixture(scope="module")
def pet() -> Design:
    return load_design(ROOT / "examples" / "pet_fin.toml")


def _direct_force(build: Design, x: np.ndarray) -> np.ndarray:
    """F(x) per unit mass (m s^-2) of a build from getFT at each x (its parts: k, mass, the
    magnets' and the fin magnet's sizes, positions and remanences), coaxial, no tilt."""
    fm = build.fin_magnet
    fin = CylinderShape(fm.remanence, fm.radius, fm.length)
    out = -build.model().k * x
    for m in build.magnets:
        shape = CylinderShape(m.remanence, m.radius, m.length)
        q = axial_force(x, shape, fin, position=m.position, polarity=m.polarity)
        out = out + q / build.mass
    return np.asarray(out)


def _against_getft(design: Design, r: ToleranceResult, rows: list[int]) -> dict[str, float]:
    """Worst differences of the study's f0, center, saddles and barrier from getFT directly.

    f0 from a five-point derivative of getFT at the center (h = 0.05 mm: its truncation
    scales as h^4, measured 9e-6 at 0.2 mm, 6e-7 at 0.1 mm, 2-5e-8 at 0.05 mm on the paper's
    design, where getFT's own finite-difference noise takes over); the center and the saddles
    as the root offset F/F' of getFT's force there (F' by a central difference of 10 um),
    relative to the gap; the barrier as 16-point Gauss-Legendre of getFT's force from the
    center to each saddle (the force is analytic there, the rule exact to rounding).
    """
    dims = tdim.dimensions(design, r.spreads)
    o = r.outputs
    gap = float(np.ptp([m.position for m in design.magnets]))
    worst = {"f0": 0.0, "center": 0.0, "saddle": 0.0, "barrier": 0.0}
    h, hs = 5e-5, 1e-5
    for j in rows:
        b = tdim.build(tmag.proxy(design), dims, r.inputs[j])  # its parts, no table
        xc, sl, sr = o["center"][j], o["saddle_left"][j], o["saddle_right"][j]
        pts = [xc + h * np.array([-2.0, -1, 0, 1, 2])]
        pts += [s + hs * np.array([-1.0, 0, 1]) for s in (sl, sr)]
        pts += [xc + (s - xc) * (GL_X + 1) / 2 for s in (sl, sr)]
        f = _direct_force(b, np.concatenate(pts))  # one getFT path per magnet
        det = -(f[0] - 8 * f[1] + 8 * f[3] - f[4]) / (12 * h)
        worst["f0"] = max(worst["f0"], abs(o["small_amplitude_frequency_hz"][j]
                                           / (math.sqrt(det) / (2 * math.pi)) - 1))
        worst["center"] = max(worst["center"], abs(f[2] / det) / gap)
        for i in range(2):
            g = f[5 + 3 * i:8 + 3 * i]
            worst["saddle"] = max(worst["saddle"], abs(g[1] / ((g[2] - g[0]) / (2 * hs))) / gap)
        v = [-(s - xc) / 2 * float(GL_W @ f[11 + 16 * i:27 + 16 * i])
             for i, s in enumerate((sl, sr))]
        worst["barrier"] = max(worst["barrier"], abs(o["barrier"][j] / min(v) - 1))
    return worst


def _rows(r: ToleranceResult, n: int) -> list[int]:
    """n builds past the study's own check (it analyses the first ones) with both saddles."""
    o = r.outputs
    ok = (o["has_center"] == 1) & np.isfinite(o["saddle_left"]) & np.isfinite(o["saddle_right"])
    return [int(j) for j in np.flatnonzero(ok) if j >= 10][:n]


@pytest.mark.parametrize("which", ["paper", pytest.param("pet", marks=pytest.mark.skipif(
    not SLOW, reason="the PET fin's magpylib tables, ~14 s; MAGFIN_SLOW=1"))])
def test_magpylib_builds_against_getft(paper: Design, pet: Design, which: str) -> None:
    """The paper's design and the PET fin in water under magpylib with spreads of the
    remanences, the beam and the positions: 4 builds against getFT directly. The composed
    builds use the nominal tables (1.5e-9 of getFT at their check points) scaled and moved:
    f0 to 3e-7 (the five-point truncation, ~5e-8, and the tables' derivatives), the center and
    saddles to 1e-9 of the gap and the barrier to 1e-8 (the tables' 1.5e-9; seen: f0 5e-8,
    saddles 4e-11, barrier 5e-10). The study's own check (3 builds through the one path with
    their own tables, analyse()) agrees within its 1e-6."""
    d = (paper if which == "paper" else pet).replace(force_law="magpylib")
    r = tolerance(d, parse_spreads(SPREADS), samples=200, seed=5, sensitivity=False)
    assert r.settings["force_law"] == "magpylib"
    assert r.settings["check"]["builds"] == tmag.CHECK_BUILDS
    assert r.settings["check"]["worst_relative_difference"] < tmag.CHECK_RTOL
    rows = _rows(r, 4)
    assert len(rows) == 4
    worst = _against_getft(d, r, rows)
    assert worst["f0"] < 3e-7, worst
    assert worst["center"] < 1e-9 and worst["saddle"] < 1e-9, worst
    assert worst["barrier"] < 1e-8, worst
    # the spreads move the builds: differences of a few per cent that the test would see
    f0 = r.outputs["small_amplitude_frequency_hz"]
    assert np.nanstd(f0) / np.nanmean(f0) > 0.01


@pytest.mark.skipif(not SLOW, reason="a bank of magpylib tables, ~70 s; MAGFIN_SLOW=1")
def test_magpylib_bank_of_magnet_lengths_against_getft(pet: Design) -> None:
    """Spreads of the magnets' lengths under magpylib: a bank of magpylib tables per magnet
    (5 Chebyshev points, checked to BANK_RTOL = 1e-6 against 6 tables at random lengths).
    3 builds against getFT with each build's own lengths: f0 to 3e-7, saddles to 1e-9 of the
    gap, barrier to 1e-8 (seen: 1.6e-8, 5e-12, 5e-11: the bank is within its tables'
    floor)."""
    d = pet.replace(force_law="magpylib")
    r = tolerance(d, parse_spreads(["magnets.length=0.01"]), samples=60, seed=5,
                  sensitivity=False)
    rows = _rows(r, 3)
    assert len(rows) == 3
    worst = _against_getft(d, r, rows)
    assert worst["f0"] < 3e-7 and worst["saddle"] < 1e-9 and worst["barrier"] < 1e-8, worst
    lengths = r.inputs[:, 0]
    assert np.std(lengths) / np.mean(lengths) > 0.005  # the builds' magnets do differ


def test_magpylib_fin_magnet_size_build_by_build(pet: Design) -> None:
    """The fin magnet's size changes getFT's mesh of it (the force jumps by its ~1e-4 error,
    no bank follows): each build is made through the one path with its own tables. 3 builds
    made by hand (dataclasses.replace of the fin magnet) and analysed agree to rounding."""
    d = pet.replace(force_law="magpylib")
    r = tolerance(d, parse_spreads(["fin_magnet.radius=0.02"]), samples=3, seed=2,
                  sensitivity=False)
    assert "direct" in r.settings["check"]
    for j in range(3):
        fm = dataclasses.replace(d.fin_magnet, radius=float(r.inputs[j, 0]))
        an = analyse(d.replace(fin_magnet=fm).model())
        assert an.center is not None and an.barrier is not None
        f0 = math.sqrt(an.center.det) / (2 * math.pi)
        assert r.outputs["small_amplitude_frequency_hz"][j] == pytest.approx(f0, rel=1e-12)
        assert r.outputs["barrier"][j] == pytest.approx(an.barrier, rel=1e-12)
    assert np.ptp(r.inputs[:, 0]) > 0


def test_build_by_build_budget(capsys: pytest.CaptureFixture[str]) -> None:
    """Build by build (the fin magnet's size under magpylib, ~7 s a build): 1000 builds are
    refused before the first, naming --samples and the most that fit."""
    err = cli_error(capsys, "tolerance", "--design", str(ROOT / "examples" / "pet_fin.toml"),
                    "--force-law", "magpylib", "--spread", "fin_magnet.radius=0.02",
                    "--samples", "1000", "--no-sensitivity")
    assert "--samples" in err and "build by build" in err
    found = re.search(r"at most (\d+) samples fit", err)
    assert found is not None, err
    assert 2 <= int(found.group(1)) < 1000


def _three_shape_build(d: Design, col: dict[str, int], v: np.ndarray) -> Design:
    """The build of sample ``v`` of the three shape spreads, made by hand: each fixed magnet's
    radius and length and the fin magnet's radius put in with dataclasses.replace."""
    mags = list(d.magnets)
    for i, side in ((d.left_index, "left"), (d.right_index, "right")):
        mags[i] = dataclasses.replace(mags[i], radius=float(v[col["magnets.radius." + side]]),
                                      length=float(v[col["magnets.length." + side]]))
    fm = dataclasses.replace(d.fin_magnet, radius=float(v[col["fin_magnet.radius"]]))
    return d.replace(magnets=tuple(mags), fin_magnet=fm)


def test_three_shape_spreads_on_one_magnet(paper: Design) -> None:
    """The exact law with a magnet's radius and length and the fin magnet's radius: no bank
    follows three shape dimensions (9^3 tables), so every build goes through the one path.
    12 builds made by hand (dataclasses.replace of the magnets and the fin magnet) and analysed
    agree to rounding, and the Sobol indices come for each of the three spreads."""
    d = paper.replace(force_law="exact")
    spreads = ["magnets.radius=0.02", "magnets.length=0.02", "fin_magnet.radius=0.02"]
    # 12 builds to check by hand; the Sobol matrices at their smallest (the indices need only
    # be finite here): 12 + 8 (5 + 2) builds at ~60 ms each
    r = tolerance(d, parse_spreads(spreads), samples=12, seed=3, sensitivity_samples=8)
    assert "direct" in r.settings["check"]
    col = {lab: j for j, lab in enumerate(r.labels)}
    for j in range(12):
        v = r.inputs[j]
        an = analyse(_three_shape_build(d, col, v).model())
        assert (an.center is not None) == (r.outputs["has_center"][j] == 1)
        if an.center is None:
            continue
        f0 = math.sqrt(an.center.det) / (2 * math.pi)
        assert r.outputs["small_amplitude_frequency_hz"][j] == pytest.approx(f0, rel=1e-12)
        if an.saddle_right is not None:
            assert r.outputs["saddle_right"][j] == pytest.approx(an.saddle_right.x, rel=1e-12)
    by = r.sensitivity["small_amplitude_frequency_hz"]
    assert set(by) == {"magnets.radius", "magnets.length", "fin_magnet.radius"}
    assert all(math.isfinite(ix.first) and math.isfinite(ix.total) for ix in by.values())


def test_magpylib_budget_names_the_most_samples(capsys: pytest.CaptureFixture[str],
                                                monkeypatch: pytest.MonkeyPatch,
                                                pet: Design) -> None:
    """A study beyond MAGFIN_MAX_TOLERANCE_SECONDS is refused before it starts, naming
    --samples and the most that fits; that many fit and one more does not."""
    cap = 40.0
    monkeypatch.setenv("MAGFIN_MAX_TOLERANCE_SECONDS", str(cap))
    err = cli_error(capsys, "tolerance", "--design", str(ROOT / "examples" / "pet_fin.toml"),
                    "--force-law", "magpylib", "--spread", "magnets.remanence=0.02",
                    "--samples", "500000", "--no-sensitivity")
    assert "--samples" in err and "MAGFIN_MAX_TOLERANCE_SECONDS" in err
    found = re.search(r"at most (\d+) samples fit", err)
    assert found is not None, err
    most = int(found.group(1))
    d = pet.replace(force_law="magpylib")
    dims = tdim.dimensions(d, parse_spreads(["magnets.remanence=0.02"]))
    est = tmag.study_seconds(d, dims, most, most, 0, budget=cap)
    assert est["seconds"] <= cap
    with pytest.raises(Exception, match="--samples"):
        tmag.study_seconds(d, dims, most + 1, most + 1, 0, budget=cap)


@pytest.mark.skipif(not SLOW, reason="the PET fin's magpylib tables through the CLI, ~10 s; "
                    "MAGFIN_SLOW=1 (the law's numbers are tested against getFT above)")
def test_magpylib_cli_json(capsys: pytest.CaptureFixture[str]) -> None:
    """The command under --force-law magpylib: the JSON names the law, and its check."""
    code, out, err = run_cli(capsys, "tolerance", "--design",
                             str(ROOT / "examples" / "pet_fin.toml"), "--force-law", "magpylib",
                             "--spread", "magnets.remanence=0.03", "--spread",
                             "fin.thickness=0.05", "--samples", "400",
                             "--sensitivity-samples", "200", "--json")
    assert code == 0, err
    d = json.loads(out)
    assert d["force_law"] == "magpylib"
    assert d["check"]["worst_relative_difference"] < tmag.CHECK_RTOL
    q = d["quantiles"]["small_amplitude_frequency_hz"]
    assert q["0.05"] < q["0.5"] < q["0.95"]
    assert set(d["sensitivity"]["small_amplitude_frequency_hz"]) == {"magnets.remanence",
                                                                     "fin.thickness"}


@pytest.mark.parametrize("law", ["dipole", "exact"])
def test_mass_with_the_beam_on_a_parts_mass_design(pet: Design, law: str) -> None:
    """examples/pet_fin.toml computes its mass from its parts; a mass spread with the beam's
    thickness: the mass of a build is its own parts' mass times the spread's factor. 40 builds
    made through the one path (the thickness in the beam, the mass its parts' times the
    factor, by hand here) and analysed agree with the composed ones: f0 and barrier to 1e-9,
    saddles to 1e-9 of the gap (the tables' 1e-12, the exact law's 1e-11)."""
    d = pet.replace(force_law=law)
    r = tolerance(d, parse_spreads(["mass=0.02", "fin.thickness=0.05"]), samples=300, seed=7,
                  sensitivity=False)
    cols = {lab: j for j, lab in enumerate(r.labels)}
    gap = float(np.ptp([m.position for m in d.magnets]))
    worst, centers = 0.0, 0
    for j in range(40):
        thick = d.replace(fin=dataclasses.replace(d.fin, thickness=float(r.inputs[j, cols[
            "fin.thickness"]])))
        build = thick.replace(mass=thick.mass * float(r.inputs[j, cols["mass"]]) / d.mass)
        an = analyse(build.model())
        assert (an.center is not None) == (r.outputs["has_center"][j] == 1)
        if an.center is None or an.saddle_right is None or an.barrier is None:
            continue
        centers += 1
        f0 = math.sqrt(an.center.det) / (2 * math.pi)
        worst = max(worst, abs(r.outputs["small_amplitude_frequency_hz"][j] / f0 - 1),
                    abs(r.outputs["saddle_right"][j] - an.saddle_right.x) / gap,
                    abs(r.outputs["barrier"][j] / an.barrier - 1))
    assert centers > 30
    assert worst < 1e-9


def test_amplitude_build_by_build_against_the_orbit_by_hand(paper: Design) -> None:
    """--amplitude where every build goes through the one path (three shape spreads on one
    magnet, exact law, damped): each build's frequency at A against natural_frequency of the
    build made by hand (the same quadrature: 1e-12), and its turns against holding_accel with
    turns_for_force on 2001 points of the orbit with the build's own coil pair (the grid's
    least |k_f| is within ~1e-8 of the true one, as in test_tolerance_builds: 1e-6)."""
    from magfin.dynamics.orbit_loss import holding_accel, loss_integrals
    from magfin.dynamics.period import natural_frequency
    from magfin.hardware.electrics import turns_for_force

    a = 1e-3
    d = paper.override(damping_ratio=0.1).replace(force_law="exact")
    spreads = ["magnets.radius=0.02", "magnets.length=0.02", "fin_magnet.radius=0.02"]
    r = tolerance(d, parse_spreads(spreads), samples=8, seed=5, amplitude=a, turns_samples=1,
                  sensitivity=False)
    assert "direct" in r.settings["check"] and r.settings["amplitude"] == a
    col = {lab: j for j, lab in enumerate(r.labels)}
    checked = 0
    for j in range(8):
        v = r.inputs[j]
        b = _three_shape_build(d, col, v)
        m = b.model()
        if not math.isfinite(r.outputs["frequency_hz"][j]):
            continue
        checked += 1
        assert r.outputs["frequency_hz"][j] == pytest.approx(natural_frequency(m, a), rel=1e-12)
        lo, hi = loss_integrals(m, a)[2:]
        x = np.linspace(lo, hi, 2001)
        ref = turns_for_force(b.coil_pair(), x, np.full(x.size, b.mass * holding_accel(m, a)),
                              b.coil.current_limit)
        assert r.outputs["turns"][j] == pytest.approx(ref, rel=1e-6)
    assert checked >= 6
    # the PID's start-up turns on the subsample, above the steady orbit's least
    pid = np.flatnonzero(np.isfinite(r.outputs["turns_pid"]))
    assert pid.size == 1 and r.outputs["turns"][pid[0]] < r.outputs["turns_pid"][pid[0]]
    assert {"frequency_hz", "turns"} <= set(r.to_dict()["quantiles"])


def test_spreads_no_bank_follows_go_build_by_build(paper: Design,
                                                   monkeypatch: pytest.MonkeyPatch) -> None:
    """Shape spreads a bank of tables cannot follow to its tolerance (here forced: 3 points a
    dimension and 1e-15) are not refused: the study goes build by build, and its builds are
    the builds made by hand (analyse(): 1e-12)."""
    from magfin.studies import tolerance as tol

    monkeypatch.setattr(tol, "BANK_NODES", (3,))
    monkeypatch.setattr(tol, "BANK_RTOL", 1e-15)
    d = paper.replace(force_law="exact")
    r = tolerance(d, parse_spreads(["magnets.radius=0.02", "magnets.length=0.02"]), samples=10,
                  seed=6, sensitivity=False)
    assert "direct" in r.settings["check"] and "no bank" in r.settings["bank"]
    col = {lab: j for j, lab in enumerate(r.labels)}
    for j in range(10):
        v = r.inputs[j]
        mags = list(d.magnets)
        for i, side in ((d.left_index, "left"), (d.right_index, "right")):
            mags[i] = dataclasses.replace(mags[i], radius=float(v[col["magnets.radius." + side]]),
                                          length=float(v[col["magnets.length." + side]]))
        an = analyse(d.replace(magnets=tuple(mags)).model())
        assert an.center is not None
        f0 = math.sqrt(an.center.det) / (2 * math.pi)
        assert r.outputs["small_amplitude_frequency_hz"][j] == pytest.approx(f0, rel=1e-12)


def test_at_amplitude_is_the_vectorised_orbit(paper: Design) -> None:
    """The build-by-build frequency at A and turns (tolerance_direct.at_amplitude:
    natural_frequency, holding_accel, a Brent search of |k_f|) against the vectorised study's
    (tolerance_orbit: its own period quadrature and golden-section search) on builds the
    vectorised path takes (position and remanence spreads, damped): two codes, the same
    definitions; both quadratures are good to ~1e-12 and the searches to ~1e-9 of |k_f|."""
    from magfin.studies import tolerance_direct as tdir

    a = 1e-3
    d = paper.override(damping_ratio=0.1)
    r = tolerance(d, parse_spreads(["magnets.position=2e-4", "magnets.remanence=0.03"]),
                  samples=6, seed=7, amplitude=a, turns_samples=0, sensitivity=False)
    dims = tdim.dimensions(d, r.spreads)
    for j in range(6):
        f, n = tdir.at_amplitude(tdim.build(d, dims, r.inputs[j]), a)
        assert f == pytest.approx(r.outputs["frequency_hz"][j], rel=1e-10)
        assert n == pytest.approx(r.outputs["turns"][j], rel=1e-8)
