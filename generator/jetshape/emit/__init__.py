"""The generated source text: one Jinja environment for the C, the headers, the manifest and the HTML
templates, and the files `generate` writes. Takes a Spec, a Solution and (with [onboard]) the
verified re-solver; gives file name -> bytes and writes them. May import every package below it:
util, model, solver, schedule, image.
"""
