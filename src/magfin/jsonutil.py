"""Strict JSON for results: non-finite floats become null, so every output parses anywhere."""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import Any


def clean(obj: Any) -> Any:
    """A copy of ``obj`` (dicts, lists, tuples, scalars) with NaN and inf replaced by None."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: clean(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [clean(v) for v in obj]
    return obj


def complex_pairs(values: Iterable[complex]) -> list[list[float]]:
    """Complex numbers (eigenvalues, multipliers) as JSON pairs ``[real, imag]`` of floats."""
    return [[z.real, z.imag] for z in map(complex, values)]
