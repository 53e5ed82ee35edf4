"""Many runs of the pipeline: Monte Carlo dispersions with streaming percentiles, parameter sweeps,
the local dask cluster that runs them, and flights in Basilisk. Takes a Spec and a campaign's
options; gives JSON results and figures. May import every other stage package; only cli imports it.
"""
