"""The package's shape (issue 13): no import circle, no module over 600
lines, the pure-Python parts import without the compiled core, one version
(CMakeLists.txt's project() line), and a type stub that matches _core
both ways (every stub name in the module, every module name in the stub)."""
from __future__ import annotations

import ast
import inspect
import re
import subprocess
import sys
from pathlib import Path

import pytest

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


def _stub():
    return ast.parse((PKG / "_core.pyi").read_text())


def test_stub_matches_the_module():
    """Every name of _core.pyi exists in _core, with the same parameter names."""
    tree = _stub()
    checked = 0
    for node in tree.body:
        if isinstance(node, ast.FunctionDef):
            obj = getattr(_core, node.name)
            _same_args(node, obj)
            checked += 1
        elif isinstance(node, ast.ClassDef):
            cls = getattr(_core, node.name)
            for item in node.body:
                if isinstance(item, ast.FunctionDef):
                    attr = getattr(cls, item.name)
                    if item.name != "__init__" and not isinstance(inspect.getattr_static(cls, item.name), property):
                        _same_args(item, attr)
                    checked += 1
                elif isinstance(item, ast.AnnAssign):
                    assert hasattr(cls, item.target.id), (node.name, item.target.id)
                    checked += 1
        elif isinstance(node, ast.AnnAssign):
            assert hasattr(_core, node.target.id)
    public = {n for n in dir(_core) if not n.startswith("_")}
    declared = {n.name for n in tree.body if isinstance(n, (ast.FunctionDef, ast.ClassDef))}
    assert checked > 40 and declared <= public, declared - public


def _stub_names(body) -> set:
    """Names a stub body declares: functions, classes, annotated attributes."""
    names = {n.name for n in body if isinstance(n, (ast.FunctionDef, ast.ClassDef))}
    return names | {n.target.id for n in body if isinstance(n, ast.AnnAssign)}


def test_module_matches_the_stub():
    """The other way round: every public name of _core, every public member of
    its classes and every Parameters field (Parameters.names) is in the stub."""
    tree = _stub()
    public = {n for n in dir(_core) if not n.startswith("_")}
    assert public - _stub_names(tree.body) == set()
    classes = {n.name: n for n in tree.body if isinstance(n, ast.ClassDef)}
    for name, node in classes.items():
        members = {m for m in dir(getattr(_core, name)) if not m.startswith("_")}
        assert members - _stub_names(node.body) == set(), name
    fields = {n.target.id for n in classes["Parameters"].body if isinstance(n, ast.AnnAssign)} - {"names"}
    assert fields == set(_core.Parameters.names)
    assert len(fields) == len(_core.Parameters().to_dict())  # names lists every field the class holds


def _same_args(node: ast.FunctionDef, obj):
    """The stub's parameter names equal those in the binding's signature line."""
    stub = [a.arg for a in node.args.args + node.args.kwonlyargs if a.arg != "self"]
    sig = (obj.__doc__ or "").splitlines()[0]
    if node.args.posonlyargs:  # positional only: pybind11 names them arg0, arg1, ...
        stub = [f"arg{i}" for i in range(len(node.args.posonlyargs))] + stub
    m = re.match(rf"{node.name}\((.*)\)", sig)
    if not m:
        pytest.fail(f"{node.name}: no signature line in its docstring: {sig!r}")
    names = [a.split(":")[0].strip() for a in m.group(1).split(", ") if a and not a.startswith("*")]
    names = [n for n in names if n != "self"]
    assert names == stub, (node.name, names, stub)
