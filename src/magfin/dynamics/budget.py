"""Work budgets: every command's request is estimated and refused before the work starts.

Each ``*_work`` function turns a request (a model, a duration, a number of samples or points)
into a :class:`Work` estimate: integrator steps, output samples, table points and memory.
:meth:`Work.check` compares it with :class:`Limits` and raises one
:class:`~magfin.core.errors.MagfinError` naming the option to change and the limit, e.g.::

    --t-end = 1000000000.0 is not allowed: expected a request within the steps budget: 2.9e+11
    integrator steps estimated (2.9e+02 steps/s over 1e+09 s, set mostly by --k = 439.3) > 5e+06;
    lower it or raise MAGFIN_MAX_STEPS

(``magfin simulate --t-end 1e9 --samples 2001`` on the paper's design, one line in the CLI.)

The estimates are deliberately simple and err on the large side:

* steps of DOP853: :data:`STEPS_PER_PERIOD` per period of the fastest oscillation the model can
  have (sqrt of the spring plus the magnets' stiffness at the rest position, taken with absolute
  values, and the PID's sqrt(kp) and ki**(1/3)), plus :data:`STEPS_PER_DECAY` steps per unit of
  decay rate times time (gamma t, kd t): an explicit integrator's step is held near its
  stability limit by a stiff decay, whatever the accuracy asked for.
  Both were measured on the paper's design: 37 to 44 DOP853 steps per period of sqrt(k) at rtol
  1e-12 (10 s and 100 s runs); 1.07 steps per unit gamma t (gamma = 1e3 s^-1, 5 s) and 1.58 per
  unit kd t (PID with kd = 1e3 s^-1).
* memory: :data:`BYTES_PER_SAMPLE` per output sample (the arrays of a run and its JSON), and
  :data:`BYTES_PER_POINT` per table point (measured: 131 MB peak for 100,000 points).

Limits (module constants, each raised by an environment variable of the same name, e.g.
``MAGFIN_MAX_STEPS=1e8 magfin simulate ...``): :data:`MAX_STEPS`, :data:`MAX_SAMPLES`,
:data:`MAX_POINTS`, :data:`MAX_MEMORY`, and for the commands whose work is counted in other
units :data:`MAX_MAP_POINTS` (``stability-map`` grid cells), :data:`MAX_FREQUENCIES`
(``response``), :data:`MAX_EVALUATIONS` (``optimize``'s designs) and
:data:`MAX_ENERGY_RATIO` (a start's kinetic energy against the potential over the gap, for
``sweep``). The estimates of the commands counted in points are in
:mod:`magfin.dynamics.count_work`, the start-speed check in :mod:`magfin.dynamics.start_speed`.
At about 0.15 ms per step (the paper's design on one
core) and an estimate about twice the steps taken, the default step budget admits runs of up to
about six minutes (``simulate --t-end 10000`` on the paper's design: 2.9e6 estimated).
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from magfin.core.errors import MagfinError
from magfin.physics.model import Model

#: Integrator steps per command (all runs together); env ``MAGFIN_MAX_STEPS``.
MAX_STEPS = 5_000_000
#: Output samples of one record (simulate, a spectral record, a control run);
#: env ``MAGFIN_MAX_SAMPLES``.
MAX_SAMPLES = 2_000_000
#: Table points or amplitudes per command; env ``MAGFIN_MAX_POINTS``.
MAX_POINTS = 100_000
#: Estimated memory per command (bytes); env ``MAGFIN_MAX_MEMORY``.
MAX_MEMORY = 2 * 2**30
#: Grid cells of one ``stability-map`` (each a fixed-point analysis, ~20 ms on this 2-core
#: machine: the default is about three minutes); env ``MAGFIN_MAX_MAP_POINTS``.
MAX_MAP_POINTS = 10_000
#: Drive frequencies one ``response`` reports (each a Newton correction on the traced curve,
#: ~20 ms, at every crossing); env ``MAGFIN_MAX_FREQUENCIES``.
MAX_FREQUENCIES = 1_000
#: Designs one ``optimize`` may evaluate, estimated from ``--max-iterations`` (each an exact
#: period and, for the power objective, a PID run: ~40 ms; the default is about three
#: minutes); env ``MAGFIN_MAX_EVALUATIONS``.
MAX_EVALUATIONS = 5_000
#: A start's kinetic energy per unit mass v^2/2 may be at most this many times the span of the
#: potential over the contact-free gap (:func:`start_speed_limit`); env
#: ``MAGFIN_MAX_ENERGY_RATIO``.
MAX_ENERGY_RATIO = 1e12
#: The speed of light (m/s): the model is Newtonian, and no start may be faster, whatever
#: MAGFIN_MAX_ENERGY_RATIO says.
SPEED_OF_LIGHT = 299_792_458.0

#: DOP853 steps per period of the fastest oscillation (measured 37-44 on the paper's design).
STEPS_PER_PERIOD = 50.0
#: DOP853 steps per unit of (decay rate x time) for a stiff decay (measured 1.07 and 1.58).
STEPS_PER_DECAY = 2.0
#: Memory per output sample (bytes): about ten float64 arrays and a JSON list entry per field.
BYTES_PER_SAMPLE = 256.0
#: Memory per lookup-table point (bytes): 131 MB measured for 100,000 points, rounded up.
BYTES_PER_POINT = 1500.0

_ENV = {"steps": "MAGFIN_MAX_STEPS", "samples": "MAGFIN_MAX_SAMPLES",
        "points": "MAGFIN_MAX_POINTS", "memory": "MAGFIN_MAX_MEMORY",
        "map_points": "MAGFIN_MAX_MAP_POINTS", "frequencies": "MAGFIN_MAX_FREQUENCIES",
        "evaluations": "MAGFIN_MAX_EVALUATIONS", "energy_ratio": "MAGFIN_MAX_ENERGY_RATIO"}
_UNIT = {"steps": "integrator steps", "samples": "samples", "points": "points",
         "memory": "bytes", "map_points": "grid points", "frequencies": "frequencies",
         "evaluations": "design evaluations"}
#: The quantities a :class:`Work` estimates, in the order :meth:`Work.check` tests them.
_CHECKED = ("samples", "points", "map_points", "frequencies", "evaluations", "steps", "memory")


@dataclass(frozen=True)
class Limits:
    """The budget a command may use.

    Parameters
    ----------
    steps : float
        Integrator steps, all runs together.
    samples : float
        Output samples of one record.
    points : float
        Table points or amplitudes.
    memory : float, bytes
        Estimated memory (bytes).
    map_points : float
        Grid cells of a stability map.
    frequencies : float
        Drive frequencies of a response.
    evaluations : float
        Designs an optimization evaluates.
    energy_ratio : float
        Largest ratio of a start's kinetic energy to the potential's span over the gap.
    """

    steps: float = MAX_STEPS
    samples: float = MAX_SAMPLES
    points: float = MAX_POINTS
    memory: float = MAX_MEMORY
    map_points: float = MAX_MAP_POINTS
    frequencies: float = MAX_FREQUENCIES
    evaluations: float = MAX_EVALUATIONS
    energy_ratio: float = MAX_ENERGY_RATIO

    def __post_init__(self) -> None:
        for name in _ENV:
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | float) or not v > 0:
                raise MagfinError(_ENV[name], v, "a number > 0")

    @classmethod
    def from_env(cls, env: Mapping[str, str] | None = None) -> Limits:
        """The default limits, each replaced by its environment variable where set.

        Parameters
        ----------
        env : mapping of str to str or None
            The environment to read (``MAGFIN_MAX_STEPS`` ...); None: ``os.environ``.

        Returns
        -------
        Limits
        """
        env = os.environ if env is None else env
        vals: dict[str, float] = {}
        for name, var in _ENV.items():
            text = env.get(var)
            if text is None or not text.strip():
                continue
            try:
                v = float(text)
            except ValueError:
                raise MagfinError(var, text, "a number > 0, e.g. 1e8") from None
            if not math.isfinite(v) or v <= 0:
                raise MagfinError(var, text, "a finite number > 0, e.g. 1e8")
            vals[name] = v
        return cls(**vals)

    def to_dict(self) -> dict[str, float]:
        """The limits by field name, in their units (memory in bytes).

        Returns
        -------
        dict of str to float
        """
        return {k: getattr(self, k) for k in _ENV}


@dataclass(frozen=True)
class Work:
    """An estimate of what a request costs, and which option drives each part.

    Parameters
    ----------
    steps, samples, points, memory : float
        Estimated integrator steps, output samples (largest record), table points and bytes.
    map_points, frequencies, evaluations : float
        Stability-map grid cells, response frequencies and optimizer evaluations.
    blame : mapping of str to (str, Any, str)
        Quantity -> (option, value, why) to name when that quantity is over its limit.
    """

    steps: float = 0.0
    samples: float = 0.0
    points: float = 0.0
    memory: float = 0.0
    map_points: float = 0.0
    frequencies: float = 0.0
    evaluations: float = 0.0
    blame: Mapping[str, tuple[str, Any, str]] = field(default_factory=dict)

    def to_dict(self) -> dict[str, float]:
        """The estimates by field name (memory in bytes), without ``blame``.

        Returns
        -------
        dict of str to float
        """
        return {q: getattr(self, q) for q in ("steps", "samples", "points", "memory",
                                              "map_points", "frequencies", "evaluations")}

    def check(self, limits: Limits | None = None) -> Work:
        """Return ``self`` if within ``limits`` (default :meth:`Limits.from_env`), else raise.

        Parameters
        ----------
        limits : Limits or None

        Returns
        -------
        Work

        Raises
        ------
        MagfinError
            Naming the option that drives the first quantity over its limit.
        """
        lim = Limits.from_env() if limits is None else limits
        for q in _CHECKED:
            est, cap = getattr(self, q), getattr(lim, q)
            if not est <= cap:  # also catches NaN
                option, value, why = self.blame.get(q, ("request", None, ""))
                raise MagfinError(option, value, f"a request within the "
                                  f"{q.replace('_', ' ')} budget: {est:.2g} {_UNIT[q]} "
                                  f"estimated{why} > {cap:.3g}; lower it or raise {_ENV[q]}")
        return self


def _exp(log_value: float) -> float:
    return math.inf if log_value > 700 else math.exp(log_value)


def rate_terms(model: Model, *, kp: float = 0.0, ki: float = 0.0, kd: float = 0.0,
               gamma_option: str = "--gamma") -> dict[str, tuple[float, float]]:
    """Integrator steps per second of simulated time, by the option that causes them.

    Parameters
    ----------
    model : Model
        Model constants per unit mass (k in s^-2, c in N m^alpha kg^-1, positions in m).
    kp, ki, kd : float
        PID gains per unit mass (s^-2, s^-3, s^-1).
    gamma_option : str
        Name for the damping's option (``"--damping-ratio"`` in ``solenoid``).

    Returns
    -------
    dict
        Option -> (steps per second, the option's value).
    """
    tau = 2 * math.pi
    # log of sum alpha |c_i| / |x_i|**(alpha+1), in logs so that 1e300 or alpha = 1e6 cannot
    # overflow or divide by zero
    logs = [math.log(model.alpha * abs(c)) - (model.alpha + 1) * math.log(abs(x))
            for c, x in zip(model.c, model.positions, strict=True) if c != 0]
    magnets = _exp(max(logs) + math.log(len(logs))) if logs else 0.0
    return {
        "--k": (math.sqrt(abs(model.k)) / tau * STEPS_PER_PERIOD, model.k),
        "--c": (math.sqrt(magnets) / tau * STEPS_PER_PERIOD, max(map(abs, model.c))),
        "--kp": (math.sqrt(abs(kp)) / tau * STEPS_PER_PERIOD, kp),
        "--ki": (abs(ki) ** (1 / 3) / tau * STEPS_PER_PERIOD, ki),
        gamma_option: (abs(model.gamma) * STEPS_PER_DECAY, model.gamma),
        "--kd": (abs(kd) * STEPS_PER_DECAY, kd),
    }


def _steps(terms: Mapping[str, tuple[float, float]], duration: float, duration_option: str,
           duration_given: bool) -> tuple[float, tuple[str, Any, str]]:
    rate = sum(r for r, _ in terms.values())
    driver = max(terms, key=lambda k: terms[k][0])
    steps = duration * rate
    why = f" ({rate:.2g} steps/s over {duration:.3g} s, set mostly by {driver} = " \
          f"{terms[driver][1]:.4g})"
    if duration_given:
        return steps, (duration_option, duration, why)
    return steps, (driver, terms[driver][1], why)


def default_simulate_samples(model: Model, t_end: float) -> float:
    """Samples ``magfin simulate`` records without ``--samples``: 200 per small-amplitude period,
    at least 2001 (the rule in :func:`magfin.dynamics.simulate.simulate`).

    Parameters
    ----------
    model : Model
        Model constants per unit mass (the period is 2 pi/sqrt(k), k in s^-2).
    t_end : float, s
        Duration of the run.

    Returns
    -------
    float
        Number of samples.
    """
    w = math.sqrt(max(model.k, 1e-300))
    return max(2001.0, math.floor(200 * t_end * w / (2 * math.pi)) + 1.0)


def simulate_work(model: Model, t_end: float, n_samples: int | None = None, *,
                  t_end_option: str = "--t-end", samples_option: str = "--samples") -> Work:
    """``magfin simulate``: one DOP853 run of ``t_end`` (s) with ``n_samples`` outputs.

    Parameters
    ----------
    model : Model
    t_end : float, s
    n_samples : int or None
    t_end_option, samples_option : str

    Returns
    -------
    Work
    """
    samples = default_simulate_samples(model, t_end) if n_samples is None else float(n_samples)
    steps, step_blame = _steps(rate_terms(model), t_end, t_end_option, True)
    s_blame = ((samples_option, n_samples, "") if n_samples is not None else
               (t_end_option, t_end, f" (200 per period by default; pass {samples_option})"))
    return Work(steps=steps, samples=samples, memory=samples * BYTES_PER_SAMPLE,
                blame={"steps": step_blame, "samples": s_blame, "memory": s_blame})


def spectral_work(model: Model, n_amplitudes: int, t_sim: float, *,
                  frequency_hz: float | None = None, t_sim_option: str = "--t-sim") -> Work:
    """``backbone --method spectral``: one record of ``t_sim`` (s) per amplitude.

    Parameters
    ----------
    model : Model
        Model constants per unit mass.
    n_amplitudes : int
        Amplitudes, one record each.
    t_sim : float, s
        Duration of each record.
    frequency_hz : float or None, Hz
        The small-amplitude frequency f0 that sets the sample rate ``max(64, 64 f0)`` of
        :func:`magfin.dynamics.backbone.spectral_frequency`; None: an upper estimate from
        :func:`rate_terms`.
    t_sim_option : str
        The option blamed in messages.

    Returns
    -------
    Work
    """
    terms = rate_terms(model)
    if frequency_hz is None:
        frequency_hz = (terms["--k"][0] + terms["--c"][0]) / STEPS_PER_PERIOD
    fs = max(64.0, 64.0 * frequency_hz)
    n = t_sim * fs
    steps, _ = _steps(terms, t_sim, t_sim_option, True)
    why = f" ({n_amplitudes} records of {n:.3g} samples)"
    blame = (t_sim_option, t_sim, why)
    return Work(steps=steps * n_amplitudes, samples=n, points=float(n_amplitudes),
                memory=n * BYTES_PER_SAMPLE + n_amplitudes * n / 2 * 8.0,
                blame={"steps": blame, "samples": blame, "memory": blame,
                       "points": ("--amplitudes", n_amplitudes, "")})


def control_work(model: Model, t_end: float | None, period: float, *, kp: float, ki: float,
                 kd: float, periods: float = 10.0, samples_per_period: int = 400,
                 runs: int = 1, t_end_option: str = "--t-end",
                 gamma_option: str = "--gamma") -> Work:
    """``magfin control`` (and each ``solenoid`` run): PID runs of ``t_end`` (s).

    Parameters
    ----------
    model : Model
        Model constants (damping included).
    t_end : float or None, s
        Duration (s), or None for ``periods`` reference periods (the default of
        :func:`magfin.control.run_pid`).
    period : float, s
        Reference period (s).
    kp, ki, kd : float
        PID gains per unit mass (s^-2, s^-3, s^-1).
    periods, samples_per_period : float, int
        As in :func:`magfin.control.run_pid`.
    runs : int
        Runs of this kind (the initial positions of ``solenoid``).
    t_end_option, gamma_option : str
        The options blamed for the steps and for the damping, in messages.

    Returns
    -------
    Work
    """
    given = t_end is not None
    duration = periods * period if t_end is None else t_end
    samples = math.ceil(duration / period * samples_per_period) + 1.0
    terms = rate_terms(model, kp=kp, ki=ki, kd=kd, gamma_option=gamma_option)
    steps, blame = _steps(terms, duration, t_end_option, given)
    s_blame = (t_end_option, t_end, f" ({samples_per_period} per reference period of "
                                    f"{period:.3g} s)")
    return Work(steps=steps * runs, samples=samples, memory=samples * BYTES_PER_SAMPLE,
                blame={"steps": blame, "samples": s_blame, "memory": s_blame})


def solenoid_work(model: Model, damping_ratios: Sequence[float], n_starts: int,
                  t_end: float | None, period: float, *, kp: float, ki: float,
                  kd: float) -> Work:
    """``magfin solenoid``: a PID run per damping ratio Q (gamma = 2 Q sqrt(k)) and start.

    Parameters
    ----------
    model : Model
        Model constants per unit mass (its gamma is replaced by each Q's).
    damping_ratios : sequence of float
        The damping ratios Q (dimensionless).
    n_starts : int
        Initial positions, one run each per Q.
    t_end : float or None, s
        Duration of a run, or None for the default reference periods (:func:`control_work`).
    period : float, s
        Reference period.
    kp, ki, kd : float
        PID gains per unit mass (s^-2, s^-3, s^-1).

    Returns
    -------
    Work
        Steps summed over the runs; samples and memory of the largest run.
    """
    total = Work()
    w0 = math.sqrt(abs(model.k))
    for q in damping_ratios:
        w = control_work(model.replace(gamma=2 * abs(q) * w0), t_end, period, kp=kp, ki=ki,
                         kd=kd, runs=n_starts, gamma_option="--damping-ratios")
        blame = dict(total.blame or w.blame)
        if w.steps >= total.steps:
            option, value, why = w.blame["steps"]
            # the damping enters as gamma; the user typed Q
            blame["steps"] = (option, q if option == "--damping-ratios" else value, why)
        total = Work(steps=total.steps + w.steps, samples=max(total.samples, w.samples),
                     memory=max(total.memory, w.memory), blame=blame)
    return total


class IntegrationError(MagfinError):
    """The integrator could not advance (too stiff, or a step budget reached): never a silently
    short trajectory.

    Parameters
    ----------
    t : float, s
        Time the integrator reached.
    t_end : float, s
        Time it was asked to reach.
    message : str
        The integrator's reason.
    """

    def __init__(self, t: float, t_end: float, message: str) -> None:
        super().__init__("integration", f"stopped at t = {t:.6g} s of {t_end:.6g} s",
                         f"a run the integrator can complete ({message}); a very stiff design "
                         "(large k, gamma or gains) needs a shorter t_end or milder values")
