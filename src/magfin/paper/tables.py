"""The numbers of the report: Table 1 and the paper's key results beside magfin's, and the
assumptions magfin makes where the paper is silent.

Each row says whether the paper prints its number, derives it, or takes it as an input
(:mod:`magfin.paper.comparison`). An interval (the paper's ``N in [600, 1000]``) is met when
magfin's value lies inside it; its difference is the distance to the nearer end relative to it.
"""

from __future__ import annotations

import csv
import io
import json
import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

from magfin.core.jsonutil import clean
from magfin.design import Design
from magfin.dynamics.equilibria import EquilibriumAnalysis
from magfin.paper.comparison import Comparison, is_paper_design
from magfin.physics.contact import contact_text
from magfin.physics.model import Model, critical_ratio

#: The paper's damping ratio range, Q in [0, 0.5] (section "Damping and mass"): Table 1's gamma
#: range is 2 Q sqrt(k) at its ends.
PAPER_DAMPING_RATIOS = (0.0, 0.5)
#: The paper's range of Q for which it reports N in [600, 1000] turns.
PAPER_TURNS_DAMPING = (0.0, 0.2)
PAPER_TURNS = (600.0, 1000.0)


#: The paper's printed Table 1 (c in N m^4 kg^-1, k in s^-2, x0 in m): what the "derived" rows
#: are computed from.
PAPER_C, PAPER_K, PAPER_X0 = 2.919e-9, 439.3, 1e-2

#: The paper's equation numbers (its LaTeX labels, in the order they are numbered).
EQ = {"dynamics": 1, "Magforce": 2, "fppoly2": 3, "Trace": 4, "Det": 5, "fppoly3": 6,
      "tradeoff": 7, "pid": 8, "Magconstant": 9, "stiffness": 10, "solenoid": 11}


def eq(label: str) -> str:
    """'eq. (N)' for one of the paper's equations by its LaTeX label.

    Parameters
    ----------
    label : str
        The equation's LaTeX label.

    Returns
    -------
    str
    """
    return f"eq. ({EQ[label]})"


def c_unit(alpha: float, per_mass: bool) -> str:
    """Unit of a magnet constant for the force law C/d^alpha: N m^alpha (kg^-1 per unit mass).

    Parameters
    ----------
    alpha : float
        Force-law exponent (-).
    per_mass : bool
        Per unit mass.

    Returns
    -------
    str
    """
    return f"N m^{alpha:g}" + (" kg^-1" if per_mass else "")


@lru_cache(maxsize=1)
def paper_derived() -> dict[str, float]:
    """Numbers the paper does not print, from its Table 1 (c, k, x0) and its equations: c/k, the
    critical ratio x0^5/8 (eq. 7), the saddles (roots of eq. 6), the small-amplitude frequency
    sqrt(k - 8c/x0^5)/(2 pi) (eq. 7) and the damping ratio at the center for Q = 0.5."""
    from magfin.dynamics.equilibria import analyse

    an = analyse(Model(k=PAPER_K, c=(PAPER_C, PAPER_C), positions=(-PAPER_X0, PAPER_X0)))
    assert an.saddle_left is not None and an.saddle_right is not None
    det = PAPER_K - 8 * PAPER_C / PAPER_X0**5
    return {"c_over_k": PAPER_C / PAPER_K, "critical_c_over_k": PAPER_X0**5 / 8,
            "saddle_left": an.saddle_left.x, "saddle_right": an.saddle_right.x,
            "small_amplitude_frequency": math.sqrt(det) / (2 * math.pi),
            "center_omega": math.sqrt(det),
            "effective_damping_Q0.5": 0.5 * math.sqrt(PAPER_K / det)}


def table1(design: Design, model: Model) -> tuple[Comparison, ...]:
    """Table 1 of the paper and its inputs, recomputed from the design's physical parts.

    Rows: the beam's inputs and K (eq. 10), m, C, c and position of each magnet, k, gamma at the
    ends of the paper's damping range, the current limit. Paper values are given for the two
    magnets next to the fin. The verdicts apply only if the design is the paper's
    (:func:`~magfin.paper.comparison.is_paper_design`).

    Parameters
    ----------
    design : Design
        The design.
    model : Model
        Its model.

    Returns
    -------
    tuple of Comparison
    """
    rep = is_paper_design(design)
    rows: list[Comparison] = []

    def row(*args: Any, **kw: Any) -> None:
        rows.append(Comparison(*args, **{**kw, "reproduction": rep}))

    fin = design.fin
    if fin.stiffness is None:
        assert fin.length is not None and fin.youngs_modulus is not None
        y = fin.magnet_position if fin.magnet_position is not None else fin.length / 2
        row("E", "E, Young's modulus of the fin", "Pa", fin.youngs_modulus, 0.2e9, "0.2e9",
            "input", "LDPE")
        for key, what, val, paper, text in (
                ("L", "L, distance between the supports", fin.length, 0.03, "30"),
                ("w", "w, fin width", fin.width, 0.01, "10"),
                ("t", "t, fin thickness", fin.thickness, 0.5e-3, "0.5"),
                ("y", "y, fin magnet from the first support", y, 0.015, "15")):
            row(key, what, "m", val, paper, text, "input", "L/2" if key == "y" else "",
                scale=1e3, display_unit="mm")
    row("K", "K, fin stiffness at the magnet", "N/m", design.K, 37.03, "37.03", "printed",
        f"{eq('stiffness')} from E, L, w, t, y; the paper's own inputs give 37.037, it prints "
        "37.03" if fin.stiffness is None else "given in the design")
    row("mass", "m, effective moving mass", "kg", design.mass, 0.0843, "84.3", "input",
        "300x fin + magnet (added mass)", scale=1e3, display_unit="g")
    li, ri = model.left_index, model.right_index
    for i, (Ci, ci, xi) in enumerate(zip(design.C, model.c, model.positions, strict=True)):
        paired = i in (li, ri)
        side = -1 if i == li else 1
        mag = design.magnets[i]
        how = (f"{eq('Magconstant')} from Br = {mag.remanence:g} T, R = {1e3 * mag.radius:g} mm, "
               f"l = {1e3 * mag.length:g} mm (magfin's choice: the paper prints no Br, R, l)"
               if mag.remanence is not None and mag.radius is not None
               and mag.length is not None else "given in the design")
        row(f"C{i + 1}", f"C{i + 1}, magnet constant at x{i + 1}", c_unit(model.alpha, False),
            Ci, 2.460e-10 if paired else None, "2.460e-10" if paired else "", "printed", how)
        row(f"c{i + 1}", f"c{i + 1} = C{i + 1}/m", c_unit(model.alpha, True), ci,
            2.919e-9 if paired else None, "2.919e-9" if paired else "", "printed")
        row(f"x{i + 1}", f"x{i + 1}, magnet position", "m", xi,
            side * PAPER_X0 if paired else None, f"{side * 10:+d}" if paired else "", "input",
            "Table 1's x0 = 1e-2 m, magnets at -x0 and +x0" if paired else "", scale=1e3,
            display_unit="mm")
    row("k", "k = K/m", "s^-2", model.k, 439.3, "439.3", "printed")
    for q, paper, text, src in zip(PAPER_DAMPING_RATIOS, (0.0, 20.96), ("0", "20.96"),
                                   ("input", "printed"), strict=True):
        row(f"gamma_Q{q:g}", f"gamma at Q = {q:g}, 2 Q sqrt(k)", "s^-1",
            damping_for(model.k, q), paper, text, src,
            "Table 1's d: gamma for Q in [0, 0.5]" if q else "Q = 0: no damping")
    row("current_limit", "I, current limit of the coils", "A", design.coil.current_limit, 0.02,
        "20", "input", "I <= 20 mA", scale=1e3, display_unit="mA")
    return tuple(rows)


def damping_for(k: float, q: float) -> float:
    """gamma = 2 Q sqrt(k) (s^-1): the paper's damping ratio, on the bare spring k (s^-2).

    Parameters
    ----------
    k : float, s^-2
        Stiffness per unit mass.
    q : float, -
        Damping ratio Q.

    Returns
    -------
    float, s^-1
    """
    return 2 * q * math.sqrt(k)


def key_numbers(model: Model, analysis: EquilibriumAnalysis,
                turns: dict[float, float] | None = None, *,
                reproduction: bool = True,
                reach: tuple[float, float] | None = None) -> tuple[Comparison, ...]:
    """Results beside the paper's: critical ratio, saddles, frequency, damping, coil turns.

    Parameters
    ----------
    model : Model
        The design's model.
    analysis : EquilibriumAnalysis
        Its fixed points.
    turns : dict of float to float or None
        Turns per coil (the paper's method) by damping ratio Q, from the solenoid sizing; None if
        the sizing was not possible.
    reproduction : bool
        Whether the design is the paper's (the verdicts apply).
    reach : (float, float) or None, m
        (negative, positive) largest release from the center (m) that stays bounded and clear of
        the magnets (:func:`magfin.studies.orbit_sets.bounded_reach`), if known.

    Returns
    -------
    tuple of Comparison
    """
    ri = model.right_index
    a = model.alpha
    der = paper_derived()
    rows: list[Comparison] = []

    def row(*args: Any, **kw: Any) -> None:
        rows.append(Comparison(*args, **{**kw, "reproduction": reproduction}))

    four = a == 4
    if model.is_symmetric:
        x0 = model.positions[ri]
        crit = critical_ratio(x0, a)
        row("c_over_k", "c/k", f"m^{a + 1:g}", model.c[ri] / model.k, der["c_over_k"],
            f"{der['c_over_k']:.4g}", "derived",
            "Table 1's c/k; " + ("below the critical ratio: the origin is a center"
                                 if model.c[ri] / model.k < crit
                                 else "at or above the critical ratio: no center"))
        row("critical_c_over_k", "critical c/k = x0^5/8" if four else
            f"critical c/k = x0^(alpha+1)/(2 alpha), alpha = {a:g}", f"m^{a + 1:g}", crit,
            der["critical_c_over_k"], "1.25e-11", "derived",
            f"{eq('tradeoff')} with Table 1's x0" if four else
            f"{eq('tradeoff')} generalised to alpha = {a:g} (the paper's x0^5/8 is alpha = 4)")
    sides = (("saddle_left", "left", analysis.saddle_left),
             ("saddle_right", "right", analysis.saddle_right))
    for key, side, sp in sides:
        row(key, f"{side} saddle x*", "m", None if sp is None else sp.x, der[key],
            f"{1e3 * der[key]:+.4g}", "derived",
            f"root of {eq('fppoly2')} between the magnets; the paper's from {eq('fppoly3')} "
            "with Table 1's c, k, x0", scale=1e3, display_unit="mm")
    if reach is not None:
        for key, side, r in (("reach_negative", "towards -x", reach[0]),
                             ("reach_positive", "towards +x", reach[1])):
            paper_limit = der["saddle_left" if r < 0 else "saddle_right"]
            row(key, f"largest bounded release {side}, clear of the magnets", "m", r,
                paper_limit, f"{1e3 * paper_limit:+.4g}", "derived",
                "the separatrix's turning point, or the contact distance from a magnet if that "
                "comes first (to 0.25 %); the paper: the saddles limit the amplitude",
                scale=1e3, display_unit="mm")
    c = analysis.center
    det = None if c is None else c.det
    sym4 = model.is_symmetric and four
    row("small_amplitude_frequency", "small-amplitude natural frequency sqrt(Det)/(2 pi) at "
        "the center", "Hz", None if det is None else math.sqrt(det) / (2 * math.pi),
        der["small_amplitude_frequency"], f"{der['small_amplitude_frequency']:.5g}", "derived",
        f"{eq('tradeoff')}: Det = k - 8c/x0^5" if sym4 else
        f"Det from {eq('Det')} at the center (the paper's {eq('tradeoff')} is the symmetric "
        "alpha = 4 case)")
    row("center_omega", "angular frequency at the center sqrt(Det)", "s^-1",
        None if det is None else math.sqrt(det), der["center_omega"],
        f"{der['center_omega']:.4g}", "derived", "the spring k softened by the magnets")
    row("effective_damping_Q0.5", "damping ratio at the center for Q = 0.5, "
        "gamma/(2 sqrt(Det))", "1",
        None if det is None else damping_for(model.k, 0.5) / (2 * math.sqrt(det)),
        der["effective_damping_Q0.5"], f"{der['effective_damping_Q0.5']:.3g}", "derived",
        "Q sets gamma = 2 Q sqrt(k) on the bare spring k; the magnets soften the spring, so the "
        "oscillation about the center is damped more than Q says")
    for q, n in sorted((turns or {}).items()):
        inside = PAPER_TURNS_DAMPING[0] <= q <= PAPER_TURNS_DAMPING[1]
        row(f"turns_Q{q:g}", f"coil turns N at Q = {q:g}", "1", n,
            PAPER_TURNS if inside else None,
            "[600, 1000] for Q in [0, 0.2]" if inside
            else "'too many turns'" if q > PAPER_TURNS_DAMPING[1] else "", "printed",
            "turns per coil at the current limit, at the point of peak control force (the "
            "paper's method, its eq. (11)); the paper's conclusion: ~800 turns",
            display_unit="turns")
    return tuple(rows)


@dataclass(frozen=True)
class Assumption:
    """A value the paper leaves open and the one magfin uses.

    Parameters
    ----------
    item : str
        What is assumed.
    value : str
        The value used, formatted with its unit.
    source : str
        Where the value lives in magfin (a design field or a module constant), so it can be
        changed.
    """

    item: str
    value: str
    source: str

    def to_dict(self) -> dict[str, str]:
        """The assumption as plain JSON data.

        Returns
        -------
        dict of str to str
        """
        return {"item": self.item, "value": self.value, "source": self.source}


def design_assumptions(design: Design) -> tuple[Assumption, ...]:
    """The assumptions that are part of the design: magnet sizes, contact, coil geometry.

    Parameters
    ----------
    design : Design
        The design.

    Returns
    -------
    tuple of Assumption
    """
    out = []
    for i, m in enumerate(design.magnets):
        if m.remanence is not None:
            assert m.radius is not None and m.length is not None
            val = (f"Br = {m.remanence:g} T, R = {1e3 * m.radius:g} mm, l = {1e3 * m.length:g} mm "
                   f"at x = {1e3 * m.position:+g} mm" + (", repelling" if m.polarity < 0 else ""))
        elif m.C is not None:
            val = f"C = {m.C:.4g} N m^4 at x = {1e3 * m.position:+g} mm (size not given)"
        else:
            val = f"c = {m.c:.4g} N m^4 kg^-1 at x = {1e3 * m.position:+g} mm (size not given)"
        out.append(Assumption(f"fixed magnet {i + 1} (paper: C = 2.460e-10 N m^4, 'commercial "
                              "NdFeB', no dimensions)", val, f"design [[magnets]] #{i + 1}"))
    fm = design.fin_magnet
    out.append(Assumption("fin magnet (paper: equal to the fixed magnets)",
                          f"Br = {fm.remanence:g} T, R = {1e3 * fm.radius:g} mm, "
                          f"l = {1e3 * fm.length:g} mm", "design [fin_magnet]"))
    out.append(Assumption("contact distance: simulations stop when the fin magnet is this close "
                          "to a fixed magnet (center to center)", contact_text(design.contact),
                          "design contact_distance (default: half the sum of the lengths)"))
    coil = design.coil
    out.append(Assumption("coil geometry (paper: none)",
                          f"mean winding radius {1e3 * coil.radius:g} mm (turn area "
                          f"{1e6 * coil.area:.4g} mm^2), copper wire {1e3 * coil.wire_diameter:g}"
                          f" mm, resistivity {coil.resistivity:.3g} Ohm m", "design [coil]"))
    out.append(Assumption("current limit (paper: I <= 20 mA)", f"{1e3 * coil.current_limit:g} mA",
                          "design [coil] current_limit"))
    return tuple(out)


def rows_to_csv(rows: Sequence[dict[str, Any]]) -> str:
    """CSV text of dictionaries with the same keys (lists joined by ';', None empty).

    Parameters
    ----------
    rows : sequence of dict of str to Any
        Rows with the same keys.

    Returns
    -------
    str
    """
    buf = io.StringIO()
    if not rows:
        return ""
    w = csv.DictWriter(buf, fieldnames=list(rows[0]), lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: "" if v is None else ";".join(map(repr, v)) if isinstance(v, list)
                    else repr(v) if isinstance(v, float) else v for k, v in r.items()})
    return buf.getvalue()


def to_json(obj: Any) -> str:
    """Strict JSON (non-finite floats become null), indented.

    Parameters
    ----------
    obj : Any
        JSON-like data.

    Returns
    -------
    str
    """
    return json.dumps(clean(obj), indent=1, allow_nan=False) + "\n"
