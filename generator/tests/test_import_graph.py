"""The package's import graph, read with ast: stage packages in layers, no loops, no private names across them.

Each stage package may import only the packages before it in LAYERS (its
`__init__` says so in words); cli.py and __main__.py sit on top. Imports
inside functions count as much as those at the top of a module: a loop
hidden in a function is still a loop.
"""
import ast
import functools
import graphlib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PACKAGE = ROOT / "generator" / "jetshape"
LAYERS = ["util", "model", "solver", "schedule", "image", "emit", "onboard", "report", "campaigns"]
TOP_LEVEL = {"jetshape", "jetshape.cli", "jetshape.__main__"}
# Callers outside the package, which must use its public names.
OUTSIDE = ["bench", "host_tests", "testing", "fuzz", "scripts", "examples"]


def module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def package_of(module: str) -> str:
    """The stage package of a jetshape module, "top" for cli, __main__ and the package itself."""
    return "top" if module in TOP_LEVEL else module.split(".")[1]


def rank(package: str) -> int:
    return len(LAYERS) if package == "top" else LAYERS.index(package)


def _base(node: ast.ImportFrom, importer: str) -> str:
    if node.level == 0:
        return node.module or ""
    is_package = MODULES.get(importer, Path()).name == "__init__.py"
    parts = importer.split(".")[: len(importer.split(".")) - node.level + is_package]
    return ".".join(parts + ([node.module] if node.module else []))


def imports(tree: ast.AST, importer: str) -> list[tuple[str, str | None, int]]:
    """(jetshape module imported, name taken from it or None, line) for every import anywhere in `tree`."""
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [(a.name, None, node.lineno) for a in node.names if a.name in MODULES]
        elif isinstance(node, ast.ImportFrom):
            base = _base(node, importer)
            for a in node.names:
                if f"{base}.{a.name}" in MODULES:
                    found.append((f"{base}.{a.name}", None, node.lineno))
                elif base in MODULES:
                    found.append((base, a.name, node.lineno))
    return found


def _bound_modules(tree: ast.AST, importer: str) -> dict[str, str]:
    """Local name -> jetshape module, for the modules a file imports as a whole."""
    bound = {}
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                if a.name in MODULES:
                    if a.asname:
                        bound[a.asname] = a.name
                    else:  # `import jetshape.x.y` binds jetshape
                        bound[a.name.split(".")[0]] = a.name.split(".")[0]
        elif isinstance(node, ast.ImportFrom):
            base = _base(node, importer)
            for a in node.names:
                if f"{base}.{a.name}" in MODULES:
                    bound[a.asname or a.name] = f"{base}.{a.name}"
    return bound


def _dotted(node: ast.AST) -> str | None:
    if isinstance(node, ast.Name):
        return node.id
    if isinstance(node, ast.Attribute):
        head = _dotted(node.value)
        return head and f"{head}.{node.attr}"
    return None


def _private(name: str) -> bool:
    return name.startswith("_") and not name.startswith("__")


def private_uses(tree: ast.AST, importer: str) -> list[tuple[str, str, int]]:
    """(module, private name, line): `from m import _x` and `m._x` for every jetshape module m."""
    found = [(m, name, line) for m, name, line in imports(tree, importer) if name and _private(name)]
    bound = _bound_modules(tree, importer)
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute) and _private(node.attr):
            dotted = _dotted(node.value)
            if dotted is None or dotted.split(".")[0] not in bound:
                continue
            head, _, rest = dotted.partition(".")
            module = bound[head] + (f".{rest}" if rest else "")
            if module in MODULES:
                found.append((module, node.attr, node.lineno))
    return found


@functools.cache
def _parsed(path: Path) -> ast.AST:
    return ast.parse(path.read_text(encoding="utf-8"), filename=str(path))


def graph() -> dict[str, set[str]]:
    """Package -> the packages it imports (itself left out)."""
    edges: dict[str, set[str]] = {}
    for module, path in MODULES.items():
        src = package_of(module)
        edges.setdefault(src, set())
        edges[src] |= {package_of(m) for m, _, _ in imports(_parsed(path), module)} - {src}
    return edges


def layer_violations() -> list[str]:
    bad = []
    for module, path in MODULES.items():
        src = package_of(module)
        for target, _, line in imports(_parsed(path), module):
            dst = package_of(target)
            if dst != src and rank(dst) >= rank(src):
                bad.append(f"{path.relative_to(ROOT)}:{line}: {src} imports {target} ({dst} is not below it)")
    return bad


def test_every_module_is_in_a_stage_package():
    stray = [m for m in MODULES if m not in TOP_LEVEL and package_of(m) not in LAYERS]
    assert stray == [], f"modules outside the stage packages {LAYERS}"
    assert {package_of(m) for m in MODULES} == set(LAYERS) | {"top"}, "a declared package without modules"


def test_every_stage_package_states_its_contract():
    for package in LAYERS:
        doc = ast.get_docstring(_parsed(PACKAGE / package / "__init__.py"))
        assert doc and "may import" in doc.lower(), f"jetshape.{package}: no contract saying what it may import"


def test_the_package_graph_is_acyclic():
    order = list(graphlib.TopologicalSorter(graph()).static_order())  # raises CycleError on a loop
    assert set(order) == set(LAYERS) | {"top"}


def test_lower_packages_never_import_higher_ones():
    assert layer_violations() == []


def test_no_module_loop_inside_a_package():
    edges = {m: {t for t, _, _ in imports(_parsed(p), m)} - {m} for m, p in MODULES.items()}
    try:
        graphlib.TopologicalSorter(edges).prepare()
    except graphlib.CycleError as e:
        pytest.fail(f"an import loop: {' -> '.join(e.args[1])}")


def _callers():
    yield from ((m, p) for m, p in MODULES.items())
    for folder in OUTSIDE:
        for path in sorted((ROOT / folder).rglob("*.py")):
            yield f"<{path.relative_to(ROOT)}>", path


def test_no_private_name_is_used_across_packages():
    bad = []
    for importer, path in _callers():
        own = package_of(importer) if importer in MODULES else None
        for module, name, line in private_uses(_parsed(path), importer):
            if package_of(module) != own:
                bad.append(f"{path.relative_to(ROOT)}:{line}: {module}.{name}")
    assert bad == []


# The checks above must be able to fail: each sees a violation written for it.

def test_a_lower_package_importing_a_higher_one_is_seen():
    tree = ast.parse("def f():\n    from ..report.report import DPI\n")
    (target, name, _), = imports(tree, "jetshape.model.spec")
    assert (target, name) == ("jetshape.report.report", "DPI")
    assert rank(package_of(target)) > rank(package_of("jetshape.model.spec"))


def test_a_private_name_from_another_package_is_seen():
    tree = ast.parse("from jetshape.solver import solve\nfrom jetshape.report.report import _pyplot\n"
                     "def f():\n    return solve._hidden()\n")
    uses = {(m, n) for m, n, _ in private_uses(tree, "<bench/x.py>")}
    assert uses == {("jetshape.report.report", "_pyplot"), ("jetshape.solver.solve", "_hidden")}
