"""The paper's commands: ``figure`` (one figure) and ``reproduce`` (the whole report)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import click

from magfin.cli.common import OutPath, force_option, with_design
from magfin.core.errors import MagfinError
from magfin.core.progress import ProgressEvent
from magfin.design.files import load_design, paper_design

if TYPE_CHECKING:
    from magfin.design import Design


@click.command()
@click.argument("name")
@click.option("--out", "out_dir", type=OutPath("folder path"), default=Path("."),
              show_default=True,
              help="Folder for NAME.png, NAME.svg and NAME.json (the data drawn); existing "
                   "files there are refused unless --force.")
@force_option
@with_design
def figure(design: Design, name: str, out_dir: Path) -> None:
    """Draw one figure NAME as PNG, SVG and its data as JSON.

    \b
    NAME is one of:
      fig1             the set-up: the design to scale (mm), magnets, coils, saddles
      fig2             fixed-point polynomial for three c/k and their phase portraits
      fig3             undamped trajectories from three releases: phase space and x(t)
      fig4             natural frequency against amplitude: spectra and the backbone
      fig5             center and saddles moved by unequal magnets and by a coil bias
      fig6             the PID-actuated fin from three starts, Q = 0 and Q = 0.5
      stability_map    (beyond the paper) center/saddle regions over two design parameters
      forced_response  (beyond the paper) amplitude against drive frequency, folds
      dipole-error     (beyond the paper) point-dipole force against the exact cylinders
    """
    from magfin.io.writers import check_folder_target, write_file
    from magfin.paper.figures import DRAW, write_figure
    from magfin.paper.tables import to_json

    names = sorted([*DRAW, "dipole-error"])
    if name not in names:
        raise MagfinError("NAME", name, "one of " + ", ".join(names))
    check_folder_target(out_dir, [f"{name}.{ext}" for ext in ("png", "svg", "json")],
                        option="--out")
    if name == "dipole-error":
        from magfin.plotting.dipole_error import plot_dipole_error
        from magfin.studies.forces import force_comparison

        comp = force_comparison(design)
        fig, data = plot_dipole_error(comp), comp.to_dict()
    else:
        drawn = DRAW[name](design)
        fig, data = drawn.figure, drawn.data
    for p in write_figure(fig, out_dir, name):
        click.echo(str(p))
    click.echo(str(write_file(out_dir / f"{name}.json", to_json(data), option="--out")))



@click.command()
@click.option("--design", "design_file", type=click.Path(dir_okay=False, path_type=Path),
              default=None, help="Design TOML file (default: the paper's design).")
@click.option("--out", "out_dir", type=OutPath("folder path"), default=Path("results"),
              show_default=True, help="Folder to create for the report.")
@click.option("--force", is_flag=True,
              help="Replace OUT if it holds an earlier report (otherwise refuse).")
@click.option("--no-cache", "no_cache", is_flag=True,
              help="Compute every section again and keep nothing (default: reuse the sections "
                   "of an earlier run of the same design and magfin, from MAGFIN_CACHE_DIR or "
                   "~/.cache/magfin).")
def reproduce(design_file: Path | None, out_dir: Path, force: bool, no_cache: bool) -> None:
    """Every figure and table of the paper, and a report beside the paper's numbers.

    Writes fig1..fig6 (PNG, SVG), the tables (CSV, JSON), report.md and a self-contained
    report.html into OUT, all at once at the end.
    """
    import os
    import signal

    from rich.console import Console
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    from magfin.io.report_folder import check_report_target
    from magfin.paper.report import reproduce as run_reproduce

    design = paper_design() if design_file is None else load_design(design_file)
    check_report_target(out_dir, force=force)

    stopped: list[int] = []
    owner = os.getpid()

    def terminate(signum: int, frame: object) -> None:
        if os.getpid() != owner:  # a forked worker before it set its own handlers: it ends
            signal.signal(signum, signal.SIG_DFL)
            os.kill(os.getpid(), signum)
            return
        # noted, and acted on at the next step (the progress event below): an exception raised
        # here lands wherever the main thread is, inside a C extension's import, a callback
        # whose exceptions Python ignores or a library's clean-up, and was seen to be swallowed
        # (the run went on) or to end the process uncleanly
        stopped.append(signum)

    # SIGTERM ends the run like Ctrl-C, at the next step, so the temporary folder is removed too.
    previous = signal.signal(signal.SIGTERM, terminate)
    err = Console(stderr=True)
    try:
        # redrawn at each step, not by rich's refresh thread: with no thread running, the
        # report's second process can be forked (magfin.paper.worker.start_method)
        with Progress(TextColumn("{task.description}"), BarColumn(), TimeElapsedColumn(),
                      console=err, transient=True, auto_refresh=False) as bar:
            task = bar.add_task("magfin reproduce", total=None)

            def step(event: ProgressEvent) -> None:
                if stopped:
                    raise KeyboardInterrupt
                i, n, label = event.done, event.total, event.label
                bar.update(task, description=f"[{i + 1}/{n}] {label}", completed=i, total=n,
                           refresh=True)
                if not err.is_terminal:  # a log file gets one line per step instead of a bar
                    err.print(f"magfin reproduce [{i + 1}/{n}] {label}", highlight=False)

            result = run_reproduce(design, out_dir, force=force, progress=step,
                                   cache=not no_cache)
    except Exception:
        # an error once a SIGTERM came (a library interrupted by the signal itself) is still
        # the interruption: exit status 130
        if stopped:
            raise KeyboardInterrupt from None
        raise
    finally:
        signal.signal(signal.SIGTERM, previous)
    if stopped:  # asked to stop after the last step: the report is whole, but the run was ended
        raise KeyboardInterrupt
    con = Console(soft_wrap=True)  # paths must stay whole for copying
    con.print(f"magfin reproduce: design '{design.name}' -> {result.out} "
              f"({result.seconds:.1f} s)")
    for notice in result.notices:
        con.print(f"  note: {notice}")
    left = {n: r for n, r in result.figures.items() if r is not None}
    con.print(f"  figures: {', '.join(n for n in result.figures if n not in left)} "
              "(PNG and SVG)")
    for n, r in left.items():
        con.print(f"  left out: {n}: {r}")
    con.print(f"  report: {result.out / 'report.html'} and {result.out / 'report.md'}")
    tables = sorted(f for f in result.files if f.endswith(".csv"))
    con.print(f"  tables: {', '.join(tables)} (and .json)")


