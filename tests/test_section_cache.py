"""The report's section cache (magfin.paper.section_cache): a second run of the same design
restores what each step left, file for file; anything else computes again."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Any

import pytest

from conftest import cheap_report
from magfin.cli import main
from magfin.design.files import design_to_toml, paper_design
from magfin.dynamics.equilibria import analyse
from magfin.hardware.winding import Winding
from magfin.paper.run_state import RunState
from magfin.paper.section_cache import SectionCache
from magfin.paper.tables import Assumption


def run_cli(argv: list[str]) -> int:
    with pytest.raises(SystemExit) as exc:
        main(argv)
    code = exc.value.code
    assert isinstance(code, int)
    return code


@pytest.fixture
def cache_on(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    monkeypatch.delenv("MAGFIN_NO_CACHE", raising=False)
    root = tmp_path / "cache"
    monkeypatch.setenv("MAGFIN_CACHE_DIR", str(root))
    return root


def _state(folder: Path) -> RunState:
    d = paper_design()
    m = d.model()
    folder.mkdir()
    return RunState(d, m, analyse(m.replace(gamma=0.0)), folder)


def _step(run: RunState, calls: list[int]) -> None:
    """A step that touches every kind of state: a file, a figure, blocks, a notice, an
    assumption, the turns, and changes an entry in place."""
    calls.append(1)
    run.write("t.csv", "a,b\n1,2\n", "a table")
    (run.folder / "f.png").write_bytes(b"\x89PNG fake")
    run.figures["f"] = None
    run.sections["s"] = []
    run.notices.append("a notice")
    run.assumptions.append(Assumption("x", "1 m", "here"))
    run.turns = {0.1: 640.0}
    run.figure_notes.setdefault("g", "")
    run.figure_notes["g"] += "changed in place"


def test_a_hit_restores_what_the_step_left(tmp_path: Path, cache_on: Path) -> None:
    toml = design_to_toml(paper_design())
    calls: list[int] = []
    first = _state(tmp_path / "one")
    first.figure_notes["g"] = "before: "
    c1 = SectionCache(toml)
    assert c1.run("step", first, lambda: _step(first, calls)) is False
    second = _state(tmp_path / "two")
    second.figure_notes["g"] = "before: "
    c2 = SectionCache(toml)
    assert c2.run("step", second, lambda: _step(second, calls)) is True
    assert calls == [1]  # computed once
    for name in ("files", "figures", "sections", "notices", "assumptions", "turns",
                 "figure_notes"):
        assert getattr(second, name) == getattr(first, name), name
    for f in ("t.csv", "f.png"):
        assert (tmp_path / "two" / f).read_bytes() == (tmp_path / "one" / f).read_bytes()
    assert c2.hits == ["step"] and c1.misses == ["step"]


def test_another_design_or_label_misses(tmp_path: Path, cache_on: Path) -> None:
    calls: list[int] = []
    a = _state(tmp_path / "a")
    SectionCache(design_to_toml(paper_design())).run("step", a, lambda: _step(a, calls))
    b = _state(tmp_path / "b")
    other = design_to_toml(paper_design().replace(mass=0.09))
    assert SectionCache(other).run("step", b, lambda: _step(b, calls)) is False
    c = _state(tmp_path / "c")
    assert SectionCache(design_to_toml(paper_design())).run(
        "other step", c, lambda: _step(c, calls)) is False
    assert len(calls) == 3


def test_off_reads_and_writes_nothing(tmp_path: Path, cache_on: Path) -> None:
    calls: list[int] = []
    for name, enabled in (("a", False), ("b", False)):
        run = _state(tmp_path / name)
        SectionCache(design_to_toml(paper_design()), enabled=enabled).run(
            "step", run, lambda run=run: _step(run, calls))
    assert len(calls) == 2 and not cache_on.exists()


def test_a_damaged_entry_is_a_miss(tmp_path: Path, cache_on: Path) -> None:
    toml = design_to_toml(paper_design())
    calls: list[int] = []
    a = _state(tmp_path / "a")
    SectionCache(toml).run("step", a, lambda: _step(a, calls))
    (entry,) = cache_on.glob("*/*/*.pickle")
    assert SectionCache(toml).has("step")
    entry.write_bytes(entry.read_bytes()[:20])  # truncated
    b = _state(tmp_path / "b")
    # has() is what reproduce decides on (what to give the second process): it must say miss
    # for an entry that cannot be read, not only for one that is not there
    cache = SectionCache(toml)
    assert not cache.has("step")
    assert cache.run("step", b, lambda: _step(b, calls)) is False
    assert len(calls) == 2 and b.turns == {0.1: 640.0}


def test_edited_magfin_misses(tmp_path: Path, cache_on: Path,
                              monkeypatch: pytest.MonkeyPatch) -> None:
    import magfin.paper.section_cache as sc

    toml = design_to_toml(paper_design())
    calls: list[int] = []
    a = _state(tmp_path / "a")
    SectionCache(toml).run("step", a, lambda: _step(a, calls))
    monkeypatch.setattr(sc, "_SOURCE_DIGEST", "another magfin")
    b = _state(tmp_path / "b")
    assert SectionCache(toml).run("step", b, lambda: _step(b, calls)) is False


def _cheap_report(monkeypatch: pytest.MonkeyPatch) -> None:
    # the cheap figure and no heavy section: this is about the cache's plumbing
    cheap_report(monkeypatch)


def _summary(out: Path) -> dict[str, Any]:
    s: dict[str, Any] = json.loads((out / "summary.json").read_text())
    return s


def test_reproduce_twice_is_the_same_report(tmp_path: Path, cache_on: Path,
                                            monkeypatch: pytest.MonkeyPatch) -> None:
    _cheap_report(monkeypatch)
    one, two, three = tmp_path / "one", tmp_path / "two", tmp_path / "three"
    assert run_cli(["reproduce", "--out", str(one)]) == 0
    assert run_cli(["reproduce", "--out", str(two)]) == 0
    s1, s2 = _summary(one), _summary(two)
    assert s1["cache"]["hits"] == [] and s2["cache"]["misses"] == []
    assert s2["cache"]["hits"] == s1["cache"]["misses"]
    names = sorted(p.name for p in one.iterdir())
    assert names == sorted(p.name for p in two.iterdir())
    for n in names:
        if n not in ("summary.json", "report.md", "report.html", ".magfin-manifest.json"):
            assert (one / n).read_bytes() == (two / n).read_bytes(), n
    # --no-cache computes everything and leaves the cache as it was
    entries = sorted(cache_on.rglob("*.pickle"))
    assert run_cli(["reproduce", "--out", str(three), "--no-cache"]) == 0
    assert _summary(three)["cache"]["hits"] == []
    assert sorted(cache_on.rglob("*.pickle")) == entries


def test_reproduce_of_a_changed_design_computes_again(tmp_path: Path, cache_on: Path,
                                                      monkeypatch: pytest.MonkeyPatch) -> None:
    _cheap_report(monkeypatch)
    assert run_cli(["reproduce", "--out", str(tmp_path / "one")]) == 0
    changed = tmp_path / "heavier.toml"
    changed.write_text(design_to_toml(paper_design().replace(mass=0.09)))
    out = tmp_path / "two"
    assert run_cli(["reproduce", "--design", str(changed), "--out", str(out)]) == 0
    assert _summary(out)["cache"]["hits"] == []


def _coil_electrics_changed() -> Any:
    """The paper's design with another wire, driver and supply in the same coil window."""
    d = paper_design()
    coil = dataclasses.replace(d.coil.with_turns(400.0), current_limit=0.05, supply_voltage=12.0,
                               resistivity=1.72e-8)
    return d.replace(coil=coil)


def test_a_step_that_ignores_the_coils_electrics_keeps_its_key() -> None:
    from magfin.paper.report import COIL_ELECTRICS, IGNORES

    one = SectionCache(design_to_toml(paper_design()), ignores=IGNORES)
    two = SectionCache(design_to_toml(_coil_electrics_changed()), ignores=IGNORES)
    for label in IGNORES:
        assert one.key(label) == two.key(label), label
    # the coil sizing reads them, and every step reads the coil's geometry
    assert one.key("closed loop, coils and Fig. 6") != two.key("closed loop, coils and Fig. 6")
    moved = paper_design().replace(coil=dataclasses.replace(paper_design().coil, offset=5e-4))
    three = SectionCache(design_to_toml(moved), ignores=IGNORES)
    assert all(one.key(label) != three.key(label) for label in IGNORES)
    assert set(COIL_ELECTRICS) <= {f"coil.{k}" for k in paper_design().coil.to_dict()}


_READS: set[str] = set()


class _TracedCoil(Winding):
    """A winding that notes which of its electrical values are read (the design's coil in
    :func:`test_the_steps_that_ignore_the_coils_electrics_do_not_read_them`)."""

    def __getattribute__(self, name: str) -> Any:
        if name in _ELECTRICS:
            _READS.add(name)
        return super().__getattribute__(name)


_ELECTRICS = ("turns", "wire_diameter", "resistivity", "current_limit", "supply_voltage",
              "packing_factor")


def test_the_steps_that_ignore_the_coils_electrics_do_not_read_them(tmp_path: Path) -> None:
    """The cache's partial keys (report.IGNORES) are only right if no such step reads what its
    key leaves out: each runs, from scratch and in this process, on the paper's design with a
    coil that notes every read of its electrical values (its geometry may be read: it sets
    where the fin touches, and it stays in every key). A read through a property (the turns
    N, the resistance, the wire's area) reads the field, so it is seen too."""
    from magfin.paper import report
    from magfin.paper.remote_steps import SECTIONS
    from magfin.paper.worker import Worker

    assert {f"coil.{n}" for n in _ELECTRICS} == set(report.COIL_ELECTRICS)
    paper = paper_design()
    design = paper.replace(coil=_TracedCoil(**paper.coil.to_dict()))
    m = design.model()
    run = RunState(design, m, analyse(m.replace(gamma=0.0)), tmp_path / "out")
    run.folder.mkdir()
    worker = Worker(tmp_path / "staging", inline=True)
    worker.sections([s for s in SECTIONS if s.label in report.IGNORES], design)
    steps = dict(report.report_steps(run, worker))
    read: dict[str, set[str]] = {}
    for label in report.IGNORES:
        _READS.clear()
        steps[label]()
        read[label] = set(_READS)
    assert read == {label: set() for label in report.IGNORES}
    # and it would see one: the winding's resistance reads the turns, the wire and copper
    _READS.clear()
    assert design.coil.resistance > 0 and {"turns", "wire_diameter", "resistivity"} <= _READS


_CACHED_RUN = """
import json, sys
sys.path.insert(0, sys.argv[3])
import pytest
mp = pytest.MonkeyPatch()
if sys.argv[2] == "first":
    from conftest import cheap_report
    cheap_report(mp)
else:  # the report-level cuts alone: every section must come from the cache
    from magfin.paper import report
    mp.setattr(report, "FIGURE_SPECS", report.FIGURE_SPECS[:1])
    mp.setattr(report, "start_control", lambda run, worker, **kw: None)
    mp.setattr(report, "dynamics_section", lambda run: None)
from magfin.cli import main
try:
    main(["reproduce", "--out", sys.argv[1]])
except SystemExit as exc:
    code = exc.code
print(json.dumps({"code": code, "matplotlib": "matplotlib" in sys.modules,
                  "scipy": "scipy" in sys.modules}))
"""


def test_a_run_the_cache_serves_whole_imports_neither_matplotlib_nor_scipy(
        tmp_path: Path, cache_on: Path) -> None:
    """The second run of a design, every section from the cache, in a fresh interpreter: it
    imports neither matplotlib nor scipy (half of a cached run's ~1.3 CPU-s at 0.8.1), so the
    figure makers and the coil's Bessel integrals load only where a section is computed."""
    import os
    import subprocess
    import sys

    tests = str(Path(__file__).resolve().parent)
    env = {**os.environ, "MAGFIN_CACHE_DIR": str(cache_on)}
    seen = []
    for run in ("first", "second"):
        out = subprocess.run([sys.executable, "-c", _CACHED_RUN, str(tmp_path / run), run,
                              tests], capture_output=True, text=True, env=env, check=True)
        seen.append(json.loads(out.stdout.strip().splitlines()[-1]))
    assert seen[0] == {"code": 0, "matplotlib": True, "scipy": True}  # it drew its figure
    assert seen[1] == {"code": 0, "matplotlib": False, "scipy": False}
    assert _summary(tmp_path / "second")["cache"]["misses"] == []
