import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"


@pytest.fixture(scope="session")
def paper_solutions():
    """The four paper examples, solved once per test session."""
    from jetshape import spec, solve

    names = ["paper_case1", "paper_case1_robust", "paper_case2", "paper_case2_robust"]
    return {n: solve.solve(spec.load(EXAMPLES / f"{n}.toml")) for n in names}


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    """Under JETSHAPE_REQUIRE_ALL_TOOLS=1 (CI, which installs every tool) a skipped test fails."""
    outcome = yield
    report = outcome.get_result()
    if os.environ.get("JETSHAPE_REQUIRE_ALL_TOOLS") == "1" and report.skipped and not hasattr(report, "wasxfail"):
        report.outcome = "failed"
        report.longrepr = f"skipped ({report.longrepr}), and JETSHAPE_REQUIRE_ALL_TOOLS=1 allows no skipped test"
