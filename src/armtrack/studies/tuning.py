"""Robust gain tuning on the study engine: each controller at its own best.

The coordinating process owns one Optuna study per controller (ask/tell), stored in
``DIR/tune.journal`` (Optuna's journal file storage), and is a work of the one coordinator
(:mod:`armtrack.studies.coordinator`: ask a batch, its draws run, tell); the workers only
run scenarios, exactly as a sweep's do, and every run is committed to ``DIR/runs.sqlite`` (a run store of kind
``tune``, each run with the trial that made it), so ``armtrack sweep-report DIR`` works.

Python API::

    from armtrack.studies import TuneSpec, tune
    summary = tune(TuneSpec.from_toml("examples/tune_friction_step.toml"), "tune-out", workers=2)

Tune file (TOML)
----------------
``base = "scenario.toml"`` or ``sweep = "sweep.toml"``
    The base scenario, or a sweep file whose base, ``[monte_carlo]`` block, controllers
    and ``[metrics]`` are taken (the tune file's own keys win). Paths are relative to the
    tune file.
``controllers = [...]``, ``[overrides]``, ``[metrics]``
    As in a sweep file (:mod:`armtrack.studies`).
``[monte_carlo]``
    The plant draws, as in a sweep file but without ``samples``: ``draws`` (default 16)
    plants per trial (draws 0…draws−1 of the block's seed), ``validation_draws`` (default
    64) held-out plants of ``validation_seed`` (default the block's seed + 1, never the
    same). Without the block every trial runs the nominal plant once.
``[objective]``
    ``metric`` (a name of the one metric vocabulary, e.g. ``band_rad``, or a named
    metric of ``[metrics]``; lower is better) and ``aggregate`` over a trial's draws:
    ``mean``, ``p95`` (numpy's linear 95th percentile) or ``worst``.
``[constraints]``
    ``status_ok = true`` (default: every draw ends ``ok``, no limit exceeded) and caps,
    one per metric name: ``chattering_nm_per_s = 5e4`` (every draw at most that). A draw
    without a value of the objective breaks the constraints too.
``[budget]``
    ``trials`` per controller (default 40; ``--trials`` overrides; the same for every
    controller) counted as complete + pruned trials; ``batch_size`` k trials asked
    together (default 2 × workers). Give k to get the same study for any worker count.
    ``start_at_base = true`` (default): the base scenario's values are a study's first
    trial, where they lie in its box (so a best is never worse than them).
``[sampler]``
    ``name = "tpe"`` (default; an infeasible trial is pruned, which TPE ranks below every
    complete one) or ``"cmaes"`` (CMA-ES has no constraints: an infeasible trial is told
    to it as complete with the value ``penalty``, which the file must give; its state is
    rebuilt from the stored trials at each batch, never unpickled:
    :class:`armtrack.studies.cma.RebuiltCmaEs`).
``seed``
    The samplers' seed (default 0).
``[search.<controller>]``
    One table per controller: dot-path scenario keys with ``{ low, high, log = false }``:
    ``"gains.kd"``, ``"controller.gamma_w"``, rbf's ``"controller.width"``. A controller
    is tuned only over the shared gains its law reads (:func:`armtrack.control.gains_used`).

Determinism, pruning, resuming
------------------------------
Each study asks k trials at once (with a sampler seeded by the tune's hash, which covers
``seed`` and everything else but the budget, the controller and the number of finished
trials: two tunes differing only in their plants or objective propose different points), runs their draws and tells them in trial order, so a
study is the same for any worker count and across resumes. A trial is pruned only on an
exact bound, decided on its draws in index order: for ``mean`` (the metrics are
non-negative) the sum of the first draws over all draws already exceeds the best value
known when its batch was asked; for ``worst`` the largest draw does; never for ``p95``;
or a draw breaks a constraint. Re-running the command resumes: trials left running by a
killed coordinator are marked failed (keeping no outcome; the reason names the trial
that runs them again) and their parameters re-queued, the runs they stored then name that
trial, the budget counts complete + pruned trials, and a draw already in ``runs.sqlite``
is reused by its run id. ``tune_summary.json`` says what each count is (its ``legend``).
A lost worker never becomes a result: its run is sent again under the coordinator's rule
(:class:`armtrack.studies.coordinator.LossRule`: a run that kills its worker three times while
others finish is stored ``failed``, which makes its trial infeasible), and when the
machines are gone (the pool broke, the Dask scheduler was lost, no Dask worker for
``worker_timeout_s``) the coordinator stops with
:class:`~armtrack.errors.InfrastructureError`; the same command resumes.

Outputs
-------
``DIR/tune.journal``: one Optuna study per controller, in Optuna's journal file storage
(one JSON operation per line, appended and synced; read it with :func:`study_storage`,
``optuna.storages.JournalStorage(optuna.storages.journal.JournalFileBackend(path))`` or
``optuna-dashboard DIR/tune.journal``). Each study's user attribute ``format_version`` is
:data:`TUNE_FORMAT`; a store of another version (a ``tune.sqlite`` of armtrack before
version 3 among them) is refused, naming it. A finished trial holds its draws'
values as intermediate values (step = draw index; inf: the draw gave no value) up to
the draw that decided it, and the user attributes ``run_ids`` (those draws' runs),
``outcome`` (``complete``, ``pruned`` or ``infeasible``), ``reason`` (why it was cut)
and ``threshold`` (the best value known when it was asked).
``DIR/runs.sqlite``, ``DIR/tune_summary.json``;
``DIR/best_<c>.toml`` (a scenario: ``armtrack simulate`` re-runs the best gains on the
nominal plant, giving ``nominal`` of the summary); ``DIR/best_<c>_validation.toml`` (a
sweep of the held-out plants; its aggregate is ``held_out``); the evaluation sweeps in
``DIR/validation/``. Figures: :func:`armtrack.report.tuning.write_figures`.
"""

from __future__ import annotations

import hashlib
import json
import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from armtrack._json import json_ready
from armtrack._validate import check_workers
from armtrack.errors import InputError
from armtrack.sim.result import RunStatus
from armtrack.studies.coordinator import Coordinator, Task, machines, worker_sweep
from armtrack.studies.execute import run_one
from armtrack.studies.store import FolderLock, RunStore, StoreBusyError, StoreError
from armtrack.studies.sweep import SCHEMA_VERSION
from armtrack.studies.tunefile import TuneSpec

__all__ = ["tune", "run_points", "aggregate", "study_storage", "TuneBusyError", "STUDY_FILE", "TUNE_FORMAT", "LEGEND"]

#: The studies' file in a tune folder (Optuna's journal file storage).
STUDY_FILE = "tune.journal"
#: The studies' file of tune stores before version 3 (Optuna's RDB storage on SQLite).
_OLD_STUDY_DB = "tune.sqlite"
_LOCK = ".tune.lock"
#: Version of what the studies' file holds (each study's ``format_version``; none: version 1).
TUNE_FORMAT = 3
#: Why each version's tune stores cannot be resumed by the next (quoted when one is refused).
TUNE_FORMAT_CHANGES = {
    2: "since version 2 CMA-ES's state is rebuilt from the stored trials, not from the pickles of it that Optuna's "
       "sampler stored, which armtrack never unpickles",
    3: f"since version 3 the studies are in Optuna's journal file {STUDY_FILE}, not in {_OLD_STUDY_DB}",
}

#: What each count and value of a controller in ``tune_summary.json`` (its ``legend``) and
#: in the command's table is.
LEGEND = {
    "trials.complete": "trials that ran every draw within the constraints (count in the budget)",
    "trials.pruned": "trials cut by the exact bound: already worse than the best when their batch was asked "
                     "(count in the budget)",
    "trials.infeasible": "trials with a draw that broke a constraint or gave no value (count in the budget)",
    "trials.failed": "trials cut short by a stopped coordinator; each was run again as a new trial (not counted)",
    "shipped": "the base scenario's own gains, evaluated as the best is: on the held-out plants (held_out), the "
               "tuning plants (in_sample) and the nominal plant (nominal)",
}


class TuneBusyError(StoreBusyError):
    """Another tune coordinator is writing to this folder."""


def aggregate(values, how: str) -> float:
    """``mean``, ``p95`` (numpy's linear percentile) or ``worst`` of ``values`` (None: +inf)."""
    v = np.array([math.inf if x is None else float(x) for x in values], dtype=float)
    if how == "mean":
        return float(v.mean())
    if how == "worst":
        return float(v.max())
    with np.errstate(invalid="ignore"):
        p = float(np.percentile(v, 95))
    return math.inf if math.isnan(p) else p


# ------------------------------------------------------------------------------ worker
def run_points(sweep_json: str, items: list, metric_entries: dict, base_dir: str | None) -> list[dict]:
    """Run ``items`` = ``[(controller, point, draw index, run id)]`` of the plants sweep
    ``sweep_json`` (its normalized JSON; rebuilt once per worker process)."""
    sweep = worker_sweep(sweep_json, base_dir)
    out = []
    for c, point, di, run_id in items:
        spec = sweep.spec_at(c, point, di)
        if spec.run_id != run_id:
            out.append({"run_id": run_id, "controller": c, "params": {"draw": di, **point}, "metrics": {},
                        "status": RunStatus.FAILED.value, "wall_s": 0.0,
                        "error": f"the worker rebuilt run {spec.run_id}, not {run_id}: the tune did not survive its "
                                 "round trip"})
            continue
        out.append(run_one(spec, metric_entries, base_dir, None))
    return out


# ------------------------------------------------------------------------------ coordinator
@dataclass(eq=False)
class _Trial:
    trial: object
    params: dict
    run_ids: list
    values: list
    statuses: list
    errors: list
    prefix: int = 0
    decided: str | None = None  # "complete" | "pruned" | "infeasible"
    step: int = -1
    reason: str = ""
    value: float | None = None
    runs_done: int = 0
    threshold: float = math.inf
    run_params: list = field(default_factory=list)  # each draw's record params (a lost run's names them)
    in_flight: int = 0  # draws sent and not back


@dataclass(eq=False)
class _Ctl:
    name: str
    study: object
    dists: dict
    k: int = 1
    batch: list = field(default_factory=list)
    told: int = 0
    finished: int = 0
    done: bool = False
    queue: list = field(default_factory=list)
    storage: object = None


def _seed(spec: TuneSpec, controller: str, finished: int) -> int:
    """The sampler's seed of a batch: of the study's identity (the tune's hash, which
    covers its ``seed``, plants, objective and boxes), the controller and the finished
    trials. Two tunes that share a ``seed`` but differ in anything else (e.g. the
    experiment) must not propose the same points."""
    return int(hashlib.sha256(f"{spec.hash}/{controller}/{finished}".encode()).hexdigest()[:8], 16)


def _lock(out: Path, wait: bool = False) -> FolderLock:
    """The tune's own writer lock on ``out/.tune.lock`` (beside the run store's)."""
    return FolderLock(out, _LOCK, wait=wait, study="tune", busy=TuneBusyError)


def _fail_cut_trials(study, storage, asking) -> int:
    """Mark FAIL the trials a stopped coordinator left running, and queue each again with
    its parameters (and the pruning threshold of the batch it was first asked in), unless
    its batch was cut while being sampled: that batch is sampled again whole, from the
    same history and seed, as it was. Returns how many were cut short.

    Optuna's heartbeat does not cover ask/tell, so a killed coordinator leaves RUNNING
    trials, some already tagged with an ``outcome`` (the tag comes just before the tell).
    Each step below is safe to repeat if this is killed in turn: the copy is queued first
    (``retry_of`` names the trial it runs again, and no trial is queued twice), then the
    trial loses the tags of a result it never got, then it is marked FAIL."""
    from optuna.trial import TrialState

    trials = study.get_trials(deepcopy=False)
    queued = {t.user_attrs.get("retry_of"): t.number for t in trials if "retry_of" in t.user_attrs}
    cut = [t for t in trials if t.state == TrialState.RUNNING]
    study_id = storage.get_study_id_from_name(study.study_name)
    for t in cut:
        again = queued.get(t.number)
        if again is None and not (asking and asking["sampled"] and t.number >= asking["first"]):
            study.enqueue_trial(t.params, user_attrs={"threshold": t.user_attrs.get("threshold"),
                                                      "retry_of": t.number})
            again = study.get_trials(deepcopy=False)[-1].number
        # (a running trial's attributes are set through the storage, by the trial's id there)
        trial_id = storage.get_trial_id_from_study_id_trial_number(study_id, t.number)
        for key in ("outcome", "run_ids"):
            if key in t.user_attrs:
                storage.set_trial_user_attr(trial_id, key, None)
        storage.set_trial_user_attr(trial_id, "reason", "cut short when its coordinator stopped; " + (
            f"run again as trial {again}" if again is not None else "its batch is sampled again"))
        study.tell(t.number, state=TrialState.FAIL, skip_if_finished=True)
    return len(cut)


def _successors(study) -> dict:
    """``{FAIL trial: the trial that runs it again}`` (followed to the last of a chain of
    cuts), to name in ``runs.sqlite`` the trial whose result a stored run now is."""
    nxt = {t.user_attrs["retry_of"]: t.number for t in study.get_trials(deepcopy=False) if "retry_of" in t.user_attrs}
    out = {}
    for n in nxt:
        m = n
        while m in nxt:
            m = nxt[m]
        out[n] = m
    return out


def _sampler(spec: TuneSpec, c: str, finished: int):
    import optuna

    s = _seed(spec, c, finished)
    if spec.sampler == "cmaes":  # not Optuna's CmaEsSampler: it unpickles its state from the storage
        from armtrack.studies.cma import RebuiltCmaEs

        return RebuiltCmaEs(spec.search[c], seed=s)
    return optuna.samplers.TPESampler(seed=s)


def _format_refusal(path: Path, found) -> StoreError:
    if isinstance(found, int) and not isinstance(found, bool) and found < TUNE_FORMAT:
        why = "; ".join(TUNE_FORMAT_CHANGES[v] for v in sorted(TUNE_FORMAT_CHANGES) if found < v <= TUNE_FORMAT)
    else:
        why = "written by another armtrack"
    return StoreError(f"{path}: tune store format version {found!r}, this armtrack reads version {TUNE_FORMAT} ({why}); "
                      "use another --out folder")


def study_storage(out):
    """Optuna's journal file storage on ``out/tune.journal`` (created if missing): the
    studies of the tune in folder ``out``, one per controller, for ``optuna.load_study``.

    A JSON file of operations, appended and synced one by one and replayed in memory, so
    the coordinator's asks and tells cost a fraction of what Optuna's SQLite storage does
    (``benchmarks/bench_tune.py``); nothing in it is unpickled (the file backend keeps no
    snapshot)."""
    import optuna
    from optuna.storages.journal import JournalFileBackend

    return optuna.storages.JournalStorage(JournalFileBackend(str((Path(out) / STUDY_FILE).resolve())))


def _writer_storage(out: Path):
    """:func:`study_storage` for the coordinator holding the folder's lock. Optuna's file
    lock (a symlink beside the journal) is only ever taken by a writer, and this is the one
    writer: a lock left by a killed coordinator is removed, not waited out."""
    Path(out, STUDY_FILE + ".lock").unlink(missing_ok=True)
    try:
        return study_storage(out)
    except (ValueError, KeyError, TypeError) as exc:  # a line that is not one of Optuna's operations
        raise StoreError(f"{Path(out) / STUDY_FILE}: not a readable Optuna journal ({exc}); use another --out folder") from exc


def _refuse_old_store(out: Path) -> None:
    """Refuse a folder whose studies are in a store of version < 3 (``tune.sqlite``),
    naming its version (read with sqlite3, read-only: nothing is added to it)."""
    import sqlite3

    old = out / _OLD_STUDY_DB
    if not old.exists():
        return
    found = 1
    try:
        with sqlite3.connect(f"{old.resolve().as_uri()}?mode=ro", uri=True) as db:
            row = db.execute("SELECT value_json FROM study_user_attributes WHERE key = 'format_version'").fetchone()
        db.close()
        if row is not None:
            found = json.loads(row[0])
    except (sqlite3.Error, ValueError):
        found = "unreadable"
    raise _format_refusal(old, found)


def _finished(study) -> list:
    from optuna.trial import TrialState

    return [t for t in study.get_trials(deepcopy=False) if t.state in (TrialState.COMPLETE, TrialState.PRUNED)]


def _feasible(t) -> bool:
    return t.user_attrs.get("outcome") != "infeasible"


def _best(study):
    """The best feasible complete trial, or None."""
    from optuna.trial import TrialState

    best = None
    for t in study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)):
        if _feasible(t) and t.value is not None and (best is None or t.value < best.value):
            best = t
    return best


def _open_folder(spec: TuneSpec, out, wait: bool):
    """The tune folder, its lock and its run store (tied to the robot files its runs read;
    one writer, ``DIR/.lock``), created where missing."""
    from armtrack.studies.sweep import file_digests

    out = Path(out)
    if out.exists() and not out.is_dir():
        raise StoreError(f"--out {out}: exists and is not a folder")
    out.mkdir(parents=True, exist_ok=True)
    lock = _lock(out, wait)
    try:
        _refuse_old_store(out)
        store = RunStore(out, spec.hash, sweep=spec.sweep.normalized(), schema_version=SCHEMA_VERSION,
                         base_dir=spec.sweep.base_dir, files=file_digests(spec.sweep.files), wait=wait,
                         study="tune")
        if "kind" not in store.meta:
            store.conn.execute("INSERT OR IGNORE INTO meta VALUES ('kind', 'tune'), ('tune', ?)",
                               (json.dumps(spec.data, sort_keys=True),))
    except BaseException:
        lock.close()
        raise
    return out, lock, store


def _notice_resume(notice, ctls, budget: int, store, resumed: dict) -> None:
    """Tell ``notice`` what a resumed tune finds (nothing for a fresh folder)."""
    stored = sum(min(budget, len(_finished(ctl.study))) for ctl in ctls)
    n_runs = store.count()[0]
    if stored or n_runs or any(resumed.values()):
        notice("resume", {"stored": stored, "total": budget * len(ctls), "to_do": budget * len(ctls) - stored,
                          "cut_short": sum(resumed.values()), "runs": n_runs})


def tune(spec: TuneSpec, out, executor=None, *, workers: int | None = None, trials: int | None = None,
         progress: Callable[[int, int, str], None] | None = None, validate: bool = True, prune: bool = True,
         worker_timeout_s: float = 60.0, resume: str | None = None, wait: bool = False,
         notice: Callable[[str, dict], None] | None = None) -> dict:
    """Tune every controller of ``spec`` into folder ``out``; resumable.

    Parameters
    ----------
    spec : TuneSpec; out : path of the output folder (see the module docstring)
    executor : concurrent.futures.Executor or dask Client, optional
        Default: a local process pool of ``workers`` processes (default all cores).
    workers, trials : int, optional
        Worker processes of the default pool; finished trials per controller (default the
        tune file's budget).
    progress : callable ``(done, total, stage)``, optional
        Called as trials finish (``"trials"``) and evaluation sweeps end (``"evaluation sweeps"``).
    prune : bool
        Cut a trial as soon as its draws decide it (default; False runs every draw).
    validate : bool
        Also evaluate each best (and the base scenario's gains) on the nominal, the
        tuning and the held-out plants, and write ``best_<c>*.toml``.
    worker_timeout_s : float
        With Dask: how long to wait for a worker when the cluster has none [s].
    resume : str, optional
        The command that resumes this tune, quoted in an ``InfrastructureError``.
    wait : bool
        If another tune writes into ``out``, wait for it (then resume what it left).
    notice : callable ``(kind, info)``, optional
        Told ``("resume", {"stored", "total", "to_do", "cut_short", "runs"})`` once when
        ``out`` already holds trials (finished ones up to the budget, ones a stopped
        coordinator cut short, stored runs), ``("best", {"controller", "value", "trial"})``
        whenever a study's best feasible value improves.

    Returns
    -------
    dict, the summary also written to ``DIR/tune_summary.json``.

    Raises
    ------
    TuneBusyError if another coordinator holds the folder; StoreError if it holds another
    tune's store; InfrastructureError if the machines were lost (see the module
    docstring), every stored run complete.
    """
    check_workers(workers)
    _check_tune_args(trials, worker_timeout_s)
    budget = trials or spec.trials
    t_start = time.perf_counter()
    out, lock, store = _open_folder(spec, out, wait)
    where = None
    try:
        where = machines(executor, workers)  # an own pool's workers are started and warm: the busy share's clock
        n_workers = where.workers
        storage = _writer_storage(out)
        ctls, resumed = _open_studies(spec, out, storage, store, spec.batch_size or 2 * n_workers)
        stats = {"trials": 0, "runs": 0, "reused": 0, "retried": 0, "busy_s": 0.0, "runs_saved_by_pruning": 0}
        t_tune = time.perf_counter()
        if notice:
            _notice_resume(notice, ctls, budget, store, resumed)
        resume = resume or f"run the same tune into {out} again"
        work = _TuneWork(spec, ctls, store, budget, stats, progress, prune, notice)
        Coordinator(where, resume, worker_timeout_s).drive(work)
        stats["wall_s"] = time.perf_counter() - t_tune
        stats["workers"] = n_workers
        summary = _summarize(spec, ctls, budget, stats)
        if validate:
            from armtrack.studies.tune_eval import evaluate

            evaluate(spec, out, summary, executor if executor is not None else where.tasks, n_workers, progress,
                     resume=resume, worker_timeout_s=worker_timeout_s)
        summary["wall_s"] = time.perf_counter() - t_start
        (out / "tune_summary.json").write_text(json.dumps(json_ready(summary), indent=1, sort_keys=True,
                                                          allow_nan=False) + "\n")
        return summary
    finally:
        if where is not None:
            where.close()
        store.close()
        lock.close()


def _check_tune_args(trials, worker_timeout_s) -> None:
    if trials is not None and (not isinstance(trials, int) or trials < 1):
        raise InputError(f"trials: must be an integer >= 1, got {trials!r}")
    if not isinstance(worker_timeout_s, (int, float)) or not worker_timeout_s > 0:
        raise InputError(f"worker_timeout_s: must be a number > 0 [s], got {worker_timeout_s!r}")


def _open_studies(spec: TuneSpec, out: Path, storage, store: RunStore, k: int) -> tuple[list, dict]:
    """Each controller's Optuna study, created (the base gains enqueued as trial 0) or
    resumed (refused if another tune's, or of another format; the trials a stopped
    coordinator cut short failed): ``(controllers' state, cut-short trials by controller)``."""
    import optuna

    ctls, resumed = [], {}
    for c in spec.controllers:
        study = optuna.create_study(study_name=c, storage=storage, load_if_exists=True, direction="minimize")
        attrs = study.user_attrs
        if "tune_hash" not in attrs:
            start = spec.base_point(c) if spec.start_at_base else None
            if start is not None:  # the base gains are trial 0: a best is never worse than them
                study.enqueue_trial(start, user_attrs={"threshold": None, "base": True})
            study.set_user_attr("format_version", TUNE_FORMAT)
            study.set_user_attr("tune_hash", spec.hash)
            study.set_user_attr("batch_size", k)
        elif attrs["tune_hash"] != spec.hash:
            raise StoreError(f"{out / STUDY_FILE}: holds another tune's study {c!r}; use another --out folder")
        elif attrs.get("format_version", 1) != TUNE_FORMAT:
            raise _format_refusal(out / STUDY_FILE, attrs.get("format_version", 1))
        k_c = int(study.user_attrs["batch_size"])
        asking = study.user_attrs.get("asking")
        resumed[c] = _fail_cut_trials(study, storage, asking)
        if asking:
            study.set_user_attr("asking", None)
        store.retag("trial", _successors(study))
        dists = {key: optuna.distributions.FloatDistribution(r.low, r.high, log=r.log)
                 for key, r in spec.search[c].items()}
        ctls.append(_Ctl(c, study, dists, k=k_c, storage=storage))
    return ctls, resumed


def _start_batch(spec, ctl: _Ctl, budget: int, store: RunStore, stats: dict, prune: bool = True) -> None:
    import optuna
    from optuna.trial import TrialState

    finished = _finished(ctl.study)
    n_fin = ctl.finished = len(finished)
    waiting = len(ctl.study.get_trials(deepcopy=False, states=(TrialState.WAITING,)))
    n = min(waiting or ctl.k, budget - n_fin)
    ctl.batch, ctl.told, ctl.queue = [], 0, []
    if n <= 0:
        ctl.done = True
        return
    study = optuna.load_study(study_name=ctl.name, storage=ctl.storage, sampler=_sampler(spec, ctl.name, n_fin))
    ctl.study = study
    best = _best(study)
    threshold = best.value if best is not None else None
    D = spec.draws
    # (a trial is numbered when asked, before it can be tagged: the first number marks the batch)
    study.set_user_attr("asking", {"sampled": waiting == 0, "first": len(study.get_trials(deepcopy=False))})
    for _ in range(n):
        trial = study.ask(ctl.dists)
        if "threshold" in trial.user_attrs:  # re-queued: the threshold of the batch it was first asked in
            threshold_t = trial.user_attrs["threshold"]
        else:
            threshold_t = threshold
            trial.set_user_attr("threshold", threshold_t)
        params = {key: float(trial.params[key]) for key in ctl.dists}
        runs = [spec.sweep.spec_at(ctl.name, params, d) for d in range(D)]
        tr = _Trial(trial, params, [r.run_id for r in runs], [None] * D, [None] * D, [""] * D,
                    threshold=math.inf if threshold_t is None else float(threshold_t),
                    run_params=[r.params for r in runs])
        for d, r in enumerate(runs):
            rec = store.get(r.run_id)
            if rec is not None:  # this draw of these values ran before: reuse it
                _fill(spec, tr, d, rec.metrics, rec.status, rec.error)
                stats["reused"] += 1
        ctl.batch.append(tr)
    study.set_user_attr("asking", None)
    for d in range(D):  # draw-major: every trial's prefix grows together, pruning comes early
        for j, tr in enumerate(ctl.batch):
            if tr.statuses[d] is None:
                ctl.queue.append((j, d))
    for j in range(len(ctl.batch)):
        _advance(spec, ctl, ctl.batch[j], prune)


def _fill(spec, tr: _Trial, d: int, metrics: dict, status: str, error: str) -> None:
    tr.values[d] = metrics.get(spec.metric)
    tr.statuses[d] = status
    tr.errors[d] = error or ""
    for name, cap in spec.caps.items():
        v = metrics.get(name)
        if v is None or v > cap:
            tr.errors[d] = "; ".join(x for x in (tr.errors[d], f"{name} = {v:.4g} above its cap {cap:g}"
                                                 if v is not None else f"no value of {name}") if x)
            tr.statuses[d] = tr.statuses[d] if tr.statuses[d] != RunStatus.OK else "cap"
    tr.runs_done += 1


def _advance(spec, ctl: _Ctl, tr: _Trial, prune: bool = True) -> None:
    """Decide ``tr`` on its contiguous prefix of draws, in index order (the same decision
    whatever order the draws finished in); without ``prune``, only once all are in."""
    D = spec.draws
    if not prune and any(s is None for s in tr.statuses):
        return
    while tr.decided is None and tr.prefix < D and tr.statuses[tr.prefix] is not None:
        m = tr.prefix
        st, v = tr.statuses[m], tr.values[m]
        bad = st == "cap" or (spec.status_ok and st != RunStatus.OK) or v is None or st in (RunStatus.DIVERGED, RunStatus.FAILED)
        tr.prefix += 1
        if bad:
            tr.decided, tr.step = "infeasible", m
            tr.reason = f"draw {m}: {st}" + (f" ({tr.errors[m]})" if tr.errors[m] else "") + (
                f"; no value of {spec.metric}" if v is None else "")
            return
        head = [x for x in tr.values[:m + 1]]
        bound = None
        if spec.aggregate == "mean":
            bound = sum(head) / D
        elif spec.aggregate == "worst":
            bound = max(head)
        if bound is not None and m < D - 1 and bound > tr.threshold:
            tr.decided, tr.step, tr.value = "pruned", m, bound
            tr.reason = f"after draw {m} the {spec.aggregate} is at least {bound:.6g} > best {tr.threshold:.6g}"
            return
    if tr.decided is None and tr.prefix == D:
        tr.decided, tr.step = "complete", D - 1
        tr.value = aggregate(tr.values, spec.aggregate)


def _tell_ready(spec, ctl: _Ctl) -> int:
    """Tell the decided trials at the head of the batch, in trial order; returns how many."""
    from optuna.trial import TrialState

    n = 0
    while ctl.told < len(ctl.batch) and ctl.batch[ctl.told].decided is not None:
        tr = ctl.batch[ctl.told]
        t = tr.trial
        for m in range(tr.step + 1):  # the per-draw values (inf: no value), in draw order
            t.report(math.inf if tr.values[m] is None else float(tr.values[m]), m)
        t.set_user_attr("run_ids", tr.run_ids[:tr.step + 1])
        t.set_user_attr("outcome", tr.decided)
        if tr.reason:
            t.set_user_attr("reason", tr.reason)
        if tr.decided == "complete":
            ctl.study.tell(t, tr.value)
        elif tr.decided == "infeasible" and spec.sampler == "cmaes":
            ctl.study.tell(t, spec.penalty)  # CMA-ES has no constraints: the penalty stands for them
        else:
            ctl.study.tell(t, state=TrialState.PRUNED)
        ctl.told += 1
        ctl.finished += 1
        n += 1
    return n


class _TuneWork:
    """The tuner as the coordinator's work: each study asks a batch of trials, their draws
    are sent (round robin over the studies, draw-major, skipping the draws of decided
    trials), each trial is decided on its draws in index order and told in trial order;
    a study whose batch is told asks the next."""

    def __init__(self, spec, ctls, store, budget, stats, progress, prune, notice):
        self.spec, self.ctls, self.store, self.budget, self.stats = spec, ctls, store, budget, stats
        self.progress, self.prune, self.notice = progress, prune, notice
        self.sweep_json = json.dumps(spec.sweep.normalized())
        self.entries = spec.sweep.metrics["named"]
        self.base_dir = str(spec.sweep.base_dir) if spec.sweep.base_dir else None
        self.total = budget * len(ctls)
        self.bests: dict = {}
        self.turn = 0
        for ctl in ctls:
            self._tell_best(ctl)
            _start_batch(spec, ctl, budget, store, stats, prune)
        if progress:
            progress(self._n_finished(), self.total, "trials")
        self.dirty = True  # records came in since the decided trials were told

    def _n_finished(self) -> int:
        return sum(min(self.budget, c.finished) for c in self.ctls)

    def _tell_best(self, ctl) -> None:
        b = _best(ctl.study) if self.notice else None
        if b is not None and (ctl.name not in self.bests or b.value < self.bests[ctl.name]):
            self.bests[ctl.name] = b.value
            self.notice("best", {"controller": ctl.name, "value": b.value, "trial": b.number})

    def _tell(self) -> None:
        """Tell what is decided; ask the next batch of a study that is through."""
        progressed = True
        while progressed:
            progressed = False
            for ctl in self.ctls:
                if ctl.done:
                    continue
                told = _tell_ready(self.spec, ctl)
                self.stats["trials"] += told
                if told:
                    self._tell_best(ctl)
                if told and self.progress:
                    self.progress(self._n_finished(), self.total, "trials")
                if ctl.told == len(ctl.batch):
                    _start_batch(self.spec, ctl, self.budget, self.store, self.stats, self.prune)
                    progressed = progressed or not ctl.done

    def next_task(self) -> Task | None:
        if self.dirty:
            self._tell()
            self.dirty = False
        live = [c for c in self.ctls if not c.done]
        for _ in range(len(live)):
            ctl = live[self.turn % len(live)]
            self.turn += 1
            while ctl.queue and ctl.batch[ctl.queue[0][0]].decided is not None:
                ctl.queue.pop(0)
            if ctl.queue:
                j, d = ctl.queue.pop(0)
                tr = ctl.batch[j]
                tr.in_flight += 1
                return Task(run_points, (self.sweep_json, [(ctl.name, tr.params, d, tr.run_ids[d])], self.entries,
                                         self.base_dir),
                            [(tr.run_ids[d], ctl.name, tr.run_params[d])], (ctl, tr, d, j))
        return None

    def commit(self, task: Task, rec: dict) -> None:
        ctl, tr, d, _ = task.tag
        tr.in_flight -= 1
        rec["params"] = {**rec["params"], "trial": tr.trial.number}
        self.store.add(rec)
        self.stats["runs"] += 1
        self.stats["busy_s"] += float(rec.get("wall_s") or 0.0)
        if tr.decided is None and tr.statuses[d] is None:
            _fill(self.spec, tr, d, rec["metrics"], rec["status"], rec.get("error", ""))
            _advance(self.spec, ctl, tr, self.prune)
            if tr.decided in ("pruned", "infeasible"):
                self.stats["runs_saved_by_pruning"] += sum(1 for s in tr.statuses if s is None) - tr.in_flight
        self.dirty = True

    def resend(self, task: Task, run_id: str) -> None:
        ctl, tr, d, j = task.tag
        tr.in_flight -= 1
        ctl.queue.insert(0, (j, d))
        self.stats["retried"] += 1

    def left(self) -> tuple[int, int, str]:
        return self.total - self._n_finished(), self.total, "trials"

    def finished(self) -> bool:
        if self.dirty:  # the last records may decide the last trials
            self._tell()
            self.dirty = False
        return all(c.done for c in self.ctls)


def _on_edge(params: dict, search: dict, tol: float = 0.01) -> list[str]:
    """Keys whose best value lies within ``tol`` of its box's width (log width for log
    ranges) of an end: a best there may lie outside the box."""
    out = []
    for key, r in search.items():
        x = params[key]
        lo, hi, v = (math.log(r.low), math.log(r.high), math.log(x)) if r.log else (r.low, r.high, x)
        if v - lo <= tol * (hi - lo) or hi - v <= tol * (hi - lo):
            out.append(key)
    return out


def _summarize(spec: TuneSpec, ctls, budget: int, stats: dict) -> dict:
    from optuna.trial import TrialState

    out = {"tune": spec.name, "hash": spec.hash, "objective": {"metric": spec.metric, "aggregate": spec.aggregate},
           "budget": budget, "draws": spec.draws, "validation_draws": spec.validation_draws,
           "sampler": spec.sampler, "seed": spec.seed, "legend": dict(LEGEND), "controllers": {},
           "stats": dict(stats)}
    if stats.get("wall_s"):
        out["stats"]["busy_share"] = stats["busy_s"] / (stats["wall_s"] * stats["workers"])
    for ctl in ctls:
        trials = [t for t in ctl.study.get_trials(deepcopy=False)]
        fin = sorted((t for t in trials if t.state in (TrialState.COMPLETE, TrialState.PRUNED)), key=lambda t: t.number)
        conv, best_v = [], math.inf
        for i, t in enumerate(fin, 1):
            if t.state == TrialState.COMPLETE and _feasible(t) and t.value is not None:
                best_v = min(best_v, t.value)
            conv.append([i, t.number, best_v if math.isfinite(best_v) else None])
        best = _best(ctl.study)
        counts = {s: sum(1 for t in fin if t.user_attrs.get("outcome") == s) for s in ("complete", "pruned", "infeasible")}
        counts["failed"] = sum(1 for t in trials if t.state == TrialState.FAIL)  # cut short by a stop, run again
        entry = {"trials": counts, "convergence": conv, "best": None}
        if best is not None:
            entry["best"] = {"trial": best.number, "params": dict(best.params), "in_sample": best.value,
                             "on_edge": _on_edge(best.params, spec.search[ctl.name])}
        entry["importances"] = _importances(ctl.study)
        out["controllers"][ctl.name] = entry
    if stats.get("wall_s"):
        out["stats"]["trials_per_s"] = stats["trials"] / stats["wall_s"]  # told in this session
    return out


def _importances(study) -> dict | None:
    """PED-ANOVA importances of the study's parameters, or None with fewer than two
    complete trials (one value ranks nothing: Optuna then gives every parameter the same
    share)."""
    import warnings

    import optuna

    if len(study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.COMPLETE,))) < 2:
        return None
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            ev = optuna.importance.PedAnovaImportanceEvaluator()
            return {k: float(v) for k, v in optuna.importance.get_param_importances(study, evaluator=ev).items()}
    except (ValueError, RuntimeError, ZeroDivisionError):  # too few complete trials
        return None
