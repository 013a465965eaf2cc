"""Analysis commands: ``params``, ``equilibria``, ``simulate``, ``backbone``."""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

import click

from magfin.cli.common import (
    OutPath,
    _floats,
    emit_json,
    force_option,
    inputs_read,
    print_table,
    with_design,
)
from magfin.cli.params import Integer, Number
from magfin.core.errors import MagfinError
from magfin.dynamics.budget import simulate_work, spectral_work
from magfin.dynamics.count_work import amplitudes_work, table_work
from magfin.dynamics.equilibria import analyse, symmetric_summary, travel_limits
from magfin.dynamics.simulate import simulate
from magfin.io.writers import check_file_target, write_file
from magfin.physics.contact import contact_text
from magfin.physics.model import critical_ratio, determinant

if TYPE_CHECKING:
    from magfin.design import Design


def params_dict(design: Design) -> dict[str, Any]:
    """Derived constants of a design, as ``magfin params --json`` prints them.

    Parameters
    ----------
    design : Design
        The design.

    Returns
    -------
    dict of str to Any
        The constants in SI (N/m, s^-2, N m^alpha kg^-1, m, s^-1, kg, Hz).
    """
    model = design.model()
    m = design.mass
    gamma = model.gamma
    lo, hi = model.domain
    dipole = model.is_power_law
    sym = symmetric_summary(model) if dipole else None
    parts = design.mass_parts
    return {
        "name": design.name, "force_law": design.force_law,
        "C": [ci * m for ci in model.c], "K": model.k * m, "mass": m,
        "c": list(model.c), "x": list(model.positions),
        # the exact law has no exponent; C and c are then its far-field (dipole) constants
        "alpha": model.alpha if dipole else None,
        "k": model.k, "gamma": gamma, "damping_ratio": design.damping[1],
        "bias": model.bias,
        "c_over_k": [ci / model.k for ci in model.c],
        "critical_c_over_k": (critical_ratio(hi, model.alpha) if lo == -hi and dipole
                              else None),
        "det_origin": (sym["det_origin"] if sym is not None
                       else float(determinant(model, 0.0)) if lo < 0 < hi else None),
        "contact_distance": design.contact,
        "drag": model.drag,
        **_damping_ratios(design),
        "added_mass": None if parts is None else parts.added,
        "body_mass": None if parts is None else parts.body,
    }


def _damping_ratios(design: Design) -> dict[str, Any]:
    """The model's damping both ways, of gamma_eq = the model's gamma (stated, structural, wake)
    plus the drag's harmonic-balance equivalent at the fluid's reference amplitude and omega_0 =
    sqrt(Det) at the center: ``damping_ratio_paper`` = gamma_eq/(2 sqrt(k)) (the paper's Q;
    ``damping_ratio`` is the Q the design states) and ``damping_ratio_center`` =
    gamma_eq/(2 omega_0) (None without a center)."""
    from magfin.physics.energetics import equivalent_gamma
    from magfin.structure.material_damping import center_frequency

    model = design.model()
    w0 = center_frequency(model.conservative())
    g = model.gamma
    if model.drag and w0 is not None and design.fluid is not None:
        g += float(equivalent_gamma(model.drag, design.fluid.amplitude, w0))
    return {"structural_gamma": design.structural_gamma, "wake_gamma": design.wake_gamma,
            "damping_ratio_paper": g / (2 * math.sqrt(model.k)),
            "damping_ratio_center": None if w0 is None else g / (2 * w0)}


@click.command()
@with_design
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
def params(design: Design, as_json: bool) -> None:
    """Derived model constants of the design (Table 1 of the paper)."""
    d = params_dict(design)
    if as_json:
        emit_json(d)
        return
    rows = [("C (N m^4)", ", ".join(f"{v:.4g}" for v in d["C"])), ("K (N/m)", f"{d['K']:.4g}"),
            ("mass (g)", f"{1e3 * d['mass']:.4g}"),
            ("c = C/m (N m^4/kg)", ", ".join(f"{v:.4g}" for v in d["c"])),
            ("magnets x (mm)", ", ".join(f"{1e3 * v:.4g}" for v in d["x"])),
            ("force law", d["force_law"] if d["alpha"] is None
             else f"{d['force_law']}, alpha = {d['alpha']:g}"),
            ("k = K/m (s^-2)", f"{d['k']:.4g}"),
            ("gamma (s^-1)", f"{d['gamma']:.4g}"), ("damping ratio Q", f"{d['damping_ratio']:.4g}"),
            ("bias (N m^4/kg)", f"{d['bias']:.4g}")]
    if d["critical_c_over_k"] is not None:
        rows.append(("critical c/k (m^5)", f"{d['critical_c_over_k']:.4g}"))
        rows.append(("c/k (m^5)", ", ".join(f"{v:.4g}" for v in d["c_over_k"])))
    print_table(f"magfin params: {design.name}", rows)


@click.command()
@with_design
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
def equilibria(design: Design, as_json: bool) -> None:
    """Fixed points, their stability, the energy barrier and the largest safe amplitude.

    The largest amplitude is the smaller of the separatrix's reach and the contact with a
    magnet (``limited_by`` in the JSON); a center's small-amplitude frequency is in Hz too.
    """
    model = design.model()
    an = analyse(model)
    travel = travel_limits(model, design.contact)
    out = an.to_dict()
    for p, row in zip(an.points, out["equilibria"], strict=True):
        row["frequency_hz"] = math.sqrt(p.det) / (2 * math.pi) if p.det > 0 else None
    if travel is not None:
        out.update(max_amplitude=travel.max_amplitude, amplitude_limits=list(travel.limits),
                   limited_by=travel.limited_by, separatrix_amplitude=travel.separatrix_amplitude,
                   contact_distance=travel.contact_distance)
    if as_json:
        emit_json(out)
        return
    rows = []
    for p in an.points:
        ev = ", ".join(f"{e.real:.4g}{e.imag:+.4g}j" for e in p.eigenvalues)
        hz = f"; {math.sqrt(p.det) / (2 * math.pi):.4g} Hz" if p.det > 0 else ""
        mult = f" (multiplicity {p.multiplicity})" if p.multiplicity > 1 else ""
        rows.append((f"x = {1e3 * p.x:.6g} mm",
                     f"{p.kind}{mult}; Det {p.det:.4g} s^-2{hz}; eig {ev} s^-1"))
    if an.center is None:
        rows.append(("center", "none: the design has no bounded oscillation"))
    else:
        if an.barrier is not None:
            rows.append(("energy barrier (J/kg)", f"{an.barrier:.4g}"))
        if travel is not None:
            why = ("the separatrix" if travel.limited_by == "separatrix" else
                   f"contact with a magnet at {contact_text(travel.contact_distance)}")
            rows.append(("largest safe amplitude (mm)",
                         f"{1e3 * travel.max_amplitude:.4g} (limited by {why})"))
    print_table(f"magfin equilibria: {design.name}", rows)


def _energy_row(model: Any, e0: float, e1: float) -> tuple[str, str]:
    """The energy line of ``simulate``: drift (integration error) for a conservative model,
    the energy the damping and drag took out otherwise (J/kg and relative)."""
    rel = abs(e1 - e0) / max(abs(e0), 1e-300)
    if model.gamma == 0 and model.drag == 0:
        return ("energy drift (rel., integration error)", f"{rel:.3g}")
    return ("energy dissipated (J/kg, by damping and drag)", f"{e0 - e1:.4g} ({rel:.3g} of E(0))")


@click.command("simulate")
@with_design
@click.option("--initial-position", "x0", type=Number(unit="m"), required=True, help="x(0) (m).")
@click.option("--initial-velocity", "v0", type=Number(unit="m/s"), default=0.0, show_default=True,
              help="v(0) (m/s).")
@click.option("--t-end", type=Number(min=0, min_open=True, unit="s"), required=True,
              help="Duration (s), > 0.")
@click.option("--samples", type=Integer(min=2), default=None,
              help="Number of output samples (default: 200 per period, at least 2001).")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
@click.option("--csv", "csv_file", type=OutPath("file path"), default=None,
              help="Write t, x, v, energy as CSV to this file (an existing one is refused "
                   "unless --force).")
@force_option
def simulate_cmd(design: Design, x0: float, v0: float, t_end: float,
                 samples: int | None, as_json: bool, csv_file: Path | None) -> None:
    """Integrate the fin's motion from an initial state (contact and escape reported)."""
    model = design.model()
    simulate_work(model, t_end, samples).check()
    if csv_file is not None:
        check_file_target(csv_file, option="--csv", protect=inputs_read())
    tr = simulate(model, x0, v0, t_end, n_samples=samples, contact_distance=design.contact)
    if csv_file is not None:
        import io

        import numpy as np

        buf = io.StringIO()
        np.savetxt(buf, np.column_stack([tr.t, tr.x, tr.v, tr.energy]), delimiter=",",
                   header="t_s,x_m,v_m_per_s,energy_J_per_kg", comments="")
        write_file(csv_file, buf.getvalue(), option="--csv", protect=inputs_read())
    if as_json:
        emit_json(tr.to_dict())
        return
    if csv_file is None or tr.event is not None:
        ev = tr.event
        rows = [("samples", str(len(tr.t))), ("t end (s)", f"{tr.t[-1]:.6g}"),
                ("x range (mm)", f"{1e3 * tr.x.min():.4g} .. {1e3 * tr.x.max():.4g}"),
                _energy_row(model, tr.energy[0], tr.energy[-1]),
                ("event", "none" if ev is None else
                 f"{ev.kind} at t = {ev.t:.6g} s, x = {1e3 * ev.x:.6g} mm")]
        print_table("magfin simulate", rows)
    if csv_file is not None:
        click.echo(f"{csv_file} ({len(tr.t)} samples: t_s, x_m, v_m_per_s, energy_J_per_kg)")



@click.command("backbone")
@with_design
@click.option("--amplitudes", "amplitude_text", default=None,
              help="Comma-separated release displacements from the center (m), e.g. 1e-3,-2e-3.")
@click.option("--n", "n_points", type=Integer(min=1), default=None,
              help="N amplitudes spread evenly over (0, 0.99] of the separatrix distance on the "
                   "+x side (default 10).")
@click.option("--method", type=click.Choice(["exact", "spectral"]), default="exact",
              show_default=True, help="Quadrature, or the paper's simulated power spectrum.")
@click.option("--t-sim", type=Number(min=0, min_open=True, unit="s"), default=20.0,
              show_default=True,
              help="Record length of the spectral method (s); its resolution is 1/t-sim.")
@click.option("--table", "table_file", type=OutPath("file path"),
              default=None, help="Write the amplitude <-> frequency lookup table (+x side) to this "
                                 "file: JSON if it ends in .json, CSV otherwise (the CSV opens "
                                 "with '# key = value' lines: center, limit, errors); an "
                                 "existing one is refused unless --force.")
@force_option
@click.option("--table-points", type=Integer(min=8), default=256, show_default=True,
              help="Points of the lookup table.")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
def backbone_cmd(design: Design, amplitude_text: str | None, n_points: int | None,
                 method: str, t_sim: float, table_file: Path | None, table_points: int,
                 as_json: bool) -> None:
    """Natural frequency against amplitude of the undamped fin (paper Figs. 3-4)."""
    from magfin.dynamics.backbone import FrequencyTable
    from magfin.dynamics.period import exact_period
    from magfin.dynamics.spectral import spectral_frequency

    model = design.model()
    if amplitude_text is not None and n_points is not None:
        raise MagfinError("--amplitudes/--n", [amplitude_text, n_points],
                          "one of --amplitudes or --n, not both")
    if table_file is not None:
        table_work(table_points).check()
        check_file_target(table_file, option="--table", protect=inputs_read())
        table = FrequencyTable.build(model, table_points)
        write = table.to_json if table_file.suffix.lower() == ".json" else table.to_csv
        path = write(table_file, option="--table", protect=inputs_read())
        if amplitude_text is None and n_points is None:
            if as_json:
                emit_json({"table": str(path), "points": len(table.amplitudes),
                           "error": table.error, "amplitude_error": table.amplitude_error})
            else:
                click.echo(f"{path} ({len(table.amplitudes)} points; interpolation error "
                           f"{table.error:.2g} relative in frequency)")
            return
    if amplitude_text is not None:
        amps = _floats("--amplitudes", amplitude_text, "(m), e.g. 1e-3,-2e-3")
    else:
        an = analyse(model.replace(gamma=0.0))
        if an.amplitude_limits is None:
            raise MagfinError("--n", n_points, "a design with a center bounded by saddles")
        n = 10 if n_points is None else n_points
        amps = [0.99 * an.amplitude_limits[1] * (i + 1) / n for i in range(n)]
    if method == "exact":
        amplitudes_work(len(amps)).check()
        result: Any = exact_period(model, amps)
        rows = [(f"A = {1e3 * p['amplitude']:.6g} mm",
                 f"T = {p['period']:.10g} s, f = {p['frequency_hz']:.10g} Hz")
                for p in result.to_dict()["points"]]
    else:
        spectral_work(model, len(amps), t_sim).check()
        result = spectral_frequency(model, amps, t_sim=t_sim, contact_distance=design.contact)
        rows = [(f"A = {1e3 * p['amplitude']:.6g} mm",
                 f"f = {p['frequency_hz']:.6g} Hz (exact {p['exact_frequency_hz']:.6g}, "
                 f"resolution {result.resolution_hz:.3g})")
                for p in result.to_dict()["points"]]
    if as_json:
        emit_json(result.to_dict())
        return
    print_table(f"magfin backbone ({method}): {design.name}", rows)




@click.command("forces")
@with_design
@click.option("--positions", "positions_text", default=None,
              help="Comma-separated fin positions (m); default 11 over the contact-free range.")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
def forces_cmd(design: Design, positions_text: str | None, as_json: bool) -> None:
    """The magnets' axial force on the fin magnet: exact coaxial cylinders against dipoles."""
    from magfin.studies.forces import contact_free_positions, force_comparison

    xs = (contact_free_positions(design, 11) if positions_text is None
          else _floats("--positions", positions_text, "(m)"))
    try:
        comp = force_comparison(design, xs)
    except MagfinError as exc:
        raise exc.renamed({"positions": "--positions", "magnets": "--design"}) from None
    if as_json:
        emit_json(comp.to_dict())
        return
    rows = []
    for p in comp.to_dict()["points"]:
        err = p["relative_error"]
        rel = "-" if err is None else f"{100 * err:+.2f} %"
        rows.append((f"x = {1e3 * p['x']:.4g} mm", f"exact {1e3 * p['exact']:.5g} mN, dipole "
                     f"{1e3 * p['dipole']:.5g} mN ({rel})"))
    print_table(f"magfin forces: {design.name}", rows)
