"""Shared fixtures (the paper's design and model) and the CLI runner the tests share."""

from __future__ import annotations

import os
from collections.abc import Iterator
from pathlib import Path

import pytest
from hypothesis import settings

from magfin.cli import main
from magfin.design import Design
from magfin.design.files import paper_design
from magfin.physics.model import Model


def run_cli(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    """Run ``magfin ARGS`` in-process: (exit status, stdout, stderr)."""
    with pytest.raises(SystemExit) as info:
        main(list(args))
    out, err = capsys.readouterr()
    return int(info.value.code or 0), out, err


def cli_error(capsys: pytest.CaptureFixture[str], *args: str) -> str:
    """Run ``magfin ARGS``, require exit status 2 and one line on stderr, and return that line."""
    code, _, err = run_cli(capsys, *args)
    assert code == 2
    err = err.strip()
    assert len(err.splitlines()) == 1
    return err


# Property tests draw the same examples every default run (a CI run is then red or green for
# the code, not for the draw); the soak (MAGFIN_SLOW=1) draws new ones each time. A draw that
# once found a bug stays as an @example beside its test.
settings.register_profile("magfin", derandomize=os.environ.get("MAGFIN_SLOW") != "1")
settings.load_profile("magfin")

#: The test files that take longest (seconds of one worker, measured 2026-12-21 with
#: ``--durations=0``), run first: pytest-xdist's ``--dist loadfile`` hands files out in
#: collection order, and a long file handed out last keeps one core busy while the other idles.
HEAVY_FIRST = ("test_tolerance_magpylib.py", "test_report.py", "test_tolerance_builds.py",
               "test_tolerance.py", "test_section_cache.py", "test_coil_for_driver.py",
               "test_modal_dynamics.py", "test_driven.py", "test_explore.py")


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Put the files of :data:`HEAVY_FIRST` first, in that order (a stable sort: the tests
    within a file, and all other files, keep their order)."""
    rank = {name: i for i, name in enumerate(HEAVY_FIRST)}
    items.sort(key=lambda item: rank.get(item.path.name, len(rank)))


@pytest.fixture(autouse=True, scope="session")
def no_section_cache() -> Iterator[None]:
    """No test reuses another's report sections (a test that patches a step would leave a
    wrong entry for the next), and none writes into the user's ~/.cache: the cache is off
    unless a test turns it on (tests/test_section_cache.py). Subprocesses inherit it."""
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("MAGFIN_NO_CACHE", "1")
        yield


@pytest.fixture(scope="session")
def paper() -> Design:
    return paper_design()


@pytest.fixture(scope="session")
def model(paper: Design) -> Model:
    return paper.model()


def cheap_report(monkeypatch: pytest.MonkeyPatch, figures: int = 1) -> None:
    """``reproduce`` cut to its first ``figures`` figures and no heavy section (no closed loop,
    stability map, water, tolerances or firmware): for tests of the report's plumbing."""
    from magfin.paper import report

    def empty(design: object) -> tuple[list[object], list[object], None]:
        return [], [], None

    from magfin.paper import extensions, firmware_section, tolerance_section

    monkeypatch.setattr(report, "FIGURE_SPECS", report.FIGURE_SPECS[:figures])
    monkeypatch.setattr(report, "start_control", lambda run, worker, **kw: None)
    monkeypatch.setattr(report, "dynamics_section", lambda run: None)
    # the sections of the design alone run in this process, so that they can be replaced
    monkeypatch.setattr(report, "WORKER_INLINE", True)
    monkeypatch.setattr(extensions, "fluid_section", empty)
    monkeypatch.setattr(extensions, "controllers_section", empty)
    monkeypatch.setattr(tolerance_section, "tolerance_section", empty)
    monkeypatch.setattr(firmware_section, "firmware_section", empty)


@pytest.fixture(scope="session")
def aot_folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A folder holding a module of the current stamp (:mod:`magfin.integrate.aot`): the
    install's (``make``'s set-up step builds it), else one built here (a few seconds of gcc,
    once a session)."""
    from magfin.integrate import aot

    if aot.module_path().is_file():
        return aot.FOLDER
    folder = tmp_path_factory.mktemp("aot")
    aot.build(folder)
    return folder


@pytest.fixture()
def on_module(aot_folder: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """That module loaded: the runs that can take the compiled path take it."""
    from magfin.integrate import aot

    monkeypatch.setattr(aot, "FOLDER", aot_folder)
    assert aot.closed_loop_kernel() is not None
