"""``magfin tolerance``: a design built many times with manufacturing spreads."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import click

from magfin.cli.common import (
    OutPath,
    connect_timeout_option,
    emit_json,
    force_option,
    inputs_read,
    print_table,
    with_design,
)
from magfin.cli.params import Integer, Number
from magfin.core.errors import MagfinError

if TYPE_CHECKING:
    from magfin.design import Design


@click.command("tolerance")
@with_design
@click.option("--spread", "spreads", multiple=True, required=True,
              help="NAME=SIGMA, repeatable: a standard deviation of a design parameter, a "
                   "fraction of its value (0.03 is 3 %) except positions (x0, x1, x2, "
                   "magnets.position, fin.magnet_position: metres). Names: magnets.remanence, "
                   "magnets.radius, magnets.length, magnets.position (each magnet next to the "
                   "fin on its own), fin.thickness, fin.width, fin.length, fin.youngs_modulus, "
                   "fin_magnet.*, mass, k, c, x0, x1, x2, c1, c2.")
@click.option("--samples", type=Integer(min=2), default=20_000, show_default=True,
              help="Builds drawn (the budget MAGFIN_MAX_SAMPLES applies).")
@click.option("--seed", type=Integer(min=0), default=0, show_default=True,
              help="Seed of the draws.")
@click.option("--distribution", type=click.Choice(["normal", "uniform"]), default="normal",
              show_default=True, help="normal, or uniform on +-SIGMA sqrt(3) (same std).")
@click.option("--sampling", type=click.Choice(["random", "sobol", "halton"]), default="random",
              show_default=True, help="Pseudo-random, or scrambled Sobol/Halton points.")
@click.option("--amplitude", type=Number(unit="m"), default=None,
              help="Release displacement A from the center (m): adds frequency_hz at A and, for "
                   "every build, the coil turns that hold the steady orbit of amplitude A "
                   "within the current limit under an ideal bang-bang force (the least that "
                   "holds it against damping and drag; 0 without losses), with Sobol indices.")
@click.option("--turns-samples", type=Integer(min=1), default=32, show_default=True,
              help="Builds whose turns are also computed with the paper's PID start-up "
                   "(turns_pid, the check of the steady-orbit turns; each run ~0.7 s).")
@click.option("--sensitivity/--no-sensitivity", default=True, show_default=True,
              help="First-order and total Sobol indices of each spread.")
@click.option("--sensitivity-samples", type=Integer(min=2), default=2**15, show_default=True,
              help="Rows of the Saltelli matrices A and B (at most --samples).")
@click.option("--out", "out", type=OutPath("path ending in .nc"), default=None,
              help="Write every sample (inputs, outputs) as a netCDF dataset; refused if it "
                   "exists unless --force.")
@click.option("--plot", "plot", type=OutPath("path ending in .png"), default=None,
              help="Write the quantiles' convergence with the sample size (PNG).")
@click.option("--scheduler", default="local", show_default=True,
              help="Where the builds are evaluated: local (this process, vectorised), "
                   "processes (a pool on all cores), dask (a local cluster) or "
                   "tcp://HOST:PORT (a running Dask scheduler), in chunks of 50,000 builds.")
@connect_timeout_option
@force_option
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
def tolerance_cmd(design: Design, spreads: tuple[str, ...], samples: int, seed: int,
                  distribution: str, sampling: str, amplitude: float | None,
                  turns_samples: int, sensitivity: bool, sensitivity_samples: int,
                  out: Path | None, plot: Path | None, scheduler: str, connect_timeout: float,
                  as_json: bool) -> None:
    """Yield, quantiles and Sobol indices of f0, saddles, barrier under manufacturing spreads.

    Any design the one path builds: attracting or repelling magnets, a coil bias, a lopsided
    design (a center and its saddles may be absent; saddle quantiles are over the builds that
    have them, with their count). Builds impossible as a whole (the fin inside a magnet or
    against its winding at rest, a magnet wider than the bore) are counted in builds_failed
    per reason. The exact law takes radius and length spreads (a bank of tables, seconds to
    build). The magpylib law takes the remanences, the mass, the beam and the positions (its
    nominal tables scaled and moved) and the fixed magnets' radius and length (a bank of
    magpylib tables, ~3.4 s each). Spreads no bank follows (the fin magnet's size under
    magpylib, three shape spreads on one magnet under the exact law) go build by build through
    the one path (~7 s and ~60 ms a build). The CPU time of these is estimated and checked
    against MAGFIN_MAX_TOLERANCE_SECONDS before the work starts.
    """
    from magfin.io.writers import check_file_target
    from magfin.studies.schedulers import check_scheduler, scheduler_client
    from magfin.studies.tolerance import tolerance, tolerance_work
    from magfin.studies.tolerance_dimensions import dimensions
    from magfin.studies.tolerance_sampling import parse_spreads

    # every check before any work: the outputs, the spreads, the budget
    if out is not None:
        if out.suffix != ".nc":
            raise MagfinError("--out", str(out), "a path ending in .nc (netCDF)")
        check_file_target(out, option="--out", protect=inputs_read())
    if plot is not None:
        if plot.suffix != ".png":
            raise MagfinError("--plot", str(plot), "a path ending in .png")
        check_file_target(plot, option="--plot", protect=inputs_read())
        if out is not None and plot.resolve() == out.resolve():
            raise MagfinError("--plot", str(plot), "a path other than --out's")
    check_scheduler(scheduler)
    parsed = parse_spreads(spreads)
    dims = dimensions(design, parsed)
    tolerance_work(samples, len(dims), len(parsed), sensitivity=sensitivity,
                   sensitivity_samples=min(samples, sensitivity_samples),
                   turns_samples=turns_samples if amplitude is not None else 0)
    from magfin.cli.common import busy

    with busy(f"magfin tolerance: {samples} builds"), \
            scheduler_client(scheduler, connect_timeout) as client:
        result = tolerance(design, parsed, samples=samples, seed=seed, sampling=sampling,
                           distribution=distribution, amplitude=amplitude,
                           turns_samples=turns_samples, sensitivity=sensitivity,
                           sensitivity_samples=sensitivity_samples, client=client)
        other = None
        if plot is not None:
            # the same study with the other kind of points, for the comparison in the figure
            other = tolerance(design, parsed, samples=samples, seed=seed,
                              sampling="random" if sampling != "random" else "sobol",
                              distribution=distribution, sensitivity=False, client=client)
    d = result.to_dict()
    d["scheduler"] = scheduler
    d["out"] = d["plot"] = None
    if out is not None:
        from magfin.io.datasets import write_dataset

        d["out"] = str(write_dataset(result.to_dataset(), out, option="--out"))
    if plot is not None:
        d["plot"] = str(_write_plot(result, other, plot))
    if as_json:
        emit_json(d)
        return
    _table(design, d)


def _write_plot(result: Any, other: Any, path: Path) -> Path:
    import io

    from magfin.io.writers import write_file
    from magfin.plotting.style import style
    from magfin.plotting.tolerance_figs import plot_convergence
    from magfin.studies.tolerance_result import convergence

    fig = plot_convergence(convergence(result), None if other is None else convergence(other))
    buf = io.BytesIO()
    with style():
        fig.savefig(buf, format="png")
    return write_file(path, buf.getvalue(), option="--plot")


def _table(design: Design, d: dict[str, Any]) -> None:
    rows = [("builds", f"{d['samples']} ({d['sampling']}, {d['distribution']}, seed "
                       f"{d['seed']})"),
            ("yield (center), 95 % interval", f"{d['yield']:.4f} [{d['yield_ci'][0]:.4f}, "
                                              f"{d['yield_ci'][1]:.4f}]"),
            ("builds refused by the design path", str(d["builds_failed"]))]
    rows += [(f"  refused: {why}", str(n)) for why, n in d["failed_reasons"].items()]
    scale = {"Hz": (1.0, "Hz"), "m": (1e3, "mm"), "J/kg": (1e3, "mJ/kg"), "1": (1.0, "")}
    for q, row in d["quantiles"].items():
        f, unit = scale[d["units"][q]]
        vals = ", ".join("-" if row[p] is None else f"{f * row[p]:.5g}"
                         for p in ("0.05", "0.5", "0.95"))
        rows.append((f"{q} 5/50/95 % ({unit or '-'}), {row['count']} builds", vals))
    for q, by in d["sensitivity"].items():
        for name, ix in by.items():
            rows.append((f"Sobol {q} <- {name} (first, total)",
                         f"{ix['first']:.3f}, {ix['total']:.3f}"))
    for key in ("out", "plot"):
        if d[key]:
            rows.append((key, d[key]))
    print_table(f"magfin tolerance: {design.name}", rows)
