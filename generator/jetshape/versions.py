"""Versions that go into every generated file's banner and every JSON output."""
from importlib import metadata

import casadi


def jetshape_version() -> str:
    try:
        return metadata.version("jetshape")
    except metadata.PackageNotFoundError:
        return "0+unknown"


def banner_fields() -> dict:
    return {"jetshape": jetshape_version(), "casadi": casadi.__version__}
