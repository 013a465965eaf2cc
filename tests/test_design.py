"""Design -> model constants, against the paper's Table 1 and hand calculations."""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path

import pytest

from magfin.core.errors import MagfinError
from magfin.design import Beam, Design, FixedMagnet, beam_stiffness, magnet_constant
from magfin.design.files import (
    PAPER_DESIGN_FILE,
    design_from_dict,
    design_to_toml,
    load_design,
    paper_design,
)


def test_magnet_constant_matches_paper() -> None:
    # Paper: C = 2.460e-10 N m^4 (4 digits) for Br = 1.2 T, R = 1.5 mm, l = 3 mm. By hand:
    # 3 mu0/(2 pi) (Br/mu0)^2 (pi R^2 l)^2 = 6e-7 * (9.549e5)^2 * (2.1206e-8)^2 = 2.4604e-10.
    C = magnet_constant(1.2, 1.5e-3, 3e-3)
    assert C == pytest.approx(2.460e-10, rel=5e-4)  # paper rounds to 4 digits
    hand = 6e-7 * (1.2 / (4e-7 * math.pi)) ** 2 * (math.pi * 1.5e-3**2 * 3e-3) ** 2
    assert C == pytest.approx(hand, rel=1e-6)  # mu_0 (CODATA 2018) differs from 4 pi e-7 by 1e-10


def test_stiffness_matches_paper() -> None:
    # K = E w t^3/12 * 3L/(y^2 (L-y)^2) = 0.2e9 * 1.0417e-13 * 0.09 / (0.015^4) = 37.037 N/m
    K = beam_stiffness(0.2e9, 0.03, 0.01, 0.5e-3, 0.015)
    assert K == pytest.approx(0.2e9 * 0.01 * 0.5e-3**3 / 12 * 3 * 0.03 / 0.015**4, rel=1e-12)
    assert K == pytest.approx(37.04, abs=0.01)  # paper text 37.03, README 37.04: both 4 digits


def test_table1(paper: Design) -> None:
    m = paper.model()
    assert m.c[0] == pytest.approx(2.919e-9, rel=2e-4)  # Table 1, 4 digits
    assert m.k == pytest.approx(439.3, rel=2e-4)
    q = paper.replace(damping_ratio=0.5).model()
    assert q.gamma == pytest.approx(20.96, rel=3e-4)  # 2 * 0.5 * sqrt(439.35) = 20.961
    assert q.gamma == pytest.approx(math.sqrt(m.k), rel=1e-12)
    assert m.positions == (-0.01, 0.01)


def test_toml_round_trip(paper: Design) -> None:
    again = design_from_dict(__import__("tomllib").loads(design_to_toml(paper)))
    assert again.model() == paper.model()
    assert again.coil == paper.coil


def test_paper_file_is_the_paper_design() -> None:
    # the shipped file holds the paper's design: Table 1 as printed (c = 2.919e-9, k = 439.3,
    # gamma = 20.96 at Q = 0.5, to half a unit of the last printed digit) and x0 = 10 mm
    m = load_design(PAPER_DESIGN_FILE).replace(damping_ratio=0.5).model()
    assert m.positions == (-0.01, 0.01)
    assert m.c == pytest.approx((2.919e-9, 2.919e-9), abs=0.0005e-9)
    assert m.k == pytest.approx(439.3, abs=0.05)
    assert m.gamma == pytest.approx(20.96, abs=0.005)


def test_given_constants_instead_of_geometry() -> None:
    d = Design(magnets=(FixedMagnet(position=-0.01, C=2e-10), FixedMagnet(position=0.01, c=3e-9)),
               fin=Beam(stiffness=40.0), mass=0.1)
    m = d.model()
    assert m.c == pytest.approx((2e-9, 3e-9), rel=1e-15)
    assert m.k == pytest.approx(400.0, rel=1e-15)


def test_repelling_magnet_is_negative() -> None:
    d = paper_design()
    rep = d.replace(magnets=(d.magnets[0], FixedMagnet(position=0.01, remanence=1.2, radius=1.5e-3,
                                                       length=3e-3, polarity=-1)))
    assert rep.model().c[1] == pytest.approx(-d.model().c[1], rel=1e-15)


def _fin(**kw: float) -> dict[str, object]:
    return {"fin": Beam(**kw)}


def _mags(a: float, b: float) -> dict[str, object]:
    return {"magnets": (FixedMagnet(position=a, C=1e-10), FixedMagnet(position=b, C=1e-10))}


@pytest.mark.parametrize(
    ("change", "param"),
    [(lambda: {"mass": -1.0}, "mass"), (lambda: {"mass": 0.0}, "mass"),
     (lambda: {"mass": float("nan")}, "mass"), (lambda: {"alpha": 1.0}, "alpha"),
     (lambda: {"damping_ratio": -0.1}, "damping_ratio"),
     (lambda: {"damping_ratio": 0.1, "gamma": 1.0}, "damping"),
     (lambda: _fin(stiffness=-3.0), "fin.stiffness"),
     (lambda: _fin(magnet_position=0.04), "fin.magnet_position"),
     (lambda: _mags(0.01, 0.02), "x"),
     (lambda: _mags(-0.002, 0.01), "magnets.position")],
)
def test_bad_designs_name_the_parameter(change: Callable[[], dict[str, object]],
                                        param: str) -> None:
    with pytest.raises(MagfinError) as info:
        paper_design().replace(**change())
    assert info.value.parameter == param


def test_unknown_key_is_refused() -> None:
    with pytest.raises(MagfinError, match=r"fin\.lenght"):
        design_from_dict({"fin": {"lenght": 0.03}, "magnets": [{"position": -0.01, "C": 1e-10},
                                                               {"position": 0.01, "C": 1e-10}]})


def test_mu0_is_scipys() -> None:
    from scipy.constants import mu_0

    from magfin.core.constants import MU_0

    assert mu_0 == MU_0  # magfin's copy must be the same double as scipy's CODATA value


def test_standard_gravity_is_scipys() -> None:
    from scipy.constants import g

    from magfin.core.constants import STANDARD_GRAVITY

    assert g == STANDARD_GRAVITY == 9.80665  # exact by definition (CGPM 1901)


# Issue 25: valid designs that were refused. Each is a design a designer would build.
_MAGNETS = """
[fin_magnet]
remanence = 1.2
radius = {fr}
length = {fl}
[[magnets]]
position = {xl}
remanence = 1.2
radius = {r}
length = {ll}
[[magnets]]
position = {xr}
remanence = 1.2
radius = {r}
length = {lr}
"""


def _write(tmp_path: Path, coil: str = "", **kw: float) -> Path:
    spec = {"fr": 1.5e-3, "fl": 3e-3, "xl": -0.010, "xr": 0.010, "r": 1.5e-3, "ll": 3e-3,
            "lr": 3e-3, **kw}
    f = tmp_path / "d.toml"
    f.write_text(_MAGNETS.format(**spec) + coil)
    return f


def test_unequal_magnets_each_with_its_own_contact(tmp_path: Path) -> None:
    # a 4 mm magnet on the left, 2 mm on the right, a 2 mm fin magnet: the faces touch at
    # (4 + 2)/2 = 3 mm and (2 + 2)/2 = 2 mm from the magnets' centers (hand calculation)
    from magfin.dynamics.simulate import simulate
    d = load_design(_write(tmp_path, ll=4e-3, lr=2e-3, fl=2e-3))
    assert d.contact_sides == pytest.approx((3e-3, 2e-3), abs=1e-15)
    exact = d.override(force_law="exact").model()  # the exact law takes each magnet's own
    for v0, where in ((2.0, 0.010 - 2e-3), (-2.0, -0.010 + 3e-3)):
        tr = simulate(exact, 0.0, v0, 1.0, contact_distance=d.contact)
        (hit,) = [e for e in tr.events if e.kind == "contact"]
        assert hit.x == pytest.approx(where, abs=1e-9)


_PLUNGER = """
[coil]
inner_radius = 0.0018
outer_radius = 0.0020
length = 0.0035
"""


def test_a_fin_magnet_narrower_than_the_bore_enters_it(tmp_path: Path) -> None:
    # bore 1.8 mm around the 1.5 mm magnets, 3.5 mm long (longer than the 3 mm magnet): the
    # 1.5 mm fin magnet passes the bore, so the magnets' faces (3 mm) bound the travel
    d = load_design(_write(tmp_path, coil=_PLUNGER))
    assert d.contact == pytest.approx(3e-3, abs=1e-15)
    # a 2.5 mm fin magnet cannot pass: its face meets the winding's at 3.5/2 + 3/2 = 3.25 mm
    # from the magnet's center, which becomes the contact limit (stated, not refused)
    d = load_design(_write(tmp_path, coil=_PLUNGER, fr=2.5e-3))
    assert d.contact == pytest.approx(3.25e-3, abs=1e-15)


def test_a_default_winding_fits_the_design_it_is_added_to(tmp_path: Path) -> None:
    # no [coil]: magnets at +-8 mm, and magnets wider (4 mm) than the default bore (3.5 mm)
    d = load_design(_write(tmp_path, xl=-0.008, xr=0.008))
    assert d.contact == pytest.approx(3e-3, abs=1e-15)
    d = load_design(_write(tmp_path, r=4e-3))
    assert d.coil.inner_radius == pytest.approx(4.5e-3)
    assert d.coil.outer_radius - d.coil.inner_radius == pytest.approx(3e-3)
    # a winding asked for that cannot fit its magnet is still refused, naming the key
    with pytest.raises(MagfinError, match=r"coil\.inner_radius"):
        load_design(_write(tmp_path, coil=_PLUNGER, r=1.9e-3))
