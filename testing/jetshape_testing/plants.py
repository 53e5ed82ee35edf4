"""Random plants for property tests and sweeps: spec documents (dicts that spec.parse takes).

Three families, each with masses (or inertias) and stiffnesses log-uniform
over two decades, so their frequencies spread over more than a decade:

  chain     2 to 5 bodies in a line, the jets on random bodies;
  hub       a hub with 1 to 3 light appendages coupled through a non-diagonal
            mass matrix (M = [[J, c^T], [c, diag m]], K = diag(0, k)), the jets
            on the hub: the hub-dominated spacecraft whose least-time
            schedules need more switches than the paper's structure;
  coupled   a chain written in other coordinates q (x = T q, T random and
            well conditioned): M, K and G all full.

Each has a random rest-to-rest target (sign and size over two decades), a
robustness order 0 to 2 and either actuator type. `random_spec(rng)` draws
one from a numpy Generator, so a seed names a plant.
"""
from __future__ import annotations

import numpy as np

KINDS = ("chain", "hub", "coupled")
ACTUATORS = ("two-sided", "one-sided-pair")


def _log_uniform(rng, size=None, decades: float = 2.0):
    return 10.0 ** rng.uniform(-decades / 2, decades / 2, size)


def _chain(rng, actuator):
    n = int(rng.integers(2, 6))
    masses, springs = _log_uniform(rng, n), _log_uniform(rng, n - 1)
    bodies = [int(b) for b in rng.integers(1, n + 1, 1 if actuator == "two-sided" else 2)]
    return masses, springs, bodies


def chain_doc(rng, actuator: str) -> dict:
    masses, springs, bodies = _chain(rng, actuator)
    x = float(_log_uniform(rng)) * float(rng.choice([-1.0, 1.0]))
    where = {"body": bodies[0]} if actuator == "two-sided" else {"bodies": bodies}
    return {
        "plant": {"form": "chain", "masses": masses.tolist(), "springs": springs.tolist()},
        "actuator": {"type": actuator, **where},
        "maneuver": {"final_position": [x] * len(masses)},
    }


def hub_doc(rng, actuator: str) -> dict:
    na = int(rng.integers(1, 4))
    m = _log_uniform(rng, na)
    k = _log_uniform(rng, na) * m  # appendage frequencies sqrt(k/m) over a decade around 1 rad/s
    c = rng.uniform(0.2, 0.9, na) * np.sqrt(m)  # coupling of each appendage to the hub
    hub = float(np.sum(c**2 / m)) * 10.0 ** rng.uniform(0.1, 2.0)  # M positive definite, hub-dominated
    mass = np.zeros((na + 1, na + 1))
    mass[0, 0] = hub
    mass[0, 1:] = mass[1:, 0] = c
    mass[1:, 1:] = np.diag(m)
    g = float(_log_uniform(rng))
    gain = [[g]] if actuator == "two-sided" else [[g, g * float(_log_uniform(rng, decades=0.6))]]
    width = len(gain[0])
    theta = float(_log_uniform(rng)) * float(rng.choice([-1.0, 1.0]))
    return {
        "plant": {"form": "matrices", "M": mass.tolist(), "K": np.diag(np.r_[0.0, k]).tolist(),
                  "G": gain + [[0.0] * width for _ in range(na)]},
        "actuator": {"type": actuator},
        "maneuver": {"final_position": [theta] + [0.0] * na},
    }


def coupled_doc(rng, actuator: str) -> dict:
    masses, springs, bodies = _chain(rng, actuator)
    n = len(masses)
    mass = np.diag(masses)
    stiff = np.zeros((n, n))
    for i, s in enumerate(springs):
        stiff[i : i + 2, i : i + 2] += s * np.array([[1.0, -1.0], [-1.0, 1.0]])
    gain = np.zeros((n, len(bodies)))
    for col, b in enumerate(bodies):
        gain[b - 1, col] = 1.0
    t = np.eye(n) + 0.3 * rng.standard_normal((n, n)) / np.sqrt(n)
    x = float(_log_uniform(rng)) * float(rng.choice([-1.0, 1.0]))
    q_final = np.linalg.solve(t, np.full(n, x))
    sym = lambda a: 0.5 * (a + a.T)  # noqa: E731 - exact symmetry after the congruence
    return {
        "plant": {"form": "matrices", "M": sym(t.T @ mass @ t).tolist(), "K": sym(t.T @ stiff @ t).tolist(),
                  "G": (t.T @ gain).tolist()},
        "actuator": {"type": actuator},
        "maneuver": {"final_position": q_final.tolist()},
    }


BUILDERS = {"chain": chain_doc, "hub": hub_doc, "coupled": coupled_doc}


def random_spec(rng, seeds: int = 32) -> dict:
    """A random spec document; `seeds` multi-start seeds for the paper's structure."""
    kind = KINDS[int(rng.integers(len(KINDS)))]
    actuator = ACTUATORS[int(rng.integers(len(ACTUATORS)))]
    doc = BUILDERS[kind](rng, actuator)
    doc["robustness"] = {"order": int(rng.integers(0, 3))}
    doc["solver"] = {"seeds": seeds}
    return doc
