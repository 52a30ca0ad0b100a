"""Ctrl-C ends a command within seconds, also while numba compiles its kernels (a first
run after an install), and the output folder is left as it was."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_ctrl_c_while_the_kernels_compile_ends_simulate_at_once(tmp_path):
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path), NUMBA_CACHE_DIR=str(tmp_path / "cache"),
               MPLBACKEND="Agg")
    out = tmp_path / "run"
    # as a terminal sends Ctrl-C: SIGINT to the whole process group
    p = subprocess.Popen([sys.executable, "-m", "armtrack.cli", "simulate", str(ROOT / "examples" / "planar2_load_change.toml"),
                          "--out", str(out)], env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                         start_new_session=True)
    try:
        line = p.stderr.readline()  # the compile notice: numba is compiling now
        assert "compiling the simulation kernels" in line, line
        time.sleep(1.0)
        t0 = time.monotonic()
        os.killpg(p.pid, signal.SIGINT)
        rest = p.communicate(timeout=120)[1]
        waited = time.monotonic() - t0
    finally:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGKILL)
    assert p.returncode == 130, rest
    assert rest.strip().splitlines()[-1] == "armtrack: interrupted"
    # 1.5-2 s measured at load 7.5 on 2 cores; a loaded machine gets three times the bound
    assert waited <= 15.0, f"{waited:.1f} s from Ctrl-C to exit"
    assert not out.exists() and not [p for p in tmp_path.iterdir() if p.name.startswith(".run.")]


def test_an_error_after_a_swallowed_ctrl_c_is_the_interrupt_not_a_bug(monkeypatch, capsys):
    """A library that swallows the KeyboardInterrupt where it lands (LLVM's ctypes callback
    while numba compiles) fails a moment later with an error of its own."""
    from armtrack import cli
    from armtrack.cli import robots as robots_cmd

    def swallowing(args):
        try:
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(1.0)
        except KeyboardInterrupt:
            pass  # the library's callback: the interrupt is lost here
        raise RuntimeError("a compiler in a broken state")

    monkeypatch.setattr(robots_cmd, "run", swallowing)
    assert cli.main(["robots"]) == 130
    assert capsys.readouterr().err.strip().splitlines() == ["armtrack: interrupted"]
    # without an interrupt the same error is a bug, said so
    monkeypatch.setattr(robots_cmd, "run", lambda args: (_ for _ in ()).throw(RuntimeError("boom")))
    assert cli.main(["robots"]) == 1
    assert "this is a bug in armtrack" in capsys.readouterr().err
