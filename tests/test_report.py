"""``magfin reproduce``: the files it writes, the numbers in its tables, and how it refuses.

The paper's numbers are checked against derivations made here from the paper's formulas (not
against magfin's own functions): eq. (Magconstant) for C, eq. (stiffness) for K, the roots of
eq. (fppoly3) by numpy's polynomial root finder for the saddles, eq. (tradeoff) for the frequency.
"""

from __future__ import annotations

import json
import math
import multiprocessing
import os
import re
import signal
import subprocess
import sys
import time
import tomllib
from html.parser import HTMLParser
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from numpy.polynomial import Polynomial

import magfin
from conftest import cheap_report
from magfin.cli import main
from magfin.core.errors import MagfinError
from magfin.design import Beam
from magfin.design.files import load_design, paper_design
from magfin.dynamics.equilibria import analyse
from magfin.paper.comparison import (
    Comparison,
    design_differences,
    is_paper_design,
    printed_digits,
)
from magfin.paper.document import Heading, Para, TableBlock, to_html, to_markdown
from magfin.paper.tables import table1
from magfin.studies.schematic import schematic

MU0 = 4e-7 * math.pi  # the old exact value; differs from CODATA by 1e-10 relative

#: A design whose magnets are given by C directly, 4x the paper's: c/k = 2.1x critical, no center.
NO_CENTER_TOML = """
name = "strong"
mass = 0.0843
[fin]
youngs_modulus = 0.2e9
length = 0.030
width = 0.010
thickness = 0.0005
[[magnets]]
position = -0.010
C = 1.0e-9
[[magnets]]
position = 0.010
C = 1.0e-9
"""

#: The paper's design with stronger magnets (C given): a center, but saddles at +-1.70 mm, inside
#: the 2 mm reference amplitude.
NARROW_TOML = NO_CENTER_TOML.replace("1.0e-9", "4.0e-10").replace("strong", "narrow")


def run_cli(argv: list[str]) -> int:
    with pytest.raises(SystemExit) as exc:
        main(argv)
    code = exc.value.code
    assert isinstance(code, int)
    return code


def rows_by_key(folder: Path, stem: str) -> dict[str, dict[str, Any]]:
    rows = json.loads((folder / f"{stem}.json").read_text())
    return {r["key"]: r for r in rows}


def assert_balanced(html: str) -> None:
    """Every element the report opens it closes, in order (void elements aside)."""
    stack: list[str] = []

    class Tags(HTMLParser):
        def handle_starttag(self, tag: str, attrs: object) -> None:
            if tag not in ("meta", "img"):
                stack.append(tag)

        def handle_endtag(self, tag: str) -> None:
            assert stack and stack.pop() == tag, tag

    Tags().feed(html)
    assert stack == []


@pytest.fixture(scope="module")
def paper_report(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("paper") / "results"
    assert run_cli(["reproduce", "--out", str(out)]) == 0
    return out


def test_paper_report_files(paper_report: Path) -> None:
    summary = json.loads((paper_report / "summary.json").read_text())
    drawn = [n for n, why in summary["figures"].items() if why is None]
    # the paper's design gets every figure, the stability map and forced response, and the
    # figures beyond the paper (both force laws, the controllers, the fin in water, the
    # tolerances)
    assert drawn == ([f"fig{i}" for i in range(1, 7)] + ["stability_map", "forced_response"]
                     + ["dipole_error", "controllers", "fluid", "tolerance"])
    for name in drawn:
        for ext in ("png", "svg"):
            assert (paper_report / f"{name}.{ext}").stat().st_size > 1000
    for f in ("report.md", "report.html", "table1.csv", "table1.json", "key_numbers.json",
              "assumptions.json", "equilibria.json", "design.toml"):
        assert (paper_report / f).is_file(), f
    assert summary["notices"] == []  # the paper's design has a center and a feasible A
    # every value the paper leaves open is listed with where magfin sets it
    listed = " ".join(a["item"] + " " + a["source"]
                      for a in json.loads((paper_report / "assumptions.json").read_text()))
    for topic in ("fixed magnet", "Fig. 2", "Figs. 3 and 4", "Fig. 5", "PID gains",
                  "reference amplitude", "coil geometry", "pid_gains", "DEFAULT_AMPLITUDE",
                  "stability maps", "forced response", "ASSUMED_DAMPING_RATIO"):
        assert topic in listed, topic
    # nothing but the report folder itself was left next to it (no temporary folders)
    assert [p.name for p in paper_report.parent.iterdir()] == ["results"]


def test_docs_list_the_files_a_run_writes(paper_report: Path) -> None:
    """docs/reproduce.md's file table is the one tools/reproduce_files_table.py gives for this
    run (issue 25: the hand-written list had 37 of 54 files); regenerate it with
    ``python tools/reproduce_files_table.py RESULTS/summary.json --write``."""
    import importlib.util

    root = Path(__file__).resolve().parents[1]
    spec = importlib.util.spec_from_file_location("files_table",
                                                  root / "tools" / "reproduce_files_table.py")
    assert spec is not None and spec.loader is not None
    tool = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(tool)
    summary = json.loads((paper_report / "summary.json").read_text())
    written = {p.name for p in paper_report.iterdir()}
    listed = tool.table(summary)
    # every file in the folder is in the table, and nothing else is
    names = set(re.findall(r"^\| `([^`]+)` \|", listed, flags=re.M))
    assert names == written
    assert tool.block((root / "docs" / "reproduce.md").read_text()) == listed


def test_paper_table1_from_physical_parts(paper_report: Path) -> None:
    t = rows_by_key(paper_report, "table1")
    # eq. (Magconstant) by hand: Br = 1.2 T, R = 1.5 mm, l = 3 mm
    C = 3 * MU0 / (2 * math.pi) * (1.2 / MU0) ** 2 * (math.pi * 1.5e-3**2 * 3e-3) ** 2
    K = 0.2e9 * (0.01 * 0.5e-3**3 / 12) * 3 * 0.03 / (0.015**2 * 0.015**2)
    m = 0.0843
    # 1e-9: mu0's CODATA value (used by magfin) differs from 4e-7 pi by 5.5e-10 relative
    assert t["C1"]["magfin"] == pytest.approx(C, rel=1e-9)
    assert t["C2"]["magfin"] == pytest.approx(C, rel=1e-9)
    assert t["c1"]["magfin"] == pytest.approx(C / m, rel=1e-9)
    assert t["K"]["magfin"] == pytest.approx(K, rel=1e-12)
    assert t["k"]["magfin"] == pytest.approx(K / m, rel=1e-12)
    assert t["gamma_Q0.5"]["magfin"] == pytest.approx(2 * 0.5 * math.sqrt(K / m), rel=1e-12)
    # the paper's printed values beside them, and the relative difference between the two
    assert (t["c1"]["paper"], t["k"]["paper"], t["gamma_Q0.5"]["paper"]) == (2.919e-9, 439.3,
                                                                              20.96)
    for r in t.values():
        if r["paper"]:
            assert r["rel_diff"] == pytest.approx((r["magfin"] - r["paper"]) / abs(r["paper"]),
                                                  rel=1e-12)
    # every printed Table 1 value rounds to the paper's print except K (37.037 printed as 37.03)
    assert [k for k, r in t.items() if r["matches_print"] is False] == ["K"]
    printed = {k for k, r in t.items() if r["paper_source"] == "printed"}
    assert printed == {"K", "C1", "C2", "c1", "c2", "k", "gamma_Q0.5"}
    # inputs are never agreements: m, x1, x2, gamma at Q = 0 (issue 9) are inputs, used as given
    for key in ("mass", "x1", "x2", "gamma_Q0", "E", "L"):
        assert t[key]["paper_source"] == "input" and t[key]["matches_print"] is None
        assert t[key]["same_as_input"] is True


def test_paper_key_numbers(paper_report: Path) -> None:
    k = rows_by_key(paper_report, "key_numbers")
    c, kk, x0 = 2.9185943064351716e-09, 439.3480075567857, 0.01
    # nonzero roots of eq. (fppoly3): 8 c x0 (x^2 + x0^2) - k (x^2 - x0^2)^4 = 0 in x^2 = s
    s = Polynomial([-x0**2, 1.0])
    poly = 8 * c * x0 * (s + 2 * x0**2) - kk * s**4
    sq = [r.real for r in poly.roots() if abs(r.imag) < 1e-20 and 0 < r.real < x0**2]
    assert len(sq) == 1
    x_s = math.sqrt(sq[0])
    # 1e-9: the saddle is a simple root, both solvers converge to ~1e-15; c carries mu0's 5e-10
    assert k["saddle_right"]["magfin"] == pytest.approx(x_s, rel=1e-9)
    assert k["saddle_left"]["magfin"] == pytest.approx(-x_s, rel=1e-9)
    f0 = math.sqrt(kk - 8 * c / x0**5) / (2 * math.pi)
    assert k["small_amplitude_frequency"]["magfin"] == pytest.approx(f0, rel=1e-9)
    # the paper prints neither: its value is derived from the printed Table 1 (c = 2.919e-9,
    # k = 439.3, x0 = 1e-2) by eq. (7), and carries no verdict
    assert k["small_amplitude_frequency"]["paper"] == pytest.approx(
        math.sqrt(439.3 - 8 * 2.919e-9 / 1e-10) / (2 * math.pi), rel=1e-12)
    for key in ("saddle_right", "small_amplitude_frequency", "critical_c_over_k"):
        assert k[key]["paper_source"] == "derived" and k[key]["matches_print"] is None
    # printed: the turns interval; the damping ratio about the center for Q = 0.5 is
    # gamma/(2 sqrt(Det)) = sqrt(k)/(2 sqrt(k - 8c/x0^5)) (issue 9: about 0.73)
    assert k["turns_Q0"]["paper_source"] == "printed"
    assert k["effective_damping_Q0.5"]["magfin"] == pytest.approx(
        math.sqrt(kk) / (2 * math.sqrt(kk - 8 * c / x0**5)), rel=1e-9)


def test_paper_backbone_table(paper_report: Path) -> None:
    rows = np.loadtxt(paper_report / "backbone.csv", delimiter=",", comments="#", skiprows=6)
    amp, freq = rows[:, 0], rows[:, 1]
    c, kk, x0 = 2.9185943064351716e-09, 439.3480075567857, 0.01
    # T(A -> 0) = 2 pi / sqrt(Det(0)), Det(0) = k - 8 c/x0^5 (eq. tradeoff)
    assert amp[0] == 0
    assert freq[0] == pytest.approx(math.sqrt(kk - 8 * c / x0**5) / (2 * math.pi), rel=1e-9)
    assert np.all(np.diff(freq) < 0)  # softening: the frequency falls with the amplitude
    # the table reaches towards the saddle, where the period diverges
    saddle = rows_by_key(paper_report, "key_numbers")["saddle_right"]["magfin"]
    assert saddle * 0.999 < amp[-1] < saddle and freq[-1] < 0.5 * freq[0]


def test_paper_turns_from_the_peak_force(paper_report: Path) -> None:
    runs = json.loads((paper_report / "control.json").read_text())
    sizing = {r["damping_ratio"]: r for r in json.loads((paper_report / "solenoid.json")
                                                        .read_text())}
    k = rows_by_key(paper_report, "key_numbers")
    assert sorted(sizing) == [0.0, 0.1, 0.2, 0.5]
    for q, row in sizing.items():
        peak = max((r for r in runs if r["damping_ratio"] == q),
                   key=lambda r: r["max_control_force"])
        # the paper's F_m = (3/2)(Br R^2 l)(N I A) G(x_m) solved for N, by hand: fin magnet
        # Br = 1.2 T, R = 1.5 mm, l = 3 mm; I = 20 mA; coil radius 5 mm; x0 = 10 mm
        x, x0 = peak["x_at_max_force"], 0.01
        G = ((x + x0) ** 4 + (x - x0) ** 4) / (x**2 - x0**2) ** 4
        n = peak["max_control_force"] / (1.5 * 1.2 * 1.5e-3**2 * 3e-3 * 0.02 * math.pi
                                         * 5e-3**2 * G)
        # 1e-12: the same closed form evaluated in a different order
        assert row["turns_paper_dipole"] == pytest.approx(n, rel=1e-12)
        assert row["turns_safe"] >= row["turns_peak"] * (1 - 1e-12)
        assert k[f"turns_Q{q:g}"]["magfin"] == row["turns_paper_dipole"]
    assert k["turns_Q0.2"]["paper"] == [600.0, 1000.0]
    # the paper gives no N for Q = 0.5 ("too many turns"): no difference is claimed
    assert k["turns_Q0.5"]["paper"] is None and k["turns_Q0.5"]["rel_diff"] is None


def test_fig1_is_drawn_from_the_design(paper_report: Path) -> None:
    # the SVG keeps its text: the dimensions printed are the paper design's (L = 30 mm, y = L/2,
    # magnets at +-10 mm, K from eq. (stiffness) = 37.04 N/m, saddles at +-3.48 mm)
    svg = (paper_report / "fig1.svg").read_text()
    for label in ("L = 30 mm", "y = 15 mm", "x1 = -10 mm", "x2 = +10 mm", "K = 37.04 N/m",
                  "+3.48 mm", "-3.48 mm"):
        assert label in svg, label


def test_html_is_self_contained(paper_report: Path) -> None:
    html = (paper_report / "report.html").read_text()
    summary = json.loads((paper_report / "summary.json").read_text())
    drawn = [n for n, why in summary["figures"].items() if why is None]
    images = re.findall(r'<img alt="(\w+)" src="data:image/png;base64,', html)
    # the paper's figures in their order, then the stability map and the forced response
    assert images == drawn
    assert not re.search(r'src="(?!data:)', html)  # nothing loaded from elsewhere
    assert_balanced(html)
    md = (paper_report / "report.md").read_text()
    assert md.count("![") == len(drawn)
    assert "Assumptions" in md and "mean winding radius 5 mm" in md


def test_no_center_design_still_reports(tmp_path: Path,
                                       capsys: pytest.CaptureFixture[str]) -> None:
    design = tmp_path / "strong.toml"
    design.write_text(NO_CENTER_TOML)
    out = tmp_path / "out"
    assert run_cli(["reproduce", "--design", str(design), "--out", str(out)]) == 0
    # progress on stderr (one line per step when it is not a terminal), the summary on stdout
    printed = capsys.readouterr()
    assert "[1/" in printed.err and "] report" in printed.err
    assert str(out / "report.html") in printed.out
    summary = json.loads((out / "summary.json").read_text())
    assert any("no center" in n for n in summary["notices"])
    for name in ("fig3", "fig4", "fig5", "fig6", "forced_response"):
        assert "has none" in summary["figures"][name]
        assert not (out / f"{name}.png").exists()
    assert summary["figures"]["fig1"] is None
    # the stability map still applies: it shows where the design would have a center
    assert summary["figures"]["stability_map"] is None
    margins = json.loads((out / "stability_map.json").read_text())["margins"]
    assert margins["has_center"] is False
    k = rows_by_key(out, "key_numbers")
    assert k["saddle_left"]["magfin"] is None and k["small_amplitude_frequency"]["magfin"] is None
    # c/k = (1e-9/0.0843)/k against x0^5/8
    ratio = 1e-9 / 37.03703703703704 / (0.01**5 / 8)
    assert k["c_over_k"]["magfin"] / k["critical_c_over_k"]["magfin"] == pytest.approx(ratio,
                                                                                       rel=1e-12)
    assert "This design has no center" in (out / "report.md").read_text()


def test_amplitude_beyond_the_saddles(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from magfin.paper import report

    # Figs. 2 and 5 and the stability map and forced response do not depend on the amplitude:
    # leave them out to keep the test short
    monkeypatch.setattr(report, "FIGURE_SPECS", tuple(s for s in report.FIGURE_SPECS
                                                      if s.name not in ("fig2", "fig5")))
    monkeypatch.setattr(report, "dynamics_section", lambda run: None)
    design = tmp_path / "narrow.toml"
    design.write_text(NARROW_TOML)
    out = tmp_path / "out"
    assert run_cli(["reproduce", "--design", str(design), "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert any("lies beyond" in n for n in summary["notices"])
    assert "lies beyond" in summary["figures"]["fig6"]
    assert summary["figures"]["fig1"] is None
    # Figs. 3 and 4 adapt: 0.3, 0.6, 0.9 of the largest release clear of the magnets, here the
    # separatrix distance 1.702 mm (times the 0.999 the search starts from): 0.9 x 1.70 = 1.53
    for name in ("fig3", "fig4"):
        assert summary["figures"][name] is None and (out / f"{name}.png").is_file()
        note = next(n for n in summary["notices"] if n.startswith(f"Fig. {name[3:]} is drawn"))
        assert "1.53 mm" in note
    assert not (out / "control.json").exists() and not (out / "fig6.png").exists()
    k = rows_by_key(out, "key_numbers")
    assert 0 < k["saddle_right"]["magfin"] < 2e-3


def test_refuses_to_overwrite(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                              monkeypatch: pytest.MonkeyPatch) -> None:
    out = tmp_path / "results"
    out.mkdir()
    (out / "keep.txt").write_text("mine")
    capsys.readouterr()
    assert run_cli(["reproduce", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--force" in err
    # --force does not delete a folder that is not a magfin report
    assert run_cli(["reproduce", "--out", str(out), "--force"]) == 2
    assert "other files" in capsys.readouterr().err
    assert (out / "keep.txt").read_text() == "mine"
    # nor a file of that name
    assert run_cli(["reproduce", "--out", str(out / "keep.txt"), "--force"]) == 2
    assert "is a regular file" in capsys.readouterr().err
    assert sorted(p.name for p in out.iterdir()) == ["keep.txt"]


def test_force_replaces_an_earlier_report(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:

    # only the cheap figure and no closed loop: this test is about the folder handling
    cheap_report(monkeypatch)
    out = tmp_path / "results"
    assert run_cli(["reproduce", "--out", str(out)]) == 0
    (out / "mine.txt").write_text("from before")
    assert run_cli(["reproduce", "--out", str(out), "--force"]) == 0
    # only the files the old report's manifest lists are replaced: the user's own file is
    # carried into the new report, never deleted (issue 18)
    assert (out / "mine.txt").read_text() == "from before" and (out / "report.html").is_file()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results"]


def test_interrupted_run_leaves_nothing(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from magfin.paper import figures, report, report_figures

    def interrupted(*args: object) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(report_figures, "DRAW", {**figures.DRAW, "fig2": interrupted})
    monkeypatch.setattr(report, "FIGURE_SPECS", report.FIGURE_SPECS[:2])
    assert run_cli(["reproduce", "--out", str(tmp_path / "results")]) == 130
    assert list(tmp_path.iterdir()) == []
    # the closed-loop worker, busy when the interrupt came, was stopped too
    assert multiprocessing.active_children() == []


def test_sigterm_leaves_nothing(tmp_path: Path) -> None:
    out = tmp_path / "results"
    # --no-cache: a cached report takes about a second, over before the signal is sent
    proc = subprocess.Popen([sys.executable, "-m", "magfin", "reproduce", "--out", str(out),
                             "--no-cache"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            env={**os.environ, "PYTHONPATH": str(Path(magfin.__file__).parents[1])})
    # wait until the run is under way (its temporary folder exists), then stop it
    deadline = time.monotonic() + 30
    while not any(tmp_path.iterdir()) and time.monotonic() < deadline:
        time.sleep(0.05)
    time.sleep(0.5)
    proc.send_signal(signal.SIGTERM)
    # the signal is acted on between Python steps: a long compiled call (a numba compile on a
    # fresh cache, a solver's step on a loaded machine) delays it, so the bound is generous;
    # what is tested is that nothing is left, not how fast
    _, err = proc.communicate(timeout=180)
    assert proc.returncode == 130, err
    assert list(tmp_path.iterdir()) == []


def test_kill9_leaves_no_worker_and_the_next_run_cleans_up(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    psutil = pytest.importorskip("psutil")

    out = tmp_path / "results"
    proc = subprocess.Popen([sys.executable, "-m", "magfin", "reproduce", "--out", str(out)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            env={**os.environ, "PYTHONPATH": str(Path(magfin.__file__).parents[1])})
    # wait for the closed-loop worker (a spawned child), then kill the parent outright
    parent = psutil.Process(proc.pid)
    deadline = time.monotonic() + 60
    kids: list[object] = []
    while not kids and time.monotonic() < deadline and proc.poll() is None:
        kids = [k for k in parent.children(recursive=True) if "python" in k.name().lower()]
        time.sleep(0.05)
    assert kids, "the run started no worker"
    time.sleep(2.0)  # kill it mid-work, after the worker has started (and once more, early)
    kids = [k for k in parent.children(recursive=True)]
    proc.kill()
    proc.wait(timeout=10)
    # the worker dies with its parent (PR_SET_PDEATHSIG), within moments
    _, alive = psutil.wait_procs(kids, timeout=10)
    assert not alive
    assert not out.exists()  # the killed run never moved a half-written report into place
    # the next run into the same folder removes the killed run's partial folder
    cheap_report(monkeypatch)
    assert run_cli(["reproduce", "--out", str(out)]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results"]


@pytest.mark.parametrize("content", [None, "mass = -1\n", "[[magnets\n", "colour = 3\n"])
def test_bad_design_exit_2_and_no_folder(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                         content: str | None) -> None:
    design = tmp_path / "bad.toml"
    if content is not None:
        design.write_text(content)
    out = tmp_path / "sub" / "results"
    capsys.readouterr()
    assert run_cli(["reproduce", "--design", str(design), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("magfin: error:")
    assert not (tmp_path / "sub").exists()


def test_comparison_interval_and_print() -> None:
    inside = Comparison("n", "N", "1", 800.0, (600.0, 1000.0))
    above = Comparison("n", "N", "1", 1100.0, (600.0, 1000.0))
    assert inside.rel_diff == 0 and inside.matches_print is True
    assert above.rel_diff == pytest.approx(0.1, rel=1e-12) and above.matches_print is False
    # the digits come from the print: 2.460e-10 claims 4 (2.4604 -> 2.460, 2.4606 -> 2.461)
    assert Comparison("C", "C", "N m^4", 2.4604e-10, 2.460e-10, "2.460e-10").matches_print
    assert not Comparison("C", "C", "N m^4", 2.4606e-10, 2.460e-10, "2.460e-10").matches_print
    # 37.037 rounds to 37.04, not to the printed 37.03
    assert Comparison("K", "K", "N/m", 37.037, 37.03, "37.03").matches_print is False
    assert Comparison("g", "g", "1", 0.0, 0.0).rel_diff == 0
    assert Comparison("g", "g", "1", 1.0, None).rel_diff is None


@pytest.mark.parametrize(("text", "digits"), [("2.460e-10", 4), ("84.3", 3), ("-3.48", 3),
                                              ("+10", 2), ("0.2e9", 1), ("1e-2", 1),
                                              ("20.96", 4), ("0", 1), ("0.050", 2)])
def test_printed_digits(text: str, digits: int) -> None:
    assert printed_digits(text) == digits


def test_printed_digits_refuses_text() -> None:
    with pytest.raises(MagfinError, match="paper_text"):
        printed_digits("[600, 1000]")


@pytest.mark.parametrize("x2", [0.0115, 0.012, 0.0100001])
def test_inputs_compare_exactly(x2: float) -> None:
    # x0 is printed with one digit (1e-2), so rounding would call 11.5 and 12 mm "10 mm":
    # an input is the paper's only when it is the same number
    row = Comparison("x2", "x2", "m", x2, 0.01, "+10", "input", scale=1e3, display_unit="mm")
    assert row.same_as_input is False and row.verdict == "other input"
    assert row.matches_print is None
    assert Comparison("x2", "x2", "m", 0.01, 0.01, "+10", "input").verdict == "same input"


def test_which_design_is_the_papers() -> None:
    paper = paper_design()
    assert is_paper_design(paper) and is_paper_design(paper_design(0.5))
    assert is_paper_design(paper.replace(name="mine", damping_ratio=None, gamma=3.0))
    # stating the default contact distance (3 mm) changes nothing physical
    assert is_paper_design(paper.replace(contact_distance=paper.contact))
    lopsided = paper.override(x2=0.012)
    assert not is_paper_design(lopsided)
    assert design_differences(lopsided) == ("magnets #2.position = 0.012 m (paper's design: "
                                            "0.01 m)",)
    assert not is_paper_design(paper.replace(bias=1e-10))
    # a design report has no verdicts, and the paper's design's value beside each row
    rows = {r.key: r for r in table1(lopsided, lopsided.model())}
    assert all(r.verdict == "" for r in rows.values())
    assert rows["x2"].reproduction is False


def test_design_report_for_another_design(tmp_path: Path,
                                          monkeypatch: pytest.MonkeyPatch) -> None:

    cheap_report(monkeypatch)
    design = tmp_path / "lopsided.toml"
    paper_toml = Path(magfin.__file__).parent / "data" / "paper.toml"
    text = paper_toml.read_text().replace('name = "paper"', 'name = "lopsided"')
    i = text.rindex("position = 0.010")
    design.write_text(text[:i] + "position = 0.012" + text[i + len("position = 0.010"):])
    out = tmp_path / "out"
    assert run_cli(["reproduce", "--design", str(design), "--out", str(out)]) == 0
    md = (out / "report.md").read_text()
    assert md.startswith("# magfin design report: lopsided")
    assert "not the paper's design" in md and "magnets #2.position = 0.012 m" in md
    # no verdicts: a deliberate change is not a disagreement
    assert not re.search(r"\| (agrees|differs|same input|other input) \|", md)
    assert "results the paper prints" not in md
    t = rows_by_key(out, "table1")
    assert t["x2"]["magfin"] == 0.012 and t["x2"]["paper_design"] == 0.01
    assert all(r["matches_print"] is None and r["same_as_input"] is None for r in t.values())
    # the saddle on the weaker (farther) magnet's side moves out; the paper's design's beside it
    k = rows_by_key(out, "key_numbers")
    assert k["saddle_right"]["magfin"] > k["saddle_right"]["paper_design"] > 0
    assert (out / "fig1.json").is_file()


def test_name_is_escaped_where_written(tmp_path: Path,
                                      monkeypatch: pytest.MonkeyPatch) -> None:
    from magfin.paper import report

    cheap_report(monkeypatch)
    name = 'evil" \\ \nmass = 1.0\n[x]\n<script>alert(1)</script>\t'
    design = paper_design().replace(name=name)
    out = tmp_path / "out"
    report.reproduce(design, out)
    loaded = tomllib.loads((out / "design.toml").read_text())
    # the name round-trips and injected no keys (mass stays the paper's, no table [x])
    assert loaded["name"] == name and loaded["mass"] == 0.0843 and "x" not in loaded
    assert load_design(out / "design.toml") == design.replace(damping_ratio=0.0)
    md = (out / "report.md").read_text()
    assert "<script>" not in md and "&lt;script&gt;" in md
    html_text = (out / "report.html").read_text()
    assert "<script>" not in html_text and "&lt;script&gt;" in html_text
    assert_balanced(html_text)


def test_schematic_follows_the_design() -> None:
    d = paper_design()
    g = schematic(d, analyse(d.model()))
    assert (g.length, g.magnet_position, g.beam_to_scale) == (0.03, 0.015, True)
    assert [m.x for m in g.magnets] == [-0.01, 0.01] and all(m.to_scale for m in g.magnets)
    assert g.saddles[1] == pytest.approx(-g.saddles[0], rel=1e-12)
    stiff = d.replace(fin=Beam(stiffness=40.0)).override(x1=-0.012, x2=0.008)
    g2 = schematic(stiff, analyse(stiff.model()))
    assert [m.x for m in g2.magnets] == [-0.012, 0.008]
    assert not g2.beam_to_scale and g2.stiffness == 40.0


def test_markdown_and_html_escape_cells(tmp_path: Path) -> None:
    blocks = [Heading("T", 1), Para("a < b"), TableBlock(("x|y", "v"), (("<i>", "1.5"),))]
    md = to_markdown(blocks)
    assert "| x\\|y | v |" in md
    html = to_html(blocks, tmp_path, "t")
    assert "&lt;i&gt;" in html and "<i>" not in html and "a &lt; b" in html
    assert '<td class="num">1.5</td>' in html


def test_numbers_in_json_are_strict(paper_report: Path) -> None:
    def refuse(constant: str) -> None:
        pytest.fail(f"non-finite {constant} in a JSON table")

    for f in paper_report.glob("*.json"):
        json.loads(f.read_text(), parse_constant=refuse)
    assert np.isfinite(rows_by_key(paper_report, "table1")["k"]["magfin"])


def test_a_swallowed_sigterm_ends_the_run_at_the_next_step(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # SIGTERM is noted by its handler and acted on at the next step's progress event (an
    # exception raised in the handler could land where Python ignores exceptions, an import
    # lock's callback, and the run went on to the end): nothing is written
    from magfin.core.progress import ProgressEvent
    from magfin.paper import report

    steps: list[str] = []

    def fake(design: Any, out: Path, *, force: bool = False, progress: Any = None,
             cache: bool = True) -> Any:
        progress(ProgressEvent(0, 3, "first"))
        steps.append("first")
        try:
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(0.5)  # the handler runs here (an interruption it raised is swallowed)
        except KeyboardInterrupt:
            pass
        progress(ProgressEvent(1, 3, "second"))
        steps.append("second")
        out.mkdir()
        return None

    monkeypatch.setattr(report, "reproduce", fake)
    out = tmp_path / "results"
    assert run_cli(["reproduce", "--out", str(out)]) == 130
    assert steps == ["first"] and not out.exists()
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL  # the handler is put back


def test_a_pool_worker_leaves_its_parents_signal_handlers() -> None:
    # a forked worker inherited the parent's SIGTERM handler (raise KeyboardInterrupt): the
    # pool's terminate then raised in the middle of a task instead of ending the process
    code = ("import signal\n"
            "signal.signal(signal.SIGTERM, lambda s, f: None)\n"
            "from magfin.core.workers import die_with_parent\n"
            "die_with_parent()\n"
            "print(signal.getsignal(signal.SIGTERM) is signal.SIG_DFL,"
            " signal.getsignal(signal.SIGINT) is signal.SIG_IGN)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.split() == ["True", "True"]


def test_a_forked_child_ends_on_sigterm_before_it_sets_its_handlers(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # a worker forked while the command's SIGTERM handler is installed inherits it; until the
    # pool's initializer replaces it, a SIGTERM (the pool's terminate) must end the child, not
    # be noted for a run the child does not have (the parent then waited for it for ever)
    from magfin.paper import report

    statuses: list[int] = []

    def fake(design: Any, out: Path, *, force: bool = False, progress: Any = None,
             cache: bool = True) -> Any:
        pid = os.fork()
        if pid == 0:  # the child: sleeps in Python, its handler the inherited one
            try:
                time.sleep(30)
            finally:
                os._exit(0)
        time.sleep(0.3)
        os.kill(pid, signal.SIGTERM)
        _, status = os.waitpid(pid, 0)
        statuses.append(status)
        raise KeyboardInterrupt  # end the command here (nothing to report)

    monkeypatch.setattr(report, "reproduce", fake)
    assert run_cli(["reproduce", "--out", str(tmp_path / "results")]) == 130
    assert len(statuses) == 1 and os.WIFSIGNALED(statuses[0])
    assert os.WTERMSIG(statuses[0]) == signal.SIGTERM
