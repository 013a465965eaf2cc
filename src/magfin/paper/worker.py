"""The report's second process: a worker that computes the calls it is given while the first
process draws the paper's figures (:mod:`magfin.paper.remote_steps` has the calls).

The worker takes its calls one at a time from the front of a queue; the first process, once
its own steps are done and a result it needs is still being computed, takes calls from the back
of that queue and computes them itself instead of waiting. So the two processes stay busy to the
end whatever the sections cost on a given design or a given machine's load, and neither waits
while work is left.

On Linux the worker is forked from a process without threads, so that it begins with the
report's modules loaded (:func:`start_method`); elsewhere it is a spawned interpreter.
"""

from __future__ import annotations

import importlib
import multiprocessing
import multiprocessing.pool
import os
import sys
import threading
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from multiprocessing.pool import AsyncResult, Pool
from pathlib import Path
from typing import Any

from magfin.core.errors import MagfinError
from magfin.core.workers import die_with_parent
from magfin.design import Design
from magfin.paper.remote_steps import RemoteSection, Timed, section_files, timed_call


def start_method() -> str:
    """How the worker process starts: ``"fork"`` on Linux while this process runs no thread
    but the main one (the worker then begins with every module this one imported, instead of
    importing numpy, scipy and matplotlib again: ~1 CPU-s), else ``"spawn"`` (a clean
    interpreter: macOS and Windows, where forking is unsafe or missing, or a process with
    threads, which a fork would copy in an unknown state).

    Returns
    -------
    str
    """
    if sys.platform.startswith("linux") and threading.active_count() == 1:
        return "fork"
    return "spawn"


def _new_pool() -> Pool:
    method = start_method()
    if method == "fork":  # loaded once, here, for both processes
        for name in SHARED_MODULES:
            importlib.import_module(name)
    return multiprocessing.get_context(method).Pool(1, initializer=die_with_parent,
                                                    initargs=(os.getpid(),))


#: Modules both processes import once the worker runs, beyond the report's own imports (each
#: process's ``sys.modules`` after a run of the paper's design, compared): a forked worker finds
#: them loaded when this process imports them before the fork (~0.3 CPU-s not spent twice).
SHARED_MODULES = ("scipy.integrate", "scipy.interpolate", "scipy.ndimage",
                  "matplotlib.backends.backend_agg", "matplotlib.backends.backend_svg",
                  "magfin.plotting.render", "magfin.integrate.closed_loop",
                  "magfin.studies.orbit_sets", "magfin.dynamics.spectral")


#: A queued call: (label, function, its arguments).
_Call = tuple[str, Callable[..., Timed], tuple[Any, ...]]


@dataclass
class _Deferred:
    """A call an inline worker makes when its result is asked for."""

    function: Callable[..., Timed]
    args: tuple[Any, ...]

    def result(self) -> Timed:
        return self.function(*self.args)


class Worker:
    """The second process: submit calls, collect their results in any order.

    Parameters
    ----------
    staging : Path
        Folder the worker draws figures into.
    inline : bool
        Start no process: each call runs in this one when its result is asked for (for a
        caller that cannot spawn, and for tests that replace a section's function).
    """

    def __init__(self, staging: Path, *, inline: bool = False) -> None:
        self.staging = staging
        self.inline = inline
        self._pool: Pool | None = None
        self._workers: list[Any] = []
        self.pending: dict[str, AsyncResult[Timed] | _Deferred] = {}
        # calls not yet given to the worker, in order; the worker has at most one at a time
        self._queue: deque[_Call] = deque()
        self._busy = False
        self._lock = threading.Lock()
        # calls this process took back and computed: their result or what they raised
        self._here: dict[str, Timed | Exception] = {}

    def _start(self) -> Pool:
        if self._pool is None:
            self._pool = _new_pool()
            # the processes it started: a pool replaces a worker that dies and never finishes
            # the task that worker had, so get() watches these
            self._workers = list(getattr(self._pool, "_pool", []))
        return self._pool

    def _submit(self, label: str, function: Callable[..., Timed], *args: Any) -> None:
        if self.inline:
            self.pending[label] = _Deferred(function, args)
            return
        self._start()
        with self._lock:
            self._queue.append((label, function, args))
            self._feed()

    def _feed(self) -> None:
        """Give the worker the queue's first call if it has none (holding the lock)."""
        if self._busy or not self._queue or self._pool is None:
            return
        label, function, args = self._queue.popleft()
        self._busy = True
        self.pending[label] = self._pool.apply_async(function, args, callback=self._done,
                                                     error_callback=self._done)

    def _done(self, _: object) -> None:
        """A call's end (the pool's result thread): the worker takes the next one."""
        with self._lock:
            self._busy = False
            self._feed()

    def _take_back(self, label: str) -> _Call | None:
        """Remove ``label``'s call from the queue if the worker has not started it (holding the
        lock)."""
        for i, item in enumerate(self._queue):
            if item[0] == label:
                del self._queue[i]
                return item
        return None

    def _compute_here(self, item: _Call) -> None:
        label, function, args = item
        try:
            self._here[label] = replace(function(*args), here=True)
        except Exception as exc:  # raised again when its result is asked for
            self._here[label] = exc

    def call(self, label: str, function: str, *args: Any) -> None:
        """Submit ``function(*args)`` under ``label`` (see :func:`timed_call`).

        Parameters
        ----------
        label : str
            The step it is for.
        function : str
            ``"module:name"``.
        *args : Any
            Its arguments.
        """
        self._submit(label, timed_call, function, *args)

    def sections(self, specs: Sequence[RemoteSection], design: Design) -> None:
        """Submit the sections ``specs`` of ``design``.

        Parameters
        ----------
        specs : sequence of RemoteSection
            The sections to compute.
        design : Design
            The design.
        """
        for spec in specs:
            self._submit(spec.label, section_files, spec, design, str(self.staging))

    def get(self, label: str) -> Timed | None:
        """The result submitted under ``label``, or None if none was: computed here if the
        worker has not started it; while the worker computes it, the queue's last calls are
        computed here, and then its result is waited for.

        Parameters
        ----------
        label : str
            The step.

        Returns
        -------
        Timed or None

        Raises
        ------
        MagfinError
            What the step raised (a design it refuses), or, if the second process died (killed,
            out of memory), saying so.
        """
        while True:
            with self._lock:
                if label in self._here:
                    break
                item = self._take_back(label)
                if item is None:
                    pending = self.pending.get(label)
                    if pending is None:
                        return None
                    if isinstance(pending, _Deferred):
                        return pending.result()
                    # the worker has it: compute what it has not started (the queue's last
                    # call) instead of waiting
                    if pending.ready() or not self._queue:
                        break
                    item = self._queue.pop()
            self._compute_here(item)
        if label in self._here:
            result = self._here.pop(label)
            if isinstance(result, Exception):
                raise result
            return result
        pending = self.pending[label]
        assert not isinstance(pending, _Deferred)
        while True:
            try:
                return pending.get(timeout=0.5)
            except multiprocessing.TimeoutError:
                dead = [w.exitcode for w in self._workers if w.exitcode is not None]
                if dead:
                    raise MagfinError("reproduce", label, "a second process that runs to the "
                                      f"end (it stopped with exit code {dead[0]}; out of "
                                      "memory?)") from None

    def in_worker(self, label: str) -> bool:
        """Whether the worker process was given ``label``'s call (not this process).

        Parameters
        ----------
        label : str
            The step.

        Returns
        -------
        bool
        """
        return isinstance(self.pending.get(label), AsyncResult)

    def terminate(self) -> None:
        """Stop the worker at once (a failed or interrupted run)."""
        with self._lock:
            self._queue.clear()
        if self._pool is None:
            return
        if any(w.exitcode is not None for w in self._workers):
            # a worker that died may hold the task queue's lock, and Pool.terminate() would
            # wait for it for ever: stop the pool replacing the processes it loses, then the
            # processes themselves (the pool's threads are daemons)
            handler = getattr(self._pool, "_worker_handler", None)
            if handler is not None:
                handler._state = multiprocessing.pool.TERMINATE
            for proc in list(getattr(self._pool, "_pool", [])):
                proc.terminate()
                proc.join(timeout=10)
            # the pool's own clean-up at exit takes the task queue's lock first, which a
            # replacement worker killed while it waited for a task holds for ever: it must not
            # run (the processes are stopped, the threads are daemons)
            finalizer = getattr(self._pool, "_terminate", None)
            if finalizer is not None:
                finalizer.cancel()
            self._pool = None
            return
        self._pool.terminate()

    def close(self) -> None:
        """Let the worker finish and wait for it; stop it at once when every result it was
        given is in (nothing is left to finish, and its interpreter's orderly exit would cost
        the run a few tenths of a second)."""
        if self._pool is None:
            return
        with self._lock:
            self._queue.clear()  # calls nobody asked for (a failed run): not started
        if all(p.ready() for p in self.pending.values() if isinstance(p, AsyncResult)):
            self.terminate()
            self._pool = None
            return
        self._pool.close()
        self._pool.join()
        self._pool = None
