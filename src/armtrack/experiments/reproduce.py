"""The paper's whole evaluation as one pipeline (docs/method.md §7): ``armtrack reproduce``.

What runs, and where:

* the rectangle benchmark (:mod:`armtrack.experiments.reproduce_rectangle`) at the default spacing and the **spacing study** (max
  Cartesian error of the three planners against the waypoint spacing) — plain function
  calls, submitted to the same process pool as the studies;
* the **Table 1 consistency check** — forward kinematics of the ideal joint trajectory
  displaced by the paper's own mean joint errors;
* the rectangle on both valid IK branches (:data:`armtrack.experiments.claims.IK_BRANCHES`)
  at every spacing, for the claims' alternatives;
* studies on the sweep engine (:mod:`armtrack.studies`), each stored in
  ``<studies_dir>/<name>/runs.sqlite`` so that a re-run resumes: ``sensitivity``
  (Table 2: every setting of every row, base = setting 2 of every row), ``friction_step``
  and ``load_change`` (six controllers at the shared gains, one run each, time series kept
  for the figures), and ``draws_<experiment>_<controller>``: each of the paper's four at
  its gains from ``tuned_gains.toml`` over :attr:`Settings.draws` seeded Monte Carlo draws
  (:data:`DRAW_MODEL`, seed :data:`DRAW_SEED`), the runs the counted verdicts use.

:func:`run` returns a :class:`Reproduction`: ``data`` is the JSON-ready dict that becomes
``results.json`` (every number of the report; schema in :data:`RESULTS_SCHEMA_DOC`),
``series`` the time series the figures draw, ``scenarios`` the resolved scenario of
every run a table or figure shows. The paper's claims are judged in
:mod:`armtrack.experiments.claims`.
"""

from __future__ import annotations

import copy
import dataclasses
import math
import threading
import tomllib
from concurrent.futures import Executor, ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from armtrack import __version__
from armtrack._json import json_ready
from armtrack._validate import check_workers
from armtrack.errors import InputError
from armtrack.experiments import claims as C
from armtrack.experiments import verdicts as V
from armtrack.experiments import published
from armtrack.experiments import results as R
from armtrack.experiments.reproduce_rectangle import rectangle_section, rectangle_task
from armtrack.sim.result import RunStatus

__all__ = [
    "Settings",
    "Reproduction",
    "CONTROLLERS",
    "COMPARED",
    "SPACINGS_CM",
    "STUDY_NAMES",
    "RESULTS_SCHEMA",
    "RESULTS_SCHEMA_DOC",
    "study_definitions",
    "make_executor",
    "run",
]

#: Every controller of the friction-step and load-change experiments (docs/method.md §7):
#: the paper's four, then two references.
CONTROLLERS = published.PAPER_CONTROLLERS + published.REFERENCE_CONTROLLERS
#: The four the paper compares (its AFNNC, RBF, NTS, MAC).
COMPARED = published.PAPER_CONTROLLERS
#: Waypoint spacings of the spacing study [cm].
SPACINGS_CM = (10.0, 5.0, 2.0, 1.0, 0.5, 0.2)
#: Study folders under ``studies/``.
#: The two experiments repeated over seeded draws.
DRAWN = ("friction_step", "load_change")
STUDY_NAMES = ("sensitivity", "friction_step", "load_change", "draws_sensitivity") + tuple(
    f"draws_{exp}_{c}" for exp in DRAWN for c in COMPARED)
#: Version of the results.json layout.
RESULTS_SCHEMA = R.SCHEMA
#: Monte Carlo seed of the draws: disjoint from the tuner's seeds (its ``meta.seed`` must
#: differ; :func:`run` refuses a file whose seed is this one).
DRAW_SEED = 1000
#: What each draw varies: the start offset (±50 %), the disturbance phase, the plant's
#: masses, friction and payload (±10 %), the interior reference waypoints (±0.05 rad).
DRAW_MODEL = {
    "initial_error": {"low": -0.5, "high": 0.5},
    "disturbance_phase": {"low": 0.0, "high": 2 * math.pi, "apply": "absolute"},
    "link_mass": {"low": -0.1, "high": 0.1},
    "coulomb_friction": {"low": -0.1, "high": 0.1},
    "viscous_friction": {"low": -0.1, "high": 0.1},
    "payload": {"low": -0.1, "high": 0.1},
    "reference_waypoints": {"low": -0.05, "high": 0.05, "apply": "absolute"},
}

#: Wall-time budget of a warm run on a quiet 2-core machine [s], by stage, each measured from
#: the start (the stages share one pool) and the total; timings.json records it beside the
#: measured times. Where a budget and the draws conflict, the draws are kept.
BUDGET_S = {
    "full": {"rectangle": 20.0, "sensitivity": 30.0, "friction step (shared gains)": 30.0,
             "load change (shared gains)": 30.0, "draws": 65.0, "total": 75.0},
    "quick": {"rectangle": 6.0, "sensitivity": 8.0, "friction step (shared gains)": 8.0,
              "load change (shared gains)": 8.0, "draws": 17.0, "total": 20.0},
}
#: The same with ``--arms``: the other arms' section on the same pool, and the total.
BUDGET_ARMS_S = {"full": {"other arms": 300.0, "total": 300.0}, "quick": {"other arms": 90.0, "total": 120.0}}


#: Table 2 rows in the report's order: (key, label, paper's setting labels).
SENSITIVITY_ROWS = (
    ("w_init", "Ŵ(0)", ("D: all 0", "E: all 10", "F: uniform [0, 10]")),
    ("gamma_w", "Γ_w", ("1e3 I", "5e3 I", "2e4 I")),
    ("gamma_c", "Γ_c = Γ_κ", ("200", "50", "10")),
    ("c_init", "c(0) with κ(0)", ("2b−8, κ = 2", "b−4, κ = 1", "0.5b−2, κ = 0.5")),
)

#: The layout of results.json, generated from the types of :mod:`armtrack.experiments.results`.
RESULTS_SCHEMA_DOC = R.schema_text()



# ----------------------------------------------------------------------------- settings
@dataclass(frozen=True)
class Settings:
    """Parameters of one reproduction; ``quick`` shortens every part (a coarser rectangle,
    fewer spacings, shorter runs).

    Parameters
    ----------
    quick : bool
    seed : int, seed of Table 2's random Ŵ(0) (setting F)
    draws : int, Monte Carlo draws of the friction-step and load-change comparisons
    tuned_gains : path of a tuned-gains file (default: the one shipped in the package)
    base_overrides : optional ``((dot path, value), ...)`` set on the friction-step and
        load-change scenarios (tests use it to make runs fail on purpose)
    arms : bool, add "Beyond the paper: other arms" (:mod:`armtrack.experiments.arms`)
    """

    quick: bool = False
    seed: int = 0
    draws: int = C.MIN_DRAWS
    tuned_gains: str | None = None
    base_overrides: tuple = ()
    arms: bool = False

    @property
    def spacings_cm(self) -> tuple[float, ...]:
        return (10.0, 5.0, 1.0) if self.quick else SPACINGS_CM

    @property
    def rectangle_spacing_cm(self) -> float:
        return 5.0

    @property
    def ik_grid_cm(self) -> float:
        return 0.5 if self.quick else 0.1

    @property
    def sensitivity_duration_s(self) -> float:
        return 6.0 if self.quick else 20.0

    @property
    def friction_duration_s(self) -> float:
        return 13.0 if self.quick else 20.0

    @property
    def load_events_s(self) -> tuple[float, float]:
        return (5.0, 9.0) if self.quick else (5.0, 17.0)

    @property
    def load_duration_s(self) -> float:
        return 11.0 if self.quick else 22.0

    @property
    def load_steady_window_s(self) -> tuple[float, float]:
        return (7.0, 9.0) if self.quick else (13.0, 17.0)


    def as_dict(self) -> dict:
        return {
            "quick": self.quick,
            "seed": self.seed,
            "spacings_cm": list(self.spacings_cm),
            "rectangle_spacing_cm": self.rectangle_spacing_cm,
            "ik_grid_cm": self.ik_grid_cm,
            "sensitivity_duration_s": self.sensitivity_duration_s,
            "friction_duration_s": self.friction_duration_s,
            "load_events_s": list(self.load_events_s),
            "load_duration_s": self.load_duration_s,
            "load_steady_window_s": list(self.load_steady_window_s),
            "draws": self.draws,
            "draw_seed": DRAW_SEED,
            "tuned_gains": self.tuned_gains or "package:tuned_gains.toml",
            "base_overrides": {k: v for k, v in self.base_overrides},
            "arms": self.arms,
        }


# ----------------------------------------------------------------------------- scenarios
def _shipped(name: str) -> dict:
    from armtrack.scenario import builtin_scenario_path

    return tomllib.loads(builtin_scenario_path(name).read_text(encoding="utf-8"))


def _override(d: dict, s: Settings) -> dict:
    for path, value in s.base_overrides:
        node = d
        *head, last = path.split(".")
        for part in head:
            node = node.setdefault(part, {})
        node[last] = value
    return d


def _friction_base(s: Settings) -> dict:
    d = _shipped("planar2_friction_step")
    d["name"] = "planar2 friction step" + (" (quick)" if s.quick else "")
    d["duration_s"] = s.friction_duration_s
    d["metrics"]["band_window_s"] = [C.FRICTION_BAND_FROM_S, s.friction_duration_s]
    d["metrics"]["steady_state_window_s"] = [C.FRICTION_BAND_FROM_S, s.friction_duration_s]
    return _override(d, s)


def _load_base(s: Settings) -> dict:
    d = _shipped("planar2_load_change")
    t5, t17 = s.load_events_s
    d["name"] = "planar2 load change" + (" (quick)" if s.quick else "")
    d["duration_s"] = s.load_duration_s
    d["events"] = [
        {"time_s": t5, "kind": "payload_mass_kg", "value": 3.0},
        {"time_s": t17, "kind": "payload_mass_kg", "value": 2.0},
    ]
    d["metrics"]["steady_state_window_s"] = list(s.load_steady_window_s)
    d["metrics"]["band_window_s"] = [1.0, s.load_duration_s]
    return _override(d, s)


def _sensitivity_base(s: Settings) -> dict:
    """docs/method.md §7: nominal plant, no events, AFNNC at setting 2 of every Table 2 row."""
    d = _shipped("planar2_load_change")
    d["name"] = "planar2 AFNNC sensitivity" + (" (quick)" if s.quick else "")
    d["duration_s"] = s.sensitivity_duration_s
    d["events"] = []
    d["plant"]["friction_coefficient"] = 1.0
    d["plant"]["payload_mass_kg"] = 2.0
    t2 = published.table2()
    d["controller"] = {
        "name": "afnnc",
        "w_init": t2["w_init"][1],
        "gamma_w": t2["gamma_w"][1],
        "gamma_c": t2["gamma_c"][1],
        "gamma_kappa": t2["gamma_c"][1],
        "c_init": t2["c_init"][1],
        "kappa_init": t2["kappa_init"][1],
        "seed": s.seed,
    }
    d["metrics"] = {"band_window_s": [C.SENSITIVITY_BAND_FROM_S, s.sensitivity_duration_s],
                    "convergence_threshold_rad": C.AXES["threshold_rad"][2]}
    return d


def sensitivity_points(s: Settings) -> list[tuple[str, int, dict]]:
    """(row, setting 1..3, AFNNC parameters) for every Table 2 setting; setting 2 of every
    row is the base, so 9 distinct runs cover the 12 cells."""
    t2 = published.table2()
    base = _sensitivity_base(s)["controller"]
    out = []
    for row, _, _ in SENSITIVITY_ROWS:
        for k in range(3):
            p = {key: base[key] for key in ("w_init", "gamma_w", "gamma_c", "gamma_kappa", "c_init", "kappa_init")}
            if row == "w_init":
                p["w_init"] = t2["w_init"][k]
            elif row == "gamma_w":
                p["gamma_w"] = t2["gamma_w"][k]
            elif row == "gamma_c":
                p["gamma_c"] = p["gamma_kappa"] = t2["gamma_c"][k]
            else:
                p["c_init"], p["kappa_init"] = t2["c_init"][k], t2["kappa_init"][k]
            out.append((row, k + 1, p))
    return out


def study_definitions(s: Settings, tuned=None) -> dict[str, dict]:
    """Every sweep, as sweep dicts (the sweep-file schema of :mod:`armtrack.studies`);
    ``tuned`` (:class:`armtrack.experiments.tuned.TunedGains`, default ``settings.tuned_gains``)
    gives the draws' gains."""
    from armtrack.experiments import tuned as tuned_mod

    if tuned is None:
        tuned = tuned_mod.load(s.tuned_gains, COMPARED)
    fric, load = _friction_base(s), _load_base(s)
    t5, t17 = s.load_events_s
    sens_pts = sensitivity_points(s)
    keys = ("w_init", "gamma_w", "gamma_c", "gamma_kappa", "c_init", "kappa_init")
    sens_grid: dict = {"mode": "zip"}
    for k in keys:
        sens_grid[f"controller.{k}"] = [p[k] for _, _, p in sens_pts]
    T = s.sensitivity_duration_s
    fw = [C.FRICTION_BAND_FROM_S, s.friction_duration_s]
    friction_metrics = {
        "primary": "band",
        "band": {"kind": "band", "window_s": fw},
        "band_p95": {"kind": "band_p95", "window_s": fw},
        "jump_10s": {"kind": "jump_error", "event_s": C.FRICTION_STEP_S},
    }
    for thr in C.RECOVERY_THRESHOLDS_RAD:
        friction_metrics[f"recovery_s@{C.tag(thr)}"] = {
            "kind": "recovery_time", "event_s": C.FRICTION_STEP_S, "threshold_rad": thr,
            "span_s": C.recovery_window_s(s.friction_duration_s), "joints": [1]}
    load_metrics = {
        "primary": "steady_state",
        "jump_5s": {"kind": "jump_error", "event_s": t5},
        "jump_17s": {"kind": "jump_error", "event_s": t17},
        "steady_state": {"kind": "steady_state", "window_s": list(s.load_steady_window_s)},
        "approx_response_5s": {"kind": "approx_response_time", "event_s": t5, "band_nm": 2.0},
        "approx_response_17s": {"kind": "approx_response_time", "event_s": t17, "band_nm": 2.0},
        "approx_error_max": {"kind": "approx_error_max", "window_s": [1.0, s.load_duration_s]},
        "approx_error_steady": {"kind": "approx_error_max", "window_s": list(s.load_steady_window_s)},
    }
    sens_metrics = {
        "primary": "band",
        "e1_mean_3s": {"kind": "mean_abs_error", "window_s": list(C.MEAN_WINDOW_J1_S), "joints": [1]},
        "e2_mean_5s": {"kind": "mean_abs_error", "window_s": list(C.MEAN_WINDOW_J2_S), "joints": [2]},
        "band": {"kind": "band", "window_s": [C.SENSITIVITY_BAND_FROM_S, T]},
        "band_p95": {"kind": "band_p95", "window_s": [C.SENSITIVITY_BAND_FROM_S, T]},
        "max_e_1_2s": {"kind": "max_abs_error", "window_s": list(C.GAMMA_C_WINDOW_S)},
        "saturated_0_05s": {"kind": "saturated_fraction", "window_s": [0.0, 0.5]},
    }
    for thr in C.CONVERGENCE_THRESHOLDS_RAD:
        sens_metrics[f"convergence_time_s@{C.tag(thr)}"] = {"kind": "convergence_time", "threshold_rad": thr}
    draws = {}
    for exp, base, metrics in (("friction_step", fric, friction_metrics), ("load_change", load, load_metrics)):
        for c in COMPARED:
            draws[f"draws_{exp}_{c}"] = {
                "name": f"draws_{exp}_{c}", "base": copy.deepcopy(base), "controllers": [c],
                "overrides": own_overrides(tuned.overrides[exp][c], c, base), "metrics": copy.deepcopy(metrics),
                "monte_carlo": {"samples": s.draws, "seed": DRAW_SEED, **copy.deepcopy(DRAW_MODEL)},
            }
    return {
        "sensitivity": {
            "name": "sensitivity",
            "base": _sensitivity_base(s),
            "controllers": ["afnnc"],
            "grid": sens_grid,
            "metrics": sens_metrics,
            "series": True,
        },
        # Table 2's settings over the same draws of the plant as the comparisons
        "draws_sensitivity": {
            "name": "draws_sensitivity",
            "base": _sensitivity_base(s),
            "controllers": ["afnnc"],
            "grid": copy.deepcopy(sens_grid),
            "metrics": copy.deepcopy(sens_metrics),
            "monte_carlo": {"samples": s.draws, "seed": DRAW_SEED, **copy.deepcopy(DRAW_MODEL)},
        },
        "friction_step": {"name": "friction_step", "base": fric, "controllers": list(CONTROLLERS),
                          "metrics": friction_metrics, "series": True},
        "load_change": {"name": "load_change", "base": load, "controllers": list(CONTROLLERS),
                        "metrics": load_metrics, "series": True},
        **draws,
    }


# ----------------------------------------------------------------------------- result
@dataclass(frozen=True)
class Reproduction:
    """What :func:`run` produced.

    Attributes
    ----------
    data : dict, :attr:`results` serialised: the document of ``results.json``
    series : dict ``{(study, controller or sensitivity key): SimResult}`` for the figures
    scenarios : dict ``{file stem: TOML text}`` of every run a table or figure shows
    rectangle_curves : dict, the default-spacing rectangle's curves (Fig. 4, Fig. 5) and its
        paper planners' trajectories (``"plans"``: ``{planner: Trajectory}``, the animation's)
    wall_s : dict, wall time per part [s] (goes to timings.json, never to results.json)
    results : :class:`armtrack.experiments.results.Results`, every number of the report,
        typed (None only for a reproduction put together by hand to draw its figures)
    """

    data: dict = field(repr=False)
    series: dict = field(repr=False)
    scenarios: dict = field(repr=False)
    rectangle_curves: dict = field(repr=False)
    wall_s: dict = field(default_factory=dict)
    results: R.Results | None = field(default=None, repr=False)


class _Tally:
    """One count over every unit of work (rectangle runs and study runs), for the progress
    callback, which gets ``(done, total, stage, fraction)``: the units done and in all,
    the stage that last advanced, and the share of the work done, each study's runs
    weighted by their cost (:attr:`armtrack.studies.Sweep.run_cost`: the quick mode's
    short sensitivity runs, the arms' longer ones) and a rectangle job as a mean run (it
    prints nothing: the command's :class:`armtrack.progress.Progress` does)."""

    def __init__(self, rect_jobs: int, sweeps: dict, callback: Callable[[int, int, str, float], None] | None):
        self.cost = {name: sw.run_cost for name, sw in sweeps.items()}
        n_runs = sum(len(sw) for sw in sweeps.values())
        runs_work = sum(self.cost[n] * len(sw) for n, sw in sweeps.items())
        self.rect_cost = runs_work / max(n_runs, 1)
        self.total = rect_jobs + n_runs
        self.work_total = rect_jobs * self.rect_cost + runs_work
        self.done, self.work, self._cb, self._lock = 0, 0.0, callback, threading.Lock()
        self._study_done: dict[str, int] = {}

    def _emit(self, stage: str):
        if self._cb:
            self._cb(self.done, self.total, stage, min(self.work / self.work_total, 1.0) if self.work_total else 1.0)

    def step(self, n: int = 1, stage: str = "rectangle"):
        with self._lock:
            self.done += n
            self.work += n * self.rect_cost
            self._emit(stage)

    def reset_study(self, name: str):
        with self._lock:
            n = self._study_done.pop(name, 0)
            self.done -= n
            self.work -= n * self.cost[name]

    def study(self, name: str):
        def cb(done, failed, total):
            with self._lock:
                prev = self._study_done.get(name, 0)
                self._study_done[name] = done
                self.done += done - prev
                self.work += (done - prev) * self.cost[name]
                self._emit("other arms" if name.startswith("arms_") else name.replace("_", " "))
        return cb


def make_executor(workers: int | None = None) -> ProcessPoolExecutor:
    """A local process pool of ``workers`` processes (default: cores, at most 4), the
    studies' one recipe (:func:`armtrack.studies.coordinator.process_pool`): where the
    platform can fork, every controller's loop is loaded once here and the workers inherit
    them (a spawned worker spends seconds importing numba and Pinocchio and loading the
    compiled kernels before its first run)."""
    from armtrack.studies.coordinator import default_workers, process_pool

    return process_pool(workers or default_workers(cap=4), fork=True, controllers=CONTROLLERS)


def run(
    studies_dir,
    settings: Settings = Settings(),
    *,
    workers: int | None = None,
    executor: Executor | None = None,
    progress: Callable[[int, int, str], None] | None = None,
    tuned=None,
) -> Reproduction:
    """Run the whole evaluation; studies are stored (and resumed) under ``studies_dir``.

    Parameters
    ----------
    studies_dir : path of the folder holding ``<name>/runs.sqlite`` for each study
    settings : Settings
    workers : int, optional, processes of the local pool (default: cores, at most 4)
    executor : concurrent.futures.Executor, optional, used instead of a local pool
    progress : callable ``(done, total, stage, fraction)``, optional, one bar over all the work
        (units done and in all, the stage that last advanced, the share of the work done
        with each run weighted by its cost; see ``_Tally``)
    tuned : armtrack.experiments.tuned.TunedGains, optional, gains already read (the
        report names its ``source``), in place of reading ``settings.tuned_gains``

    Returns
    -------
    Reproduction
    """
    import time

    from armtrack.studies import Sweep, load_results

    check_workers(workers)
    studies_dir = Path(studies_dir)
    tuned = _checked_inputs(settings, tuned)
    studies_dir.mkdir(parents=True, exist_ok=True)
    t_all = time.perf_counter()
    defs = study_definitions(settings, tuned)
    if settings.arms:
        from armtrack.experiments import arms

        defs.update(arms.study_definitions(settings, tuned))
    sweeps = {name: Sweep.from_dict(copy.deepcopy(d), base_dir=None) for name, d in defs.items()}
    rect_jobs = [(b, sp) for b in C.IK_BRANCHES for sp in settings.spacings_cm]
    bar = _Tally(len(rect_jobs), sweeps, progress)
    own = executor is None
    pool = make_executor(workers) if own else executor
    try:
        rect, wall = _run_all(settings, rect_jobs, sweeps, studies_dir, pool, workers, bar, t_all)
    finally:
        if own:
            pool.shutdown(wait=True, cancel_futures=True)
    wall["runs_total"] = time.perf_counter() - t_all
    wall["stages (finished at)"] = _stage_times(wall)
    results = {name: load_results(studies_dir / name) for name in sweeps}
    t0 = time.perf_counter()
    rep = _assemble(settings, defs, sweeps, results, rect, studies_dir, wall, tuned)
    wall["assemble_and_judge"] = time.perf_counter() - t0
    return rep


def _checked_inputs(settings: Settings, tuned=None):
    """The settings checked, and the tuned gains they name (or ``tuned``, read already)."""
    from armtrack.experiments import tuned as tuned_mod

    if not (isinstance(settings.draws, int) and settings.draws >= 1):
        raise InputError(f"draws: must be an integer >= 1, got {settings.draws!r}")
    if tuned is None:
        tuned = tuned_mod.load(settings.tuned_gains, COMPARED)
    if tuned.seed == DRAW_SEED:
        raise InputError(f"tuned gains: {tuned.source}: meta.seed = {tuned.seed} is the draws' seed; the draws must "
                         "be disjoint from the tuner's, so tune with another seed")
    return tuned


def _run_all(settings, rect_jobs, sweeps, studies_dir, pool, workers, bar, t_all) -> tuple[dict, dict]:
    """The rectangle jobs and every study on one pool: ``(rectangle results, wall times)``."""
    import time
    from concurrent.futures import ThreadPoolExecutor

    from armtrack.studies import run as run_sweep
    from armtrack.studies.store import run_owned

    wall: dict = {}
    # rectangle work first: it runs in the pool while the studies are fed to it
    rect_futs, rect_done = {}, []

    def _rect_done(_f):
        rect_done.append(time.perf_counter())
        bar.step()

    for branch, sp in rect_jobs:
        full = branch == "elbow-up" and sp == settings.rectangle_spacing_cm
        f = pool.submit(rectangle_task, sp, settings.ik_grid_cm, full, branch)
        f.add_done_callback(_rect_done)
        rect_futs[(branch, sp)] = f

    def one(name, sw):
        t0 = time.perf_counter()
        run_owned(lambda: run_sweep(sw, studies_dir / name, executor=pool, workers=workers or 2,
                                    progress=bar.study(name)), studies_dir / name, reset=lambda: bar.reset_study(name))
        return time.perf_counter() - t0, time.perf_counter() - t_all

    # every study feeds the one pool at once (one thread each waits on its own runs),
    # so no study's last runs leave the workers idle
    feeders = ThreadPoolExecutor(max_workers=len(sweeps), thread_name_prefix="study")
    try:
        futs = {name: feeders.submit(one, name, sw) for name, sw in sweeps.items()}
        for name, f in futs.items():
            wall[f"study:{name}"], wall[f"study:{name} (finished at)"] = f.result()
    finally:
        # on an error or Ctrl-C the caller cancels the pool's runs; the feeders then end
        feeders.shutdown(wait=False, cancel_futures=True)
    rect = {key: f.result() for key, f in rect_futs.items()}
    wall["rectangle (finished at)"] = max(rect_done) - t_all if rect_done else 0.0
    return rect, wall


def _stage_times(wall: dict) -> dict:
    """The budget's stages, each from the start to its last run (they share the pool)."""
    fin = {k[len("study:"):-len(" (finished at)")]: v for k, v in wall.items() if k.endswith("(finished at)")
           and k.startswith("study:")}
    return {
        "rectangle": wall.get("rectangle (finished at)"),
        "sensitivity": max(fin.get("sensitivity") or 0.0, fin.get("draws_sensitivity") or 0.0),
        "friction step (shared gains)": fin.get("friction_step"),
        "load change (shared gains)": fin.get("load_change"),
        "draws": max((v for k, v in fin.items() if k.startswith("draws_") and k != "draws_sensitivity"),
                     default=None),
        **({"other arms": max(v for k, v in fin.items() if k.startswith("arms_"))}
           if any(k.startswith("arms_") for k in fin) else {}),
    }


# ----------------------------------------------------------------------------- assembly
def load_series(study_dir: Path, run_id: str):
    from armtrack.sim.result import SimResult

    p = study_dir / "series" / f"{run_id}.npz"
    return SimResult.load(p) if p.is_file() else None


def resolved_toml(spec) -> str:
    from armtrack.scenario import parse_scenario, resolve

    return resolve(parse_scenario(spec.scenario_dict)).to_toml()


def specs_by_run_id(sweep) -> dict:
    return {spec.run_id: spec for spec in sweep.runs()}


def _grid_params(r) -> dict:
    return {k: v for k, v in r.params.items() if "." in k}


def _assemble(settings, defs, sweeps, results, rect, studies_dir, wall, tuned) -> Reproduction:
    """The typed results of one reproduction, its claims judged, and what the figures draw."""
    series: dict = {}
    scenarios: dict = {}
    # the other arms' runs are counted in their own section, apart from the paper's
    failures, limited = _failed_and_limited({k: v for k, v in results.items() if not k.startswith("arms_")})
    rectangle, curves = rectangle_section(settings, rect)
    sensitivity = _sensitivity_section(settings, sweeps, results, studies_dir, series, scenarios)
    shared = {name: _shared_section(name, defs, sweeps, results, studies_dir, series, scenarios)
              for name in ("friction_step", "load_change")}
    res = R.Results(
        schema=RESULTS_SCHEMA, armtrack_version=__version__, quick=settings.quick, seed=settings.seed,
        settings=R.ReproductionSettings(**json_ready(settings.as_dict())), paper=published.load(),
        failures=failures, limits_exceeded=limited, **rectangle, sensitivity=sensitivity, **shared,
        tuned=R.Tuned(source=tuned.source, placeholder=tuned.placeholder, seed=tuned.seed,
                      meta=json_ready(tuned.meta), gains=json_ready(tuned.overrides),
                      definition_check={k: R.DefinitionCheck(**v) for k, v in definition_check(defs, tuned).items()}),
        draws=_draws_section(settings, tuned, sweeps, results, scenarios))
    judged = V.judge(res)
    res = dataclasses.replace(res, claims=judged, count=V.count(judged))
    if settings.arms:
        from armtrack.experiments import arms

        res = dataclasses.replace(res, arms=arms.section(settings, tuned, sweeps, results, studies_dir, series,
                                                         scenarios, judged))
    return Reproduction(data=R.dump(res), series=series, scenarios=scenarios, rectangle_curves=curves, wall_s=wall,
                        results=res)


def _failed_and_limited(results) -> tuple[list, list]:
    failures, limited = [], []
    for name, res in results.items():
        for r in res:
            common = dict(study=name, controller=r.controller, params=json_ready(_grid_params(r)), status=r.status,
                          error=r.error or "")
            if r.status == RunStatus.LIMITS_EXCEEDED:
                limited.append(R.LimitedRun(draw=r.params.get("draw"), **common))
            if r.status in (RunStatus.DIVERGED, RunStatus.FAILED):
                failures.append(R.FailedRun(**common))
    failures.sort(key=lambda f: (f.study, f.controller, str(f.params)))
    # ties (a draw of several settings of one study) by their parameters: never the order runs were stored in
    limited.sort(key=lambda f: (f.study, f.controller, str(f.draw), _key(f.params)))
    return failures, limited


def draw_runs(recs) -> list:
    return [R.DrawRun(draw=r.params.get("draw"), status=r.status, error=r.error or "", metrics=json_ready(r.metrics))
            for r in sorted(recs, key=lambda r: r.params.get("draw", 0))]


def _sensitivity_section(settings, sweeps, results, studies_dir, series, scenarios) -> R.Sensitivity:
    """Table 2 on the nominal plant; its runs' series and scenarios go to ``series`` and
    ``scenarios``."""
    specs = specs_by_run_id(sweeps["sensitivity"])
    by_params = {_key(_controller_params(r)): r for r in results["sensitivity"]}
    labels = {row: lab for row, _, lab in SENSITIVITY_ROWS}
    rows: dict = {}
    for row, k, p in sensitivity_points(settings):
        r = by_params.get(_key(p))
        cell = dict(setting=k, label=labels[row][k - 1], params=json_ready(p))
        if r is None:
            rows.setdefault(row, []).append(R.SensitivityCell(status=RunStatus.FAILED.value, error="run missing from the store",
                                                              metrics={}, **cell))
            continue
        stem = f"sensitivity_{row}_{k}"
        if stem not in scenarios and r.run_id in specs:
            scenarios[stem] = resolved_toml(specs[r.run_id])
        s = load_series(studies_dir / "sensitivity", r.run_id)
        if s is not None:
            series[("sensitivity", row, k)] = s
        rows.setdefault(row, []).append(R.SensitivityCell(status=r.status, error=r.error or "",
                                                          metrics=json_ready(r.metrics), scenario=f"scenarios/{stem}.toml",
                                                          **cell))
    return R.Sensitivity(base=json_ready(defs_base_params(settings)), rows=rows,
                         base_note="setting 2 of every Table 2 row (docs/method.md §7), not the shipped "
                                   "scenarios' AFNNC gains (gamma_w = 1e5, W(0) = 0)")


def _shared_section(name, defs, sweeps, results, studies_dir, series, scenarios) -> R.SharedGainExperiment:
    """One experiment at the shared gains, every controller once."""
    sw, res = sweeps[name], results[name]
    specs = specs_by_run_id(sw)
    runs = {}
    for c in CONTROLLERS:
        r = next((x for x in res if x.controller == c), None)
        if r is None:
            runs[c] = R.SharedRun(status=RunStatus.FAILED.value, error="run missing from the store", metrics={})
            continue
        stem = f"{name}_{c}"
        scenarios[stem] = resolved_toml(specs[r.run_id])
        s = load_series(studies_dir / name, r.run_id)
        if s is not None:
            series[(name, c)] = s
        runs[c] = R.SharedRun(status=r.status, error=r.error or "", metrics=json_ready(r.metrics),
                              scenario=f"scenarios/{stem}.toml", csv=f"runs/{stem}.csv" if s is not None else None)
    base = defs[name]["base"]
    peaks = None
    if name == "friction_step":
        peaks = {c: _band_peaks(series[(name, c)], C.FRICTION_BAND_FROM_S) for c in CONTROLLERS if (name, c) in series}
    return R.SharedGainExperiment(
        runs=runs, primary=sw.primary, gains=json_ready(base["gains"]),
        afnnc=json_ready({k: v for k, v in base["controller"].items() if k != "name"}),
        control_dt_s=base["control_dt_s"], duration_s=base["duration_s"], events=json_ready(base["events"]),
        band_peaks=peaks)


def _draws_section(settings, tuned, sweeps, results, scenarios) -> R.Draws:
    """The drawn plants: the paper's four at their tuned gains, and Table 2's settings."""
    experiments, status = {}, {}
    for exp in DRAWN:
        runs, status[exp] = {}, {}
        for c in COMPARED:
            name = f"draws_{exp}_{c}"
            runs[c] = draw_runs(results[name])
            status[exp][c] = {k.value: sum(r.status == k for r in runs[c]) for k in RunStatus}
            specs = specs_by_run_id(sweeps[name])
            first = sorted(results[name], key=lambda r: r.params.get("draw", 0))[:1]
            if first and first[0].run_id in specs:
                scenarios[f"{exp}_{c}_tuned_draw0"] = resolved_toml(specs[first[0].run_id])
        experiments[exp] = R.DrawnExperiment(runs=runs)
    by_draw: dict = {}
    for r in results["draws_sensitivity"]:
        by_draw.setdefault(_key(_controller_params(r)), []).append(r)
    rows: dict = {}
    for row, _, p in sensitivity_points(settings):
        rows.setdefault(row, []).append(draw_runs(by_draw.get(_key(p), [])))
    return R.Draws(seed=DRAW_SEED, n=settings.draws, indices=[0, settings.draws], tuner_seed=tuned.seed,
                   model=DRAW_MODEL, status=status, **experiments, sensitivity=R.DrawnSensitivity(rows=rows))


def _controller_params(r) -> dict:
    """A sensitivity run's controller parameters (its ``controller.*`` grid values)."""
    return {k.split(".", 1)[1]: v for k, v in r.params.items() if k.startswith("controller.")}


def _band_peaks(res, t_from: float) -> dict:
    """Where a run's band after ``t_from`` comes from: each joint's max |e| and its time,
    the reference's joint-velocity reversals (sign changes of dq_ref) after ``t_from``,
    and how many separate excursions above half the band the error makes."""
    m = res.t >= t_from
    if not m.any():  # a run that stopped before the window
        return None
    t, e, v = res.t[m], np.abs(res.e[m]), res.dq_ref[m]
    k = np.argmax(e, axis=0)
    flips = np.flatnonzero(np.any(np.signbit(v[1:]) != np.signbit(v[:-1]), axis=1))
    above = np.any(e > 0.5 * e.max(axis=0), axis=1)
    # an excursion: a run of samples above half the band, apart from the next by > 0.1 s
    idx = np.flatnonzero(above)
    excursions = int(idx.size and 1 + np.sum(np.diff(t[idx]) > 0.1))
    return {"max_rad": [float(e[k[j], j]) for j in range(e.shape[1])], "at_s": [float(t[i]) for i in k],
            "reversals_s": [float(t[i + 1]) for i in flips], "excursions": excursions}


def own_overrides(overrides: dict, controller: str, base: dict) -> dict:
    """A controller's tuned overrides on a base whose ``[controller]`` is another one: its
    own parameters go to ``controller_params.<controller>`` (a ``controller.`` key would
    set the base controller's and be lost when the sweep switches controllers)."""
    if base.get("controller", {}).get("name") == controller:
        return dict(overrides)
    return {(f"controller_params.{controller}.{k.split('.', 1)[1]}" if k.startswith("controller.") else k): v
            for k, v in overrides.items()}


def definition_check(defs: dict, tuned) -> dict:
    """Per experiment, whether the tuned-gains file's objective was defined as this
    reproduction measures it: ``{metric, aggregate, file_sha256, ours_sha256, spec, match}``
    (``match`` None: the file records no hash)."""
    from armtrack.experiments.tuned import definition_sha256

    out = {}
    for exp in DRAWN:
        obj = (tuned.meta.get("objectives") or {}).get(exp) or {}
        want, metric, agg = obj.get("definition_sha256") or "", obj.get("metric", ""), obj.get("aggregate", "")
        spec = _objective_spec(defs, exp, metric)
        ours = definition_sha256(metric, spec or {}, agg)
        out[exp] = {"metric": metric, "aggregate": agg, "file_sha256": want, "ours_sha256": ours, "spec": spec,
                    "match": (want == ours) if want else None}
    return out


def _objective_spec(defs: dict, exp: str, metric: str) -> dict | None:
    """Our definition of a tuner's objective metric (a name of the metric vocabulary, or
    one of the study's named metrics), as the hash is taken of it."""
    named = defs[exp]["metrics"]
    alias = {"band_rad": "band", "steady_state_error_rad": "steady_state", "band_p95_rad": "band_p95"}
    key = alias.get(metric, metric)
    return named.get(key) if isinstance(named.get(key), dict) else None


def defs_base_params(settings: Settings) -> dict:
    """The sensitivity study's base AFNNC parameters (setting 2 of every Table 2 row)."""
    return _sensitivity_base(settings)["controller"]


def _key(p: dict) -> str:
    import json

    return json.dumps(p, sort_keys=True, default=str)
