"""The onboard stage (onboard.py): the re-solver verified between the solve and the rendering."""
import pytest

from jetshape.emit import codegen
from jetshape.onboard import envelope, onboard, resolve_cells
from jetshape.solver import solve as solve_mod
from jetshape.model import spec as spec_mod

from conftest import EXAMPLES

pytestmark = pytest.mark.numerical


def test_the_stage_verifies_and_codegen_only_renders(tmp_path, monkeypatch):
    """One start cell and the 4 corners of the envelope (the quickest check): build() verifies them;
    generate() with its re-solver neither solves, builds a start table nor compiles."""
    text = (EXAMPLES / "paper_case1_robust.toml").read_text()
    path = tmp_path / "spec.toml"
    path.write_text(text + "cells = 1\nverify_grid = 2\nverify_random = 0\n")  # [onboard] is its last section
    s = spec_mod.load(path)
    sol = solve_mod.solve(s)
    with pytest.raises(ValueError, match="onboard.build"):
        codegen.generate(s, sol)
    resolver = onboard.build(s, sol)
    v = resolver.verification.as_dict()
    assert v["points_checked"] == 4 and v["declared_points_failed"] == 0 and not v["shrunk"]
    assert resolver.spec.onboard.cells == 1 and b"#define PC1R_RESOLVE_CELLS 1u" in resolver.files["pc1r_resolve.h"]

    def forbidden(*args, **kwargs):
        raise AssertionError("rendering solved, built a start table or compiled")

    monkeypatch.setattr(envelope, "OnboardBuild", forbidden)
    monkeypatch.setattr(resolve_cells, "start_table", forbidden)
    monkeypatch.setattr(solve_mod, "solve", forbidden)
    files = codegen.generate(s, sol, resolver)
    assert {"pc1r_resolve.c", "pc1r_resolve.h", "pc1r_resolve_casadi.c", "pc1r_resolve_casadi.h"} <= set(files)
    assert b'"onboard_verification"' in files["manifest.json"]
    assert b"#define PC1R_RESOLVE_CELLS 1u" in files["pc1r_resolve.h"]


def test_no_onboard_section_no_stage(paper_solutions):
    s = spec_mod.load(EXAMPLES / "paper_case1.toml")
    assert onboard.build(s, paper_solutions["paper_case1"]) is None
    assert not [n for n in codegen.generate(s, paper_solutions["paper_case1"]) if "resolve" in n]
