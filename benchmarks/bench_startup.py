"""Start-up time of the commands (issue "The simulation engine", cold start).

Cold: numba's cache is a new empty folder (``NUMBA_CACHE_DIR``), as after a fresh install;
warm: the same folder, filled by the cold run. Wall time of the whole command, measured
from outside::

    python benchmarks/bench_startup.py                  # simulate, compare, bench --quick
    python benchmarks/bench_startup.py --rounds 5       # warm runs per command (min, median)
    python benchmarks/bench_startup.py --compile-profile
    python benchmarks/bench_startup.py --src OTHER_CHECKOUT/src   # another tree, same sitting

``--compile-profile`` compiles everything in one process and prints, per compiled
function, numba's compile time: self (without the compiles it triggered), LLVM's part of
that, and inclusive.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = str(ROOT / "examples" / "planar2_load_change.toml")


def _wall(argv, env) -> float:
    t0 = time.perf_counter()
    subprocess.run(argv, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=True)
    return time.perf_counter() - t0


def startup(rounds: int, src: str | None) -> None:
    commands = {
        "simulate": ["simulate", EXAMPLE, "--out", "{out}", "--force"],
        "compare": ["compare", EXAMPLE, "--out", "{out}", "--force"],
        "bench --quick": ["bench", "--quick"],
    }
    print(f"{'command':16s} {'cold [s]':>9s} {'warm min [s]':>13s} {'warm median [s]':>16s}")
    with tempfile.TemporaryDirectory() as tmp:
        for name, args in commands.items():
            cache = tempfile.mkdtemp(dir=tmp)
            env = dict(os.environ, NUMBA_CACHE_DIR=cache, MPLBACKEND="Agg")
            if src:
                env["PYTHONPATH"] = src
            argv = [sys.executable, "-m", "armtrack.cli"] + [a.format(out=f"{tmp}/out") for a in args]
            cold = _wall(argv, env)
            warm = [_wall(argv, env) for _ in range(rounds)]
            print(f"{name:16s} {cold:9.2f} {min(warm):13.2f} {statistics.median(warm):16.2f}")


_PROFILE = r'''
import collections, sys, time
from numba.core import event as ev
stack, lstack = [], []
rows = collections.defaultdict(lambda: [0.0, 0.0, 0.0])  # self, llvm, inclusive
class L(ev.Listener):
    def on_start(self, e):
        if e.kind == "numba:compile":
            stack.append([e.data["dispatcher"].py_func.__name__, time.perf_counter(), 0.0, 0.0])
        else:
            lstack.append(time.perf_counter())
    def on_end(self, e):
        if e.kind == "numba:compile":
            name, t0, child, llvm = stack.pop()
            dt = time.perf_counter() - t0
            r = rows[name]; r[0] += dt - child; r[1] += llvm; r[2] += dt
            if stack:
                stack[-1][2] += dt
        else:
            t0 = lstack.pop()
            if not lstack and stack:
                stack[-1][3] += time.perf_counter() - t0
ev.register("numba:compile", L()); ev.register("numba:llvm_lock", L())
import contextlib, io
from armtrack.cli import main
t0 = time.perf_counter()
with contextlib.redirect_stdout(io.StringIO()):
    main(["simulate", sys.argv[1], "--out", sys.argv[2], "--force"])
wall = time.perf_counter() - t0
print(f"{'function':28s} {'self [s]':>9s} {'LLVM [s]':>9s} {'incl. [s]':>10s}")
for name, (s, l, i) in sorted(rows.items(), key=lambda kv: -kv[1][0]):
    print(f"{name:28s} {s:9.2f} {l:9.2f} {i:10.2f}")
print(f"{'all compiles':28s} {sum(r[0] for r in rows.values()):9.2f} {sum(r[1] for r in rows.values()):9.2f}")
print(f"whole simulate, one process: {wall:.2f} s")
'''


def compile_profile() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        env = dict(os.environ, NUMBA_CACHE_DIR=tmp + "/cache", MPLBACKEND="Agg")
        subprocess.run([sys.executable, "-c", _PROFILE, EXAMPLE, tmp + "/out"], env=env, check=True,
                       stderr=subprocess.DEVNULL)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=3, help="warm runs per command (default 3)")
    ap.add_argument("--compile-profile", action="store_true", help="per-function compile time, one process")
    ap.add_argument("--src", help="run armtrack from this source folder (PYTHONPATH), e.g. another checkout's src")
    args = ap.parse_args()
    if args.compile_profile:
        compile_profile()
    else:
        startup(args.rounds, args.src)


if __name__ == "__main__":
    main()
