"""The spec's own units and names, for what the user reads: solve's text, the report's axes.

The pipeline works in SI (rad, m) and in modal coordinates; a spec may declare
its positions in degrees ([maneuver].unit) and name its bodies ([plant].names).
Everything shown to the user goes back through here, so a hub angle typed in
degrees is shown in degrees under the hub's name.
"""
from __future__ import annotations

import math

import numpy as np

UNDECLARED = "m or rad"  # [maneuver].unit not given: the numbers are SI as typed
MODAL = "modal units"


def position_unit(spec) -> str:
    """The unit positions are shown in."""
    if spec.plant.shapes is None:
        return MODAL
    return spec.unit or UNDECLARED


def shown_positions(spec, x_si):
    """Positions (rad or m, any shape) in the unit they are shown in: degrees for a spec in degrees."""
    x = np.asarray(x_si, dtype=float)
    return np.degrees(x) if spec.unit == "deg" else x


def coordinate_names(spec) -> list[str]:
    """One name per body or coordinate (physical plants), or the modal coordinates' names."""
    plant = spec.plant
    if plant.shapes is None:
        return ["rigid mode y0"] + [f"mode y{i + 1}" for i in range(plant.n_flex)]
    return list(spec.names) if spec.names else [f"x{i + 1}" for i in range(plant.shapes.shape[0])]


def final_positions(spec) -> tuple[float, ...]:
    """Where every body ends, as the spec gives it (the rigid modal target of a modal plant)."""
    if spec.plant.shapes is None:
        return (spec.plant.rigid_target,)
    return spec.final_position


def hertz(omega: float) -> float:
    return omega / (2 * math.pi)
