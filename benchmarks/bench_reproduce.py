"""Wall time of a cold ``magfin reproduce`` on the paper's design, against the 60 s target.

Each run is a fresh interpreter (``python -m magfin reproduce``), so imports, font caches and
everything else a user's first run pays are included. The baseline, measured in the same session,
is a fresh interpreter that only imports magfin, numpy, scipy and matplotlib: the floor any
command pays. The matplotlib font cache is left as it is (it is built once per machine).
Run: .venv/bin/python benchmarks/bench_reproduce.py [REPEATS]
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

TARGET = 60.0  # s, the "well under a minute, cold, on 2 cores"


def timed(argv: list[str]) -> float:
    t0 = time.perf_counter()
    subprocess.run(argv, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                   env={**os.environ, "PYTHONDONTWRITEBYTECODE": "1"})
    return time.perf_counter() - t0


def main() -> None:
    repeats = int(sys.argv[1]) if len(sys.argv) > 1 else 2
    py = sys.executable
    base = min(timed([py, "-c", "import magfin, numpy, scipy.integrate, matplotlib.pyplot"])
               for _ in range(repeats))
    runs = []
    steps: dict[str, float] = {}
    for _ in range(repeats):
        with tempfile.TemporaryDirectory() as tmp:
            out = Path(tmp) / "results"
            runs.append(timed([py, "-m", "magfin", "reproduce", "--out", str(out)]))
            steps = json.loads((out / "summary.json").read_text())["timings"]
    best = min(runs)
    print(f"cores available: {os.cpu_count()}")
    print(f"baseline (fresh interpreter, imports only): {base:6.2f} s")
    print(f"magfin reproduce, paper design, cold:        {best:6.2f} s "
          f"(best of {repeats}: {', '.join(f'{r:.2f}' for r in runs)})")
    print(f"ratio to baseline: {best / base:5.1f}x;  fraction of the {TARGET:g} s target: "
          f"{best / TARGET:.2f}")
    print("steps of the last run (s):")
    for name, sec in sorted(steps.items(), key=lambda kv: -kv[1]):
        print(f"  {sec:6.2f}  {name}")


if __name__ == "__main__":
    main()
