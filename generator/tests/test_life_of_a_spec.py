"""docs/life-of-a-spec.md names real code: every `path::name` it cites is defined there, every path exists."""
import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
DOC = ROOT / "docs" / "life-of-a-spec.md"
PACKAGE = ROOT / "generator" / "jetshape"
REFERENCE = re.compile(r"`((?:firmware|templates|generator)/[\w./]+|[\w/]+\.py)(?:::([\w.]+))?`")


def _references():
    text = re.sub(r"\s+", " ", DOC.read_text())  # a reference may wrap
    return sorted(set(REFERENCE.findall(text)))


def _file(path: str) -> Path:
    return ROOT / path if path.startswith(("firmware/", "templates/", "generator/")) else PACKAGE / path


def _python_names(path: Path) -> set[str]:
    """Top-level functions and classes, and Class.method, defined in a module."""
    names = set()
    for node in ast.parse(path.read_text()).body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            names.add(node.name)
        if isinstance(node, ast.ClassDef):
            names |= {f"{node.name}.{m.name}" for m in node.body if isinstance(m, (ast.FunctionDef, ast.AsyncFunctionDef))}
    return names


def _c_defines(path: Path, name: str) -> bool:
    """A function definition (not a declaration or call): the name at a line's type-and-name, then a body."""
    return re.search(rf"^[\w \*]*\b{name}\([^;{{]*\)\s*\{{", path.read_text(), re.M) is not None


def test_the_walk_cites_code():
    assert len(_references()) >= 30  # the walk is a walk, not a stub


@pytest.mark.parametrize("path,name", _references())
def test_every_reference_exists(path, name):
    f = _file(path)
    assert f.exists(), f"docs/life-of-a-spec.md cites {path}, which does not exist"
    if name:
        if f.suffix == ".py":
            assert name in _python_names(f), f"docs/life-of-a-spec.md cites {path}::{name}, not defined there"
        else:
            assert _c_defines(f, name), f"docs/life-of-a-spec.md cites {path}::{name}, not defined there"
