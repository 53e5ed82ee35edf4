"""Versions that go into every generated file's banner and every JSON output."""
from importlib import metadata


def jetshape_version() -> str:
    try:
        return metadata.version("jetshape")
    except metadata.PackageNotFoundError:
        return "0+unknown"


def banner_fields() -> dict:
    import casadi  # here, not at import: `jetshape inspect` and `--version` never load CasADi

    return {"jetshape": jetshape_version(), "casadi": casadi.__version__}
