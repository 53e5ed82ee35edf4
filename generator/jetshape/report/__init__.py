"""The human-readable report: the solution, the schedule and their robustness as an HTML page with
figures (matplotlib, optional), and the plotting helpers the campaigns share. Takes a Spec; gives a
folder of files. May import every package below it, campaigns excepted.
"""
