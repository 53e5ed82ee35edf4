"""CMake defaults a firmware project gets: the cross toolchain's build type, what `all` builds."""
import shutil
import subprocess

import pytest

from conftest import FIRMWARE

TOOLCHAIN = FIRMWARE / "cmake" / "arm-none-eabi.cmake"


def _cache(build, name: str) -> str:
    for line in (build / "CMakeCache.txt").read_text().splitlines():
        if line.startswith(f"{name}:"):
            return line.split("=", 1)[1]
    raise AssertionError(f"{name} not in the cache")


def _configure(src, build, *args):
    run = subprocess.run(["cmake", "-S", str(src), "-B", str(build), *args], capture_output=True, text=True)
    assert run.returncode == 0, run.stdout + run.stderr


@pytest.fixture()
def probe(tmp_path):
    if not shutil.which("cmake") or not shutil.which("arm-none-eabi-gcc"):
        pytest.skip("needs cmake and arm-none-eabi-gcc")
    (tmp_path / "CMakeLists.txt").write_text("cmake_minimum_required(VERSION 3.16)\nproject(probe C)\n")
    return tmp_path


def test_the_cross_toolchain_defaults_to_min_size_rel(probe):
    _configure(probe, probe / "default", f"-DCMAKE_TOOLCHAIN_FILE={TOOLCHAIN}")
    assert _cache(probe / "default", "CMAKE_BUILD_TYPE") == "MinSizeRel"
    assert "-Os" in _cache(probe / "default", "CMAKE_C_FLAGS_MINSIZEREL")


@pytest.mark.parametrize("given", ["Debug", ""])
def test_a_projects_own_build_type_is_kept(probe, given):
    _configure(probe, probe / "given", f"-DCMAKE_TOOLCHAIN_FILE={TOOLCHAIN}", f"-DCMAKE_BUILD_TYPE={given}")
    assert _cache(probe / "given", "CMAKE_BUILD_TYPE") == given


def test_the_mbedtls_adapter_is_not_built_by_all(tmp_path):
    if not shutil.which("cmake"):
        pytest.skip("needs cmake")
    build = tmp_path / "rt"
    _configure(FIRMWARE, build)
    if "NOTFOUND" in _cache(build, "JETSHAPE_MBEDCRYPTO_LIBRARY"):
        pytest.skip("needs mbed TLS (libmbedtls-dev) for the adapter target to exist")
    run = subprocess.run(["cmake", "--build", str(build)], capture_output=True, text=True)
    assert run.returncode == 0, run.stdout + run.stderr
    assert (build / "libjetshape_runtime.a").is_file()
    assert not (build / "libjetshape_auth_mbedtls.a").exists()
    run = subprocess.run(["cmake", "--build", str(build), "--target", "jetshape_auth_mbedtls"], capture_output=True,
                         text=True)
    assert run.returncode == 0, run.stdout + run.stderr
    assert (build / "libjetshape_auth_mbedtls.a").is_file()


@pytest.mark.parametrize("option, flag", [("SHRINK_ENVELOPE", True), ("", False)])
def test_shrink_envelope_reaches_the_generate_command(tmp_path, option, flag):
    """jetshape_add_table(... SHRINK_ENVELOPE) runs `generate --shrink-envelope`; without it, not."""
    import sys

    from conftest import EXAMPLES

    if not shutil.which("cmake"):
        pytest.skip("needs cmake")
    (tmp_path / "t.c").write_text("int t_unused;\n")
    (tmp_path / "CMakeLists.txt").write_text(
        "cmake_minimum_required(VERSION 3.16)\nproject(p C)\nfind_package(jetshape CONFIG REQUIRED)\n"
        f"add_library(t STATIC t.c)\njetshape_add_table(t SPEC {EXAMPLES / 'paper_case1_robust.toml'} {option})\n")
    build = tmp_path / "build"
    _configure(tmp_path, build, "-G", "Unix Makefiles", f"-Djetshape_DIR={FIRMWARE / 'cmake'}",
               f"-DJETSHAPE_PYTHON={sys.executable}")
    rules = (build / "CMakeFiles" / "t.dir" / "build.make").read_text()
    assert "-m jetshape generate" in rules
    assert ("--shrink-envelope" in rules) == flag
