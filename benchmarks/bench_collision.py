"""Self-collision check of a 10 s plan at the output rate (target: ≤ 1 s on the Panda).

The plan is a bspline5 curve through 6 waypoints around the Panda's home pose, timed to
last ``--duration-s``, sampled every ``--dt`` (1 ms: 10 001 samples) as ``armtrack plan``
checks it before writing. Timed: building the checker (reading the collision meshes,
convex hulls, pairs at the home pose) and checking every sample (best of ``--repeat``).
Also the primitive-shape test arm (tests/robots/fixtures/folding), when run from the
repository. The ratio is the check's time over the 1 s target (≤ 1 meets it).

    python benchmarks/bench_collision.py [--duration-s 10] [--dt 0.001] [--repeat 3]
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import numpy as np

from armtrack import robots
from armtrack.planning import plan
from armtrack.robots.collision import CollisionModel

TARGET_S = 1.0
FOLDING = Path(__file__).resolve().parents[1] / "tests" / "robots" / "fixtures" / "folding" / "folding_arm.urdf"


def plan_around_home(robot, home, duration_s: float):
    rng = np.random.default_rng(2026)
    lo, hi = robot.position_lower, robot.position_upper
    Q = [home]
    for _ in range(4):
        Q.append(np.clip(home + rng.uniform(-0.5, 0.5, robot.dof), lo + 0.05, hi - 0.05))
    Q.append(home)
    return plan(np.linspace(0.0, duration_s, len(Q)), np.array(Q), "bspline5")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--duration-s", type=float, default=10.0)
    ap.add_argument("--dt", type=float, default=0.001)
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args(argv)
    arms = {"panda": robots.load("panda")}
    if FOLDING.is_file():
        arms["folding (boxes, cylinders)"] = robots.from_urdf(FOLDING)
    print(f"self-collision check of a {a.duration_s:g} s plan every {a.dt:g} s; best of {a.repeat}; "
          f"load {os.getloadavg()[0]:.2f}")
    print(f"{'arm':<28}{'pairs':>6}{'samples':>9}{'build [s]':>11}{'check [s]':>11}{'µs/sample':>11}{'ratio':>7}")
    for name, robot in arms.items():
        t0 = time.perf_counter()
        cm = CollisionModel(robot)
        build = time.perf_counter() - t0
        s = plan_around_home(robot, cm.home, a.duration_s).sample(a.dt)
        best = float("inf")
        for _ in range(a.repeat):
            t0 = time.perf_counter()
            contact = cm.first_contact(s.q, s.t)
            best = min(best, time.perf_counter() - t0)
        note = "" if contact is None else f"  (stopped at a contact, t = {contact.time_s:g} s)"
        print(f"{name:<28}{len(cm.pairs):>6}{len(s.t):>9}{build:>11.3f}{best:>11.3f}{1e6 * best / len(s.t):>11.1f}"
              f"{best / TARGET_S:>7.2f}{note}")


if __name__ == "__main__":
    main()
