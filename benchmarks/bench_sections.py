"""CPU-seconds and wall time of the report's expensive sections (data only, no drawing).

Sections, on the paper's design (``paper_design()``): the stability map
(:func:`magfin.studies.maps.stability_figure`), the forced response
(:func:`magfin.studies.response_curves.response_figure`), Fig. 4
(:func:`magfin.studies.orbit_sets.fig4_data`), Fig. 5's continuations
(:func:`magfin.studies.branches.fig5_data`). Each is timed once from a cleared fixed-point cache
(as a fresh ``magfin reproduce`` meets it). Where the old way is still callable in this process
it is timed beside (Fig. 4's whole-record simulation, ``record="simulate"``; the map's grid by
:func:`~magfin.studies.stabilitymap.region_label` per cell) and the ratio printed.

``--against REV`` also runs the same sections under the source tree of git revision REV (``git
archive`` into a temporary directory, a subprocess with that ``src`` first on the path) and
prints the CPU ratio of each section against it::

    PYTHONPATH=src python benchmarks/bench_sections.py
    PYTHONPATH=src python benchmarks/bench_sections.py --against 6ea5882

CPU-seconds (``time.process_time``) are what to compare on a shared machine; wall time is shown
for completeness.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tarfile
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parent.parent


def timed(fun: Callable[[], Any]) -> tuple[float, float, Any]:
    """CPU-seconds, wall seconds and result of one call, from a cleared fixed-point cache."""
    from magfin.dynamics.equilibria import analyse

    analyse.cache_clear()
    c0, w0 = time.process_time(), time.perf_counter()
    out = fun()
    return time.process_time() - c0, time.perf_counter() - w0, out


def sections() -> dict[str, Callable[[], Any]]:
    """The sections' data computations on the paper's design."""
    from magfin.design.files import paper_design
    from magfin.studies.branches import fig5_data
    from magfin.studies.maps import stability_figure
    from magfin.studies.orbit_sets import fig4_data, figure_amplitudes
    from magfin.studies.response_curves import response_figure

    design = paper_design()
    model = design.model()

    def fig4() -> Any:
        amps = figure_amplitudes(model, design.contact)
        return fig4_data(model, amps, contact_distance=design.contact)

    return {"stability map": lambda: stability_figure(design),
            "forced response": lambda: response_figure(design),
            "fig4": fig4,
            "fig5 continuation": lambda: fig5_data(model)}


def old_ways() -> dict[str, tuple[Callable[[], Any], Callable[[], Any]]]:
    """(new, old) pairs still callable in this tree."""
    from magfin.design.files import paper_design
    from magfin.studies.maps import scaled
    from magfin.studies.orbit_sets import fig4_data, figure_amplitudes
    from magfin.studies.stabilitymap import _grid_labels, region_label

    design = paper_design()
    model = design.model()
    amps = figure_amplitudes(model, design.contact)
    m0 = model.replace(gamma=0.0)
    grid = [scaled(m0, s, g) for s in np.linspace(0.1, 4.7, 9) for g in np.linspace(0.7, 1.3, 9)]
    return {
        "fig4 (record='simulate')": (
            lambda: fig4_data(model, amps, contact_distance=design.contact),
            lambda: fig4_data(model, amps, contact_distance=design.contact, record="simulate")),
        "map grid, panel (a) cells": (lambda: _grid_labels(grid),
                                      lambda: [region_label(m) for m in grid]),
    }


def run_sections() -> dict[str, tuple[float, float]]:
    """CPU and wall seconds of each section."""
    out = {}
    for name, fun in sections().items():
        cpu, wall, _ = timed(fun)
        out[name] = (cpu, wall)
    return out


def against(rev: str) -> dict[str, tuple[float, float]]:
    """The sections' times under the source tree of git revision ``rev`` (a subprocess)."""
    with tempfile.TemporaryDirectory() as tmp:
        tar = Path(tmp) / "src.tar"
        subprocess.run(["git", "-C", str(ROOT), "archive", "-o", str(tar), rev, "src"],
                       check=True)
        with tarfile.open(tar) as tf:
            tf.extractall(tmp, filter="data")
        env = dict(os.environ, PYTHONPATH=str(Path(tmp) / "src"))
        res = subprocess.run([sys.executable, __file__, "--json"], env=env, check=True,
                             capture_output=True, text=True)
    return {k: tuple(v) for k, v in json.loads(res.stdout).items()}  # type: ignore[misc]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--json", action="store_true", help="print the section times as JSON only")
    ap.add_argument("--against", metavar="REV", help="also time the sections at git revision REV")
    args = ap.parse_args()
    import magfin.studies.maps  # imports outside the timings
    import magfin.studies.orbit_sets
    import magfin.studies.response_curves  # noqa: F401

    now = run_sections()
    if args.json:
        print(json.dumps(now))
        return
    base = against(args.against) if args.against else {}
    print(f"{'section':28s} {'CPU s':>8s} {'wall s':>8s}" + (
        f" {'CPU s @' + args.against:>16s} {'ratio':>7s}" if base else ""))
    for name, (cpu, wall) in now.items():
        line = f"{name:28s} {cpu:8.3f} {wall:8.3f}"
        if name in base:
            line += f" {base[name][0]:16.3f} {base[name][0] / cpu:7.1f}x"
        print(line)
    print("\nold ways still callable, same process (CPU s):")
    for name, (new, old) in old_ways().items():
        cn, _, _ = timed(new)
        co, _, _ = timed(old)
        print(f"{name:28s} new {cn:7.3f}  old {co:7.3f}  ratio {co / cn:6.1f}x")


if __name__ == "__main__":
    main()
