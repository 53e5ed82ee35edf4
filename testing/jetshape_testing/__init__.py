"""Test support, outside the jetshape package so the wheel does not ship it: the table-image
test vectors (`PYTHONPATH=testing python -m jetshape_testing.vectors OUTDIR`) that the Python
and C tests share, faulty images, random plants, the other-BLAS probe. pytest finds it through
pyproject.toml's `pythonpath`; the Makefile, CMake and the scripts set PYTHONPATH."""
