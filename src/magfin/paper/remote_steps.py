"""The report's steps that run in a second process while the first draws the paper's figures.

A reproduction has two kinds of step: those that build on the running report's state (Table 1,
Figs. 1-5, the backbone, the stability map) and those that are a function of the design alone
(the closed-loop runs and the coil sizing, the controllers compared, the force laws, the fin in
water, the tolerances, the controller as firmware). The second kind is queued for a worker
process (:class:`magfin.paper.worker.Worker`, which shares the queue out between the two
processes), which computes each section, draws its figure into a staging folder and returns the
section's blocks and rows; the first process, when it reaches the step, moves the files into
the report and records the rest. The worker is started only for the steps that the section
cache (:mod:`magfin.paper.section_cache`) does not already hold.

Each result carries the CPU-seconds and wall time spent on it and where it ran, so that the
report's timings say where the time went in both processes.
"""

from __future__ import annotations

import importlib
import shutil
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from magfin.core.errors import MagfinError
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
    heading : str
        The section's heading where it says it was not computed (a design it refuses).
    """

    label: str
    key: str
    function: str
    stem: str
    figure: str
    what: str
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
