"""tools/setup.sh reinstalls only when a file the package is built from
changed: run in a sandbox copy of the tree with a stand-in .venv whose
python records each call (no pip, no compiler)."""
from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

FAKE_PYTHON = """#!/usr/bin/env bash
echo "$*" >> "$(dirname "$0")/../calls.log"
case "$1" in
  -m) d="$(dirname "$0")/../lib/python3.11/site-packages/infilljoint-1.0.0.dist-info"           # pip install
      mkdir -p "$d" && date +%s%N > "$d/RECORD" ;;
  -c) echo 1.0.0 ;;                                                                             # the version
esac
"""


def _needs_no_apt() -> bool:
    """setup.sh installs Debian packages when these are missing: not in a test."""
    return (Path("/usr/include/eigen3/Eigen/Core").exists() and shutil.which("g++") and shutil.which("cmake")
            and subprocess.run(["python3", "-c", "import ensurepip"], capture_output=True, check=False).returncode == 0)


@pytest.fixture
def tree(tmp_path):
    if not _needs_no_apt():
        pytest.skip("setup.sh would install Debian packages here")
    for d in ("tools",):
        (tmp_path / d).mkdir()
    shutil.copy(ROOT / "tools" / "setup.sh", tmp_path / "tools" / "setup.sh")
    for f in ("CMakeLists.txt", "pyproject.toml"):
        (tmp_path / f).write_text(f"{f}\n")
    (tmp_path / "cpp").mkdir()
    (tmp_path / "cpp" / "core.hpp").write_text("// core\n")
    (tmp_path / "python" / "infilljoint").mkdir(parents=True)
    (tmp_path / "python" / "infilljoint" / "paths.py").write_text("# paths\n")
    bin_ = tmp_path / ".venv" / "bin"
    bin_.mkdir(parents=True)
    (bin_ / "python").write_text(FAKE_PYTHON)
    (bin_ / "python").chmod(0o755)
    return tmp_path


def _setup(tree) -> tuple[str, int]:
    """Runs setup.sh; returns its output and how many pip installs it made."""
    log = tree / ".venv" / "calls.log"
    before = log.read_text().count("pip install") if log.exists() else 0
    env = dict(os.environ, IJ_NO_DEM="1", CI="")
    r = subprocess.run(["bash", "tools/setup.sh"], cwd=tree, capture_output=True, text=True, env=env, timeout=60,
                       check=False)
    assert r.returncode == 0, r.stderr
    return r.stdout, log.read_text().count("pip install") - before


def test_setup_reinstalls_only_when_a_source_changed(tree):
    out, installs = _setup(tree)
    assert installs == 1 and "installed" in out  # first run: no stamp
    out, installs = _setup(tree)
    assert installs == 0 and "up to date" in out  # nothing changed
    (tree / "cpp" / "core.hpp").write_text("// core, edited\n")
    assert _setup(tree)[1] == 1  # a C++ header
    (tree / "python" / "infilljoint" / "paths.py").write_text("# paths, edited\n")
    assert _setup(tree)[1] == 1  # a Python module (installed as a copy)
    (tree / "pyproject.toml").write_text("pyproject, edited\n")
    assert _setup(tree)[1] == 1
    assert _setup(tree)[1] == 0
    shutil.rmtree(tree / ".venv" / "lib")  # the installed package is gone: the stamp alone does not count
    assert _setup(tree)[1] == 1
    record = next((tree / ".venv" / "lib").rglob("RECORD"))
    record.write_text("another install, same version\n")  # e.g. pip install of another checkout
    assert _setup(tree)[1] == 1
    assert _setup(tree)[1] == 0


def test_setup_ignores_build_products(tree):
    _setup(tree)
    pyc = tree / "python" / "infilljoint" / "__pycache__"
    pyc.mkdir()
    (pyc / "paths.cpython-311.pyc").write_bytes(b"\0")
    (tree / "python" / "infilljoint" / "_core.cpython-311-x86_64-linux-gnu.so").write_bytes(b"\0")
    assert _setup(tree)[1] == 0
