"""magfin's scrambled Sobol' points (magfin.studies.sobol_points) against scipy.stats.qmc's, an
independent implementation of the same definition (Cython, its own reading of the direction
numbers): the same doubles, scrambled or not, and a tolerance draw that never imports
scipy.stats."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from scipy.stats import qmc

from magfin.core.errors import MagfinError
from magfin.studies import sobol_points as sp
from magfin.studies.tolerance_sampling import draw


@pytest.mark.parametrize(("dims", "m", "seed"), [(1, 0, 0), (1, 12, 5), (2, 5, 1), (7, 10, 3),
                                                 (14, 13, 0), (64, 8, 11),
                                                 (sp.MAX_DIMS, 6, 2)])
def test_the_points_are_scipys(dims: int, m: int, seed: int) -> None:
    # bit for bit: both are integers of 30 bits times 2^-30
    want = qmc.Sobol(dims, scramble=True, seed=seed).random_base2(m)
    got = sp.sobol_points(dims, m, seed)
    assert got.shape == (2**m, dims)
    np.testing.assert_array_equal(got, want)


@pytest.mark.parametrize("dims", [1, 5, sp.MAX_DIMS])
def test_the_unscrambled_directions_are_scipys(dims: int) -> None:
    # the direction numbers alone (no scramble): the Gray-code points of the raw sequence
    m = 9
    v = sp._directions(dims)
    i = np.arange(2**m, dtype=np.uint64)
    gray = i ^ (i >> np.uint64(1))
    x = np.zeros((i.size, dims), dtype=np.uint64)
    for k in range(m):
        x[((gray >> np.uint64(k)) & np.uint64(1)).astype(bool)] ^= v[:, k]
    np.testing.assert_array_equal(x * 2.0**-sp.BITS,
                                  qmc.Sobol(dims, scramble=False).random_base2(m))


def test_a_sobol_net_is_balanced() -> None:
    # a property the definition gives, not scipy: every dimension of 2^m points has exactly one
    # point in each interval [k 2^-m, (k+1) 2^-m) (a (0, m, 1)-net per coordinate)
    m = 10
    pts = sp.sobol_points(9, m, seed=4)
    for j in range(pts.shape[1]):
        counts = np.bincount(np.floor(pts[:, j] * 2**m).astype(int), minlength=2**m)
        assert np.all(counts == 1)


def test_out_of_range_is_refused() -> None:
    with pytest.raises(MagfinError, match="dims"):
        sp.sobol_points(sp.MAX_DIMS + 1, 4, 0)
    with pytest.raises(MagfinError, match="m ="):
        sp.sobol_points(3, sp.BITS + 1, 0)


def test_more_dimensions_than_the_table_go_to_scipy() -> None:
    # beyond the embedded directions the draw asks scipy, with the same points
    n, dims = 64, sp.MAX_DIMS // 2 + 1  # the draw doubles them (A and B)
    za, zb = draw(n, dims, sampling="sobol", distribution="uniform", seed=3)
    u = qmc.Sobol(2 * dims, scramble=True, seed=3).random_base2(6)
    np.testing.assert_allclose(za, np.sqrt(3) * (2 * u[:, :dims] - 1), rtol=0, atol=1e-15)
    np.testing.assert_allclose(zb, np.sqrt(3) * (2 * u[:, dims:] - 1), rtol=0, atol=1e-15)


_DRAW = ("import json, sys\n"
         "from magfin.studies.tolerance_sampling import draw\n"
         "za, zb = draw(1000, 7, sampling='sobol', seed=1)\n"
         "print(json.dumps({'stats': 'scipy.stats' in sys.modules, 'shape': za.shape}))\n")


def test_a_sobol_draw_does_not_import_scipy_stats() -> None:
    done = subprocess.run([sys.executable, "-c", _DRAW], capture_output=True, text=True,
                          timeout=300, check=True)
    got = json.loads(done.stdout)
    assert got == {"stats": False, "shape": [1000, 7]}
