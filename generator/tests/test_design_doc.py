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


def test_every_module_is_listed_once_and_nothing_else():
    """The pipeline table and the helpers after it name each module of the package."""
    listed = re.findall(r"`([a-z_]+)\.py`", _section("## The pipeline"))
    modules = {p.stem for p in PACKAGE.glob("*.py")} - {"__init__", "__main__"}
    assert sorted(set(listed)) == sorted(modules)
    assert len(listed) == len(set(listed)), "a module listed twice"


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
