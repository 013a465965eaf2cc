"""Documentation checks: docstrings exist and match signatures, examples run, versions agree."""

from __future__ import annotations

import doctest
import importlib
import inspect
import pkgutil
import re
from pathlib import Path
from types import ModuleType

import pytest
from numpydoc.docscrape import ClassDoc, FunctionDoc

import magfin

ROOT = Path(__file__).resolve().parents[1]
SRC = Path(magfin.__file__).parent

# Known gaps in modules other engineers own, listed so that a new gap fails and a fixed one
# must be removed from here (the test compares the sets, as python-control's docstring test does).
KNOWN_UNDOCUMENTED: set[str] = set()
KNOWN_PARAMETER_MISMATCH: set[str] = set()


def _module_names() -> list[str]:
    # __main__ runs the command line on import
    return [m.name for m in pkgutil.walk_packages(magfin.__path__, "magfin.")
            if not m.name.endswith("__main__")]


def _import(name: str) -> ModuleType:
    try:
        return importlib.import_module(name)
    except ImportError as exc:  # an optional dependency (e.g. dash for magfin.explore)
        pytest.skip(f"{name}: {exc}")


def _public(kind: str) -> dict[str, object]:
    found: dict[str, object] = {}
    for name in _module_names():
        mod = _import(name)
        for attr, obj in vars(mod).items():
            if attr.startswith("_") or getattr(obj, "__module__", None) != mod.__name__:
                continue
            if inspect.isfunction(obj) or (kind == "any" and inspect.isclass(obj)):
                found[f"{name}.{attr}"] = obj
    return found


def test_public_functions_and_classes_have_docstrings() -> None:
    missing = {name for name, obj in _public("any").items() if not inspect.getdoc(obj)}
    assert missing == KNOWN_UNDOCUMENTED


def _documented(obj: object) -> set[str] | None:
    sections = FunctionDoc(obj)["Parameters"]
    if not sections:
        return None
    return {n.strip().lstrip("*") for p in sections for n in p.name.split(",")}


def test_documented_parameters_are_the_signature() -> None:
    """Where a Parameters section exists, it names exactly the function's parameters."""
    wrong = set()
    for name, obj in _public("functions").items():
        documented = _documented(obj)
        if documented is None:
            continue
        sig = inspect.signature(obj)  # type: ignore[arg-type]
        params = {p for p in sig.parameters if p not in ("self", "cls")}
        if documented != params:
            wrong.add(name)
    assert wrong == KNOWN_PARAMETER_MISMATCH


def _own_constructor(cls: type) -> bool:
    """Whether magfin defines ``cls``'s constructor (its own ``__init__``, a dataclass's).

    A class that inherits its constructor from a library (a click command, an Enum, an
    exception's ``*args``) is documented there; a Protocol is not constructed.
    """
    for klass in cls.__mro__:
        init = vars(klass).get("__init__") or vars(klass).get("__new__")
        if init is not None:
            return getattr(init, "__module__", "").startswith("magfin")
    return False


def _callables() -> dict[str, tuple[object, list[str]]]:
    """Every public function, public method of a public class, and public class with its own
    constructor, each with the parameters its docstring must name.

    Properties are left out: numpydoc documents them as attributes, by their docstring's summary.
    The CLI's click commands are not functions (they are ``click.Command`` objects) and are left
    out too: their documentation is their ``--help``, which docs/commands.md renders.
    """
    found: dict[str, tuple[object, list[str]]] = {}
    for name, obj in _public("any").items():
        if inspect.isclass(obj):
            members = {}
            for attr, member in vars(obj).items():
                if isinstance(member, staticmethod | classmethod):
                    member = member.__func__
                if not attr.startswith("_") and inspect.isfunction(member):
                    members[f"{name}.{attr}"] = member
            if _own_constructor(obj):
                members[name] = obj
        else:
            members = {name: obj}
        for qual, member in members.items():
            sig = inspect.signature(member)  # type: ignore[arg-type]
            found[qual] = (member, [p for p in sig.parameters if p not in ("self", "cls")])
    return found


def _gaps(obj: object, params: list[str]) -> list[str]:
    doc = ClassDoc(obj) if inspect.isclass(obj) else FunctionDoc(obj)
    gaps = []
    if params and not doc["Parameters"]:
        gaps.append("Parameters")
    if not inspect.isclass(obj):
        returns = inspect.signature(obj).return_annotation  # type: ignore[arg-type]
        if returns not in (None, "None", inspect.Signature.empty) and not (
                doc["Returns"] or doc["Yields"]):
            gaps.append("Returns")
    return gaps


def test_public_callables_document_parameters_and_returns() -> None:
    """issue 25: every public function, method and constructor has numpydoc Parameters (when
    it takes any) and Returns or Yields (when it returns something); the sections name exactly
    the signature's parameters, each with a type."""
    gaps, wrong, untyped = {}, {}, set()
    for name, (obj, params) in _callables().items():
        if missing := _gaps(obj, params):
            gaps[name] = missing
        doc = ClassDoc(obj) if inspect.isclass(obj) else FunctionDoc(obj)
        named = {n.strip().lstrip("*") for p in doc["Parameters"] for n in p.name.split(",")}
        if doc["Parameters"] and named != set(params):
            wrong[name] = f"{name}: documents {sorted(named)}, takes {sorted(params)}"
        untyped |= {f"{name}: {p.name.split(',')[0]}" for p in doc["Parameters"]
                    if not p.type.strip()}
    new = sorted(f"{n} lacks {' and '.join(g)}" for n, g in gaps.items()
                 if n not in KNOWN_WITHOUT_SECTIONS)
    fixed = sorted(KNOWN_WITHOUT_SECTIONS - set(gaps))
    assert not new, "\n".join(new)
    assert not fixed, "documented now, remove from KNOWN_WITHOUT_SECTIONS:\n" + "\n".join(fixed)
    assert set(wrong) <= KNOWN_NAMES_DIFFER, "\n".join(
        sorted(wrong[n] for n in set(wrong) - KNOWN_NAMES_DIFFER))
    assert set(wrong) == KNOWN_NAMES_DIFFER, "names agree now, remove from KNOWN_NAMES_DIFFER"
    # each entry is "name : type" (with the SI unit where physical, e.g. "float, m")
    assert untyped <= KNOWN_UNTYPED, "no type:\n" + "\n".join(sorted(untyped - KNOWN_UNTYPED))
    assert untyped == KNOWN_UNTYPED, "typed now, remove from KNOWN_UNTYPED"


def _source(name: str) -> Path:
    path = SRC.parent / name.replace(".", "/")
    return path / "__init__.py" if path.is_dir() else path.with_suffix(".py")


DOCTEST_MODULES = sorted(name for name in _module_names()
                         if ">>>" in _source(name).read_text(encoding="utf-8"))


def test_some_modules_have_examples() -> None:
    assert {"magfin.design.files", "magfin.dynamics.equilibria",
            "magfin.dynamics.period"} <= set(DOCTEST_MODULES)


@pytest.mark.parametrize("name", DOCTEST_MODULES)
def test_docstring_examples_run(name: str) -> None:
    mod = _import(name)
    tests = [t for t in doctest.DocTestFinder().find(mod) if t.examples]
    assert tests, f"{name} has '>>>' in its source but no examples doctest can find"
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    for test in tests:
        runner.run(test)
    result = runner.summarize(verbose=False)
    assert result.failed == 0, f"{result.failed} of {result.attempted} examples failed in {name}"


def test_version_is_one_source() -> None:
    """The changelog's newest entry and the citation file carry magfin.__version__."""
    changelog = (ROOT / "CHANGELOG.md").read_text(encoding="utf-8")
    newest = re.search(r"^## (\S+)", changelog, re.MULTILINE)
    assert newest is not None and newest.group(1) == magfin.__version__
    cff = (ROOT / "CITATION.cff").read_text(encoding="utf-8")
    assert re.search(rf"^version: {re.escape(magfin.__version__)}$", cff, re.MULTILINE)


def test_readme_designs_ship_with_the_repository() -> None:
    # issue 25: the README named fin_in_water.toml and my_fin.toml, which a clone did not have
    from magfin.design.files import load_design
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    named = set(re.findall(r"--design (\S+\.toml)", readme))
    assert named, "the README shows commands on design files"
    for name in sorted(named):
        assert (ROOT / name).is_file(), f"README names {name}, not in the repository"
        assert load_design(ROOT / name).mass > 0


# Callables that lack a Parameters or a Returns section (none now: the last ones, in modules at
# the 500-line limit of tests/test_layers.py, were documented by splitting those modules). Remove
# a name once it has them; a new name must not appear.
KNOWN_WITHOUT_SECTIONS: set[str] = set()
KNOWN_NAMES_DIFFER: set[str] = set()

# Entries that refer to another function's parameters ("As :func:`run_control`") instead of
# typing each of the names they group.
KNOWN_UNTYPED: set[str] = {
    "magfin.control.controllers.run_controller: t_end",
    "magfin.control.driven.run_driven: model",
    "magfin.control.driven.run_driven: t_end",
    "magfin.control.loop.assemble_run: controller",
    "magfin.control.loop.run_pid: periods",
    "magfin.fluid.hydrodynamics.moving_mass: fin",
    "magfin.structure.flexible_fin.reduce_fin: fin",
    "magfin.studies.water_design.FlexibleDesign: magnets",
    "magfin.studies.water_design.FlexibleDesign: name",
    "magfin.studies.water_design.flexible_design: n_modes",
}
