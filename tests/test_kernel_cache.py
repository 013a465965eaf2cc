"""magfin.core.kernel_cache: numba's cache entries go when any kernel source changes."""

from __future__ import annotations

import re
from pathlib import Path

from magfin.core import kernel_cache as kc
from magfin.integrate import aot


def _entries(folder: Path) -> set[str]:
    return {p.name for p in folder.iterdir() if p.suffix in (".nbi", ".nbc")}


def test_entries_go_when_the_stamp_differs(tmp_path: Path) -> None:
    src = tmp_path / "pkg"
    (src / "integrate").mkdir(parents=True)
    (src / "integrate" / "a.py").write_text("x = 1\n")
    cache = src / "integrate" / "__pycache__"
    cache.mkdir()
    for name in ("a.f-1.py311.nbi", "a.f-1.py311.1.nbc", "a.cpython-311.pyc"):
        (cache / name).write_text("old")
    first = kc.sources_digest(src, ("integrate/a.py",))
    # no stamp yet (entries of unknown sources): removed, the bytecode kept, the stamp written
    assert kc.clear_stale(cache, first)
    assert _entries(cache) == set() and (cache / "a.cpython-311.pyc").exists()
    # entries compiled since, under the same sources: kept
    (cache / "a.f-1.py311.nbi").write_text("new")
    assert not kc.clear_stale(cache, kc.sources_digest(src, ("integrate/a.py",)))
    assert _entries(cache) == {"a.f-1.py311.nbi"}
    # one source edited: the digest moves, the entries go
    (src / "integrate" / "a.py").write_text("x = 2\n")
    second = kc.sources_digest(src, ("integrate/a.py",))
    assert second != first
    assert kc.clear_stale(cache, second) and _entries(cache) == set()


def test_a_folder_that_cannot_be_written_is_left(tmp_path: Path) -> None:
    missing = tmp_path / "no" / "such" / "__pycache__"  # its parent does not exist
    assert not kc.clear_stale(missing, "abc")


def test_the_sources_are_every_file_compiled_into_a_kernel() -> None:
    # every module that jits through magfin.core.jit, and every file the AOT module's stamp
    # names (the constants the kernels read), is part of the stamp
    root = kc.PACKAGE
    jitted = {str(p.relative_to(root)) for p in root.rglob("*.py")
              if re.search(r"^from magfin\.core\.jit import", p.read_text(), re.M)}
    assert jitted <= set(kc.KERNEL_SOURCES)
    assert set(aot.SOURCES) <= set(kc.KERNEL_SOURCES)
    assert all((root / rel).is_file() for rel in kc.KERNEL_SOURCES)


def test_the_installed_caches_are_stamped() -> None:
    # importing magfin.core.jit (here, through any kernel module) stamps the kernels' folders
    # with the current sources, so a later process finds nothing to remove
    import magfin.core.jit  # noqa: F401

    digest = kc.sources_digest()
    folder = kc.PACKAGE / "integrate" / "__pycache__"
    if folder.is_dir() and (folder / kc.STAMP_NAME).exists():
        assert (folder / kc.STAMP_NAME).read_text() == digest
        assert not kc.clear_stale(folder, digest)
