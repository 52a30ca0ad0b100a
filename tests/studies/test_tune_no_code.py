"""A tune folder is data: resuming a CMA-ES tune unpickles nothing from ``tune.sqlite``
(its state is rebuilt from the stored trials), kill -9 then a re-run gives the undisturbed
study, and a folder of an older store format is refused naming its version."""

import os
import pickle
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest

optuna = pytest.importorskip("optuna")
pytest.importorskip("cmaes")

from armtrack.studies import TuneSpec, tune  # noqa: E402
from armtrack.studies.store import StoreError  # noqa: E402
from armtrack.studies.tuning import STUDY_DB, TUNE_FORMAT  # noqa: E402

from test_tune import history, tiny  # noqa: E402

optuna.logging.set_verbosity(optuna.logging.WARNING)

# p95 is never pruned, so every trial reaches CMA-ES; 2 parameters give a population of
# 6, so 10 trials tell it one generation (trials 0-5) and ask trials 7-9 after it.
TRIALS = 10


def cma(trials: int = TRIALS) -> dict:
    return tiny(sampler={"name": "cmaes", "penalty": 1.0}, objective={"metric": "band_rad", "aggregate": "p95"},
                budget={"trials": trials, "batch_size": 2})


@pytest.fixture(scope="module")
def undisturbed(tmp_path_factory):
    out = tmp_path_factory.mktemp("cma")
    tune(TuneSpec.from_dict(cma()), out, workers=1, validate=False)
    return out


class _Payload:
    """Unpickling it makes a folder: the sign that code ran."""

    def __init__(self, path: Path):
        self.path = str(path)

    def __reduce__(self):
        return (os.mkdir, (self.path,))


def _plant(out: Path, marker: Path) -> int:
    """Put the payload where Optuna's CmaEsSampler looks for its pickled optimizer (and in
    every other attribute table of every trial); returns how many trials got it."""
    blob = pickle.dumps(_Payload(marker)).hex()
    with sqlite3.connect(out / STUDY_DB) as db:
        ids = [r[0] for r in db.execute("SELECT trial_id FROM trials WHERE state = 'COMPLETE'")]
        for tid in ids:
            for table in ("trial_system_attributes", "trial_user_attributes"):
                db.execute(f"INSERT OR REPLACE INTO {table} (trial_id, key, value_json) VALUES (?, ?, ?)",
                           (tid, "cma:optimizer:0", f'"{blob}"'))
    db.close()
    return len(ids)


def test_the_rebuilt_state_has_told_the_first_population(undisturbed):
    from armtrack.studies.cma import RebuiltCmaEs

    h = history(undisturbed, "ctc")
    assert len(h) == TRIALS and all(x[0] == "COMPLETE" for x in h)
    study = optuna.load_study(study_name="ctc", storage=f"sqlite:///{undisturbed / STUDY_DB}")
    trials = study.get_trials()
    s = RebuiltCmaEs(TuneSpec.from_dict(cma()).search["ctc"], seed=1)
    assert s.rebuild(trials[:5]).generation == 0 and s.rebuild(trials[:6]).generation == 1
    # trials 7-9 were asked after it: the state moved from the box's centre
    assert not (s.rebuild(trials[:6]).mean == s.rebuild(trials[:5]).mean).all()


def test_a_pickled_payload_in_the_trials_never_runs_and_the_resumed_study_is_undisturbed(undisturbed, tmp_path):
    out, marker = tmp_path / "planted", tmp_path / "pwned"
    tune(TuneSpec.from_dict(cma(7)), out, workers=1, validate=False)
    assert _plant(out, marker) == 7
    tune(TuneSpec.from_dict(cma()), out, workers=1, validate=False)  # extends to 10: asks after a generation
    assert not marker.exists()
    assert history(out, "ctc") == history(undisturbed, "ctc")


def test_kill_9_of_a_cma_es_tune_then_a_rerun_gives_the_undisturbed_study(undisturbed, tmp_path):
    import tomli_w

    from armtrack.scenario.core import toml_safe

    f = tmp_path / "cma.toml"
    f.write_text(tomli_w.dumps(toml_safe(cma())))
    out = tmp_path / "killed"
    cmd = [sys.executable, "-m", "armtrack.cli", "tune", str(f), "--out", str(out), "--workers", "1", "--no-figures"]
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[2] / "src")}
    p = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    n = 0
    try:
        deadline = time.time() + 180
        while time.time() < deadline:  # kill after the generation is told: 8 of 10 (mid-batch of 2)
            time.sleep(0.05)
            try:
                with sqlite3.connect(f"file:{out / STUDY_DB}?mode=ro", uri=True) as db:
                    n = db.execute("SELECT COUNT(*) FROM trials WHERE state IN ('COMPLETE', 'PRUNED')").fetchone()[0]
            except sqlite3.Error:
                continue
            if n >= 8:
                break
        os.kill(p.pid, signal.SIGKILL)
        p.wait()
    finally:
        try:
            os.killpg(p.pid, signal.SIGKILL)  # its pool workers
        except ProcessLookupError:
            pass
    assert 8 <= n < TRIALS
    r = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    assert history(out, "ctc") == history(undisturbed, "ctc")


def test_a_tune_folder_of_an_older_format_is_refused_naming_its_version(tmp_path, capsys):
    import tomli_w

    from armtrack.cli import main
    from armtrack.scenario.core import toml_safe

    f, out = tmp_path / "cma.toml", tmp_path / "old"
    f.write_text(tomli_w.dumps(toml_safe(cma())))
    cmd = ["tune", str(f), "--out", str(out), "--workers", "1", "--no-figures", "--trials"]
    assert main(cmd + ["1"]) == 0
    with sqlite3.connect(out / STUDY_DB) as db:  # a store written before the format was recorded
        db.execute("DELETE FROM study_user_attributes WHERE key = 'format_version'")
    db.close()
    capsys.readouterr()
    assert main(cmd + ["2"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(
        f"armtrack: error: {out / STUDY_DB}: tune store format version 1, this armtrack reads version {TUNE_FORMAT} "
        "(since version 2 CMA-ES's state is rebuilt from the stored trials")
    assert err.endswith("); use another --out folder\n")
    with pytest.raises(StoreError, match="tune store format version 1"):
        tune(TuneSpec.from_dict(cma(2)), out, workers=1, validate=False)
    assert len(history(out, "ctc")) == 1  # nothing was read into it or added
