"""The compiled module's signatures and its type stub (_core.pyi).

pybind11 writes each function's signature as the first line of its
docstring; every function and method of _core names its arguments there (no
`*args`, no `arg0`), and _core.pyi matches the module both ways: every stub
name exists in the module with the same argument names and defaults, and
every public name of the module, of its classes and every Parameters field
is in the stub."""
from __future__ import annotations

import ast
import inspect
import types
from pathlib import Path

import pytest

from infilljoint import _core

STUB = Path(__file__).resolve().parents[2] / "python" / "infilljoint" / "_core.pyi"


def _stub() -> ast.Module:
    return ast.parse(STUB.read_text())


def _stub_names(body) -> set:
    """Names a stub body declares: functions, classes, annotated attributes."""
    names = {n.name for n in body if isinstance(n, (ast.FunctionDef, ast.ClassDef))}
    return names | {n.target.id for n in body if isinstance(n, ast.AnnAssign)}


def _has_constructor(cls) -> bool:
    """A bound constructor (Leg has none: its static methods build it, and
    pybind11 leaves a slot that raises)."""
    return not isinstance(vars(cls).get("__init__"), (types.WrapperDescriptorType, type(None)))


def _routines() -> dict:
    """qualified name -> routine, for every function of _core and every
    public method (and __init__) of its classes; properties excluded."""
    out = {}
    for name, obj in vars(_core).items():
        if name.startswith("_"):
            continue
        if inspect.isclass(obj):
            for k, v in vars(obj).items():
                wanted = _has_constructor(obj) if k == "__init__" else not k.startswith("_")
                if wanted and not isinstance(v, property) and callable(v):
                    out[f"{name}.{k}"] = getattr(obj, k)
        elif callable(obj):
            out[name] = obj
    return out


def _signature(name: str, obj) -> ast.arguments:
    """The arguments of pybind11's signature line (the docstring's first line)."""
    line = (obj.__doc__ or "").splitlines()[0] if obj.__doc__ else ""
    if not line.startswith(f"{name}("):
        pytest.fail(f"{name}: no signature line in its docstring: {line!r}")
    try:
        fn = ast.parse(f"def {line}: ...").body[0]
    except SyntaxError:
        pytest.fail(f"{name}: signature line does not parse: {line!r}")
    return fn.args


def _args(a: ast.arguments) -> list:
    """[(name, default or None)] of the positional and keyword arguments, without self."""
    pos = a.posonlyargs + a.args
    defaults = [None] * (len(pos) - len(a.defaults)) + list(a.defaults)
    items = list(zip(pos, defaults)) + list(zip(a.kwonlyargs, a.kw_defaults))
    return [(x.arg, None if d is None else ast.literal_eval(d)) for x, d in items if x.arg != "self"]


ROUTINES = _routines()


@pytest.mark.parametrize("qualname", sorted(ROUTINES))
def test_binding_names_its_arguments(qualname):
    """help() shows the real arguments: a signature line with named
    arguments only (pybind11 writes arg0, arg1 for unnamed ones and *args for
    an untyped call) and a docstring below it."""
    obj = ROUTINES[qualname]
    a = _signature(qualname.split(".")[-1], obj)
    names = [n for n, _ in _args(a)]
    assert a.vararg is None, qualname
    assert not [n for n in names if n.startswith("arg")], (qualname, names)
    body = obj.__doc__.split("\n", 1)[1].strip() if "\n" in obj.__doc__ else ""
    if not qualname.endswith("__init__"):  # a class's doc describes its constructor
        assert len(body) > 20, f"{qualname}: no docstring beside its signature"


def test_signature_check_can_fail():
    """An unnamed pybind11 argument (arg0) is caught."""
    class Fake:
        __doc__ = "f(arg0: int) -> str\n\nA function whose argument has no name."
    a = _signature("f", Fake)
    assert [n for n, _ in _args(a)] == ["arg0"]
    assert len(ROUTINES) >= 23 and "Joint.step" in ROUTINES and "step_batch" in ROUTINES


def test_stub_matches_the_module():
    """Every name of _core.pyi exists in _core, with the same argument names
    and defaults as pybind11's signature line."""
    tree = _stub()
    checked = 0
    for node in tree.body:
        if isinstance(node, ast.FunctionDef):
            assert _args(node.args) == _args(_signature(node.name, getattr(_core, node.name))), node.name
            checked += 1
        elif isinstance(node, ast.ClassDef):
            cls = getattr(_core, node.name)
            for item in node.body:
                if isinstance(item, ast.FunctionDef):
                    attr = inspect.getattr_static(cls, item.name)
                    if isinstance(attr, property):
                        assert any(isinstance(d, ast.Name) and d.id == "property" for d in item.decorator_list), \
                            (node.name, item.name, "a property in the module, a method in the stub")
                    else:
                        sig = _args(_signature(item.name, getattr(cls, item.name)))
                        assert _args(item.args) == sig, (node.name, item.name)
                    checked += 1
                elif isinstance(item, ast.AnnAssign):
                    assert hasattr(cls, item.target.id), (node.name, item.target.id)
                    checked += 1
        elif isinstance(node, ast.AnnAssign):
            assert hasattr(_core, node.target.id), node.target.id
            checked += 1
    public = {n for n in dir(_core) if not n.startswith("_")}
    assert _stub_names(tree.body) <= public, _stub_names(tree.body) - public
    assert checked > 70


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
        if _has_constructor(getattr(_core, name)):
            assert "__init__" in _stub_names(node.body), f"{name}: constructor missing from the stub"
    fields = {n.target.id for n in classes["Parameters"].body if isinstance(n, ast.AnnAssign)} - {"names"}
    assert fields == set(_core.Parameters.names)
    assert len(fields) == len(_core.Parameters().to_dict())  # names lists every field the class holds


def test_stub_check_can_fail():
    """A stub argument named differently from the binding is caught."""
    stub = ast.parse("def moduli(p, tau, sigma, slip=0.0): ...").body[0]
    assert _args(stub.args) != _args(_signature("moduli", _core.moduli))
