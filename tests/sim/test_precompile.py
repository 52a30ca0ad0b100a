"""The first run's helper process compiles the dynamics kernels into numba's cache."""

import os
import subprocess
import sys

import pytest

from armtrack.sim import _kernels as K
from armtrack.sim import _precompile as P


def test_every_chain_has_the_type_the_helper_compiles_for():
    from armtrack import robots

    for robot in (robots.load("planar2"), robots.load("puma560"), robots.from_urdf(robots.panda_urdf_path())):
        assert K.typeof(K.chain_of(robot)) == K.CHAIN_TYPE


def _run_once():
    from armtrack import control, robots
    from armtrack.planning import plan
    from armtrack.sim import SimOptions, simulate

    simulate(robots.load("planar2"), plan([0.0, 0.01], [[0.0, 0.0], [0.0, 0.0]], "cubic"), control.make("pd", 2),
             options=SimOptions(duration_s=0.01))


def test_after_a_run_the_dynamics_are_in_the_cache_and_no_helper_starts():
    _run_once()
    sigs = K.dynamics_signatures(K.CHAIN_TYPE)
    assert all(P.is_cached(d, s.args) for d, s in sigs)
    assert P.start(sigs) is None


def test_a_later_run_does_not_read_the_cache_index(monkeypatch):
    _run_once()
    monkeypatch.setattr(P, "is_cached", lambda *a: pytest.fail("read numba's cache index again"))
    assert P.start(K.dynamics_signatures(K.CHAIN_TYPE)) is None


def test_with_an_empty_cache_the_helper_fills_it(tmp_path):
    # a new process: this one's dispatchers already hold the kernels
    code = (
        "import os\n"
        "from armtrack.sim import _kernels as K, _precompile as P\n"
        "sigs = K.dynamics_signatures(K.CHAIN_TYPE)\n"
        "assert not any(P.is_cached(d, s.args) for d, s in sigs)\n"
        "h = P.start(sigs)\n"
        "from armtrack._background import usable_cpus\n"
        "if usable_cpus() < 2:\n"
        "    assert h is None\n"
        "else:\n"
        "    P.finish(h)\n"
        "    assert h.returncode == 0, h.returncode\n"
        "    assert all(P.is_cached(d, s.args) for d, s in sigs)\n"
        "print('ok')\n"
    )
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"))
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.strip() == "ok"


def test_a_helper_that_no_run_took_is_stopped_when_the_command_ends(monkeypatch):
    sleeper = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    monkeypatch.setattr(P, "start", lambda sigs: sleeper)
    with P.early():
        assert P._Early.helper is sleeper
    assert sleeper.poll() is not None  # killed, and reaped
    assert P._Early.helper is None


def test_a_compile_that_fails_stops_the_helper_at_once(monkeypatch):
    from numba import njit

    @njit
    def returns_a_value(t, dt, q, dq, qd, dqd, ddqd, Mh, Ch, Gh, p, state, tau_out, fhat_out):
        return 1.0 + q  # a kernel must return nothing: refused by compile_kernel

    sleeper = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    monkeypatch.setattr(P, "start", lambda sigs: sleeper)
    from armtrack import control, robots
    from armtrack.planning import plan
    from armtrack.sim import SimOptions, simulate

    ctrl = control.make("pd", 2)
    monkeypatch.setattr(type(ctrl), "kernel", lambda self: returns_a_value)
    with pytest.raises(ValueError, match="kernel must compile"):
        simulate(robots.load("planar2"), plan([0.0, 0.01], [[0.0, 0.0], [0.0, 0.0]], "cubic"), ctrl,
                 options=SimOptions(duration_s=0.01))
    assert sleeper.poll() is not None  # killed, not waited for
