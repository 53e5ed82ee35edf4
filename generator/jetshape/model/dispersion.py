"""Dispersion: the spec's [dispersion] section, and the random draws it describes.

Every dispersed quantity is a range [lo, hi] and a distribution:

* "uniform": uniform on [lo, hi];
* "normal": mean (lo + hi) / 2, standard deviation (hi - lo) / 6, so the
  range is the +-3 sigma interval; a draw outside it is clipped to it (a
  valve delay or a thrust beyond the range the hardware is qualified for is
  not a case to fly).

Draws come in blocks of BLOCK samples. Block b of a campaign seeded s uses
its own generator, seeded from (s, b), and draws every quantity for the
whole block in a fixed order; sample i is column i % BLOCK of block i // BLOCK.
So a sample's values depend on the seed and its index only: not on how many
samples were asked for, nor on how the blocks are split between processes.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..util.errors import SpecError

BLOCK = 4096

DISTRIBUTIONS = ("normal", "uniform")

# name -> (per what it is drawn, unit, default range, default distribution, meaning).
# "side": once per sample for each side of jets; "mode": once per sample for each
# flexible mode; "transition": for every valve transition; "sample": once per sample.
QUANTITIES = {
    "thrust_scale": ("side", "1", [0.97, 1.03], "normal",
                     "thrust of each side's jets relative to nominal"),
    "open_delay_error": ("side", "s", [-0.0005, 0.0005], "normal",
                         "error of each side's valve opening delay, added to timing.open_delay"),
    "close_delay_error": ("side", "s", [-0.0005, 0.0005], "normal",
                          "error of each side's valve closing delay, added to timing.close_delay"),
    "jitter": ("transition", "s", [-0.0001, 0.0001], "uniform",
               "timing jitter of every single valve transition"),
    "clock_error": ("sample", "1", [-0.0001, 0.0001], "uniform",
                    "relative error of the scheduler's tick period (a tick lasts (1 + error) / tick_rate)"),
    "frequency_scale": ("mode", "1", [0.95, 1.05], "normal",
                        "each flexible frequency relative to nominal"),
    "damping": ("mode", "1", [0.0, 0.005], "uniform",
                "damping ratio added to each flexible mode's nominal one"),
}
# Per quantity: the smallest and largest value a range may reach (None: unbounded).
LIMITS = {
    "thrust_scale": (0.1, 10.0),
    "open_delay_error": (-1.0, 1.0),
    "close_delay_error": (-1.0, 1.0),
    "jitter": (-0.1, 0.1),
    "clock_error": (-0.1, 0.1),
    "frequency_scale": (0.1, 10.0),
    "damping": (0.0, 0.5),
}


@dataclass(frozen=True)
class Quantity:
    name: str
    per: str  # "side", "mode", "transition", "sample"
    lo: float
    hi: float
    distribution: str  # "normal" | "uniform"

    def draw(self, rng: np.random.Generator, shape) -> np.ndarray:
        if self.distribution == "uniform":
            return self.lo + (self.hi - self.lo) * rng.random(shape)
        mid, sigma = 0.5 * (self.lo + self.hi), (self.hi - self.lo) / 6.0
        return np.clip(mid + sigma * rng.standard_normal(shape), self.lo, self.hi)


@dataclass(frozen=True)
class Dispersion:
    seed: int
    quantities: tuple[Quantity, ...]  # in QUANTITIES order

    def __getitem__(self, name: str) -> Quantity:
        return next(q for q in self.quantities if q.name == name)

    def as_dict(self) -> dict:
        return {"seed": self.seed,
                **{q.name: {"range": [q.lo, q.hi], "distribution": q.distribution} for q in self.quantities}}

    def draw_block(self, block: int, counts: dict[str, int]) -> dict[str, np.ndarray]:
        """Every quantity for the BLOCK samples of `block`: name -> (counts[per], BLOCK) array.

        counts gives how many values each sample needs per kind ("side": 2,
        "mode": n_flex, "transition": the schedule's transitions, "sample": 1).
        """
        rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence(self.seed, spawn_key=(block,))))
        return {q.name: q.draw(rng, (counts[q.per], BLOCK)) for q in self.quantities}


def fields(field_type):
    """The [dispersion] keys as spec Fields (built by spec.py, which owns the Field type)."""
    out = {"seed": field_type("int", "seed of the random draws: the same seed gives the same samples", default=0,
                              ge=0, le=2**63 - 1)}
    for name, (per, unit, default, dist, doc) in QUANTITIES.items():
        lo, hi = LIMITS[name]
        out[name] = field_type("floats", f"{doc}: [lo, hi], drawn per {per}", unit, default=default, ge=lo, le=hi)
        out[f"{name}_distribution"] = field_type("str", f"distribution of {name} over its range", default=dist,
                                                 choices=DISTRIBUTIONS)
    return out


def from_table(t: dict, open_delay: float | None, close_delay: float | None, given=()) -> Dispersion:
    """Dispersion of a checked [dispersion] table (every key present, defaults filled in).

    `given`: the keys the spec wrote. A delay error range the spec wrote must
    keep the delay >= 0; a default one may not, and the evaluation takes a
    delay the error would make negative as 0 (montecarlo._physical_times).
    """
    quantities = []
    for name, (per, *_rest) in QUANTITIES.items():
        r = t[name]
        if len(r) != 2:
            raise SpecError(f"dispersion.{name}", f"must be [lo, hi] (got {len(r)} numbers)")
        if r[0] > r[1]:
            raise SpecError(f"dispersion.{name}", f"lo must not exceed hi (got {r!r})")
        quantities.append(Quantity(name, per, float(r[0]), float(r[1]), t[f"{name}_distribution"]))
    # A valve cannot respond before it is commanded.
    for name, nominal in (("open_delay_error", open_delay), ("close_delay_error", close_delay)):
        lo = t[name][0]
        if name in given and nominal is not None and nominal + lo < 0:
            key = name.removesuffix("_error")
            raise SpecError(f"dispersion.{name}", f"lo must be >= -timing.{key} = {-nominal:g}: a valve delay cannot be "
                                                  f"negative (got {lo!r})")
    return Dispersion(seed=t["seed"], quantities=tuple(quantities))
