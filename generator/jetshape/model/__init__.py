"""What the user asked for and the physics it stands on: the spec (TOML, validated, with its dispersion
and units), the plant, the constants the generator and the C runtime share, the optimal-control
problems (CasADi) and the plant's response to a switch schedule. Takes a spec file or dict; gives
frozen dataclasses (Spec, Plant, problems) and pure functions of them. May import util only.
"""
