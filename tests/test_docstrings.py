"""Every public function, class, method and property of sqfilm has a numpydoc docstring that
documents its parameters (and what it returns), every Config field is documented with its units or
range, and every module has its page in the Sphinx sources (docs/api)."""

import importlib
import inspect
import pkgutil
import re
from pathlib import Path

import pytest

numpydoc_validate = pytest.importorskip("numpydoc.validate")

import sqfilm

ROOT = Path(__file__).resolve().parents[1]

#: The numpydoc checks every public object passes: a docstring (GL08), every parameter documented
#: (PR01) and none that does not exist (PR02), a Returns (or Yields) section when it returns a
#: value (RT01), and well-formed sections (GL06 unknown section, GL07 sections out of order).
CHECKS = {"GL08", "PR01", "PR02", "RT01", "GL06", "GL07"}


def _modules():
    names = ["sqfilm"]
    for info in pkgutil.walk_packages(sqfilm.__path__, "sqfilm."):
        if info.name.rsplit(".", 1)[-1].startswith("_"):
            continue  # __main__ (runs the command line on import), the compiled _core
        names.append(info.name)
    return sorted(names)


def _public(module):
    """(qualified name, object) of the public functions and classes a module defines (its __all__,
    else its public names), and of the public methods and properties of those classes."""
    names = getattr(module, "__all__", None)
    if names is None:
        names = [n for n in vars(module) if not n.startswith("_")]
    for name in names:
        obj = getattr(module, name, None)
        if not (inspect.isfunction(obj) or inspect.isclass(obj)) or obj.__module__ != module.__name__:
            continue
        yield f"{module.__name__}.{name}", obj
        if inspect.isclass(obj):
            for attr, member in vars(obj).items():
                if attr.startswith("_"):
                    continue
                if inspect.isfunction(member) or isinstance(member, (property, classmethod, staticmethod)):
                    yield f"{module.__name__}.{name}.{attr}", member


def _objects():
    found = []
    for module_name in _modules():
        module = importlib.import_module(module_name)
        found += [name for name, _ in _public(module)]
    return found


OBJECTS = _objects()


def _foreign_signature(name):
    """A class whose constructor is not sqfilm's (an Enum's, argparse's): its parameters are not
    the class's to document."""
    module, _, attr = name.rpartition(".")
    try:
        obj = getattr(importlib.import_module(module), attr)
    except ImportError:  # a method: module.Class.method
        return False
    return inspect.isclass(obj) and not getattr(obj.__init__, "__module__", "").startswith("sqfilm")


@pytest.mark.parametrize("name", OBJECTS)
def test_public_objects_have_numpydoc_docstrings(name):
    """numpydoc's own validation of the object finds none of the errors in CHECKS (the parameters
    of a class whose constructor is the enum machinery's or argparse's are not checked)."""
    checks = CHECKS - {"PR01", "PR02"} if _foreign_signature(name) else CHECKS
    errors = [f"{code}: {message}" for code, message in numpydoc_validate.validate(name)["errors"]
              if code in checks]
    assert not errors, "\n".join(errors)


def test_the_public_api_is_large_enough_to_mean_something():
    """The collection found the API (a guard against a silently empty parametrisation)."""
    assert len(OBJECTS) > 150
    assert "sqfilm.core.config.Config" in OBJECTS and "sqfilm.engine.fall.simulate" in OBJECTS


def test_every_config_field_is_documented_with_units_or_range():
    """Config's Parameters section lists every field, in order, each with a type and a description
    that gives its units (r_s, gamma, rad, ...) or its allowed range or values."""
    from numpydoc.docscrape import ClassDoc

    from sqfilm.core.config import Config

    documented = ClassDoc(Config)["Parameters"]
    assert [n for p in documented for n in p.name.split(", ")] == list(Config.field_names())
    for p in documented:
        text = " ".join(p.desc)
        assert p.type, p.name
        assert re.search(r"\[[^\]]+\]", text), f"{p.name} has no [unit]: {text}"
        assert re.search(r"between|one of", text), f"{p.name} has no range: {text}"


def test_every_module_has_a_page_in_the_sphinx_sources():
    pages = "\n".join(p.read_text(encoding="utf-8") for p in (ROOT / "docs" / "api").glob("*.rst"))
    documented = set(re.findall(r"^\.\. automodule:: (\S+)$", pages, flags=re.M))
    assert set(_modules()) <= documented, set(_modules()) - documented
