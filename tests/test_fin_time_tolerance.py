"""The time-domain fin's default tolerance against a much tighter integration."""

from __future__ import annotations

import dataclasses

import pytest

from magfin.core.errors import MagfinError
from magfin.design import Design
from magfin.design.files import load_design, paper_design
from magfin.fluid.hydrodynamics import Fluid, ThrustSection
from magfin.studies.fin_dynamics import TIME_RTOL, design_modal_fin, time_domain


def _paper_with_section() -> Design:
    # the report's case: the paper's fin in water at 20 C with its assumed densities (LDPE,
    # NdFeB) and a 20 mm thrust section of its own material, so the trailing edge moves
    d = paper_design()
    return d.replace(mass=None, fin=dataclasses.replace(d.fin, density=920.0),
                     fin_magnet=dataclasses.replace(d.fin_magnet, density=7500.0),
                     fluid=Fluid(), thrust_section=ThrustSection(0.02))


@pytest.mark.parametrize("name", ["paper", "pet"])
def test_default_tolerance_is_the_tight_answer(name: str) -> None:
    # DOP853 at TIME_RTOL against 1e-11 on the same reduced fin (3 modes, 4 periods, as the
    # report runs it): measured 2e-12 (frequency) and 1.5e-10 (amplitudes) apart; 1e-8 bounds
    # that with margin and is four orders below the 4 digits the report prints
    d = _paper_with_section() if name == "paper" else load_design("examples/pet_fin.toml")
    mf = design_modal_fin(d, 3)
    fast = time_domain(d, n_modes=3, amplitude=2e-3, cycles=4, modal=mf)
    tight = time_domain(d, n_modes=3, amplitude=2e-3, cycles=4, modal=mf, rtol=1e-11)
    assert TIME_RTOL > 1e-11
    assert fast.frequency_hz == pytest.approx(tight.frequency_hz, rel=1e-8)
    assert fast.magnet_amplitude == pytest.approx(tight.magnet_amplitude, rel=1e-8)
    assert fast.trailing_edge_amplitude == pytest.approx(tight.trailing_edge_amplitude,
                                                         rel=1e-8)
    if d.thrust_section is not None:
        assert fast.trailing_edge_amplitude > 0


def test_tolerance_is_checked() -> None:
    d = load_design("examples/pet_fin.toml")
    for bad in (0.0, -1e-8, 0.1, float("nan")):
        with pytest.raises(MagfinError, match="rtol"):
            time_domain(d, n_modes=2, rtol=bad)
