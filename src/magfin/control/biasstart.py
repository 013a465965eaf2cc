"""Start the oscillation with the coil's bias current instead of a kick (the paper's conclusion).

The paper's conclusion proposes "using the instability of the center to initiate motion, by
forcing the system through its bifurcation". With the solenoid pair a constant current adds the
bias acceleration (per unit mass, the same law as :attr:`magfin.physics.model.Model.bias`)::

    u = b(t) G(x),   G(x) = 1/|x - x_l|**alpha + 1/|x - x_r|**alpha

which moves the center: the biased fixed points solve ``F(x) + b G(x) = 0`` (F the unbiased
force), so the bias that holds the center at x is ``b(x) = -F(x) / G(x)`` (:func:`bias_for_center`).
Ramped slowly (a smooth step over ``ramp_time``, many periods of the well), the fin follows the
moving center quasi-statically; released (b -> 0 over ``release_time``, short against a period)
it is at rest at x* + A with the unbiased field, i.e. on the natural orbit of amplitude A, with
no kick. After the release the energy law (:func:`magfin.control.energy.energy_pump`) holds the
orbit against the damping.

b(x) grows from 0 at x* to a maximum ``b_fold`` at ``x_fold`` (:func:`fold_bias`): there the
biased center meets the biased saddle coming in from the right and both annihilate (the "bias"
family's fold, :func:`magfin.studies.continuation.continue_fixed_points`). On the paper's design
the fold is at 1.70 mm, so A = 2 mm cannot be reached by moving the center: it takes going through
the bifurcation. Two release modes, chosen by the amplitude (``mode="auto"``):

``"center"`` (A below the fold's reach)
    ramp to ``b(x* + A)`` and release at the end of the ramp (by time). Adiabatic: the released
    amplitude is the biased center's displacement, to the residual of the ramp.
``"fold"`` (A at or beyond the fold's reach)
    ramp to ``(1 + overshoot) b_fold``, just past the fold: the center vanishes and the fin slides
    off through the fold's bottleneck towards +x, slowly at first. The release is triggered when
    the fin's unbiased energy ``v^2/2 + V(x)``, plus the work the bias will still do while it
    decays (``b G(x) v release_time / 2``), first reaches ``E* = V(x* + A)``, the energy of the
    target orbit; the bias then decays linearly over ``release_time``. This is the paper's
    "through the bifurcation": the center's instability (the fold) does the start, the bias
    only takes the fin there.

The internal state is the release progress s (0 before, 1 after; it grows at 1/release_time
once triggered), so the latch survives the energy's later dips under damping. The output is
``(1 - s) b(t) G(x) + s u_hold(x, v)``.

The start-up force is the bias force ``m b G(x)``, at most ``m |F(x)|`` along the quasi-static
path (the net spring-and-magnet force, which the magnets largely cancel), and its work is the
potential energy the fin gains, ``m (V(x* + A) - V(x*))`` at Q = 0, plus the release overshoot.

Measured on the paper's design, A = 2 mm, defaults (8-period ramp, 0.02-period release,
overshoot 0.02), 20 periods, against the PID from the paper's 0.5 A start (10 periods):

========= =============== ======================= ====================== ===============
Q, law    peak force (mN) peak |u / G| (N m^4/kg) start-up work (J)      amplitude error
========= =============== ======================= ====================== ===============
0 bias    27.09           1.108e-9                3.043e-5 (0-3.51 s)    -1e-7
0 PID     25.29           1.359e-9                2.041e-5 (2 periods)   -5.1e-4
0.1 bias  27.23           1.111e-9                3.096e-5 (0-3.71 s)    -4e-6
0.1 PID   25.29           1.359e-9                1.247e-4 (2 periods)   -2.7e-2
========= =============== ======================= ====================== ===============

The PID's work is net (its gross, ``int |P| dt``, is 7.21e-5 J at Q = 0: it pushes and
brakes); the bias's is gross and net alike. The bias needs 7 % more peak force than the PID's
kick (the force to hold the fin near the fold, ``m |F(x_fold)|`` = 24.2 mN, grows while it
slides to the release at ~1.98 mm; overshoot 0.005 gives 26.8 mN), but 18 % less peak coil
current: the current is ``|u| / (c_s G(x))`` and the bias acts where G is large, near the
magnet, the PID's kick at x* + A/2 where it is smaller (a PID started from rest at the center
needs 2.75 b_fold). The work is the orbit's energy m E* = 3.05e-5 J with nothing spent against
the PID's back-and-forth; the start takes the 8-period ramp.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from magfin.control.energy import EnergyPump, energy_pump
from magfin.control.protocol import ScalarLaw
from magfin.core.errors import MagfinError, check_finite
from magfin.dynamics.equilibria import EquilibriumAnalysis, analyse
from magfin.dynamics.orbit_loss import orbit_energy
from magfin.physics.energetics import energy, scalar_potential
from magfin.physics.model import Model, force

if TYPE_CHECKING:
    from magfin.integrate.closed_loop_laws import KernelLaw

FloatArray = NDArray[np.float64]

MODES = ("auto", "center", "fold")


def septic_step(tau: Any) -> Any:
    """The smooth step 35 tau^4 - 84 tau^5 + 70 tau^6 - 20 tau^7 on tau in [0, 1] (-): 0 to 1
    with three continuous derivatives at both ends (:meth:`BiasStart.ramp`).

    Parameters
    ----------
    tau : float or ndarray
        Time over the ramp time, in [0, 1].

    Returns
    -------
    float or ndarray
    """
    return tau ** 4 * (35.0 - 84.0 * tau + 70.0 * tau ** 2 - 20.0 * tau ** 3)


def coil_geometry(model: Model, x: Any) -> Any:
    """G(x) = 1/|x - x_l|**alpha + 1/|x - x_r|**alpha (m^-alpha): the bias per unit b.

    Parameters
    ----------
    model : Model
        The plant model (its magnets next to the fin and alpha).
    x : float or array_like, m
        Fin magnet position(s).

    Returns
    -------
    float or ndarray, m^-alpha
        The shape of ``x``.
    """
    xl = model.positions[model.left_index]
    xr = model.positions[model.right_index]
    xa = np.asarray(x, dtype=float)
    return np.abs(xa - xl) ** -model.alpha + np.abs(xa - xr) ** -model.alpha


def bias_for_center(model: Model, x: float) -> float:
    """b (N m^alpha kg^-1) that makes x (m) a fixed point: ``-F(x) / G(x)``, F unbiased.

    Parameters
    ----------
    model : Model
        The plant model; its bias and damping are ignored.
    x : float, m
        The position to make a fixed point.

    Returns
    -------
    float, N m^alpha kg^-1
    """
    x = check_finite("x", x, unit="m")
    unbiased = model.replace(bias=0.0, gamma=0.0)
    return float(-force(unbiased, x) / coil_geometry(model, x))


def fold_bias(model: Model, *, analysis: EquilibriumAnalysis | None = None
              ) -> tuple[float, float]:
    """The fold on the +x side: (b_fold (N m^alpha kg^-1), x_fold (m)).

    The largest bias that still leaves a center between x* and the right saddle: the maximum of
    :func:`bias_for_center` there (at it d/dx (F + b G) = 0, the biased Det vanishes).

    Parameters
    ----------
    model : Model
        The plant model; its bias and damping are ignored.
    analysis : EquilibriumAnalysis or None
        The unbiased model's analysis, if at hand.

    Returns
    -------
    b_fold : float, N m^alpha kg^-1
    x_fold : float, m
    """
    unbiased = model.replace(bias=0.0, gamma=0.0)
    an = analyse(unbiased) if analysis is None else analysis
    if an.center is None or an.saddle_right is None:
        raise MagfinError("design", "no center with a saddle on its +x side",
                          "a design whose center is bounded by a saddle towards +x")
    lo, hi = an.center.x, an.saddle_right.x
    from scipy.optimize import minimize_scalar

    res = minimize_scalar(lambda x: -bias_for_center(unbiased, x), bounds=(lo, hi),
                          method="bounded", options={"xatol": 1e-12 * max(1.0, abs(hi))})
    return float(-res.fun), float(res.x)


@dataclass(frozen=True)
class BiasStart:
    """Bias ramp, release, then the energy law; one internal state (the release progress s).

    Parameters
    ----------
    model : Model
        The controller's model of the plant (per unit mass): its geometry G(x) and, for the
        energy trigger, its unbiased potential.
    bias : float, N m^alpha kg^-1
        Ramp target b (N m^alpha kg^-1).
    ramp_time : float, s
        Duration of the smooth ramp 0 -> b (s), > 0.
    release_time : float, s
        Duration of the release b -> 0 (s), > 0.
    release_energy : float or None, J/kg
        Unbiased energy per unit mass (J/kg) whose first crossing triggers the release
        (``"fold"`` mode); None: release at ``t = ramp_time`` (``"center"`` mode).
    hold : EnergyPump or None
        The law that holds the orbit after the release; None for none (free fin).
    n_states : int
        Internal states (1: the release fraction s; the energy hold law has none); fixed.
    """

    model: Model
    bias: float
    ramp_time: float
    release_time: float
    release_energy: float | None = None
    hold: EnergyPump | None = None
    n_states: int = 1
    unbiased: Model = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "bias", check_finite("bias", self.bias,
                                                      unit="N m^alpha kg^-1"))
        object.__setattr__(self, "ramp_time", check_finite(
            "ramp_time", self.ramp_time, positive=True, unit="s"))
        object.__setattr__(self, "release_time", check_finite(
            "release_time", self.release_time, positive=True, unit="s"))
        if self.release_energy is not None:
            object.__setattr__(self, "release_energy", check_finite(
                "release_energy", self.release_energy, unit="J/kg"))
        object.__setattr__(self, "unbiased", self.model.replace(bias=0.0, gamma=0.0))

    def ramp(self, t: Any) -> Any:
        """b(t) before the release (N m^alpha kg^-1): septic smooth step 0 -> b, then b.

        The step 35 tau^4 - 84 tau^5 + 70 tau^6 - 20 tau^7 has three continuous derivatives at
        both ends, so the oscillation it leaves about the moved center falls off like
        (omega T)^-4 with the ramp time T (a half-cosine's, whose second derivative jumps, like
        (omega T)^-2: 0.3 % of the displacement after 8 periods on the paper's design, against
        the septic's 0.01 %).

        Parameters
        ----------
        t : float or ndarray, s
            Time.

        Returns
        -------
        float or ndarray, N m^alpha kg^-1
            b(t), the shape of ``t``.
        """
        return self.bias * septic_step(np.clip(np.asarray(t, dtype=float) / self.ramp_time,
                                               0.0, 1.0))

    def initial_state(self, x0: float, v0: float) -> FloatArray:
        """s = 0: not released.

        Parameters
        ----------
        x0 : float, m
            Start position.
        v0 : float, m/s
            Start velocity.

        Returns
        -------
        ndarray, shape (n_states,)
            [0.0]: the release fraction s.
        """
        return np.zeros(1)

    def output(self, t: Any, x: Any, v: Any, z: FloatArray) -> Any:
        """(1 - s) b(t) G(x) + s u_hold(x, v) (m s^-2).

        Parameters
        ----------
        t : float or ndarray, s
            Time.
        x : float or ndarray, m
            Fin magnet position(s).
        v : float or ndarray, m/s
            Velocity(ies), the shape of ``x``.
        z : ndarray, shape (n_states, ...)
            Internal states (the release fraction s, then the hold law's).

        Returns
        -------
        float or ndarray, m s^-2
            The control acceleration per unit mass, the shape of ``x``.
        """
        s = np.clip(z[0], 0.0, 1.0)
        u = (1.0 - s) * self.ramp(t) * coil_geometry(self.model, x)
        if self.hold is not None:
            u = u + s * self.hold.output(t, x, v, z[1:])
        return u

    def scalar_law(self) -> ScalarLaw:
        """:meth:`output` and :meth:`state_derivative` in plain floats, for the closed loop's
        inner loop (tests/test_scalar_laws.py: the same numbers).

        Returns
        -------
        ScalarLaw
            ``law(t, x, v, z) -> (u, dz)`` on floats: t (s), x (m), v (m/s) and the states
            ``z`` give the commanded acceleration u (m/s^2) and the states' derivatives.
        """
        b, t_ramp, t_rel, e_rel = self.bias, self.ramp_time, self.release_time, self.release_energy
        xl = self.model.positions[self.model.left_index]
        xr = self.model.positions[self.model.right_index]
        alpha = self.model.alpha
        pot = scalar_potential(self.unbiased)
        hold = None if self.hold is None else self.hold.scalar_law()

        def law(t: float, x: float, v: float, z: list[float]) -> tuple[float, list[float]]:
            s = min(max(z[0], 0.0), 1.0)
            ramp = b * septic_step(min(max(t / t_ramp, 0.0), 1.0))
            bias = ramp * (abs(x - xl) ** -alpha + abs(x - xr) ** -alpha)
            u = (1.0 - s) * bias
            if hold is not None:
                u = u + s * hold(t, x, v, z[1:])[0]
            if e_rel is None:
                trig = t >= t_ramp
            else:
                trig = 0.5 * v * v + pot(x) + 0.5 * t_rel * bias * v >= e_rel
            going = (trig or z[0] > 0) and z[0] < 1
            return u, [1.0 / t_rel if going else 0.0]
        return law

    def state_derivative(self, t: Any, x: Any, v: Any, z: FloatArray) -> FloatArray:
        """ds/dt = 1/release_time from the trigger until s = 1, else 0.

        Parameters
        ----------
        t : float or ndarray, s
            Time.
        x : float or ndarray, m
            Fin magnet position(s).
        v : float or ndarray, m/s
            Velocity(ies), the shape of ``x``.
        z : ndarray, shape (n_states, ...)
            Internal states (the release fraction s, then the hold law's).

        Returns
        -------
        ndarray, shape (n_states, ...)
            ds/dt (s^-1), then the hold law's derivatives.
        """
        s = z[0]
        if self.release_energy is None:
            trig = np.asarray(t, dtype=float) >= self.ramp_time
        else:
            # the bias still works on the fin while it decays: over the linear release its work
            # is about b G(x) v release_time / 2, so trigger that much early
            ahead = 0.5 * self.release_time * self.ramp(t) * coil_geometry(self.model, x) * v
            trig = energy(self.unbiased, x, v) + ahead >= self.release_energy
        going = (trig | (s > 0)) & (s < 1)
        return np.asarray([np.where(going, 1.0 / self.release_time, 0.0)
                           * np.ones(np.shape(x))])

    def state_scales(self, amplitude: float, omega: float) -> FloatArray:
        """s is O(1); the loop multiplies by A, so 1/A gives an absolute scale of 1.

        Parameters
        ----------
        amplitude : float, m
            Orbit amplitude A.
        omega : float, rad/s
            Its angular frequency.

        Returns
        -------
        ndarray, shape (n_states,)
            [1/A], then none.
        """
        return np.array([1.0 / amplitude])

    def kernel_law(self) -> KernelLaw | None:
        """This law encoded for the compiled closed loop (:mod:`magfin.integrate.closed_loop`),
        the same numbers as :meth:`output` and :meth:`state_derivative` (the hold law's
        too, its limit included).

        Returns
        -------
        KernelLaw or None
            The law's code and parameter vector; None when a model it needs is not the
            power law.
        """
        from magfin.integrate.closed_loop_laws import bias_start_law, energy_values

        hold = None
        if self.hold is not None:
            h = self.hold
            hold = energy_values(h.model, h.target_energy, h.energy_scale, h.rate, h.max_accel,
                                 h.compensate)
            if hold is None:
                return None
        return bias_start_law(self.model, self.unbiased, self.bias, self.ramp_time,
                              self.release_time, self.release_energy, hold)

    def to_dict(self) -> dict[str, Any]:
        """The law's name and parameters as plain JSON data.

        Returns
        -------
        dict of str to Any
            controller, bias (N m^alpha kg^-1), ramp_time and release_time (s), release_energy
            (J/kg), mode and the hold law's dict.
        """
        return {"controller": "bias-start", "bias": self.bias, "ramp_time": self.ramp_time,
                "release_time": self.release_time, "release_energy": self.release_energy,
                "mode": "center" if self.release_energy is None else "fold",
                "hold": None if self.hold is None else self.hold.to_dict()}


def bias_start(model: Model, amplitude: float, center: float, *, omega: float,
               mode: str = "auto", ramp_periods: float = 8.0, release_periods: float = 0.02,
               overshoot: float = 0.02, hold: bool = True,
               analysis: EquilibriumAnalysis | None = None, **hold_params: Any) -> BiasStart:
    """The bias start for the natural orbit of amplitude A about ``center``.

    Parameters
    ----------
    model : Model
        The controller's model of the plant (per unit mass).
    amplitude : float, m
        A (m) on the +x side, inside the saddle bounds.
    center : float, m
        x* (m).
    omega : float, rad/s
        Reference angular frequency (rad/s): the ramp and release times are in its periods.
    mode : str
        ``"center"``, ``"fold"`` or ``"auto"`` (``"center"`` if x* + A is short of the fold).
    ramp_periods : float
        Ramp duration in periods, > 0 (default 8: slow against the well, module notes).
    release_periods : float
        Release duration in periods, > 0 (default 0.02: short, so the fin is barely moved).
    overshoot : float
        ``"fold"`` mode: the ramp goes to (1 + overshoot) b_fold, > 0; larger leaves the fold
        faster (less time in the bottleneck) but with more speed at the release.
    hold : bool
        Hand over to the energy law after the release.
    analysis : EquilibriumAnalysis or None
        ``analyse(model.replace(gamma=0, bias=0))`` if at hand.
    **hold_params : Any
        Passed to :func:`magfin.control.energy.energy_pump`.

    Returns
    -------
    BiasStart
    """
    a = check_finite("amplitude", amplitude, positive=True, unit="m")
    omega = check_finite("omega", omega, positive=True, unit="rad/s")
    if mode not in MODES:
        raise MagfinError("mode", mode, "one of " + ", ".join(MODES))
    period = 2 * math.pi / omega
    ramp = check_finite("ramp_periods", ramp_periods, positive=True) * period
    release = check_finite("release_periods", release_periods, positive=True) * period
    unbiased = model.replace(bias=0.0, gamma=0.0)
    an = analyse(unbiased) if analysis is None else analysis
    b_fold, x_fold = fold_bias(unbiased, analysis=an)
    if mode == "auto":
        mode = "center" if center + a < x_fold else "fold"
    pump = energy_pump(model, a, center, analysis=an, **hold_params) if hold else None
    if mode == "center":
        if not center + a < x_fold:
            raise MagfinError("amplitude", a, f"< {x_fold - center:.6g} m, the fold's reach, "
                              "in mode 'center'")
        return BiasStart(model, bias_for_center(unbiased, center + a), ramp, release, None, pump)
    overshoot = check_finite("overshoot", overshoot, positive=True)
    return BiasStart(model, (1 + overshoot) * b_fold, ramp, release,
                     orbit_energy(unbiased, center, a), pump)

