"""The :class:`Robot` value type: a Pinocchio model plus limits, tool and payload.

All rigid-body quantities are computed by Pinocchio (docs/method.md §1); this module only
validates inputs, keeps the payload bookkeeping and returns fresh float64 arrays.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from armtrack.errors import InputError, LimitError

from armtrack._validate import as_array, as_float_array, as_limit_array, as_scalar, readonly

__all__ = ["Robot", "TOOL_FRAME_NAME", "UrdfText"]

#: Name of the operational frame added to :attr:`Robot.model` for the tool.
TOOL_FRAME_NAME = "armtrack_tool"


@dataclass(frozen=True)
class UrdfText:
    """The URDF a robot was built from, kept for its geometry (collision, visual).

    Attributes
    ----------
    xml : str
        The URDF text (a xacro file's expansion for a xacro robot).
    base_dir : str
        Folder a relative mesh path is relative to (the file's folder).
    package_paths : tuple of (str, str)
        ``(package, folder)`` pairs ``package://PKG/`` and ``$(find PKG)`` resolve through
        before ``ROS_PACKAGE_PATH`` (:mod:`armtrack.robots.packages`).
    """

    xml: str = field(repr=False)
    base_dir: str
    package_paths: tuple[tuple[str, str], ...] = ()


@dataclass(frozen=True, eq=False)
class Robot:
    """A serial manipulator with revolute/prismatic 1-DoF joints.

    Instances are immutable values: changing the payload returns a new robot
    (:meth:`with_payload`). Every method validates its inputs and returns new
    float64 arrays. Units are SI (rad, rad/s, rad/s², m, kg, N·m).

    Attributes
    ----------
    name : str
        Robot name (e.g. ``"ur5"``).
    base_model : pinocchio.Model
        Rigid-body model *without* the payload (do not mutate).
    joint_names : tuple of str
        Pinocchio joint names, ``(dof,)``.
    position_lower, position_upper : numpy.ndarray
        Joint position limits [rad or m], shape ``(dof,)``, read-only.
    velocity_limit : numpy.ndarray
        Joint speed limits [rad/s], shape ``(dof,)``, read-only.
    effort_limit : numpy.ndarray
        Joint torque limits [N·m], shape ``(dof,)``, read-only.
    acceleration_limit, jerk_limit : numpy.ndarray or None
        Joint acceleration [rad/s²] and jerk [rad/s³] limits, shape ``(dof,)``, read-only
        (``inf`` for a joint without one); ``None`` where the source publishes none.
    limits_source : str
        Where the velocity, acceleration and jerk limits come from, and which are not
        published.
    notes : tuple of str
        One line per choice the loader made that the user should know of: each locked
        joint with its value and why, a tool-frame name shared by a joint and a link.
    limit_origins : dict or None
        For a URDF robot, where each limit came from: ``{"lower", "upper", "velocity",
        "effort", "acceleration", "jerk"} -> (origin per joint)``, an origin being
        ``URDF``, ``published`` (a table shipped with armtrack), ``limits file`` (MoveIt's
        ``joint_limits.yaml``), ``limits=`` or ``none``; ``None`` for a built-in robot
        (its :attr:`limits_source` says).
    source : str
        Where the parameters come from (paper, datasheet or URDF path).
    payload_mass_kg : float
        Point mass [kg] at :attr:`payload_point` of joint :attr:`payload_joint_id`.
    payload_joint_id : int
        Pinocchio joint index carrying the payload (the last joint).
    payload_point : numpy.ndarray
        Payload position in that joint's frame [m], shape ``(3,)`` (the tool point).
    tool_placement : pinocchio.SE3
        Tool frame expressed in the frame of joint :attr:`payload_joint_id`.
    gravity_vector : numpy.ndarray
        Gravity acceleration in the base frame [m/s²], shape ``(3,)``.
    base_frame : str
        The frame every pose (FK, IK targets, the rectangle) is expressed in, e.g.
        ``"DH frame 0"`` for the built-in arms or the URDF root link (``"base_link"``).
    tool_frame : str
        Name of the tool frame (``"DH frame n"``, or the URDF link it sits on).
    urdf : UrdfText or None
        The URDF the robot was built from (None for the built-in robots): its collision
        geometry is what :mod:`armtrack.robots.collision` checks.
    model : pinocchio.Model
        ``base_model`` with the payload point mass merged into the last body's
        inertia and the tool frame added (derived; not an init argument).
    """

    name: str
    base_model: pin.Model = field(repr=False)
    joint_names: tuple[str, ...]
    position_lower: np.ndarray = field(repr=False)
    position_upper: np.ndarray = field(repr=False)
    velocity_limit: np.ndarray = field(repr=False)
    effort_limit: np.ndarray = field(repr=False)
    source: str = field(repr=False)
    payload_mass_kg: float = 0.0
    payload_joint_id: int = field(default=-1, repr=False)
    payload_point: np.ndarray = field(default=None, repr=False)  # type: ignore[assignment]
    tool_placement: pin.SE3 = field(default=None, repr=False)  # type: ignore[assignment]
    gravity_vector: np.ndarray = field(default=None, repr=False)  # type: ignore[assignment]
    base_frame: str = field(default="base", repr=False)
    tool_frame: str = field(default="tool", repr=False)
    acceleration_limit: np.ndarray | None = field(default=None, repr=False)
    jerk_limit: np.ndarray | None = field(default=None, repr=False)
    limits_source: str = field(default="", repr=False)
    notes: tuple[str, ...] = field(default=(), repr=False)
    limit_origins: dict | None = field(default=None, repr=False, compare=False)
    urdf: UrdfText | None = field(default=None, repr=False, compare=False)
    model: pin.Model = field(init=False, repr=False, compare=False)
    _data: pin.Data = field(init=False, repr=False, compare=False)
    _tool_frame_id: int = field(init=False, repr=False, compare=False)

    # ------------------------------------------------------------------ setup
    def __post_init__(self) -> None:
        base = self.base_model
        if not isinstance(base, pin.Model):
            raise InputError(f"base_model: must be a pinocchio.Model, got {type(base).__name__}")
        if base.nq != base.nv:
            raise InputError(
                f"base_model: only 1-DoF revolute/prismatic joints are supported (nq == nv), "
                f"got nq={base.nq}, nv={base.nv}"
            )
        n = base.nv
        if n < 1:
            raise InputError("base_model: the model has no degrees of freedom")
        set_ = lambda k, v: object.__setattr__(self, k, v)  # noqa: E731
        set_("joint_names", tuple(str(s) for s in self.joint_names))
        if len(self.joint_names) != n:
            raise InputError(f"joint_names: must hold {n} names, got {len(self.joint_names)}")
        for attr in ("position_lower", "position_upper", "velocity_limit", "effort_limit"):
            set_(attr, readonly(as_limit_array(getattr(self, attr), attr, n)))
        for attr in ("acceleration_limit", "jerk_limit"):
            if getattr(self, attr) is not None:
                lim = as_limit_array(getattr(self, attr), attr, n)
                bad = np.flatnonzero(~(lim > 0))
                if bad.size:
                    j = int(bad[0])
                    raise InputError(f"{attr}[{j}] (joint {j + 1}): must be > 0 (inf for none), got {float(lim[j])!r}")
                set_(attr, readonly(lim))
        set_("limits_source", str(self.limits_source))
        bad = np.flatnonzero(self.position_lower > self.position_upper)
        if bad.size:
            j = int(bad[0])
            raise InputError(
                f"position_lower[{j}]: lower limit {self.position_lower[j]} exceeds upper limit "
                f"{self.position_upper[j]} (joint {j + 1})"
            )
        set_("payload_mass_kg", as_scalar(self.payload_mass_kg, "payload_mass_kg", minimum=0.0))
        jid = n if self.payload_joint_id == -1 else int(self.payload_joint_id)
        if not 1 <= jid < base.njoints:
            raise InputError(f"payload_joint_id: must be in 1..{base.njoints - 1}, got {jid}")
        set_("payload_joint_id", jid)
        tool = pin.SE3.Identity() if self.tool_placement is None else pin.SE3(self.tool_placement)
        set_("tool_placement", tool)
        point = tool.translation if self.payload_point is None else self.payload_point
        set_("payload_point", readonly(as_array(point, "payload_point", (3,))))
        g = base.gravity.linear if self.gravity_vector is None else self.gravity_vector
        set_("gravity_vector", readonly(as_array(g, "gravity_vector", (3,))))

        base = pin.Model(base)  # private copy; callers' model is never touched
        base.gravity = pin.Motion(self.gravity_vector, np.zeros(3))
        set_("base_model", base)
        model = pin.Model(base)
        if self.payload_mass_kg > 0.0:
            model.inertias[jid] = model.inertias[jid] + pin.Inertia(
                self.payload_mass_kg, self.payload_point.copy(), np.zeros((3, 3))
            )
        jname = model.names[jid]
        parent_frame = model.getFrameId(jname, pin.FrameType.JOINT) if model.existFrame(jname, pin.FrameType.JOINT) else 0
        fid = model.addFrame(pin.Frame(TOOL_FRAME_NAME, jid, parent_frame, tool, pin.FrameType.OP_FRAME))
        set_("model", model)
        set_("_tool_frame_id", int(fid))
        set_("_data", model.createData())  # scratch buffer, not state

    # ------------------------------------------------------------- properties
    @property
    def dof(self) -> int:
        """Number of joints ``n``."""
        return int(self.base_model.nv)

    @property
    def joint_types(self) -> tuple[str, ...]:
        """``revolute``, ``continuous`` (revolute without position limits) or ``prismatic`` per joint."""
        cont = self.continuous
        return tuple(
            "prismatic" if self.base_model.joints[k + 1].shortname().startswith("JointModelP")
            else ("continuous" if cont[k] else "revolute")
            for k in range(self.dof)
        )

    @property
    def continuous(self) -> np.ndarray:
        """Which joints are continuous (no position limits; :mod:`armtrack.robots.continuous`),
        shape ``(dof,)`` bool."""
        from .continuous import continuous_mask

        return continuous_mask(self.position_lower, self.position_upper)

    def __repr__(self) -> str:
        return f"Robot(name={self.name!r}, dof={self.dof}, payload_mass_kg={self.payload_mass_kg})"

    # ------------------------------------------------------------- validation
    def _q(self, q, name: str = "q") -> np.ndarray:
        return as_array(q, name, (self.dof,), joint_axis=0)

    def with_payload(self, mass_kg: float) -> "Robot":
        """Return a copy of this robot carrying a tool-point payload.

        Parameters
        ----------
        mass_kg : float
            Payload point mass [kg], finite and ``>= 0``.

        Returns
        -------
        Robot
            A new robot; ``self`` is unchanged.
        """
        m = as_scalar(mass_kg, "mass_kg", minimum=0.0)
        return dataclasses.replace(self, payload_mass_kg=m)

    @property
    def armature(self) -> np.ndarray:
        """Reflected rotor inertia per joint [kg·m²] on M's diagonal (Pinocchio ``armature``)."""
        return np.array(self.base_model.armature, dtype=float)

    def with_armature(self, armature_kgm2) -> "Robot":
        """Return a copy whose joints carry rotor inertia (motor inertia × gear ratio²).

        Parameters
        ----------
        armature_kgm2 : float or array_like, shape (dof,)
            Reflected rotor inertia [kg·m²], finite and ``>= 0``; Pinocchio adds it to the
            diagonal of M in CRBA, ABA and RNEA.
        """
        a = np.asarray(armature_kgm2, dtype=float)
        if a.ndim == 0:
            a = np.full(self.dof, float(a))
        if a.shape != (self.dof,):
            raise InputError(f"armature_kgm2: must have shape ({self.dof},), got shape {a.shape}")
        bad = np.flatnonzero(~np.isfinite(a) | (a < 0))
        if bad.size:
            j = int(bad[0])
            raise InputError(f"armature_kgm2[{j}] (joint {j + 1}): must be finite and >= 0, got {float(a[j])!r}")
        base = pin.Model(self.base_model)
        base.armature = a
        return dataclasses.replace(self, base_model=base)

    def check_joint_positions(self, Q, name: str = "waypoints") -> None:
        """Raise :class:`LimitError` if any joint position is outside its limits.

        Parameters
        ----------
        Q : array_like, shape (n,) or (m, n)
            Joint positions [rad]; rows are samples.
        name : str
            Argument name used in the error message.

        Raises
        ------
        LimitError
            Naming the joint (1-based), the sample index and the value.
        """
        a = as_float_array(Q, name, "an array of numbers")
        if a.ndim == 1:
            a2 = as_array(a, name, (self.dof,), joint_axis=0)[None, :]
        elif a.ndim == 2:
            a2 = as_array(a, name, (-1, self.dof), joint_axis=1)
        else:
            raise InputError(f"{name}: must have shape (n_samples, {self.dof}) or ({self.dof},), got shape {a.shape}")
        lo, hi = self.position_lower, self.position_upper
        bad = (a2 < lo) | (a2 > hi)
        if bad.any():
            i, j = (int(v) for v in np.argwhere(bad)[0])
            where = f"{name}[{i}, {j}]" if a.ndim == 2 else f"{name}[{j}]"
            raise LimitError(
                f"{where}: joint {j + 1} position {a2[i, j]:.6g} rad outside limits "
                f"[{lo[j]:.6g}, {hi[j]:.6g}] of robot {self.name!r}"
                + (f" (sample {i})" if a.ndim == 2 else "")
            )

    # --------------------------------------------------------------- dynamics
    def mass_matrix(self, q) -> np.ndarray:
        """Joint-space inertia matrix ``M(q)`` (CRBA), shape ``(n, n)`` [kg·m²]."""
        q = self._q(q)
        M = pin.crba(self.model, self._data, q)
        U = np.triu(M)
        return U + np.triu(U, 1).T

    def coriolis_matrix(self, q, dq) -> np.ndarray:
        """Coriolis/centrifugal matrix ``C(q, dq)`` with ``Ṁ − 2C`` skew, ``(n, n)``."""
        q, dq = self._q(q), self._q(dq, "dq")
        return np.array(pin.computeCoriolisMatrix(self.model, self._data, q, dq), dtype=np.float64)

    def gravity(self, q) -> np.ndarray:
        """Generalized gravity torque ``G(q)``, shape ``(n,)`` [N·m]."""
        q = self._q(q)
        return np.array(pin.computeGeneralizedGravity(self.model, self._data, q), dtype=np.float64)

    def nonlinear_effects(self, q, dq) -> np.ndarray:
        """``C(q, dq) dq + G(q)``, shape ``(n,)`` [N·m]."""
        q, dq = self._q(q), self._q(dq, "dq")
        return np.array(pin.nonLinearEffects(self.model, self._data, q, dq), dtype=np.float64)

    def inverse_dynamics(self, q, dq, ddq) -> np.ndarray:
        """Joint torques ``M ddq + C dq + G`` (RNEA), shape ``(n,)`` [N·m]."""
        q, dq, ddq = self._q(q), self._q(dq, "dq"), self._q(ddq, "ddq")
        return np.array(pin.rnea(self.model, self._data, q, dq, ddq), dtype=np.float64)

    def forward_dynamics(self, q, dq, tau) -> np.ndarray:
        """Joint accelerations ``M⁻¹ (tau − C dq − G)`` (ABA), shape ``(n,)`` [rad/s²]."""
        q, dq, tau = self._q(q), self._q(dq, "dq"), self._q(tau, "tau")
        return np.array(pin.aba(self.model, self._data, q, dq, tau), dtype=np.float64)

    # ------------------------------------------------------------- kinematics
    def fk(self, q) -> np.ndarray:
        """Tool pose in the base frame, homogeneous ``(4, 4)`` [m]."""
        q = self._q(q)
        pin.forwardKinematics(self.model, self._data, q)
        return np.array(pin.updateFramePlacement(self.model, self._data, self._tool_frame_id).homogeneous)

    def tool_position(self, q) -> np.ndarray:
        """Tool-point position in the base frame, shape ``(3,)`` [m]."""
        return self.fk(q)[:3, 3].copy()

    def jacobian(self, q) -> np.ndarray:
        """Tool Jacobian, shape ``(6, n)``: rows 0–2 linear [m/rad], 3–5 angular.

        The velocity is that of the tool-frame origin, expressed in axes aligned
        with the base frame (Pinocchio ``LOCAL_WORLD_ALIGNED``).
        """
        q = self._q(q)
        return np.array(
            pin.computeFrameJacobian(
                self.model, self._data, q, self._tool_frame_id, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
            ),
            dtype=np.float64,
        )

    # ------------------------------------------------------------------- IK
    def ik(self, target, q0=None, *, tol: float = 1e-9, max_iter: int = 300, restarts: int | None = None, rng=0) -> np.ndarray:
        """Inverse kinematics to a tool position ``(3,)`` or pose ``(4, 4)``.

        See :func:`armtrack.robots.ik.ik` for the parameters; returns joint
        positions ``(n,)`` [rad] and raises :class:`~armtrack.errors.IKError`
        when the target is not reached.
        """
        from .ik import ik as _ik

        from .ik import DEFAULT_RESTARTS

        restarts = DEFAULT_RESTARTS if restarts is None else restarts
        return _ik(self, target, q0, tol=tol, max_iter=max_iter, restarts=restarts, rng=rng)


def robot_from_model(
    name: str,
    model: pin.Model,
    tool: pin.SE3,
    source: str,
    payload_mass_kg: float = 0.0,
    *,
    base_frame: str = "base",
    tool_frame: str = "tool",
    acceleration_limit=None,
    jerk_limit=None,
    limits_source: str = "",
    notes: tuple[str, ...] = (),
    limit_origins: dict | None = None,
    urdf: UrdfText | None = None,
) -> Robot:
    """A :class:`Robot` whose limits, joint names and gravity are read from ``model``,
    the payload and tool on its last joint at placement ``tool``; the acceleration and
    jerk limits (which a Pinocchio model does not hold) are given."""
    return Robot(
        name=name,
        base_model=model,
        joint_names=tuple(model.names[1:]),
        position_lower=np.array(model.lowerPositionLimit),
        position_upper=np.array(model.upperPositionLimit),
        velocity_limit=np.array(model.upperVelocityLimit),
        effort_limit=np.array(model.upperEffortLimit),
        source=source,
        payload_mass_kg=payload_mass_kg,
        payload_joint_id=model.njoints - 1,
        payload_point=np.array(tool.translation),
        tool_placement=tool,
        gravity_vector=np.array(model.gravity.linear),
        base_frame=base_frame,
        tool_frame=tool_frame,
        acceleration_limit=acceleration_limit,
        jerk_limit=jerk_limit,
        limits_source=limits_source,
        notes=tuple(notes),
        limit_origins=limit_origins,
        urdf=urdf,
    )
