"""How long writing an animation page (and a tracking.html) of a 22 s run takes, warm, and
how big the pages are (targets: ≤ 1 s, ≤ 6 MB with plotly.js inlined).

The run is a 1 kHz log (22 001 samples) of a smooth motion with a reference 1e-3 rad off,
for a 2-, a 6- and a 7-DoF arm; the first write of each (plotly's import, its JSON
encoder's warm-up) is not counted.

    python benchmarks/bench_animate.py [--duration-s 22] [--repeat 5]
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

import numpy as np

from armtrack import robots
from armtrack.report import animation, interactive
from armtrack.sim.result import SimResult


def best_of(fn, repeat: int) -> float:
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def motion(robot, duration_s: float):
    t = np.arange(int(round(duration_s * 1000)) + 1) * 0.001
    lo, hi = robot.position_lower, robot.position_upper
    mid = np.where(np.isfinite(lo + hi), (lo + hi) / 2, 0.0)
    q = mid + 0.4 * np.sin(np.outer(t, np.linspace(0.3, 0.9, robot.dof)))
    return t, q, q + 1e-3 * np.cos(np.outer(t, np.arange(1, robot.dof + 1)))


def main(argv=None) -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--duration-s", type=float, default=22.0)
    ap.add_argument("--repeat", type=int, default=5)
    a = ap.parse_args(argv)
    arms = {"planar2": robots.load("planar2"), "puma560": robots.load("puma560"),
            "panda (URDF)": robots.from_urdf(robots.panda_urdf_path())}
    print(f"{a.duration_s:g} s at 1 kHz; best of {a.repeat} warm writes; load {os.getloadavg()[0]:.2f}")
    print(f"{'arm':<14}{'frames':>7}{'animation [s]':>15}{'[MB]':>7}{'tracking.html [s]':>19}{'[MB]':>7}")
    with tempfile.TemporaryDirectory() as tmp:
        for name, robot in arms.items():
            t, q, q_ref = motion(robot, a.duration_s)
            z = np.zeros_like(q)
            res = SimResult(t=t, q=q, dq=z, q_ref=q_ref, dq_ref=z, ddq_ref=z, tau=z, tau_command=z,
                            saturated=z.astype(bool), f_true=z, f_hat=z, controller="afnnc",
                            joint_names=robot.joint_names)
            page, track = Path(tmp) / "a.html", Path(tmp) / "t.html"
            write = lambda: animation.animate(robot, t, q, page, q_ref=q_ref)  # noqa: E731
            write_t = lambda: interactive.tracking_page(res, track)  # noqa: E731
            write(), write_t()
            frames = len(animation.animation_figure(robot, t, q, q_ref=q_ref)["frames"])
            ta, tt = best_of(write, a.repeat), best_of(write_t, a.repeat)
            print(f"{name:<14}{frames:>7}{ta:>15.3f}{page.stat().st_size / 1e6:>7.2f}"
                  f"{tt:>19.3f}{track.stat().st_size / 1e6:>7.2f}")


if __name__ == "__main__":
    main()
