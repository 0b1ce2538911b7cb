"""The Examples of the public docstrings run as doctests: the package's
names (infilljoint.__all__), the compiled module's functions and classes
(python/src/*.cpp) and the modules the Python reference documents. Each
example prints its numbers with a fixed format, so the expected text is the
same on every platform; `ij` and `np` are in scope as the package's
docstring says."""
from __future__ import annotations

import doctest
import inspect
from pathlib import Path

import numpy as np
import pytest

import infilljoint as ij
from infilljoint import _core, calibration, paths, reversal

MODULES = (ij, _core, paths, calibration, reversal)
FLAGS = doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE
#: examples that need the installed package's lib/ folder (the C library, the
#: CMake files), absent when the package is imported from the source tree
INSTALLED_ONLY = {"infilljoint.get_library", "infilljoint.get_cmake_dir"}


def _doctests() -> dict:
    """name -> DocTest of every docstring with examples in MODULES."""
    finder = doctest.DocTestFinder()
    found = {}
    for mod in MODULES:
        for t in finder.find(mod, globs={"ij": ij, "np": np}):
            if t.examples:
                found.setdefault(t.name, t)  # ij re-exports names of _core and paths: run each once
    return found


TESTS = _doctests()


def _run(test: doctest.DocTest) -> tuple[int, str]:
    report = []
    runner = doctest.DocTestRunner(optionflags=FLAGS)
    runner.run(test, out=report.append)
    return runner.failures, "".join(report)


@pytest.mark.parametrize("name", sorted(TESTS))
def test_example_runs(name):
    if name in INSTALLED_ONLY and not (Path(ij.__file__).parent / "lib").is_dir():
        pytest.skip("the package is imported from the source tree: lib/ is made by pip install")
    failures, report = _run(TESTS[name])
    assert failures == 0, report


def _public_members(obj) -> list:
    """obj and its public methods (properties and dataclass fields are one-line docs)."""
    out = [obj]
    if inspect.isclass(obj):
        for k, v in vars(obj).items():
            if not k.startswith("_") and callable(v) and not isinstance(v, type):
                out.append(getattr(obj, k))
    return out


def test_every_public_name_has_an_example():
    """Every name of infilljoint.__all__, and every public method of its
    classes, carries an Examples section that the finder picked up."""
    missing = []
    for name in ij.__all__:
        for obj in _public_members(getattr(ij, name)):
            qual = getattr(obj, "__qualname__", name)
            if ">>> " not in (obj.__doc__ or "") or "Examples\n" not in inspect.cleandoc(obj.__doc__ or ""):
                missing.append(qual)
    assert missing == []
    assert len(TESTS) >= 30  # the finder sees the compiled module's docstrings too
    assert any(n.startswith("infilljoint._core.Joint.step") for n in TESTS)


def test_a_wrong_example_fails():
    """The harness can fail: an example whose printed value is off by one in
    the last digit is reported."""
    src = ">>> print(f\"{ij.friction_line(ij.Parameters(), sigma=5.0):.4f}\")\n0.5544\n"
    test = doctest.DocTestParser().get_doctest(src, {"ij": ij}, "wrong", None, 0)
    failures, report = _run(test)
    assert failures == 1 and "0.5543" in report
