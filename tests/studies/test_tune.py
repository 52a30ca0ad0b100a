"""The tuner: tune-file validation, exact-bound pruning, determinism over worker counts,
resume after kill -9, one coordinator per folder, a lost worker, the outputs' re-runs."""

import copy
import json
import math
import os
import signal
import subprocess
import sys
import time
from concurrent.futures import Future, ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pytest

optuna = pytest.importorskip("optuna")

from armtrack.errors import InfrastructureError  # noqa: E402
from armtrack.studies import TuneError, TuneSpec, load_results, tune  # noqa: E402
from armtrack.studies.tuning import STUDY_FILE, TuneBusyError, _advance, _lock, _Trial, aggregate, study_storage  # noqa: E402

from conftest import short_base  # noqa: E402

optuna.logging.set_verbosity(optuna.logging.WARNING)


def tiny(**extra) -> dict:
    base = short_base(0.4)
    d = {
        "name": "tiny", "base": base, "controllers": ["ctc"], "seed": 3, "draws": 3, "validation_draws": 3,
        "monte_carlo": {"seed": 7, "payload": {"low": 1.0, "high": 3.5, "apply": "absolute"}},
        "objective": {"metric": "band_rad", "aggregate": "mean"},
        "budget": {"trials": 6, "batch_size": 2},
        "search": {"ctc": {"gains.kd": {"low": 50.0, "high": 2000.0, "log": True},
                           "gains.lam": {"low": 5.0, "high": 200.0, "log": True}}},
    }
    for k, v in extra.items():
        d[k] = copy.deepcopy(v)
    return d


def history(out: Path, c: str) -> list:
    study = optuna.load_study(study_name=c, storage=study_storage(out))
    return [(t.state.name, t.params, t.value, t.user_attrs.get("outcome"))
            for t in study.get_trials() if t.state.name in ("COMPLETE", "PRUNED")]


def told(out: Path) -> int:
    """Finished (complete or pruned) trials of every study in ``out`` so far (0 before the
    journal exists): read while a coordinator may be appending to it."""
    if not (out / STUDY_FILE).exists():
        return 0
    storage = study_storage(out)
    return sum(len(optuna.load_study(study_name=s.study_name, storage=storage).get_trials(
        deepcopy=False, states=(optuna.trial.TrialState.COMPLETE, optuna.trial.TrialState.PRUNED)))
        for s in optuna.get_all_study_summaries(storage))


# ------------------------------------------------------------------------------ validation
@pytest.mark.parametrize("change, message", [
    ({"objectiv": {}}, "objectiv: unknown key (did you mean 'objective'?)"),
    ({"objective": {"metric": "band", "aggregate": "mean"}}, "objective.metric: 'band' is not a metric of this tune (did you mean 'band_rad'?)"),
    ({"objective": {"metric": "band_rad", "aggregate": "median"}}, "objective.aggregate: must be 'mean', 'p95' or 'worst'"),
    ({"search": {"ctc": {"gains.ks": {"low": 1.0, "high": 2.0}}}}, "ctc does not use gains.ks (its law reads lam, kd)"),
    ({"search": {"ctc": {"gains.kd": {"low": 2.0, "high": 1.0}}}}, 'search.ctc."gains.kd": high must be > low'),
    ({"search": {"ctc": {"gains.kd": {"low": 0.0, "high": 1.0, "log": True}}}}, "log = true needs low > 0"),
    ({"search": {"ctc": {"gains.kd": {"low": 1.0, "hihg": 2.0}}}}, 'search.ctc."gains.kd".hihg: unknown key (did you mean \'high\'?)'),
    ({"search": {"smc": {"gains.kd": {"low": 1.0, "high": 2.0}}}}, "search.smc: 'smc' is not one of the controllers"),
    ({"controllers": ["ctc", "afnnc"]}, "search.afnnc: missing"),
    ({"constraints": {"chatering_nm_per_s": 1.0}}, "(did you mean 'chattering_nm_per_s'?)"),
    ({"sampler": {"name": "cmaes"}}, "sampler.penalty: CMA-ES has no constraints"),
    ({"validation_seed": 7}, "validation_seed: must differ from monte_carlo.seed (7)"),
    ({"budget": {"trials": 0}}, "budget.trials: must be >= 1"),
])
def test_bad_tune_files_are_refused_with_the_key(change, message):
    with pytest.raises(TuneError) as e:
        TuneSpec.from_dict(tiny(**change))
    assert message in str(e.value)


def test_an_own_parameter_is_checked_against_the_controller():
    d = tiny(controllers=["afnnc"], search={"afnnc": {"controller.gama_w": {"low": 1.0, "high": 2.0}}})
    with pytest.raises(TuneError, match="afnnc has no parameter 'gama_w' \\(did you mean 'gamma_w'\\?\\)"):
        TuneSpec.from_dict(d)


def test_the_hash_leaves_out_the_budget_only():
    a, b = TuneSpec.from_dict(tiny()), TuneSpec.from_dict(tiny(budget={"trials": 60, "batch_size": 2}))
    c = TuneSpec.from_dict(tiny(seed=4))
    assert a.hash == b.hash != c.hash


# ------------------------------------------------------------------------------ pruning
def _trial(values, statuses=None, threshold=math.inf):
    D = len(values)
    return _Trial(None, {}, [""] * D, list(values), list(statuses or ["ok"] * D), [""] * D, threshold=threshold)


class _S:  # the three attributes _advance reads
    def __init__(self, aggregate, draws, status_ok=True):
        self.aggregate, self.draws, self.status_ok, self.metric = aggregate, draws, status_ok, "m"


@pytest.mark.parametrize("how", ["mean", "worst", "p95"])
def test_a_pruned_trial_is_worse_than_its_threshold_whatever_its_other_draws(how):
    rng = np.random.default_rng(0)
    pruned = 0
    for _ in range(400):
        D = 6
        values = list(rng.exponential(1.0, D))
        threshold = float(rng.uniform(0.2, 2.0))
        tr = _trial(values, threshold=threshold)
        _advance(_S(how, D), None, tr)
        assert tr.decided in ("complete", "pruned")
        if tr.decided == "pruned":
            pruned += 1
            assert how != "p95"
            assert aggregate(values, how) > threshold  # the bound is exact: no trial better than the best is cut
            assert tr.step < D - 1
        else:
            assert tr.value == aggregate(values, how)
    assert how == "p95" or pruned > 50


def test_pruning_is_decided_on_the_draws_in_index_order():
    # draw 2 is known first; nothing is decided before draws 0 and 1 are
    tr = _trial([None, None, 9.0], statuses=[None, None, "ok"], threshold=1.0)
    _advance(_S("worst", 3), None, tr)
    assert tr.decided is None and tr.prefix == 0
    tr.values[:2], tr.statuses[:2] = [0.1, 0.2], ["ok", "limits_exceeded"]
    _advance(_S("worst", 3), None, tr)
    assert tr.decided == "infeasible" and tr.step == 1 and "limits_exceeded" in tr.reason
    tr = _trial([0.1, 0.2, 9.0], statuses=["ok", "limits_exceeded", "ok"])
    _advance(_S("mean", 3, status_ok=False), None, tr)
    assert tr.decided == "complete"


# ------------------------------------------------------------------------------ runs
@pytest.fixture(scope="module")
def one_worker(tmp_path_factory):
    out = tmp_path_factory.mktemp("tune1")
    summary = tune(TuneSpec.from_dict(tiny()), out, workers=1)
    return out, summary


def test_the_study_is_the_same_for_any_worker_count(one_worker, tmp_path):
    out1, s1 = one_worker
    s2 = tune(TuneSpec.from_dict(tiny()), tmp_path / "two", workers=2, validate=False)
    assert history(out1, "ctc") == history(tmp_path / "two", "ctc")
    assert len(history(out1, "ctc")) == 6
    assert s1["controllers"]["ctc"]["best"]["params"] == s2["controllers"]["ctc"]["best"]["params"]


def test_every_run_is_stored_with_its_trial_and_sweep_report_reads_it(one_worker, tmp_path):
    out, summary = one_worker
    res = load_results(out)
    assert {r.controller for r in res} == {"ctc"} and all("trial" in r.params for r in res)
    best = summary["controllers"]["ctc"]["best"]
    study = optuna.load_study(study_name="ctc", storage=study_storage(out))
    ids = study.trials[best["trial"]].user_attrs["run_ids"]
    by_id = {r.run_id: r for r in res}
    vals = [by_id[i].metrics["band_rad"] for i in ids]
    assert len(vals) == 3 and math.isclose(np.mean(vals), best["in_sample"], rel_tol=1e-12)
    from armtrack.cli import main

    assert main(["sweep-report", str(out), "--out", str(tmp_path / "rep"), "--no-figures"]) == 0
    assert (tmp_path / "rep" / "summary.csv").is_file()
    # the worst run re-runs with its trial's gains (not the base's)
    text = (tmp_path / "rep" / "worst_ctc.toml").read_text()
    assert "# Note: rebuilt" not in text
    import tomllib

    worst = next(r for r in res if r.run_id in text)
    g = tomllib.loads(text)["gains"]
    assert (g["kd"], g["lam"]) == (worst.params["gains.kd"], worst.params["gains.lam"])


def test_best_files_re_run_to_the_recorded_numbers(one_worker, tmp_path):
    out, summary = one_worker
    from armtrack.cli import main

    best = summary["controllers"]["ctc"]["best"]
    assert main(["simulate", str(out / "best_ctc.toml"), "--out", str(tmp_path / "sim")]) == 0
    m = json.loads((tmp_path / "sim" / "metrics.json").read_text())
    assert max(m["band_rad"]) == best["nominal"]
    assert main(["sweep", str(out / "best_ctc_validation.toml"), "--out", str(tmp_path / "val"), "--workers", "1"]) == 0
    vals = [r.metrics["band_rad"] for r in load_results(tmp_path / "val")]
    assert len(vals) == 3 and aggregate(vals, "mean") == best["held_out"]
    # the held-out plants are not the tuning plants
    tuning = {r.params["mc.payload_mass_kg"] for r in load_results(out)}
    assert not tuning & {r.params["mc.payload_mass_kg"] for r in load_results(tmp_path / "val")}


def test_a_second_coordinator_on_the_folder_is_refused(tmp_path):
    (tmp_path / "o").mkdir()
    held = _lock(tmp_path / "o")
    try:
        with pytest.raises(TuneBusyError, match=f"another tune \\(PID {os.getpid()} on"):
            tune(TuneSpec.from_dict(tiny()), tmp_path / "o", workers=1, validate=False)
    finally:
        held.close()


class _Dying:
    """An executor whose workers die after ``n`` runs (its futures raise)."""

    def __init__(self, n):
        self.n, self.pool = n, ProcessPoolExecutor(1)

    def submit(self, fn, *args):
        self.n -= 1
        if self.n < 0:
            f = Future()
            f.set_exception(RuntimeError("worker died"))
            return f
        return self.pool.submit(fn, *args)


def test_a_lost_worker_is_never_a_result_and_the_rerun_completes(tmp_path):
    spec = TuneSpec.from_dict(tiny())
    ex = _Dying(5)
    try:
        with pytest.raises(InfrastructureError, match=r"was lost with its worker 3 times and no run finished in between "
                           r"\(last: RuntimeError: worker died\); \d of 6 trials still to do .*; to resume: run the "
                           "same tune into"):
            tune(spec, tmp_path / "o", ex, workers=1, validate=False)
    finally:
        ex.pool.shutdown()
    assert all(r.status != "failed" for r in load_results(tmp_path / "o"))
    assert 1 <= len(load_results(tmp_path / "o")) <= 5  # what finished before the loss, nothing of it
    tune(spec, tmp_path / "o", workers=1, validate=False)
    h = history(tmp_path / "o", "ctc")
    assert len(h) == 6


def test_kill_9_of_the_coordinator_then_a_rerun_meets_the_budget_exactly(one_worker, tmp_path):
    out1, _ = one_worker
    f = tmp_path / "tiny.toml"
    import tomli_w

    from armtrack.scenario.core import toml_safe

    f.write_text(tomli_w.dumps(toml_safe(tiny())))
    out = tmp_path / "killed"
    cmd = [sys.executable, "-m", "armtrack.cli", "tune", str(f), "--out", str(out), "--workers", "1", "--no-figures"]
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[2] / "src")}
    p = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        deadline = time.time() + 120
        while time.time() < deadline:  # kill once 3 of 6 trials are told (mid-batch: batches are of 2)
            time.sleep(0.05)
            n = told(out)
            if n >= 3:
                break
        os.kill(p.pid, signal.SIGKILL)
        p.wait()
    finally:
        try:
            os.killpg(p.pid, signal.SIGKILL)  # its pool workers
        except ProcessLookupError:
            pass
    assert 3 <= n < 6
    r = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    h1, h2 = history(out1, "ctc"), history(out, "ctc")
    assert len(h2) == 6  # no trial lost or counted twice
    assert [x[1] for x in h2] == [x[1] for x in h1] and [x[2] for x in h2] == [x[2] for x in h1]


def test_cmaes_is_told_the_penalty_for_an_infeasible_trial(tmp_path):
    d = tiny(sampler={"name": "cmaes", "penalty": 1.0}, constraints={"chattering_nm_per_s": 0.0},
             budget={"trials": 4, "batch_size": 2})
    s = tune(TuneSpec.from_dict(d), tmp_path / "o", workers=1, validate=False)
    h = history(tmp_path / "o", "ctc")
    assert [(x[0], x[2], x[3]) for x in h] == [("COMPLETE", 1.0, "infeasible")] * 4
    assert s["controllers"]["ctc"]["best"] is None
    assert s["controllers"]["ctc"]["trials"]["infeasible"] == 4


def test_a_sweep_file_gives_the_plants(tmp_path):
    import tomli_w

    from armtrack.scenario.core import toml_safe

    sweep = {"base": short_base(0.4), "controllers": ["ctc"],
             "monte_carlo": {"samples": 99, "seed": 5, "payload": {"low": 1.0, "high": 3.5, "apply": "absolute"}}}
    (tmp_path / "mc.toml").write_text(tomli_w.dumps(toml_safe(sweep)))
    d = tiny()
    del d["base"], d["monte_carlo"]
    d["sweep"] = "mc.toml"
    spec = TuneSpec.from_dict(d, base_dir=tmp_path)
    assert spec.sweep.n_draws == 3 and spec.sweep.monte_carlo.seed == 5 and spec.validation_seed == 6
    assert spec.validation_mc["samples"] == 3 and spec.validation_mc["payload"]["high"] == 3.5


def test_the_first_trial_is_the_base_gains_and_no_best_is_worse(one_worker):
    out, summary = one_worker
    h = history(out, "ctc")
    assert h[0][1] == {"gains.kd": 200.0, "gains.lam": 50.0}
    base_value = h[0][2]
    assert summary["controllers"]["ctc"]["best"]["in_sample"] <= base_value
    assert math.isclose(summary["controllers"]["ctc"]["shipped"]["in_sample"]["value"], base_value, rel_tol=1e-12)
    spec = TuneSpec.from_dict(tiny(search={"ctc": {"gains.kd": {"low": 300.0, "high": 2000.0}}}))
    assert spec.base_point("ctc") is None  # outside the box: not a trial


class _Broken(_Dying):
    """A pool that breaks: ``submit`` itself raises after ``n`` runs."""

    def submit(self, fn, *args):
        self.n -= 1
        if self.n < 0:
            from concurrent.futures.process import BrokenProcessPool

            raise BrokenProcessPool("A child process terminated abruptly")
        return self.pool.submit(fn, *args)


def test_a_broken_pool_ends_in_one_infrastructure_error(tmp_path):
    ex = _Broken(2)
    try:
        with pytest.raises(InfrastructureError, match=r"^the executor broke \(BrokenProcessPool: A child process terminated "
                           r"abruptly\); 6 of 6 trials still to do"):
            tune(TuneSpec.from_dict(tiny()), tmp_path / "o", ex, workers=1, validate=False)
    finally:
        ex.pool.shutdown()


def test_a_batch_cut_while_being_sampled_is_sampled_again_whole(one_worker, tmp_path, monkeypatch):
    out1, _ = one_worker
    real_ask = optuna.Study.ask
    calls = {"n": 0}

    def ask(self, *a, **k):
        calls["n"] += 1
        if calls["n"] == 5:  # the base trial, a batch of 2, then the 2nd ask of the next batch
            raise KeyboardInterrupt
        return real_ask(self, *a, **k)

    monkeypatch.setattr(optuna.Study, "ask", ask)
    with pytest.raises(KeyboardInterrupt):
        tune(TuneSpec.from_dict(tiny()), tmp_path / "o", workers=1, validate=False)
    monkeypatch.setattr(optuna.Study, "ask", real_ask)
    tune(TuneSpec.from_dict(tiny()), tmp_path / "o", workers=1, validate=False)
    assert history(tmp_path / "o", "ctc") == history(out1, "ctc")


def test_the_report_draws_convergence_importances_and_slices(one_worker, tmp_path):
    from armtrack.report.tuning import write_figures

    out, summary = one_worker
    written = write_figures(out, tmp_path / "rep")
    assert sorted(p.name for p in written) == ["convergence.png", "importances.png", "slice_ctc.png"]
    assert all(p.stat().st_size > 5000 for p in written)
    assert set(summary["controllers"]["ctc"]["importances"]) == {"gains.kd", "gains.lam"}


def test_a_closed_dask_client_ends_in_one_infrastructure_error_and_the_rerun_completes(one_worker, tmp_path):
    distributed = pytest.importorskip("distributed")
    spec = TuneSpec.from_dict(tiny())
    cluster = distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True, host="127.0.0.1",
                                       dashboard_address="127.0.0.1:0")
    client = distributed.Client(cluster)
    try:
        def close_after_two(done, total, stage):  # the scheduler goes away mid-tune
            if done >= 2:
                client.close()

        with pytest.raises(InfrastructureError, match=r"^lost the Dask scheduler at .* trials still to do"):
            tune(spec, tmp_path / "o", client, workers=1, validate=False, progress=close_after_two)
    finally:
        client.close()
        cluster.close()
    assert all(r.status != "failed" for r in load_results(tmp_path / "o"))
    tune(spec, tmp_path / "o", workers=1, validate=False)
    assert history(tmp_path / "o", "ctc") == history(one_worker[0], "ctc")


def test_a_batch_cut_just_after_an_ask_is_sampled_again_whole(one_worker, tmp_path, monkeypatch):
    # the cut comes after the 2nd ask of a batch returned, before its trial is tagged
    out1, _ = one_worker
    real_ask = optuna.Study.ask
    calls = {"n": 0}

    def ask(self, *a, **k):
        t = real_ask(self, *a, **k)
        calls["n"] += 1
        if calls["n"] == 5:
            raise KeyboardInterrupt
        return t

    monkeypatch.setattr(optuna.Study, "ask", ask)
    with pytest.raises(KeyboardInterrupt):
        tune(TuneSpec.from_dict(tiny()), tmp_path / "o", workers=1, validate=False)
    monkeypatch.setattr(optuna.Study, "ask", real_ask)
    tune(TuneSpec.from_dict(tiny()), tmp_path / "o", workers=1, validate=False)
    assert history(tmp_path / "o", "ctc") == history(out1, "ctc")


def test_a_second_tune_command_on_a_folder_being_tuned_exits_2_in_one_line(tmp_path):
    import tomli_w

    from armtrack.scenario.core import toml_safe

    f = tmp_path / "tiny.toml"  # 12 trials: the first runs long after the second has started
    f.write_text(tomli_w.dumps(toml_safe(tiny(budget={"trials": 12, "batch_size": 2}))))
    out = tmp_path / "o"
    cmd = [sys.executable, "-m", "armtrack.cli", "tune", str(f), "--out", str(out), "--workers", "1", "--no-figures"]
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[2] / "src")}
    first = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.time() + 120
        while time.time() < deadline and f"PID {first.pid}" not in ((out / ".tune.lock").read_text()
                                                                    if (out / ".tune.lock").exists() else ""):
            time.sleep(0.02)
        second = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=120)
        assert first.wait(timeout=300) == 0
    finally:
        if first.poll() is None:
            first.kill()
    assert second.returncode == 2
    assert second.stderr.count("\n") == 1 and f"another tune (PID {first.pid} on " in second.stderr
    assert len(history(out, "ctc")) == 12  # the first met its budget, alone


def test_throughput_counts_the_trials_of_this_session_only(tmp_path):
    tune(TuneSpec.from_dict(tiny()), tmp_path / "o", workers=1, trials=2, validate=False)
    s = tune(TuneSpec.from_dict(tiny()), tmp_path / "o", workers=1, validate=False)  # resumes: 4 more
    assert s["stats"]["trials"] == 4
    assert s["stats"]["trials_per_s"] == 4 / s["stats"]["wall_s"]
    assert len(history(tmp_path / "o", "ctc")) == 6


def test_a_tune_folder_of_another_tune_is_refused_naming_it_a_tune(one_worker):
    from armtrack.studies import StoreError

    with pytest.raises(StoreError, match=r"runs.sqlite: holds another tune \(hash .*, this one .*\); results are never"):
        tune(TuneSpec.from_dict(tiny(draws=2)), one_worker[0], workers=1, validate=False)


# ------------------------------------------------------------------------------ bookkeeping after a cut
def _cut_at_first_pruned_tell(monkeypatch, out):
    """Stop the coordinator between a pruned trial's tags and its tell (where a kill can
    land: the tags are written just before the tell)."""
    from optuna.trial import TrialState

    real_tell = optuna.Study.tell

    def tell(self, trial, *a, **k):
        if k.get("state") == TrialState.PRUNED:
            raise KeyboardInterrupt
        return real_tell(self, trial, *a, **k)

    monkeypatch.setattr(optuna.Study, "tell", tell)
    with pytest.raises(KeyboardInterrupt):
        tune(TuneSpec.from_dict(tiny()), out, workers=1, validate=False)
    monkeypatch.setattr(optuna.Study, "tell", real_tell)


def test_a_trial_cut_after_its_tags_is_failed_not_pruned_and_its_runs_name_its_successor(
        one_worker, tmp_path, monkeypatch):
    out = tmp_path / "o"
    _cut_at_first_pruned_tell(monkeypatch, out)
    running = [t for t in optuna.load_study(study_name="ctc", storage=study_storage(out)).trials
               if t.state.name == "RUNNING"]
    tagged = [t for t in running if "outcome" in t.user_attrs]
    # the cut landed there: the first trial told PRUNED, tagged "pruned" or "infeasible"
    # (both are told so; which comes first is the sampler's proposal)
    assert len(tagged) == 1 and tagged[0].user_attrs["outcome"] in ("pruned", "infeasible")
    assert any(r.params["trial"] == tagged[0].number for r in load_results(out))
    notices = []
    summary = tune(TuneSpec.from_dict(tiny()), out, workers=1, validate=False,
                   notice=lambda kind, info: notices.append((kind, info)))
    assert notices[0][0] == "resume" and notices[0][1]["cut_short"] == len(running)
    study = optuna.load_study(study_name="ctc", storage=study_storage(out))
    by_number = {t.number: t for t in study.trials}
    failed = [t for t in study.trials if t.state.name == "FAIL"]
    assert [t.number for t in failed] == [t.number for t in running]
    for t in failed:  # no tag of a result it never got; the trial that runs it again named
        assert t.user_attrs.get("outcome") is None and t.user_attrs.get("run_ids") is None
        again = by_number[int(t.user_attrs["reason"].rsplit(" ", 1)[1])]
        assert again.user_attrs["retry_of"] == t.number and again.params == t.params
        assert again.state.name in ("COMPLETE", "PRUNED")
    # the counts are the trials' states: nothing counted twice
    counts = summary["controllers"]["ctc"]["trials"]
    assert counts["failed"] == len(failed) and counts["complete"] + counts["pruned"] + counts["infeasible"] == 6
    assert counts["pruned"] + counts["infeasible"] == sum(1 for t in study.trials if t.state.name == "PRUNED")
    assert json.loads((out / "tune_summary.json").read_text())["controllers"]["ctc"]["trials"] == counts
    # no stored run names a FAIL trial
    named = {r.params["trial"] for r in load_results(out)}
    assert named and not named & {t.number for t in failed}
    assert history(out, "ctc") == history(one_worker[0], "ctc")


def test_a_store_cut_twice_names_the_last_successor(tmp_path, monkeypatch):
    from armtrack.studies.tuning import _successors

    out = tmp_path / "o"
    _cut_at_first_pruned_tell(monkeypatch, out)
    _cut_at_first_pruned_tell(monkeypatch, out)  # the copy is cut again at the same place
    tune(TuneSpec.from_dict(tiny()), out, workers=1, validate=False)
    study = optuna.load_study(study_name="ctc", storage=study_storage(out))
    failed = {t.number for t in study.trials if t.state.name == "FAIL"}
    chain = _successors(study)
    assert len(failed) >= 3 and set(chain) == failed and not set(chain.values()) & failed
    assert not {r.params["trial"] for r in load_results(out)} & failed


def test_the_table_counts_pruned_infeasible_and_failed_apart_and_says_what_shipped_is(one_worker):
    from armtrack.cli.tune import table_lines
    from armtrack.studies.tuning import LEGEND

    out, summary = one_worker
    e = {**summary["controllers"]["ctc"], "trials": {"complete": 2, "pruned": 3, "infeasible": 1, "failed": 4}}
    lines = table_lines({**summary, "controllers": {"ctc": e}}, out)
    head = lines[1].split()
    assert head[:9] == ["controller", "in-sample", "held-out", "nominal", "shipped", "pruned", "infeas.", "failed",
                        "best"]
    row = lines[2].split()
    assert row[0] == "ctc" and row[5:8] == ["3", "1", "4"]
    assert lines[3].strip().startswith("shipped: the base scenario's own gains on the held-out plants")
    written = json.loads((out / "tune_summary.json").read_text())
    assert written["legend"] == LEGEND and set(LEGEND) >= {f"trials.{k}" for k in written["controllers"]["ctc"]["trials"]}


def test_a_resume_says_what_it_found_and_the_bests_are_told(tmp_path):
    notices = []
    tune(TuneSpec.from_dict(tiny()), tmp_path / "o", workers=1, trials=2, validate=False,
         notice=lambda kind, info: notices.append((kind, info)))
    assert [k for k, _ in notices if k == "resume"] == []  # a fresh folder: nothing resumed
    bests = [i["value"] for k, i in notices if k == "best"]
    assert bests and bests == sorted(bests, reverse=True) and len(set(bests)) == len(bests)
    notices.clear()
    s = tune(TuneSpec.from_dict(tiny()), tmp_path / "o", workers=1, validate=False,
             notice=lambda kind, info: notices.append((kind, info)))
    resume = [i for k, i in notices if k == "resume"]
    assert resume == [{"stored": 2, "total": 6, "to_do": 4, "cut_short": 0, "runs": resume[0]["runs"]}]
    assert resume[0]["runs"] >= 2  # the first trial's draws at least
    assert notices[1][0] == "best" and notices[1][1]["value"] == bests[-1]  # the best so far, from the store
    assert [i for k, i in notices if k == "best"][-1]["value"] == s["controllers"]["ctc"]["best"]["in_sample"]


def test_a_journal_lock_left_by_a_killed_coordinator_is_not_waited_out(tmp_path, monkeypatch):
    """Optuna's journal lock (a symlink beside ``tune.journal``) held when the coordinator
    was killed: the next tune holds the folder's own lock, so the journal's is stale and
    removed at once; Optuna would sleep through a 30 s grace period before taking it."""
    from optuna.storages.journal import JournalFileSymlinkLock

    out, lock = tmp_path / "o", tmp_path / "o" / (STUDY_FILE + ".lock")
    tune(TuneSpec.from_dict(tiny()), out, workers=1, trials=2, validate=False)
    os.symlink(out / STUDY_FILE, lock)
    acquire, waited = JournalFileSymlinkLock.acquire, []

    def acquire_free(self):
        waited.append(os.path.lexists(lock))  # taken while the old one is there: a wait
        return acquire(self)

    monkeypatch.setattr(JournalFileSymlinkLock, "acquire", acquire_free)
    s = tune(TuneSpec.from_dict(tiny()), out, workers=1, trials=3, validate=False)
    assert waited and not any(waited)
    assert sum(s["controllers"]["ctc"]["trials"][k] for k in ("complete", "pruned", "infeasible")) == 3
    assert not os.path.lexists(lock)


def test_the_progress_line_gives_an_eta_the_best_so_far_and_the_resume(monkeypatch):
    import io

    from armtrack.cli import tune as cli_tune

    clock = iter([0.0, 0.0, 10.0, 20.0, 30.0])
    monkeypatch.setattr(cli_tune.time, "perf_counter", lambda: next(clock))
    stream = io.StringIO()
    bar = cli_tune._Progress(stream)
    bar.notice("resume", {"stored": 40, "total": 60, "to_do": 20, "cut_short": 2, "runs": 130})
    bar(40, 60)
    bar.notice("best", {"controller": "ctc", "value": 0.01234, "trial": 7})
    bar(46, 60)  # 6 trials in 10 s: 14 left take 23 s
    bar(60, 60)
    lines = stream.getvalue().splitlines()
    assert lines[0] == ("tune: resuming: 40 of 60 trials stored, 20 to do; 2 trials cut short by the stop run again "
                        "(130 stored runs reused where a trial needs them)")
    assert lines[1] == "tune: 40/60 trials finished (0 s)"
    assert lines[2] == "tune: 46/60 trials finished (10 s, ETA 0:23), best ctc 0.01234"
    assert lines[3] == "tune: 60/60 trials finished (20 s), best ctc 0.01234"


def test_tune_wait_waits_for_the_other_tune_then_resumes(tmp_path):
    import threading

    (tmp_path / "o").mkdir()
    held = _lock(tmp_path / "o")
    threading.Timer(1.5, held.close).start()
    t0 = time.monotonic()
    s = tune(TuneSpec.from_dict(tiny()), tmp_path / "o", workers=1, trials=2, validate=False, wait=True)
    assert time.monotonic() - t0 >= 1.4 and len(history(tmp_path / "o", "ctc")) == 2 and s["stats"]["trials"] == 2


def test_the_tune_command_has_wait_and_its_messages_name_the_tune(tmp_path, monkeypatch):
    from armtrack.cli import build_parser
    from armtrack.studies import StoreError, sweep as sweep_module

    args = build_parser().parse_args(["tune", "t.toml", "--out", "o", "--wait"])
    assert args.wait is True
    digests = iter([{"/robots/arm.urdf": "a" * 64}, {"/robots/arm.urdf": "b" * 64}])
    monkeypatch.setattr(sweep_module, "file_digests", lambda files: next(digests))
    tune(TuneSpec.from_dict(tiny()), tmp_path / "o", workers=1, trials=1, validate=False)
    with pytest.raises(StoreError) as info:
        tune(TuneSpec.from_dict(tiny()), tmp_path / "o", workers=1, trials=1, validate=False)
    assert str(info.value).startswith("robot file /robots/arm.urdf changed since this store was created")
    assert str(info.value).endswith(f"put it back, or re-run `armtrack tune` into another --out folder than "
                                    f"{tmp_path / 'o'}")


def test_machines_lost_in_the_evaluation_name_the_tune_command(tmp_path, monkeypatch):
    from armtrack.studies import execute

    def lost(sweep, out, executor=None, *, resume=None, **kw):
        raise InfrastructureError(f"lost the Dask scheduler at tcp://x; to resume: {resume}", cause="lost")

    monkeypatch.setattr(execute, "run", lost)
    with pytest.raises(InfrastructureError) as info:
        tune(TuneSpec.from_dict(tiny()), tmp_path / "o", workers=1, trials=1, resume="armtrack tune t.toml --out o")
    assert str(info.value).endswith("to resume: armtrack tune t.toml --out o")


def test_tune_wait_on_a_folder_being_tuned_resumes_after_it_and_says_what_it_found(tmp_path):
    import tomli_w

    from armtrack.scenario.core import toml_safe

    f = tmp_path / "tiny.toml"
    f.write_text(tomli_w.dumps(toml_safe(tiny(budget={"trials": 8, "batch_size": 2}))))
    out = tmp_path / "o"
    cmd = [sys.executable, "-m", "armtrack.cli", "tune", str(f), "--out", str(out), "--workers", "1", "--no-figures"]
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[2] / "src")}
    first = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.time() + 120
        while time.time() < deadline and f"PID {first.pid}" not in ((out / ".tune.lock").read_text()
                                                                    if (out / ".tune.lock").exists() else ""):
            time.sleep(0.02)
        second = subprocess.run(cmd + ["--wait"], env=env, capture_output=True, text=True, timeout=600)
        assert first.wait(timeout=300) == 0
    finally:
        if first.poll() is None:
            first.kill()
    assert second.returncode == 0, second.stderr
    assert "tune: resuming: 8 of 8 trials stored, nothing to do but the evaluation" in second.stderr
    assert "infeas." in second.stdout.splitlines()[1] and len(history(out, "ctc")) == 8


def test_importances_need_two_complete_trials():
    """One complete trial ranks nothing (Optuna then gives every parameter the same share):
    no importances, and the figure says too few."""
    from armtrack.studies.tuning import _importances

    study = optuna.create_study(sampler=optuna.samplers.RandomSampler(seed=0))
    dists = {"a": optuna.distributions.FloatDistribution(0.0, 1.0), "b": optuna.distributions.FloatDistribution(0.0, 1.0)}
    t = study.ask(dists)
    study.tell(t, t.params["a"])
    assert _importances(study) is None
    for _ in range(20):
        t = study.ask(dists)
        study.tell(t, t.params["a"])  # the objective reads a alone
    imp = _importances(study)
    assert set(imp) == {"a", "b"} and imp["a"] > imp["b"]
