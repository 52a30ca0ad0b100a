"""Built-in robots: ``planar2``, ``ur5``, ``puma560`` (docs/method.md §1).

Each model is a :class:`pinocchio.Model` built programmatically. The 6-DoF arms
use *standard* Denavit–Hartenberg parameters: joint ``i`` rotates about
``z_{i-1}``, and the constant part of link ``i`` is
``A_i = Tz(d_i) · Tx(a_i) · Rx(α_i)``, which is the placement of joint ``i+1`` in
the frame of joint ``i`` (joint 1 sits at the base origin). Link inertial
parameters given in DH frame ``i`` are mapped into the frame of joint ``i``
with ``A_i``. The tool frame is DH frame ``n`` (``A_n`` in the last joint frame).
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from .model import Robot, robot_from_model

__all__ = ["planar2", "ur5", "puma560", "dh_transform", "BUILTINS", "UR5_JOINT_NAMES"]

GRAVITY = 9.81  # m/s², docs/method.md §1


def dh_transform(d: float, a: float, alpha: float, theta: float = 0.0) -> pin.SE3:
    """Standard DH link transform ``Rz(θ) Tz(d) Tx(a) Rx(α)`` as a :class:`pinocchio.SE3`."""
    ca, sa = math.cos(alpha), math.sin(alpha)
    Rx = np.array([[1.0, 0.0, 0.0], [0.0, ca, -sa], [0.0, sa, ca]])
    const = pin.SE3(Rx, np.array([a, 0.0, d]))
    ct, st = math.cos(theta), math.sin(theta)
    Rz = np.array([[ct, -st, 0.0], [st, ct, 0.0], [0.0, 0.0, 1.0]])
    return pin.SE3(Rz, np.zeros(3)) * const


def _add_frames(model: pin.Model, jid: int, body_name: str) -> None:
    """Add the joint frame and a body frame for joint ``jid`` (as the URDF parser does)."""
    parent_frame = 0
    for fid in range(len(model.frames) - 1, -1, -1):
        if model.frames[fid].parentJoint == model.parents[jid]:
            parent_frame = fid
            break
    jf = model.addJointFrame(jid, parent_frame)
    model.addBodyFrame(body_name, jid, pin.SE3.Identity(), jf)


def _build_dh_model(name, d, a, alpha, masses, coms, inertias, lower, upper, vel, eff, joint_names=None):
    """Chain of ``JointModelRZ`` from standard DH; inertias about the CoM in DH frame i.
    Joints are named ``joint1..joint n`` unless ``joint_names`` are given."""
    model = pin.Model()
    model.name = name
    model.gravity = pin.Motion(np.array([0.0, 0.0, -GRAVITY]), np.zeros(3))
    parent = 0
    placement = pin.SE3.Identity()
    n = len(d)
    for i in range(n):
        jid = model.addJoint(
            parent,
            pin.JointModelRZ(),
            placement,
            f"joint{i + 1}" if joint_names is None else joint_names[i],
            np.array([eff[i]]),
            np.array([vel[i]]),
            np.array([lower[i]]),
            np.array([upper[i]]),
        )
        A = dh_transform(d[i], a[i], alpha[i])
        inertia_dh = pin.Inertia(float(masses[i]), np.asarray(coms[i], float), np.asarray(inertias[i], float))
        model.appendBodyToJoint(jid, A.act(inertia_dh), pin.SE3.Identity())
        _add_frames(model, jid, f"link{i + 1}")
        parent = jid
        placement = A
    return model, placement  # placement = A_n = tool frame in last joint frame


# --------------------------------------------------------------------- planar2
#: planar2's limits are armtrack's own; it defines no acceleration or jerk limit.
PLANAR2_LIMITS_SOURCE = "armtrack's own (velocity 3 rad/s per joint); no acceleration or jerk limits are defined for planar2"
PLANAR2_SOURCE = "docs/method.md §1 planar2 (armtrack): l=(1.0, 0.8) m, m=(4.0, 3.0) kg, lc=(0.5, 0.4) m, I=m l²/12, tip payload 2.0 kg"


def planar2() -> Robot:
    """2-link arm in a vertical plane with a 2 kg tip payload (docs/method.md §1, exact).

    Geometry: the arm moves in the world y–z plane (z up, gravity
    ``(0, 0, −9.81)`` m/s²); both joint axes are world/body ``+x`` (Pinocchio
    ``JointModelRX``), so a positive angle is counter-clockwise seen from
    ``+x``. At ``q = 0`` both links lie along ``+y`` (horizontal); ``q1`` is
    the angle of link 1 from the horizontal, ``q2`` that of link 2 relative to
    link 1. Links are thin uniform rods along their body ``y`` axis:

    ====== ===== ===== ====== ===================
    link   l [m] m [kg] lc [m] I about CoM [kg·m²]
    ====== ===== ===== ====== ===================
    1      1.0   4.0   0.5    4.0·1.0²/12
    2      0.8   3.0   0.4    3.0·0.8²/12
    ====== ===== ===== ====== ===================

    The payload (nominal 2.0 kg, change with :meth:`Robot.with_payload`) is a
    point mass at the tool point, the tip of link 2 (0.8 m along link 2).
    Limits: ``|q| <= π`` rad, ``|dq| <= 3`` rad/s, ``|τ| <= (300, 150)`` N·m (ours); no
    acceleration or jerk limit is defined (``None``).

    Source: the armtrack method (docs/method.md §1), whose closed-form ``M, C, G``
    this model reproduces to round-off.

    Returns
    -------
    Robot
    """
    l1, l2 = 1.0, 0.8
    m1, m2 = 4.0, 3.0
    lc1, lc2 = 0.5, 0.4
    I1, I2 = m1 * l1**2 / 12.0, m2 * l2**2 / 12.0
    model = pin.Model()
    model.name = "planar2"
    model.gravity = pin.Motion(np.array([0.0, 0.0, -GRAVITY]), np.zeros(3))
    eff = [300.0, 150.0]
    j1 = model.addJoint(0, pin.JointModelRX(), pin.SE3.Identity(), "joint1",
                        np.array([eff[0]]), np.array([3.0]), np.array([-math.pi]), np.array([math.pi]))
    model.appendBodyToJoint(j1, pin.Inertia(m1, np.array([0.0, lc1, 0.0]), np.diag([I1, 0.0, I1])), pin.SE3.Identity())
    _add_frames(model, j1, "link1")
    j2 = model.addJoint(j1, pin.JointModelRX(), pin.SE3(np.eye(3), np.array([0.0, l1, 0.0])), "joint2",
                        np.array([eff[1]]), np.array([3.0]), np.array([-math.pi]), np.array([math.pi]))
    model.appendBodyToJoint(j2, pin.Inertia(m2, np.array([0.0, lc2, 0.0]), np.diag([I2, 0.0, I2])), pin.SE3.Identity())
    _add_frames(model, j2, "link2")
    tool = pin.SE3(np.eye(3), np.array([0.0, l2, 0.0]))
    return robot_from_model(
        "planar2", model, tool, PLANAR2_SOURCE, payload_mass_kg=2.0,
        base_frame="planar2 base (joint 1 at the origin, rotating about x)", tool_frame="tip of link 2",
        limits_source=PLANAR2_LIMITS_SOURCE,
    )


# ------------------------------------------------------------------------- UR5
UR5_SOURCE = (
    "Universal Robots, 'DH parameters for calculations of kinematics and dynamics' (UR5, CB-series): "
    "standard DH, masses and centres of mass; inertia tensors approximated as uniform solid cylinders"
)

#: Universal Robots publish joint speeds (UR5 datasheet: 180°/s on every joint) but no
#: joint acceleration or jerk limits, neither in the datasheet nor in ``ur_description``.
UR5_LIMITS_SOURCE = (
    "velocity: UR5 datasheet, 180°/s per joint; Universal Robots publish no joint acceleration or jerk limits"
)
#: ur_description's joint names, so that a plan exports to a UR ros2_control driver as is.
UR5_JOINT_NAMES = (
    "shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint", "wrist_3_joint",
)
UR5_DH_D = (0.089159, 0.0, 0.0, 0.10915, 0.09465, 0.0823)
UR5_DH_A = (0.0, -0.425, -0.39225, 0.0, 0.0, 0.0)
UR5_DH_ALPHA = (math.pi / 2, 0.0, 0.0, math.pi / 2, -math.pi / 2, 0.0)
UR5_MASS = (3.7, 8.393, 2.275, 1.219, 1.219, 0.1879)
UR5_COM = (
    (0.0, -0.02561, 0.00193),
    (0.2125, 0.0, 0.11336),
    (0.15, 0.0, 0.0265),
    (0.0, -0.0018, 0.01634),
    (0.0, 0.0018, 0.01634),
    (0.0, 0.0, -0.001159),
)
# (axis in DH frame i, radius [m], length [m]) of the cylinder approximating each link
UR5_CYLINDERS = (
    ("y", 0.06, 0.15),      # shoulder housing, axis = joint-1 axis (y1 = z0)
    ("x", 0.06, 0.425),     # upper arm, along a2
    ("x", 0.06, 0.39225),   # forearm, along a3
    ("y", 0.045, 0.12),     # wrist 1 housing, axis = joint-4 axis (y4 = z3)
    ("y", 0.045, 0.12),     # wrist 2 housing, axis = joint-5 axis (y5 = −z4)
    ("z", 0.0375, 0.0345),  # wrist 3 / flange, axis = joint-6 axis (z6 = z5)
)


def _cylinder_inertia(m: float, axis: str, r: float, length: float) -> np.ndarray:
    """Inertia about the CoM of a uniform solid cylinder [kg·m²], ``(3, 3)``."""
    axial = 0.5 * m * r**2
    transverse = m * (3.0 * r**2 + length**2) / 12.0
    k = "xyz".index(axis)
    diag = np.full(3, transverse)
    diag[k] = axial
    return np.diag(diag)


def ur5() -> Robot:
    """Universal Robots UR5 (CB-series), 6 revolute joints, standard DH.

    Kinematics, masses and centres of mass from Universal Robots' published
    table "DH parameters for calculations of kinematics and dynamics"
    (universal-robots.com support article; same values in Corke's Robotics
    Toolbox ``mdl_ur5``):

    - ``d = (0.089159, 0, 0, 0.10915, 0.09465, 0.0823)`` m
    - ``a = (0, −0.425, −0.39225, 0, 0, 0)`` m
    - ``α = (π/2, 0, 0, π/2, −π/2, 0)`` rad
    - masses ``(3.7, 8.393, 2.275, 1.219, 1.219, 0.1879)`` kg (link 3: 2.275 kg
      as in the ``ur_description`` URDF; UR's web table lists 2.33 kg)
    - centres of mass in DH frame i [m]: ``(0, −0.02561, 0.00193)``,
      ``(0.2125, 0, 0.11336)``, ``(0.15, 0, 0.0265)``, ``(0, −0.0018, 0.01634)``,
      ``(0, 0.0018, 0.01634)``, ``(0, 0, −0.001159)``.

    UR does not publish inertia tensors. **Approximation:** each link is a
    uniform solid cylinder about its CoM (axial ``m r²/2``, transverse
    ``m (3r² + L²)/12``): shoulder r = 0.06, L = 0.15 along the joint-1 axis;
    upper arm r = 0.06, L = 0.425 and forearm r = 0.06, L = 0.39225 along the
    link (DH x); wrists 1–2 r = 0.045, L = 0.12 along their joint axes; wrist 3
    r = 0.0375, L = 0.0345 along joint 6 (radii and lengths of the same kind as
    the ``ur_description`` package's cylinder approximation).

    Limits: positions ±2π rad, speeds π rad/s (UR5 datasheet: 180°/s), torques
    (150, 150, 150, 28, 28, 28) N·m (``ur_description`` joint limits). Universal Robots
    publish no joint acceleration or jerk limits: ``acceleration_limit`` and
    ``jerk_limit`` are ``None``.
    Tool frame: DH frame 6 (flange centre), no tool offset. Payload 0 kg.

    Joint names and zero pose are ``ur_description``'s (:data:`UR5_JOINT_NAMES`,
    ``shoulder_pan_joint`` … ``wrist_3_joint``): its URDF's ``tool0`` is DH frame 6 at
    every ``q``, its ``base_link`` the DH base turned by π about z.

    Returns
    -------
    Robot
    """
    inertias = [_cylinder_inertia(m, *cyl) for m, cyl in zip(UR5_MASS, UR5_CYLINDERS)]
    two_pi = 2.0 * math.pi
    model, tool = _build_dh_model(
        "ur5", UR5_DH_D, UR5_DH_A, UR5_DH_ALPHA, UR5_MASS, UR5_COM, inertias,
        lower=[-two_pi] * 6, upper=[two_pi] * 6, vel=[math.pi] * 6,
        eff=[150.0, 150.0, 150.0, 28.0, 28.0, 28.0], joint_names=UR5_JOINT_NAMES,
    )
    return robot_from_model(
        "ur5", model, tool, UR5_SOURCE, base_frame="DH frame 0 (joint 1 axis = z)", tool_frame="DH frame 6 (flange)",
        limits_source=UR5_LIMITS_SOURCE,
    )


# --------------------------------------------------------------------- PUMA560
PUMA560_SOURCE = (
    "Armstrong, Khatib & Burdick (1986); Corke & Armstrong-Helouvry (1994), as in P. Corke's "
    "Robotics Toolbox Puma560 model (standard DH, link-side, no motor inertia)"
)

PUMA_DH_D = (0.0, 0.0, 0.15005, 0.4318, 0.0, 0.0)
PUMA_DH_A = (0.0, 0.4318, 0.0203, 0.0, 0.0, 0.0)
PUMA_DH_ALPHA = (math.pi / 2, 0.0, -math.pi / 2, math.pi / 2, -math.pi / 2, 0.0)
PUMA_MASS = (0.0, 17.4, 4.8, 0.82, 0.34, 0.09)
PUMA_COM = (
    (0.0, 0.0, 0.0),
    (-0.3638, 0.006, 0.2275),
    (-0.0203, -0.0141, 0.070),
    (0.0, 0.019, 0.0),
    (0.0, 0.0, 0.0),
    (0.0, 0.0, 0.032),
)
PUMA_INERTIA_DIAG = (  # Ixx, Iyy, Izz about the CoM in DH frame i [kg·m²]
    (0.0, 0.35, 0.0),
    (0.13, 0.524, 0.539),
    (0.066, 0.086, 0.0125),
    (1.8e-3, 1.3e-3, 1.8e-3),
    (0.3e-3, 0.4e-3, 0.3e-3),
    (0.15e-3, 0.15e-3, 0.04e-3),
)
_DEG = math.pi / 180.0
PUMA_QLIM = ((-160, 160), (-45, 225), (-225, 45), (-110, 170), (-100, 100), (-266, 266))
#: Reflected rotor inertia Jm·G² [kg·m²] of the PUMA 560 drives, from Corke &
#: Armstrong-Hélouvry (1994) as in Corke's toolbox (Jm = 200e-6 ×3, 33e-6 ×3 kg·m²;
#: G = −62.6111, 107.815, −53.7063, 76.0364, 71.923, 76.686). Not part of the link-side
#: ``puma560`` model; apply with ``robot.with_armature(PUMA560_ROTOR_INERTIA)``.
PUMA560_ROTOR_INERTIA = tuple(
    jm * g * g
    for jm, g in zip((200e-6, 200e-6, 200e-6, 33e-6, 33e-6, 33e-6), (-62.6111, 107.815, -53.7063, 76.0364, 71.923, 76.686))
)
#: No source publishes PUMA 560 joint acceleration or jerk limits; its speed limits are
#: nominal values (see :func:`puma560`).
PUMA560_LIMITS_SOURCE = (
    "velocity: nominal values of the PUMA 560 control literature, not in the cited parameter sets; "
    "no published joint acceleration or jerk limits"
)
PUMA_EFFORT = (97.6, 186.4, 89.4, 24.2, 20.1, 21.3)
PUMA_VELOCITY = (8.0, 10.0, 10.0, 5.0, 5.0, 5.0)


def puma560() -> Robot:
    """Unimation PUMA 560, 6 revolute joints, standard DH, link-side dynamics.

    Parameters as in Peter Corke's Robotics Toolbox ``Puma560`` /
    ``mdl_puma560`` model, which compiles B. Armstrong, O. Khatib and
    J. Burdick, "The explicit dynamic model and inertial parameters of the
    PUMA 560 arm", IEEE ICRA 1986, and P. Corke and B. Armstrong-Hélouvry,
    "A search for consensus among model parameters reported for the PUMA 560
    robot", IEEE ICRA 1994:

    - ``d = (0, 0, 0.15005, 0.4318, 0, 0)`` m (base at the shoulder; the 0.672 m
      pedestal height of the Python toolbox model is not included)
    - ``a = (0, 0.4318, 0.0203, 0, 0, 0)`` m
    - ``α = (π/2, 0, −π/2, π/2, −π/2, 0)`` rad
    - masses ``(0, 17.4, 4.8, 0.82, 0.34, 0.09)`` kg (m1 = 0: its value does not
      enter the dynamics once link 1 inertia is taken about the joint axis)
    - centres of mass in DH frame i [m]: ``(0, 0, 0)``, ``(−0.3638, 0.006,
      0.2275)``, ``(−0.0203, −0.0141, 0.070)``, ``(0, 0.019, 0)``, ``(0, 0, 0)``,
      ``(0, 0, 0.032)``
    - principal inertias about the CoM in DH frame i (Ixx, Iyy, Izz) [kg·m²]:
      ``(0, 0.35, 0)``, ``(0.13, 0.524, 0.539)``, ``(0.066, 0.086, 0.0125)``,
      ``(1.8e-3, 1.3e-3, 1.8e-3)``, ``(0.3e-3, 0.4e-3, 0.3e-3)``,
      ``(0.15e-3, 0.15e-3, 0.04e-3)``; products of inertia zero.

    Motor (armature) inertia, gear ratios and friction of the toolbox model are
    deliberately omitted (link side only).

    Limits: positions (deg) ±160, [−45, 225], [−225, 45], [−110, 170], ±100,
    ±266 (toolbox ``qlim``, from Wang & Chen 1991). Torque limits
    (97.6, 186.4, 89.4, 24.2, 20.1, 21.3) N·m and speed limits
    (8, 10, 10, 5, 5, 5) rad/s are nominal values of the kind quoted in the
    PUMA 560 control literature; they are not part of the cited parameter sets. No
    acceleration or jerk limits are published: ``acceleration_limit`` and ``jerk_limit``
    are ``None``.
    Tool frame: DH frame 6 (wrist flange), no tool offset. Payload 0 kg.

    Returns
    -------
    Robot
    """
    inertias = [np.diag(v) for v in PUMA_INERTIA_DIAG]
    model, tool = _build_dh_model(
        "puma560", PUMA_DH_D, PUMA_DH_A, PUMA_DH_ALPHA, PUMA_MASS, PUMA_COM, inertias,
        lower=[lo * _DEG for lo, _ in PUMA_QLIM], upper=[hi * _DEG for _, hi in PUMA_QLIM],
        vel=PUMA_VELOCITY, eff=PUMA_EFFORT,
    )
    return robot_from_model(
        "puma560", model, tool, PUMA560_SOURCE, base_frame="DH frame 0 (joint 1 axis = z)", tool_frame="DH frame 6 (flange)",
        limits_source=PUMA560_LIMITS_SOURCE,
    )


BUILTINS = {"planar2": (planar2, PLANAR2_SOURCE), "puma560": (puma560, PUMA560_SOURCE), "ur5": (ur5, UR5_SOURCE)}
