"""A content-addressed cache of the report's sections: a second ``magfin reproduce`` of the same
design, with the same magfin, copies each section's results instead of computing them again.

Each step of the report (Table 1, each figure, the backbone table, the stability map, the closed
loop, ...) is a deterministic function of the design and of magfin's code. Its cache key is the
SHA-256 of the step's name, the design as TOML (:func:`magfin.design.files.design_to_toml`, which
loads back equal: every value the design states), magfin's version and a digest of magfin's own
source files, so that an edited magfin never serves an old result. What a step leaves behind is
kept: the files it wrote into the report folder (bytes) and what it added to the report's state
(:class:`~magfin.paper.run_state.RunState`: its blocks, figures, notices, assumptions, turns).

A hit restores exactly that, so the report is the same file for file (``report.md`` differs only
in the timings it states). A changed option or magfin recomputes every step; a changed design
recomputes every step that reads what changed. A step's key leaves out only the design's tables
the step is declared not to read (``ignores``: e.g. the paper's Figs. 2-5 do not read the coil's
electrics, so a new wire or driver recomputes the coil sizing and the closed loop, not the phase
portraits; the coil's geometry stays in every key, since it sets where the fin touches), and
tests/test_section_cache.py holds each declaration to the step by running it on two designs
that differ there: a partial key that missed a dependency would serve a wrong number
silently.

Where: ``$MAGFIN_CACHE_DIR``, else ``$XDG_CACHE_HOME/magfin``, else ``~/.cache/magfin``; the
entries of the least recently used designs beyond :data:`MAX_ENTRIES` are removed. An entry that
cannot be read (truncated, from another Python) is a miss, never an error. ``--no-cache``
bypasses it (nothing read, nothing written), as does the environment variable ``MAGFIN_NO_CACHE``
set to anything.
"""

from __future__ import annotations

import hashlib
import json
import os
import pickle
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from magfin.core.errors import MagfinError
from magfin.core.version import __version__
from magfin.io.writers import write_file
from magfin.paper.run_state import RunState

#: Entries (one per step and design) kept; the oldest beyond are removed after a run.
MAX_ENTRIES = 400
#: The RunState fields a step may change, and how: dicts are updated, lists appended to (or,
#: when a step changed earlier items, replaced), values replaced.
_DICTS = ("files", "figures", "sections", "figure_notes", "figure_says")
_LISTS = ("notices", "assumptions")
_VALUES = ("turns", "winding_turns", "amplitude_problem")
_FORMAT = 3  # bump when the entry layout changes


def cache_root() -> Path:
    """Where the entries live (see the module's docstring).

    Returns
    -------
    Path
    """
    env = os.environ.get("MAGFIN_CACHE_DIR")
    if env:
        return Path(env) / "reproduce"
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "magfin" / "reproduce"


_SOURCE_DIGEST: str | None = None


def source_digest() -> str:
    """SHA-256 over magfin's Python sources and data files (names and bytes), once a process.

    Returns
    -------
    str
        Hex digest.
    """
    global _SOURCE_DIGEST
    if _SOURCE_DIGEST is None:
        root = Path(__file__).resolve().parents[1]
        h = hashlib.sha256()
        for p in sorted(root.rglob("*")):
            if p.suffix in (".py", ".toml", ".csv") and "__pycache__" not in p.parts:
                h.update(str(p.relative_to(root)).encode())
                h.update(p.read_bytes())
        _SOURCE_DIGEST = h.hexdigest()
    return _SOURCE_DIGEST


@dataclass
class StepRecord:
    """What one step left behind: files written (name -> bytes) and its changes to the state.

    Parameters
    ----------
    files : dict of str to bytes
        Files written, by name.
    dicts, lists, values : dict
        The step's changes to the state's dict, list and plain fields.
    """

    files: dict[str, bytes] = field(default_factory=dict)
    dicts: dict[str, dict[Any, Any]] = field(default_factory=dict)
    lists: dict[str, tuple[str, list[Any]]] = field(default_factory=dict)
    values: dict[str, Any] = field(default_factory=dict)


def _bytes(v: Any) -> bytes:
    try:
        return pickle.dumps(v, protocol=pickle.HIGHEST_PROTOCOL)
    except (pickle.PicklingError, TypeError, AttributeError):
        return repr(("unpicklable", id(v))).encode()


def _snapshot(run: RunState) -> dict[str, Any]:
    """The state's fields as bytes (dicts per key, lists per item): a step that changes a value
    in place is seen too."""
    snap: dict[str, Any] = {}
    for n in _DICTS:
        snap[n] = {k: _bytes(v) for k, v in getattr(run, n).items()}
    for n in _LISTS:
        snap[n] = [_bytes(v) for v in getattr(run, n)]
    for n in _VALUES:
        snap[n] = _bytes(getattr(run, n))
    return snap


def _folder_state(folder: Path) -> dict[str, tuple[int, int]]:
    return {str(p.relative_to(folder)): (p.stat().st_size, p.stat().st_mtime_ns)
            for p in folder.rglob("*") if p.is_file()}


class SectionCache:
    """The cache for one reproduction of ``design_toml``; ``enabled=False`` makes every lookup a
    miss and every store a no-op.

    Parameters
    ----------
    design_toml : str
        The design's TOML text (part of every key).
    enabled : bool
        Use the cache (``MAGFIN_NO_CACHE`` turns it off too).
    root : Path or None
        Where the entries live; None: :func:`cache_root`.
    ignores : mapping of str to tuple of str
        Per step, the design's values it does not read, as TOML tables or ``table.key`` (e.g.
        ``"coil.current_limit"``): they are left out of its key, so that a design that changed
        only there restores the step.
        tests/test_section_cache.py holds each declaration to the step (the step gives the
        same record on two designs that differ there).
    """

    def __init__(self, design_toml: str, *, enabled: bool = True,
                 root: Path | None = None,
                 ignores: Mapping[str, tuple[str, ...]] | None = None) -> None:
        self.enabled = enabled and not os.environ.get("MAGFIN_NO_CACHE")
        self.root = cache_root() if root is None else root
        self.design_toml = design_toml
        self.ignores = dict(ignores or {})
        self._parts = tomllib.loads(design_toml)
        self._held: dict[str, StepRecord] = {}
        self.hits: list[str] = []
        self.misses: list[str] = []

    def design_key(self, label: str) -> str:
        """The part of step ``label``'s key that comes from the design: its TOML, or, for a step
        that ignores some of the design's tables, the rest of it as canonical JSON.

        Parameters
        ----------
        label : str
            The step's name.

        Returns
        -------
        str
        """
        ignored = self.ignores.get(label, ())
        if not ignored:
            return self.design_toml
        kept = {k: v for k, v in self._parts.items() if k not in ignored}
        for name in ignored:
            table, _, key = name.partition(".")
            if key and isinstance(kept.get(table), dict):
                kept[table] = {k: v for k, v in kept[table].items() if k != key}
        return json.dumps(kept, sort_keys=True) + "\0ignores " + ",".join(sorted(ignored))

    def key(self, label: str) -> str:
        """The entry's key for step ``label``.

        Parameters
        ----------
        label : str
            The step's name.

        Returns
        -------
        str
            SHA-256 hex digest of the format, the version, the sources, the label and the design.
        """
        h = hashlib.sha256()
        for part in (str(_FORMAT), __version__, source_digest() if self.enabled else "", label,
                     self.design_key(label)):
            h.update(part.encode())
            h.update(b"\0")
        return h.hexdigest()

    def _path(self, label: str) -> Path:
        k = self.key(label)
        return self.root / k[:2] / f"{k}.pickle"

    def has(self, label: str) -> bool:
        """Whether ``label`` has an entry that loads (checked before a run decides what to
        start); the entry is kept for :meth:`run`, so that what was decided on is what is
        restored (an entry that cannot be read is a miss here too).

        Parameters
        ----------
        label : str
            The step's name.

        Returns
        -------
        bool
        """
        if not self.enabled:
            return False
        record = self._held.get(label) or self._load(label)
        if record is None:
            return False
        self._held[label] = record
        return True

    def run(self, label: str, run: RunState, compute: Any) -> bool:
        """Restore step ``label`` into ``run`` from the cache, or call ``compute()`` and store
        what it left; True on a hit.

        Parameters
        ----------
        label : str
            The step's name.
        run : RunState
            The running report.
        compute : callable
            Runs the step (no arguments).

        Returns
        -------
        bool
        """
        if self.enabled:
            record = self._held.pop(label, None) or self._load(label)
            if record is not None:
                self._apply(record, run)
                self.hits.append(label)
                return True
        before, files_before = _snapshot(run), _folder_state(run.folder)
        compute()
        self.misses.append(label)
        if self.enabled:
            self._store(label, self._record(run, before, files_before))
        return False

    def _load(self, label: str) -> StepRecord | None:
        p = self._path(label)
        try:
            with open(p, "rb") as f:
                record = pickle.load(f)
        except FileNotFoundError:
            return None
        except Exception:
            return None
        if not isinstance(record, StepRecord):
            return None
        os.utime(p)  # recently used
        return record

    @staticmethod
    def _record(run: RunState, before: dict[str, Any],
                files_before: dict[str, tuple[int, int]]) -> StepRecord:
        rec = StepRecord()
        after = _folder_state(run.folder)
        rec.files = {n: (run.folder / n).read_bytes() for n, st in after.items()
                     if files_before.get(n) != st}
        for n in _DICTS:
            old, new = before[n], getattr(run, n)
            if set(old) - set(new):
                raise ValueError(f"a report step removed entries of RunState.{n}")
            rec.dicts[n] = {k: v for k, v in new.items() if old.get(k) != _bytes(v)}
        for n in _LISTS:
            old, new = before[n], getattr(run, n)
            if [_bytes(v) for v in new[:len(old)]] == old:
                rec.lists[n] = ("extend", list(new[len(old):]))
            else:  # e.g. items put first: the whole list
                rec.lists[n] = ("replace", list(new))
        for n in _VALUES:
            if _bytes(getattr(run, n)) != before[n]:
                rec.values[n] = getattr(run, n)
        return rec

    @staticmethod
    def _apply(rec: StepRecord, run: RunState) -> None:
        for name, data in rec.files.items():
            p = run.folder / name
            p.parent.mkdir(parents=True, exist_ok=True)
            write_file(p, data, option="--out", force=True)
        for n, d in rec.dicts.items():
            getattr(run, n).update(d)
        for n, (how, items) in rec.lists.items():
            if how == "extend":
                getattr(run, n).extend(items)
            else:
                getattr(run, n)[:] = items
        for n, v in rec.values.items():
            setattr(run, n, v)

    def _store(self, label: str, rec: StepRecord) -> None:
        p = self._path(label)
        try:
            data = pickle.dumps(rec, protocol=pickle.HIGHEST_PROTOCOL)
            p.parent.mkdir(parents=True, exist_ok=True)
            write_file(p, data, option="MAGFIN_CACHE_DIR", force=True)
        except (OSError, MagfinError, pickle.PicklingError, TypeError, AttributeError):
            return  # a cache that cannot be written only costs time

    def prune(self, keep: int = MAX_ENTRIES) -> None:
        """Remove the least recently used entries beyond ``keep``.

        Parameters
        ----------
        keep : int
            Entries kept.
        """
        if not self.enabled or not self.root.is_dir():
            return
        entries = sorted(self.root.glob("*/*.pickle"), key=lambda q: q.stat().st_mtime_ns,
                         reverse=True)
        for q in entries[keep:]:
            try:
                q.unlink()
            except OSError:
                pass
