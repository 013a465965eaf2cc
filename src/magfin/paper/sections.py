"""The report's state while it runs, and its sections on the closed loop and the coils.

Each section runs its analysis once and hands the results to everything that needs them: the
closed-loop runs at the paper's damping ratios give the metrics table, the solenoid table (turns
against Q), the turns beside the paper's N in [600, 1000], and Fig. 6.
"""

from __future__ import annotations

import inspect
import math
from typing import Any

import numpy as np

from magfin.control import DEFAULT_AMPLITUDE, DEFAULT_GAINS, PAPER_STARTS, check_amplitude
from magfin.control.defaults import pid_gains
from magfin.core.errors import MagfinError
from magfin.design import Design
from magfin.paper.document import Block, FigureBlock, Heading, Para, TableBlock
from magfin.paper.figures import write_figure
from magfin.paper.remote_steps import Timed
from magfin.paper.run_state import RunState
from magfin.paper.tables import (
    PAPER_DAMPING_RATIOS,
    PAPER_TURNS,
    Assumption,
    to_json,
)
from magfin.paper.worker import Worker
from magfin.studies.solenoid import FILL_FACTOR, TABLE_DAMPING, SolenoidTable

#: The step whose closed-loop runs go to the second process, and what it calls there.
CONTROL_STEP = "closed loop, coils and Fig. 6"
CONTROL_FUNCTION = "magfin.studies.solenoid:turns_versus_damping"

#: Where the report's digest of the backbone table samples it, as fractions of the distance to
#: the separatrix (the CSV holds every point).
DIGEST_FRACTIONS = np.array([0.0, 0.1, 0.25, 0.5, 0.75, 0.9, 0.99, 0.999])


def check_reference_amplitude(run: RunState) -> None:
    """Record in ``run`` whether magfin's reference amplitude fits inside this design's well.

    Parameters
    ----------
    run : RunState
        The running report.
    """
    if run.analysis.center is None:
        return
    try:
        check_amplitude(run.model.replace(gamma=0.0), DEFAULT_AMPLITUDE, run.design.contact)
    except MagfinError:
        from magfin.studies.orbit_sets import bounded_reach

        lim = bounded_reach(run.model, run.design.contact)
        bound = (f"releases from the center stay bounded and clear of the magnets between "
                 f"{1e3 * lim[0]:+.4g} and {1e3 * lim[1]:+.4g} mm")
        run.amplitude_problem = (
            f"The reference amplitude A = {1e3 * DEFAULT_AMPLITUDE:g} mm (magfin's default for "
            f"Fig. 6) lies beyond this design's bounded orbits: {bound}. Fig. 6, the "
            "closed-loop metrics and the coil sizing are left out.")


def trackable(run: RunState) -> bool:
    """Whether the closed loop runs on this design: it has a center and magfin's reference
    amplitude fits inside its well (else the sections that need it say why they are left out).

    Parameters
    ----------
    run : RunState
        The running report.

    Returns
    -------
    bool
    """
    return run.analysis.center is not None and run.amplitude_problem is None


def start_control(run: RunState, worker: Worker) -> None:
    """Submit the closed-loop PID runs and coil sizing to the report's second process (if the
    design can be tracked): they run while the first process draws the figures.

    Parameters
    ----------
    run : RunState
        The running report.
    worker : Worker
        The report's second process.
    """
    if trackable(run):
        worker.call(CONTROL_STEP, CONTROL_FUNCTION, run.design, DEFAULT_AMPLITUDE)


def control_section(run: RunState, pending: Timed | MagfinError | None) -> None:
    """Closed loop at the solenoid table's damping ratios: metrics, coil sizing and Fig. 6.

    ``pending`` is the worker's table (None when the design cannot be tracked).

    Parameters
    ----------
    run : RunState
        The running report.
    pending : Timed, MagfinError or None
        The worker's :class:`~magfin.studies.solenoid.SolenoidTable` (see
        :func:`start_control`), or why the closed loop could not run on this design.
    """
    try:  # the paper's tuning, time-scaled to this plant
        gains = pid_gains(run.model.conservative())
    except MagfinError:  # no center to time-scale to (nothing is controlled then)
        gains = DEFAULT_GAINS
    run.assumptions += [
        Assumption("reference amplitude A of Fig. 6 and the coil sizing",
                   f"{1e3 * DEFAULT_AMPLITUDE:g} mm", "magfin.control.DEFAULT_AMPLITUDE"),
        Assumption("PID gains per unit mass (paper: none)",
                   f"kp = {gains.kp:.4g} s^-2, ki = {gains.ki:.4g} s^-3, kd = {gains.kd:.4g} s^-1",
                   "magfin.control.defaults.pid_gains (the paper design's 300, 0, 150 "
                   "time-scaled to this plant's omega0)"),
        Assumption("initial conditions of Fig. 6 (paper: x(0) = A, 0.5 A, 1.25 A)",
                   ", ".join(f"{s:g} A" for s in PAPER_STARTS) + " at rest",
                   "magfin.control.PAPER_STARTS"),
        Assumption("damping ratios of the coil sizing (paper: N for Q in [0, 0.2], Q = 0.5 "
                   "infeasible)", ", ".join(f"{q:g}" for q in TABLE_DAMPING),
                   "magfin.studies.solenoid.TABLE_DAMPING"),
        Assumption("copper fill factor of the winding (for its cross-section only)",
                   f"{FILL_FACTOR:g}", "magfin.studies.solenoid.FILL_FACTOR"),
    ]
    if isinstance(pending, MagfinError):
        run.figures["fig6"] = f"the closed loop could not run on this design: {pending}"
        return
    if pending is None:
        run.figures["fig6"] = (
            "it needs a center, and this design has none" if run.analysis.center is None else
            f"the reference amplitude A = {1e3 * DEFAULT_AMPLITUDE:g} mm lies beyond this "
            "design's bounded orbits")
        return
    table = pending.value
    runs = table.rows[0].runs
    run.assumptions.append(Assumption("duration of each closed-loop run",
                                      f"{runs[0].t[-1]:.4g} s "
                                      f"({runs[0].t[-1] / runs[0].reference.period:.3g} "
                                      "reference periods)", "magfin.control.run_pid default"))
    _control_tables(run, table)
    # Fig. 6 is drawn from these same runs (the ends of the paper's damping range), as the "fig6"
    # maker would compute them, instead of integrating them a second time.
    from magfin.paper.figures import fig6_from_rows

    drawn = fig6_from_rows([(r.damping_ratio, r.runs) for r in table.rows
                            if r.damping_ratio in PAPER_DAMPING_RATIOS])
    for p in write_figure(drawn.figure, run.folder, "fig6"):
        run.files[p.name] = "Fig. 6: Actuated system"
    run.write("fig6.json", to_json(drawn.data), "Fig. 6: the data drawn (SI units)")
    run.figure_says["fig6"] = drawn.says
    run.figures["fig6"] = None


def _control_tables(run: RunState, table: SolenoidTable) -> None:
    metrics = []
    for row in table.rows:
        for r in row.runs:
            d = r.to_dict()
            metrics.append({"damping_ratio": row.damping_ratio,
                            "start_over_amplitude": (d["initial_position"] - d["center"])
                            / d["amplitude"], **{k: v for k, v in d.items() if k != "gains"}})
    run.table("control", metrics, "closed-loop tracking and effort per run")
    sizing = table.summary()
    run.table("solenoid", sizing, "coil turns, resistance and power against Q")
    # compared with the paper: its own method (eq. 11 at the peak-force point)
    run.turns = {r.damping_ratio: r.sizing.turns_paper_dipole for r in table.rows}
    run.winding_turns = {r.damping_ratio: (r.sizing.turns_safe, r.sizing.turns_steady)
                         for r in table.rows}
    header = ("Q", "x(0)/A", "f (Hz)", "RMS error last (mm)", "max error last (mm)",
              "peak force (mN)", "x at peak (mm)", "work/cycle (uJ)", "settling (s)")
    body = tuple((f"{m['damping_ratio']:g}", f"{m['start_over_amplitude']:.3g}",
                  f"{m['frequency_hz']:.5g}", f"{1e3 * m['rms_error_last']:.3g}",
                  f"{1e3 * m['max_error_last']:.3g}", f"{1e3 * m['max_control_force']:.3g}",
                  f"{1e3 * m['x_at_max_force']:.3g}", f"{1e6 * m['work_per_cycle']:.3g}",
                  "not settled" if m["settling_time"] is None else f"{m['settling_time']:.3g}")
                 for m in metrics)
    g = table.gains
    blocks: list[Block] = [
        Heading("Closed loop: the paper's PID with the frequency lookup"),
        Para(f"Reference x_d = x* + A cos(omega t + phi) with A = {1e3 * table.amplitude:g} mm, "
             "omega the natural frequency at A, phi from the initial state; gains "
             f"kp = {g.kp:g} s^-2, ki = {g.ki:g} s^-3, kd = {g.kd:g} s^-1. 'Last' is the final "
             f"{table.rows[0].runs[0].metrics.last_periods} reference periods (steady state)."),
        TableBlock(header, body, "Tracking and effort per run", "control.csv"),
        Heading("Solenoid: turns against damping"),
        Para("Turns per coil for the current limit. \"Paper's eq.\" is the paper's method: its "
             "eq. (11) for F_m (a point-dipole coil of magfin's assumed mean radius) at the point "
             "of peak control force; this is the number compared with the paper's N in "
             "[600, 1000] for Q in [0, 0.2]. The other columns are magfin's real winding "
             "(magfin.hardware.winding: uniform current density over the coil's cross-section, "
             "force on "
             "the fin magnet by the charge model): the fewest turns of the design's window that "
             "deliver the force at every instant (start-up included), and over the steady orbit "
             "alone (the start-up left to a driver that saturates), with the resistance, "
             "voltage and Joule power of each. The paper calls Q = 0.5 infeasible."),
        TableBlock(("Q", "N, paper's eq.", "N, real winding", "N, steady orbit",
                    "peak force (mN)", "R (Ohm)", "peak V (V)", "Joule power (mW)",
                    "steady: R (Ohm), V (V), P (mW)"),
                   tuple((f"{s['damping_ratio']:g}", f"{s['turns_paper_dipole']:.0f}",
                          f"{s['turns_safe']:.0f}", f"{s['turns_steady']:.0f}",
                          f"{1e3 * s['max_force']:.3g}", f"{s['resistance']:.4g}",
                          f"{s['peak_voltage']:.3g}", f"{1e3 * s['joule_power_mean']:.3g}",
                          f"{s['steady_resistance']:.4g}, {s['steady_peak_voltage']:.3g}, "
                          f"{1e3 * s['steady_joule_power_mean']:.3g}") for s in sizing),
                   "Coil sizing", "solenoid.csv"),
        *turns_explanation(run.design, table),
    ]
    run.sections["control"] = blocks


def turns_explanation(design: Design, table: SolenoidTable) -> list[Block]:
    """Why magfin's turns are what they are: the gains, the start-up kick that sets the peak
    force, and (an inverse calculation) the coil that would give the paper's 600-1000 turns.

    Parameters
    ----------
    design : Design
        The design.
    table : SolenoidTable
        The coil sizing.

    Returns
    -------
    list of Block
    """
    g = table.gains
    first = table.rows[0]
    kick = max(design.mass * g.kp * abs(float(r.x_d[0] - r.x[0])) for r in first.runs)
    peak = first.sizing.max_force
    is_kick = math.isclose(kick, peak, rel_tol=0.02)
    same = [r.damping_ratio for r in table.rows
            if math.isclose(r.sizing.turns_paper_dipole, first.sizing.turns_paper_dipole,
                            rel_tol=1e-9)]
    text = [f"The gains kp = {g.kp:g} s^-2, ki = {g.ki:g} s^-3, kd = {g.kd:g} s^-1 are magfin's "
            "(the paper gives none), chosen by the sweep in benchmarks/bench_control.py on the "
            "paper's design: kd cancels the damping (the force needed is in phase with the "
            "velocity) without a kick at a start at rest; a larger kp only raises the start-up "
            "kick; ki adds a slow mode and no offset to remove."]
    if is_kick:
        text.append(
            f"At Q = {first.damping_ratio:g} the peak force {1e3 * peak:.3g} mN is the start-up "
            f"kick m kp |x_d(0) - x(0)| = {design.mass:g} kg x {g.kp:g} s^-2 x "
            f"{1e3 * kick / (design.mass * g.kp):.3g} mm = {1e3 * kick:.3g} mN of the start "
            "farthest from the reference, not the steady orbit's demand"
            + (": so N (peak-force point) is the same at Q = " + ", ".join(f"{q:g}" for q in same)
               + ", which hides the paper's 'more damping, more turns'; the steady-orbit "
               "column shows it." if len(same) > 1 else "."))
    n0 = first.sizing.turns_paper_dipole
    r = first.sizing.coil_radius
    lo, hi = PAPER_TURNS
    text.append(
        f"Inverse calculation (not a run: N scales as 1/(coil turn area) at a fixed force): the "
        f"paper's N in [{lo:g}, {hi:g}] at Q = {first.damping_ratio:g} would need a mean winding "
        f"radius of {1e3 * r * math.sqrt(n0 / hi):.3g} to {1e3 * r * math.sqrt(n0 / lo):.3g} mm "
        f"instead of {1e3 * r:g} mm with these gains"
        + (f", or, with this coil, a peak force {lo / n0:.2g} to {hi / n0:.2g} of magfin's, "
           f"e.g. kp scaled to {g.kp * lo / n0:.3g} to {g.kp * hi / n0:.3g} s^-2 if the kick "
           "still set the peak (tracking would change)" if is_kick else "") + ".")
    return [Para(t) for t in text]


def backbone_section(run: RunState) -> None:
    """The frequency lookup table (CSV, JSON) on each side of the center, and a digest of it.

    Parameters
    ----------
    run : RunState
        The running report.
    """
    from magfin.dynamics.backbone import FrequencyTable

    if run.analysis.center is None:
        return
    if run.analysis.amplitude_limits is None:
        run.sections["backbone"] = [
            Heading("Backbone: natural frequency against amplitude"),
            Para("This design has no saddles (its magnets repel or are too weak to hold the fin): "
                 "every orbit stays bounded until the fin meets a magnet, so the lookup table, "
                 "which runs from the center to the separatrix, is not built. `magfin backbone "
                 "--amplitudes ...` gives the exact period at any amplitude short of contact.")]
        return
    # one side suffices when the well is symmetric; otherwise each side has its own backbone
    sides = (1,) if run.model.is_symmetric else (1, -1)
    blocks: list[Block] = [Heading("Backbone: natural frequency against amplitude")]
    for side in sides:
        table = FrequencyTable.build(run.model, side=side)
        stem = "backbone" if side > 0 else "backbone_negative"
        table.to_csv(run.folder / f"{stem}.csv")
        table.to_json(run.folder / f"{stem}.json")
        where = "towards +x" if side > 0 else "towards -x"
        run.files[f"{stem}.csv"] = f"frequency lookup table {where} (CSV)"
        run.files[f"{stem}.json"] = f"frequency lookup table {where} (JSON)"
        f0 = table.frequencies_hz[0]
        picks = np.unique(np.searchsorted(np.abs(table.amplitudes),
                                          np.abs(table.limit) * DIGEST_FRACTIONS))
        blocks += [
            Para(f"Exact periods of the undamped orbits released at rest {where} from the "
                 f"center x* = {1e3 * table.center:.4g} mm, up to the separatrix at "
                 f"{1e3 * table.limit:+.4g} mm; {table.amplitudes.size} points, interpolated to "
                 f"{table.error:.1e} relative (measured between the points). The paper's "
                 "controller reads its frequency off this curve (the inset of Fig. 4); magfin's "
                 "uses the exact backbone, which the table interpolates."),
            TableBlock(("amplitude (mm)", "fraction of the separatrix distance",
                        "frequency (Hz)", "f/f(0)"),
                       tuple((f"{1e3 * table.amplitudes[i]:+.4g}",
                              f"{table.amplitudes[i] / table.limit:.3g}",
                              f"{table.frequencies_hz[i]:.5g}",
                              f"{table.frequencies_hz[i] / f0:.4g}") for i in picks),
                       "A few rows of the table", f"{stem}.csv")]
    run.sections["backbone"] = blocks


#: The report's figures beyond the paper's: file stem -> (title, what is drawn).
DYNAMICS_FIGURES: dict[str, tuple[str, str]] = {
    "stability_map": (
        "Stability map",
        "regions of fixed points (shaded; legend by their kinds) in (a) the half gap x0 (mm) and "
        "c/k (mm^5), the magnets scaled together; (b) the fin's thickness (mm) and x0 (mm), the "
        "beam's stiffness and mass following; (c) unequal magnets Delta c/c and a solenoid bias "
        "b/c. Fold curves solid, pitchfork curves dashed, both by two-parameter continuation "
        "(magfin.studies.stabilitymap); the closed-form c/k = x0^5/8 dotted over (a) for a "
        "symmetric "
        "design; the design itself a star."),
    "forced_response": (
        "Forced response",
        "steady amplitude (half peak-to-peak, mm) of the fin driven by F0 cos(2 pi f t) on its "
        "magnet against the drive frequency f (Hz), for three F0, by shooting and continuation "
        "in f (magfin.dynamics.forced): stable orbits solid, unstable dashed, folds as circles, "
        "the "
        "jumps at them as dotted arrows; the backbone of the free oscillations (exact period, "
        "magfin.dynamics.period) grey, the largest bounded release dotted."),
}


def dynamics_section(run: RunState) -> None:
    """The stability map and the forced response, and what they mean for a designer.

    The map is drawn for any design with two magnets next to the fin (without a center it
    shows where one would be); the forced response needs a center, and is left out (with the
    reason) without one.

    Parameters
    ----------
    run : RunState
        The running report.
    """
    from magfin.paper.figures import DRAW
    from magfin.studies.maps import RASTER, REPORT_GRID
    from magfin.studies.response_curves import (
        ASSUMED_DAMPING_RATIO,
        FREQUENCY_SPAN,
        PEAK_FRACTIONS,
        STEP,
    )

    blocks: list[Block] = [Heading("Stability map and forced response")]
    says: dict[str, str] = {}
    for name, (title, drawn) in DYNAMICS_FIGURES.items():
        blocks.append(Heading(title, 3))
        if name == "forced_response" and run.analysis.center is None:
            run.figures[name] = "it needs a center to oscillate about, and this design has none"
            blocks.append(Para(f"Not drawn: {run.figures[name]}.", note=True))
            continue
        try:
            made = DRAW[name](run.design)
        except MagfinError as exc:
            run.figures[name] = f"it does not apply to this design: it needs {exc.allowed}"
            blocks.append(Para(f"Not drawn: {run.figures[name]}.", note=True))
            continue
        for p in write_figure(made.figure, run.folder, name):
            run.files[p.name] = title
        run.write(f"{name}.json", to_json(made.data), f"{title}: the data drawn (SI units)")
        run.figures[name] = None
        run.figure_says[name] = says[name] = made.says
        blocks.append(FigureBlock(name, f"magfin: {drawn}"))
    if says:
        text = "What this means for a designer. "
        if "forced_response" in says:
            text += says["forced_response"] + " "
        if "stability_map" in says:
            text += ("The stability map says how far the design is from losing the center "
                     "altogether: " + says["stability_map"])
        blocks.append(Para(text.strip()))
    run.sections["dynamics"] = blocks
    run.assumptions += [
        Assumption("grid of the stability maps (regions; the curves are continued)",
                   f"{REPORT_GRID} x {REPORT_GRID} fixed-point searches a panel, shaded on "
                   f"{RASTER} x {RASTER} pixels between the curves", "magfin.studies.maps"),
        Assumption("damping of the forced response when the design states none",
                   f"Q = {ASSUMED_DAMPING_RATIO:g}",
                   "magfin.studies.response_curves.ASSUMED_DAMPING_RATIO"),
        Assumption("drive forces of the forced response",
                   "linear peaks of " + ", ".join(f"{f:g}" for f in PEAK_FRACTIONS)
                   + " of the largest bounded release, two digits",
                   "magfin.studies.response_curves.PEAK_FRACTIONS"),
        Assumption("drive frequencies of the forced response",
                   f"{FREQUENCY_SPAN[0]:g} (or 0.75 of the damped linear peak, if lower) to "
                   f"{FREQUENCY_SPAN[1]:g} of the small-amplitude natural frequency, "
                   f"continuation step {STEP:g}",
                   "magfin.studies.response_curves.FREQUENCY_SPAN, STEP"),
    ]


def _default(fn: Any, name: str) -> Any:
    """The default of parameter ``name`` of ``fn``: the value the figure makers use."""
    return inspect.signature(fn).parameters[name].default


def figure_assumptions() -> list[Assumption]:
    """The choices behind Figs. 2-5 that the paper leaves open, read from the functions that
    make them.

    Returns
    -------
    list of Assumption
    """
    from magfin.studies.branches import fig5_data
    from magfin.studies.orbit_sets import fig3_data, fig4_data
    from magfin.studies.portraits import FIG2_RATIO_FACTORS

    ratios = ", ".join("the design's own" if f is None else f"{f:g}x critical"
                       for f in FIG2_RATIO_FACTORS)
    amps = ", ".join(f"{1e3 * a:g} mm" for a in _default(fig3_data, "amplitudes"))
    return [
        Assumption("c/k of the three cases of Fig. 2 (critical: x0^5/8)", ratios,
                   "magfin.studies.portraits.FIG2_RATIO_FACTORS"),
        Assumption("initial conditions of Figs. 3 and 4 (released at rest from the center)",
                   amps, "magfin.dynamics.backbone.fig3_data / fig4_data amplitudes"),
        Assumption("length of the undamped runs drawn in Fig. 3",
                   f"{_default(fig3_data, 't_end'):g} s",
                   "magfin.studies.orbit_sets.fig3_data t_end"),
        Assumption("record length of the power spectra of Fig. 4 (resolution 1/T)",
                   f"{_default(fig4_data, 't_sim'):g} s, Hann window, peak interpolation",
                   "magfin.dynamics.backbone.fig4_data t_sim"),
        Assumption("spectral points in the inset of Fig. 4",
                   f"{_default(fig4_data, 'inset_points')} up to 0.97 of the separatrix distance",
                   "magfin.dynamics.backbone.fig4_data inset_points"),
        Assumption("range of Fig. 5", f"Delta c/c and the bias b/c from 0 to "
                   f"{_default(fig5_data, 'overshoot'):g}x the value at which the center "
                   "annihilates with a saddle (Delta c of both signs), "
                   f"{_default(fig5_data, 'n')} points", "magfin.studies.branches.fig5_data"),
    ]
