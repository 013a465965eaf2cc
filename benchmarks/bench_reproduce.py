"""Wall time and CPU-seconds of a cold ``magfin reproduce`` on the paper's design, against the
10 s target of issue 26, and where the time went, step by step, in both of its processes.

Each run is a fresh interpreter (``python -m magfin reproduce --no-cache``), so imports, font
caches and everything else a user's first run pays are included (numba's cache is the one the
install step filled). CPU-seconds are those of the command and every process it started. The
baseline, measured in the same session, is a fresh interpreter that only imports magfin, numpy,
scipy and matplotlib: the floor any command pays. The matplotlib font cache is left as it is
(it is built once per machine).
With ``--against SRC`` (the ``src`` folder of another checkout, its kernels built there with
``PYTHONPATH=SRC python -m magfin.integrate.warm``), each repeat also runs that version
(``PYTHONPATH=SRC``), alternated with this one in the same minutes, and prints both and the
ratio of each pair: the host's speed swings, so compare runs taken side by side. A fixed
pure-Python loop timed before each pair shows how fast the host was.
With ``--design FILE`` every run reproduces that design instead of the paper's.
Run: .venv/bin/python benchmarks/bench_reproduce.py [REPEATS] [--against SRC] [--design FILE]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

TARGET = 10.0  # s, issue 26: "reproduce cold in under 10 s wall on 2 cores"


def timed(argv: list[str], src: str | None = None) -> tuple[float, float]:
    """(wall s, CPU-s of the command and its children); ``src``: import magfin from there."""
    env = {**os.environ, "PYTHONDONTWRITEBYTECODE": "1"}
    if src is not None:
        env["PYTHONPATH"] = src
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(argv, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                   env=env)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def probe() -> float:
    """CPU-s of a fixed pure-Python loop: the same work each time, so its time shows the host's
    speed at that moment."""
    c0 = time.process_time()
    s = 0
    for i in range(30_000_000):
        s += i
    return time.process_time() - c0


def command(out: Path, design: str | None) -> list[str]:
    """The ``reproduce --no-cache`` command line writing into ``out``."""
    argv = [sys.executable, "-m", "magfin", "reproduce", "--no-cache", "--out", str(out)]
    return argv + (["--design", design] if design is not None else [])


def against(repeats: int, src: str, design: str | None) -> None:
    """This version and the one in ``src``, alternated, ``repeats`` pairs."""
    print(f"cores available: {os.cpu_count()}; against {src}; design {design or 'paper'}")
    ratios = []
    for _ in range(repeats):
        host = probe()
        pair = []
        for where in (src, None):
            with tempfile.TemporaryDirectory() as tmp:
                pair.append(timed(command(Path(tmp) / "results", design), where))
        (bw, bc), (nw, nc) = pair
        ratios.append(nw / bw)
        print(f"host loop {host:5.2f} CPU-s | other {bw:6.2f} s {bc:6.2f} CPU-s | this "
              f"{nw:6.2f} s {nc:6.2f} CPU-s | this/other {nw / bw:.2f} wall, {nc / bc:.2f} CPU")
    print(f"this/other wall: {min(ratios):.2f}-{max(ratios):.2f} over {repeats} pairs")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("repeats", nargs="?", type=int, default=None,
                        help="runs (pairs with --against); default 2 (3 pairs)")
    parser.add_argument("--against", metavar="SRC", help="another checkout's src folder")
    parser.add_argument("--design", metavar="FILE", help="a design TOML (default: the paper's)")
    args = parser.parse_args()
    if args.design is not None:  # a design the command refuses: its one line, before any run
        from magfin.core.errors import MagfinError
        from magfin.design.files import load_design

        try:
            load_design(args.design, option="--design")
        except MagfinError as exc:
            print(f"bench_reproduce: error: {exc}", file=sys.stderr)
            sys.exit(2)
    if args.against is not None:
        against(args.repeats or 3, args.against, args.design)
        return
    repeats = args.repeats or 2
    py = sys.executable
    base = min((timed([py, "-c", "import magfin, numpy, scipy.integrate, matplotlib.pyplot"])
                for _ in range(repeats)), key=lambda r: r[0])
    runs = []
    steps: dict[str, dict[str, float]] = {}
    for _ in range(repeats):
        with tempfile.TemporaryDirectory() as tmp:
            out = Path(tmp) / "results"
            runs.append(timed(command(out, args.design)))
            steps = json.loads((out / "summary.json").read_text())["cpu_seconds"]
    best = min(runs, key=lambda r: r[0])
    print(f"cores available: {os.cpu_count()}")
    print(f"baseline (fresh interpreter, imports only): {base[0]:6.2f} s wall, "
          f"{base[1]:6.2f} CPU-s")
    print(f"magfin reproduce --no-cache, {args.design or 'paper design'}: {best[0]:6.2f} s wall, "
          f"{best[1]:6.2f} "
          f"CPU-s (best of {repeats}: "
          + ", ".join(f"{w:.2f} s / {c:.2f} CPU-s" for w, c in runs) + ")")
    print(f"ratio to baseline: {best[0] / base[0]:5.1f}x wall; fraction of the {TARGET:g} s "
          f"target: {best[0] / TARGET:.2f}")
    print("steps of the last run: first process (CPU-s, wall s; for a worker's step the wall "
          "is the wait), worker (CPU-s, wall s)")
    for name, row in sorted(steps.items(), key=lambda kv: -(kv[1]["main_cpu"]
                                                              + kv[1].get("worker_cpu", 0.0))):
        worker = (f"   worker {row['worker_cpu']:6.2f} CPU-s {row['worker_wall']:6.2f} s"
                  if "worker_cpu" in row else "")
        if "taken_back_cpu" in row:
            worker = (f"   taken back {row['taken_back_cpu']:6.2f} CPU-s (in the first "
                      "process, during an earlier step)")
        print(f"  main {row['main_cpu']:6.2f} CPU-s {row['main_wall']:6.2f} s{worker}  {name}")


if __name__ == "__main__":
    main()
