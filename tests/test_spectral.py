"""The spectral method's record from one simulated period against the whole simulated record."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from magfin.core.errors import MagfinError
from magfin.design.files import load_design
from magfin.dynamics.spectral import spectral_frequency
from magfin.physics.model import Model


@pytest.mark.parametrize("which", ["paper", "lopsided", "pet_fin"])
def test_periodic_record_is_the_long_run(which: str, model: Model) -> None:
    base = {"paper": model,
            "lopsided": model.replace(c=(0.8 * model.c[0], 1.1 * model.c[1]),
                                      positions=(-0.9 * model.positions[1],
                                                 1.05 * model.positions[1])),
            "pet_fin": load_design(Path(__file__).resolve().parents[1] / "examples"
                                   / "pet_fin.toml").model()}[which].conservative()
    from magfin.dynamics.equilibria import analyse

    lim = analyse(base).amplitude_limits
    assert lim is not None
    amps = [0.3 * lim[0], 0.6 * lim[1]]
    new = spectral_frequency(base, amps, t_sim=6.0, record="periodic")
    old = spectral_frequency(base, amps, t_sim=6.0, record="simulate")
    # the same samples to the integration's accuracy: DOP853 at rtol 1e-10 over ~15 periods
    # drifts by ~1e-9 of the amplitude, so the spectra agree to ~1e-8 of their peak and the
    # interpolated peaks to ~1e-8 of a bin (1/6 Hz); 1e-6 leaves a wide margin
    assert np.max(np.abs(new.power - old.power)) <= 1e-6 * np.max(old.power)
    assert np.all(np.abs(new.frequency_hz - old.frequency_hz) <= 1e-6 * new.resolution_hz)
    assert np.array_equal(new.peak_bin_hz, old.peak_bin_hz)
    # and both against the quadrature period: within 1 % of a bin (the Hann refinement's bound)
    assert np.all(np.abs(new.error_hz) <= 0.01 * new.resolution_hz)


def test_bad_record(model: Model) -> None:
    with pytest.raises(MagfinError, match="record"):
        spectral_frequency(model, [1e-3], t_sim=5.0, record="tiled")
