"""Where the package data is: templates, C runtime, CMake package.

The wheel maps the repository's `templates/` to `jetshape.templates` and
`firmware/` to `jetshape.runtime` (pyproject.toml), so an installed jetshape
and an editable one (`pip install -e .`) find the same files the same way,
through importlib.resources. The data is installed as plain files (wheels are
unpacked), so each folder is a real directory the C compiler and CMake can use.
"""
from __future__ import annotations

import re
from importlib import resources
from pathlib import Path

RUNTIME_VERSION_HEADER = "jet_version.h"
_RUNTIME_VERSION = re.compile(r"^#define JETSHAPE_RUNTIME_VERSION (\d+)u?$", re.M)


def _directory(package: str) -> Path:
    path = Path(str(resources.files(package)))
    if not path.is_dir():
        raise RuntimeError(f"jetshape: package data {package} is not a directory ({path}); reinstall jetshape")
    return path


def templates_dir() -> Path:
    return _directory("jetshape.templates")


def runtime_dir() -> Path:
    """The C runtime: jet_*.c/.h, its CMakeLists.txt, cmake/ and target/ (board support)."""
    return _directory("jetshape.runtime")


def cmake_dir() -> Path:
    """The folder with jetshapeConfig.cmake (for find_package: -Djetshape_DIR=...)."""
    return runtime_dir() / "cmake"


def package_dir() -> Path:
    return _directory("jetshape")


def constraints_file() -> Path:
    """The exact versions jetshape was tested with, bsk included (pip install -c FILE)."""
    return package_dir() / "constraints.txt"


def runtime_version() -> int:
    """JETSHAPE_RUNTIME_VERSION of the runtime this generator ships with (jet_version.h)."""
    text = (runtime_dir() / RUNTIME_VERSION_HEADER).read_text(encoding="utf-8")
    match = _RUNTIME_VERSION.search(text)
    if match is None:
        raise RuntimeError(f"jetshape: no JETSHAPE_RUNTIME_VERSION in {runtime_dir() / RUNTIME_VERSION_HEADER}")
    return int(match.group(1))


def generator_inputs() -> list[Path]:
    """Every file whose change can change generated output: the Python of every stage package and the templates."""
    python = (p for p in package_dir().rglob("*.py") if "__pycache__" not in p.parts)
    return sorted(python) + sorted(templates_dir().glob("*.j2"))
