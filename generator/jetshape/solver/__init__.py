"""The time-optimal, robust switch times: the roots of the paper's problems, the switching structure,
the LP bound, the certificate, the insensitive and shaper comparisons, and solve() which orchestrates
them into a Solution. Takes a Spec (model); gives a Solution or NoSolution. May import util and model.
"""
