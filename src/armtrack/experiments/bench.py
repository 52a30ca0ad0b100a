"""Speed of the closed loop: ``armtrack bench`` and ``benchmarks/bench_sim.py``.

Everything is measured in the same run, so that the ratios hold on a loaded machine:

* the docs/method.md §7 load-change scenario (22 s at 1 kHz, RK4, one substep) with
  afnnc on planar2 through the generic compiled engine;
* the same run through a loop fused by hand from planar2's closed-form M, C, G
  (:mod:`armtrack.experiments.fused_planar2`), which must reproduce the engine's error
  trajectory to 1e-9 rad; the engine's time is given as a ratio to it;
* the 6-DoF puma560 scenario through the same engine, per step;
* the plain per-step loop on Pinocchio (``engine="reference"``, numpy and one Pinocchio
  call per dynamics term) as the baseline, and the engine's speed-up over it.

Times are the best of ``repeat`` runs after a warm-up that compiles (or loads numba's
cache), as wall-clock time and as this process's CPU time (which a machine shared with
other work inflates less).
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass

import numpy as np

from armtrack.errors import InputError
from armtrack.scenario import builtin_scenario_path, load_scenario, resolve

__all__ = ["BenchReport", "run_bench", "format_bench"]


@dataclass(frozen=True)
class Timing:
    label: str
    steps: int
    wall_s: float
    cpu_s: float

    @property
    def us_per_step(self) -> float:
        return 1e6 * self.cpu_s / self.steps

    @property
    def wall_us_per_step(self) -> float:
        return 1e6 * self.wall_s / self.steps


@dataclass(frozen=True)
class BenchReport:
    engine_planar2: Timing
    fused_planar2: Timing
    engine_puma560: Timing
    baseline_planar2: Timing
    max_error_difference_rad: float
    load: tuple[float, float, float]

    @property
    def fused_ratio(self) -> float:
        return self.engine_planar2.us_per_step / self.fused_planar2.us_per_step

    @property
    def speedup(self) -> float:
        return self.baseline_planar2.us_per_step / self.engine_planar2.us_per_step


def _with_duration(scenario, duration_s: float):
    """The scenario cut to ``duration_s`` (events after the cut dropped, the metric windows
    the defaults of the shorter run: timing needs no metric)."""
    m = scenario.model
    events = [e for e in m.events if e.time_s <= duration_s]
    metrics = type(m.metrics)()
    return resolve(m.model_copy(update={"duration_s": duration_s, "events": events, "metrics": metrics}),
                   base_dir=scenario.base_dir)


def _time(label, fn, steps, repeat) -> Timing:
    wall = cpu = float("inf")
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        fn()
        wall, cpu = min(wall, time.perf_counter() - t0), min(cpu, time.process_time() - c0)
    return Timing(label, steps, wall, cpu)


def run_bench(*, quick: bool = False, repeat: int = 3) -> BenchReport:
    from armtrack.experiments.fused_planar2 import run_fused_planar2

    if isinstance(repeat, bool) or not isinstance(repeat, int) or repeat < 1:
        raise InputError(f"--repeat: must be an integer >= 1, got {repeat!r}")
    repeat = 1 if quick else repeat
    p2 = load_scenario(builtin_scenario_path("planar2_load_change")).with_controller("afnnc")
    pu = load_scenario(builtin_scenario_path("puma560_tracking")).with_controller("afnnc")
    # warm-up: compile or load the cache, and check the fused loop against the engine
    res = p2.run()
    fused = run_fused_planar2(p2)
    diff = float(np.abs((res.q - res.q_ref) - (fused["q"] - fused["q_ref"])).max())
    pu.run()
    steps_p2, steps_pu = p2.options.n_steps + 1, pu.options.n_steps + 1
    # interleave the three so that a change of load affects them alike
    best = {}
    for _ in range(repeat):
        for label, fn, steps in (("engine planar2", p2.run, steps_p2),
                                 ("fused planar2", lambda: run_fused_planar2(p2), steps_p2),
                                 ("engine puma560", pu.run, steps_pu)):
            t = _time(label, fn, steps, 1)
            old = best.get(label)
            best[label] = t if old is None else Timing(label, steps, min(old.wall_s, t.wall_s), min(old.cpu_s, t.cpu_s))
    base_sc = _with_duration(p2, 1.0 if quick else 4.0)
    base = _time("baseline planar2", lambda: base_sc.run(engine="reference"), base_sc.options.n_steps + 1, 1)
    return BenchReport(best["engine planar2"], best["fused planar2"], best["engine puma560"], base, diff,
                       tuple(os.getloadavg()))


def format_bench(r: BenchReport) -> str:
    def row(t: Timing, note: str = "") -> str:
        return (f"{t.label:<18} {t.steps:>7} {1e3 * t.cpu_s:10.1f} {t.us_per_step:9.2f} "
                f"{1e3 * t.wall_s:10.1f} {t.wall_us_per_step:10.2f}  {note}")

    lines = [
        f"closed loop, afnnc, 1 kHz, RK4 x1 (planar2: load change 22 s; puma560: tracking 22 s); "
        f"load average {r.load[0]:.2f} {r.load[1]:.2f} {r.load[2]:.2f} on {os.cpu_count()} cores",
        f"{'':<18} {'steps':>7} {'cpu [ms]':>10} {'us/step':>9} {'wall [ms]':>10} {'wall us/st':>10}",
        row(r.engine_planar2, f"{r.fused_ratio:.2f}x the fused loop"),
        row(r.fused_planar2, f"closed-form planar2 fused by hand; |e_engine - e_fused| <= {r.max_error_difference_rad:.1e} rad"),
        row(r.engine_puma560, "6-DoF, the same engine"),
        row(r.baseline_planar2, f"plain per-step loop on Pinocchio: engine speed-up {r.speedup:.0f}x"),
        "us/step: CPU time of this process per control step (best of the repeats); ratios from CPU times",
    ]
    return "\n".join(lines)
