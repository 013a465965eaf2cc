"""Scrambled Sobol' points without importing :mod:`scipy.stats`: the sequence of
``scipy.stats.qmc.Sobol(d, scramble=True, seed=seed).random_base2(m)``, the same doubles.

Importing ``scipy.stats`` costs a cold process ~0.4 CPU-s, against ~10 ms to draw the points a
tolerance study uses; ``magfin reproduce`` drew them in its second process on every run. This
module computes the same sequence from the same definition (tests/test_sobol_points.py compares
the two bit for bit):

* direction numbers v_j,k = m_j,k 2^(30-k) of Joe and Kuo's set
  (:mod:`magfin.studies.sobol_directions`), the first dimension all m = 1, the later m_k by the
  recurrence of Bratley and Fox (ACM TOMS 14, 88-100, 1988, section 2) from the primitive
  polynomial of degree s: m_k = 2 a_1 m_(k-1) ^ 4 a_2 m_(k-2) ^ ... ^ 2^s m_(k-s) ^ m_(k-s);
* Owen's linear matrix scramble and a digital shift (LMS+shift, Matousek, J. Complexity 14,
  527-556, 1998): per dimension a random lower-triangular binary matrix L with a unit diagonal
  applied to every direction number (bit i of L v is the parity of row i of L and v, over 30
  bits, the most significant first) and a random 30-bit shift, drawn from
  ``numpy.random.default_rng(seed)`` in scipy's order (the shift's bits, then the matrices);
* point i = shift ^ (the XOR of the scrambled direction numbers selected by the bits of the
  Gray code i ^ (i >> 1)), times 2^-30.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from magfin.core.errors import MagfinError
from magfin.studies.sobol_directions import JOE_KUO

#: Bits of each coordinate (scipy's default): 2^30 distinct points at most.
BITS = 30

#: Dimensions the embedded direction numbers cover.
MAX_DIMS = len(JOE_KUO) + 1


def _directions(dims: int) -> NDArray[np.uint64]:
    """The unscrambled direction numbers, shape (dims, BITS): v[j, k] for bit k (k = 0 the
    first, the most significant)."""
    v = np.zeros((dims, BITS), dtype=np.uint64)
    m = np.zeros((dims, BITS), dtype=np.int64)
    m[0, :] = 1
    for j in range(1, dims):
        _, s, a, init = JOE_KUO[j - 1]
        m[j, :s] = init
        for k in range(s, BITS):
            new = int(m[j, k - s]) ^ (int(m[j, k - s]) << s)
            for i in range(1, s):  # the polynomial's inner coefficients, the highest first
                if (a >> (s - 1 - i)) & 1:
                    new ^= int(m[j, k - i]) << i
            m[j, k] = new
    for k in range(BITS):
        v[:, k] = m[:, k].astype(np.uint64) << np.uint64(BITS - 1 - k)
    return v


def _scramble(v: NDArray[np.uint64], rng: np.random.Generator) -> NDArray[np.uint64]:
    """LMS+shift of the direction numbers ``v`` (dims, BITS); returns the shift, scrambles
    ``v`` in place."""
    dims = v.shape[0]
    weights = (np.uint64(1) << np.arange(BITS, dtype=np.uint64))
    shift_bits = rng.integers(2, size=(dims, BITS), dtype=np.uint32).astype(np.uint64)
    shift = shift_bits @ weights  # bit b of the shift is its draw b (least significant first)
    lower = np.tril(rng.integers(2, size=(dims, BITS, BITS), dtype=np.uint32))
    idx = np.arange(BITS)
    lower[:, idx, idx] = 1
    # row p of L as a BITS-bit number, its column 0 the most significant bit
    rows = lower.astype(np.uint64) @ (np.uint64(1) << np.arange(BITS - 1, -1, -1,
                                                                dtype=np.uint64))
    # bit (BITS - 1 - p) of the new v_jk is the parity of row p and v_jk
    parity = np.bitwise_count(rows[:, None, :] & v[:, :, None]) & np.uint8(1)
    v[:] = parity.astype(np.uint64) @ (np.uint64(1) << np.arange(BITS - 1, -1, -1,
                                                                  dtype=np.uint64))
    return np.asarray(shift, dtype=np.uint64)


def sobol_points(dims: int, m: int, seed: int) -> NDArray[np.float64]:
    """The first 2^m scrambled Sobol' points in ``dims`` dimensions.

    Parameters
    ----------
    dims : int
        Dimensions, 1 to :data:`MAX_DIMS`.
    m : int
        log2 of the number of points, 0 to :data:`BITS`.
    seed : int
        Seed of the scramble (as ``scipy.stats.qmc.Sobol(..., seed=seed)``).

    Returns
    -------
    ndarray, shape (2^m, dims)
        Points in [0, 1).

    Raises
    ------
    MagfinError
        ``dims`` or ``m`` out of range.
    """
    if not 1 <= dims <= MAX_DIMS:
        raise MagfinError("dims", dims, f"1 to {MAX_DIMS} dimensions")
    if not 0 <= m <= BITS:
        raise MagfinError("m", m, f"0 to {BITS} (2^m points)")
    v = _directions(dims)
    shift = _scramble(v, np.random.default_rng(seed))
    i = np.arange(2**m, dtype=np.uint64)
    gray = i ^ (i >> np.uint64(1))
    x = np.broadcast_to(shift, (i.size, dims)).copy()
    for k in range(m):  # bit k of the Gray code selects direction number k
        on = ((gray >> np.uint64(k)) & np.uint64(1)).astype(bool)
        x[on] ^= v[:, k]
    return x.astype(np.float64) * 2.0**-BITS
