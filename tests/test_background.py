"""armtrack._background: output work in helper processes, with the same results as in place."""

import os

import pytest

from armtrack import _background


def test_a_helper_runs_the_calls_it_is_sent(tmp_path):
    with _background.Helper("json") as helper:
        if _background.available():
            assert helper._proc.is_alive()
        helper.submit("os", "mkdir", str(tmp_path / "a"))
        helper.submit("os", "mkdir", str(tmp_path / "a" / "b"))  # in order
        helper.finish()
    assert (tmp_path / "a" / "b").is_dir()


def test_a_call_that_fails_in_the_helper_runs_again_here_and_raises_here(tmp_path):
    helper = _background.Helper("json")
    helper.submit("os", "rmdir", str(tmp_path / "missing"))
    with pytest.raises(FileNotFoundError):
        helper.finish()
    helper.close()


def test_without_helpers_the_calls_run_in_place(tmp_path, monkeypatch):
    monkeypatch.setattr(_background, "available", lambda: False)
    helper = _background.Helper("json")
    helper.submit("os", "mkdir", str(tmp_path / "now"))
    assert (tmp_path / "now").is_dir()  # before finish: it ran here
    helper.finish()
    job = _background.forked(os.mkdir, str(tmp_path / "now2"))
    assert (tmp_path / "now2").is_dir()
    job.wait()


def test_a_forked_call_sees_this_process_memory_and_its_failure_is_raised_here(tmp_path):
    data = list(range(100_000))
    out = tmp_path / "sum.txt"
    job = _background.forked(lambda: out.write_text(str(sum(data))))
    job.wait()
    assert out.read_text() == str(sum(data))
    bad = _background.forked(os.rmdir, str(tmp_path / "missing"))
    with pytest.raises(FileNotFoundError):
        bad.wait()


def test_simulate_writes_the_same_bytes_with_and_without_helpers(tmp_path, monkeypatch):
    from armtrack.cli import main

    scenario = os.path.join(os.path.dirname(__file__), "..", "examples", "planar2_load_change.toml")
    assert main(["simulate", scenario, "--out", str(tmp_path / "with")]) == 0
    monkeypatch.setattr(_background, "available", lambda: False)
    assert main(["simulate", scenario, "--out", str(tmp_path / "without")]) == 0
    for name in ("tracking.png", "timeseries.csv", "metrics.json", "scenario.toml"):
        assert (tmp_path / "with" / name).read_bytes() == (tmp_path / "without" / name).read_bytes(), name
