"""The command-line layer: one module above the stages, loading only what a command needs."""
import ast
import importlib.util
import os
import subprocess
import sys
from pathlib import Path

import pytest

from jetshape import cli
from jetshape.util import resources
from jetshape_testing import vectors
from conftest import EXAMPLES

pytestmark = pytest.mark.numerical

PACKAGE = Path(cli.__file__).parent
HEAVY = {"casadi", "numpy", "scipy", "jinja2", "matplotlib"}


def _imports(path: Path) -> set[str]:
    """Modules a file imports, relative ones as jetshape.<name>."""
    package = ".".join(path.relative_to(PACKAGE.parent).parent.parts)  # jetshape
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            base = package.rsplit(".", node.level - 1)[0] if node.level else ""
            module = ".".join(filter(None, [base, node.module]))
            found |= {module} | {f"{module}.{a.name}" for a in node.names}
    return found


@pytest.mark.parametrize("path", sorted(p for p in PACKAGE.rglob("*.py") if p.name not in ("cli.py", "__main__.py")),
                         ids=lambda p: str(p.relative_to(PACKAGE)))
def test_no_stage_imports_the_command_line(path):
    assert "jetshape.cli" not in _imports(path)


def _loaded_by(argv: list[str]) -> set[str]:
    probe = ("import sys; from jetshape.cli import main\n"
             "try:\n    main(sys.argv[1:])\nexcept SystemExit:\n    pass\n"
             "print(' '.join(sorted({m.split('.')[0] for m in sys.modules})))")
    out = subprocess.run([sys.executable, "-c", probe, *argv], capture_output=True, text=True, check=True)
    return set(out.stdout.split()) & HEAVY


def test_inspect_and_version_load_no_solver_numerics(tmp_path):
    vectors.write_vectors(tmp_path)
    image, limits = str(tmp_path / "valid.bin"), str(tmp_path / "limits.json")
    assert _loaded_by(["inspect", image, "--limits", limits]) == set()
    assert _loaded_by(["--version"]) == set()
    assert _loaded_by(["--help"]) == set()
    # the probe sees what a solving command loads
    assert "casadi" in _loaded_by(["solve", str(EXAMPLES / "paper_case1.toml")])


def test_version_and_cmake_dir(capsys):
    for flag in ("--version", "--cmake-dir"):
        with pytest.raises(SystemExit) as e:
            cli.main([flag])
        assert e.value.code == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith("jetshape ")
    cmake = Path(out[1])
    assert cmake == resources.cmake_dir()
    assert (cmake / "jetshapeConfig.cmake").is_file() and (cmake / "jetshapeConfigVersion.cmake").is_file()
    assert (cmake / "VERSION").read_text().strip() == out[0].split()[1]


def test_python_dash_m_jetshape():
    out = subprocess.run([sys.executable, "-m", "jetshape", "--cmake-dir"], capture_output=True, text=True, check=True)
    assert Path(out.stdout.strip()) == resources.cmake_dir()


def test_package_data_is_found_through_the_package():
    assert (resources.templates_dir() / "table.c.j2").is_file()
    runtime = resources.runtime_dir()
    for name in ("jet_scheduler.c", "jet_version.h", "CMakeLists.txt", "target/mps2_an386.ld", "cmake/arm-none-eabi.cmake"):
        assert (runtime / name).is_file(), name


def test_report_without_matplotlib_says_how_to_get_it(tmp_path, monkeypatch, capsys):
    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "matplotlib" else real(name, *a))
    out = tmp_path / "report"
    assert cli.main(["report", str(EXAMPLES / "paper_case1.toml"), "-o", str(out)]) == 2
    assert "pip install 'jetshape[report]'" in capsys.readouterr().err
    assert not out.exists()


@pytest.mark.parametrize("command", [None, *[c.name for c in cli.COMMANDS]])
def test_help_of_every_command_exits_0(capsys, command):
    with pytest.raises(SystemExit) as e:
        cli.main([command, "--help"] if command else ["--help"])
    assert e.value.code == 0
    out = capsys.readouterr().out
    assert out.startswith(f"usage: jetshape {command or ''}".rstrip()), out
    assert "--help" in out


@pytest.mark.parametrize("floor", ["-1", "4294967296", "0x100000000", "1.5"])
def test_inspect_active_version_is_a_u32(tmp_path, capsys, floor):
    vectors.write_vectors(tmp_path)
    with pytest.raises(SystemExit) as e:
        cli.main(["inspect", str(tmp_path / "valid.bin"), "--active-version", floor])
    assert e.value.code == 2
    assert "--active-version" in capsys.readouterr().err
    top = ["inspect", str(tmp_path / "valid.bin"), "--limits", str(tmp_path / "limits.json"), "--active-version", "4294967295"]
    assert cli.main(top) == 3  # the largest floor is accepted, and no image is newer
    assert "E_VERSION_REPLAY" in capsys.readouterr().out


def _closed_reader(argv: list[str]) -> subprocess.CompletedProcess:
    """Run the command with a standard output whose reader has gone, as `| head` leaves it."""
    read, write = os.pipe()
    os.close(read)
    try:
        return subprocess.run([sys.executable, "-m", "jetshape", *argv], stdout=write, stderr=subprocess.PIPE,
                              text=True, timeout=300)
    finally:
        os.close(write)


@pytest.mark.parametrize("argv", [["inspect", "{valid}", "--json"], ["inspect", "{valid}", "--limits", "{limits}"],
                                  ["solve", str(EXAMPLES / "paper_case1.toml")], ["solve", str(EXAMPLES / "paper_case1.toml"), "--json"],
                                  ["--version"], ["--cmake-dir"]],
                         ids=lambda a: " ".join(a).replace(str(EXAMPLES) + "/", ""))
def test_a_closed_pipe_ends_quietly(tmp_path, argv):
    vectors.write_vectors(tmp_path)
    argv = [a.format(valid=tmp_path / "valid.bin", limits=tmp_path / "limits.json") for a in argv]
    done = _closed_reader(argv)
    assert done.stderr == "" and done.returncode == cli.EXIT_PIPE == 141, done


def test_help_to_a_closed_pipe_is_quiet():
    # argparse drops the help it cannot write; the status stays that of --help
    done = _closed_reader(["inspect", "--help"])
    assert done.stderr == "" and done.returncode == 0, done
