"""plan(..., "trapezoidal") held against the Robotics Toolbox for Python's ``mstraj`` on
multi-segment joint paths.

* **ours**: ``plan(None, Q, "trapezoidal", max_velocity=v, max_acceleration=a)``: every
  segment the fastest synchronised trapezoid within the per-joint caps, at rest at every
  waypoint (so it passes through each one); peaks measured exactly.
* **mstraj** (roboticstoolbox-python): ``mstraj(Q, dt, tacc, qdmax=v)``: linear segments
  at the slowest axis' speed cap, joined by polynomial blends of duration ``tacc`` that
  round the via points off (it does not pass through them). ``tacc`` is the shortest
  blend time whose sampled acceleration stays within ``a`` (bisection, to 1e-4 of it;
  mstraj's segments last at least ``tacc``, so a longer blend also slows the cruise). Its peaks are those of its samples
  (``dt`` = 1 ms, central differences), its corner cut the largest distance in joint
  space from a via point to the nearest sample.

Paths: the UR5 rectangle's joint waypoints of ``armtrack rectangle`` (q0 = 0 then the
rectangle, 26 waypoints) and ``--sets`` random 6-DoF sets of 12 waypoints uniform in
[-2, 2] rad (seed 2026); v = 3 rad/s, a = 5 rad/s² on every joint.

The Toolbox is not a dependency of armtrack and pulls its own numpy; it runs in the Python
given by ``--rtb-python`` (default: this one), e.g. a separate venv::

    python3 -m venv /tmp/venv-rtb && /tmp/venv-rtb/bin/pip install roboticstoolbox-python
    python benchmarks/bench_trapezoidal.py --rtb-python /tmp/venv-rtb/bin/python [--json out.json]

Without the Toolbox the mstraj columns are left out (said so in the output).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time

import numpy as np

from armtrack import robots
from armtrack.experiments import rectangle
from armtrack.planning import plan

V, A = 3.0, 5.0
DT = 1e-3

_RTB = r"""
import json, sys, time
import numpy as np
import roboticstoolbox as rtb
from roboticstoolbox.tools.trajectory import mstraj
job = json.load(sys.stdin)
out = {"version": rtb.__version__, "paths": []}
for Q in job["paths"]:
    Q = np.array(Q)
    v, a = np.full(Q.shape[1], job["v"]), np.full(Q.shape[1], job["a"])
    def run(tacc):
        t0 = time.perf_counter()
        tg = mstraj(Q, job["dt"], tacc, qdmax=v)
        wall = time.perf_counter() - t0
        q = np.asarray(tg.q)
        qd = np.gradient(q, job["dt"], axis=0)
        qdd = np.gradient(qd, job["dt"], axis=0)
        return tg, q, qd, qdd, wall, float(np.max(np.abs(qdd) / a))

    # the shortest blend whose sampled acceleration is within a: bracket, then bisect
    lo, hi = 0.0, float(np.max(v / a))
    while run(hi)[-1] > 1.0:
        lo, hi = hi, 2.0 * hi
    for _ in range(14):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if run(mid)[-1] > 1.0 else (lo, mid)
    tacc = hi
    tg, q, qd, qdd, wall, _ = run(tacc)
    cut = max(float(np.min(np.linalg.norm(q - w, axis=1))) for w in Q[1:-1])
    out["paths"].append({"duration_s": float(tg.t[-1]), "tacc_s": tacc, "peak_velocity": float(np.abs(qd).max()),
                         "peak_acceleration": float(np.abs(qdd).max()), "corner_cut_rad": cut, "wall_s": wall})
json.dump(out, sys.stdout)
"""


def paths(n_sets: int) -> list[tuple[str, np.ndarray]]:
    res = rectangle.run(robots.load("ur5"), methods=("cubic",), cartesian_line=False)
    out = [("ur5 rectangle", res.joint_waypoints)]
    rng = np.random.default_rng(2026)
    out += [(f"random {k + 1}", rng.uniform(-2.0, 2.0, size=(12, 6))) for k in range(n_sets)]
    return out


def ours(Q: np.ndarray, repeat: int) -> dict:
    walls = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        traj = plan(None, Q, "trapezoidal", max_velocity=V, max_acceleration=A)
        walls.append(time.perf_counter() - t0)
    m = traj.measures()
    cut = float(np.max(np.linalg.norm(traj(traj.times) - Q, axis=1)))
    return {"duration_s": traj.duration, "peak_velocity": float(m.max_velocity.max()),
            "peak_acceleration": float(m.max_acceleration.max()), "corner_cut_rad": cut,
            "wall_s": statistics.median(walls)}


def toolbox(python: str, Qs: list[np.ndarray]) -> dict | None:
    job = json.dumps({"paths": [Q.tolist() for Q in Qs], "v": V, "a": A, "dt": DT})
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}  # its own numpy, not ours
    try:
        done = subprocess.run([python, "-c", _RTB], input=job, capture_output=True, text=True, env=env, check=True)
    except (OSError, subprocess.CalledProcessError) as exc:
        print(f"mstraj: not run ({getattr(exc, 'stderr', '') or exc})".strip().splitlines()[-1])
        return None
    return json.loads(done.stdout)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sets", type=int, default=6)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--rtb-python", default=sys.executable)
    ap.add_argument("--json")
    args = ap.parse_args()
    print(f"load average {os.getloadavg()[0]:.2f} (1 min); v = {V} rad/s, a = {A} rad/s² on every joint")
    cases = paths(args.sets)
    mine = [ours(Q, args.repeat) for _, Q in cases]
    rtb = toolbox(args.rtb_python, [Q for _, Q in cases])
    head = f"{'path':<14} {'ours T [s]':>10} {'peak v':>7} {'peak a':>7} {'cut':>7}"
    if rtb is not None:
        head += f" | {'mstraj T [s]':>12} {'tacc':>6} {'peak v':>7} {'peak a':>7} {'cut [rad]':>9}   (roboticstoolbox-python {rtb['version']})"
    print(head)
    rows = []
    for k, (name, _) in enumerate(cases):
        o = mine[k]
        line = f"{name:<14} {o['duration_s']:10.4g} {o['peak_velocity']:7.4g} {o['peak_acceleration']:7.4g} {o['corner_cut_rad']:7.1e}"
        row = {"path": name, "ours": o}
        if rtb is not None:
            r = rtb["paths"][k]
            line += (f" | {r['duration_s']:12.4g} {r['tacc_s']:6.3g} {r['peak_velocity']:7.4g} {r['peak_acceleration']:7.4g}"
                     f" {r['corner_cut_rad']:9.3g}")
            row["mstraj"] = r
        print(line)
        rows.append(row)
    print(f"planning time, median: ours {statistics.median(o['wall_s'] for o in mine) * 1e3:.3g} ms"
          + ("" if rtb is None else f", mstraj {statistics.median(r['wall_s'] for r in rtb['paths']) * 1e3:.3g} ms"
             f" (dt = {DT * 1e3:g} ms samples)"))
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"v": V, "a": A, "rows": rows, "rtb_version": None if rtb is None else rtb["version"]}, f, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
