"""The controller registry: one entry per controller, layouts, and a user's own controller."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np
import pytest
from numba import njit

from armtrack import control, robots
from armtrack.control.registry import kernel_key
from armtrack.errors import InputError, InputTypeError
from armtrack.planning import plan
from armtrack.sim import Event, PlantSpec, SimOptions, simulate

REGISTERED = control.names()


def test_every_builtin_controller_has_a_kernel_and_a_class_of_its_name():
    assert control.names(builtin=True)[:6] == ("pd", "ctc", "smc", "ntsm", "rbf", "afnnc")  # the paper's six first
    for e in control.entries():
        assert e.cls.name == e.name and control.controller_class(e.name) is e.cls
        if e.builtin:
            assert e.kernel is not None, f"built-in controller {e.name!r} has no kernel"
            assert control.make(e.name, 2).kernel() is e.kernel


@pytest.mark.parametrize("name", REGISTERED)
def test_layout_packs_what_it_declares(name):
    """The parameter vector is the shared header, then the declared fields, in order."""
    e = control.entry(name)
    ctrl = control.make(name, 3)
    p = ctrl.params_vector()
    np.testing.assert_array_equal(p[:15], np.concatenate([ctrl.lam, ctrl.kd, ctrl.ks, ctrl.phi, ctrl.tau_limit]))
    got = e.layout.read(p, 3)
    assert list(got) == [f.name for f in e.layout.fields]
    for f in e.layout.fields:
        np.testing.assert_array_equal(got[f.name], f.get(ctrl), err_msg=f.name)
    assert len(p) == 15 + len(e.layout.fields) + sum(np.size(v) for v in got.values() if np.ndim(v))


@pytest.mark.parametrize("name", REGISTERED)
def test_every_registered_controller_passes_conformance_and_engine_equivalence(name, planar2, paper_reference):
    ctrl = control.make(name, 2, tau_limit=planar2.effort_limit)
    control.check_controller(ctrl)
    kw = dict(plant=PlantSpec(2, coulomb_nm=[1.0, 0.5], viscous_nms=[0.5, 0.2], disturbance_amplitude_nm=0.3),
              events=[Event(0.05, "payload_mass_kg", 3.0)], q0=paper_reference(0.0) + [0.02, -0.02],
              options=SimOptions(duration_s=0.1))
    a = simulate(planar2, paper_reference, ctrl, engine="compiled", **kw)
    b = simulate(planar2, paper_reference, ctrl, engine="reference", **kw)
    for field in ("q", "dq", "tau", "f_true", "f_hat"):
        x, y = getattr(a, field), getattr(b, field)
        np.testing.assert_allclose(x, y, atol=1e-9 * max(1.0, np.nanmax(np.abs(y), initial=1.0)), equal_nan=True,
                                   err_msg=field)
    assert a.info["engine"] == ("compiled" if ctrl.kernel() is not None else "reference")


def test_param_layout_validation():
    with pytest.raises(InputError, match="'a' declared twice"):
        control.ParamLayout(control.Scalar("a"), control.Array("a"))
    with pytest.raises(InputError, match="not an identifier"):
        control.ParamLayout(control.Scalar("a b"))
    lay = control.ParamLayout(control.Scalar("x"), control.Array("v"), control.Scalar("y"), control.Array("w"))
    assert lay.index == (0, 1, 2, 3) and lay.index.y == 2

    class Obj:
        x, y, v, w = 1.5, -2.0, np.array([1.0, 2.0]), np.array([[3.0], [4.0], [5.0]])

    own = lay.pack(Obj(), 2)  # header 10, slots 4, then v at 14, w at 16
    np.testing.assert_array_equal(own, [1.5, 14, -2.0, 16, 1.0, 2.0, 3.0, 4.0, 5.0])


# ---------------------------------------------------------------- a user's own controller


@dataclass(frozen=True, eq=False)
class _UserPD(control.ControllerBase):
    """τ = Ĝ − K_P e − K_D de, numpy only."""

    name: ClassVar[str] = "test_user_pd"
    kp: float = 400.0

    def step(self, t, dt, q, dq, qd, dqd, ddqd, Mh, Ch, Gh, state, tau_out, fhat_out):
        tau_out[:] = Gh - self.kp * (q - qd) - self.kd * (dq - dqd)
        self._clip(tau_out)
        fhat_out[:] = np.nan


_LAYOUT = control.ParamLayout(control.Scalar("kp"))
_I = _LAYOUT.index


@njit(cache=True)
def _user_pd_kernel(t, dt, q, dq, qd, dqd, ddqd, Mh, Ch, Gh, p, state, tau_out, fhat_out):
    n = q.shape[0]
    kp = p[5 * n + _I.kp]
    for i in range(n):
        tau = Gh[i] - kp * (q[i] - qd[i]) - p[n + i] * (dq[i] - dqd[i])
        lim = p[4 * n + i]
        tau_out[i] = min(max(tau, -lim), lim)
        fhat_out[i] = np.nan


@dataclass(frozen=True, eq=False)
class _UserPDCompiled(_UserPD):
    name: ClassVar[str] = "test_user_pd_njit"


def _short_run(ctrl, engine="compiled"):
    robot = robots.load("planar2")
    ref = plan([0.0, 1.0], np.array([[0.0, 0.0], [0.3, -0.2]]), "quintic")
    return simulate(robot, ref, ctrl, q0=[0.02, 0.0], options=SimOptions(duration_s=0.2), engine=engine)


def test_numpy_only_user_controller_runs_on_the_python_path():
    control.register(_UserPD, layout=_LAYOUT, replace=True)
    ctrl = control.make("test_user_pd", 2, kp=300.0)
    control.check_controller(ctrl)
    assert "test_user_pd" in control.names(builtin=False) and ctrl.kernel() is None
    res = _short_run(ctrl)
    assert res.info["engine"] == "reference" and res.success
    assert abs(res.e[-1]).max() < abs(res.e[0]).max()


def test_user_controller_with_a_kernel_gets_the_compiled_loop():
    control.register(_UserPDCompiled, kernel=_user_pd_kernel, layout=_LAYOUT, replace=True)
    ctrl = control.make("test_user_pd_njit", 2, kp=300.0)
    control.check_controller(ctrl)
    a, b = _short_run(ctrl), _short_run(ctrl, engine="reference")
    assert a.info["engine"] == "compiled"
    np.testing.assert_allclose(a.q, b.q, atol=1e-9, rtol=0)
    # and it matches the numpy-only twin run on the Python path
    control.register(_UserPD, layout=_LAYOUT, replace=True)
    np.testing.assert_allclose(_short_run(control.make("test_user_pd", 2, kp=300.0)).q, a.q, atol=1e-9, rtol=0)


@njit
def _value_returning_kernel(t, dt, q, dq, qd, dqd, ddqd, Mh, Ch, Gh, p, state, tau_out, fhat_out):
    for i in range(q.shape[0]):
        tau_out[i] = Gh[i]
        fhat_out[i] = np.nan
    return 1.0  # a kernel returns nothing: this one cannot be the loop's controller


@dataclass(frozen=True, eq=False)
class _UserBadKernel(_UserPD):
    name: ClassVar[str] = "test_user_bad_kernel"


def test_a_kernel_of_the_wrong_signature_is_named_by_check_and_refused_by_the_loop():
    control.register(_UserBadKernel, kernel=_value_returning_kernel, layout=_LAYOUT, replace=True)
    ctrl = control.make("test_user_bad_kernel", 2, kp=300.0)
    with pytest.raises(AssertionError, match="'test_user_bad_kernel': its kernel must compile as kern"):
        control.check_controller(ctrl)
    with pytest.raises(InputError, match="returning nothing\\); numba: No conversion from float64 to none"):
        _short_run(ctrl)


def test_register_refuses_what_it_cannot_run():
    class NotAController:
        name = "nope"

    with pytest.raises(InputError, match="NotAController lacks init_state, step"):
        control.register(NotAController)
    with pytest.raises(InputError, match="already registered"):
        control.register(control.AFNNC)
    with pytest.raises(InputTypeError, match="kernel of .test_user_pd. must be a numba @njit function"):
        control.register(_UserPD, kernel=lambda *a: None, replace=True)


def test_check_controller_names_the_missing_protocol_member():
    @dataclass(frozen=True, eq=False)
    class NoLam:
        name: ClassVar[str] = "nolam"
        n_dof: int = 2

    with pytest.raises(AssertionError, match="NoLam lacks `lam`"):
        control.check_controller(NoLam())


def test_kernel_key_follows_the_kernel_code():
    @njit
    def k1(t, dt, q, dq, qd, dqd, ddqd, Mh, Ch, Gh, p, state, tau_out, fhat_out):
        tau_out[0] = 1.0

    @njit
    def k2(t, dt, q, dq, qd, dqd, ddqd, Mh, Ch, Gh, p, state, tau_out, fhat_out):
        tau_out[0] = 2.0

    assert kernel_key(k1) != kernel_key(k2)
    assert kernel_key(control.entry("afnnc").kernel) == kernel_key(control.entry("afnnc").kernel)
