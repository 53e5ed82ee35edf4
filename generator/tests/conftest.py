import sys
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
