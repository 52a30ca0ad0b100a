"""The run store as a shared file: one coordinator per folder (two started together, on a
fresh and on an existing store), robot files tied to the store, readers that leave no
trace, stores of an older schema refused with the reason."""

import json
import os
import socket
import sqlite3
import subprocess
import sys
import time
import tomllib
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest
import tomli_w
from conftest import short_base

from armtrack.scenario import builtin_scenario_path
from armtrack.studies import RunStore, StoreError, Sweep, load_results, run
from armtrack.studies.execute import run_batch
from armtrack.studies import sweep as sweep_module

ENV = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path))

# A coordinator in its own process: loads the sweep, says "ready", starts on "go".
COORDINATOR = r"""
import json, os, sys
from concurrent.futures import ThreadPoolExecutor
from armtrack.studies import Sweep, run
sweep = Sweep.from_toml(sys.argv[1])
kw = {"wait": True} if sys.argv[3] == "wait" else {}
print("ready", flush=True)
sys.stdin.readline()
try:
    with ThreadPoolExecutor(1) as ex:
        s = run(sweep, sys.argv[2], ex, **kw)
    print(json.dumps({"pid": os.getpid(), "done": s["done"], "skipped": s["skipped"]}), flush=True)
except Exception as exc:
    print(json.dumps({"pid": os.getpid(), "error": type(exc).__name__, "busy": str(exc)}), flush=True)
"""


def _write_sweep(tmp_path, samples=3) -> Path:
    path = tmp_path / "sweep.toml"
    path.write_text(tomli_w.dumps({"base": short_base(0.5), "controllers": ["afnnc", "smc"],
                                   "monte_carlo": {"samples": samples, "seed": 2,
                                                   "payload": {"low": 1.0, "high": 3.0, "apply": "absolute"}}}))
    return path


def _together(path, out, mode):
    """Two coordinators on ``out``, released at the same moment; their JSON answers."""
    procs = [subprocess.Popen([sys.executable, "-c", COORDINATOR, str(path), str(out), mode], env=ENV, text=True,
                              stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE) for _ in range(2)]
    try:
        for p in procs:
            assert p.stdout.readline().strip() == "ready", p.stderr.read()
        for p in procs:
            p.stdin.write("go\n")
            p.stdin.flush()
        answers = []
        for p in procs:
            out_text, err = p.communicate(timeout=300)
            assert p.returncode == 0, err
            answers.append(json.loads(out_text.strip().splitlines()[-1]))
        return answers
    finally:
        for p in procs:
            if p.poll() is None:
                p.kill()


@pytest.mark.parametrize("existing", [False, True], ids=["fresh", "existing"])
def test_two_coordinators_started_together_one_writes_the_other_is_told_who(tmp_path, existing):
    path = _write_sweep(tmp_path)
    sweep = Sweep.from_toml(path)
    out = tmp_path / "out"
    kept = 0
    if existing:  # a store that holds two of the six runs
        with ThreadPoolExecutor(1) as ex:
            run(sweep, out, ex)
        con = sqlite3.connect(out / "runs.sqlite")
        con.execute("DELETE FROM runs WHERE rowid > 2")
        con.commit()
        con.close()
        kept = 2
    answers = _together(path, out, "fail")
    ran = [a for a in answers if "done" in a]
    busy = [a for a in answers if a.get("error") == "StoreBusyError"]
    assert len(ran) == 1 and len(busy) == 1, answers
    assert ran[0]["done"] == len(sweep) and ran[0]["skipped"] == kept  # no run computed twice
    assert busy[0]["busy"] == (f"{out}: another sweep (PID {ran[0]['pid']} on host {socket.gethostname()}) is "
                               "writing there; wait for it to end (--wait), or use another --out folder")
    res = load_results(out)
    assert len(res) == len(sweep) and len({r.run_id for r in res}) == len(sweep)
    assert not (out / ".runs.sqlite.creating").exists()


def test_with_wait_the_second_coordinator_waits_and_does_no_run_twice(tmp_path):
    path = _write_sweep(tmp_path)
    answers = sorted(_together(path, tmp_path / "out", "wait"), key=lambda a: a["skipped"])
    n = len(Sweep.from_toml(path))
    assert [(a["done"], a["skipped"]) for a in answers] == [(n, 0), (n, n)]


def test_a_killed_coordinator_frees_its_folder(tmp_path):
    """The kernel releases the lock of a process that dies, however it dies."""
    path = _write_sweep(tmp_path, samples=1)
    out = tmp_path / "out"
    p = subprocess.Popen([sys.executable, "-c", "import sys; from armtrack.studies import RunStore\n"
                          "s = RunStore(sys.argv[1], 'h' * 32, schema_version=3)\nprint('locked', flush=True)\n"
                          "import time; time.sleep(600)", str(out)], env=ENV, stdout=subprocess.PIPE, text=True)
    try:
        assert p.stdout.readline().strip() == "locked"
        with pytest.raises(StoreError, match=rf"another sweep \(PID {p.pid} on host "):
            RunStore(out, "h" * 32, schema_version=3)
    finally:
        p.kill()
        p.wait()
    RunStore(out, "h" * 32, schema_version=3).close()
    assert path.exists()


# ------------------------------------------------------------------------------ robot files
def _panda_sweep(tmp_path) -> Path:
    from armtrack.robots import panda_urdf_path

    (tmp_path / "robot").mkdir()
    urdf = tmp_path / "robot" / "arm.urdf"
    urdf.write_bytes(panda_urdf_path().read_bytes())
    base = tomllib.loads(builtin_scenario_path("panda_tracking").read_text())
    base.update(duration_s=0.2, events=[], metrics={})
    base["robot"] = {"urdf": "robot/arm.urdf"}
    path = tmp_path / "sweep.toml"
    path.write_text(tomli_w.dumps({"base": base, "controllers": ["pd"],
                                   "monte_carlo": {"samples": 2, "seed": 1,
                                                   "payload": {"low": 0.1, "high": 0.5, "apply": "absolute"}}}))
    return path


def _edit_a_link_mass(urdf: Path) -> None:
    text = urdf.read_text()
    i = text.index('<mass value="')
    j = text.index('"', i + len('<mass value="'))
    urdf.write_text(text[:i] + f'<mass value="{float(text[i + 13:j]) * 1.5!r}' + text[j:])


def test_a_urdf_edited_between_two_runs_of_the_sweep_is_refused(tmp_path):
    path = _panda_sweep(tmp_path)
    urdf = (tmp_path / "robot" / "arm.urdf").resolve()
    out = tmp_path / "out"
    with ThreadPoolExecutor(1) as ex:
        run(Sweep.from_toml(path), out, ex)
        con = sqlite3.connect(out / "runs.sqlite")
        con.execute("DELETE FROM runs WHERE rowid > 1")  # one run still to do
        con.commit()
        con.close()
        _edit_a_link_mass(urdf)
        with pytest.raises(StoreError) as info:
            run(Sweep.from_toml(path), out, ex)
    assert str(info.value).startswith(f"robot file {urdf} changed since this store was created (sha256 ")
    assert len(load_results(out)) == 1  # nothing run on the edited robot
    assert Sweep.from_toml(path).files == (str(urdf),)
    meta = dict(sqlite3.connect(out / "runs.sqlite").execute("SELECT key, value FROM meta"))
    assert set(json.loads(meta["files"])) == {str(urdf)}


def test_a_worker_refuses_a_robot_file_edited_during_the_sweep(tmp_path):
    path = _panda_sweep(tmp_path)
    sweep = Sweep.from_toml(path)
    urdf = sweep.files[0]
    digests = sweep_module.file_digests(sweep.files)
    _edit_a_link_mass(Path(urdf))
    spec = next(iter(sweep.runs()))
    with pytest.raises(StoreError, match=f"robot file {urdf} changed since this store was created"):
        run_batch(json.dumps(sweep.normalized()), [(spec.controller, 0, 0, spec.run_id)], {}, str(sweep.base_dir),
                  None, digests)


# ------------------------------------------------------------------------------ readers, schema
def test_readers_leave_no_file_and_see_a_partial_store(tmp_path):
    path = _write_sweep(tmp_path)
    sweep = Sweep.from_toml(path)
    out = tmp_path / "out"
    with ThreadPoolExecutor(1) as ex:
        run(sweep, out, ex)
    files = sorted(os.listdir(out))
    assert files == [".lock", "runs.sqlite"]  # checkpointed: no -wal, no -shm
    mtime = (out / "runs.sqlite").stat().st_mtime_ns
    res = load_results(out)
    assert sorted(os.listdir(out)) == files and (out / "runs.sqlite").stat().st_mtime_ns == mtime
    assert len(res) == res.total == len(sweep) and not res.partial
    # a store still being filled: a writer holds it (WAL mode) while a reader reads
    con = sqlite3.connect(out / "runs.sqlite")
    con.execute("DELETE FROM runs WHERE rowid > 2")
    con.commit()
    con.close()
    writer = RunStore(out, sweep.hash, schema_version=sweep_module.SCHEMA_VERSION,
                      files=sweep_module.file_digests(sweep.files), total=6)
    try:
        writer.add({"run_id": "x" * 24, "controller": "smc", "params": {}, "metrics": {}, "status": "ok"})
        res = load_results(out)
        assert res.partial and (len(res), res.total) == (3, len(sweep))
    finally:
        writer.close()
    assert sorted(os.listdir(out)) == files
    load_results(out)
    assert sorted(os.listdir(out)) == files


def test_an_older_schema_is_refused_with_the_reason(tmp_path):
    path = _write_sweep(tmp_path, samples=1)
    sweep = Sweep.from_toml(path)
    with ThreadPoolExecutor(1) as ex:
        run(sweep, tmp_path, ex)
        con = sqlite3.connect(tmp_path / "runs.sqlite")
        con.execute("UPDATE meta SET value = '3' WHERE key = 'schema_version'")
        con.commit()
        con.close()
        for call in (lambda: run(sweep, tmp_path, ex), lambda: load_results(tmp_path)):
            with pytest.raises(StoreError) as info:
                call()
            assert str(info.value) == (
                f"{tmp_path / 'runs.sqlite'}: run store schema version 3, this armtrack reads version 4 (since "
                "version 4 a store records the sha256 of the robot files its runs read and keeps no run lost to a "
                "worker, the pool or the scheduler as a failure); re-run `armtrack sweep` into another --out folder")


def test_a_folder_the_caller_owns_is_run_afresh_on_another_store_but_never_when_busy(tmp_path):
    from armtrack.studies.store import StoreBusyError, StoreError, run_owned
    from armtrack.studies.tuning import TuneBusyError

    folder, calls, resets = tmp_path / "study", [], []
    folder.mkdir()
    (folder / "old").write_text("x")

    def run():
        calls.append(sorted(p.name for p in folder.iterdir()) if folder.exists() else None)
        if len(calls) == 1:
            raise StoreError("holds another version")
        return "done"

    assert run_owned(run, folder, reset=lambda: resets.append(1)) == "done"
    assert calls == [["old"], None] and resets == [1]  # deleted, reset, run again
    for busy in (StoreBusyError("held by pid 1"), TuneBusyError("held by pid 1")):
        def held():
            raise busy
        with pytest.raises(StoreBusyError):
            run_owned(held, folder.parent)
        assert folder.parent.exists()  # never deleted
