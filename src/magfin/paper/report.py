"""``magfin reproduce``: every figure and table of the paper for a design, and a report beside it.

:func:`reproduce` runs the analyses on a design, writes Figs. 1-6 (PNG and SVG), the tables (CSV
and JSON), a stability map and the forced response (with what they mean for a designer) and
``report.md`` / ``report.html``, which put each of the paper's numbers beside magfin's with the
relative difference and list every value the paper leaves open with the one
magfin chose. Everything is written into a hidden temporary folder next to the target and moved
into place at the end, so an interrupted or failed run never leaves a half-written report, and an
existing report is only replaced when asked to.

A design without a center, or whose reference amplitude lies beyond its saddles, still gets a
report: it says so at the top, and leaves out (and names) the figures and tables that need an
orbit.
"""

from __future__ import annotations

import dataclasses
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from magfin.control import DEFAULT_AMPLITUDE
from magfin.core.errors import MagfinError
from magfin.core.progress import ProgressCallback
from magfin.core.progress import report as report_progress
from magfin.design import Design
from magfin.design.files import design_to_toml, paper_design
from magfin.dynamics.equilibria import analyse, symmetric_summary
from magfin.io.report_folder import report_folder
from magfin.paper.comparison import (
    Comparison,
    design_differences,
    is_paper_design,
)
from magfin.paper.document import (
    Block,
    Bullets,
    FigureBlock,
    Heading,
    Para,
    TableBlock,
    to_html,
    to_markdown,
)
from magfin.paper.narrative import figure_caption, number_tables, summary_items
from magfin.paper.remote_steps import (
    SECTIONS,
    RemoteSection,
    Timed,
    record_section,
    section_files,
    timed_call,
)
from magfin.paper.report_figures import FIGURE_SPECS, figure_task, keep_figure
from magfin.paper.run_state import RunState
from magfin.paper.section_cache import SectionCache
from magfin.paper.sections import (
    CONTROL_FUNCTION,
    CONTROL_STEP,
    DYNAMICS_FIGURES,
    backbone_section,
    check_reference_amplitude,
    control_section,
    dynamics_section,
    figure_assumptions,
    start_control,
    trackable,
)
from magfin.paper.tables import (
    Assumption,
    design_assumptions,
    key_numbers,
    table1,
    to_json,
)
from magfin.paper.worker import Worker
from magfin.studies.schematic import TAIL_FRACTION

if TYPE_CHECKING:
    pass


PAPER = ('J. P. Carbajal and N. Kuppuswamy, "Magneto-mechanical actuation model for fin-based '
         'locomotion"')

#: The file every report carries; ``--force`` only replaces a folder that has it (or is empty),
#: so that a mistyped ``--out`` cannot delete unrelated files.
SUMMARY = "summary.json"



@dataclass(frozen=True)
class ReproduceResult:
    """Where a reproduction put everything.

    Parameters
    ----------
    out : Path
        The report folder.
    files : dict of str to str
        File name -> what it holds.
    figures : dict of str to str or None
        Figure name -> None if drawn, else why it was left out.
    notices : tuple of str
        Plain statements about the design the report leads with (no center, ...).
    seconds : float, s
        Wall time of the run (s).
    """

    out: Path
    files: dict[str, str]
    figures: dict[str, str | None]
    notices: tuple[str, ...]
    seconds: float

    def to_dict(self) -> dict[str, Any]:
        """The result as plain JSON data.

        Returns
        -------
        dict of str to Any
            out, files, figures, notices and seconds (s).
        """
        return {"out": str(self.out), "files": self.files, "figures": self.figures,
                "notices": list(self.notices), "seconds": self.seconds}


def _version() -> str:
    from magfin.io.report_folder import magfin_version

    return magfin_version()


#: The coil's electrical values (its geometry sets where the fin touches, which every dynamic
#: figure reads): a step that sizes or drives no coil does not read them.
COIL_ELECTRICS = tuple(f"coil.{k}" for k in ("turns", "wire_diameter", "resistivity",
                                              "current_limit", "supply_voltage",
                                              "packing_factor"))

#: Per step, what of the design it does not read (:class:`~magfin.paper.section_cache.
#: SectionCache`'s ``ignores``; tests/test_section_cache.py holds each to its step).
IGNORES: dict[str, tuple[str, ...]] = {
    **{f"Fig. {s.name[3:]}: {s.title}": COIL_ELECTRICS for s in FIGURE_SPECS
       if s.name in ("fig2", "fig3", "fig4", "fig5")},
    "backbone table": COIL_ELECTRICS,
    "stability map and forced response": COIL_ELECTRICS,
    "force laws": COIL_ELECTRICS,
}

#: Run the second process's steps in this one, one after another (tests that replace them).
WORKER_INLINE = False

#: The figures of the sections beyond the paper, in the report's order.
EXTENSION_FIGURES = ("dipole_error", "controllers", "fluid", "tolerance")


def _remote(run: RunState, worker: Worker, spec: RemoteSection) -> None:
    """Record a section the worker computed (see :mod:`magfin.paper.remote_steps`)."""
    result = worker.get(spec.label)
    if result is None:  # not submitted (the cache had it, then failed to restore): here
        result = section_files(spec, run.design, str(worker.staging))
    record_section(run, spec, result, worker.staging)
    _where(run, worker, spec.label, result)


def _where(run: RunState, worker: Worker, label: str, result: Timed) -> None:
    """Record where a queued step's result was computed and what it cost there."""
    if result.here:
        run.taken_back[label] = (result.cpu, result.wall)
    elif worker.in_worker(label):
        run.worker_timings[label] = (result.cpu, result.wall)


def _status(run: RunState) -> None:
    """The plain statements that open the report."""
    an, model = run.analysis, run.model
    sym = symmetric_summary(model)
    if an.center is None:
        ratio = ""
        if sym is not None:
            ratio = (f" (c/k = {sym['c_over_k']:.4g} m^5, at or above the critical ratio "
                     f"{sym['critical_c_over_k']:.4g} m^5)")
        run.notices.append(
            f"This design has no center{ratio}: there is no bounded natural oscillation, and the "
            "fin magnet snaps onto a fixed magnet from any displacement. The figures and tables "
            "that need a center (Figs. 3 to 6, the backbone, the closed loop and the coil "
            "sizing) are left out.")
    if run.amplitude_problem is not None:
        run.notices.append(run.amplitude_problem)
    for name, note in run.figure_notes.items():
        run.notices.append(f"Fig. {name[3:]} is {note}")


def _tables(run: RunState) -> None:
    t1 = _beside_paper(run, table1(run.design, run.model))
    run.table("table1", [r.to_dict() for r in t1], "Table 1 from the physical parts, beside the "
              "paper's" if run.reproduction else "Table 1 of this design beside the paper's design")
    run.sections["table1"] = number_tables(t1, run.reproduction, "table1.csv")
    run.write("equilibria.json", to_json(run.analysis.to_dict()),
              "fixed points, kinds, eigenvalues, barrier (JSON)")
    run.write("design.toml", design_to_toml(run.design), "the design this report is about")


def _beside_paper(run: RunState, rows: tuple[Comparison, ...]) -> tuple[Comparison, ...]:
    """In a design report, each row with the paper's design's value beside it."""
    if run.reproduction:
        return rows
    paper = paper_design()
    model = paper.model()
    from magfin.studies.orbit_sets import bounded_reach

    ref = {r.key: r for r in (*table1(paper, model),
                              *key_numbers(model, analyse(model.replace(gamma=0.0)),
                                           reach=bounded_reach(model, paper.contact)))}
    out = []
    for r in rows:
        p = ref.get(r.key)
        if p is not None and p.unit != r.unit:  # another alpha: N m^3 is not N m^4
            r = dataclasses.replace(r, note=(r.note + "; " if r.note else "") + "the paper's "
                                    f"design's value ({p.magfin:.4g} {p.unit}) is in other "
                                    "units: not compared")
            p = None
        out.append(dataclasses.replace(r, paper_design=None if p is None else p.magfin))
    return tuple(out)


def _key_numbers(run: RunState) -> tuple[Comparison, ...]:
    from magfin.studies.orbit_sets import bounded_reach

    reach = (None if run.analysis.center is None
             else bounded_reach(run.model, run.design.contact))
    rows = _beside_paper(run, key_numbers(run.model, run.analysis, run.turns,
                                          reproduction=run.reproduction, reach=reach))
    run.table("key_numbers", [r.to_dict() for r in rows],
              "the paper's results beside magfin's" if run.reproduction else
              "this design's results beside the paper's design's")
    return rows


def _assumptions(run: RunState) -> None:
    run.assumptions[:0] = [*design_assumptions(run.design), *figure_assumptions()]
    run.assumptions.append(Assumption("length of the thrust section drawn in Fig. 1 (not "
                                      "modelled)", f"{TAIL_FRACTION:g} L",
                                      "magfin.studies.schematic.TAIL_FRACTION"))
    run.table("assumptions", [a.to_dict() for a in run.assumptions],
              "values the paper leaves open and magfin's choice")


def _document(run: RunState, keys: tuple[Comparison, ...], seconds: float) -> list[Block]:
    d = run.design
    t1 = _beside_paper(run, table1(d, run.model))
    rep = run.reproduction
    title = f"magfin {'reproduction' if rep else 'design report'}: {d.name}"
    if rep:
        intro = (f"Every figure and number of {PAPER}, recomputed by magfin {_version()} from the "
                 f"design '{d.name}' (design.toml in this folder), which is the paper's design "
                 "(its physical parts equal magfin's paper_design(); damping aside). SI units "
                 "inside; mm, Hz and s in the tables and figures.")
    else:
        intro = (f"The design '{d.name}' (design.toml in this folder), analysed by magfin "
                 f"{_version()} with the figures of {PAPER}. It is not the paper's design: it "
                 "differs from it in " + "; ".join(design_differences(d)) + ". Its numbers "
                 "stand beside the paper's design's (as magfin computes it) and what the paper "
                 "prints; a difference is this design's choice, not a disagreement. SI units "
                 "inside; mm, Hz and s in the tables and figures.")
    blocks: list[Block] = [Heading(title, 1), Para(intro)]
    blocks.extend(Para(n, note=True) for n in run.notices)
    blocks += [Heading("Summary"), Bullets(summary_items(run, t1, keys))]
    blocks += [Heading("Table 1: parameters from the physical parts"), *run.sections["table1"]]
    blocks += [Heading("Results: fixed points, frequency, damping, coils"),
               *number_tables(keys, rep, "key_numbers.csv")]
    blocks.append(Heading("Figures"))
    for spec in FIGURE_SPECS:
        blocks.append(Heading(f"Fig. {spec.name[3:]}: {spec.title}", 3))
        reason = run.figures[spec.name]
        if reason is None:
            blocks.append(FigureBlock(spec.name, figure_caption(run, spec)))
        else:
            blocks.append(Para(f"Not drawn: {reason}.", note=True))
    for name in ("backbone", "dynamics", "control", "solenoid", "force_laws", "controllers",
                 "fluid", "tolerance", "firmware"):
        blocks.extend(run.sections.get(name, []))
    blocks += [Heading("Assumptions: what the paper leaves open"),
               Para("The paper does not state these values; magfin uses the ones below. Each is "
                    "read from the code or design that uses it, named in the last column."),
               TableBlock(("item", "value", "where it is set"),
                          tuple((a.item, a.value, a.source) for a in run.assumptions), "",
                          "assumptions.csv")]
    files = sorted([*run.files, "report.md", "report.html", SUMMARY])
    what = {**run.files, "report.md": "this report (Markdown)",
            "report.html": "this report, self-contained (HTML)",
            SUMMARY: "what was written and left out, timings (JSON)"}
    blocks += [Heading("Files"), TableBlock(("file", "content"),
                                            tuple((f, what[f]) for f in files))]
    steps = ", ".join(f"{k} {v:.1f} s" for k, v in run.timings.items())
    blocks += [Heading("How this report was made"),
               Para(f"magfin reproduce{'' if rep else ' --design FILE'} --out DIR; "
                    f"{seconds:.1f} s in all"
                    + ("; the closed loops, the controllers, the fin in water and the "
                       "tolerances ran in a second process while the figures were drawn"
                       if run.worker_timings else "") + f". Steps: {steps}.")]
    return blocks


def reproduce(design: Design, out: Path, *, force: bool = False,
              progress: ProgressCallback | None = None, cache: bool = True) -> ReproduceResult:
    """Reproduce the paper for ``design`` into the folder ``out``.

    Parameters
    ----------
    design : Design
        The design (validated).
    out : Path
        Target folder; must not exist, unless ``force`` and it holds an earlier report.
    force : bool
        Replace an earlier report in ``out``.
    progress : callable or None
        Called with a :class:`~magfin.core.progress.ProgressEvent` before each step (``done``
        steps finished of ``total``, ``label`` the step that starts).
    cache : bool
        Reuse the sections of an earlier run of the same design and magfin
        (:mod:`magfin.paper.section_cache`), and keep this run's; False computes everything and
        keeps nothing.

    Returns
    -------
    ReproduceResult

    Raises
    ------
    MagfinError
        If ``out`` may not be written (see :func:`magfin.io.report_folder.report_folder`).
    """
    start = time.perf_counter()
    out = Path(out)
    model = design.model()
    with report_folder(out, force=force, option="--out") as rf, \
            tempfile.TemporaryDirectory(prefix="magfin-worker-") as staging:
        tmp = rf.folder
        worker = Worker(Path(staging), inline=WORKER_INLINE)
        try:
            run = RunState(design, model, analyse(model.replace(gamma=0.0)), tmp,
                           reproduction=is_paper_design(design))
            check_reference_amplitude(run)
            sections = SectionCache(design_to_toml(design), enabled=cache, ignores=IGNORES)
            # what the cache does not hold goes to the second process first, so that it runs
            # while this one draws the paper's figures; the short closed loop last in its queue
            worker.sections([s for s in SECTIONS if not sections.has(s.label)], design)
            if not sections.has(CONTROL_STEP):
                start_control(run, worker)

            steps = report_steps(run, worker)
            for i, (label, fn) in enumerate(steps):
                report_progress(progress, i, len(steps) + 1, label)
                t0, c0 = time.perf_counter(), time.process_time()
                sections.run(label, run, fn)
                run.timings[label] = time.perf_counter() - t0
                run.cpu_timings[label] = time.process_time() - c0
            report_progress(progress, len(steps), len(steps) + 1, "report")
            _status(run)
            keys = _key_numbers(run)
            seconds = time.perf_counter() - start
            blocks = _document(run, keys, seconds)
            run.write("report.md", to_markdown(blocks), "this report (Markdown)")
            heading = blocks[0]
            assert isinstance(heading, Heading)
            run.write("report.html", to_html(blocks, tmp, heading.text),
                      "this report, self-contained (HTML)")
            order = {**{s.name: run.figures[s.name] for s in FIGURE_SPECS},
                     **{n: run.figures[n] for n in DYNAMICS_FIGURES if n in run.figures},
                     **{n: run.figures[n] for n in EXTENSION_FIGURES if n in run.figures}}
            result = ReproduceResult(out, dict(sorted(run.files.items())), order,
                                     tuple(run.notices), seconds)
            rf.write(SUMMARY, to_json({"magfin": _version(), "design": design.name,
                                       **result.to_dict(), "timings": run.timings,
                                       "cpu_seconds": _cpu_seconds(run),
                                       "cache": {"enabled": cache, "hits": sections.hits,
                                                 "misses": sections.misses}}))
            sections.prune()
        except BaseException:
            worker.terminate()
            raise
        finally:
            worker.close()
    return result


def report_steps(run: RunState, worker: Worker) -> list[tuple[str, Callable[[], Any]]]:
    """The steps of a reproduction, in order: (label, what runs it). A step of the second
    process collects what ``worker`` was given (:func:`start_control`,
    :meth:`Worker.sections`).

    Parameters
    ----------
    run : RunState
        The running report.
    worker : Worker
        Its second process.

    Returns
    -------
    list of (str, callable)
    """
    design = run.design

    def controlled(label: str) -> Timed | MagfinError | None:
        try:
            result = worker.get(label)
            if result is None and trackable(run):  # not submitted (see _remote): here
                result = timed_call(CONTROL_FUNCTION, design, DEFAULT_AMPLITUDE)
            elif result is not None:
                _where(run, worker, label, result)
        except MagfinError as exc:  # e.g. the orbit runs into a winding: said, not fatal
            if exc.parameter == "reproduce":  # the second process died
                raise
            return exc
        return result

    # this process's own steps first, then those that collect the second process's results:
    # no step here waits for that process while work of its own is left
    return [
        ("Table 1 and fixed points", lambda: _tables(run)),
        *[(f"Fig. {s.name[3:]}: {s.title}",
           lambda s=s: keep_figure(run, s, figure_task(design, s, run.analysis)))
          for s in FIGURE_SPECS if s.name != "fig6"],
        ("backbone table", lambda: backbone_section(run)),
        ("stability map and forced response", lambda: dynamics_section(run)),
        (CONTROL_STEP, lambda: control_section(run, controlled(CONTROL_STEP))),
        *[(s.label, lambda s=s: _remote(run, worker, s)) for s in SECTIONS],
        ("assumptions", lambda: _assumptions(run)),
    ]


def _cpu_seconds(run: RunState) -> dict[str, dict[str, float]]:
    """Per step, the CPU-seconds and wall time in the first process ("main": for a step of
    the worker, the wait for it) and, for a step the worker computed, in the worker; for a step
    the first process took back from the worker's queue, what it cost there ("taken_back",
    included in the "main" numbers of the step during which it was computed)."""
    out: dict[str, dict[str, float]] = {}
    for label, wall in run.timings.items():
        row = {"main_cpu": run.cpu_timings.get(label, 0.0), "main_wall": wall}
        if label in run.worker_timings:
            row["worker_cpu"], row["worker_wall"] = run.worker_timings[label]
        if label in run.taken_back:
            row["taken_back_cpu"], row["taken_back_wall"] = run.taken_back[label]
        out[label] = row
    return out

