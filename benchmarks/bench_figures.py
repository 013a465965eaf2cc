"""Drawing and saving the report's figures: CPU-seconds per figure, the old way against the new.

The data of every figure ``magfin reproduce`` draws for the paper's design (Figs. 1-6, the
stability map, the forced response, and the figures of the force-law, controller, water and
tolerance sections) is computed once, by the report's own makers, with each plot function's
arguments recorded as it is called; they are kept in a pickle in the temporary folder
(``--data``; recomputed with ``--recompute``, which takes a minute or two of CPU). Then, for
each figure, in this one process and alternating rounds, the plot function is called and the
figure saved as PNG and SVG

- the old way: with ``--baseline COMMIT`` (6ea5882 is the commit before issue 26), that
  commit's plot function and ``write_figure``, imported from ``git archive COMMIT`` as the
  package ``magfin_baseline``; without it, today's plot function in the old style (titles
  placed by matplotlib at every draw, log tick labels in mathtext) saved as ``write_figure``
  did: ``savefig`` once per format, each laying the figure out and drawing it twice;
- the new way: today's plot function and :func:`magfin.paper.figures.write_figure`.

Printed per figure, old and new and their ratio (best of ``--rounds``): CPU-seconds
(``time.process_time``) of plotting+saving and of saving alone, wall seconds of
plotting+saving; the share of PNG pixels that differ (labels rewritten as plain text move a
few); the file sizes; then the totals. The machine is shared, so CPU-seconds are the measure.

Run: .venv/bin/python benchmarks/bench_figures.py --baseline 6ea5882 [--rounds 3] [--out DIR]
(``--out DIR`` keeps the new PNG/SVG files, to look at them; ``--only NAME ...``.)
"""

from __future__ import annotations

import argparse
import importlib
import io
import pickle
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import matplotlib
import numpy as np

matplotlib.use("Agg")

#: (module, function) of every plot function the report calls.
PLOTS = (
    ("magfin.plotting.fig1", "plot_schematic"), ("magfin.plotting.fig2", "plot_fig2"),
    ("magfin.plotting.fig3", "plot_fig3"), ("magfin.plotting.fig4", "plot_fig4"),
    ("magfin.plotting.fig5", "plot_fig5"), ("magfin.plotting.fig6", "plot_fig6"),
    ("magfin.plotting.stability_figs", "plot_stability_map"),
    ("magfin.plotting.response_figs", "plot_response"),
    ("magfin.plotting.dipole_error", "plot_dipole_error"),
    ("magfin.plotting.controller_figs", "plot_controller_comparison"),
    ("magfin.plotting.fluid_figs", "plot_thrust_length"),
    ("magfin.plotting.tolerance_figs", "plot_convergence"),
)

Call = tuple[str, str, tuple[Any, ...], dict[str, Any]]


def _capture() -> dict[str, Call]:
    """Run the report's makers for the paper's design, recording each plot function's call."""
    from magfin.design.files import paper_design
    from magfin.paper import extensions, tolerance_section
    from magfin.paper.figures import DRAW, fig6_from_rows

    calls: dict[str, Call] = {}
    current = [""]
    for mod_name, fn_name in PLOTS:
        mod = importlib.import_module(mod_name)
        original = getattr(mod, fn_name)

        def recorder(*args: Any, _m: str = mod_name, _f: str = fn_name,
                     _o: Callable[..., Any] = original, **kwargs: Any) -> Any:
            calls[current[0]] = (_m, _f, args, kwargs)
            return _o(*args, **kwargs)

        setattr(mod, fn_name, recorder)
    design = paper_design()
    makers: dict[str, Callable[[], Any]] = {
        name: (lambda m=maker: m(design)) for name, maker in DRAW.items() if name != "fig6"}
    from magfin.control import DEFAULT_AMPLITUDE
    from magfin.paper.tables import PAPER_DAMPING_RATIOS
    from magfin.studies.solenoid import turns_versus_damping

    def fig6() -> Any:
        table = turns_versus_damping(design, DEFAULT_AMPLITUDE,
                                     damping_ratios=PAPER_DAMPING_RATIOS)
        return fig6_from_rows([(r.damping_ratio, r.runs) for r in table.rows])

    makers["fig6"] = fig6
    makers["dipole_error"] = lambda: extensions.laws_section(design)
    makers["controllers"] = lambda: extensions.controllers_section(
        design, extensions.controller_table(design))
    makers["fluid"] = lambda: extensions.fluid_section(design)
    makers["tolerance"] = lambda: tolerance_section.tolerance_section(design)
    for name, make in makers.items():
        current[0] = name
        t0 = time.process_time()
        make()
        print(f"  data of {name}: {time.process_time() - t0:.1f} CPU-s", flush=True)
    return calls


def _baseline(commit: str, into: Path) -> str:
    """magfin's source at ``commit`` as the package ``magfin_baseline`` in ``into`` (imports
    rewritten), so that the old plot functions and writer run in this process; its name."""
    import re
    import subprocess

    root = Path(__file__).resolve().parents[1]
    tar = subprocess.run(["git", "-C", str(root), "archive", commit, "src/magfin"],
                         check=True, capture_output=True).stdout
    import tarfile

    with tarfile.open(fileobj=io.BytesIO(tar)) as t:
        t.extractall(into, filter="data")
    pkg = into / "magfin_baseline"
    (into / "src" / "magfin").rename(pkg)
    for f in pkg.rglob("*.py"):
        f.write_text(re.sub(r"\bmagfin\b(?=[. ])", "magfin_baseline", f.read_text()))
    sys.path.insert(0, str(into))
    return "magfin_baseline"


def _old_write(fig: Any, out_dir: Path, name: str) -> tuple[bytes, bytes]:
    """``write_figure`` as it was before issue 26: one full savefig per format."""
    from magfin.io.writers import write_file
    from magfin.plotting.style import style

    out = []
    with style():
        for ext in ("png", "svg"):
            buf = io.BytesIO()
            fig.savefig(buf, format=ext)
            out.append(buf.getvalue())
            write_file(out_dir / f"{name}.{ext}", buf.getvalue(), option="--out")
    return out[0], out[1]


def _new_write(fig: Any, out_dir: Path, name: str) -> tuple[bytes, bytes]:
    from magfin.paper.figures import write_figure

    png, svg = write_figure(fig, out_dir, name)
    return png.read_bytes(), svg.read_bytes()


def _timed_baseline(call: Call, pkg: str, out_dir: Path, name: str
                    ) -> tuple[float, float, float, bytes, bytes]:
    """Plot and save one figure with the baseline commit's plot function and write_figure:
    CPU-s of both, CPU-s of saving, wall s, PNG, SVG."""
    mod_name, fn_name, args, kwargs = call
    fn = getattr(importlib.import_module(pkg + mod_name.removeprefix("magfin")), fn_name)
    write = importlib.import_module(pkg + ".paper.figures").write_figure
    c0, w0 = time.process_time(), time.perf_counter()
    fig = fn(*args, **kwargs)
    c1 = time.process_time()
    png, svg = write(fig, out_dir, name)
    cpu, wall = time.process_time() - c0, time.perf_counter() - w0
    return cpu, time.process_time() - c1, wall, png.read_bytes(), svg.read_bytes()


def _timed(call: Call, way: str, out_dir: Path, name: str
           ) -> tuple[float, float, float, bytes, bytes]:
    """Plot and save one figure the old or the new way: CPU-s of both, CPU-s of saving, wall s,
    PNG, SVG. The old way
    also draws the figure in the old style (titles placed by matplotlib at every draw, log
    tick labels in mathtext); the labels of the plot functions are today's."""
    from magfin.plotting import style

    mod_name, fn_name, args, kwargs = call
    fn = getattr(importlib.import_module(mod_name), fn_name)
    rc, powers = style.RC, getattr(style, "plain_powers", None)
    if way == "old":
        style.RC = {**rc, "axes.titley": None}
        style.plain_powers = lambda fig: fig
    try:
        c0, w0 = time.process_time(), time.perf_counter()
        fig = fn(*args, **kwargs)
        c1 = time.process_time()
        png, svg = (_old_write if way == "old" else _new_write)(fig, out_dir, name)
        cpu, wall = time.process_time() - c0, time.perf_counter() - w0
        save = time.process_time() - c1
    finally:
        style.RC = rc
        if powers is not None:
            style.plain_powers = powers
    return cpu, save, wall, png, svg


def _pixels(png: bytes) -> Any:
    from PIL import Image

    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=int)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--data", type=Path,
                        default=Path(tempfile.gettempdir()) / "magfin_bench_figures.pkl")
    parser.add_argument("--recompute", action="store_true")
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--out", type=Path, default=None)
    parser.add_argument("--only", nargs="*", default=None, help="figure names")
    parser.add_argument("--baseline", default=None, metavar="COMMIT",
                        help="the old way is that commit's plot functions and write_figure "
                        "(e.g. 6ea5882, before issue 26), imported as magfin_baseline")
    a = parser.parse_args()
    if a.recompute or not a.data.exists():
        print(f"computing the figures' data (once) into {a.data}", flush=True)
        calls = _capture()
        a.data.write_bytes(pickle.dumps(calls))
    calls = pickle.loads(a.data.read_bytes())
    if a.only:
        calls = {k: v for k, v in calls.items() if k in a.only}
    # per way: CPU-s of plotting+saving, CPU-s of saving alone, wall s (best of the rounds)
    tot = {"old": [0.0, 0.0, 0.0], "new": [0.0, 0.0, 0.0]}
    print(f"{'figure':<16}{'CPU-s old':>10}{'new':>7}{'ratio':>6}{'save old':>9}{'new':>7}"
          f"{'ratio':>6}{'wall old':>9}{'new':>7}{'px diff':>8}{'PNG kB':>7}{'new':>5}"
          f"{'SVG kB':>7}{'new':>5}")

    def row(label: str, old: list[float], new: list[float]) -> str:
        return (f"{label:<16}{old[0]:>10.3f}{new[0]:>7.3f}{old[0] / new[0]:>6.2f}"
                f"{old[1]:>9.3f}{new[1]:>7.3f}{old[1] / new[1]:>6.2f}{old[2]:>9.3f}"
                f"{new[2]:>7.3f}")

    with tempfile.TemporaryDirectory() as tmp:
        pkg = None if a.baseline is None else _baseline(a.baseline, Path(tmp) / "baseline")
        for name, call in calls.items():
            best = {"old": [float("inf")] * 3, "new": [float("inf")] * 3}
            files: dict[str, tuple[bytes, bytes]] = {}
            for r in range(a.rounds):
                for way in ("old", "new"):
                    d = Path(tmp) / f"{way}{r}"
                    if way == "new" and r == a.rounds - 1 and a.out is not None:
                        d = a.out
                    d.mkdir(parents=True, exist_ok=True)
                    cpu, save, wall, png, svg = (
                        _timed(call, way, d, name) if way == "new" or pkg is None
                        else _timed_baseline(call, pkg, d, name))
                    files[way] = (png, svg)
                    best[way] = [min(x, y) for x, y in zip(best[way], (cpu, save, wall),
                                                          strict=True)]
            for way in tot:
                tot[way] = [x + y for x, y in zip(tot[way], best[way], strict=True)]
            old_px, new_px = _pixels(files["old"][0]), _pixels(files["new"][0])
            diff = (f"{np.mean(np.any(old_px != new_px, axis=-1)):.1%}"
                    if old_px.shape == new_px.shape else "size")
            print(row(name, best["old"], best["new"]) + f"{diff:>8}"
                  f"{len(files['old'][0]) / 1e3:>7.0f}{len(files['new'][0]) / 1e3:>5.0f}"
                  f"{len(files['old'][1]) / 1e3:>7.0f}{len(files['new'][1]) / 1e3:>5.0f}",
                  flush=True)
    print(row("total", tot["old"], tot["new"]))

if __name__ == "__main__":
    main()
