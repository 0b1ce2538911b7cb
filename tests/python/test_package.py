"""The package's shape (issue 13): no import circle, no module over 600
lines, the pure-Python parts import without the compiled core, one version
(CMakeLists.txt's project() line). The type stub's checks are in
test_stub.py."""
from __future__ import annotations

import ast
import re
import subprocess
import sys
from pathlib import Path

import infilljoint as ij
from infilljoint import _core

ROOT = Path(__file__).resolve().parents[2]
PKG = ROOT / "python" / "infilljoint"
MAX_LINES = 600


def _module_of(path: Path) -> str:
    rel = path.relative_to(PKG.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def import_graph() -> dict:
    """module -> package modules it imports (at module level or inside functions)."""
    mods = {_module_of(p): p for p in PKG.rglob("*.py")}
    graph = {}
    for name, path in mods.items():
        pkg = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
        deps = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                deps |= {a.name for a in node.names}
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    up = pkg.split(".")[: len(pkg.split(".")) - (node.level - 1)]
                    base = ".".join(up + ([node.module] if node.module else []))
                deps |= {f"{base}.{a.name}" for a in node.names} | {base}
        graph[name] = sorted(d for d in deps if d in mods and d != name)
    return graph


def find_cycle(graph: dict):
    """A list of modules forming a cycle, or None (depth-first search)."""
    state, stack = {}, []

    def visit(n):
        state[n] = 1
        stack.append(n)
        for m in graph[n]:
            # a submodule importing its own package's __init__ is not a cycle Python sees
            if n.startswith(m + "."):
                continue
            if state.get(m) == 1:
                return stack[stack.index(m):] + [m]
            if m not in state and (c := visit(m)):
                return c
        state[n] = 2
        stack.pop()
        return None

    for n in graph:
        if n not in state and (c := visit(n)):
            return c
    return None


def test_import_graph_has_no_cycle():
    g = import_graph()
    assert "infilljoint.validation" in g["infilljoint.cli"]  # the graph sees imports inside functions
    assert find_cycle(g) is None, find_cycle(g)
    assert find_cycle({"a": ["b"], "b": ["c"], "c": ["a"]}) == ["a", "b", "c", "a"]  # the check can fail


def test_no_module_over_600_lines():
    sizes = {p.name: len(p.read_text().splitlines()) for p in PKG.rglob("*.py")}
    assert max(sizes.values()) < MAX_LINES, sorted(sizes.items(), key=lambda kv: -kv[1])[:3]


def test_pure_python_parts_import_without_the_core():
    """dem/__init__.py says the DEM tools need no compiled core: true for them,
    data, features and the CSV helpers; the core's names say what is missing."""
    code = (
        "import sys; sys.modules['infilljoint._core'] = None\n"
        "import infilljoint, infilljoint.dem, infilljoint.data, infilljoint.features, infilljoint.outputs\n"
        "from infilljoint.dem.run import run_all\n"
        "assert infilljoint.features.paper_u_at(20.0) == 0.58\n"
        "try:\n    infilljoint.Parameters\nexcept ImportError as e:\n    print('ImportError', e)\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, check=False)
    assert r.returncode == 0, r.stderr
    assert "ImportError infilljoint.Parameters needs the compiled module" in r.stdout


def test_one_version_from_cmake():
    m = re.search(r"project\(infilljoint\s+VERSION\s+([0-9]+\.[0-9]+\.[0-9]+)", (ROOT / "CMakeLists.txt").read_text())
    assert m, "CMakeLists.txt: no project(infilljoint VERSION x.y.z ...) line"
    assert ij.__version__ == m.group(1) == _core.version
    assert "version = " not in (ROOT / "pyproject.toml").read_text().split("[project]")[1].split("[")[0]
