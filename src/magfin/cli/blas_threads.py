"""One OpenBLAS thread per process for the command line, unless the user set it.

Imported by :mod:`magfin.cli` before anything imports numpy (OpenBLAS reads the variable once,
when numpy loads it); processes the commands start inherit it. The command line's linear algebra
is on small matrices (panel methods of a few hundred unknowns, Jacobians of 2 to 8 states), where
a second OpenBLAS thread spin-waits more than it computes, and ``reproduce`` already keeps both
cores busy with two processes: measured on this 2-core machine, a cold ``magfin reproduce`` went
from 14.7-16.7 to 13.5-14.3 CPU-s and from 8.7-9.8 to 7.9-8.8 s wall (3 alternating runs each,
2026-12-21). A value the user set (``OPENBLAS_NUM_THREADS``, or ``OMP_NUM_THREADS``, which
OpenBLAS also reads) is left as it is; the library itself (``import magfin``) sets nothing.
"""

from __future__ import annotations

import os

if "OPENBLAS_NUM_THREADS" not in os.environ and "OMP_NUM_THREADS" not in os.environ:
    os.environ["OPENBLAS_NUM_THREADS"] = "1"
