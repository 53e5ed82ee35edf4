"""A solution on the flight computer's clock: switch times quantized to ticks, minimum on/off times and
pulse counts enforced, the quantized schedule's quality checked against the spec. Takes a Spec and a
Solution; gives a Schedule or QualityError. May import util, model and solver.
"""
