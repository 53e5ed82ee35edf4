import os
import shutil
import subprocess
from pathlib import Path

import pytest

from jetshape.util import blas

blas.single_threaded()  # before any test module loads numpy

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"
FIRMWARE = ROOT / "firmware"
HOST_TESTS = ROOT / "host_tests"


def pytest_report_header():
    return "OpenBLAS kernels: " + ", ".join(f"{k} {v}" for k, v in blas.cores().items())


@pytest.fixture(autouse=True)
def _own_verification_cache(tmp_path_factory, monkeypatch):
    """Each test its own, empty verification cache (vcache.py): never the user's, and no test's
    envelope check skipped because another test made it (some change the check's constants)."""
    monkeypatch.setenv("JETSHAPE_CACHE_DIR", str(tmp_path_factory.mktemp("vcache")))


@pytest.fixture(scope="session")
def paper_solutions():
    """The four paper examples, solved once per test session."""
    from jetshape.model import spec
    from jetshape.solver import solve

    names = ["paper_case1", "paper_case1_robust", "paper_case2", "paper_case2_robust"]
    return {n: solve.solve(spec.load(EXAMPLES / f"{n}.toml")) for n in names}


def pytest_collection_modifyitems(config, items):
    """Tests marked `cfe_source` compile against cFE's own headers: they run where JETSHAPE_CFE_SOURCE
    names a cFE source tree and are deselected elsewhere (no machine here can fetch cFE, so CI's
    no-skip rule would otherwise fail them)."""
    if os.environ.get("JETSHAPE_CFE_SOURCE"):
        return
    needs = [item for item in items if item.get_closest_marker("cfe_source")]
    if needs:
        config.hook.pytest_deselected(items=needs)
        items[:] = [item for item in items if not item.get_closest_marker("cfe_source")]


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    """Under JETSHAPE_REQUIRE_ALL_TOOLS=1 (CI, which installs every tool) a skipped test fails."""
    outcome = yield
    report = outcome.get_result()
    if os.environ.get("JETSHAPE_REQUIRE_ALL_TOOLS") == "1" and report.skipped and not hasattr(report, "wasxfail"):
        report.outcome = "failed"
        report.longrepr = f"skipped ({report.longrepr}), and JETSHAPE_REQUIRE_ALL_TOOLS=1 allows no skipped test"


class CTool:
    """host_tests/test_table_tool.c, compiled here; `auth`: built with the mbed TLS adapter."""

    def __init__(self, exe: Path, auth: bool):
        self.exe, self.auth = exe, auth

    def run(self, *args) -> str:
        return subprocess.run([str(self.exe), *map(str, args)], check=True, capture_output=True,
                              text=True).stdout


@pytest.fixture(scope="module")
def c_tool(tmp_path_factory):
    cc = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc") or shutil.which("clang")
    if not cc:
        pytest.skip("no C compiler on this machine")
    d = tmp_path_factory.mktemp("ctool")
    from jetshape_testing import vectors

    vectors.write_vectors(d)
    exe = d / "test_table_tool"
    runtime = sorted(FIRMWARE.glob("jet_*.c"))  # the runtime library's sources
    cmd = [cc, "-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Wconversion", "-Wshadow", "-Werror",
           "-O1", f"-I{FIRMWARE}", f"-I{FIRMWARE / 'auth'}", f"-I{d}", str(HOST_TESTS / "test_table_tool.c"),
           *map(str, runtime), "-o", str(exe)]
    if _has_mbedtls(cc, d):
        cmd = cmd[:-2] + ["-DJET_TOOL_AUTH", str(FIRMWARE / "auth" / "jet_auth_mbedtls.c"),
                          "-o", str(exe), "-lmbedcrypto"]
    run = subprocess.run(cmd, capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    return CTool(exe, "-DJET_TOOL_AUTH" in cmd)


def _has_mbedtls(cc: str, d: Path) -> bool:
    """mbed TLS's SHA-256 compiles and links here (Debian: libmbedtls-dev)."""
    probe = d / "probe.c"
    probe.write_text('#include "mbedtls/sha256.h"\nint main(void) { mbedtls_sha256_context c; '
                     'mbedtls_sha256_init(&c); mbedtls_sha256_free(&c); return 0; }\n')
    return subprocess.run([cc, str(probe), "-o", str(d / "probe"), "-lmbedcrypto"],
                          capture_output=True).returncode == 0


UPLINK_IDS = ["--spacecraft-id", "7", "--table-id", "1", "--version", "3", "--thruster-config", "0x22"]


def assert_uplink_refused(tmp_path, capsys, options, message) -> None:
    """`uplink` of a paper spec with these options exits 2 saying `message`, and writes nothing into tmp_path."""
    from jetshape import cli

    try:
        status = cli.main(["uplink", str(EXAMPLES / "paper_case1.toml"), "-o", str(tmp_path / "out"),
                           *UPLINK_IDS, *options])
    except SystemExit as e:  # refused by argparse
        status = e.code
    assert status == 2
    assert message in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []
