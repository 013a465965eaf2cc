"""The exported law as it would run: the C module in a discrete-time loop with magfin's plant.

Every ``dt = 1/sample_rate`` the compiled law (:class:`~magfin.firmware.build.CController`)
reads the plant's position, and its force command is held over the sample (a zero-order hold);
between samples the plant, :func:`magfin.physics.model.rhs` with the held force over the mass, is
integrated by scipy's ``solve_ivp`` (DOP853, rtol 1e-10). The law sees only the positions: its
velocity (and the energy law's energy) is its own estimate. :func:`compare_with_continuous` sets
the run beside the continuous-time law of :mod:`magfin.control` (exact velocity, force updated
continuously) on the same figures: the steady amplitude (half peak-to-peak over the last
periods, each extreme refined by the parabola through its sample and the two beside it) and the
peak force (start-up included). :func:`sample_rate_study` repeats it over sample rates, in double
and in float. Both export the law unclipped by default (``clip_current=False``): the continuous
law's force is ideal, and the comparison is of the sampling alone.
"""

from __future__ import annotations

import math
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from magfin.core.errors import MagfinError, check_finite
from magfin.design import Design
from magfin.firmware.build import CController, build_controller
from magfin.firmware.export import DEFAULT_SAMPLE_RATE, ControllerExport, export_controller

FloatArray = NDArray[np.float64]

#: The sample rates of the study (Hz).
DEFAULT_RATES = (200.0, 500.0, 1000.0, 2000.0, 5000.0)

#: The integrator's relative tolerance between samples.
RTOL = 1e-10


def steady_amplitude(t: FloatArray, x: FloatArray, period: float, last_periods: int) -> float:
    """Half peak-to-peak of x (m) over the last ``last_periods`` periods (s) of ``t`` (s).

    The peak and the trough are the largest and smallest of the turning points inside the
    window, each refined by the parabola through its sample and its two neighbours (error
    ~ (omega dt)^4), so that neither a coarse sampling (200 Hz on a 2 Hz orbit: the samples
    miss the extreme by (omega dt)^2/8) nor a window that ends on a rising edge reads the orbit
    short; with no turning point inside, the samples' own extremes.

    Parameters
    ----------
    t, x : ndarray
        Uniform sample times (s) and positions (m).
    period : float, s
        The reference period (s).
    last_periods : int
        How many periods at the end count.

    Returns
    -------
    float, m
    """
    from magfin.control.metrics import last_window

    idx = np.nonzero(last_window(t, period, last_periods))[0]
    k = idx[(idx > 0) & (idx < len(x) - 1)]
    y0, y1, y2 = x[k - 1], x[k], x[k + 1]
    tops = (y1 >= y0) & (y1 > y2)
    bottoms = (y1 <= y0) & (y1 < y2)
    curv = y0 - 2 * y1 + y2
    turn = (tops | bottoms) & (curv != 0)
    if not (np.any(turn & tops) and np.any(turn & bottoms)):
        return float(np.ptp(x[idx])) / 2
    vertex = y1[turn] - (y2[turn] - y0[turn]) ** 2 / (8 * curv[turn])
    is_top = tops[turn]
    return 0.5 * (float(np.max(vertex[is_top])) - float(np.min(vertex[~is_top])))


@dataclass(frozen=True)
class DiscreteRun:
    """One run of the compiled law in the sampled loop.

    Parameters
    ----------
    t : ndarray, s
        Sample times (s).
    x, v : ndarray
        The plant's position (m) and velocity (m/s) at the samples.
    force : ndarray, N
        The command (N) computed at each sample and held until the next.
    current : ndarray, A
        ``magfin_current`` after each step (A).
    sample_rate : float
        Hz.
    precision : str
        The build, ``double`` or ``float``.
    amplitude : float, m
        Steady amplitude (m, :func:`steady_amplitude`); NaN if the fin touched a magnet.
    reference_amplitude : float, m
        A (m).
    contact_time : float or None, s
        When the fin left the contact-free range (s); None if it did not.
    """

    t: FloatArray
    x: FloatArray
    v: FloatArray
    force: FloatArray
    current: FloatArray
    sample_rate: float
    precision: str
    amplitude: float
    reference_amplitude: float
    contact_time: float | None

    @property
    def amplitude_error(self) -> float:
        """amplitude / A - 1 (signed)."""
        return self.amplitude / self.reference_amplitude - 1

    @property
    def max_force(self) -> float:
        """Peak |force| over the run (N)."""
        return float(np.max(np.abs(self.force)))

    def to_dict(self) -> dict[str, Any]:
        """The run's figures as plain JSON data.

        Returns
        -------
        dict of str to Any
            sample_rate (Hz), precision, amplitude (m), amplitude_error (-), max_force (N),
            max_current (A), contact_time (s).
        """
        return {"sample_rate": self.sample_rate, "precision": self.precision,
                "amplitude": self.amplitude, "amplitude_error": self.amplitude_error,
                "max_force": self.max_force, "max_current": float(np.max(np.abs(self.current))),
                "contact_time": self.contact_time}


def run_discrete(design: Design, law: CController, export: ControllerExport, x0: float, *,
                 v0: float = 0.0, periods: float = 10.0, last_periods: int = 3,
                 rtol: float = RTOL, one_step: bool = True) -> DiscreteRun:
    """The compiled law on the design's plant, sampled every ``export.dt``, force held.

    Parameters
    ----------
    design : Design
        The plant (its model and mass).
    law : CController
        The compiled law (its state is reset first).
    export : ControllerExport
        What it was compiled from: the sample period, the reference, the contact range.
    x0, v0 : float
        The start (m, m/s).
    periods, last_periods : float, int
        Duration, and the periods at its end over which the amplitude is taken, in periods.
    rtol : float
        ``solve_ivp``'s relative tolerance between samples (absolute: rtol A and rtol A omega).
    one_step : bool
        As :class:`magfin.firmware.held_force.HeldForce`: one plain-float DOP853 step per
        period where it is accepted (False: ``solve_ivp`` for every period).

    Returns
    -------
    DiscreteRun
    """
    from magfin.firmware.held_force import HeldForce

    model, mass = design.model(), design.mass
    dt = export.dt
    period = 2 * math.pi / export.omega
    n = max(1, math.ceil(check_finite("periods", periods, positive=True) * period / dt))
    if last_periods * period > n * dt:
        raise MagfinError("periods", periods, f"at least last_periods = {last_periods}")
    a = export.amplitude
    step = HeldForce(model, dt, rtol, (rtol * a, rtol * a * export.omega), one_step=one_step,
                     sample_rate=export.sample_rate)
    lo, hi = export.x_range
    t = np.arange(n + 1, dtype=np.float64) * dt
    xs, vs, fs, cs = (np.full(n + 1, np.nan) for _ in range(4))
    y = np.array([float(x0), float(v0)])
    law.init()
    contact = None
    last = n
    for k in range(n + 1):
        xs[k], vs[k] = y
        f = law.step(float(y[0]))
        fs[k], cs[k] = f, law.current()
        if k == n:
            break
        y = step(y, f / mass)
        if not lo < y[0] < hi:
            contact, last = float(t[k + 1]), k
            break
    keep = slice(0, last + 1)
    t, xs, vs, fs, cs = t[keep], xs[keep], vs[keep], fs[keep], cs[keep]
    amp = (float("nan") if contact is not None
           else steady_amplitude(t, xs, period, last_periods))
    precision = "float" if law.precision == "float" else "double"
    return DiscreteRun(t, xs, vs, fs, cs, export.sample_rate, precision, amp, a, contact)


@dataclass(frozen=True)
class ContinuousFigures:
    """The continuous-time law's figures (:func:`magfin.control.controllers.run_controller`).

    Parameters
    ----------
    amplitude : float, m
        Steady amplitude (m, :func:`steady_amplitude` on its samples).
    max_force : float, N
        Peak |force| (N), start-up included.
    reference_amplitude : float, m
        A (m).
    """

    amplitude: float
    max_force: float
    reference_amplitude: float

    @property
    def amplitude_error(self) -> float:
        """amplitude / A - 1 (signed)."""
        return self.amplitude / self.reference_amplitude - 1

    def to_dict(self) -> dict[str, Any]:
        """The figures as plain JSON data.

        Returns
        -------
        dict of str to float
            amplitude (m), amplitude_error (-), max_force (N).
        """
        return {"amplitude": self.amplitude, "amplitude_error": self.amplitude_error,
                "max_force": self.max_force}


def continuous_figures(design: Design, controller: str, amplitude: float, x0: float, *,
                       periods: float = 10.0, last_periods: int = 3, rtol: float = 1e-10,
                       **params: Any) -> ContinuousFigures:
    """The continuous-time law's steady amplitude and peak force from (x0, 0).

    Parameters
    ----------
    design : Design
        The plant.
    controller : str
        The law's name.
    amplitude : float, m
        A (m).
    x0 : float, m
        The start (m), at rest.
    periods, last_periods : float, int
        Duration and steady window in reference periods.
    rtol : float
        DOP853's relative tolerance.
    **params : Any
        The law's parameters.

    Returns
    -------
    ContinuousFigures
    """
    from magfin.control.controllers import run_controller

    run = run_controller(controller, design.model(), amplitude, x0, mass=design.mass,
                         periods=periods, last_periods=last_periods,
                         contact_distance=design.contact, rtol=rtol, **params)
    amp = steady_amplitude(run.t, run.x, run.reference.period, last_periods)
    return ContinuousFigures(amp, float(np.max(np.abs(design.mass * run.F_c))), amplitude)


@dataclass(frozen=True)
class Comparison:
    """A sampled run of the compiled law beside the continuous law.

    Parameters
    ----------
    discrete, continuous : DiscreteRun, ContinuousFigures
        The compiled law's run, and the continuous law's figures.
    """

    discrete: DiscreteRun
    continuous: ContinuousFigures

    @property
    def amplitude_difference(self) -> float:
        """(sampled - continuous) amplitude, as a fraction of the continuous one."""
        return self.discrete.amplitude / self.continuous.amplitude - 1

    @property
    def force_difference(self) -> float:
        """(sampled - continuous) peak force, as a fraction of the continuous one."""
        return self.discrete.max_force / self.continuous.max_force - 1

    def to_dict(self) -> dict[str, Any]:
        """The comparison as plain JSON data.

        Returns
        -------
        dict of str to Any
            The sampled run's figures, the continuous ones and the relative differences (-).
        """
        return {**self.discrete.to_dict(), "continuous": self.continuous.to_dict(),
                "amplitude_vs_continuous": self.amplitude_difference,
                "max_force_vs_continuous": self.force_difference}


@dataclass(frozen=True)
class SampleRateStudy:
    """The compiled law against the sample rate, in double and float, beside the continuous law.

    Parameters
    ----------
    controller : str
        The law's name.
    design_name : str
        The design's name.
    damping_ratio : float or None
        The design's Q (None if its damping is given as gamma).
    amplitude, initial_position : float, m
        A, and the start, at rest (m).
    continuous : ContinuousFigures
        The continuous law's figures.
    runs : tuple of DiscreteRun
        One per (rate, precision).
    """

    controller: str
    design_name: str
    damping_ratio: float | None
    amplitude: float
    initial_position: float
    continuous: ContinuousFigures
    runs: tuple[DiscreteRun, ...]

    def rates(self, precision: str) -> FloatArray:
        """The sample rates (Hz) run in ``precision``.

        Parameters
        ----------
        precision : str
            "double" or "float".

        Returns
        -------
        ndarray, Hz
        """
        return np.array([r.sample_rate for r in self.runs if r.precision == precision])

    def figures(self, precision: str) -> tuple[FloatArray, FloatArray]:
        """Steady amplitude (m) and peak force (N) per rate in ``precision``.

        Parameters
        ----------
        precision : str
            "double" or "float".

        Returns
        -------
        amplitude : ndarray, m
        max_force : ndarray, N
        """
        rs = [r for r in self.runs if r.precision == precision]
        return (np.array([r.amplitude for r in rs]), np.array([r.max_force for r in rs]))

    def to_dict(self) -> dict[str, Any]:
        """The study as plain JSON data.

        Returns
        -------
        dict of str to Any
        """
        return {"controller": self.controller, "design": self.design_name,
                "damping_ratio": self.damping_ratio, "amplitude": self.amplitude,
                "initial_position": self.initial_position,
                "continuous": self.continuous.to_dict(),
                "runs": [{**r.to_dict(), "amplitude_vs_continuous":
                          r.amplitude / self.continuous.amplitude - 1} for r in self.runs]}


def compare_with_continuous(design: Design, controller: str, amplitude: float, folder: Path, *,
                            sample_rate: float = DEFAULT_SAMPLE_RATE,
                            precision: str = "double", x0: float | None = None,
                            periods: float = 10.0, last_periods: int = 3,
                            continuous: ContinuousFigures | None = None,
                            clip_current: bool = False, **params: Any) -> Comparison:
    """Export, compile in ``folder``, run sampled, and set beside the continuous law.

    Parameters
    ----------
    design : Design
        The plant.
    controller : str
        The law's name (:data:`magfin.firmware.export.SUPPORTED`).
    amplitude : float, m
        A (m).
    folder : Path
        Where the C module and its library are built.
    sample_rate : float, Hz
        Samples per second (Hz).
    precision : str
        ``double`` or ``float``.
    x0 : float or None, m
        The start (m), at rest; default x* + A.
    periods, last_periods : float, int
        Duration and steady window in reference periods.
    continuous : ContinuousFigures or None
        The continuous law's figures if at hand (they do not depend on the rate).
    clip_current : bool
        Clip the C law's force to the coils' current limit (False: ideal, as the continuous law).
    **params : Any
        The law's parameters.

    Returns
    -------
    Comparison
        The compiled law's sampled run beside the continuous law's figures.
    """
    ex = export_controller(design, controller, amplitude, sample_rate=sample_rate,
                           clip_current=clip_current, **params)
    start = ex.center + ex.amplitude if x0 is None else x0
    law = build_controller(ex, folder, precision)
    run = run_discrete(design, law, ex, start, periods=periods, last_periods=last_periods)
    cont = continuous if continuous is not None else continuous_figures(
        design, controller, amplitude, start, periods=periods, last_periods=last_periods,
        **params)
    return Comparison(run, cont)


def sample_rate_study(design: Design, controller: str, amplitude: float, *,
                      rates: Sequence[float] = DEFAULT_RATES,
                      precisions: Sequence[str] = ("double", "float"),
                      x0: float | None = None, periods: float = 10.0, last_periods: int = 3,
                      velocity_cutoff: float | None = None, clip_current: bool = False,
                      **params: Any) -> SampleRateStudy:
    """The compiled law at each sample rate and precision, and the continuous law.

    Needs a C compiler (:func:`magfin.firmware.build.find_compiler`); builds in a temporary
    folder. About 150 us of integration per sample: 10 periods of the paper's design at the
    default rates take ~15 s.

    Parameters
    ----------
    design : Design
        The plant.
    controller : str
        The law's name.
    amplitude : float, m
        A (m).
    rates : sequence of float, Hz
        Sample rates (Hz), each > 0.
    precisions : sequence of str
        Builds to run: ``double`` and/or ``float``.
    x0 : float or None, m
        The start (m), at rest; default x* + A.
    periods, last_periods : float, int
        Duration and steady window in reference periods.
    velocity_cutoff : float or None, Hz
        The velocity low-pass's corner (Hz); None for none.
    clip_current : bool
        As :func:`compare_with_continuous`.
    **params : Any
        The law's parameters.

    Returns
    -------
    SampleRateStudy
        One sampled run per (rate, precision), and the continuous law's figures.
    """
    rates = [check_finite("rates", r, positive=True, unit="Hz") for r in rates]
    if not rates:
        raise MagfinError("rates", [], "one or more sample rates (Hz)")
    runs = []
    start = None
    with tempfile.TemporaryDirectory(prefix="magfin-firmware-") as tmp:
        for i, rate in enumerate(rates):
            ex = export_controller(design, controller, amplitude, sample_rate=rate,
                                   velocity_cutoff=velocity_cutoff,
                                   clip_current=clip_current, **params)
            start = ex.center + ex.amplitude if x0 is None else x0
            for p in precisions:
                law = build_controller(ex, Path(tmp) / f"{i}-{p}", p)
                runs.append(run_discrete(design, law, ex, start, periods=periods,
                                         last_periods=last_periods))
    assert start is not None
    cont = continuous_figures(design, controller, amplitude, start, periods=periods,
                              last_periods=last_periods, **params)
    return SampleRateStudy(controller, design.name, design.damping_ratio, amplitude, start,
                           cont, tuple(runs))
