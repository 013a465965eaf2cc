"""Drawing and saving the report's figures: CPU-seconds per figure, the old save against the new.

The data of every figure ``magfin reproduce`` draws for the paper's design (Figs. 1-6, the
stability map, the forced response, and the figures of the force-law, controller, water and
tolerance sections) is computed once, by the report's own makers, with each plot function's
arguments recorded as it is called; they are kept in a pickle in the temporary folder
(``--data``; recomputed with ``--recompute``, which takes a few CPU-minutes). Then, for each
figure, in this one process and alternating rounds, the plot function is called and the figure
saved as PNG and SVG

- the old way: ``savefig`` once per format inside magfin's style, as ``write_figure`` did
  before issue 26 (each format lays the figure out and draws it from scratch, PNG at
  compression level 6);
- the new way: :func:`magfin.paper.figures.write_figure`.

Printed per figure: CPU-seconds (``time.process_time``, best of ``--rounds``) and wall
seconds of drawing+saving, old and new, the ratio old/new; then the totals. The machine is
shared, so the CPU-seconds are the measure; wall time is printed for completeness.

Run: .venv/bin/python benchmarks/bench_figures.py [--rounds 3] [--out DIR]
(``--out DIR`` keeps the new PNG/SVG files, to look at them.)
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


def _timed(call: Call, way: str, out_dir: Path, name: str) -> tuple[float, float, bytes, bytes]:
    """Plot and save one figure the old or the new way: CPU-s, wall s, PNG, SVG. The old way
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
        png, svg = (_old_write if way == "old" else _new_write)(fn(*args, **kwargs), out_dir,
                                                                 name)
        cpu, wall = time.process_time() - c0, time.perf_counter() - w0
    finally:
        style.RC = rc
        if powers is not None:
            style.plain_powers = powers
    return cpu, wall, png, svg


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
    parser.add_argument("--src", type=Path, default=None,
                        help="a magfin source folder to run instead (an older commit's src/)")
    a = parser.parse_args()
    if a.src is not None:
        sys.path.insert(0, str(a.src))
    if a.recompute or not a.data.exists():
        print(f"computing the figures' data (once) into {a.data}", flush=True)
        calls = _capture()
        a.data.write_bytes(pickle.dumps(calls))
    calls = pickle.loads(a.data.read_bytes())
    if a.only:
        calls = {k: v for k, v in calls.items() if k in a.only}
    tot = {"old": [0.0, 0.0], "new": [0.0, 0.0]}
    print(f"{'figure':<16}{'old CPU-s':>10}{'new CPU-s':>10}{'ratio':>7}"
          f"{'old wall':>10}{'new wall':>10}{'px diff':>10}{'PNG kB':>9}{'new':>9}"
          f"{'SVG kB':>9}{'new':>9}")
    with tempfile.TemporaryDirectory() as tmp:
        for name, call in calls.items():
            best = {"old": [float("inf")] * 2, "new": [float("inf")] * 2}
            files: dict[str, tuple[bytes, bytes]] = {}
            for r in range(a.rounds):
                for way in ("old", "new"):
                    d = Path(tmp) / f"{way}{r}"
                    if way == "new" and r == a.rounds - 1 and a.out is not None:
                        d = a.out
                    d.mkdir(parents=True, exist_ok=True)
                    cpu, wall, png, svg = _timed(call, way, d, name)
                    files[way] = (png, svg)
                    best[way] = [min(best[way][0], cpu), min(best[way][1], wall)]
            for way in tot:
                tot[way] = [tot[way][i] + best[way][i] for i in range(2)]
            old_px, new_px = _pixels(files["old"][0]), _pixels(files["new"][0])
            same = old_px.shape == new_px.shape
            diff = (f"{np.mean(np.any(old_px != new_px, axis=-1)):.2%}" if same
                    else f"{old_px.shape} vs {new_px.shape}")
            print(f"{name:<16}{best['old'][0]:>10.3f}{best['new'][0]:>10.3f}"
                  f"{best['old'][0] / best['new'][0]:>7.2f}{best['old'][1]:>10.3f}"
                  f"{best['new'][1]:>10.3f}{diff:>10}"
                  f"{len(files['old'][0]) / 1e3:>9.0f}{len(files['new'][0]) / 1e3:>9.0f}"
                  f"{len(files['old'][1]) / 1e3:>9.0f}{len(files['new'][1]) / 1e3:>9.0f}",
                  flush=True)
    print(f"{'total':<16}{tot['old'][0]:>10.3f}{tot['new'][0]:>10.3f}"
          f"{tot['old'][0] / tot['new'][0]:>7.2f}{tot['old'][1]:>10.3f}{tot['new'][1]:>10.3f}")


if __name__ == "__main__":
    main()
