"""magfin tolerance: spreads, the vectorised builds against the one path, Sobol indices, yield."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from conftest import cli_error, run_cli
from magfin.design import Design
from magfin.dynamics.equilibria import analyse
from magfin.dynamics.period import exact_period
from magfin.physics.model import critical_ratio
from magfin.studies import tolerance_dimensions as tdim
from magfin.studies.sobol import sobol_index
from magfin.studies.tolerance import tolerance
from magfin.studies.tolerance_result import ToleranceResult, convergence
from magfin.studies.tolerance_sampling import draw, parse_spreads

SPREADS = ("magnets.remanence=0.03", "fin.thickness=0.05", "magnets.position=2e-4")


@pytest.fixture(scope="module")
def study(paper: Design) -> ToleranceResult:
    return tolerance(paper, parse_spreads(SPREADS), samples=4000, seed=3, amplitude=1.5e-3,
                     turns_samples=2, sensitivity_samples=2000)


def test_vectorised_builds_agree_with_the_one_path(paper: Design, study: ToleranceResult) -> None:
    """300 builds made one by one (design path, analyse()) against the composed, vectorised
    ones. Both root finders reach ~1e-16 of the gap; the composed constants are interpolated to
    1e-12 (TABLE_RTOL), which moves f0 by less than that: 1e-10 leaves two decades."""
    r = study
    dims = tdim.dimensions(paper, r.spreads)
    gap = 2 * 0.01
    worst = {"f0": 0.0, "saddle": 0.0, "barrier": 0.0}
    for j in range(300):
        d = tdim.build(paper, dims, r.inputs[j])
        an = analyse(d.model())
        assert (an.center is not None) == (r.outputs["has_center"][j] == 1)
        if an.center is None:
            continue
        f0 = math.sqrt(an.center.det) / (2 * math.pi)
        worst["f0"] = max(worst["f0"], abs(r.outputs["small_amplitude_frequency_hz"][j] / f0
                                           - 1))
        for side in ("saddle_left", "saddle_right"):
            worst["saddle"] = max(worst["saddle"], abs(r.outputs[side][j]
                                                       - getattr(an, side).x) / gap)
        worst["barrier"] = max(worst["barrier"], abs(r.outputs["barrier"][j] / an.barrier - 1))
    assert worst["f0"] < 1e-10
    assert worst["saddle"] < 1e-10
    # analyse's barrier is a difference of potentials (rounding ~1e-16 of V's terms, ~1e-13 of
    # the barrier here); the vectorised one integrates F: 1e-9 bounds both
    assert worst["barrier"] < 1e-9


def test_frequency_at_amplitude_against_exact_period(paper: Design, study: ToleranceResult) -> None:
    """The vectorised period integral (48 x 16 Gauss-Legendre nodes) against exact_period's
    cancellation-free quadrature (2e-13, tests/test_backbone.py) on 100 builds at A = 1.5 mm,
    0.3-0.6 of the separatrix; the integrand is analytic there, so 1e-10 is far from the
    quadrature's limit and catches any wrong turning point (that moves f by > 1e-3)."""
    r = study
    dims = tdim.dimensions(paper, r.spreads)
    worst, seen = 0.0, 0
    for j in range(400):
        f = r.outputs["frequency_hz"][j]
        if not np.isfinite(f):
            continue
        m = tdim.build(paper, dims, r.inputs[j]).model()
        ref = float(exact_period(m, [1.5e-3]).frequency_hz[0])
        worst = max(worst, abs(f / ref - 1))
        seen += 1
        if seen == 100:
            break
    assert seen == 100
    assert worst < 1e-10


def test_turns_come_from_the_sweep_quantity(paper: Design, study: ToleranceResult) -> None:
    """The PID subsample's turns of a build are the sweep's ``turns`` of that build (the same
    one path)."""
    from magfin.studies.sweep_points import PointSettings, point_quantities

    r = study
    j = int(np.flatnonzero(np.isfinite(r.outputs["turns_pid"]))[0])
    d = tdim.build(paper, tdim.dimensions(paper, r.spreads), r.inputs[j])
    _, q = point_quantities(d.model(), d, ("turns",), PointSettings(control_amplitude=1.5e-3))
    assert r.outputs["turns_pid"][j] == q["turns"]
    assert int(np.sum(np.isfinite(r.outputs["turns_pid"]))) == 2


def test_linearised_spread_of_f0(paper: Design) -> None:
    """For small spreads f0 = sqrt(Det)/2 pi moves by f0 dDet/(2 Det), with the stiffness of
    the symmetric design Det = k - alpha c/|x1|^(alpha+1) - alpha c/|x2|^(alpha+1) (the center
    stays at 0 to first order and dDet/dx* = 0 there by symmetry), and by hand:

    * remanence of magnet i: c_i ~ Br_i Br_fin, so dc_i = c sigma_r z_i (the fin magnet fixed);
    * beam thickness: K ~ t^3, so dk = 3 k sigma_t z;
    * positions: d|x1| = -sigma_p z1, d|x2| = +sigma_p z2, and
      d(-alpha c/|x|^(alpha+1))/d|x| = alpha (alpha+1) c/|x|^(alpha+2).

    The sample std of f0 is compared with the std of this linear prediction on the same
    samples (no sampling error between them): at sigma = 1e-4 the second-order remainder is
    ~ dDet/Det ~ 3 sigma_t k/Det ~ 7e-4 of the first-order term, so 3e-3. The prediction's own
    std is then compared with the analytic one within 4 standard errors (1/sqrt(2 N) each)."""
    sr, st, sp = 1e-4, 1e-4, 1e-7
    spreads = parse_spreads([f"magnets.remanence={sr}", f"fin.thickness={st}",
                             f"magnets.position={sp}"])
    n = 20_000
    r = tolerance(paper, spreads, samples=n, seed=11, sensitivity=False)
    m = paper.model()
    k, c, x0, a = m.k, m.c[1], m.positions[1], m.alpha
    det = k - 2 * a * c / x0 ** (a + 1)
    f0 = math.sqrt(det) / (2 * math.pi)
    col = {label: r.inputs[:, j] for j, label in enumerate(r.labels)}
    zr1 = col["magnets.remanence.left"] / 1.2 - 1
    zr2 = col["magnets.remanence.right"] / 1.2 - 1
    zt = col["fin.thickness"] / 0.5e-3 - 1
    d1, d2 = -(col["x1"] + x0), col["x2"] - x0   # d|x1|, d|x2|
    ddet = (3 * k * zt - a * c / x0 ** (a + 1) * (zr1 + zr2)
            + a * (a + 1) * c / x0 ** (a + 2) * (d1 + d2))
    lin = f0 * ddet / (2 * det)
    got = r.outputs["small_amplitude_frequency_hz"]
    assert np.std(got) == pytest.approx(np.std(lin), rel=3e-3)
    var = (9 * k**2 * st**2 + 2 * (a * c / x0 ** (a + 1)) ** 2 * sr**2
           + 2 * (a * (a + 1) * c / x0 ** (a + 2)) ** 2 * sp**2)
    assert np.std(lin) == pytest.approx(f0 * math.sqrt(var) / (2 * det),
                                        rel=4 / math.sqrt(2 * n))


def _q(r: ToleranceResult, p: str) -> float:
    v = r.quantiles()["small_amplitude_frequency_hz"][p]
    assert v is not None
    return v


def _additive(x: np.ndarray, a: np.ndarray) -> np.ndarray:
    return np.asarray(x @ a)


def test_sobol_indices_of_an_additive_function() -> None:
    """Y = sum a_i X_i of independent X_i ~ N(0, s_i^2): S_i = ST_i = a_i^2 s_i^2 / sum. The
    estimates must lie within 4 standard errors of the exact values (the bootstrap interval is
    +-1.96 of them)."""
    a, s = np.array([1.0, 2.0, 3.0]), np.array([1.0, 0.5, 0.2])
    exact = a**2 * s**2 / np.sum(a**2 * s**2)
    za, zb = draw(2**14, 3, sampling="sobol", seed=4)
    assert zb is not None
    xa, xb = za * s, zb * s
    for i in range(3):
        xab = xa.copy()
        xab[:, i] = xb[:, i]
        ix = sobol_index(_additive(xa, a), _additive(xb, a), _additive(xab, a))
        for est, ci in ((ix.first, ix.first_ci), (ix.total, ix.total_ci)):
            se = (ci[1] - ci[0]) / (2 * 1.96)
            assert abs(est - exact[i]) < 4 * se + 1e-12
            assert ci[0] <= est <= ci[1]


def test_sobol_indices_of_the_ishigami_function() -> None:
    """Ishigami, a = 7, b = 0.1, X_i ~ U(-pi, pi): V = a^2/8 + b pi^4/5 + b^2 pi^8/18 + 1/2,
    V1 = (1 + b pi^4/5)^2/2, V2 = a^2/8, V3 = 0, V13 = 8 b^2 pi^8/225 (Ishigami & Homma 1990;
    Saltelli et al. 2008, p. 179). Within 4 standard errors of the exact indices."""
    a, b = 7.0, 0.1
    v1, v2, v13 = 0.5 * (1 + b * np.pi**4 / 5) ** 2, a**2 / 8, 8 * b**2 * np.pi**8 / 225
    v = a**2 / 8 + b * np.pi**4 / 5 + b**2 * np.pi**8 / 18 + 0.5
    first = np.array([v1, v2, 0.0]) / v
    total = np.array([v1 + v13, v2, v13]) / v

    def f(x: np.ndarray) -> np.ndarray:
        return np.asarray(np.sin(x[:, 0]) + a * np.sin(x[:, 1]) ** 2
                          + b * x[:, 2] ** 4 * np.sin(x[:, 0]))
    za, zb = draw(2**15, 3, sampling="sobol", distribution="uniform", seed=5)
    assert zb is not None
    xa, xb = za * np.pi / math.sqrt(3), zb * np.pi / math.sqrt(3)   # +-sqrt(3) -> +-pi
    for i in range(3):
        xab = xa.copy()
        xab[:, i] = xb[:, i]
        ix = sobol_index(f(xa), f(xb), f(xab))
        for est, ci, ref in ((ix.first, ix.first_ci, first[i]), (ix.total, ix.total_ci,
                                                                 total[i])):
            se = (ci[1] - ci[0]) / (2 * 1.96)
            assert abs(est - ref) < 4 * se, (i, est, ref, se)


def test_yield_at_the_pitchfork_is_one_half(paper: Design) -> None:
    """The symmetric dipole design at c/k = x0^5/8 (critical_ratio): a spread of k alone makes
    c/k symmetric about the critical ratio to first order, and the build has a center exactly
    when k > 8 c/x0^5, i.e. z > 0: yield 1/2. Binomial std sqrt(1/4N); 4 std bound."""
    m = paper.model()
    x0 = m.positions[1]
    design = paper.override(c=critical_ratio(x0) * m.k)
    n = 20_000
    r = tolerance(design, parse_spreads(["k=0.01"]), samples=n, seed=2, sensitivity=False)
    assert abs(r.yield_ - 0.5) <= 4 * math.sqrt(0.25 / n)
    # and the builds with a center are exactly those with k above the nominal
    above = r.inputs[:, 0] > m.k
    assert np.array_equal(r.outputs["has_center"] == 1, above)


def test_uniform_and_normal_quantiles(paper: Design) -> None:
    """One spread, small sigma: f0 is linear in the input to ~1e-3, so (q95 - q05)/std is the
    input's: 2 x 1.6449 = 3.2897 for the normal, 0.9 x 2 sqrt(3) = 3.1177 for the uniform of
    the same std; the stds agree within 4 standard errors (sampling error 1/sqrt(2N) each).
    Tolerance 1 %: the quantiles' own sampling error at N = 2^15 Sobol points is ~0.2 %."""
    sp = parse_spreads(["fin.thickness=1e-3"])
    out = {}
    for dist in ("normal", "uniform"):
        r = tolerance(paper, sp, samples=2**15, seed=1, distribution=dist, sampling="sobol",
                      sensitivity=False)
        f = r.outputs["small_amplitude_frequency_hz"]
        out[dist] = (float(np.std(f)), (_q(r, "0.95") - _q(r, "0.05")) / np.std(f))
    assert out["normal"][1] == pytest.approx(2 * 1.6448536, rel=1e-2)
    assert out["uniform"][1] == pytest.approx(0.9 * 2 * math.sqrt(3), rel=1e-2)
    assert out["normal"][0] == pytest.approx(out["uniform"][0], rel=4 / math.sqrt(2**15))


def test_seed_reproducible(paper: Design) -> None:
    sp = parse_spreads(["fin.thickness=0.02", "magnets.remanence=0.01"])
    a = tolerance(paper, sp, samples=500, seed=7, sensitivity_samples=200)
    b = tolerance(paper, sp, samples=500, seed=7, sensitivity_samples=200)
    c = tolerance(paper, sp, samples=500, seed=8, sensitivity_samples=200)
    assert json.dumps(a.to_dict()) == json.dumps(b.to_dict())
    assert np.array_equal(a.inputs, b.inputs)
    assert not np.array_equal(a.inputs, c.inputs)


def test_a_pool_gives_the_same_builds(paper: Design) -> None:
    # each build is evaluated on its own: chunks on a process pool give the numbers of one
    # vectorised pass here, bit for bit (the Sobol matrices' rows too)
    from magfin.studies.schedulers import scheduler_client

    sp = parse_spreads(["fin.thickness=0.02", "magnets.remanence=0.01"])
    here = tolerance(paper, sp, samples=900, seed=3, sensitivity_samples=300)
    with scheduler_client("processes") as pool:
        there = tolerance(paper, sp, samples=900, seed=3, sensitivity_samples=300,
                          client=pool, chunk_size=250)
    assert json.dumps(here.to_dict()) == json.dumps(there.to_dict())
    for q, v in here.outputs.items():
        np.testing.assert_array_equal(v, there.outputs[q], err_msg=q)


def test_sobol_points_converge_faster(paper: Design) -> None:
    """The median of f0 over the first 1024 builds, against a 2^17-point reference: over 8
    seeds the RMS error of scrambled Sobol points is below that of random points (measured;
    for a smooth quantity the nets' error falls nearly as 1/N against 1/sqrt(N))."""
    sp = parse_spreads(["fin.thickness=0.05", "magnets.remanence=0.03"])
    ref = tolerance(paper, sp, samples=2**17, seed=99, sampling="sobol", sensitivity=False)
    truth = _q(ref, "0.5")
    err = {}
    for sampling in ("random", "sobol"):
        e = []
        for seed in range(8):
            r = tolerance(paper, sp, samples=1024, seed=seed, sampling=sampling,
                          sensitivity=False)
            e.append(_q(r, "0.5") - truth)
        err[sampling] = math.sqrt(np.mean(np.square(e)))
    assert err["sobol"] < err["random"]
    conv = convergence(ref)
    assert conv["sizes"][-1] == 2**17 and conv["sizes"][0] == 64


def test_failed_builds_are_counted_apart(paper: Design) -> None:
    """Positions spread by 4 mm about 10 mm with a 3 mm contact: a magnet inside 3 mm of the
    fin is refused by the design path (P(z < -7/4) = 4 % a side); those builds count as failed,
    not as builds without a center, and the check against the design path passes."""
    r = tolerance(paper, parse_spreads(["magnets.position=4e-3"]), samples=4000, seed=1,
                  sensitivity=False)
    d = r.to_dict()
    from scipy.stats import norm

    p = 1 - (1 - norm.cdf(-7 / 4)) ** 2
    assert d["builds_failed"] == pytest.approx(p * 4000, abs=4 * math.sqrt(p * (1 - p) * 4000))
    assert d["builds_failed"] + d["builds_with_center"] + d["builds_without_center"] == 4000
    assert "inside a magnet" in " ".join(d["failed_reasons"])


def test_cli_json_and_dataset(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out, png = tmp_path / "t.nc", tmp_path / "t.png"
    code, stdout, _ = run_cli(capsys, "tolerance", *[a for s in SPREADS for a in ("--spread", s)],
                              "--samples", "600", "--seed", "5", "--sensitivity-samples", "300",
                              "--out", str(out), "--plot", str(png), "--json")
    assert code == 0
    d = json.loads(stdout)
    assert d["samples"] == 600 and d["seed"] == 5
    assert set(d["quantiles"]["saddle_right"]) == {"0.05", "0.5", "0.95", "count"}
    assert set(d["sensitivity"]["small_amplitude_frequency_hz"]) == {
        "magnets.remanence", "fin.thickness", "magnets.position"}
    import xarray as xr

    with xr.open_dataset(out) as ds:
        assert ds.sizes["sample"] == 600
        assert ds["x1"].attrs["units"] == "m"
        assert float(ds["has_center"].mean()) == pytest.approx(d["yield"])
    assert png.read_bytes()[:4] == b"\x89PNG"
    # an existing output is refused without --force, and left as it was
    before = out.read_bytes()
    err = cli_error(capsys, "tolerance", "--spread", "k=0.01", "--samples", "10", "--out",
                    str(out))
    assert "--out" in err and out.read_bytes() == before


@pytest.mark.parametrize(("args", "names"), [
    (["--spread", "magnets.colour=0.1"], ["--spread", "magnets.remanence"]),
    (["--spread", "k=-0.1"], ["k", ">= 0"]),
    (["--spread", "k=nan"], ["k", ">= 0"]),
    (["--spread", "k"], ["NAME=SIGMA"]),
    (["--spread", "=0.1"], ["NAME=SIGMA"]),
    (["--spread", "k=abc"], ["NAME=SIGMA"]),
    (["--spread", "k=0.1", "--spread", "k=0.2"], ["k", "twice"]),
    (["--spread", "c=0.1", "--spread", "magnets.remanence=0.1"], ["c", "magnets.remanence"]),
    (["--spread", "k=0.01", "--samples", "1"], ["--samples", ">= 2"]),
    (["--spread", "k=0.01", "--samples", "3000001"], ["--samples", "MAGFIN_MAX_SAMPLES"]),
    (["--spread", "k=0.01", "--out", "x.csv"], ["--out", ".nc"]),
    (["--spread", "k=0.01", "--plot", "x.svg"], ["--plot", ".png"]),
    (["--spread", "fin.thickness=1.5"], ["fin.thickness", "below 1"]),
    (["--spread", "k=0.01", "--scheduler", "cluster"], ["--scheduler", "tcp://"]),
    (["--spread", "k=0.01", "--scheduler", "tcp://nohost"], ["--scheduler", "PORT"]),
])
def test_bad_input_is_one_line(capsys: pytest.CaptureFixture[str], tmp_path: Path,
                               monkeypatch: pytest.MonkeyPatch, args: list[str],
                               names: list[str]) -> None:
    monkeypatch.chdir(tmp_path)
    err = cli_error(capsys, "tolerance", *args)
    assert err.startswith("magfin: error: ")
    for n in names:
        assert n in err
    assert list(tmp_path.iterdir()) == []  # nothing written, not even half


def test_budget_is_checked_before_the_work(capsys: pytest.CaptureFixture[str],
                                           monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("MAGFIN_MAX_SAMPLES", "1000")
    err = cli_error(capsys, "tolerance", "--spread", "k=0.01", "--samples", "1001")
    assert "MAGFIN_MAX_SAMPLES" in err and "--samples" in err


def test_report_section(paper: Design) -> None:
    """The report's section: the stated spreads, a table of the four quantities, the yield."""
    from magfin.paper.tolerance_section import DEFAULT_SPREADS, tolerance_section

    blocks, rows, fig = tolerance_section(paper, samples=2000)
    text = " ".join(getattr(b, "text", "") for b in blocks)
    assert all(s.split("=")[0] in text for s, _ in DEFAULT_SPREADS)
    assert [r["quantity"] for r in rows] == ["small_amplitude_frequency_hz", "saddle_left",
                                             "saddle_right", "barrier", "yield"]
    assert 0.9 < rows[-1]["0.5"] <= 1 and fig is not None


def test_explorer_panel(paper: Design) -> None:
    pytest.importorskip("dash")
    from magfin.explore.tolerance_panel import SAMPLES, histogram

    fig, text = histogram(paper)
    assert text.startswith("yield ") and "Hz" in text
    assert 0.9 * SAMPLES < len(fig["data"][0]["x"]) <= SAMPLES
