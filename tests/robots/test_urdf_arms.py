"""from_urdf on real arms (example-robot-data fixtures): chain selection, locking, tool and base
frames, limits, refusals; Pinocchio's own reduced model is the reference."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import armtrack.robots as robots
from armtrack.errors import InputError
from armtrack.robots import _kernels as K

FIX = Path(__file__).parent / "fixtures"
UR5 = FIX / "ur5" / "ur5_robot.urdf"
SOLO12 = FIX / "solo12" / "solo12.urdf"
PANDA = robots.panda_urdf_path()
ARM = [f"panda_joint{k}" for k in range(1, 8)]


def _panda_reference(q_fingers=(0.0, 0.0)):
    full = pin.buildModelFromUrdf(str(PANDA))
    q = pin.neutral(full)
    q[7:9] = q_fingers
    return full, pin.buildReducedModel(full, [full.getJointId("panda_finger_joint1"), full.getJointId("panda_finger_joint2")], q)


def _sym(M):
    return np.triu(M) + np.triu(M, 1).T


def _panda_q(rng, robot):
    return rng.uniform(robot.position_lower, robot.position_upper)


# ------------------------------------------------------------------------------ Panda
def test_panda_loads_as_7dof_arm_with_fingers_locked():
    r = robots.from_urdf(PANDA)
    assert r.dof == 7 and r.joint_names == tuple(ARM)
    assert r.tool_frame == "panda_hand_tcp" and r.base_frame == "panda_link0"
    assert r.name == "panda.urdf"
    assert str(PANDA.resolve()) in r.source and "locked panda_finger_joint1=0, panda_finger_joint2=0" in r.source
    np.testing.assert_allclose(r.position_lower[3], -3.0718)  # joint 4 excludes 0
    np.testing.assert_allclose(r.effort_limit, [87, 87, 87, 87, 12, 12, 12])


def test_panda_dynamics_equal_pinocchio_reduced_model():
    r = robots.from_urdf(PANDA)
    _, ref = _panda_reference()
    data = ref.createData()
    dyn = K.ChainDynamics(K.chain_from_model(r.base_model, r.payload_joint_id, r.payload_point, r.gravity_vector))
    rng = np.random.default_rng(7)
    for _ in range(5):
        q = _panda_q(rng, r)
        dq, ddq = rng.normal(size=7), rng.normal(size=7)
        Mref = _sym(pin.crba(ref, data, q))
        np.testing.assert_allclose(r.mass_matrix(q), Mref, rtol=0, atol=1e-9)
        np.testing.assert_allclose(dyn.mass_matrix(q), Mref, rtol=0, atol=1e-9)  # compiled engine too
        np.testing.assert_allclose(dyn.rnea(q, dq, ddq), pin.rnea(ref, data, q, dq, ddq), rtol=0, atol=1e-9)
        tcp = ref.getFrameId("panda_hand_tcp")
        pin.framesForwardKinematics(ref, data, q)
        np.testing.assert_allclose(r.fk(q), data.oMf[tcp].homogeneous, atol=1e-12)


def test_panda_locked_fingers_carry_their_mass_and_follow_locked_values():
    r0 = robots.from_urdf(PANDA)
    r1 = robots.from_urdf(PANDA, locked={"panda_finger_joint1": 0.04, "panda_finger_joint2": 0.04})
    _, ref1 = _panda_reference((0.04, 0.04))
    q = np.array([0.1, -0.3, 0.2, -1.5, 0.3, 1.2, 0.4])
    np.testing.assert_allclose(r1.mass_matrix(q), _sym(pin.crba(ref1, ref1.createData(), q)), atol=1e-12)
    assert np.abs(r1.mass_matrix(q) - r0.mass_matrix(q)).max() > 1e-6  # opening the fingers moves their mass
    # total mass of the arm's bodies includes both fingers (0.015 kg each in the URDF)
    full = pin.buildModelFromUrdf(str(PANDA))
    assert sum(Y.mass for Y in r0.base_model.inertias) == pytest.approx(sum(Y.mass for Y in full.inertias), abs=1e-12)


def test_panda_with_a_finger_in_the_chain_mixes_revolute_and_prismatic():
    """8-DoF chain (7 revolute + 1 prismatic finger): compiled kernels vs Pinocchio. The second
    finger mimics the first, so it must be frozen explicitly."""
    r = robots.from_urdf(
        PANDA, joints=ARM + ["panda_finger_joint1"], locked={"panda_finger_joint2": 0.0}, tool_frame="panda_leftfinger"
    )
    assert r.dof == 8 and r.tool_frame == "panda_leftfinger"
    chain = K.chain_from_model(r.base_model, r.payload_joint_id, r.payload_point, r.gravity_vector)
    np.testing.assert_array_equal(chain.prismatic, [False] * 7 + [True])
    dyn = K.ChainDynamics(chain)
    model = r.model
    data = model.createData()
    rng = np.random.default_rng(3)
    for _ in range(4):
        q = _panda_q(rng, r)
        dq, tau = rng.normal(size=8), rng.normal(size=8)
        np.testing.assert_allclose(dyn.mass_matrix(q), _sym(pin.crba(model, data, q)), atol=1e-10)
        np.testing.assert_allclose(dyn.coriolis_matrix(q, dq), pin.computeCoriolisMatrix(model, data, q, dq), atol=1e-10)
        np.testing.assert_allclose(dyn.forward_dynamics(q, dq, tau), pin.aba(model, data, q, dq, tau), atol=1e-8)


def test_panda_explicit_tool_frame():
    r = robots.from_urdf(PANDA, tool_frame="panda_hand")
    assert r.tool_frame == "panda_hand"
    q = np.array([0.0, 0.0, 0.0, -1.5, 0.0, 1.5, 0.0])
    tcp = robots.from_urdf(PANDA).fk(q)
    hand = r.fk(q)
    np.testing.assert_allclose(hand[:3, :3] @ [0.0, 0.0, 0.1034] + hand[:3, 3], tcp[:3, 3], atol=1e-12)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"tool_frame": "nope"}, r"tool_frame: must be a frame .* got 'nope'; links there: .*panda_hand"),
        ({"tool_frame": "panda_link3", "joints": ARM}, r"tool_frame: must be carried by the last chain joint 'panda_joint7', got 'panda_link3'"),
        ({"joints": ["panda_joint2", "panda_joint1"]}, r"joints\[1\]: must be the next joint after 'panda_joint2'"),
        ({"joints": ARM + ["panda_finger_joint1", "panda_finger_joint2"]}, r"joints\[8\]: must be the next joint"),
        ({"joints": ["panda_joint1", "elbow"]}, r"joints\[1\]: must be a movable joint .* got 'elbow'"),
        ({"locked": {"panda_finger_joint1": 0.5}}, r"locked\['panda_finger_joint1'\]: must be within the joint limits \[0, 0.04\], got 0.5"),
        ({"locked": {"panda_joint1": 0.0}}, r"locked: must not name a chain joint, got 'panda_joint1'"),
        ({"locked": {"wrist": 0.0}}, r"locked: must name joints .* got 'wrist'"),
        ({"limits": {"panda_joint1": {"speed": 1.0}}}, r"limits\['panda_joint1'\]: keys must be among"),
    ],
)
def test_panda_bad_options_name_the_option(kwargs, match):
    with pytest.raises(InputError, match=match):
        robots.from_urdf(PANDA, **kwargs)


# -------------------------------------------------------------------------------- UR5
def test_ur5_urdf_matches_pinocchio_and_states_its_base_frame():
    r = robots.from_urdf(UR5)
    assert r.dof == 6 and r.name == "ur5_robot.urdf" and r.tool_frame == "tool0" and r.base_frame == "base_link"
    ref = pin.buildModelFromUrdf(str(UR5))
    data = ref.createData()
    builtin = robots.load("ur5")
    rz_pi = np.diag([-1.0, -1.0, 1.0])
    rng = np.random.default_rng(5)
    for _ in range(5):
        q = rng.uniform(-3.0, 3.0, 6)
        np.testing.assert_allclose(r.mass_matrix(q), _sym(pin.crba(ref, data, q)), atol=1e-12)
        # the URDF's base_link is the DH base rotated by pi about z; its tool0 is DH frame 6
        T = r.fk(q)
        Tb = builtin.fk(q)
        np.testing.assert_allclose(T[:3, 3], rz_pi @ Tb[:3, 3], atol=1e-9)
        np.testing.assert_allclose(T[:3, :3], rz_pi @ Tb[:3, :3], atol=1e-9)


def test_builtin_ur5_has_ur_description_joint_names_and_its_tool0_at_every_q():
    """The DH model keeps UR's published parameters; names and zero pose are the URDF's, so a
    plan exports to a UR driver as is. Reference: Pinocchio's own model of ur_description."""
    builtin = robots.load("ur5")
    ref = pin.buildModelFromUrdf(str(UR5))
    assert builtin.joint_names == tuple(ref.names[1:]) == (
        "shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint", "wrist_3_joint")
    data = ref.createData()
    tool0 = ref.getFrameId("tool0")

    def urdf_tool0(q):
        pin.framesForwardKinematics(ref, data, q)
        return data.oMf[tool0].homogeneous.copy()

    base = urdf_tool0(np.zeros(6)) @ np.linalg.inv(builtin.fk(np.zeros(6)))  # the fixed base transform
    np.testing.assert_allclose(base, np.diag([-1.0, -1.0, 1.0, 1.0]), atol=1e-9)  # base_link = DH base turned by π
    rng = np.random.default_rng(16)
    for _ in range(20):
        q = rng.uniform(builtin.position_lower, builtin.position_upper)
        T = base @ builtin.fk(q)
        Tu = urdf_tool0(q)
        np.testing.assert_allclose(T[:3, 3], Tu[:3, 3], rtol=0, atol=1e-6)
        np.testing.assert_allclose(T[:3, :3], Tu[:3, :3], rtol=0, atol=1e-6)


# ---------------------------------------------------------------------------- refusals
def test_solo12_refused_in_one_line_naming_branches():
    with pytest.raises(InputError) as ei:
        robots.from_urdf(SOLO12)
    msg = str(ei.value)
    assert "\n" not in msg
    assert "must be a serial arm, got 4 branches of movable joints" in msg
    for leg in ("FL_HAA..FL_KFE", "FR_HAA..FR_KFE", "HL_HAA..HL_KFE", "HR_HAA..HR_KFE"):
        assert leg in msg
    assert "joints=[...]" in msg and "--joints FL_HAA,FL_HFE,FL_KFE" in msg


def test_solo12_one_leg_by_joints():
    r = robots.from_urdf(SOLO12, joints=["FL_HAA", "FL_HFE", "FL_KFE"])
    assert r.dof == 3 and r.tool_frame == "FL_FOOT"
    full = pin.buildModelFromUrdf(str(SOLO12))
    lock = [j for j in range(1, full.njoints) if not full.names[j].startswith("FL_")]
    ref = pin.buildReducedModel(full, lock, pin.neutral(full))
    q = np.array([0.2, -0.5, 1.1])
    np.testing.assert_allclose(r.mass_matrix(q), _sym(pin.crba(ref, ref.createData(), q)), atol=1e-12)


def _write(tmp_path, body, name="arm.urdf"):
    p = tmp_path / name
    p.write_text(f'<?xml version="1.0"?>\n<robot name="t">{body}</robot>\n')
    return p


_LINK = '<link name="{n}"><inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>'


def _joint(name, parent, child, kind="revolute", limit='lower="-1" upper="1" effort="10" velocity="2"'):
    lim = f"<limit {limit}/>" if limit is not None else ""
    return (f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
            f'<origin xyz="0 0 0.3"/><axis xyz="0 1 0"/>{lim}</joint>')


def test_floating_base_refused(tmp_path):
    body = _LINK.format(n="world") + _LINK.format(n="a") + _LINK.format(n="b")
    body += '<joint name="root" type="floating"><parent link="world"/><child link="a"/></joint>'
    body += _joint("j1", "a", "b")
    p = _write(tmp_path, body)
    with pytest.raises(InputError, match=r"must be a fixed-base arm, got a floating base \(joint 'root'"):
        robots.from_urdf(p)
    r = robots.from_urdf(p, joints=["j1"])  # the base is fixed at its neutral pose
    assert r.dof == 1


@pytest.mark.parametrize(
    "limit, what",
    [
        ('lower="0" upper="0" effort="10" velocity="2"', "position range must be finite with lower < upper, got [0, 0] rad"),
        ('lower="-1" upper="1" effort="0" velocity="2"', "effort limit must be > 0 N·m, got 0"),
        ('lower="-1" upper="1" effort="10" velocity="0"', "velocity limit must be > 0 rad/s, got 0"),
    ],
)
def test_zero_limits_refused_at_load_naming_the_joint(tmp_path, limit, what):
    body = _LINK.format(n="base") + _LINK.format(n="a") + _LINK.format(n="b")
    body += _joint("j1", "base", "a") + _joint("j2", "a", "b", limit=limit)
    p = _write(tmp_path, body)
    with pytest.raises(InputError) as ei:
        robots.from_urdf(p)
    assert str(ei.value).startswith("limits['j2'] (joint 2): ") and what in str(ei.value)
    assert "limits={'j2': {...}}" in str(ei.value)
    r = robots.from_urdf(p, limits={"j2": {"lower": -2.0, "upper": 2.0, "effort": 5.0, "velocity": 1.5}})
    np.testing.assert_allclose([r.position_lower[1], r.position_upper[1], r.effort_limit[1], r.velocity_limit[1]], [-2, 2, 5, 1.5])


def test_prismatic_limits_in_metres(tmp_path):
    body = _LINK.format(n="base") + _LINK.format(n="a") + _LINK.format(n="b")
    body += _joint("lift", "base", "a", kind="prismatic", limit='lower="0" upper="0.5" effort="0" velocity="0.3"')
    body += _joint("j2", "a", "b")
    p = _write(tmp_path, body)
    with pytest.raises(InputError, match=r"limits\['lift'\] \(joint 1\): effort limit must be > 0 N, got 0"):
        robots.from_urdf(p)
    r = robots.from_urdf(p, limits={"lift": {"effort": 200.0}})
    chain = K.chain_from_model(r.base_model, r.payload_joint_id, r.payload_point, r.gravity_vector)
    np.testing.assert_array_equal(chain.prismatic, [True, False])


def test_gripper_words_lock_revolute_fingers_too(tmp_path):
    body = "".join(_LINK.format(n=n) for n in ("base", "a", "b", "flange", "left_finger", "right_finger"))
    body += _joint("j1", "base", "a") + _joint("j2", "a", "b")
    body += '<joint name="j2_flange" type="fixed"><parent link="b"/><child link="flange"/><origin xyz="0 0 0.1"/></joint>'
    body += _joint("gripper_left", "b", "left_finger") + _joint("gripper_right", "b", "right_finger")
    r = robots.from_urdf(_write(tmp_path, body))
    assert r.joint_names == ("j1", "j2") and r.tool_frame == "flange"


def test_default_tool_rank():
    from armtrack.robots.urdf import _tool_rank

    assert _tool_rank("panda_hand_tcp") == 0 and _tool_rank("tool0") == 0
    assert _tool_rank("flange") == 1 and _tool_rank("panda_hand") == 2 and _tool_rank("ee_link") == 2
    assert _tool_rank("wrist_3_link") == 3 and _tool_rank("tool_flange") == 0  # tool* prefix first
