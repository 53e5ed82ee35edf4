"""docs/design.md's module and command tables hold what the package and the command line have."""
import argparse
import re
from pathlib import Path

from jetshape import cli

ROOT = Path(__file__).resolve().parents[2]
DESIGN = (ROOT / "docs" / "design.md").read_text()
PACKAGE = Path(cli.__file__).parent


def _section(title: str) -> str:
    """The text from the heading `title` to the next heading of any level."""
    start = DESIGN.index(f"\n{title}\n")
    end = re.compile(r"\n#+ ").search(DESIGN, start + len(title) + 1)
    return DESIGN[start:end.start() if end else None]


def _options(parser: argparse.ArgumentParser) -> set[str]:
    return {o for a in parser._actions for o in a.option_strings if o.startswith("--")} - {"--help"}


def _package_rows() -> dict[str, list[str]]:
    """Package folder -> the modules its row of the pipeline's package table names."""
    rows = re.findall(r"^\| `([a-z_]+)/` \| ([^|]*) \|", _section("## The pipeline"), re.M)
    return {name: re.findall(r"`([a-z_]+)\.py`", modules) for name, modules in rows}


def _source_packages() -> dict[str, list[str]]:
    """Package folder -> its modules in the source tree (cli.py and __main__.py under `jetshape`)."""
    found = {"jetshape": [p.stem for p in PACKAGE.glob("*.py") if p.stem != "__init__"]}
    for init in PACKAGE.glob("*/__init__.py"):
        found[init.parent.name] = [p.stem for p in init.parent.glob("*.py") if p.stem != "__init__"]
    return found


def test_every_package_is_listed_once_with_its_modules_and_nothing_else():
    rows = re.findall(r"^\| `([a-z_]+)/` \|", _section("## The pipeline"), re.M)
    assert len(rows) == len(set(rows)), "a package listed twice"
    listed = {name: sorted(modules) for name, modules in _package_rows().items()}
    assert listed == {name: sorted(modules) for name, modules in _source_packages().items()}


def test_every_module_is_described_and_nothing_else():
    """The list after the package table names each module of the package, and no other."""
    described = _section("## The pipeline").split("What each module does:")[1]
    modules = {m for ms in _source_packages().values() for m in ms} - {"__main__"}
    assert set(re.findall(r"`([a-z_]+)\.py`", described)) == modules


def test_every_runtime_file_is_listed_and_nothing_else():
    row = next(line for line in _section("## Layout").splitlines() if line.startswith("| `firmware/` |"))
    listed = set(re.findall(r"`(jet_\w+?)(?:\.[ch])?`", row))
    assert listed == {p.stem for p in (ROOT / "firmware").glob("jet_*.[ch]")}


def test_every_command_and_option_is_listed_and_exists():
    rows = re.findall(r"^\| `([^|]*)` \|", _section("### The command line"), re.M)
    parser = cli.build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    documented = {}
    for row in rows:
        first = row.split("`")[0].split()[0]
        documented[first] = set(re.findall(r"--[a-z][a-z-]*", row))
    top = documented.pop("--version")
    assert top | {"--version"} == _options(parser), "the top-level options row"
    assert sorted(documented) == sorted(sub.choices), "one row per command"
    for name, options in documented.items():
        assert options <= _options(sub.choices[name]), f"{name}: options documented that it does not have"
