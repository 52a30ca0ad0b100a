"""Start-up time of the commands (issue "The simulation engine", cold start; issue 30, item 1).

Cold: numba's cache is a new empty folder (``NUMBA_CACHE_DIR``), as after a fresh install;
warm: the same folder, filled by the cold run. Wall time of the whole command, measured
from outside::

    python benchmarks/bench_startup.py                  # simulate, compare, bench --quick
    python benchmarks/bench_startup.py --rounds 5       # warm runs per command (min, median)
    python benchmarks/bench_startup.py --phases         # where a warm simulate's time goes
    python benchmarks/bench_startup.py --compile-profile
    python benchmarks/bench_startup.py --src OTHER_CHECKOUT/src   # another tree, same sitting

``--phases`` runs, ``--rounds`` times, a fresh interpreter that does what ``armtrack
simulate examples/planar2_load_change.toml`` does, step by step, and prints the median
wall and CPU time of each part: the interpreter's start, the imports (the command line and
the scenario schema; then scipy, Pinocchio and numba with the scenario's resolver; then
matplotlib with the figures), validating and resolving the scenario (its robot, its
reference), loading the compiled kernels from numba's cache (the first run less the
second), the run itself (the second run), the metrics, writing scenario.toml,
metrics.json and timeseries.csv, and drawing tracking.png; beside them the whole command's
wall time (median of ``--rounds``), all with the load average (``os.getloadavg``) before
and after: a busy machine's figures are not a quiet one's.

``--compile-profile`` compiles everything in one process and prints, per compiled
function, numba's compile time: self (without the compiles it triggered), LLVM's part of
that, and inclusive.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = str(ROOT / "examples" / "planar2_load_change.toml")


def _env(**extra) -> dict:
    """This environment for the measured commands, without ``PYTHONDONTWRITEBYTECODE``: a
    user's warm start has armtrack's bytecode cached (``pip install`` compiles it, and a
    source checkout writes it on its first run); with it set every run would compile
    armtrack's modules from source again."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    env.update(extra)
    return env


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
            env = _env(NUMBA_CACHE_DIR=cache, MPLBACKEND="Agg")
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
        env = _env(NUMBA_CACHE_DIR=tmp + "/cache", MPLBACKEND="Agg")
        subprocess.run([sys.executable, "-c", _PROFILE, EXAMPLE, tmp + "/out"], env=env, check=True,
                       stderr=subprocess.DEVNULL)


_PHASES = r'''
import json, os, resource, sys, time
def cpu():
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime
marks = [("launch", float(sys.argv[3]), 0.0)]
def mark(name):
    marks.append((name, time.time(), cpu()))
mark("interpreter start (python, site)")
import armtrack.cli
from armtrack.scenario import read_scenario
mark("import: cli, scenario schema (pydantic)")
from armtrack.scenario import resolve
mark("import: scipy, Pinocchio, numba (resolver)")
from pathlib import Path
model = read_scenario(sys.argv[1])
sc = resolve(model, base_dir=Path(sys.argv[1]).parent)
mark("validate + resolve (robot, reference)")
first = time.time(); c_first = cpu()
sc.run(raise_on_failure=False)
first, c_first = time.time() - first, cpu() - c_first
t0, c0 = time.time(), cpu()
result = sc.run(raise_on_failure=False)
loop, c_loop = time.time() - t0, cpu() - c0
marks.append(("kernel load (1st run - 2nd)", marks[-1][1] + first - loop, marks[-1][2] + c_first - c_loop))
marks.append(("run (2nd run: the loop)", time.time(), cpu()))
from armtrack.scenario.metrics import run_metrics
metrics = run_metrics(result, sc)
mark("metrics")
out = Path(sys.argv[2])
out.mkdir(parents=True, exist_ok=True)
(out / "scenario.toml").write_text(sc.to_toml(), encoding="utf-8")
(out / "metrics.json").write_text(json.dumps(metrics, indent=1, sort_keys=True) + "\n", encoding="utf-8")
result.to_csv(out / "timeseries.csv")
mark("write toml, json, csv")
from armtrack.report.figures import plot_tracking
mark("import: matplotlib (figures)")
plot_tracking(result, out / "tracking.png", scenario=sc.name)
mark("draw + write tracking.png")
print(json.dumps([(name, w - marks[i][1], c - marks[i][2]) for i, (name, w, c) in enumerate(marks[1:])]))
'''


def phases(rounds: int, src: str | None) -> None:
    """The median wall and CPU time of each part of a warm ``simulate`` (see the module's
    docstring), and the whole command's wall time."""
    load0 = os.getloadavg()
    with tempfile.TemporaryDirectory() as tmp:
        env = _env(MPLBACKEND="Agg")
        if src:
            env["PYTHONPATH"] = src
        argv = [sys.executable, "-m", "armtrack.cli", "simulate", EXAMPLE, "--out", f"{tmp}/out", "--force"]
        _wall(argv, env)  # warm numba's cache (a cold first run compiles)
        whole = [_wall(argv, env) for _ in range(rounds)]
        runs = []
        for _ in range(rounds):
            out = subprocess.run([sys.executable, "-c", _PHASES, EXAMPLE, f"{tmp}/phases", repr(time.time())], env=env,
                                 capture_output=True, text=True, check=True)
            runs.append(json.loads(out.stdout.splitlines()[-1]))
    load1 = os.getloadavg()
    names = [r[0] for r in runs[0]]
    print(f"warm armtrack simulate {Path(EXAMPLE).name}: median of {rounds} fresh interpreters; "
          f"load average {load0[0]:.2f} before, {load1[0]:.2f} after (1 min), {os.cpu_count()} cores")
    print(f"{'part':44s} {'wall [s]':>9s} {'CPU [s]':>9s}")
    total_w = total_c = 0.0
    for k, name in enumerate(names):
        w = statistics.median(r[k][1] for r in runs)
        c = statistics.median(r[k][2] for r in runs)
        total_w += w
        total_c += c
        print(f"{name:44s} {w:9.3f} {c:9.3f}")
    print(f"{'sum of the parts':44s} {total_w:9.3f} {total_c:9.3f}")
    print(f"{'whole command, wall (median; min)':44s} {statistics.median(whole):9.3f}  ({min(whole):.3f})")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=3, help="warm runs per command (default 3)")
    ap.add_argument("--compile-profile", action="store_true", help="per-function compile time, one process")
    ap.add_argument("--phases", action="store_true", help="where a warm simulate's time goes: import, resolve, "
                    "kernel load, run, metrics, write, draw (wall and CPU, median of --rounds)")
    ap.add_argument("--src", help="run armtrack from this source folder (PYTHONPATH), e.g. another checkout's src")
    args = ap.parse_args()
    if args.compile_profile:
        compile_profile()
    elif args.phases:
        phases(args.rounds, args.src)
    else:
        startup(args.rounds, args.src)


if __name__ == "__main__":
    main()
