"""The tuner on machines that fail, as sweeps are (test_studies_faults.py): Dask workers
and schedulers killed with SIGKILL, runs lost again and again. A lost run is never a
trial's result: the tune either completes with the study an undisturbed one makes, or
stops in one line (InfrastructureError) and the same call completes it."""

import os
import signal
import threading
import time

import pytest
from conftest import Flaky, killer, short_base

optuna = pytest.importorskip("optuna")

from armtrack.errors import InfrastructureError  # noqa: E402
from armtrack.studies import TuneSpec, load_results, tune  # noqa: E402
from armtrack.studies.tuning import study_storage  # noqa: E402

pytestmark = pytest.mark.usefixtures("deadline")
optuna.logging.set_verbosity(optuna.logging.WARNING)


def spec() -> TuneSpec:
    return TuneSpec.from_dict(spec_data())


def spec_data(trials: int = 6) -> dict:
    # 6 trials of ctc (the base gains, then batches of 3), 3 plants each, runs of 1.5 s. The
    # box keeps the limits (a higher Λ exceeds a velocity limit) and a p95 is never pruned, so
    # when the second trial ends the batch's third is half run whatever points the sampler
    # proposes: a kill then leaves it stored draws for the resume to reuse
    return ({
        "name": "faults", "base": short_base(1.5), "controllers": ["ctc"], "seed": 3, "draws": 3,
        "validation_draws": 3, "monte_carlo": {"seed": 7, "payload": {"low": 1.0, "high": 3.5, "apply": "absolute"}},
        "objective": {"metric": "band_rad", "aggregate": "p95"}, "budget": {"trials": trials, "batch_size": 3},
        "search": {"ctc": {"gains.kd": {"low": 50.0, "high": 500.0, "log": True},
                           "gains.lam": {"low": 5.0, "high": 60.0, "log": True}}}})


def history(out) -> list:
    study = optuna.load_study(study_name="ctc", storage=study_storage(out))
    return [(t.number, t.state.name, t.params, t.value, t.user_attrs.get("outcome"))
            for t in study.get_trials() if t.state.name in ("COMPLETE", "PRUNED")]


def finished(h) -> list:
    """The finished trials without their numbers (a trial cut short and run again takes a
    new number)."""
    return [x[1:] for x in h]


def runs(out) -> dict:
    return {r.run_id: (r.status, r.metrics) for r in load_results(out)}


def as_undisturbed(out, reference: dict) -> bool:
    """Every run a finished trial used is stored as the undisturbed tune made it, every
    other stored run too, and nothing failed. (Which draws of a trial that a draw prunes
    also ran depends on the timing; they are stored, not used.)"""
    stored = runs(out)
    study = optuna.load_study(study_name="ctc", storage=study_storage(out))
    used = {i for t in study.get_trials() if t.state.name in ("COMPLETE", "PRUNED") for i in t.user_attrs["run_ids"]}
    return used <= stored.keys() & reference.keys() and all(stored[k] == reference.get(k, stored[k]) for k in stored) \
        and all(v[0] != "failed" for v in stored.values())


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The undisturbed tune, on one local process."""
    out = tmp_path_factory.mktemp("undisturbed")
    tune(spec(), out, workers=1, validate=False)
    return history(out), runs(out)


def test_all_dask_workers_killed_come_back_and_the_tune_completes(reference, tmp_path):
    from armtrack.studies import dask_executor

    client = dask_executor(local_workers=2)
    try:
        pids = list(client.run(os.getpid).values())

        def kill_when_both_run():  # (a run that ended but was not yet fetched is recomputed, not lost)
            deadline = time.monotonic() + 60
            while not all(client.processing().values()) and time.monotonic() < deadline:
                time.sleep(0.01)
            for p in pids:
                os.kill(p, signal.SIGKILL)

        progress, state = killer(2, threading.Thread(target=kill_when_both_run).start)
        summary = tune(spec(), tmp_path, client, validate=False, progress=progress)
    finally:
        client.close()
        client.cluster.close(timeout=30)
    assert state["killed"] and len(pids) == 2
    assert summary["stats"]["retried"] >= 1
    assert history(tmp_path) == reference[0]
    assert as_undisturbed(tmp_path, reference[1])


def test_no_dask_worker_comes_back_stops_then_resumes(reference, tmp_path, external):
    cl = external(nanny=False)
    client = cl.client()
    try:
        progress, state = killer(2, lambda: os.kill(cl.worker.pid, signal.SIGKILL))
        t0 = time.monotonic()
        with pytest.raises(InfrastructureError) as info:
            tune(spec(), tmp_path, client, validate=False, progress=progress, worker_timeout_s=3.0,
                 resume=f"armtrack tune FILE --out {tmp_path}")
        waited = time.monotonic() - t0
        msg = str(info.value)
        assert "every Dask worker was lost and none came back within 3 s" in msg and "\n" not in msg
        assert f"{info.value.remaining} of 6 trials still to do" in msg and 0 < info.value.remaining <= 4
        assert msg.endswith(f"to resume: armtrack tune FILE --out {tmp_path}")
        stored = runs(tmp_path)
        assert stored and all(stored[k] == reference[1].get(k, stored[k]) and stored[k][0] != "failed" for k in stored)
        assert waited < 120
        cl.add_worker()
        client.wait_for_workers(1, timeout=120)
        summary = tune(spec(), tmp_path, client, validate=False)
    finally:
        client.close()
    assert summary["stats"]["reused"] >= 1
    assert finished(history(tmp_path)) == finished(reference[0])
    assert as_undisturbed(tmp_path, reference[1])


def test_dask_scheduler_killed_stops_then_resumes(reference, tmp_path, external):
    cl = external(nanny=True)
    client = cl.client(timeout="3s")
    try:
        progress, state = killer(2, lambda: os.kill(cl.scheduler.pid, signal.SIGKILL))
        with pytest.raises(InfrastructureError) as info:
            tune(spec(), tmp_path, client, validate=False, progress=progress)
    finally:
        client.close()
        cl.close()
    msg = str(info.value)
    assert msg.startswith("lost the Dask scheduler at tcp://") and "\n" not in msg
    assert f"{info.value.remaining} of 6 trials still to do" in msg and 0 < info.value.remaining <= 4
    stored = runs(tmp_path)
    assert stored and all(stored[k] == reference[1].get(k, stored[k]) and stored[k][0] != "failed" for k in stored)
    cl2 = external(nanny=False)
    client = cl2.client()
    try:
        tune(spec(), tmp_path, client, validate=False)
    finally:
        client.close()
    assert finished(history(tmp_path)) == finished(reference[0])
    assert as_undisturbed(tmp_path, reference[1])


def test_a_killed_pool_process_stops_in_one_line_then_resumes(reference, tmp_path):
    import multiprocessing as mp

    before = {p.pid for p in mp.active_children()}

    def kill_one():
        pool = [p for p in mp.active_children() if p.name.startswith("SpawnProcess") and p.pid not in before]
        os.kill(pool[0].pid, signal.SIGKILL)

    progress, state = killer(2, kill_one)
    with pytest.raises(InfrastructureError) as info:
        tune(spec(), tmp_path, workers=2, validate=False, progress=progress)
    msg = str(info.value)
    assert msg.startswith("a process of the local pool died (BrokenProcessPool") and "\n" not in msg
    assert f"{info.value.remaining} of 6 trials still to do" in msg and 0 < info.value.remaining <= 4
    tune(spec(), tmp_path, workers=2, validate=False)
    assert finished(history(tmp_path)) == finished(reference[0])
    assert as_undisturbed(tmp_path, reference[1])


# ------------------------------------------------------------------------------ the sweep engine's retry rule
def _run_id(trial: int, draw: int, reference) -> str:
    h = {x[0]: x for x in reference[0]}
    return spec().sweep.spec_at("ctc", h[trial][2], draw).run_id


def test_a_run_lost_twice_then_run_gives_the_undisturbed_study(reference, tmp_path):
    doomed = [_run_id(0, 0, reference), _run_id(1, 1, reference), _run_id(2, 0, reference)]
    with Flaky(doomed, times=2, delay_s=0.05) as ex:
        summary = tune(spec(), tmp_path, ex, workers=1, validate=False)
    assert all(ex.lost[i] == 2 for i in doomed)
    assert summary["stats"]["retried"] == 6
    assert history(tmp_path) == reference[0]
    assert as_undisturbed(tmp_path, reference[1])


def test_a_run_that_kills_its_worker_three_times_is_a_failed_draw_of_an_infeasible_trial(reference, tmp_path):
    killer_id = _run_id(1, 0, reference)  # the first draw of the first sampled trial
    with Flaky({killer_id}, after_another=True) as ex:
        summary = tune(spec(), tmp_path, ex, workers=1, validate=False)
    assert ex.lost[killer_id] == 3 and summary["stats"]["retried"] == 2
    rec = next(r for r in load_results(tmp_path) if r.run_id == killer_id)
    assert rec.status == "failed" and rec.error.startswith("worker died running it ×3 (last: KilledWorker")
    assert rec.params["trial"] == 1
    h = history(tmp_path)
    assert len(h) == 6 and h[:1] == reference[0][:1]  # the budget is met; the base trial as undisturbed
    assert h[1][2] == reference[0][1][2] and h[1][1:] != reference[0][1][1:]
    study = optuna.load_study(study_name="ctc", storage=study_storage(tmp_path))
    t1 = study.trials[1]
    assert t1.user_attrs["outcome"] == "infeasible" and t1.user_attrs["reason"].startswith(
        "draw 0: failed (worker died running it ×3")


def test_every_task_lost_with_no_run_finishing_is_the_infrastructure(tmp_path):
    with Flaky((), everything=True, delay_s=0.01) as ex:
        with pytest.raises(InfrastructureError) as info:
            tune(spec(), tmp_path, ex, workers=1, validate=False)
    msg = str(info.value)
    assert "was lost with its worker 3 times and no run finished in between (last: KilledWorker" in msg
    assert "6 of 6 trials still to do" in msg and "\n" not in msg
    assert runs(tmp_path) == {}  # nothing lost was stored as a failure


# ------------------------------------------------------------------------------ the command line
def _tune_file(tmp_path, trials: int = 6):
    import tomli_w

    path = tmp_path / "tune.toml"
    path.write_text(tomli_w.dumps(spec_data(trials)))
    return path


def test_the_command_line_says_a_lost_scheduler_in_one_line(tmp_path, external):
    """As a sweep's (test_studies_faults.py): besides the progress lines, stderr holds one
    line, the last, naming the scheduler and the command that resumes; exit 1."""
    from conftest import ENV, armtrack, messages, wait_for_rows

    cl = external(nanny=True)
    path, out = _tune_file(tmp_path), tmp_path / "out"
    proc = armtrack("tune", path, "--out", out, "--scheduler", cl.address, "--no-figures",
                    env=dict(ENV, DASK_DISTRIBUTED__COMM__TIMEOUTS__CONNECT="3s"))
    try:
        assert wait_for_rows(proc, out / "runs.sqlite", 2) >= 2 and proc.poll() is None
        os.kill(cl.scheduler.pid, signal.SIGKILL)
        _, err = proc.communicate(timeout=240)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 1, err
    said = messages(err, "tune")
    assert len(said) == 1 and said[0] == err.strip().splitlines()[-1], err
    assert "Traceback" not in err
    assert said[0].startswith(f"armtrack: error: lost the Dask scheduler at {cl.address} (it stopped answering); ")
    assert said[0].endswith(f"to resume: armtrack tune {path} --out {out} --scheduler {cl.address}")


def _gone(p) -> bool:
    import psutil

    try:
        return p.status() == psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        return True


def test_the_pool_of_a_coordinator_killed_with_sigkill_ends_within_5_s(tmp_path):
    """kill -9 of a tune's coordinator alone: its pool workers and multiprocessing's
    resource tracker end with it, within 5 s."""
    import psutil
    from conftest import armtrack, wait_for_rows

    out = tmp_path / "out"
    proc = armtrack("tune", _tune_file(tmp_path, trials=40), "--out", out, "--workers", "2", "--no-figures")
    children = []
    try:
        assert wait_for_rows(proc, out / "runs.sqlite", 1) >= 1 and proc.poll() is None
        children = psutil.Process(proc.pid).children(recursive=True)
        names = [" ".join(c.cmdline()) for c in children]
        assert sum("resource_tracker" in n for n in names) == 1 and len(children) == 3, names
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
        deadline = time.monotonic() + 5.0
        while not all(_gone(c) for c in children) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert [" ".join(c.cmdline()) for c in children if not _gone(c)] == []
    finally:
        for c in children:
            if not _gone(c):
                c.kill()
        if proc.poll() is None:
            proc.kill()
            proc.wait()
