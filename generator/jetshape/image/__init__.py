"""The binary table image and its ways to the spacecraft: the codec, its limits and validator, keys,
cFE table files, CCSDS packets, unwrapping, the uplink files and jet names for inspection. Takes a
Schedule (or image bytes); gives bytes and a verdict on them. May import util, model, solver, schedule.
"""
