"""The report's second process (magfin.paper.worker): what a call raises there reaches the report
as itself, a worker that dies is an error, not a wait; calls the worker has not started are
computed in the first process; the worker forks only a process without threads."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

from magfin.core.errors import MagfinError
from magfin.paper.worker import Worker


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
           "from magfin.paper import worker as remote_steps\n"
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
    done = subprocess.run([sys.executable, "-c", _FORKED, str(tmp_path)], capture_output=True,
                          text=True, timeout=300, check=True)
    got = json.loads(done.stdout)
    assert got["first"] == ("fork" if sys.platform.startswith("linux") else "spawn")
    assert got["with_thread"] == "spawn"
    assert got["worker_pid"]




_CLI_FORKS = ("import json, sys\n"
              "from magfin.paper import worker\n"
              "seen = []\n"
              "def record():\n"
              "    seen.append(worker.start_method())\n"
              "    raise KeyboardInterrupt  # stop the run as soon as its worker would start\n"
              "worker._new_pool = record\n"
              "from magfin.cli import main\n"
              "code = 0\n"
              "try:\n"
              "    main(['reproduce', '--no-cache', '--out', sys.argv[1]])\n"
              "except SystemExit as exc:\n"
              "    code = exc.code\n"
              "print(json.dumps({'seen': seen, 'code': code}))\n")


def test_the_command_line_forks_its_worker(tmp_path: Path) -> None:
    # when `magfin reproduce` starts its worker no other thread runs (its progress bar is drawn
    # at each step, not by a thread), so on Linux the worker is forked with the modules loaded
    done = subprocess.run([sys.executable, "-c", _CLI_FORKS, str(tmp_path / "out")],
                          capture_output=True, text=True, timeout=300, check=True)
    got = json.loads(done.stdout.strip().splitlines()[-1])
    assert got["seen"] == ["fork" if sys.platform.startswith("linux") else "spawn"]
    assert got["code"] == 130  # interrupted, as the stub does
    assert not (tmp_path / "out").exists()
