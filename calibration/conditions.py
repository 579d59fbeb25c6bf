"""The packings of the five calibration conditions (the paper's section 2, docs/theory.md) and the held-out set.

Paper parameters: a W x H = 10 x 10 cm specimen (0.01 m^2). Choices the paper leaves
open, fixed here:
- condition 1: N = 12 counts log-spaced from 200 to 50 000 (rounded), equal radii
  from N pi r^2 = W H (area fraction phi = 1);
- condition 2: r = 0.728 mm, N = 5000, 5400, ..., 7000 (phi = 0.83 ... 1.17);
- condition 3: r = 0.728 mm, N = 6000 (phi = 1.0): hexagonal lattice, square lattice
  (both with the spacing that fits about 6000 discs in the box, so neighbours overlap),
  random 'uniform' seeds 1 and 2, random 'grid-jitter' seeds 1 and 2;
- condition 4: N = 6000, r = 0.67, 0.70, ..., 0.82 mm (phi = 0.85 ... 1.27);
- condition 5: radii uniform on [m - sqrt3 s, m + sqrt3 s] (standard deviation s),
  m = 0.7 mm, s = 0, 0.07, ..., 0.35 mm (s = 0.35 mm: [0.094, 1.306] mm), and
  N = round(W H / (pi E[r^2])), E[r^2] = m^2 + s^2, so the expected particle area
  equals the specimen area as in condition 1 (N = 6496 ... 5197);
- random packings: dem.packing.random_packing (FIRE overlap relaxation, hard walls,
  default tolerance), seed 1 and method 'uniform' unless said otherwise.
Held-out packings (never fitted): other seeds, other radius laws (uniform on
[rmin, rmax], an equal-count two-size mix), and 5 x 10 cm specimens (the uniaxial
pack of paper section 5 among them: 13 097 discs, r uniform on 0.228 ... 0.422 mm).
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np

from brittle import checks
from brittle.dem.packing import Packing, hex_lattice, radius_for_area_fraction, random_packing, square_lattice

CONDITIONS = (1, 2, 3, 4, 5)
HELDOUT = "heldout"
ARRANGEMENTS = ("random", "hex", "square")
WIDTH = HEIGHT = 0.1
R_FIXED = 0.728e-3


@dataclass(frozen=True)
class PackingSpec:
    """How to make one packing. Radii: `radius` (mean) with `std` (uniform law), or
    uniform on [`rmin`, `rmax`], or an equal-count `mix` of given radii."""

    condition: object               # 1 ... 5 or HELDOUT
    label: str
    n: int
    width: float = WIDTH
    height: float = HEIGHT
    arrangement: str = "random"
    radius: float | None = None
    std: float = 0.0
    rmin: float | None = None
    rmax: float | None = None
    mix: tuple = field(default=())
    seed: int = 1
    method: str = "uniform"

    def __post_init__(self):
        checks.choice("arrangement", self.arrangement, ARRANGEMENTS)
        checks.positive_int("n", self.n)

    @property
    def key(self) -> str:
        """Unique name of the run: condition and label."""
        return f"{self.condition}:{self.label}"

    def parameters(self) -> dict:
        """Flat parameters for tables (None for what does not apply)."""
        d = asdict(self)
        d["mix"] = "/".join(f"{v:g}" for v in self.mix) if self.mix else None
        return d

    def build(self) -> Packing:
        if self.arrangement == "hex":
            return hex_lattice(self.n, self.width, self.height, radius=self.radius)
        if self.arrangement == "square":
            return square_lattice(self.n, self.width, self.height, radius=self.radius)
        kw = dict(seed=self.seed, method=self.method)
        if self.mix:
            kw["radii"] = np.resize(np.asarray(self.mix, float), self.n)
        elif self.rmin is not None:
            kw.update(rmin=self.rmin, rmax=self.rmax)
        else:
            kw.update(radius=self.radius, std=self.std)
        return random_packing(self.n, self.width, self.height, **kw)


def count_for_area(width, height, mean_square_radius) -> int:
    """N = round(W H / (pi E[r^2])): expected particle area = specimen area."""
    return int(round(width * height / (math.pi * mean_square_radius)))


def condition_specs(condition: int) -> list[PackingSpec]:
    """The six (twelve for condition 1) packings of one condition (module docstring)."""
    c = parse_conditions(str(condition))[0]
    if c == 1:
        counts = np.unique(np.round(np.geomspace(200, 50_000, 12)).astype(int))
        return [PackingSpec(1, f"n={n}", int(n), radius=radius_for_area_fraction(int(n), WIDTH, HEIGHT))
                for n in counts]
    if c == 2:
        return [PackingSpec(2, f"n={n}", int(n), radius=R_FIXED) for n in np.linspace(5000, 7000, 6).astype(int)]
    if c == 3:
        return [PackingSpec(3, "hex", 6000, arrangement="hex", radius=R_FIXED),
                PackingSpec(3, "square", 6000, arrangement="square", radius=R_FIXED),
                PackingSpec(3, "uniform-s1", 6000, radius=R_FIXED, seed=1),
                PackingSpec(3, "uniform-s2", 6000, radius=R_FIXED, seed=2),
                PackingSpec(3, "grid-jitter-s1", 6000, radius=R_FIXED, seed=1, method="grid-jitter"),
                PackingSpec(3, "grid-jitter-s2", 6000, radius=R_FIXED, seed=2, method="grid-jitter")]
    if c == 4:
        return [PackingSpec(4, f"r={r * 1e3:.2f}mm", 6000, radius=float(r)) for r in np.linspace(0.67e-3, 0.82e-3, 6)]
    mean = 0.7e-3
    return [PackingSpec(5, f"std={s * 1e3:.2f}mm", count_for_area(WIDTH, HEIGHT, mean**2 + s**2), radius=mean,
                        std=float(s)) for s in np.linspace(0.0, 0.35e-3, 6)]


def heldout_specs() -> list[PackingSpec]:
    """Packings not used in any fit: other seeds, radius laws and a 5 x 10 cm specimen."""
    h = HELDOUT
    r_uniform = (0.5e-3, 1.0e-3)  # E[r^2] = (b^3 - a^3) / (3 (b - a))
    er2 = (r_uniform[1] ** 3 - r_uniform[0] ** 3) / (3 * (r_uniform[1] - r_uniform[0]))
    mix = (0.5e-3, 0.9e-3)
    return [
        PackingSpec(h, "n=3000-s7", 3000, radius=radius_for_area_fraction(3000, WIDTH, HEIGHT), seed=7),
        PackingSpec(h, "r=0.728mm-n=5500-s7", 5500, radius=R_FIXED, seed=7),
        PackingSpec(h, "r=0.75mm-n=6000-s7-grid", 6000, radius=0.75e-3, seed=7, method="grid-jitter"),
        PackingSpec(h, "r-uniform-0.5-1.0mm", count_for_area(WIDTH, HEIGHT, er2), rmin=r_uniform[0],
                    rmax=r_uniform[1], seed=7),
        PackingSpec(h, "mix-0.5+0.9mm", count_for_area(WIDTH, HEIGHT, float(np.mean(np.square(mix)))), mix=mix,
                    seed=7),
        PackingSpec(h, "5x10cm-r=0.5mm", count_for_area(0.05, 0.1, 0.25e-6), width=0.05, radius=0.5e-3, seed=7),
        PackingSpec(h, "5x10cm-ucs-pack", 13097, width=0.05, rmin=0.228e-3, rmax=0.422e-3, seed=7),
    ]


def parse_conditions(text) -> list[int]:
    """'1,3,5' -> [1, 3, 5]; refuses empty lists, non-integers and numbers outside 1 ... 5."""
    items = [s.strip() for s in str(text).split(",") if s.strip()]
    if not items:
        raise checks.InputError(f"conditions={text!r} is empty; allowed: a comma-separated subset of 1,2,3,4,5")
    out = []
    for s in items:
        if not s.isdigit() or int(s) not in CONDITIONS:
            raise checks.InputError(f"conditions={text!r}: {s!r} is not a condition; allowed: 1, 2, 3, 4, 5")
        if int(s) not in out:
            out.append(int(s))
    return out


def sweep_specs(conditions, heldout: bool = True) -> list[PackingSpec]:
    """All packings of the given conditions (then the held-out ones)."""
    specs = [s for c in parse_conditions(",".join(map(str, conditions))) for s in condition_specs(c)]
    return specs + (heldout_specs() if heldout else [])
