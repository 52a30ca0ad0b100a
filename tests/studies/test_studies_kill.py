"""A sweep killed with SIGKILL part way through, then re-run, ends with exactly N rows,
no duplicates, and the metrics of an uninterrupted sweep."""

import os
import signal
import sqlite3
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor

import tomli_w
from conftest import short_base

from armtrack.studies import Sweep, load_results, run


def _rows(db):
    if not db.exists():
        return 0
    try:
        con = sqlite3.connect(f"{db.as_uri()}?mode=ro", uri=True, timeout=1.0)
        try:
            return con.execute("SELECT COUNT(*) FROM runs").fetchone()[0]
        finally:
            con.close()
    except sqlite3.OperationalError:  # not created yet
        return 0


def test_sigkill_then_resume(tmp_path):
    base = short_base(2.0)
    data = {"base": base, "controllers": ["afnnc", "rbf", "smc", "ntsm"],
            "monte_carlo": {"samples": 8, "seed": 3, "payload": {"low": 1.0, "high": 3.0, "apply": "absolute"}}}
    path = tmp_path / "sweep.toml"
    path.write_text(tomli_w.dumps(data))
    sweep = Sweep.from_toml(path)
    n = len(sweep)
    assert n == 32
    out = tmp_path / "killed"
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path))
    proc = subprocess.Popen([sys.executable, "-m", "armtrack.cli", "sweep", str(path), "--out", str(out), "--workers", "1"],
                            env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, start_new_session=True)
    db = out / "runs.sqlite"
    deadline = time.monotonic() + 240
    try:
        while _rows(db) < 4 and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.01)
        at_kill = _rows(db)
        os.killpg(proc.pid, signal.SIGKILL)  # the coordinator and its workers, no clean-up
    finally:
        proc.wait(timeout=30)
    assert proc.returncode == -signal.SIGKILL, proc.stderr.read().decode()
    assert 4 <= at_kill < n, f"{at_kill} of {n} runs when killed: the sweep was not interrupted part way"
    kept = _rows(db)
    assert at_kill <= kept < n
    # a report of the killed sweep's store reads it as it is (its -wal holds committed
    # runs), says it is partial, and adds or removes no file
    before = sorted(os.listdir(out))
    partial = load_results(out)
    assert partial.partial and (len(partial), partial.total) == (kept, n)
    assert sorted(os.listdir(out)) == before
    # resume (in-process, one worker thread), and an uninterrupted sweep to compare with
    with ThreadPoolExecutor(1) as ex:
        summary = run(sweep, out, ex)
        run(sweep, tmp_path / "whole", ex)
    assert summary["skipped"] == kept and summary["done"] == n
    assert not [f for f in os.listdir(out) if f.endswith(("-wal", "-shm"))]  # checkpointed, journal_mode DELETE
    con = sqlite3.connect(db)
    assert con.execute("SELECT COUNT(*), COUNT(DISTINCT run_id) FROM runs").fetchone() == (n, n)
    resumed = {r.run_id: (r.status, r.metrics) for r in load_results(out)}
    whole = {r.run_id: (r.status, r.metrics) for r in load_results(tmp_path / "whole")}
    assert resumed == whole
    assert set(resumed) == {s.run_id for s in sweep.runs()}


def _gone(p) -> bool:
    import psutil

    try:
        return p.status() == psutil.STATUS_ZOMBIE  # ended; only its exit status is left to reap
    except psutil.NoSuchProcess:
        return True


def test_the_pool_of_a_coordinator_killed_with_sigkill_ends_within_5_s(tmp_path):
    """kill -9 of the coordinator alone (not its group): its pool workers and
    multiprocessing's resource tracker end with it, within 5 s."""
    import psutil
    from conftest import armtrack, wait_for_rows

    path = tmp_path / "sweep.toml"
    path.write_text(tomli_w.dumps({"base": short_base(2.0), "controllers": ["afnnc", "smc"],
                                   "monte_carlo": {"samples": 8, "seed": 3,
                                                   "payload": {"low": 1.0, "high": 3.0, "apply": "absolute"}}}))
    out = tmp_path / "out"
    proc = armtrack("sweep", path, "--out", out, "--workers", "2")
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
        alive = [" ".join(c.cmdline()) for c in children if not _gone(c)]
        assert alive == []
    finally:
        for c in children:
            if not _gone(c):
                c.kill()
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def test_reproduce_says_a_lost_pool_process_in_one_line_with_its_own_command(tmp_path):
    """A pool process of ``armtrack reproduce`` killed: one line, the last, naming what was
    lost and the reproduce command that resumes (not a staging folder's sweep); exit 1."""
    import psutil
    from conftest import armtrack, messages

    out = tmp_path / "report"
    proc = armtrack("reproduce", "--quick", "--out", out, "--workers", "2")
    lines = []
    try:
        for line in proc.stderr:  # the first run finished: the pool is at work
            lines.append(line)
            if line.startswith("reproduce: ") and " 0/" not in line:
                break
        pool = [c for c in psutil.Process(proc.pid).children() if "resource_tracker" not in " ".join(c.cmdline())]
        assert len(pool) == 2, lines
        pool[0].kill()
        _, rest = proc.communicate(timeout=600)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    err = "".join(lines) + rest
    said = [m for m in messages(err, "reproduce") if not m.startswith("compiling the simulation kernels")]
    assert proc.returncode == 1 and len(said) == 1 and said[0] == err.strip().splitlines()[-1], err
    assert said[0].startswith("armtrack: error: the executor broke (BrokenProcessPool") and "Traceback" not in err
    assert said[0].endswith(f"to resume: armtrack reproduce --quick --out {out} --workers 2")
