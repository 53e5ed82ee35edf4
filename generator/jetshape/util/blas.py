"""One BLAS thread per process, unless the user chose otherwise.

Every matrix jetshape factors or exponentiates is at most a few dozen wide.
On those a BLAS thread pool only adds hand-offs between threads: a 6 x 6
scipy.linalg.expm took 8 ms with OpenBLAS's default threads and 30 us with
one, on a 2-core machine with other work on it. The pool size is read once,
when numpy first loads BLAS, so this must run before that; the command line,
the benchmarks and the tests call it first thing. A process that has loaded
numpy already keeps its pool (call `single_threaded` before importing numpy,
or set OPENBLAS_NUM_THREADS=1 yourself).
"""
import os

VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


def single_threaded() -> None:
    for name in VARIABLES:
        os.environ.setdefault(name, "1")


# OpenBLAS picks its kernels (the order of the sums in a dot product or a
# matrix product) by processor unless OPENBLAS_CORETYPE names a family, so
# its last bits differ between machines. numpy and scipy each bundle their
# own copy (scipy-openblas), with these prefixes on its exported names.
_CORENAME = ("scipy_openblas_get_corename64_", "scipy_openblas_get_corename", "openblas_get_corename")


def cores() -> dict[str, str]:
    """{"numpy": core, "scipy": core}: the OpenBLAS kernel family each library runs ("unknown" if not OpenBLAS)."""
    import ctypes
    import glob

    import numpy
    import scipy

    found = {}
    for module in (numpy, scipy):
        name = module.__name__
        found[name] = "unknown"
        libs = os.path.join(os.path.dirname(os.path.dirname(module.__file__)), f"{name}.libs", "*openblas*")
        for path in sorted(glob.glob(libs)):
            lib = ctypes.CDLL(path)
            getter = next((getattr(lib, s) for s in _CORENAME if hasattr(lib, s)), None)
            if getter is not None:
                getter.restype = ctypes.c_char_p
                found[name] = getter().decode()
    return found
