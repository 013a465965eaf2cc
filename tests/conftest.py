"""Shared fixtures: the paper's design and model."""

from __future__ import annotations

import pytest

from magfin.design import Design, paper_design
from magfin.model import Model


@pytest.fixture(scope="session")
def paper() -> Design:
    return paper_design()


@pytest.fixture(scope="session")
def model(paper: Design) -> Model:
    return paper.model()
