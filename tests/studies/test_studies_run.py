"""Running sweeps: the same stored metrics on every executor, failures recorded, stores
that do not match refused, resume."""

import json
import sqlite3
from concurrent.futures import ThreadPoolExecutor

import pytest
from conftest import mc_sweep, short_base

from armtrack.studies import StoreError, Sweep, load_results, run
from armtrack.studies.execute import run_one
from armtrack.studies.sweep import SCHEMA_VERSION


def _metrics(out):
    return {r.run_id: (r.controller, r.status, r.metrics) for r in load_results(out)}


@pytest.fixture(scope="module")
def sweep():
    # a grid and a Monte Carlo draw together: 2 lam x 2 draws x 2 controllers
    return Sweep.from_dict(mc_sweep(samples=2, grid={"gains.lam": [30.0, 50.0]}))


@pytest.fixture(scope="module")
def reference(sweep):
    """Every run measured in this process, one after the other."""
    return {s.run_id: (s.controller, r["status"], r["metrics"])
            for s in sweep.runs() for r in [run_one(s, sweep.metrics["named"], None, None)]}


def test_pool_of_1_and_2_and_dask_store_identical_metrics(sweep, reference, tmp_path):
    import distributed  # in the test extra: CI has it
    assert len(reference) == len(sweep) == 8
    run(sweep, tmp_path / "p1", workers=1)
    run(sweep, tmp_path / "p2", workers=2)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False,  # inproc://: no socket
                                  dashboard_address="127.0.0.1:0") as cl, \
            distributed.Client(cl) as client:
        seen = []
        run(sweep, tmp_path / "dask", client, progress=lambda d, f, t: seen.append((d, f, t)))
    assert seen[0] == (0, 0, 8) and seen[-1][0] == 8 and [s[0] for s in seen] == sorted(s[0] for s in seen)
    for name in ("p1", "p2", "dask"):
        assert _metrics(tmp_path / name) == reference, name
    # stored JSON is exact: floats round-trip bit for bit
    rec = next(iter(load_results(tmp_path / "p2")))
    assert rec.metrics == reference[rec.run_id][2]


def test_diverging_run_is_recorded_and_others_complete(tmp_path):
    d = {"base": short_base(), "controllers": ["pd", "smc"],
         "overrides": {"plant.saturate": False, "gains.tau_limit": 1e12},
         "grid": {"gains.kd": [200.0, 1e6]}}
    s = Sweep.from_dict(d)
    with ThreadPoolExecutor(2) as ex:
        summary = run(s, tmp_path, ex)
    res = load_results(tmp_path)
    status = {(r.controller, r.params["gains.kd"]): r.status for r in res}
    assert status[("pd", 1e6)] == "diverged" and status[("smc", 1e6)] == "diverged"
    assert status[("pd", 200.0)] == "ok" and status[("smc", 200.0)] == "ok"
    assert summary["diverged"] == 2 and summary["done"] == 4
    bad = next(r for r in res if r.status == "diverged")
    assert "diverged at t =" in bad.error and "left its position limits" in bad.error
    assert bad.metrics["steady_state_error_rad"] is None  # its window was never reached


def test_failed_run_is_recorded_with_its_error(tmp_path):
    # a drawn link mass of exactly zero is not a plant: that run fails, the sweep goes on
    d = mc_sweep(samples=2)
    d["controllers"] = ["pd"]
    d["monte_carlo"] = {"samples": 2, "seed": 0, "link_mass": {"dist": "normal", "mean": -1.0, "std": 0.0}}
    s = Sweep.from_dict(d)
    with ThreadPoolExecutor(1) as ex:
        summary = run(s, tmp_path, ex)
    assert summary["failed"] == 2
    rec = load_results(tmp_path)[0]
    assert rec.status == "failed" and "link_mass_scale[0]: must be > 0" in rec.error and rec.metrics == {}


def test_resume_skips_finished_runs(sweep, tmp_path):
    with ThreadPoolExecutor(2) as ex:
        first = run(sweep, tmp_path, ex)
        again = run(sweep, tmp_path, ex)
    assert first["done"] == 8 and first["skipped"] == 0
    assert again["done"] == 8 and again["skipped"] == 8 and again["ok"] + again["limits_exceeded"] == 0
    con = sqlite3.connect(tmp_path / "runs.sqlite")
    assert con.execute("SELECT COUNT(*), COUNT(DISTINCT run_id) FROM runs").fetchone() == (8, 8)
    # the coordinator checkpointed and left the file without -wal/-shm (WAL only while it writes)
    assert con.execute("PRAGMA journal_mode").fetchone()[0] == "delete"
    meta = dict(con.execute("SELECT key, value FROM meta"))
    assert meta["schema_version"] == str(SCHEMA_VERSION) and meta["sweep_hash"] == sweep.hash
    assert Sweep.from_normalized(json.loads(meta["sweep"])).hash == sweep.hash


def test_other_sweeps_store_is_refused(sweep, tmp_path):
    other = Sweep.from_dict(mc_sweep(samples=1))
    with ThreadPoolExecutor(1) as ex:
        run(other, tmp_path, ex)
        with pytest.raises(StoreError, match=r"runs.sqlite: holds another sweep .* results are never mixed"):
            run(sweep, tmp_path, ex)
    assert len(load_results(tmp_path)) == 2  # untouched


@pytest.mark.parametrize("content", [b"this is not a database, just text\n" * 20, b"SQLite format 3\x00" + b"\xff" * 400])
def test_corrupt_store_is_refused(sweep, tmp_path, content):
    (tmp_path / "runs.sqlite").write_bytes(content)
    with pytest.raises(StoreError, match="runs.sqlite: not a usable run store"):
        run(sweep, tmp_path, ThreadPoolExecutor(1))
    with pytest.raises(StoreError, match="not a usable run store"):
        load_results(tmp_path)
    assert (tmp_path / "runs.sqlite").read_bytes() == content  # never overwritten


def test_foreign_sqlite_and_missing_store_are_refused(sweep, tmp_path):
    con = sqlite3.connect(tmp_path / "runs.sqlite")
    con.execute("CREATE TABLE t (x)")
    con.commit()
    con.close()
    with pytest.raises(StoreError, match="not an armtrack run store"):
        run(sweep, tmp_path, ThreadPoolExecutor(1))
    with pytest.raises(StoreError, match="no run store here"):
        load_results(tmp_path / "elsewhere")


def test_series_are_written_by_the_workers(tmp_path):
    from armtrack.sim import SimResult

    s = Sweep.from_dict({"base": short_base(), "controllers": ["pd"], "series": True})
    with ThreadPoolExecutor(1) as ex:
        run(s, tmp_path, ex)
    rec = load_results(tmp_path)[0]
    files = list((tmp_path / "series").iterdir())
    assert [f.name for f in files] == [f"{rec.run_id}.npz"]
    r = SimResult.load(files[0])
    assert r.controller == "pd" and len(r) == 501


def test_to_pandas(sweep, tmp_path):
    with ThreadPoolExecutor(2) as ex:
        run(sweep, tmp_path, ex)
    df = load_results(tmp_path).to_pandas()
    assert len(df) == 8
    assert {"run_id", "controller", "status", "wall_s", "draw", "gains.lam", "steady_state_error_rad", "steady_state_error_rad.j1"} <= set(df.columns)
    assert sorted(df["controller"].unique()) == ["afnnc", "smc"]


def test_a_task_carries_run_indices_and_the_worker_rebuilds_the_same_runs(sweep):
    """run_batch gets (controller, grid, draw) and the sweep's normalized JSON; the runs it
    rebuilds are the coordinator's, to the run id and the scenario."""
    from armtrack.studies.coordinator import worker_sweep as _worker_sweep
    from armtrack.studies.execute import run_batch

    text = json.dumps(sweep.normalized())
    rebuilt = _worker_sweep(text, None)
    assert rebuilt.hash == sweep.hash
    for spec in sweep.runs():
        again = rebuilt.spec(spec.controller, spec.grid_index, spec.draw_index)
        assert (again.run_id, again.params, again.scenario_dict) == (spec.run_id, spec.params, spec.scenario_dict)
    first = next(iter(sweep.runs()))
    [rec] = run_batch(text, [(first.controller, first.grid_index, first.draw_index, first.run_id)],
                      sweep.metrics["named"], None, None)
    direct = run_one(first, sweep.metrics["named"], None, None)
    assert rec["run_id"] == first.run_id
    assert (rec["status"], rec["metrics"]) == (direct["status"], direct["metrics"])


def test_grid_keys_out_of_sorted_order_keep_their_run_ids_through_an_executor(tmp_path):
    """The grid's key order fixes the product order (the grid indices): the runs a worker
    rebuilds, and the ids stored, are the coordinator's (a sorted round trip broke this)."""
    from armtrack.studies.execute import run_batch

    sw = Sweep.from_dict(mc_sweep(samples=1, grid={"gains.lam": [30.0, 50.0], "gains.kd": [100.0, 200.0]}))
    with ThreadPoolExecutor(2) as pool:
        run(sw, tmp_path / "g", pool)
    res = load_results(tmp_path / "g")
    assert sorted(r.run_id for r in res) == sorted(s.run_id for s in sw.runs())
    assert all(r.status != "failed" for r in res)
    # a worker that rebuilt another run records a failure instead of running it
    spec = next(iter(sw.runs()))
    [rec] = run_batch(json.dumps(sw.normalized(), sort_keys=True), [(spec.controller, 3, 0, spec.run_id)],
                      sw.metrics["named"], None, None)
    assert rec["status"] == "failed" and "did not survive its round trip" in rec["error"]
