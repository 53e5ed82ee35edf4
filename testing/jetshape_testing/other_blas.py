"""The OpenBLAS kernel family to run the numerical tests on a second time: not this machine's own.

`PYTHONPATH=testing python -m jetshape_testing.other_blas` prints the kernels numpy and scipy run
now (on stderr) and the family to force (on stdout) for
`OPENBLAS_CORETYPE=<it>`; with `--check` it fails unless both run the family
OPENBLAS_CORETYPE names (OpenBLAS falls back silently on a name it lacks). The family: Sandybridge (AVX without FMA, so every dot product
rounds differently from an FMA kernel's), or Haswell (AVX2 with FMA, the
kernels OpenBLAS picks on AMD Zen processors) where this machine runs
Sandybridge already.
"""
import os
import sys

from jetshape.util import blas

PREFERRED = ("Sandybridge", "Haswell")


def other_core(running: dict[str, str]) -> str:
    return next(c for c in PREFERRED if c not in running.values())


if __name__ == "__main__":
    running = blas.cores()
    print("OpenBLAS kernels running: " + ", ".join(f"{k} {v}" for k, v in running.items()), file=sys.stderr)
    if sys.argv[1:] == ["--check"]:
        forced = os.environ.get("OPENBLAS_CORETYPE", "")
        sys.exit(0 if set(running.values()) == {forced} else f"OPENBLAS_CORETYPE={forced} is not what runs")
    print(other_core(running))
