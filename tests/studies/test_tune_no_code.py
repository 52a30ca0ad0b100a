"""A tune folder is data: resuming a CMA-ES tune unpickles nothing from ``tune.journal``
(its state is rebuilt from the stored trials), kill -9 then a re-run gives the undisturbed
study, and a folder of an older store format is refused naming its version."""

import json
import os
import pickle
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

optuna = pytest.importorskip("optuna")
pytest.importorskip("cmaes")

from armtrack.studies import TuneSpec, tune  # noqa: E402
from armtrack.studies.store import StoreError  # noqa: E402
from armtrack.studies.tuning import STUDY_FILE, TUNE_FORMAT, study_storage  # noqa: E402

from test_tune import history, tiny, told  # noqa: E402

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
    the user attributes) of every complete trial, as operations of the journal just before
    each trial's completion; returns how many trials got it."""
    from optuna.storages.journal._storage import JournalOperation  # the journal's op codes (test only)

    blob = pickle.dumps(_Payload(marker)).hex()
    lines, n = [], 0
    for line in (out / STUDY_FILE).read_text().splitlines():
        log = json.loads(line)
        if log["op_code"] == JournalOperation.SET_TRIAL_STATE_VALUES and log["state"] == 1:  # COMPLETE
            for op, key in ((JournalOperation.SET_TRIAL_SYSTEM_ATTR, "system_attr"),
                            (JournalOperation.SET_TRIAL_USER_ATTR, "user_attr")):
                lines.append(json.dumps({"op_code": int(op), "worker_id": log["worker_id"], "trial_id": log["trial_id"],
                                         key: {"cma:optimizer:0": blob}}))
            n += 1
        lines.append(line)
    (out / STUDY_FILE).write_text("\n".join(lines) + "\n")
    return n


def test_the_rebuilt_state_has_told_the_first_population(undisturbed):
    from armtrack.studies.cma import RebuiltCmaEs

    h = history(undisturbed, "ctc")
    assert len(h) == TRIALS and all(x[0] == "COMPLETE" for x in h)
    study = optuna.load_study(study_name="ctc", storage=study_storage(undisturbed))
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
            n = told(out)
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


def _old_sqlite_store(out: Path, version) -> None:
    """``out/tune.sqlite`` as armtrack wrote it before version 3: Optuna's RDB storage,
    study ``ctc`` with the user attribute ``format_version`` (none before version 2)."""
    storage = optuna.storages.RDBStorage(f"sqlite:///{out / 'tune.sqlite'}")
    study = optuna.create_study(study_name="ctc", storage=storage)
    if version is not None:
        study.set_user_attr("format_version", version)
    storage.engine.dispose()


@pytest.mark.parametrize("version, found, why", [
    (None, 1, "since version 2 CMA-ES's state is rebuilt from the stored trials"),
    (2, 2, f"since version 3 the studies are in Optuna's journal file {STUDY_FILE}, not in tune.sqlite"),
])
def test_a_tune_sqlite_of_an_older_armtrack_is_refused_naming_its_version(tmp_path, capsys, version, found, why):
    import tomli_w

    from armtrack.cli import main
    from armtrack.scenario.core import toml_safe

    f, out = tmp_path / "cma.toml", tmp_path / "old"
    f.write_text(tomli_w.dumps(toml_safe(cma())))
    cmd = ["tune", str(f), "--out", str(out), "--workers", "1", "--no-figures", "--trials"]
    assert main(cmd + ["1"]) == 0  # the folder as a tune leaves it, its studies then as an older armtrack kept them
    (out / STUDY_FILE).unlink()
    _old_sqlite_store(out, version)
    before = {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()}
    capsys.readouterr()
    assert main(cmd + ["2"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(
        f"armtrack: error: {out / 'tune.sqlite'}: tune store format version {found}, this armtrack reads version "
        f"{TUNE_FORMAT} ({why}")
    assert err.endswith("); use another --out folder\n")
    with pytest.raises(StoreError, match=f"tune store format version {found}"):
        tune(TuneSpec.from_dict(cma(2)), out, workers=1, validate=False)
    assert {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()} == before  # nothing added or changed


def test_a_journal_study_of_another_format_is_refused_naming_its_version(tmp_path, capsys):
    import tomli_w

    from armtrack.cli import main
    from armtrack.scenario.core import toml_safe

    f, out = tmp_path / "cma.toml", tmp_path / "other"
    f.write_text(tomli_w.dumps(toml_safe(cma())))
    cmd = ["tune", str(f), "--out", str(out), "--workers", "1", "--no-figures", "--trials"]
    assert main(cmd + ["1"]) == 0
    first = json.loads((out / STUDY_FILE).read_text().splitlines()[0])  # the study's creation
    with open(out / STUDY_FILE, "a") as fh:  # the study as another armtrack recorded it
        fh.write(json.dumps({"op_code": 2, "worker_id": first["worker_id"], "study_id": 0,
                             "user_attr": {"format_version": 99}}) + "\n")
    capsys.readouterr()
    assert main(cmd + ["2"]) == 2
    err = capsys.readouterr().err
    assert err == (f"armtrack: error: {out / STUDY_FILE}: tune store format version 99, this armtrack reads version "
                   f"{TUNE_FORMAT} (written by another armtrack); use another --out folder\n")
    assert len(history(out, "ctc")) == 1  # nothing was added


def test_a_file_that_is_not_a_journal_is_refused_in_one_line(tmp_path, capsys):
    import tomli_w

    from armtrack.cli import main
    from armtrack.scenario.core import toml_safe

    f, out = tmp_path / "cma.toml", tmp_path / "garbage"
    f.write_text(tomli_w.dumps(toml_safe(cma())))
    cmd = ["tune", str(f), "--out", str(out), "--workers", "1", "--no-figures", "--trials"]
    assert main(cmd + ["1"]) == 0
    (out / STUDY_FILE).write_text("this is not JSON\n{}\n")
    capsys.readouterr()
    assert main(cmd + ["2"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"armtrack: error: {out / STUDY_FILE}: not a readable Optuna journal")


def test_reproduce_retune_tunes_an_older_format_folder_of_its_own_report_afresh(tmp_path, monkeypatch):
    """``reproduce --retune`` owns ``DIR/studies/tune_<experiment>/``: one an older armtrack
    left (its studies in ``tune.sqlite``) is tuned afresh, as the report's studies are, not
    refused as ``armtrack tune`` refuses a folder of its user's."""
    import types

    import tomli_w

    from armtrack.cli import reproduce as cli_reproduce
    from armtrack.experiments import tuned
    from armtrack.scenario.core import toml_safe

    f = tmp_path / "cma.toml"
    f.write_text(tomli_w.dumps(toml_safe(cma(2))))
    studies = tmp_path / "studies"
    old = studies / "tune_x"
    tune(TuneSpec.from_dict(cma(1)), old, workers=1, validate=False)
    (old / STUDY_FILE).unlink()
    _old_sqlite_store(old, 2)
    monkeypatch.setattr(tuned, "TUNE_FILES", ("x",))
    monkeypatch.setattr(tuned, "tune_file", lambda exp: f)
    monkeypatch.setattr(tuned, "build", lambda dirs, command: {"dirs": dirs})
    monkeypatch.setattr(tuned, "write", lambda path, data: data)
    args = types.SimpleNamespace(workers=1, arms=False)
    assert cli_reproduce._retune(studies, None, args, lambda *a, **k: None) == {"dirs": {"x": old}}
    assert not (old / "tune.sqlite").exists()
    assert len(history(old, "ctc")) == 2
