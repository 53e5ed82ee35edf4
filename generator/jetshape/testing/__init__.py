"""Test support shipped with jetshape, not used by the pipeline: the table-image test vectors
(`python -m jetshape.testing.vectors OUTDIR`) that the Python and C tests share."""
