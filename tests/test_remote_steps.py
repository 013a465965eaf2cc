"""The report's sections of the design alone (magfin.paper.remote_steps): what a step raises in the
second process pickles as itself, and a section a design refuses is a note, not a failure."""

from __future__ import annotations

import pickle
from pathlib import Path

import pytest

from magfin.core.errors import MagfinError
from magfin.dynamics.simulate import IntegrationError
from magfin.studies.tolerance_banks import BankError


@pytest.mark.parametrize("error", [MagfinError("mass", -1.0, "a mass > 0 (kg)"),
                                   BankError("--spread", ["magnets.radius"], "narrower"),
                                   IntegrationError(1.0, 2.0, "stiff")])
def test_errors_pickle_as_themselves(error: MagfinError) -> None:
    # a worker's exception crosses to its parent by pickle: the default pickles the message
    # alone, which MagfinError's three-argument __init__ cannot take (the parent's result
    # thread died and the report waited for ever)
    back = pickle.loads(pickle.dumps(error))
    assert type(back) is type(error) and str(back) == str(error)
    assert (back.parameter, back.value, back.allowed) == (error.parameter, error.value,
                                                          error.allowed)


def test_a_long_value_is_one_readable_line() -> None:
    text = str(MagfinError("x", [1e-3 * k for k in range(4001)], "positions inside [-1, 1] m"))
    assert "(4001 values)" in text and len(text) < 200


def test_a_section_the_design_refuses_is_a_note(tmp_path: Path,
                                                monkeypatch: pytest.MonkeyPatch) -> None:
    # e.g. a coil moved so far in that the orbit runs into its winding: the fin in water says
    # so in the report, where before the whole report failed
    from magfin.design.files import paper_design
    from magfin.paper import extensions
    from magfin.paper.document import Heading, Para
    from magfin.paper.remote_steps import SECTIONS, section_files

    def refuses(design: object) -> object:
        raise MagfinError("x", 3e-3, "positions inside the fit's interval [-1.8, 1.8] mm")

    monkeypatch.setattr(extensions, "fluid_section", refuses)
    (spec,) = [s for s in SECTIONS if s.key == "fluid"]
    blocks, rows, files = section_files(spec, paper_design(), str(tmp_path)).value
    assert rows == [] and files == []
    assert isinstance(blocks[0], Heading) and blocks[0].text == spec.heading
    assert isinstance(blocks[1], Para)
    assert "Not computed for this design: x = 0.003" in blocks[1].text
