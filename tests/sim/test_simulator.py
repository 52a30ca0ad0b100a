"""The closed-loop simulator: engines agree, physics holds, events, saturation, divergence."""

import numpy as np
import pinocchio as pin
import pytest
from conftest import ConstantTorque

from armtrack import control
from armtrack.errors import InputError, SimulationError
from armtrack.planning import plan
from armtrack.scenario import default_plant
from armtrack.sim.plant import Event, PlantSpec
from armtrack.sim.result import RunStatus, SimResult
from armtrack.sim.simulator import SimOptions, simulate

FIELDS = ("q", "dq", "tau", "tau_command", "f_true", "f_hat")


def assert_same_run(a, b, atol):
    assert len(a) == len(b)
    for name in FIELDS:
        x, y = getattr(a, name), getattr(b, name)
        scale = max(1.0, float(np.nanmax(np.abs(y))) if np.isfinite(y).any() else 1.0)
        np.testing.assert_allclose(x, y, atol=atol * scale, rtol=0, err_msg=name, equal_nan=True)
    np.testing.assert_array_equal(a.saturated, b.saturated)


@pytest.mark.parametrize("name", control.names(builtin=True))
def test_compiled_engine_matches_pinocchio_reference_on_planar2(planar2, paper_reference, name):
    ctrl = control.make(name, 2, tau_limit=planar2.effort_limit)
    kw = dict(
        plant=default_plant("planar2", 2, friction_coefficient=0.75),
        events=[Event(0.1, "friction_coefficient", 1.0), Event(0.2, "payload_mass_kg", 3.0)],
        q0=paper_reference(0.0) + [0.05, -0.05],
        options=SimOptions(duration_s=0.3, substeps=2),
    )
    a = simulate(planar2, paper_reference, ctrl, engine="compiled", **kw)
    b = simulate(planar2, paper_reference, ctrl, engine="reference", **kw)
    assert_same_run(a, b, atol=1e-9)
    assert [e["time_s"] for e in a.events] == [0.1, 0.2]


def test_compiled_engine_matches_reference_on_puma560(puma560):
    q_a = np.array([0.0, -0.6, 0.4, 0.0, 0.3, 0.0])
    ref = plan([0.0, 1.0], np.stack([q_a, q_a + 0.2]), "quintic")
    # The link-side PUMA's wrist inertia is ~4e-5 kg·m²: gains and friction there must be
    # tiny for a 1 kHz digital loop (K_D·dt/M < 2) and an explicit RK4 step to be stable.
    wrist = [1.0, 1.0, 1.0, 0.0, 0.0, 0.0]
    ctrl = control.make("smc", 6, kd=[20, 20, 20, 0.01, 0.01, 0.01], lam=10.0, ks=0.001)
    kw = dict(
        plant=PlantSpec(6, coulomb_nm=wrist, viscous_nms=np.multiply(wrist, 0.5),
                        disturbance_amplitude_nm=np.multiply(wrist, 0.2), disturbance_frequency_rad_s=3.0),
        events=[Event(0.05, "payload_mass_kg", 1.5)],
        options=SimOptions(duration_s=0.1),
    )
    a = simulate(puma560, ref, ctrl, engine="compiled", **kw)
    b = simulate(puma560, ref, ctrl, engine="reference", **kw)
    assert_same_run(a, b, atol=1e-9)


def energy(robot, q, dq):
    data = robot.model.createData()
    return 0.5 * dq @ robot.mass_matrix(q) @ dq + pin.computePotentialEnergy(robot.model, data, q)


@pytest.mark.parametrize("robot_name", ["planar2", "puma560"])
def test_energy_is_conserved_with_zero_torque_and_no_friction(request, robot_name):
    robot = request.getfixturevalue(robot_name)
    n = robot.dof
    q0 = np.linspace(0.3, -0.4, n)
    ref = plan([0.0, 2.0], np.stack([q0, q0]), "cubic")
    res = simulate(robot, ref, ConstantTorque(n), plant=PlantSpec(n, saturate=False), q0=q0,
                   dq0=np.full(n, 0.5), options=SimOptions(duration_s=2.0, position_margin_rad=1e3))
    E = np.array([energy(robot, q, dq) for q, dq in zip(res.q[::50], res.dq[::50])])
    scale = max(1.0, np.abs(E).max())
    # RK4 at h = 1 ms: local error O(h^5); the drift over 2 s stays tiny.
    assert np.abs(E - E[0]).max() < 1e-6 * scale
    assert np.abs(res.q[-1] - res.q[0]).max() > 0.1  # it really moved


def test_ctc_on_the_exact_model_converges_as_its_error_dynamics_predict(planar2):
    # Exact model, no friction, no disturbance, fixed set point: M ṡ + (C + K_D) s = 0, so
    # with Ṁ − 2C skew V = ½ sᵀ M s obeys dV/dt = −sᵀ K_D s ⇒ V(t) ≤ V(0) e^(−2 K_D t / λmax(M)),
    # and once s is gone e obeys ė = −Λ e, i.e. decays exactly like e^(−Λ t).
    kd, lam = 400.0, 2.0
    q_set = np.array([0.3, -0.4])
    ref = plan([0.0, 2.0], np.stack([q_set, q_set]), "cubic")
    ctrl = control.make("ctc", 2, kd=kd, lam=lam)
    res = simulate(planar2, ref, ctrl, plant=PlantSpec(2), q0=q_set + [0.05, -0.05], options=SimOptions(duration_s=1.0))
    s = res.dq + lam * res.e
    M = [planar2.mass_matrix(q) for q in res.q]
    V = np.array([0.5 * si @ Mi @ si for si, Mi in zip(s, M)])
    lmax = max(np.linalg.eigvalsh(Mi).max() for Mi in M)
    bound = V[0] * np.exp(-2 * kd * res.t / lmax)
    # The digital loop (torque held 1 ms) leaves s = O(dt·ė): the continuous bound holds
    # while V is far above that floor (the first 0.2 s, over which V falls by > 4 decades).
    early = res.t <= 0.2
    assert V[early][-1] < 1e-4 * V[0]
    assert np.all(V[early] <= bound[early] * (1 + 1e-9))
    assert np.all(np.diff(V) <= 0)
    # e decays like e^(−Λ t) up to the same O(Λ dt) discretisation effect.
    np.testing.assert_allclose(res.e[-1], res.e[400] * np.exp(-lam * 0.6), rtol=lam * 1e-3)
    assert np.abs(res.f_true).max() < 1e-9  # nothing unknown: F = 0


def test_events_fire_at_their_time(planar2, paper_reference):
    ctrl = control.make("ctc", 2)
    ev = [Event(0.25, "friction_coefficient", 0.0), Event(0.2505, "disturbance_scale", 2.0)]
    res = simulate(planar2, paper_reference, ctrl, plant=default_plant("planar2", 2), events=ev, options=SimOptions(duration_s=0.4))
    k = 250
    t = res.t
    # F contains the friction and disturbance: check that at step 250 friction is gone
    # and at step 251 (first instant >= 0.2505 s) the disturbance doubles.
    plant = default_plant("planar2", 2)
    d = lambda tt: plant.disturbance_amplitude_nm * np.sin(plant.disturbance_frequency_rad_s * tt + plant.disturbance_phase_rad)
    fr = lambda dq: plant.coulomb_nm * np.tanh(dq / plant.stribeck_velocity) + plant.viscous_nms * dq
    np.testing.assert_allclose(res.f_true[k - 1], fr(res.dq[k - 1]) + d(t[k - 1]), atol=1e-9)
    np.testing.assert_allclose(res.f_true[k], d(t[k]), atol=1e-9)
    np.testing.assert_allclose(res.f_true[k + 1], 2 * d(t[k + 1]), atol=1e-9)
    assert res.events == ({"time_s": 0.25, "kind": "friction_coefficient", "value": 0.0},
                          {"time_s": 0.2505, "kind": "disturbance_scale", "value": 2.0})


def test_payload_event_changes_the_plant(planar2, paper_reference):
    ctrl = control.make("ctc", 2)
    ev = [Event(0.1, "payload_mass_kg", 5.0)]
    res = simulate(planar2, paper_reference, ctrl, plant=PlantSpec(2), events=ev, options=SimOptions(duration_s=0.2))
    assert np.abs(res.f_true[:100]).max() < 1e-9
    heavy, nominal = planar2.with_payload(5.0), planar2
    np.testing.assert_allclose(res.f_true[100], heavy.gravity(res.q[100]) - nominal.gravity(res.q[100])
                               + (heavy.mass_matrix(res.q[100]) - nominal.mass_matrix(res.q[100]))
                               @ (res.ddq_ref[100] - 50 * (res.dq[100] - res.dq_ref[100]))
                               + (heavy.coriolis_matrix(res.q[100], res.dq[100]) - nominal.coriolis_matrix(res.q[100], res.dq[100]))
                               @ (res.dq_ref[100] - 50 * res.e[100]), atol=1e-9)


def test_saturation_is_applied_and_logged(planar2, paper_reference):
    ctrl = control.make("pd", 2)  # K_P = Λ K_D = 1e4 N·m/rad
    res = simulate(planar2, paper_reference, ctrl, q0=[0.5, -0.5], options=SimOptions(duration_s=0.2))
    assert res.saturated[0].all()
    np.testing.assert_allclose(np.abs(res.tau[0]), planar2.effort_limit)
    assert np.all(np.abs(res.tau) <= planar2.effort_limit + 1e-12)
    assert np.all(np.abs(res.tau_command[res.saturated]) > np.broadcast_to(planar2.effort_limit, res.tau.shape)[res.saturated])
    np.testing.assert_array_equal(res.tau[~res.saturated], res.tau_command[~res.saturated])


def test_divergence_raises_and_keeps_the_partial_result(planar2, paper_reference, tmp_path):
    ctrl = ConstantTorque(2, torque=[3000.0, 0.0])
    with pytest.raises(SimulationError, match=r"diverged at t = [0-9.]+ s: joint 1 left its position limits") as ei:
        simulate(planar2, paper_reference, ctrl, plant=PlantSpec(2, saturate=False), options=SimOptions(duration_s=5.0))
    part = ei.value.partial
    assert not part.success and "joint 1" in part.message
    assert 10 < len(part) < 5001
    assert np.all(np.isfinite(part.q))
    part.to_csv(tmp_path / "partial.csv")
    back = SimResult.load(part.save(tmp_path / "partial.npz"))
    assert not back.success and len(back) == len(part)
    assert back.status is RunStatus.DIVERGED and part.status == "diverged"


def test_raise_on_failure_false_returns_the_partial_diverged_run(planar2, paper_reference):
    ctrl = ConstantTorque(2, torque=[3000.0, 0.0])
    kw = dict(plant=PlantSpec(2, saturate=False), options=SimOptions(duration_s=5.0))
    with pytest.raises(SimulationError) as ei:
        simulate(planar2, paper_reference, ctrl, **kw)
    part = simulate(planar2, paper_reference, ctrl, raise_on_failure=False, **kw)
    assert part.status is RunStatus.DIVERGED and not part.completed
    assert part.message == str(ei.value)
    np.testing.assert_array_equal(part.q, ei.value.partial.q)


def test_status_is_limits_exceeded_when_torque_saturates_too_often(planar2, paper_reference):
    ctrl = control.make("pd", 2)  # saturates from q0 = ±0.5 rad for the first few steps
    res = simulate(planar2, paper_reference, ctrl, q0=[0.5, -0.5], options=SimOptions(duration_s=0.2))
    frac = res.saturated.mean(axis=0)
    assert frac.max() > 0.05
    assert res.status is RunStatus.LIMITS_EXCEEDED and res.completed and not res.success
    assert f"joint {int(np.argmax(frac)) + 1} torque saturated" in res.message
    # the same run, allowed to saturate that often, is ok unless it breaks another limit
    loose = simulate(planar2, paper_reference, ctrl, q0=[0.5, -0.5],
                     options=SimOptions(duration_s=0.2, max_saturated_fraction=1.0))
    assert "torque saturated" not in loose.message
    assert (loose.status is RunStatus.OK) == (np.abs(loose.dq).max(axis=0) <= planar2.velocity_limit).all()


def test_status_is_ok_for_a_run_within_the_limits(planar2, paper_reference):
    ctrl = control.make("ctc", 2, tau_limit=planar2.effort_limit)
    res = simulate(planar2, paper_reference, ctrl, options=SimOptions(duration_s=0.5))
    assert res.status is RunStatus.OK and res.success and res.message == ""


def test_result_csv_columns_and_npz_round_trip(planar2, paper_reference, tmp_path):
    res = simulate(planar2, paper_reference, control.make("afnnc", 2), plant=default_plant("planar2", 2), options=SimOptions(duration_s=0.05))
    res.to_csv(tmp_path / "ts.csv")
    lines = (tmp_path / "ts.csv").read_text().splitlines()
    assert lines[0] == "t,q1,dq1,q1_ref,dq1_ref,e1,tau1,f1,fhat1,q2,dq2,q2_ref,dq2_ref,e2,tau2,f2,fhat2"
    assert len(lines) == 52
    row = np.array(lines[10].split(","), dtype=float)
    np.testing.assert_array_equal(row[[1, 6, 8]], [res.q[9, 0], res.tau[9, 0], res.f_hat[9, 0]])
    ctc = simulate(planar2, paper_reference, control.make("ctc", 2), options=SimOptions(duration_s=0.01))
    ctc.to_csv(tmp_path / "ctc.csv")
    assert (tmp_path / "ctc.csv").read_text().splitlines()[3].endswith(",")  # fhat empty
    back = SimResult.load(res.save(tmp_path / "r.npz"))
    for name in FIELDS:
        np.testing.assert_array_equal(getattr(back, name), getattr(res, name))


def test_csv_bytes_are_those_of_a_value_by_value_writer(planar2, paper_reference, tmp_path):
    """The block writer gives the bytes of the plain definition: every value "%.17g", NaN
    an empty field; across block boundaries, with inf, -inf and -0.0 among the values."""
    import dataclasses

    res = simulate(planar2, paper_reference, control.make("ctc", 2), options=SimOptions(duration_s=0.01))
    q, tau, f_true = res.q.copy(), res.tau.copy(), res.f_true.copy()
    q[2, 0], tau[3, 1], f_true[4, 0], q[5, 1] = np.inf, -0.0, -np.inf, 1e-300
    res = dataclasses.replace(res, q=q, tau=tau, f_true=f_true)
    assert np.isnan(res.f_hat).all() and len(res.t) == 11
    lines = [",".join(res.csv_header())]
    for k in range(len(res.t)):
        cols = [res.t[k]] + [x for j in range(2) for x in (res.q[k, j], res.dq[k, j], res.q_ref[k, j], res.dq_ref[k, j],
                                                           res.q[k, j] - res.q_ref[k, j], res.tau[k, j],
                                                           res.f_true[k, j], res.f_hat[k, j])]
        lines.append(",".join("" if np.isnan(x) else "%.17g" % float(x) for x in cols))
    expect = "\n".join(lines) + "\n"
    for block_rows in (4, 11, 4096):
        res.to_csv(tmp_path / "b.csv", block_rows=block_rows)
        assert (tmp_path / "b.csv").read_bytes() == expect.encode()
    assert ",inf," in expect and ",-inf," in expect and ",-0," in expect and "1e-300" in expect


def test_same_inputs_same_bytes(planar2, paper_reference):
    ctrl = control.make("afnnc", 2, w_init="random", seed=3)
    kw = dict(plant=default_plant("planar2", 2), options=SimOptions(duration_s=0.2))
    a = simulate(planar2, paper_reference, ctrl, **kw)
    b = simulate(planar2, paper_reference, ctrl, **kw)
    assert a.q.tobytes() == b.q.tobytes() and a.f_hat.tobytes() == b.f_hat.tobytes()


@pytest.mark.parametrize("kw, match", [
    (dict(options=SimOptions(duration_s=30.0)), "duration_s: 30 s is not covered by the reference trajectory, which ends at 22 s"),
    (dict(events=[Event(23.0, "payload_mass_kg", 1.0)], options=SimOptions(duration_s=1.0)), r"events\[0\]\.time_s: 23\.0 is after the end"),
    (dict(q0=[0.0, 0.0, 0.0], options=SimOptions(duration_s=1.0)), r"q0: must have shape \(2,\) \(one value per joint\)"),
    (dict(dq0=[0.0, np.nan], options=SimOptions(duration_s=1.0)), r"dq0\[1\] \(joint 2\): must be finite, got nan"),
    (dict(plant=PlantSpec(3), options=SimOptions(duration_s=1.0)), "plant: has n_dof = 3"),
    (dict(engine="fast", options=SimOptions(duration_s=1.0)), "engine: unknown 'fast'"),
])
def test_bad_simulation_input(planar2, paper_reference, kw, match):
    with pytest.raises(InputError, match=match):
        simulate(planar2, paper_reference, control.make("ctc", 2), **kw)


@pytest.mark.parametrize("kw, match", [
    (dict(duration_s=-1.0), "duration_s: must be > 0"),
    (dict(duration_s=1.0, control_dt_s=0.0), "control_dt_s: must be > 0"),
    (dict(duration_s=1.0, substeps=0), "substeps: must be an integer >= 1"),
])
def test_bad_options(kw, match):
    with pytest.raises(InputError, match=match):
        SimOptions(**kw)


def test_bad_events():
    with pytest.raises(InputError, match="kind: unknown event kind 'mass'; valid: friction_coefficient"):
        Event(1.0, "mass", 1.0)
    with pytest.raises(InputError, match=r"kind: unknown event kind 'payload_mass' \(did you mean 'payload_mass_kg'\?\)"):
        Event(1.0, "payload_mass", 1.0)
    with pytest.raises(InputError, match="event time_s: must be finite and >= 0, got -1"):
        Event(-1.0, "payload_mass_kg", 1.0)


@pytest.mark.parametrize("engine", ["compiled", "reference"])
def test_saturation_is_logged_when_the_controller_itself_clips_at_the_effort_limit(planar2, paper_reference, engine):
    # Scenarios give every controller tau_limit = the effort limits (anti-windup), so the
    # command never exceeds them and the plant never clips: the log must still say when a
    # drive is at its limit (it used to compare τ with the already-clipped command).
    lim = planar2.effort_limit
    kw = dict(q0=[0.5, -0.5], options=SimOptions(duration_s=0.2), engine=engine)
    free = simulate(planar2, paper_reference, control.make("pd", 2), **kw)
    own = simulate(planar2, paper_reference, control.make("pd", 2, tau_limit=lim), **kw)
    assert own.saturated[0].all()
    np.testing.assert_array_equal(np.abs(own.tau[0]), lim)
    np.testing.assert_array_equal(own.tau_command, own.tau)  # nothing left for the plant to clip
    np.testing.assert_array_equal(own.saturated, np.abs(own.tau) >= lim)
    # the same flags as when the plant does the clipping of an unlimited controller
    np.testing.assert_array_equal(own.tau, free.tau)
    np.testing.assert_array_equal(own.saturated, free.saturated)
    assert 0 < own.saturated.sum() < own.saturated.size
    # no plant saturation: nothing is logged as saturated
    off = simulate(planar2, paper_reference, control.make("pd", 2, tau_limit=lim),
                   plant=PlantSpec(2, saturate=False), **kw)
    assert not off.saturated.any()


@pytest.mark.parametrize("kw, match", [
    (dict(duration_s=0.2005), r"duration_s: must be a whole number of control periods \(control_dt_s = 0\.001\), got 0\.2005"),
    # a period longer than the run is the period's mistake, not the duration's
    (dict(duration_s=0.0004), r"control_dt_s, duration_s: .* got control_dt_s = 0\.001 s for duration_s = 0\.0004 s"),
    (dict(duration_s=0.1, control_dt_s=0.3), r"control_dt_s, duration_s: .*control_dt_s = 0\.3 s for duration_s = 0\.1 s"),
    (dict(duration_s=22.0, control_dt_s=30.0), r"control_dt_s, duration_s: .* \(control_dt_s at most 2\.2 s, or duration_s "
                                                r"at least 300 s\)"),
])
def test_duration_must_be_whole_control_periods(kw, match):
    # these used to run silently for round(duration / dt) periods: 0.2 s, 0 s, 0 s
    with pytest.raises(InputError, match=match):
        SimOptions(**kw)
    assert SimOptions(duration_s=0.3).n_steps == 300
    assert SimOptions(duration_s=22.0).n_steps == 22000


# ------------------------------------------------------------------ step disturbance, friction scales
NEW_EVENTS = [
    Event(0.05, "disturbance_step_nm", [3.0, -2.0]),
    Event(0.1, "coulomb_scale", 0.5),
    Event(0.15, "viscous_scale", 2.0),
    Event(0.2, "disturbance_step_nm", 0.0),
    Event(0.25, "coulomb_scale", 0.0),
]


@pytest.mark.parametrize("name", ["ctc", "afnnc"])
def test_engines_agree_on_step_disturbance_and_friction_scale_events(planar2, paper_reference, name):
    ctrl = control.make(name, 2, tau_limit=planar2.effort_limit)
    kw = dict(
        plant=default_plant("planar2", 2, coulomb_scale=0.8, viscous_scale=1.5, disturbance_step_nm=[0.4, 0.1]),
        events=NEW_EVENTS + [Event(0.12, "payload_mass_kg", 3.0)],
        q0=paper_reference(0.0) + [0.05, -0.05],
        options=SimOptions(duration_s=0.3, substeps=2),
    )
    a = simulate(planar2, paper_reference, ctrl, engine="compiled", **kw)
    b = simulate(planar2, paper_reference, ctrl, engine="reference", **kw)
    assert_same_run(a, b, atol=1e-9)
    assert a.events[0] == {"time_s": 0.05, "kind": "disturbance_step_nm", "value": [3.0, -2.0]}


def test_engines_agree_on_a_six_joint_step_disturbance(puma560):
    q_a = np.array([0.0, -0.6, 0.4, 0.0, 0.3, 0.0])
    ref = plan([0.0, 1.0], np.stack([q_a, q_a + 0.2]), "quintic")
    wrist = [1.0, 1.0, 1.0, 0.0, 0.0, 0.0]
    ctrl = control.make("smc", 6, kd=[20, 20, 20, 0.01, 0.01, 0.01], lam=10.0, ks=0.001)
    kw = dict(
        plant=PlantSpec(6, coulomb_nm=wrist, viscous_nms=np.multiply(wrist, 0.5)),
        events=[Event(0.02, "disturbance_step_nm", [2.0, -1.0, 0.5, 0.0, 0.0, 0.0]),
                Event(0.05, "viscous_scale", 3.0), Event(0.07, "coulomb_scale", 0.2)],
        options=SimOptions(duration_s=0.1),
    )
    a = simulate(puma560, ref, ctrl, engine="compiled", **kw)
    b = simulate(puma560, ref, ctrl, engine="reference", **kw)
    assert_same_run(a, b, atol=1e-9)


def test_step_disturbance_and_friction_scales_enter_the_true_unknown_torque(planar2, paper_reference):
    # Nominal payload, so F = f(dq) + d(t) exactly: each event must change its own term.
    plant = default_plant("planar2", 2)
    res = simulate(planar2, paper_reference, control.make("ctc", 2), plant=plant, events=NEW_EVENTS,
                   options=SimOptions(duration_s=0.3))
    coul = lambda dq: plant.coulomb_nm * np.tanh(dq / plant.stribeck_velocity)
    visc = lambda dq: plant.viscous_nms * dq
    wave = lambda t: plant.disturbance_amplitude_nm * np.sin(plant.disturbance_frequency_rad_s * t + plant.disturbance_phase_rad)
    expect = {  # step: (Coulomb scale, viscous scale, step disturbance)
        49: (1.0, 1.0, [0.0, 0.0]), 50: (1.0, 1.0, [3.0, -2.0]), 100: (0.5, 1.0, [3.0, -2.0]),
        150: (0.5, 2.0, [3.0, -2.0]), 200: (0.5, 2.0, [0.0, 0.0]), 260: (0.0, 2.0, [0.0, 0.0]),
    }
    for k, (cs, vs, step) in expect.items():
        dq = res.dq[k]
        np.testing.assert_allclose(res.f_true[k], cs * coul(dq) + vs * visc(dq) + wave(res.t[k]) + step,
                                   atol=1e-9, err_msg=f"step {k}")


def test_a_held_step_disturbance_shifts_the_ctc_equilibrium_as_statics_predict(planar2):
    # Fixed set point, exact model, no friction: CTC τ = M̂ ddq_r + Ĉ dq_r + Ĝ − K_D s gives
    # M ṡ + (C + K_D) s = −d_step, so at rest s = −d_step / K_D and, with s = ė + Λe,
    # e = −d_step / (K_D Λ).
    kd, lam = 400.0, 5.0
    q_set = np.array([0.3, -0.4])
    ref = plan([0.0, 4.0], np.stack([q_set, q_set]), "cubic")
    step = np.array([2.0, -1.0])
    res = simulate(planar2, ref, control.make("ctc", 2, kd=kd, lam=lam), plant=PlantSpec(2),
                   events=[Event(0.0, "disturbance_step_nm", step.tolist())], options=SimOptions(duration_s=4.0))
    np.testing.assert_allclose(res.e[-1], -step / (kd * lam), rtol=1e-3)


def test_plant_state_survives_the_compiled_engines_chunk_boundaries(planar2, paper_reference):
    # With a progress callback the compiled loop runs in chunks of 2000 steps; the events'
    # state (step disturbance, scales) must carry across them bit for bit.
    ctrl = control.make("ctc", 2)
    ev = [Event(0.5, "disturbance_step_nm", [1.0, 0.5]), Event(1.5, "coulomb_scale", 0.3),
          Event(2.3, "viscous_scale", 0.1), Event(2.4, "disturbance_step_nm", [0.0, -1.0])]
    kw = dict(plant=default_plant("planar2", 2), events=ev, options=SimOptions(duration_s=4.5))
    a = simulate(planar2, paper_reference, ctrl, **kw)
    b = simulate(planar2, paper_reference, ctrl, progress=lambda f: None, **kw)
    assert a.q.tobytes() == b.q.tobytes() and a.f_true.tobytes() == b.f_true.tobytes()


def test_bad_new_events(planar2, paper_reference):
    with pytest.raises(InputError, match="event coulomb_scale: must be >= 0, got -0.5"):
        Event(1.0, "coulomb_scale", -0.5)
    with pytest.raises(InputError, match=r"event viscous_scale: must be one number, got \[1.0, 2.0\]"):
        Event(1.0, "viscous_scale", [1.0, 2.0])
    with pytest.raises(InputError, match=r"event value: must be finite"):
        Event(1.0, "disturbance_step_nm", [1.0, np.inf])
    with pytest.raises(InputError, match=r"events\[1\]\.value: must have shape \(2,\) \(one value per joint\), got shape \(3,\)"):
        simulate(planar2, paper_reference, control.make("ctc", 2), options=SimOptions(duration_s=0.1),
                 events=[Event(0.0, "coulomb_scale", 1.0), Event(0.05, "disturbance_step_nm", [1.0, 2.0, 3.0])])
    with pytest.raises(InputError, match="coulomb_scale: must be >= 0"):
        PlantSpec(2, coulomb_scale=-1.0)


@pytest.mark.parametrize("kw, message", [
    # inf used to read "must be > 0"
    (dict(duration_s=float("inf")), "duration_s: must be finite, got inf"),
    (dict(duration_s=1.0, control_dt_s=float("nan")), "control_dt_s: must be finite, got nan"),
    # 1e-300 used to reach np.arange as a raw "Maximum allowed size exceeded"
    (dict(duration_s=22.0, control_dt_s=1e-300), "control_dt_s: 1e-300 s over duration_s = 22.0 s gives 2.2e+301 "
     "control steps; must give at most 1e+09 (use a larger control_dt_s)"),
    # one control period as long as the run used to "diverge at t = 22 s" with 0 s simulated
    (dict(duration_s=22.0, control_dt_s=22.0), "control_dt_s, duration_s: a run needs at least 10 control periods, "
     "got control_dt_s = 22.0 s for duration_s = 22.0 s (control_dt_s at most 2.2 s, or duration_s at least 220 s)"),
    (dict(duration_s=True), "duration_s: must be a number, got True"),
])
def test_timing_mistakes_are_one_clear_line(kw, message):
    with pytest.raises(InputError) as info:
        SimOptions(**kw)
    assert str(info.value) == message
    assert SimOptions(duration_s=0.01).n_steps == 10  # the fewest periods allowed
