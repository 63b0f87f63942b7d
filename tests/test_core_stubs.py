"""The type stubs of the C++ core (python/sqfilm/_core.pyi) list exactly the public names the
compiled module has: module-level names, and the attributes each class defines (not those it
inherits from its base). A name bound in C++ but missing from the stub, or left in the stub after
the binding went, fails here."""

import ast
import inspect
from pathlib import Path

import pytest

import sqfilm
from sqfilm import _core

STUB = Path(sqfilm.__file__).with_name("_core.pyi")
# Module-level names of the stub that are typing helpers, not part of the compiled module.
STUB_ALIASES = {"FloatArray", "IntArray"}


def _stub_names():
    tree = ast.parse(STUB.read_text())
    module, classes = set(), {}
    for node in tree.body:
        if isinstance(node, ast.ClassDef):
            module.add(node.name)
            members = set()
            for item in node.body:
                if isinstance(item, (ast.FunctionDef, ast.AsyncFunctionDef)):
                    members.add(item.name)
                elif isinstance(item, ast.AnnAssign) and isinstance(item.target, ast.Name):
                    members.add(item.target.id)
            classes[node.name] = members
        elif isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            module.add(node.name)
        elif isinstance(node, ast.Assign):
            module.update(t.id for t in node.targets if isinstance(t, ast.Name))
    return module - STUB_ALIASES, classes


def _public(names):
    return {n for n in names if not n.startswith("_")}


def _own_public_attributes(cls):
    inherited = set().union(*(dir(base) for base in cls.__mro__[1:]))
    return _public(set(dir(cls)) - inherited)


def test_the_stub_lists_every_public_name_of_the_module_and_no_other():
    module, _ = _stub_names()
    assert _public(dir(_core)) - module == set(), "bound in C++, missing from _core.pyi"
    assert module - _public(dir(_core)) == set(), "in _core.pyi, not bound in C++"


@pytest.mark.parametrize("name", sorted(n for n in _public(dir(_core)) if inspect.isclass(getattr(_core, n))))
def test_the_stub_lists_every_public_attribute_of_each_class(name):
    _, classes = _stub_names()
    assert name in classes, f"{name} is not a class in _core.pyi"
    runtime = _own_public_attributes(getattr(_core, name))
    assert runtime - classes[name] == set(), f"{name}: bound in C++, missing from _core.pyi"
    assert _public(classes[name]) - runtime == set(), f"{name}: in _core.pyi, not bound in C++"


def test_the_package_is_marked_typed():
    """PEP 561: type checkers read the stubs of an installed package only if it has py.typed."""
    assert STUB.with_name("py.typed").is_file()
