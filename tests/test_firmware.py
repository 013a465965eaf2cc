"""The control laws as firmware (issue 29, items 1 and 2): the C module magfin writes, compiled
with strict flags in double and float, called through ctypes in a sampled loop with magfin's
plant (force held between samples), against the continuous-time law of magfin.control.

Tolerance of the sampled loop against the continuous law. The C law differs from the Python one
only in what sampling does: its velocity is estimated from positions (second-order difference,
error ~ dt^2 x'''/3, 2e-4 of the orbit's speed at 1 kHz) and its force is held over the sample,
on average a delay of dt/2, i.e. a phase lag omega dt/2 of the force (0.65 % of a radian on
the paper's design at 1 kHz, A = 2 mm). A lag phi of a force that holds the orbit moves the
work it does per cycle, and so the amplitude, by at most ~phi of it: the steady amplitude must be
within omega dt / 2 (0.65 %) of the continuous law's. Measured at 1 kHz: <= 0.12 % (energy at
Q = 0.5), <= 0.006 % (PID), <= 0.092 % (afo at Q = 0.5, 5 periods; its Euler step of the
oscillator's states adds ~(omega dt)^2/2 per step, below the hold's lag). The peak force
(start-up included) within 2 % of the continuous law's plus 0.1 % of the well's spring force
m Det(x*) A (35 uN: the energy law at Q = 0 needs no force at all on its orbit, and its sampled
peak is the few uN of the estimate's error).
"""

from __future__ import annotations

import functools
import json
import math
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from conftest import cli_error, run_cli
from magfin.control.controllers import build_controller as python_law
from magfin.control.reference import Reference
from magfin.core.errors import MagfinError
from magfin.design import Design
from magfin.design.files import paper_design
from magfin.firmware import (
    HEADER,
    SOURCE,
    SUPPORTED,
    build_controller,
    compare_with_continuous,
    continuous_figures,
    export_controller,
)
from magfin.firmware.build import CFLAGS, write_sources
from magfin.firmware.firmware_loop import ContinuousFigures, run_discrete, steady_amplitude
from magfin.hardware.coil_pair import CoilPair
from magfin.physics.model import determinant

GCC = shutil.which("gcc")
needs_gcc = pytest.mark.skipif(GCC is None, reason="gcc is not installed")

A = 2e-3
RATE = 1000.0
QS = (0.0, 0.1, 0.5)
#: Shorter than magfin control's 10 periods to keep the file quick; the same window for both.
PERIODS, LAST = 5, 2
#: The loops run: the laws at the three damping ratios in double, and in float at the heaviest
#: damping (the float build at the other two: docs/firmware.md, within 0.01 % of double).
LOOP_LAWS = ("pid", "energy", "afo")
CASES = [(law, q, "double") for law in LOOP_LAWS for q in QS] + [
    (law, 0.5, "float") for law in LOOP_LAWS]


@functools.cache
def _design(q: float) -> Design:
    return paper_design(damping_ratio=q)


@functools.cache
def _continuous(law: str, q: float) -> ContinuousFigures:
    return continuous_figures(_design(q), law, A, A, periods=PERIODS, last_periods=LAST)


# --------------------------------------------------------------------------- the export

@pytest.mark.parametrize("law, why", [("bias-start", "start-up schedule"),
                                       ("bang-bang", "the laws written as C")])
def test_unsupported_laws_are_refused_in_one_line(capsys: pytest.CaptureFixture[str],
                                                  tmp_path: Path, law: str, why: str) -> None:
    with pytest.raises(MagfinError, match="pid, feedforward, linearizing, energy, afo"):
        export_controller(paper_design(), law, A)
    line = cli_error(capsys, "export-controller", "--controller", law, "--out", str(tmp_path))
    assert line.startswith(f"magfin: error: --controller = '{law}'") and "afo" in line
    assert why in line and list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("args, option", [
    (["--sample-rate", "0"], "--sample-rate"),
    (["--amplitude", "0.01"], "--amplitude"),
    (["--param", "rate=5"], "--param"),
    (["--param", "kp"], "--param"),
    (["--rates", "100"], "--rates"),
    (["--velocity-cutoff", "-1"], "--velocity-cutoff"),
])
def test_bad_input_is_one_line_and_status_2(capsys: pytest.CaptureFixture[str], tmp_path: Path,
                                            args: list[str], option: str) -> None:
    line = cli_error(capsys, "export-controller", *args, "--out", str(tmp_path / "fw"))
    assert option in line
    assert not (tmp_path / "fw").exists()


def test_empty_out_is_refused(capsys: pytest.CaptureFixture[str], tmp_path: Path,
                              monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    line = cli_error(capsys, "export-controller", "--out", "")
    assert line.startswith("magfin: error: --out = ''") and "empty" in line
    assert list(tmp_path.iterdir()) == []


def test_tables_meet_their_tolerance_and_memory_is_counted() -> None:
    ex = export_controller(paper_design(), "energy", A)
    assert [t.name for t in ex.tables] == ["kf", "potential"]
    for t in ex.tables:
        assert t.max_error <= 1e-6
    n = sum(t.points for t in ex.tables)
    assert ex.flash_bytes("double") == 2 * 8 * n and ex.flash_bytes("float") == 2 * 4 * n
    # x, x1, x2, v, force and an int: 5 * 8 + 4 -> 48 (padded), 5 * 4 + 4 = 24
    assert (ex.ram_bytes("double"), ex.ram_bytes("float")) == (48, 24)
    pid = export_controller(paper_design(), "pid", A)  # + phase, z
    assert (pid.ram_bytes("double"), pid.ram_bytes("float")) == (64, 32)
    afo = export_controller(paper_design(), "afo", A)  # + phase, omega_h, h: 8 * 8 + 4 -> 72
    assert [t.name for t in afo.tables] == ["kf"]
    assert (afo.ram_bytes("double"), afo.ram_bytes("float")) == (72, 36)
    assert pid.velocity_gain == 1.0
    lp = export_controller(paper_design(), "pid", A, velocity_cutoff=100.0)
    assert lp.velocity_gain == pytest.approx(1 - math.exp(-2 * math.pi * 100.0 * 1e-3))
    assert "low-pass at 100 Hz" in lp.estimator


def test_command_writes_the_module_refuses_to_overwrite_and_reports_memory(
        capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    out = tmp_path / "fw"
    args = ["export-controller", "--controller", "energy", "--sample-rate", "2000", "--out",
            str(out), "--damping-ratio", "0.1", "--json"]
    code, stdout, err = run_cli(capsys, *args)
    assert code == 0, err
    d = json.loads(stdout)
    assert sorted(p.name for p in out.iterdir()) == [SOURCE, HEADER]
    assert d["dt"] == 5e-4 and d["memory"]["assumption"].startswith("8-byte double")
    assert d["flash_bytes"] == d["memory"]["double"]["flash_bytes"] == sum(
        t["flash_bytes"]["double"] for t in d["tables"])
    assert d["memory"]["float"]["ram_bytes"] == 24
    header = (out / HEADER).read_text()
    assert "#define MAGFIN_DT             0.0005 " in header
    assert f"#define MAGFIN_RATE           {d['constants']['RATE']!r}" in header
    line = cli_error(capsys, *args)
    assert "--out" in line and "--force" in line
    code, _, err = run_cli(capsys, *args, "--force")
    assert code == 0, err


# --------------------------------------------------------------------------- as C

@needs_gcc
@pytest.mark.parametrize("law", SUPPORTED)
def test_module_compiles_strictly_in_both_precisions(tmp_path: Path, law: str) -> None:
    ex = export_controller(_design(0.1), law, A)
    for precision in ("double", "float"):
        c = build_controller(ex, tmp_path / precision, precision)
        assert c.state_size == ex.ram_bytes(precision)  # the compiler's sizeof(magfin_state)
    # the flash figure is the tables' bytes as the compiler lays them out
    obj = tmp_path / "float.o"
    subprocess.run([GCC, *[f for f in CFLAGS if f not in ("-shared", "-fPIC")],
                    "-DMAGFIN_FLOAT", "-c", "-o", str(obj), str(tmp_path / "double" / SOURCE)],
                   check=True)
    nm = shutil.which("nm")
    if nm is not None:
        syms = subprocess.run([nm, "-S", str(obj)], capture_output=True, text=True,
                              check=True).stdout
        sizes = [int(m.group(1), 16) for m in
                 re.finditer(r"^\S+ (\S+) \w magfin_tab_\w+$", syms, re.MULTILINE)]
        assert sum(sizes) == ex.flash_bytes("float")


@needs_gcc
@pytest.mark.parametrize("law", SUPPORTED)
def test_the_c_law_is_the_python_law_at_the_estimated_state(tmp_path: Path, law: str) -> None:
    # three samples: the C law's force at the third equals the Python law at the same position
    # and the C estimator's velocities 0, 2 (x1 - x0) / dt, (3 x2 - 4 x1 + x0) / (2 dt), with
    # the law's states (the PID's integral with ki > 0, the oscillator's phase, frequency and
    # amplitude integral) from the Python law's own initial state and derivative, advanced by
    # the explicit Euler step the C code takes; unclipped, to compare the laws themselves
    design = _design(0.1)
    params = {"ki": 40.0} if law in ("pid", "feedforward") else {}
    ex = export_controller(design, law, A, clip_current=False, **params)
    c = build_controller(ex, tmp_path, "double")
    dt, m = ex.dt, design.mass
    xs = [1.6e-3, 1.59e-3, 1.575e-3]
    forces = [c.step(x) for x in xs]
    vs = [0.0, 2 * (xs[1] - xs[0]) / dt, (3 * xs[2] - 4 * xs[1] + xs[0]) / (2 * dt)]
    ref = Reference(ex.amplitude, ex.omega, 0.0, ex.center)
    py, _ = python_law(law, design.model(), ref, **params)
    z = z0 = py.initial_state(xs[0], 0.0)
    for k in range(2):
        z = z + dt * py.state_derivative(k * dt, xs[k], vs[k], z)
    expect = m * float(py.output(2 * dt, xs[2], vs[2], z))
    # the force table's interpolation error, <= 1e-6 of max(|F|, Det(x*) A), for the laws
    # that read F(x); rounding for the others
    tab = (2e-6 * m * float(determinant(design.model(), 0.0)) * A
           if law in ("feedforward", "linearizing") else 1e-9 * m)
    assert forces[2] == pytest.approx(expect, rel=1e-9, abs=tab)
    assert forces[0] == pytest.approx(m * float(py.output(0.0, xs[0], 0.0, z0)), rel=1e-9,
                                      abs=tab)


@needs_gcc
@pytest.mark.parametrize("precision, rel", [("double", 1e-6), ("float", 1e-5)])
def test_current_is_the_force_over_magfins_kf(tmp_path: Path, precision: str, rel: float) -> None:
    design = paper_design()
    ex = export_controller(design, "pid", A)
    c = build_controller(ex, tmp_path, precision)
    kf = design.coil_pair(design.coil).force_per_ampere
    for x in (-6.5e-3, -3e-3, -1e-4, 7e-4, 4e-3, 6.9e-3):
        c.init()
        f = c.step(x)  # the first sample: the PID's kp (x_d - x), x_d = x* +- A
        assert f != 0
        assert c.current() == pytest.approx(f / float(kf(x)), rel=rel)


@needs_gcc
@pytest.mark.parametrize("law, q, precision", CASES)
def test_sampled_loop_holds_A_like_the_continuous_law(tmp_path: Path, record_property: object,
                                                      law: str, q: float,
                                                      precision: str) -> None:
    design = _design(q)
    cont = _continuous(law, q)
    cmp = compare_with_continuous(design, law, A, tmp_path, sample_rate=RATE,
                                  precision=precision, periods=PERIODS, last_periods=LAST,
                                  continuous=cont)
    run = cmp.discrete
    assert run.contact_time is None
    omega = export_controller(design, law, A).omega
    tol = omega / RATE / 2  # the hold's phase lag (module notes): 0.65 %
    figures = {"amplitude_error": run.amplitude_error,
               "continuous_amplitude_error": cont.amplitude_error,
               "amplitude_vs_continuous": cmp.amplitude_difference,
               "max_force": run.max_force, "continuous_max_force": cont.max_force}
    record_property("firmware", figures)  # type: ignore[operator]
    assert abs(cmp.amplitude_difference) <= tol, figures
    spring = design.mass * float(determinant(design.model(), 0.0)) * A
    assert abs(run.max_force - cont.max_force) <= 0.02 * cont.max_force + 1e-3 * spring, figures
    # the coil current the module reports is finite and of the force's sign
    assert np.all(np.isfinite(run.current)) and np.all(run.current * run.force >= 0)


@needs_gcc
@pytest.mark.parametrize("law, precision, rel", [("pid", "double", 1e-12), ("afo", "double", 1e-12),
                                                 ("afo", "float", 1e-6)])
def test_the_c_law_clips_its_force_to_the_coils_current_limit(tmp_path: Path, law: str,
                                                              precision: str, rel: float) -> None:
    # Q = 0.5 asks for ~46 mN; the paper's coil pair (687 turns) gives at most 20 mA x max k_f,
    # ~5 mN, so the clip binds. Checked against magfin's own k_f (CoilPair.force_per_ampere, not
    # the module's table): |F| <= I_max |k_f(x)| up to the table's error (1e-6 of max |k_f|)
    design = _design(0.5)
    ex = export_controller(design, law, A)  # clip_current=True: the default
    assert ex.clip_current
    c = build_controller(ex, tmp_path, precision)
    run = run_discrete(design, c, ex, ex.center + A, periods=2, last_periods=1)
    pair = design.coil_pair(design.coil)
    assert isinstance(pair, CoilPair)
    kf = np.abs(pair.force_per_ampere(run.x))
    limit = design.coil.current_limit
    kf_max = float(np.max(np.abs(pair.force_per_ampere(np.linspace(*ex.x_range, 201)))))
    assert np.all(np.abs(run.force) <= limit * (kf + 1e-6 * kf_max) * (1 + rel))
    assert np.max(np.abs(run.current)) <= limit * (1 + rel)
    assert np.max(np.abs(run.current)) >= limit * (1 - rel)  # it binds
    # the Python law, unclipped, needs more than the coils can give anywhere
    assert _continuous(law, 0.5).max_force > 2 * limit * kf_max


def test_steady_amplitude_reads_turning_points_not_the_window_edge() -> None:
    # a window ending on a rising edge next to a maximum: the samples' max is short of it
    w, period = 2 * math.pi, 1.0
    t = np.linspace(0.0, 3.0 - 0.004, 600)
    x = 2e-3 * np.cos(w * t)
    assert steady_amplitude(t, x, period, 2) == pytest.approx(2e-3, rel=1e-9)
    assert np.ptp(x[t >= t[-1] - 2]) / 2 < 2e-3 * (1 - 1e-6)


# --------------------------------------------------------------------------- the figure

@needs_gcc
def test_plot_of_the_sample_rate_study(capsys: pytest.CaptureFixture[str], tmp_path: Path,
                                       monkeypatch: pytest.MonkeyPatch) -> None:
    import magfin.firmware.firmware_loop as loop

    study = loop.sample_rate_study

    def short(*args: object, **kw: object) -> loop.SampleRateStudy:
        return study(*args, periods=4, last_periods=2, **kw)  # type: ignore[arg-type]

    monkeypatch.setattr(loop, "sample_rate_study", short)  # the command's run, 4 periods
    out = tmp_path / "fw"
    code, stdout, err = run_cli(capsys, "export-controller", "--controller", "pid",
                                "--damping-ratio", "0.5", "--out", str(out), "--plot",
                                "--rates", "500,1000", "--json")
    assert code == 0, err
    d = json.loads(stdout)
    assert sorted(p.name for p in out.iterdir()) == [SOURCE, HEADER, "sample_rates.png",
                                                    "sample_rates.svg"]
    study = d["sample_rate_study"]
    assert [(r["sample_rate"], r["precision"]) for r in study["runs"]] == [
        (500.0, "double"), (500.0, "float"), (1000.0, "double"), (1000.0, "float")]
    for r in study["runs"]:
        assert abs(r["amplitude_vs_continuous"]) <= 2 * math.pi * 2.06 / r["sample_rate"] / 2
    assert (out / "sample_rates.png").stat().st_size > 10_000


def test_sources_are_plain_c99_text(tmp_path: Path) -> None:
    # no compiler needed: the interface is the one the issue asks for
    h, c = write_sources(export_controller(paper_design(), "pid", A), tmp_path)
    text = h.read_text()
    for decl in ("typedef struct magfin_state magfin_state;",
                 "void magfin_init(magfin_state *s);",
                 "magfin_real magfin_step(magfin_state *s, magfin_real x);",
                 "magfin_real magfin_current(const magfin_state *s);",
                 "typedef double magfin_real;", "typedef float magfin_real;"):
        assert decl in text
    assert re.search(r"^#define MAGFIN_DT\s+0\.001\s", text, re.MULTILINE)
    assert re.search(r"^#define MAGFIN_CURRENT_LIMIT\s+0\.02\s", text, re.MULTILINE)
    src = c.read_text()
    assert "malloc" not in src and "#include <math.h>" in src
    assert "s->force = limit;" in src  # the clip (module notes)
    assert "second-order backward difference" in text


# --------------------------------------------------------------------------- the report section

@needs_gcc
def test_report_section_is_the_firmware_loop(tmp_path: Path,
                                             monkeypatch: pytest.MonkeyPatch) -> None:
    from magfin.paper.document import Heading, TableBlock
    from magfin.paper.firmware_section import LAST_PERIODS, PERIODS, firmware_section

    cwd = tmp_path / "cwd"
    cwd.mkdir()
    monkeypatch.chdir(cwd)
    design = _design(0.1)
    blocks, rows, fig = firmware_section(design)
    assert list(cwd.iterdir()) == [] and fig is None  # it writes nothing of its own
    assert isinstance(blocks[0], Heading) and isinstance(blocks[-1], TableBlock)
    # the same numbers from a direct call of the loop (deterministic: equal to the last bit)
    ex = export_controller(design, "pid", A, clip_current=False)
    law = build_controller(ex, tmp_path / "fw", "double")
    run = run_discrete(design, law, ex, ex.center + A, periods=PERIODS, last_periods=LAST_PERIODS)
    cont = continuous_figures(design, "pid", A, ex.center + A, periods=PERIODS,
                              last_periods=LAST_PERIODS)
    assert [r["run"] for r in rows] == ["continuous", "C double", "C float"]
    assert rows[0]["amplitude"] == cont.amplitude and rows[0]["max_force"] == cont.max_force
    assert rows[1]["amplitude"] == run.amplitude and rows[1]["max_force"] == run.max_force
    assert rows[1]["amplitude_vs_continuous"] == run.amplitude / cont.amplitude - 1
    assert rows[1]["max_current"] == float(np.max(np.abs(run.current)))
    assert (rows[1]["flash_bytes"], rows[1]["ram_bytes"]) == (912, 64)
    assert (rows[2]["flash_bytes"], rows[2]["ram_bytes"]) == (456, 32)
    assert abs(rows[2]["amplitude_vs_continuous"]) <= ex.omega * ex.dt / 2


def test_report_section_skips_with_its_reason(monkeypatch: pytest.MonkeyPatch) -> None:
    from magfin.paper.document import Para
    from magfin.paper.firmware_section import firmware_section

    blocks, rows, fig = firmware_section(paper_design(), amplitude=0.01)  # beyond the saddles
    assert rows == [] and fig is None
    assert isinstance(blocks[1], Para) and blocks[1].note
    assert "cannot be tracked" in blocks[1].text and "amplitude" in blocks[1].text
    monkeypatch.delenv("CC", raising=False)
    monkeypatch.setattr(shutil, "which", lambda *a, **k: None)
    blocks, rows, _ = firmware_section(paper_design())
    assert rows == [] and "no C compiler" in blocks[1].text


@needs_gcc
@pytest.mark.parametrize("where", ["paper", "pet_fin_in_water"])
def test_one_step_per_sample_is_solve_ivps_step(tmp_path: Path, where: str) -> None:
    """The held-force interval taken as one plain-float DOP853 step (dop853_scalar) against
    ``solve_ivp`` per interval (one_step=False): the same first step of the same tableau, so
    the samples agree to the rounding of the sums (1e-12 of A, over ~1,000 samples whose
    rounding differences the closed loop carries on but does not amplify at this damping)."""
    from magfin.design.files import load_design

    root = Path(__file__).resolve().parents[1]
    design = (_design(0.1) if where == "paper" else
              load_design(root / "examples" / "fin_in_water.toml"))
    ex = export_controller(design, "pid", A if where == "paper" else 1e-3, clip_current=False)
    law = build_controller(ex, tmp_path, "double")
    fast = run_discrete(design, law, ex, ex.center + ex.amplitude, periods=3, last_periods=1)
    slow = run_discrete(design, law, ex, ex.center + ex.amplitude, periods=3, last_periods=1,
                        one_step=False)
    assert len(fast.t) == len(slow.t) > 100
    np.testing.assert_allclose(fast.x, slow.x, rtol=0, atol=1e-12 * ex.amplitude)
    np.testing.assert_allclose(fast.force, slow.force, rtol=1e-9,
                               atol=1e-12 * float(np.max(np.abs(slow.force))))


def test_a_rejected_period_goes_to_solve_ivp() -> None:
    """Where the one plain-float step is rejected (a period too long for the tolerance), the
    held period is solve_ivp's, the same as with one_step=False: the fallback is reached."""
    from magfin.firmware.held_force import HeldForce
    from magfin.integrate.dop853_scalar import dop853_step
    from magfin.physics.model import scalar_acceleration

    model = _design(0.1).model()
    dt, rtol, atol = 0.05, 1e-12, (1e-15, 1e-13)  # 50 ms: a quarter of a period in one step
    y = np.array([A, 0.0])
    free = scalar_acceleration(model)
    assert dop853_step(lambda x, v: free(x, v) + 0.1, A, 0.0, dt, rtol, *atol)[2] >= 1
    fast = HeldForce(model, dt, rtol, atol)(y, 0.1)
    slow = HeldForce(model, dt, rtol, atol, one_step=False)(y, 0.1)
    np.testing.assert_array_equal(fast, slow)
