"""The onboard stage: a spec's [onboard] re-solver data, verified over its envelope (docs/resolve.md).

Between the solve and the rendering, `jetshape generate` calls build(): it
picks the start table (resolve_cells.py), renders the re-solver's C and has
envelope.py build it with the runtime and check it across the envelope. What
comes back is what codegen renders, unchanged: the spec generated for (cells
chosen, with shrinking perhaps a smaller envelope), its start table and the
verification, so rendering solves and compiles nothing.
"""
from __future__ import annotations

from dataclasses import dataclass

from . import codegen, envelope, resolve_cells, resolve_codegen


@dataclass(frozen=True)
class Resolver:
    """The verified re-solver: what codegen renders for a spec with [onboard]."""

    spec: object  # the spec to generate for
    table: resolve_cells.StartTable
    verification: envelope.Verification


def build(spec, solution, shrink: bool = False, bound=None, optima=None) -> Resolver | None:
    """The verified re-solver of `spec` (None without [onboard]); envelope.EnvelopeError if it does not verify.

    With `shrink` the envelope may shrink to the largest verified box holding
    the nominal design. `bound` is passed to the ground solves of the check;
    `optima` (resolve_cells.GroundOptima) keeps them for the caller.
    """
    if spec.onboard is None:
        return None
    env = codegen.environment()
    optima = optima or resolve_cells.GroundOptima(bound)

    def render(s):
        table = resolve_cells.start_table(s, solution, s.onboard.cells, optima)
        return resolve_codegen.render(env, s, table, codegen.banner(s)), table

    verification, chosen = envelope.verify(spec, solution, render, shrink, bound)
    # the ground optima are kept: the chosen spec's table is the one it verified with
    return Resolver(chosen, resolve_cells.start_table(chosen, solution, chosen.onboard.cells, optima), verification)
