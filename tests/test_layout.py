"""The house rules of the source tree, checked on the files themselves.

* The Python layers import downwards only: core < io < engine < studies < analysis < cli, with
  ``reference`` (the numpy twin) beside them, importing only ``core``.
* No module reaches into another's private (underscore) names; the compiled ``_core`` is loaded
  in one place, :mod:`sqfilm.core.native`.
* Code, tests and benchmarks never send a reader to an issue number or to documents outside the
  repository.
"""

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "python" / "sqfilm"

#: Each layer and the layers it may import from (besides itself).
LAYERS = {
    "core": set(),
    "io": {"core"},
    "engine": {"core", "io"},
    "studies": {"core", "io", "engine"},
    "analysis": {"core", "io", "engine", "studies"},
    "cli": {"core", "io", "engine", "studies", "analysis"},
    "reference": {"core"},
}


def _modules():
    return sorted(p for p in PACKAGE.rglob("*.py"))


def _module_name(path: Path) -> str:
    rel = path.relative_to(PACKAGE.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _imports(path: Path):
    """(absolute module imported, names imported from it, line) for every import in the file,
    at any depth (lazy imports inside functions included)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    name = _module_name(path)
    package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield alias.name, [], node.lineno
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - (node.level - 1)]
                module = ".".join(base + ([node.module] if node.module else []))
            else:
                module = node.module or ""
            yield module, [a.name for a in node.names], node.lineno


def _layer(module: str):
    parts = module.split(".")
    if parts[0] != "sqfilm" or len(parts) < 2:
        return None
    return parts[1] if parts[1] in LAYERS else None


def test_the_tree_has_the_layers():
    """Every module of the package lives in one of the layers (or is the package's own entry)."""
    top = {p.name for p in PACKAGE.iterdir() if p.suffix == ".py"}
    assert top == {"__init__.py", "__main__.py"}, top
    for layer in LAYERS:
        assert (PACKAGE / layer / "__init__.py").is_file(), layer


@pytest.mark.parametrize("path", _modules(), ids=lambda p: str(p.relative_to(PACKAGE)))
def test_imports_go_down_the_layers_and_never_to_private_names(path):
    own = _module_name(path)
    layer = _layer(own)
    for module, names, line in _imports(path):
        target = _layer(module)
        if layer is not None and target is not None and target != layer:
            assert target in LAYERS[layer], f"{own}:{line} imports {module} ({layer} may not import {target})"
        if not module.startswith("sqfilm"):
            continue
        for n in names:
            if n.startswith("_") and not n.startswith("__"):
                allowed = n == "_core" and own == "sqfilm.core.native"
                assert allowed, f"{own}:{line} imports the private name {n} from {module}"
        if module.split(".")[-1].startswith("_") and module != "sqfilm._core":
            raise AssertionError(f"{own}:{line} imports the private module {module}")


def test_attribute_access_to_private_names_of_other_sqfilm_modules():
    """``module._name`` on an imported sqfilm module is reaching into its privates too."""
    offenders = []
    for path in _modules():
        tree = ast.parse(path.read_text(encoding="utf-8"))
        aliases = {}
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and (node.level or (node.module or "").startswith("sqfilm")):
                for a in node.names:
                    aliases[a.asname or a.name] = a.name
            elif isinstance(node, ast.Import):
                for a in node.names:
                    if a.name.startswith("sqfilm"):
                        aliases[(a.asname or a.name).split(".")[0]] = a.name
        for node in ast.walk(tree):
            if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id in aliases
                    and node.attr.startswith("_") and not node.attr.startswith("__")):
                offenders.append(f"{path.relative_to(ROOT)}:{node.lineno} {node.value.id}.{node.attr}")
    assert not offenders, offenders


#: An issue number, or a pointer to the team's documents outside the repository.
_OUTSIDE = re.compile(r"(?i:\bissues? ?#?\d+)|\bSPEC\b|shared/")


def _source_files():
    for top, patterns in (("python", ("*.py", "*.pyi")), ("cpp", ("*.cpp", "*.hpp", "*.h", "*.txt")),
                          ("tests", ("*.py", "*.cpp")), ("bench", ("*.py", "*.cpp", "*.hpp")),
                          ("docs", ("*.md", "*.rst", "*.py")), ("scripts", ("*",))):
        for pattern in patterns:
            yield from (p for p in (ROOT / top).rglob(pattern) if p.is_file() and p != Path(__file__))
    for name in ("README.md", "CMakeLists.txt", "pyproject.toml"):
        if (ROOT / name).is_file():
            yield ROOT / name


def test_no_file_sends_a_reader_to_an_issue_or_outside_the_repository():
    offenders = []
    for path in sorted(set(_source_files())):
        try:
            text = path.read_text(encoding="utf-8")
        except UnicodeDecodeError:
            continue
        for k, line in enumerate(text.splitlines(), 1):
            m = _OUTSIDE.search(line)
            if m:
                offenders.append(f"{path.relative_to(ROOT)}:{k}: {line.strip()[:100]}")
    assert not offenders, "\n".join(offenders)


def test_every_catch2_case_is_registered_with_ctest_under_its_own_name():
    """ctest runs each Catch2 case by name (catch_discover_tests), which passes the names through
    a CMake list: a square bracket there opens a bracket argument in which semicolons no longer
    separate, so one case named '... [0, 60) ...' once swallowed every case after it into a single
    test (30 registered instead of 32). No TEST_CASE name in cpp/tests has a square bracket, a
    semicolon or a backslash, and no two are the same."""
    names = []
    for path in sorted((ROOT / "cpp" / "tests").glob("*.cpp")):
        names += re.findall(r'TEST_CASE\(\s*"((?:[^"\\]|\\.)*)"', path.read_text())
    assert len(names) >= 30
    bad = [n for n in names if any(c in n for c in "[];\\")]
    assert not bad, bad
    assert len(names) == len(set(names))
