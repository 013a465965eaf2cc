"""The report's second process (magfin.paper.remote_steps): what a step raises there reaches the
report as itself, and a worker that dies is an error, not a report that waits forever."""

from __future__ import annotations

import json
import math
import os
import pickle
from pathlib import Path

import pytest

from magfin.core.errors import MagfinError
from magfin.dynamics.simulate import IntegrationError
from magfin.paper.remote_steps import Worker
from magfin.studies.tolerance_banks import BankError


@pytest.mark.parametrize("error", [MagfinError("mass", -1.0, "a mass > 0 (kg)"),
                                   BankError("--spread", ["magnets.radius"], "narrower"),
                                   IntegrationError(1.0, 2.0, "stiff")])
def test_errors_pickle_as_themselves(error: MagfinError) -> None:
    # a worker's exception crosses to its parent by pickle: the default pickles the message
    # alone, which MagfinError's three-argument __init__ cannot take (the parent's result
    # thread died and the report waited for ever)
    back = pickle.loads(pickle.dumps(error))
    assert type(back) is type(error) and str(back) == str(error)
    assert (back.parameter, back.value, back.allowed) == (error.parameter, error.value,
                                                          error.allowed)


def test_a_long_value_is_one_readable_line() -> None:
    text = str(MagfinError("x", [1e-3 * k for k in range(4001)], "positions inside [-1, 1] m"))
    assert "(4001 values)" in text and len(text) < 200


def test_a_step_that_raises_in_the_worker_raises_here(tmp_path: Path) -> None:
    worker = Worker(tmp_path)
    try:
        worker.call("refused", "magfin.core.errors:check_finite", "mass", math.nan)
        with pytest.raises(MagfinError) as err:
            worker.get("refused")
        assert err.value.parameter == "mass"
    finally:
        worker.close()


def test_a_worker_that_dies_is_an_error_not_a_wait(tmp_path: Path) -> None:
    worker = Worker(tmp_path)
    try:
        worker.call("killed", "os:_exit", 3)
        with pytest.raises(MagfinError) as err:
            worker.get("killed")
        assert err.value.parameter == "reproduce" and "second process" in str(err.value)
    finally:
        worker.terminate()


def test_calls_the_worker_has_not_started_are_computed_here(tmp_path: Path) -> None:
    # the worker takes one call at a time; while it is busy with a long one, the first process
    # computes the calls queued behind it instead of waiting (the last first), and a call
    # asked for before the worker reached it is computed here at once
    worker = Worker(tmp_path)
    try:
        worker.call("slow", "time:sleep", 1.0)
        for label in ("a", "b", "asked"):
            worker.call(label, "os:getpid")
        asked = worker.get("asked")  # queued: taken back and computed here, now
        assert asked is not None and asked.here and asked.value == os.getpid()
        slow = worker.get("slow")  # meanwhile "b" then "a" are computed here, then it waits
        assert slow is not None and not slow.here and slow.value is None
        assert slow.wall >= 1.0
        for label in ("a", "b"):
            got = worker.get(label)
            assert got is not None and got.here and got.value == os.getpid()
        assert worker.in_worker("slow") and not worker.in_worker("a")
    finally:
        worker.close()


def test_a_call_taken_back_raises_when_its_result_is_asked_for(tmp_path: Path) -> None:
    # computed here while waiting for another step: its error belongs to its own step
    worker = Worker(tmp_path)
    try:
        worker.call("slow", "time:sleep", 1.0)
        worker.call("refused", "magfin.core.errors:check_finite", "mass", math.nan)
        worker.call("fine", "os:getpid")
        assert worker.get("slow") is not None  # "fine" and "refused" ran here meanwhile
        fine = worker.get("fine")
        assert fine is not None and fine.here
        with pytest.raises(MagfinError) as err:
            worker.get("refused")
        assert err.value.parameter == "mass"
    finally:
        worker.close()


_FORKED = ("import json, os, sys, threading\n"
           "from pathlib import Path\n"
           "from magfin.paper import remote_steps\n"
           "first = remote_steps.start_method()\n"
           "worker = remote_steps.Worker(Path(sys.argv[1]))\n"
           "worker.call('slow', 'time:sleep', 0.5)\n"
           "worker.call('pid', 'os:getpid')\n"
           "slow = worker.get('slow')\n"
           "worker.close()\n"
           "stop = threading.Event()\n"
           "thread = threading.Thread(target=stop.wait)\n"
           "thread.start()\n"
           "with_thread = remote_steps.start_method()\n"
           "stop.set()\n"
           "thread.join()\n"
           "print(json.dumps({'first': first, 'with_thread': with_thread,\n"
           "                  'worker_pid': slow.value is None and not slow.here}))\n")


def test_the_worker_forks_only_a_process_without_threads(tmp_path: Path) -> None:
    # a fresh process (one thread) on Linux forks its worker, which runs the calls; a process
    # with a second thread would copy it in an unknown state: it spawns a clean interpreter
    import subprocess
    import sys

    done = subprocess.run([sys.executable, "-c", _FORKED, str(tmp_path)], capture_output=True,
                          text=True, timeout=300, check=True)
    got = json.loads(done.stdout)
    assert got["first"] == ("fork" if sys.platform.startswith("linux") else "spawn")
    assert got["with_thread"] == "spawn"
    assert got["worker_pid"]


def test_a_section_the_design_refuses_is_a_note(tmp_path: Path,
                                                monkeypatch: pytest.MonkeyPatch) -> None:
    # e.g. a coil moved so far in that the orbit runs into its winding: the fin in water says
    # so in the report, where before the whole report failed
    from magfin.design.files import paper_design
    from magfin.paper import extensions
    from magfin.paper.document import Heading, Para
    from magfin.paper.remote_steps import SECTIONS, section_files

    def refuses(design: object) -> object:
        raise MagfinError("x", 3e-3, "positions inside the fit's interval [-1.8, 1.8] mm")

    monkeypatch.setattr(extensions, "fluid_section", refuses)
    (spec,) = [s for s in SECTIONS if s.key == "fluid"]
    blocks, rows, files = section_files(spec, paper_design(), str(tmp_path)).value
    assert rows == [] and files == []
    assert isinstance(blocks[0], Heading) and blocks[0].text == spec.heading
    assert isinstance(blocks[1], Para)
    assert "Not computed for this design: x = 0.003" in blocks[1].text
