"""How long ``plan(..., "bspline5")`` takes for 10 000 waypoints × 6 joints (target ≤ 50 ms).

Baseline measured in the same run: scipy's ``make_interp_spline`` alone with the same
conditions (the floor armtrack's validation and wrapping add to).

    python benchmarks/bench_plan.py [--waypoints 10000] [--joints 6] [--repeat 20]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from scipy.interpolate import make_interp_spline

from armtrack.planning import plan


def best_of(fn, repeat: int) -> float:
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def main(argv=None) -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--waypoints", type=int, default=10_000)
    ap.add_argument("--joints", type=int, default=6)
    ap.add_argument("--repeat", type=int, default=20)
    a = ap.parse_args(argv)
    rng = np.random.default_rng(0)
    t = np.cumsum(np.r_[0.0, rng.uniform(0.005, 0.02, a.waypoints - 1)])
    Q = np.cumsum(rng.normal(scale=0.01, size=(a.waypoints, a.joints)), axis=0)
    z = np.zeros(a.joints)
    ours = best_of(lambda: plan(t, Q, "bspline5"), a.repeat)
    base = best_of(lambda: make_interp_spline(t, Q, k=5, bc_type=([(1, z), (2, z)], [(1, z), (2, z)])), a.repeat)
    print(f"plan(bspline5) {a.waypoints} waypoints x {a.joints} joints: {ours * 1e3:.2f} ms (best of {a.repeat}; target <= 50 ms)")
    print(f"make_interp_spline alone:                     {base * 1e3:.2f} ms  -> ratio {ours / base:.2f}x")
    for method in ("cubic", "quintic"):
        tm = best_of(lambda: plan(t, Q, method), max(3, a.repeat // 4))
        print(f"plan({method}):{'':<33}{tm * 1e3:.2f} ms")


if __name__ == "__main__":
    main()
