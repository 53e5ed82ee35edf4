"""The wheel's file list: every module of every stage package, the templates and the runtime, nothing test-only.

Built as `pip wheel` builds it for a user, from the files a clone has (tracked
and untracked-but-not-ignored, as examples/firmware/consumer-test copies
them), so a stage package or a data folder missing from pyproject.toml fails
here, not on a user's machine.
"""
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
# The wheel's folder for each source folder (pyproject.toml's package-dir).
INSTALLED_AS = {"generator/jetshape": "jetshape", "templates": "jetshape/templates", "firmware": "jetshape/runtime"}
# What runs the tests, not the generator: never in the wheel.
TEST_ONLY = ("tests/", "testing/", "jetshape_testing/", "conftest.py", "test-")


def _clone_files() -> list[str]:
    out = subprocess.run(["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"], cwd=ROOT,
                         capture_output=True, text=True, check=True).stdout
    return [f for f in out.split("\0") if f and (ROOT / f).is_file()]


def _expected(files: list[str]) -> set[str]:
    """Where each shipped source file lands in the wheel: modules recursively, all templates, the runtime."""
    expected = set()
    for f in files:
        for source, target in INSTALLED_AS.items():
            if f.startswith(source + "/"):
                rel = f[len(source) + 1:]
                shipped = rel.endswith(".py") if source == "generator/jetshape" else True
                if shipped and not Path(rel).name.startswith("test-"):
                    expected.add(f"{target}/{rel}")
    return expected | {"jetshape/constraints.txt"}


@pytest.fixture(scope="module")
def wheel_names(tmp_path_factory):
    src, out = tmp_path_factory.mktemp("src"), tmp_path_factory.mktemp("wheel")
    files = _clone_files()
    for f in files:
        (src / f).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(ROOT / f, src / f)
    build = subprocess.run([sys.executable, "-m", "pip", "wheel", "--quiet", "--no-deps", "-w", str(out), str(src)],
                           capture_output=True, text=True)
    assert build.returncode == 0, build.stdout + build.stderr
    wheel, = out.glob("jetshape-*.whl")
    with zipfile.ZipFile(wheel) as z:
        names = {n for n in z.namelist() if not n.startswith("jetshape-") and not n.endswith("/")}
    return files, names


@pytest.mark.slow
def test_the_wheel_holds_every_module_template_and_runtime_file(wheel_names):
    files, names = wheel_names
    expected = _expected(files)
    assert any(n.startswith("jetshape/solver/") for n in expected), "no stage package found in the source tree"
    assert sorted(expected - names) == []


@pytest.mark.slow
def test_the_wheel_holds_nothing_test_only(wheel_names):
    _, names = wheel_names
    assert sorted(n for n in names if any(t in n for t in TEST_ONLY)) == []
    assert sorted(n for n in names if not n.startswith("jetshape/")) == []
