"""URDF continuous and mimic joints: a continuous joint is one angle without position limits,
equal to Pinocchio's own (cos θ, sin θ) model; mimic joints are locked or refused, never loaded
as independent joints."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import armtrack.robots as robots
from armtrack import control
from armtrack.errors import InputError
from armtrack.planning import plan
from armtrack.robots import _kernels as K
from armtrack.sim.plant import PlantSpec
from armtrack.sim.simulator import SimOptions, simulate

PANDA = robots.panda_urdf_path()
ARM = [f"panda_joint{k}" for k in range(1, 8)]


def _link(name, mass=1.0, com="0.02 -0.01 0.1"):
    return (f'<link name="{name}"><inertial><origin xyz="{com}" rpy="0.1 0.2 0.3"/><mass value="{mass}"/>'
            f'<inertia ixx="0.02" ixy="0.001" ixz="-0.002" iyy="0.03" iyz="0.003" izz="0.015"/></inertial></link>')


def _joint(name, parent, child, kind, axis, extra="", limit='lower="-2" upper="2" effort="40" velocity="2"',
           origin='xyz="0.05 0.02 0.3" rpy="0.3 -0.2 0.1"'):
    lim = f"<limit {limit}/>" if limit else ""
    return (f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
            f'<origin {origin}/><axis xyz="{axis}"/>{lim}{extra}</joint>')


def _write(tmp_path, body, name="arm.urdf"):
    p = tmp_path / name
    p.write_text(f'<?xml version="1.0"?>\n<robot name="t">{body}</robot>\n')
    return p


@pytest.fixture
def continuous_arm(tmp_path):
    """Revolute z, continuous y (Pinocchio RUBY), continuous about an unaligned axis
    (RevoluteUnboundedUnaligned), prismatic x, continuous z (RUBZ); tool link on the last."""
    lim = 'effort="30" velocity="4"'
    body = "".join(_link(n) for n in ("base", "l1", "l2", "l3", "l4", "l5")) + '<link name="tool0"/>'
    body += _joint("j1", "base", "l1", "revolute", "0 0 1")
    body += _joint("j2", "l1", "l2", "continuous", "0 1 0", limit=lim)
    body += _joint("j3", "l2", "l3", "continuous", "0 0.6 0.8", limit=lim)
    body += _joint("j4", "l3", "l4", "prismatic", "1 0 0", limit='lower="-0.1" upper="0.2" effort="100" velocity="0.5"')
    body += _joint("j5", "l4", "l5", "continuous", "0 0 1", limit=lim)
    body += '<joint name="tool_joint" type="fixed"><parent link="l5"/><child link="tool0"/><origin xyz="0 0.1 0.05"/></joint>'
    return _write(tmp_path, body)


def _to_pinocchio_q(ref: pin.Model, q: np.ndarray) -> np.ndarray:
    """armtrack's one angle per joint -> Pinocchio's configuration ((cos θ, sin θ) for continuous)."""
    out = np.zeros(ref.nq)
    for k in range(1, ref.njoints):
        jm = ref.joints[k]
        out[jm.idx_q : jm.idx_q + jm.nq] = [np.cos(q[k - 1]), np.sin(q[k - 1])] if jm.nq == 2 else [q[k - 1]]
    return out


def _sym(M):
    return np.triu(M) + np.triu(M, 1).T


def test_continuous_joints_load_as_unbounded_revolute_and_equal_pinocchio(continuous_arm):
    ref = pin.buildModelFromUrdf(str(continuous_arm))
    assert [ref.joints[k].shortname() for k in (2, 3, 5)] == [
        "JointModelRUBY", "JointModelRevoluteUnboundedUnaligned", "JointModelRUBZ"]
    r = robots.from_urdf(continuous_arm)
    assert r.dof == 5 and r.joint_names == ("j1", "j2", "j3", "j4", "j5") and r.tool_frame == "tool0"
    np.testing.assert_array_equal(r.position_lower, [-2.0, -np.inf, -np.inf, -0.1, -np.inf])
    np.testing.assert_array_equal(r.position_upper, [2.0, np.inf, np.inf, 0.2, np.inf])
    np.testing.assert_array_equal(r.velocity_limit, [2.0, 4.0, 4.0, 0.5, 4.0])
    np.testing.assert_array_equal(r.effort_limit, [40.0, 30.0, 30.0, 100.0, 30.0])
    data = ref.createData()
    tool = ref.getFrameId("tool0")
    rng = np.random.default_rng(11)
    for _ in range(6):
        q = np.array([rng.uniform(-2, 2), rng.uniform(-9, 9), rng.uniform(-9, 9), rng.uniform(-0.1, 0.2), rng.uniform(-9, 9)])
        v = rng.normal(size=5)
        qp = _to_pinocchio_q(ref, q)
        np.testing.assert_allclose(r.mass_matrix(q), _sym(pin.crba(ref, data, qp)), rtol=0, atol=1e-10)
        g = pin.computeGeneralizedGravity(ref, data, qp)
        np.testing.assert_allclose(r.gravity(q), g, rtol=0, atol=1e-10)
        np.testing.assert_allclose(r.coriolis_matrix(q, v) @ v, pin.nonLinearEffects(ref, data, qp, v) - g, rtol=0, atol=1e-10)
        pin.framesForwardKinematics(ref, data, qp)
        np.testing.assert_allclose(r.fk(q), data.oMf[tool].homogeneous, rtol=0, atol=1e-10)


def test_continuous_joints_run_in_the_compiled_kernels_and_a_closed_loop(continuous_arm):
    r = robots.from_urdf(continuous_arm)
    dyn = K.ChainDynamics(K.chain_from_model(r.base_model, r.payload_joint_id, r.payload_point, r.gravity_vector))
    rng = np.random.default_rng(2)
    for _ in range(4):
        q = rng.uniform([-2, -9, -9, -0.1, -9], [2, 9, 9, 0.2, 9])
        dq, tau = rng.normal(size=5), rng.normal(size=5)
        np.testing.assert_allclose(dyn.mass_matrix(q), r.mass_matrix(q), rtol=0, atol=1e-10)
        np.testing.assert_allclose(dyn.coriolis_matrix(q, dq), r.coriolis_matrix(q, dq), rtol=0, atol=1e-10)
        np.testing.assert_allclose(dyn.forward_dynamics(q, dq, tau), r.forward_dynamics(q, dq, tau), rtol=0, atol=1e-8)
    # the continuous joints turn past ±π and joint 5 past 2π (no limit, no wrap);
    # the compiled loop equals the Pinocchio loop
    wp = np.array([[0.0, 0.0, 0.0, 0.0, 0.0], [0.3, 2.5, -2.0, 0.05, 3.5], [0.1, 4.0, -3.6, 0.1, 6.4]])
    ref = plan([0.0, 2.0, 4.0], wp, "bspline5")
    runs = [simulate(r, ref, control.make("pd", 5, kd=[5, 3, 3, 100, 1], lam=10.0, tau_limit=r.effort_limit),
                     plant=PlantSpec(5), options=SimOptions(duration_s=4.0), engine=e) for e in ("compiled", "reference")]
    assert runs[0].info["engine"] == "compiled" and runs[0].status == runs[1].status == "ok", runs[0].message
    np.testing.assert_allclose(runs[0].q[-1], wp[-1], atol=2e-3)
    np.testing.assert_allclose(runs[0].q, runs[1].q, rtol=0, atol=1e-9)


def test_continuous_joint_without_limit_element_asks_for_its_limits(tmp_path):
    body = _link("base") + _link("a") + _joint("spin", "base", "a", "continuous", "0 0 1", limit="")
    p = _write(tmp_path, body)
    with pytest.raises(InputError) as ei:
        robots.from_urdf(p)
    msg = str(ei.value)
    assert msg.startswith("limits['spin'] (joint 1): velocity limit must be > 0 rad/s, got 0") and "limits={'spin'" in msg
    r = robots.from_urdf(p, limits={"spin": {"velocity": 2.0, "effort": 5.0, "lower": -4.0}})
    assert (r.position_lower[0], r.position_upper[0]) == (-4.0, np.inf)


def test_continuous_joint_outside_the_chain_locks_at_a_given_angle(continuous_arm):
    r = robots.from_urdf(continuous_arm, joints=["j1", "j2"], locked={"j3": 0.7, "j5": -1.2}, tool_frame="l2")
    ref_full = pin.buildModelFromUrdf(str(continuous_arm))
    q_lock = _to_pinocchio_q(ref_full, np.array([0.0, 0.0, 0.7, 0.0, -1.2]))
    ref = pin.buildReducedModel(ref_full, [3, 4, 5], q_lock)
    q = np.array([0.4, 5.0])
    np.testing.assert_allclose(r.mass_matrix(q), _sym(pin.crba(ref, ref.createData(), _to_pinocchio_q(ref, q))), atol=1e-10)
    assert "j3=0.7" in r.source and "j5=-1.2" in r.source


# -------------------------------------------------------------------------------- mimic
def _mimic_arm(tmp_path, multiplier="2", offset="0.1"):
    """j1, j2, then j3 mimicking j2 inside the arm (a coupled joint)."""
    body = "".join(_link(n) for n in ("base", "a", "b", "c"))
    body += _joint("j1", "base", "a", "revolute", "0 0 1") + _joint("j2", "a", "b", "revolute", "0 1 0")
    body += _joint("j3", "b", "c", "revolute", "0 1 0",
                   extra=f'<mimic joint="j2" multiplier="{multiplier}" offset="{offset}"/>')
    return _write(tmp_path, body)


def test_mimic_joint_inside_the_arm_is_refused_naming_it_and_its_leader(tmp_path):
    p = _mimic_arm(tmp_path)
    assert pin.buildModelFromUrdf(str(p)).nv == 3  # Pinocchio alone loads three independent joints
    with pytest.raises(InputError) as ei:
        robots.from_urdf(p)
    msg = str(ei.value)
    assert "\n" not in msg and "JointModel" not in msg
    assert msg.startswith("joints[2]: 'j3' mimics 'j2' (q = 2·q_j2 + 0.1); armtrack does not model coupled joints")
    with pytest.raises(InputError, match=r"joints\[2\]: 'j3' mimics 'j2'"):
        robots.from_urdf(p, joints=["j1", "j2", "j3"])
    # leaving j3 out while j2 moves would break the coupling: refused too, unless frozen on purpose
    with pytest.raises(InputError) as ei:
        robots.from_urdf(p, joints=["j1", "j2"])
    assert str(ei.value).startswith("joints: 'j3' mimics 'j2' (q = 2·q_j2 + 0.1), which is in the chain")
    assert "locked={'j3': value}" in str(ei.value)
    assert robots.from_urdf(p, joints=["j1", "j2"], locked={"j3": 0.3}).dof == 2


def test_mimic_joint_outside_the_chain_follows_its_locked_leader(tmp_path):
    p = _mimic_arm(tmp_path)
    r = robots.from_urdf(p, joints=["j1"], locked={"j2": 0.4}, tool_frame="a")
    full = pin.buildModelFromUrdf(str(p))
    ref = pin.buildReducedModel(full, [2, 3], np.array([0.0, 0.4, 2 * 0.4 + 0.1]))
    for q in ([0.3], [-1.1]):
        np.testing.assert_allclose(r.mass_matrix(q), pin.crba(ref, ref.createData(), np.array(q)), atol=1e-12)
    assert "j2=0.4, j3=0.9" in r.source
    # a locked value that contradicts the coupling is refused; the consistent one is accepted
    with pytest.raises(InputError, match=r"locked\['j3'\]: must be 0.9 = 2·j2 \+ 0.1 \('j3' mimics 'j2'\), got 0.5; lock 'j2' instead"):
        robots.from_urdf(p, joints=["j1"], locked={"j2": 0.4, "j3": 0.5})
    assert robots.from_urdf(p, joints=["j1"], locked={"j2": 0.4, "j3": 0.9}).dof == 1


def test_panda_second_finger_is_locked_by_its_mimic(tmp_path):
    r = robots.from_urdf(PANDA, locked={"panda_finger_joint1": 0.03})
    assert r.dof == 7 and "panda_finger_joint1=0.03, panda_finger_joint2=0.03" in r.source
    full = pin.buildModelFromUrdf(str(PANDA))
    q_lock = pin.neutral(full)
    q_lock[7:9] = 0.03
    ref = pin.buildReducedModel(full, [8, 9], q_lock)
    q = np.array([0.1, -0.3, 0.2, -1.5, 0.3, 1.2, 0.4])
    np.testing.assert_allclose(r.mass_matrix(q), _sym(pin.crba(ref, ref.createData(), q)), atol=1e-12)
    with pytest.raises(InputError, match=r"joints: 'panda_finger_joint2' mimics 'panda_finger_joint1' .* which is in the chain"):
        robots.from_urdf(PANDA, joints=ARM + ["panda_finger_joint1"], tool_frame="panda_leftfinger")


def test_mimic_of_an_unknown_joint_is_refused(tmp_path):
    body = "".join(_link(n) for n in ("base", "a", "b"))
    body += _joint("j1", "base", "a", "revolute", "0 0 1")
    body += _joint("finger", "a", "b", "prismatic", "1 0 0", extra='<mimic joint="nope"/>',
                   limit='lower="0" upper="0.1" effort="10" velocity="1"')
    with pytest.raises(InputError, match=r"path: joint 'finger' mimics 'nope', which is not a movable 1-DoF joint"):
        robots.from_urdf(_write(tmp_path, body))


def test_floating_joint_in_the_chain_is_refused_in_plain_words(tmp_path):
    body = "".join(_link(n) for n in ("world", "a", "b"))
    body += '<joint name="root" type="floating"><parent link="world"/><child link="a"/></joint>'
    body += _joint("j1", "a", "b", "revolute", "0 0 1")
    p = _write(tmp_path, body)
    with pytest.raises(InputError) as ei:
        robots.from_urdf(p, joints=["root", "j1"])
    msg = str(ei.value)
    assert msg.startswith("joints[0]: must be a revolute, continuous or prismatic joint, got 'root', a floating joint (6 DoF)")
    assert "JointModel" not in msg
    with pytest.raises(InputError) as ei:
        robots.from_urdf(p)
    assert "(joint 'root', a floating joint (6 DoF))" in str(ei.value) and "JointModel" not in str(ei.value)


def test_mimic_with_a_bad_multiplier_is_refused_naming_it(tmp_path):
    p = _mimic_arm(tmp_path, multiplier="two")
    with pytest.raises(InputError, match=r"^path: the <mimic> of joint 'j3': multiplier='two' must be a finite number"):
        robots.from_urdf(p, joints=["j1"])
