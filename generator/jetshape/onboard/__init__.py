"""The [onboard] re-solver: its square systems, cells and start table, its C (CasADi), and its
verification by compiling and running it across the envelope (flash footprint, verification cache).
Takes a Spec and its Solution; gives a verified Resolver or EnvelopeError. May import util, model,
solver, schedule, image and emit.
"""
