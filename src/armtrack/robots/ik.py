"""Damped-least-squares inverse kinematics (Levenberg–Marquardt).

Targets are either a tool position (3-vector [m], position-only IK: 3 of n
DoF are constrained, the remaining redundancy is resolved by the minimum-norm
damped least-squares step from the seed, i.e. least joint motion) or a full
tool pose (4×4 homogeneous matrix; 6-D error ``log6(T(q)⁻¹ T_target)``).

Algorithm: Levenberg–Marquardt on ``½‖r(q)‖²`` with the minimum-norm step
``Δq = −Jᵀ (J Jᵀ + λ I)⁻¹ r``; a step is accepted only if it lowers the cost
after projection onto the joint position limits (clipping), in which case λ is
decreased, otherwise λ is increased and the step retried. Once the residual is
small, undamped Gauss–Newton steps (pseudo-inverse, minimum norm) polish the
solution to the requested tolerance.

Global search (random restarts): a local solve can stall on a joint limit or in a
local minimum although the target is reachable. When the attempt from ``q0`` fails,
:func:`ik` restarts from seeded random configurations drawn uniformly within the joint
limits, collects up to :data:`SOLUTIONS_WANTED` solutions within the ``restarts``
budget and returns the one nearest ``q0`` (joint-space Euclidean distance), so that a
caller stepping along a path (the rectangle, ``plan --cartesian``) stays on its branch
whenever one is found. Written here rather than taken from a library because it only
wraps the local solver above; the idea is the one of TRAC-IK's KDL-RR (random restarts
when the Newton iteration stalls; Beeson & Ames, Humanoids 2015).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import math

import numpy as np
import pinocchio as pin

from armtrack.errors import IKError, InputError

from armtrack._validate import as_array, as_scalar

from .continuous import nearest_equivalent

if TYPE_CHECKING:  # pragma: no cover
    from .model import Robot

__all__ = ["ik", "default_seed", "reach", "DEFAULT_RESTARTS"]

_LAMBDA0 = 1e-2
_LAMBDA_MIN = 1e-12
_LAMBDA_MAX = 1e8
_POLISH_BELOW = 1e-5
#: Restart attempts of :func:`ik` by default (after the attempt from ``q0``).
DEFAULT_RESTARTS = 30
#: Once the attempt from ``q0`` failed, restarts stop after this many solutions.
SOLUTIONS_WANTED = 3


def _parse_target(target):
    a = as_array(target, "target", ndim=None)
    if a.shape == (3,):
        return a, None
    if a.shape == (4, 4):
        R = a[:3, :3]
        if not np.allclose(a[3], [0.0, 0.0, 0.0, 1.0], atol=1e-9):
            raise InputError(f"target: last row of a 4x4 pose must be [0, 0, 0, 1], got {a[3].tolist()}")
        err = np.abs(R.T @ R - np.eye(3)).max()
        if err > 1e-6 or np.linalg.det(R) <= 0.0:
            raise InputError(
                f"target: rotation block is not a proper rotation (|RᵀR − I|max = {err:.3g}, det = {np.linalg.det(R):.6g})"
            )
        # re-orthonormalise so that log3 is well defined to machine precision
        U, _, Vt = np.linalg.svd(R)
        return a, pin.SE3(U @ Vt, a[:3, 3].copy())
    raise InputError(f"target: must have shape (3,) (position) or (4, 4) (pose), got shape {a.shape}")


def _sci(x: float) -> str:
    """``3.6e-4`` style: two significant digits, no padded exponent."""
    if x == 0.0 or not np.isfinite(x):
        return f"{x:g}"
    mant, exp = f"{x:.1e}".split("e")
    return f"{mant}e{int(exp)}" if not -3 <= int(exp) <= 2 else f"{x:.2g}"


def reach(robot: "Robot") -> tuple[np.ndarray, float]:
    """A ball the tool point never leaves: ``(centre, radius)`` [m], in the base frame.

    The centre is the first joint's origin, which no joint moves; the radius is the sum of
    the distances from each joint's origin to the next one's and from the last to the tool
    point: a chain of rigid links turning about their joints stretches no further. A
    target outside it is unreachable in any configuration. The radius is ``inf`` when a
    joint of the chain slides (prismatic).
    """
    model = robot.model
    frame = model.frames[robot._tool_frame_id]
    chain = []
    j = frame.parentJoint
    while j > 0:
        chain.append(j)
        j = model.parents[j]
    chain.reverse()
    if not chain:
        return np.zeros(3), 0.0
    revolute = ("JointModelRX", "JointModelRY", "JointModelRZ", "JointModelRevoluteUnaligned",
                "JointModelRUBX", "JointModelRUBY", "JointModelRUBZ", "JointModelRevoluteUnboundedUnaligned")
    centre = np.array(model.jointPlacements[chain[0]].translation)
    if not all(model.joints[k].shortname() in revolute for k in chain):
        return centre, math.inf
    radius = sum(float(np.linalg.norm(model.jointPlacements[k].translation)) for k in chain[1:])
    radius += float(np.linalg.norm(frame.placement.translation))
    return centre, radius


def default_seed(robot: "Robot") -> np.ndarray:
    """Default IK seed [rad or m]: 0 per joint, or the middle of its range where the
    range excludes 0 (the Panda's joint 4, [−3.07, −0.07] rad)."""
    lo = np.asarray(robot.position_lower, dtype=float)
    hi = np.asarray(robot.position_upper, dtype=float)
    inside = (lo <= 0.0) & (hi >= 0.0)  # a continuous joint's (-inf, inf) holds 0: no inf - inf
    return np.where(inside, 0.0, 0.5 * (np.where(inside, 0.0, lo) + np.where(inside, 0.0, hi)))


def _fmt_target(p, pose) -> str:
    pos = p[:3, 3] if pose is not None else p
    s = "(" + ", ".join(f"{v:.6g}" for v in pos) + ") m"
    return ("pose at " + s) if pose is not None else s


def ik(
    robot: "Robot",
    target,
    q0=None,
    *,
    tol: float = 1e-9,
    max_iter: int = 300,
    restarts: int = DEFAULT_RESTARTS,
    rng: "np.random.Generator | int | None" = 0,
) -> np.ndarray:
    """Solve inverse kinematics for the tool frame.

    Parameters
    ----------
    robot : Robot
        The robot.
    target : array_like, shape (3,) or (4, 4)
        Tool position [m] in the base frame (position-only IK) or tool pose
        (homogeneous matrix, metres) in the base frame.
    q0 : array_like, shape (n,), optional
        Seed [rad]; default :func:`default_seed` (0, or mid-range for a joint whose
        range excludes 0). The first attempt is the least joint motion from it.
    tol : float
        Convergence tolerance: position error [m] and, for poses, rotation
        error angle [rad] must both be ``<= tol``.
    max_iter : int
        Maximum number of Levenberg–Marquardt iterations (each may include
        several damping retries).
    restarts : int
        If the solve from ``q0`` fails, retry from up to this many random seeds drawn
        uniformly within the position limits (±π where a limit is infinite), stopping
        once :data:`SOLUTIONS_WANTED` solutions are found; the solution nearest ``q0``
        is returned. Default :data:`DEFAULT_RESTARTS`; 0 keeps the local solve only.
    rng : numpy.random.Generator or int or None
        Generator or seed for the restart seeds (default seed 0, deterministic).

    Returns
    -------
    numpy.ndarray, shape (n,)
        Joint positions [rad] within the position limits; a continuous joint's angle is the
        equivalent (±2πk) nearest its seed ``q0``, as planning unwraps waypoints.

    Raises
    ------
    IKError
        If the target is not reached; names the target and the residual norm.
    InputError
        For malformed inputs.
    """
    p_target, pose = _parse_target(target)
    tol = as_scalar(tol, "tol", minimum=0.0)
    if tol <= 0.0:
        raise InputError(f"tol: must be > 0, got {tol!r}")
    if isinstance(max_iter, bool) or not isinstance(max_iter, (int, np.integer)) or max_iter < 1:
        raise InputError(f"max_iter: must be an integer >= 1, got {max_iter!r}")
    if isinstance(restarts, bool) or not isinstance(restarts, (int, np.integer)) or restarts < 0:
        raise InputError(f"restarts: must be an integer >= 0, got {restarts!r}")
    n = robot.dof
    lo = np.asarray(robot.position_lower)
    hi = np.asarray(robot.position_upper)
    if q0 is None:
        q = default_seed(robot)
    else:
        q = np.clip(as_array(q0, "q0", (n,), joint_axis=0), lo, hi)
    seed = q.copy()
    wrap = robot.continuous

    solver = _Solver(robot, p_target, pose, tol, max_iter, lo, hi)
    best = solver.solve_from(q)
    if not solver.done(best[2]) and restarts:
        best = _restart(solver, best, restarts, rng, wrap)
    q, cost, errs, it = best
    if not solver.done(errs):
        orient = f" (orientation {np.degrees(errs[1]):.2g}°)" if pose is not None else ""
        raise IKError(
            f"target: {_fmt_target(p_target, pose)} unreachable by robot {robot.name!r}: the closest point found "
            f"is {_sci(errs[0])} m away{orient}, after {1 + restarts} starts (tolerance {tol:g})"
        )
    return nearest_equivalent(q, seed, wrap)  # a continuous joint on the branch nearest the seed


class _Solver:
    """Levenberg–Marquardt on the tool frame's error (position, or the pose's log6), with
    joints pinned at a limit left out of each step; one solve per seed (:meth:`solve_from`)."""

    def __init__(self, robot, p_target, pose, tol: float, max_iter: int, lo, hi):
        self.model, self.data, self.fid = robot.model, robot._data, robot._tool_frame_id
        self.p_target, self.pose, self.tol, self.max_iter, self.lo, self.hi = p_target, pose, tol, max_iter, lo, hi
        self.n = robot.dof

    def residual(self, qv):
        model, data, pose = self.model, self.data, self.pose
        pin.forwardKinematics(model, data, qv)
        T = pin.updateFramePlacement(model, data, self.fid)
        if pose is None:
            r = T.translation - self.p_target
            return r, T, (float(np.linalg.norm(r)), 0.0)
        iMd = T.actInv(pose)
        r = pin.log6(iMd).vector
        pos_err = float(np.linalg.norm(T.translation - pose.translation))
        rot_err = float(np.linalg.norm(pin.log3(T.rotation.T @ pose.rotation)))
        return r, iMd, (pos_err, rot_err)

    def jac(self, qv, aux):
        if self.pose is None:
            J = pin.computeFrameJacobian(self.model, self.data, qv, self.fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
            return J[:3]
        J = pin.computeFrameJacobian(self.model, self.data, qv, self.fid, pin.ReferenceFrame.LOCAL)
        return -pin.Jlog6(aux.inverse()) @ J

    def done(self, errs) -> bool:
        return errs[0] <= self.tol and errs[1] <= self.tol

    def dls(self, J, r, lam, qv):
        """Minimum-norm damped step, with joints pinned at a limit (and pushed
        outward) removed from the Jacobian (active-set projection)."""
        n, lo, hi = self.n, self.lo, self.hi
        free = np.ones(n, dtype=bool)
        for _ in range(n):
            Jf = J[:, free]
            A = Jf @ Jf.T + lam * np.eye(J.shape[0])
            try:
                step = -Jf.T @ np.linalg.solve(A, r)
            except np.linalg.LinAlgError:
                step = -np.linalg.pinv(Jf, rcond=1e-12) @ r
            dq = np.zeros(n)
            dq[free] = step
            blocked = free & (((qv <= lo) & (dq < 0.0)) | ((qv >= hi) & (dq > 0.0)))
            if not blocked.any():
                return dq
            free &= ~blocked
            if not free.any():
                return np.zeros(n)
        return dq

    def solve_from(self, qstart):
        """``(q, cost, (position error, rotation error), iterations)`` from ``qstart``."""
        lo, hi, residual, dls = self.lo, self.hi, self.residual, self.dls
        q = qstart.copy()
        r, aux, errs = residual(q)
        cost = float(r @ r)
        lam = _LAMBDA0
        it = 0
        while not self.done(errs) and it < self.max_iter:
            it += 1
            J = self.jac(q, aux)
            accepted = False
            # undamped Gauss–Newton (minimum-norm) steps once close to the solution
            if np.sqrt(cost) < _POLISH_BELOW:
                q_try = np.clip(q + dls(J, r, 0.0, q), lo, hi)
                r_t, aux_t, errs_t = residual(q_try)
                c_t = float(r_t @ r_t)
                if c_t < cost:
                    q, r, aux, errs, cost, accepted = q_try, r_t, aux_t, errs_t, c_t, True
            while not accepted:
                q_try = np.clip(q + dls(J, r, lam, q), lo, hi)
                r_t, aux_t, errs_t = residual(q_try)
                c_t = float(r_t @ r_t)
                if c_t < cost:
                    q, r, aux, errs, cost, accepted = q_try, r_t, aux_t, errs_t, c_t, True
                    lam = max(lam * 0.3, _LAMBDA_MIN)
                else:
                    lam *= 10.0
                    if lam > _LAMBDA_MAX:
                        break
            if not accepted:
                break  # stalled: no damping gives a decrease
        return q, cost, errs, it


def _restart(solver: _Solver, best, restarts: int, rng, wrap):
    """Solve again from up to ``restarts`` random seeds within the limits, stopping at
    :data:`SOLUTIONS_WANTED` solutions: the one nearest the first attempt's end, else the
    closest miss."""
    lo, hi = solver.lo, solver.hi
    gen = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
    lo_s = np.where(np.isfinite(lo), lo, -np.pi)
    hi_s = np.where(np.isfinite(hi), hi, np.pi)
    q_ref = best[0].copy()
    found = []
    for _ in range(restarts):
        res = solver.solve_from(gen.uniform(lo_s, hi_s))
        if solver.done(res[2]):
            found.append(res)
            if len(found) >= SOLUTIONS_WANTED:
                break
        elif res[1] < best[1]:
            best = res
    if found:  # continuous joints compared on their nearest branch
        best = min(found, key=lambda r: float(np.linalg.norm(nearest_equivalent(r[0], q_ref, wrap) - q_ref)))
    return best
