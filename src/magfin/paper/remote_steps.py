"""The report's steps that run in a second process while the first draws the paper's figures.

A reproduction has two kinds of step: those that build on the running report's state (Table 1,
Figs. 1-5, the backbone, the stability map) and those that are a function of the design alone
(the closed-loop runs and the coil sizing, the controllers compared, the force laws, the fin in
water, the tolerances, the controller as firmware). The second kind runs in one worker process
("spawn": a clean interpreter), which computes each section, draws its figure into a staging
folder and returns the section's blocks and rows; the first process, when it reaches the step,
moves the files into the report and records the rest. The worker is started only for the steps
that the section cache (:mod:`magfin.paper.section_cache`) does not already hold.

The worker takes its calls one at a time from the front of a queue; the first process, once
its own steps are done and a result it needs is still being computed, takes calls from the back
of that queue and computes them itself instead of waiting. So the two processes stay busy to the
end whatever the sections cost on a given design or a given machine's load, and neither waits
while work is left.

Each result carries the CPU-seconds and wall time spent on it and where it ran, so that the
report's timings say where the time went in both processes.
"""

from __future__ import annotations

import importlib
import multiprocessing
import multiprocessing.pool
import os
import shutil
import sys
import threading
import time
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from multiprocessing.pool import AsyncResult, Pool
from pathlib import Path
from typing import Any

from magfin.core.errors import MagfinError
from magfin.core.workers import die_with_parent
from magfin.design import Design
from magfin.paper.run_state import RunState


@dataclass(frozen=True)
class RemoteSection:
    """A report section that is a function of the design alone.

    Parameters
    ----------
    label : str
        The step's name (its section-cache key and its entry in the timings).
    key : str
        The section's key in ``RunState.sections``.
    function : str
        ``"module:name"`` of ``section(design) -> (blocks, rows, figure or None)``.
    stem : str
        File stem of its rows.
    figure : str
        File stem of its figure.
    what : str
        What its files hold, for the report's file list.
    remote : bool
        Compute it in the second process (else in the first, when its step comes: the split
        that balances the two processes' CPU-seconds, ``benchmarks/bench_reproduce.py``).
    heading : str
        The section's heading where it says it was not computed (a design it refuses).
    """

    label: str
    key: str
    function: str
    stem: str
    figure: str
    what: str
    remote: bool = True
    heading: str = ""


#: The sections of the design alone, in the order the worker computes them: the costliest first
#: (on the paper's design), so that the calls left at the end, which the first process takes back
#: from the queue's end, are the short ones.
SECTIONS = (
    RemoteSection("controllers compared", "controllers",
                  "magfin.paper.extensions:controllers_section", "controllers", "controllers",
                  "controllers x damping ratios", heading="Controllers compared"),
    RemoteSection("tolerances", "tolerance", "magfin.paper.tolerance_section:tolerance_section",
                  "tolerance", "tolerance", "the design under manufacturing spreads",
                  heading="Manufacturing tolerances"),
    RemoteSection("fin in water", "fluid", "magfin.paper.extensions:fluid_section", "fluid",
                  "fluid", "the fin in water beside the paper's stand-in",
                  heading="The fin in water"),
    RemoteSection("force laws", "force_laws", "magfin.paper.extensions:laws_section",
                  "force_laws", "dipole_error", "the design under both force laws",
                  heading="Force laws"),
    RemoteSection("controller as firmware", "firmware",
                  "magfin.paper.firmware_section:firmware_section", "firmware", "firmware",
                  "the law as C at 1 kHz against the continuous law",
                  heading="The controller as firmware"),
)


@dataclass(frozen=True)
class Timed:
    """A worker's result with the time it took there.

    Parameters
    ----------
    value : Any
        The result.
    cpu : float, s
        CPU-seconds of the process that computed it spent on it (s).
    wall : float, s
        Its wall time there (s).
    here : bool
        Computed in the first process (taken back from the worker's queue), not the worker.
    """

    value: Any
    cpu: float
    wall: float
    here: bool = False


def timed_call(function: str, *args: Any) -> Timed:
    """Call ``module:name`` with ``args`` and time it (in the worker).

    Parameters
    ----------
    function : str
        ``"module:name"``.
    *args : Any
        Its arguments (picklable).

    Returns
    -------
    Timed
    """
    return _timed(_resolve(function), *args)


def _resolve(function: str) -> Callable[..., Any]:
    """The function named ``"module:name"`` (looked up when called: a replaced one is seen)."""
    mod, name = function.split(":")
    fn: Callable[..., Any] = getattr(importlib.import_module(mod), name)
    return fn


def _timed(fn: Callable[..., Any], *args: Any) -> Timed:
    c0, w0 = time.process_time(), time.perf_counter()
    value = fn(*args)
    return Timed(value, time.process_time() - c0, time.perf_counter() - w0)


def section_files(spec: RemoteSection, design: Design, staging: str) -> Timed:
    """Compute ``spec``'s section of ``design`` and draw its figure into ``staging`` (in the
    worker).

    Parameters
    ----------
    spec : RemoteSection
        The section.
    design : Design
        The design.
    staging : str
        Folder the figure's files are written into.

    Returns
    -------
    Timed
        value: (blocks, rows, file names written into ``staging``).
    """
    def compute() -> tuple[Any, Any, list[str]]:
        try:
            blocks, rows, fig = _resolve(spec.function)(design)
        except MagfinError as exc:  # a design the section cannot take: said, not fatal
            from magfin.paper.document import Heading, Para

            return [Heading(spec.heading), Para(f"Not computed for this design: {exc}.",
                                                note=True)], [], []
        names: list[str] = []
        if fig is not None:
            from magfin.paper.figures import write_figure

            folder = Path(staging) / spec.label.replace(" ", "_")
            names = [p.name for p in write_figure(fig, folder, spec.figure)]
        return blocks, rows, names

    return _timed(compute)


def record_section(run: RunState, spec: RemoteSection, result: Timed, staging: Path) -> None:
    """Put a worker's section into the running report: its rows as tables, its figure's files
    moved from ``staging`` into the report folder, its blocks.

    Parameters
    ----------
    run : RunState
        The running report.
    spec : RemoteSection
        The section.
    result : Timed
        :func:`section_files`'s result.
    staging : Path
        The staging folder the worker drew into.
    """
    blocks, rows, names = result.value
    if rows:
        run.table(spec.stem, rows, spec.what)
    folder = staging / spec.label.replace(" ", "_")
    for name in names:
        shutil.move(str(folder / name), str(Path(run.folder) / name))
        run.files[name] = spec.what + f" ({Path(name).suffix[1:].upper()})"
    if names:
        run.figures[spec.figure] = None
    run.sections[spec.key] = blocks


#: A worker process started ahead of its :class:`Worker` (:func:`prestart`), which the next
#: Worker takes.
_prestarted: list[Pool] = []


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
    return multiprocessing.get_context(start_method()).Pool(1, initializer=die_with_parent,
                                                            initargs=(os.getpid(),))


#: Modules both processes import once the worker runs, beyond the report's own imports (each
#: process's ``sys.modules`` after a run of the paper's design, compared): a forked worker finds
#: them loaded when :func:`prestart` imports them first (~0.3 CPU-s not spent twice).
SHARED_MODULES = ("scipy.integrate", "scipy.interpolate", "scipy.ndimage",
                  "matplotlib.backends.backend_agg", "matplotlib.backends.backend_svg",
                  "magfin.plotting.render", "magfin.integrate.closed_loop",
                  "magfin.studies.orbit_sets", "magfin.dynamics.spectral")


def prestart() -> None:
    """Start the worker process now, for the next :class:`Worker` to take.

    The command line calls this once it has imported the report's modules and before it starts
    any thread (its progress bar): a forked worker (:func:`start_method`) then begins with them
    loaded, while this process goes on to the first steps.
    :func:`discard_prestarted` stops it if no Worker took it.
    """
    if not _prestarted:
        if start_method() == "fork":
            for name in SHARED_MODULES:
                importlib.import_module(name)
        _prestarted.append(_new_pool())


def discard_prestarted() -> None:
    """Stop a worker :func:`prestart` started that no :class:`Worker` took (a run the section
    cache served whole, or one that failed before it needed the worker)."""
    while _prestarted:
        _prestarted.pop().terminate()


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
        self._queue: deque[tuple[str, Callable[..., Timed], tuple[Any, ...]]] = deque()
        self._busy = False
        self._lock = threading.Lock()
        # calls this process took back and computed: their result or what they raised
        self._here: dict[str, Timed | Exception] = {}

    def _start(self) -> Pool:
        if self._pool is None:
            self._pool = _prestarted.pop() if _prestarted else _new_pool()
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

    def _take_back(self, label: str | None) -> tuple[str, Callable[..., Timed],
                                                     tuple[Any, ...]] | None:
        """Remove ``label``'s call from the queue, or (None) the queue's last one; holding the
        lock."""
        if label is None:
            return self._queue.pop() if self._queue else None
        for i, item in enumerate(self._queue):
            if item[0] == label:
                del self._queue[i]
                return item
        return None

    def _compute_here(self, item: tuple[str, Callable[..., Timed], tuple[Any, ...]]) -> None:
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
            args = (spec, design, str(self.staging))
            if spec.remote:
                self._submit(spec.label, section_files, *args)
            else:
                self.pending[spec.label] = _Deferred(section_files, args)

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
                    # the worker has it: compute what it has not started instead of waiting
                    item = None if pending.ready() else self._take_back(None)
                    if item is None:
                        break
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
        return not isinstance(self.pending.get(label, _Deferred(timed_call, ())), _Deferred)

    def terminate(self) -> None:
        """Stop the worker at once (a failed or interrupted run)."""
        with self._lock:
            self._queue.clear()
        if self._pool is None:
            return
        if any(w.exitcode is not None for w in self._workers):
            # a worker that died may hold the task queue's lock, and Pool.terminate() would
            # wait for it for ever: stop the processes themselves (the pool's threads are
            # daemons)
            # first stop the pool replacing the processes it loses, then stop them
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
        if all(p.ready() for p in self.pending.values() if not isinstance(p, _Deferred)):
            self.terminate()
            self._pool = None
            return
        self._pool.close()
        self._pool.join()
        self._pool = None
