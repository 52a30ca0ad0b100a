"""The tuner (issue "Each controller at its own best"): throughput, pruning, and what the
tuned gains give.

* Throughput: one small tune of the planar2 load change (every paper controller, a few
  trials of a few plants) on a local pool of 1 and of 2 workers, each in a fresh folder:
  trials/s, the 2-vs-1 ratio, the share of the tuning's wall time the workers were busy
  (the sum of the runs' wall times over wall time x workers; pool start-up excluded), and
  whether both studies are identical (they must be: batches of fixed k), and the
  coordinator's CPU time per trial (this process's, pool start-up included: the asks, tells
  and run-store writes that share the cores with the workers). The ratio is then taken
  apart into its factors (a run's time with two at once against one, the busy shares, the
  runs each needed), beside the machine's own ceiling: the same runs without the tuner, one
  at a time and two at once on a warm pool (``machine_ceiling``).
* Pruning: the same tune with pruning off. The bound is exact, so every trial ends the
  same and the best is the same; printed: the runs each needed.
* From finished tunes (``--friction DIR``, ``--load DIR``, ``--panda DIR``: folders of
  ``armtrack tune examples/tune_*.toml``): tuned against the base scenario's gains per
  controller, in-sample and held-out; whether the friction band reaches the paper's
  ±2e-6 rad at a tuned best with every constraint met; AFNNC's share of held-out plants
  with a payload >= 2.7 kg that end ``limits_exceeded`` at its robust-tuned and at its
  shipped gains; on the Panda, rbf's largest |F̂| against the largest |F| at its tuned
  best and at its shipped gains, and RMS(F − F̂) / RMS(F) after 1 s (does it learn?).

    python benchmarks/bench_tune.py --trials 8 --draws 4
    python benchmarks/bench_tune.py --trials 16 --draws 4 --repeat 3   # the 2-vs-1 ratio, median of 3 pairs
    python benchmarks/bench_tune.py --skip-throughput --friction tune-friction --load tune-load

The machine's load average is printed before and after: on a shared machine absolute
figures and even the ratios move with it.
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

HEAVY_KG = 2.7


def _load_tune(trials: int, draws: int) -> dict:
    from armtrack.scenario import builtin_scenario_path

    d = {"name": "bench", "base": str(builtin_scenario_path("planar2_load_change")),
         "controllers": ["afnnc", "rbf", "ntsm", "smc"], "draws": draws, "validation_draws": 4,
         "monte_carlo": {"seed": 1, "payload": {"low": 1.0, "high": 3.5, "apply": "absolute"},
                         "coulomb_friction": {"low": -0.5, "high": 0.5}},
         "objective": {"metric": "steady_state_error_rad", "aggregate": "mean"},
         "budget": {"trials": trials, "batch_size": 4}, "search": {}}
    box = {"gains.lam": {"low": 5.0, "high": 200.0, "log": True}, "gains.kd": {"low": 50.0, "high": 3000.0, "log": True}}
    for c in d["controllers"]:
        d["search"][c] = dict(box)
    return d


def _history(out: Path) -> dict:
    import optuna

    from armtrack.studies.tuning import study_storage

    storage = study_storage(out)
    return {s.study_name: [(t.state.name, t.params, t.value) for t in optuna.load_study(
        study_name=s.study_name, storage=storage).get_trials() if t.state.name in ("COMPLETE", "PRUNED")]
        for s in optuna.get_all_study_summaries(storage)}


def _one_tune(spec, out: Path, workers: int, prune: bool) -> tuple[dict, dict]:
    from armtrack.studies import tune

    cpu0 = time.process_time()  # this process is the coordinator; the workers are the pool's
    s = tune(spec, out, workers=workers, validate=False, prune=prune)
    s["stats"]["coordinator_cpu_ms_per_trial"] = 1e3 * (time.process_time() - cpu0) / s["stats"]["trials"]
    return s["stats"], _history(out)


def machine_ceiling(spec, n: int = 8) -> tuple[float, float]:
    """The same kind of runs without the tuner, on a warm pool of 2: ``n`` one at a time,
    then ``n`` two at a time; each run's own wall time, mean [s], ``(alone, two at once)``.
    Two workers can give at most 2 x alone / two-at-once trials/s against one: the rest of
    the gap to 2x is this machine's, not the coordinator's."""
    import math
    import statistics
    from concurrent.futures import wait

    from armtrack.studies.coordinator import process_pool
    from armtrack.studies.tuning import run_points

    c = spec.controllers[0]
    point = {k: math.sqrt(r.low * r.high) if r.log else 0.5 * (r.low + r.high) for k, r in spec.search[c].items()}
    sweep_json = json.dumps(spec.sweep.normalized())
    base = str(spec.sweep.base_dir) if spec.sweep.base_dir else None
    items = [(c, point, d % spec.draws, spec.sweep.spec_at(c, point, d % spec.draws).run_id) for d in range(n)]
    args = lambda item: (sweep_json, [item], spec.sweep.metrics["named"], base)  # noqa: E731
    pool = process_pool(2, controllers=(c,))
    try:
        wait([pool.submit(run_points, *args(it)) for it in items[:2]])  # each worker's model and sweep built
        alone = [pool.submit(run_points, *args(it)).result()[0]["wall_s"] for it in items]
        both = []
        for a in range(0, n, 2):
            both += [f.result()[0]["wall_s"] for f in [pool.submit(run_points, *args(it)) for it in items[a:a + 2]]]
    finally:
        pool.shutdown()
    return statistics.mean(alone), statistics.mean(both)


def throughput(trials: int, draws: int, repeat: int = 1) -> None:
    import statistics

    import optuna

    from armtrack.studies import TuneSpec

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    spec = TuneSpec.from_dict(_load_tune(trials, draws))
    rows, ratios = [], []
    with tempfile.TemporaryDirectory() as tmp:
        # 1 and 2 workers alternated, each pair in a row: a burst of load falls on one pair
        ceilings = []
        for i in range(repeat):
            pair = [(f"1 worker #{i + 1}", _one_tune(spec, Path(tmp) / f"w1_{i}", 1, True)),
                    (f"2 workers #{i + 1}", _one_tune(spec, Path(tmp) / f"w2_{i}", 2, True))]
            ratios.append(pair[1][1][0]["trials_per_s"] / pair[0][1][0]["trials_per_s"])
            rows += pair
            ceilings.append(machine_ceiling(spec))
        rows.append(("2 workers, no pruning", _one_tune(spec, Path(tmp) / "nop", 2, False)))
    print(f"tune of the load change, {len(spec.controllers)} controllers x {trials} trials x {draws} plants, batch 4:")
    for label, (st, _) in rows:
        print(f"  {label:<22} {st['trials_per_s']:.2f} trials/s, {st['runs']} runs, busy {100 * st['busy_share']:.0f} %, "
              f"wall {st['wall_s']:.1f} s, {1e3 * st['busy_s'] / st['runs']:.0f} ms/run, saved by pruning "
              f"{st['runs_saved_by_pruning']}, coordinator CPU {st['coordinator_cpu_ms_per_trial']:.0f} ms/trial")
    # trials/s = trials x busy x workers / (runs x time per run): the ratio, factor by factor
    print("  2-vs-1, factor by factor (2 x time per run x busy x runs, 1-worker over 2-worker):")
    for i in range(repeat):
        one, two = rows[2 * i][1][0], rows[2 * i + 1][1][0]
        slow = (two["busy_s"] / two["runs"]) / (one["busy_s"] / one["runs"])
        alone, both = ceilings[i]
        print(f"    pair {i + 1}: {ratios[i]:.2f}x = 2 / {slow:.3f} (a run's time) x {two['busy_share'] / one['busy_share']:.3f}"
              f" (busy) x {one['runs'] / two['runs']:.3f} (runs); the same runs without the tuner: "
              f"{1e3 * alone:.0f} ms alone, {1e3 * both:.0f} ms two at once, ceiling {2 * alone / both:.2f}x")
    histories = [h for _, (_, h) in rows]
    one, two, nop = rows[0][1], rows[1][1], rows[-1][1]
    print(f"  2-vs-1 workers: {', '.join(f'{r:.2f}x' for r in ratios)} (median {statistics.median(ratios):.2f}x);"
          f" studies identical for every run: {all(h == histories[0] for h in histories)};"
          f" with and without pruning: {two[1] == nop[1]}")
    print(f"  pruning: {two[0]['runs']} runs instead of {nop[0]['runs']} for the same best "
          f"({100 * (1 - two[0]['runs'] / nop[0]['runs']):.0f} % fewer)")


def _summary(out) -> dict:
    return json.loads((Path(out) / "tune_summary.json").read_text(encoding="utf-8"))


def tuned_vs_shipped(name: str, out) -> dict:
    s = _summary(out)
    g = lambda v: "-" if v is None else f"{v:.3g}"  # noqa: E731
    print(f"{name}: {s['objective']['aggregate']} of {s['objective']['metric']}, {s['budget']} trials x {s['draws']} plants, "
          f"{s['validation_draws']} held out")
    print(f"  {'controller':<10}{'tuned in':>10}{'held-out':>10}{'nominal':>10}{'shipped in':>11}{'held-out':>10}"
          f"{'nominal':>10}  held-out statuses (tuned | shipped)  edge")
    for c, e in s["controllers"].items():
        b, sh = e.get("best") or {}, e.get("shipped") or {}
        print(f"  {c:<10}{g(b.get('in_sample')):>10}{g(b.get('held_out')):>10}{g(b.get('nominal')):>10}"
              f"{g((sh.get('in_sample') or {}).get('value')):>11}{g((sh.get('held_out') or {}).get('value')):>10}"
              f"{g((sh.get('nominal') or {}).get('value')):>10}  {b.get('held_out_statuses')} | "
              f"{(sh.get('held_out') or {}).get('statuses')}  {','.join(b.get('on_edge') or []) or '-'}")
    return s


def friction(out) -> None:
    s = tuned_vs_shipped("friction step", out)
    for c, e in s["controllers"].items():
        b = e.get("best") or {}
        if b.get("nominal") is not None:
            ok = b.get("nominal_status") == "ok"
            print(f"  {c}: nominal band at the tuned best {b['nominal']:.3g} rad ({'constraints met' if ok else b['nominal_status']})"
                  f" -> paper's ±2e-6 {'reached' if b['nominal'] <= 2e-6 and ok else 'not reached'}")


def load(out) -> None:
    s = tuned_vs_shipped("load change (robust)", out)
    e = s["controllers"].get("afnnc")
    if not e:
        return
    for label, runs in (("robust-tuned", e.get("held_out_runs") or []), ("shipped", (e.get("shipped_runs") or {}).get("held_out") or [])):
        heavy = [r for r in runs if (r.get("payload_kg") or 0) >= HEAVY_KG]
        bad = sum(1 for r in heavy if r["status"] == "limits_exceeded")
        print(f"  afnnc at {label} gains: {bad} of {len(heavy)} held-out plants with payload >= {HEAVY_KG} kg end limits_exceeded"
              + (f" ({100 * bad / len(heavy):.0f} %)" if heavy else ""))


def panda(out) -> None:
    import numpy as np

    from armtrack.scenario import load_scenario

    tuned_vs_shipped("panda", out)
    for label, path in (("tuned", Path(out) / "best_rbf.toml"), ("shipped", Path(out) / "validation" / "shipped_rbf.toml")):
        if not path.is_file():
            continue
        res = load_scenario(path).run(raise_on_failure=False)
        keep = res.t >= 1.0  # after the start-up transient
        F, Fh = res.f_true[keep], res.f_hat[keep]
        rms = lambda x: float(np.sqrt(np.nanmean(x * x)))  # noqa: E731
        print(f"  rbf at {label} gains ({res.status.value}): RMS |F - F̂| / RMS |F| = {rms(F - Fh) / rms(F):.3f} "
              f"(1 = F̂ explains nothing of F), max |F̂| = {np.nanmax(np.abs(Fh)):.3g} N·m, max |F| = "
              f"{np.nanmax(np.abs(F)):.3g} N·m")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--trials", type=int, default=8)
    ap.add_argument("--draws", type=int, default=4)
    ap.add_argument("--repeat", type=int, default=1, help="pairs of 1- and 2-worker tunes, alternated")
    ap.add_argument("--skip-throughput", action="store_true")
    ap.add_argument("--friction", metavar="DIR")
    ap.add_argument("--load", metavar="DIR")
    ap.add_argument("--panda", metavar="DIR")
    a = ap.parse_args()
    print(f"load average before: {os.getloadavg()}")
    t0 = time.perf_counter()
    if not a.skip_throughput:
        throughput(a.trials, a.draws, a.repeat)
    if a.friction:
        friction(a.friction)
    if a.load:
        load(a.load)
    if a.panda:
        panda(a.panda)
    print(f"load average after: {os.getloadavg()} ({time.perf_counter() - t0:.0f} s)")


if __name__ == "__main__":
    main()
