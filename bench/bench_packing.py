"""Time the packing generator and the neighbour search on the paper's two largest packings.

1. Calibration condition 1, largest run: 50 000 equal discs with Σπr² = 0.01 m² in a
   0.1 × 0.1 m box (area fraction 1.0, r ≈ 0.252 mm).
2. Uniaxial compression specimen: 13 097 discs, radii uniform in [0.228, 0.422] mm,
   in 0.05 × 0.10 m.

Numba compilation (or cache loading) is done by a small warm-up run and timed apart.
Usage: .venv/bin/python bench/bench_packing.py [--method uniform|grid-jitter] [--seed S] [--json]
"""
from __future__ import annotations

import argparse
import json
import time

from brittle.dem.neighbours import pairs_within
from brittle.dem.packing import METHODS, radius_for_area_fraction, random_packing


def timed(f, *a, **kw):
    t = time.perf_counter()
    out = f(*a, **kw)
    return out, time.perf_counter() - t


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--method", default="uniform", choices=METHODS)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", action="store_true", help="print one JSON object as the last line")
    args = ap.parse_args(argv)

    _, warm = timed(random_packing, 100, 0.01, 0.01, radius=5e-4, seed=0)
    print(f"warm-up (compile or cache load): {warm:.2f} s")
    cases = {
        "condition1_50000": dict(
            n=50000, width=0.1, height=0.1, radius=radius_for_area_fraction(50000, 0.1, 0.1, 1.0)
        ),
        "ucs_13097": dict(n=13097, width=0.05, height=0.10, rmin=0.228e-3, rmax=0.422e-3),
    }
    out = {"method": args.method, "seed": args.seed, "warmup_s": warm}
    for name, kw in cases.items():
        p, t = timed(random_packing, seed=args.seed, method=args.method, **kw)
        _, t_pairs = timed(pairs_within, p.x, p.y, p.r, p.default_gap)
        s = p.summary()
        info = p.info
        row = {
            "generate_s": t,
            "pairs_within_s": t_pairs,
            "n": s["n"],
            "area_fraction": s["area_fraction"],
            "default_gap": s["gap"],
            "coordination": s["coordination"],
            "overlap_mean": s["overlap"]["mean"],
            "overlap_max": s["overlap"]["max"],
            "iterations": info["iterations"],
            "converged": info["converged"],
            "max_force": info["max_force"],
        }
        out[name] = row
        print(
            f"{name}: {t:.1f} s to generate ({row['iterations']} iterations, converged={row['converged']}); "
            f"pairs_within {1e3 * t_pairs:.1f} ms; n={row['n']}, area fraction {row['area_fraction']:.4f}, "
            f"coordination {row['coordination']:.3f} at gap {row['default_gap']:.3g} m, "
            f"residual overlap mean {row['overlap_mean']:.4f} max {row['overlap_max']:.4f} (× r_mean)"
        )
    if args.json:
        print(json.dumps(out))


if __name__ == "__main__":
    main()
