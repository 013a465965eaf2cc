"""The package's architecture, enforced: layers import downwards only, no import cycle (counting
imports inside functions and under ``TYPE_CHECKING``), one module per name, no module over 500
lines.

The layers, bottom to top (a module may import its own layer or one below; within a layer the
no-cycle rule keeps the arrows one way)::

    core                                        errors, constants, JSON, numerics
    io, parts                                   the one writer, reading files; magnets, beam
    physics, magnetics, structure, fluid, hardware   the one equation of motion and its laws
    design                                      parts composed into a Model
    dynamics, integrate                         what a Model does
    control                                     controllers and closed loops
    studies, firmware                           studies of a design; the controller as C
    plotting                                    figures from plain results
    paper, explore                              the paper's report and figures; the explorer
    cli                                         the command line
"""

from __future__ import annotations

import ast
import functools
from collections import defaultdict
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "magfin"

RANK = {
    "core": 0, "io": 1, "parts": 1,
    "physics": 2, "magnetics": 2, "structure": 2, "fluid": 2, "hardware": 2,
    "design": 3, "dynamics": 4, "integrate": 4, "control": 5,
    "studies": 6, "firmware": 6, "plotting": 7, "paper": 8, "explore": 8, "cli": 9,
}
TOP = 10  # magfin/__init__.py (lazy names) and __main__.py
MAX_LINES = 500


def _modules() -> dict[str, Path]:
    out = {}
    for p in SRC.rglob("*.py"):
        parts = list(p.relative_to(SRC.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = p
    return out


MODULES = _modules()


def _resolve(name: str) -> str:
    while name and name not in MODULES:
        name = name.rpartition(".")[0]
    return name


def _imports(module: str, path: Path) -> set[str]:
    """Every magfin module ``module`` imports, wherever the import statement stands."""
    tree = ast.parse(path.read_text())
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    found: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found |= {_resolve(a.name) for a in node.names if a.name.split(".")[0] == "magfin"}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            if mod.split(".")[0] != "magfin":
                continue
            for a in node.names:
                full = f"{mod}.{a.name}"
                found.add(full if full in MODULES else _resolve(mod))
    # a string naming a module is an import too (importlib, lazy tables)
    for node in ast.walk(tree):
        if isinstance(node, ast.Constant) and isinstance(node.value, str) \
                and node.value in MODULES and node.value != "magfin":
            found.add(node.value)
    found.discard(module)
    found.discard("")
    return found


@functools.cache
def _graph() -> dict[str, set[str]]:
    """Each module's magfin imports (parsed when a test asks: not at collection, which every
    pytest-xdist worker pays)."""
    return {m: _imports(m, p) for m, p in MODULES.items()}


def _rank(module: str) -> int:
    parts = module.split(".")
    if len(parts) == 1 or parts[1] == "__main__":
        return TOP
    return RANK[parts[1]]


def test_every_folder_has_a_layer() -> None:
    folders = {p.name for p in SRC.iterdir() if p.is_dir() and (p / "__init__.py").exists()}
    assert folders == set(RANK), "a new folder needs its place in RANK (and the docstring)"
    loose = {p.name for p in SRC.glob("*.py")} - {"__init__.py", "__main__.py"}
    assert not loose, f"modules outside a layer: {sorted(loose)}"


def test_imports_go_downwards() -> None:
    upward = sorted((m, t) for m, ts in _graph().items() for t in ts if _rank(t) > _rank(m))
    assert not upward, "imports that reach up a layer:\n" + "\n".join(f"{m} -> {t}"
                                                                    for m, t in upward)


def _cycles() -> list[list[str]]:
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    found: list[list[str]] = []
    counter = [0]

    def visit(v: str) -> None:
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in _graph()[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                found.append(sorted(comp))

    for v in sorted(_graph()):
        if v not in index:
            visit(v)
    return found


def test_no_import_cycle() -> None:
    # a package's __init__ that re-exports its modules is an edge package -> module; a module
    # importing its own package's name would close a cycle and is reported too
    assert _cycles() == []


def test_the_checker_sees_every_kind_of_import(tmp_path: Path) -> None:
    # the rules above are only as good as the import reader: every form counts
    src = tmp_path / "probe.py"
    src.write_text(
        "from __future__ import annotations\n"
        "from typing import TYPE_CHECKING\n"
        "import magfin.core.errors\n"
        "if TYPE_CHECKING:\n"
        "    from magfin.design.assembly import Design\n"
        "def f():\n"
        "    from magfin.studies import sweep\n"
        "    from magfin.physics.model import Model, rhs\n"
        "    import importlib\n"
        "    return importlib.import_module('magfin.cli.common')\n")
    assert _imports("magfin.dynamics.probe", src) == {
        "magfin.core.errors", "magfin.design.assembly", "magfin.studies.sweep",
        "magfin.physics.model", "magfin.cli.common"}
    assert "magfin.design.adapters" in _graph()["magfin.design.assembly"]  # inside a method


def test_no_two_modules_share_a_name() -> None:
    names: dict[str, list[str]] = defaultdict(list)
    for m in MODULES:
        if m != "magfin":
            names[m.rpartition(".")[2]].append(m)
    clashes = {n: ms for n, ms in names.items() if len(ms) > 1}
    assert not clashes


@pytest.mark.parametrize("module", sorted(MODULES))
def test_module_size(module: str) -> None:
    lines = len(MODULES[module].read_text().splitlines())
    assert lines <= MAX_LINES, f"{module} has {lines} lines (split it: at most {MAX_LINES})"
