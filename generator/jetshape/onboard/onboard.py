"""The onboard stage: a spec's [onboard] re-solver data, verified over its envelope (docs/resolve.md).

Between the solve and the rendering, `jetshape generate` calls build(): it
picks the start table (resolve_cells.py, refined where the check fails), renders the re-solver's C and has
envelope.py build it with the runtime and check it across the envelope. What
comes back is what codegen renders, unchanged: the spec generated for (cells
chosen, with shrinking perhaps a smaller envelope), its start table and the
verification, so rendering solves and compiles nothing.
"""
from __future__ import annotations

from dataclasses import dataclass

from ..emit import codegen
from . import envelope, resolve_cells, resolve_codegen
from ..util import progress


@dataclass(frozen=True)
class Resolver:
    """The verified re-solver: what codegen renders for a spec with [onboard]."""

    spec: object  # the spec to generate for
    files: dict  # name -> bytes: the re-solver's C, as the check built and verified it
    verification: envelope.Verification


def build(spec, solution, shrink: bool = False, bound=None, optima=None, cache=None) -> Resolver | None:
    """The verified re-solver of `spec` (None without [onboard]); envelope.EnvelopeError if it does not verify.

    With `shrink` the envelope may shrink to the largest verified box holding
    the nominal design. `bound` is passed to the ground solves of the check;
    `optima` (resolve_cells.GroundOptima) keeps them for the caller; `cache`
    (vcache.Cache) returns a check made before and keeps a new one.
    """
    if spec.onboard is None:
        return None
    hit = cache.lookup(spec, solution, shrink, bound) if cache is not None else None
    if hit is not None:
        verification, chosen, files = hit
        return Resolver(chosen, files, verification)
    env = codegen.environment()
    optima = optima or resolve_cells.GroundOptima(bound)

    def render(s, partition):
        progress.stage("start table", envelope.table_text(partition))
        table = resolve_cells.start_table(s, solution, s.onboard.cells, optima, partition)
        files = resolve_codegen.render(env, s, table, codegen.banner(s))
        progress.stage("verify", f"{table.n_starts} starts, {len(table.systems)} structures, "
                                 f"{sum(len(f) for f in files.values()) // 1024} kB of C")
        return files, table

    verification, chosen, files = envelope.verify(spec, solution, render, shrink, bound)
    if cache is not None:
        cache.keep(verification, files)
    return Resolver(chosen, files, verification)
