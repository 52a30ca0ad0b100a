"""Numba-compiled rigid-body dynamics for serial chains of revolute and prismatic joints.

Why this exists
---------------
The closed-loop simulator runs tens of thousands of 1 kHz control steps, each
needing several forward-dynamics evaluations (RK4) plus M, C, g for the
controller and for logging.  A Python -> Pinocchio call's overhead alone
blows the time budget, so the whole loop is an ``@njit``
function and needs dynamics it can call without leaving machine code.  This
module provides them.  **Pinocchio stays the source of truth**: a
:class:`Chain` is extracted once from a ``pin.Model`` and every kernel is
tested against Pinocchio (``crba``, ``computeGeneralizedGravity``, ``rnea``,
``computeCoriolisMatrix``, ``aba``) to ~1e-10 relative
(``tests/robots/test_kernels.py``).

Conventions
-----------
* Model: ``n`` 1-DoF joints in a serial chain (joint ``k`` -> dof ``k-1``,
  parent ``k-1``), each revolute (``JointModelRX/RY/RZ``,
  ``JointModelRevoluteUnaligned``) or prismatic (``JointModelPX/PY/PZ``,
  ``JointModelPrismaticUnaligned``), about/along any unit axis of its joint frame.
  Motion subspace in the world frame at the world origin: revolute
  ``S = (p x a, a)`` (axis ``a`` through the joint origin ``p``), prismatic
  ``S = (a, 0)``.
* Spatial vectors follow Pinocchio: motion = (linear, angular), force =
  (linear, angular).  Internally every quantity is expressed in the world frame
  at the world origin (Featherstone's "fixed-frame" formulation, the same
  frame Pinocchio uses in ``computeCoriolisMatrix``), so composite inertias are
  plain sums and the backward passes need no frame transforms.
* Payload: a point mass at ``chain.payload_point`` (expressed in the frame of
  dof ``chain.payload_idx``).  Its mass is a **runtime** argument of every
  kernel (``payload_mass``), so changing the payload rebuilds nothing.
* ``C`` is the Christoffel-consistent Coriolis matrix, identical to
  ``pin.computeCoriolisMatrix`` (Echeandia & Wensing factorisation, with
  ``C dq = rnea(q, dq, 0) - g`` and ``dM/dt - 2C`` skew-symmetric).
* ``forward_dynamics`` = CRBA mass matrix + RNEA bias (ddq = 0) from one shared
  kinematics pass, then an in-place Cholesky solve.

Calling convention
------------------
Every kernel takes the chain as its **first argument, the Chain NamedTuple
itself** (numba types it as a heterogeneous named tuple; attribute access is
free), writes into preallocated outputs and takes a preallocated workspace
``work`` (``make_workspace(chain)``, shape ``(n, WORK_BASE + n)``) as its last
argument.  Nothing is allocated per call.  From another ``@njit`` function::

    @njit(cache=True)
    def step(chain, q, dq, tau, m_payload, ddq, work):
        forward_dynamics(chain, q, dq, tau, m_payload, ddq, work)

    chain = chain_from_model(model, payload_joint_id, point)
    step(chain, q, dq, tau, 2.5, np.empty(chain.n), make_workspace(chain))

Kernels (all ``@njit(cache=True, fastmath=False)``)::

    mass_matrix(chain, q, payload_mass, M_out, work)
    gravity(chain, q, payload_mass, g_out, work)
    rnea(chain, q, dq, ddq, payload_mass, tau_out, work)
    coriolis_matrix(chain, q, dq, payload_mass, C_out, work)
    forward_dynamics(chain, q, dq, tau, payload_mass, ddq_out, work)
    dynamics_terms(chain, q, dq, payload_mass, M_out, C_out, g_out, work)  # M, C, g in one pass
    dynamics_terms_payload(chain, q, dq, payload_mass, M, C, g, Mp, Cp, gp, work)  # + ∂/∂m_payload

Notes for callers: arrays must be float64, C-contiguous, of length ``n``
(outputs ``(n,)`` / ``(n, n)``); kernels do **no** shape or bounds checks.
Inside ``@njit`` code use ``chain.mass.shape[0]`` for ``n`` (the ``Chain.n``
property is Python-only).  A workspace is scratch shared by all kernels:
give each concurrently running caller its own.  Two chains (e.g. nominal and
true plant) have the same numba type, so one compiled loop serves both.
Outputs of a kernel are fully overwritten; ``work`` contents are meaningless
between calls.

Their cost is measured by ``benchmarks/bench_kernels.py``. Calling a kernel from Python
costs more in dispatch than the kernel itself, so only call them from compiled code in
hot loops.

:class:`ChainDynamics` is an allocating Python convenience wrapper (tests,
notebooks); do not use it inside hot loops.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from armtrack import _jit  # noqa: F401  (a writable numba cache folder, before any @njit)
from armtrack.robots._chain import Chain, ChainDynamics, chain_from_model  # noqa: F401  (re-exported)

__all__ = [
    "Chain",
    "ChainDynamics",
    "WORK_BASE",
    "chain_from_model",
    "coriolis_matrix",
    "dynamics_terms",
    "dynamics_terms_payload",
    "forward_dynamics",
    "gravity",
    "make_workspace",
    "mass_matrix",
    "rnea",
]


# Options of every non-inlined kernel below. ``_nrt=False`` compiles them without numba's
# reference counting: they allocate nothing and only read and write arrays their caller
# owns, and the atomic reference-count updates of every array argument (the Chain alone
# holds a dozen) were most of the cost of a small chain's call (benchmarks/bench_kernels.py).
# ``error_model="numpy"``: a division by zero gives inf or nan, as IEEE 754 says, instead of
# a branch before every division that raises ZeroDivisionError; a singular mass matrix then
# shows as a non-finite state, which the loop reports as a diverged run (and the loop runs faster).
_KERNEL = dict(cache=True, fastmath=False, _nrt=False, error_model="numpy")
# Internal kernels and helpers, called only from compiled code: no Python or C wrapper is
# generated for them (numba builds both for every function by default; for arguments
# like the Chain tuple they are a good part of the compile time). The small helpers are
# ordinary calls, not numba-inlined: numba's IR inlining re-types a copy of the helper at
# every call site, which makes compiling the kernels much slower, while LLVM
# inlines the calls anyway when it optimises the linked module (no runtime cost).
INTERNAL_KERNEL = dict(_KERNEL, no_cpython_wrapper=True, no_cfunc_wrapper=True)


# --------------------------------------------------------------------------
# Workspace layout: one row per link, columns below (all world frame). The offsets are
# numpy int64 scalars, not Python ints: numba types a global Python int as a literal, and
# a helper called with ten different literal offsets compiles ten times.
_R = np.int64(0)  # 9: world rotation of joint frame (row-major)
_P = np.int64(9)  # 3: world position of joint origin
_SU = np.int64(12)  # 3: motion subspace S, linear part (at world origin)
_SW = np.int64(15)  # 3: S angular part (= world axis)
_MS = np.int64(18)  # 1: link mass (+ payload)
_H = np.int64(19)  # 3: first moment m*c (world)
_IO = np.int64(22)  # 9: rotational inertia about the world origin
_VU = np.int64(31)  # 3: spatial velocity, linear
_VW = np.int64(34)  # 3: spatial velocity, angular
_DSU = np.int64(37)  # 3: dS/dt = v x S, linear
_DSW = np.int64(40)  # 3: dS/dt angular
_FL = np.int64(43)  # 3: force (accumulated), linear
_FA = np.int64(46)  # 3: force angular
_CM = np.int64(49)  # 1: composite mass
_CH = np.int64(50)  # 3: composite first moment
_CI = np.int64(53)  # 9: composite rotational inertia about origin
_BL = np.int64(62)  # 3: composite B, lin-ang block is -[BL]x
_BA = np.int64(65)  # 9: composite B, ang-ang block
_DFU = np.int64(74)  # 3: dF/dv column, linear
_DFW = np.int64(77)  # 3: dF/dv column, angular
_TMP = np.int64(80)  # 9: scratch
WORK_BASE = np.int64(89)  # then n columns: Cholesky factor / mass matrix scratch


def make_workspace(chain: Chain) -> np.ndarray:
    """Allocate the kernel workspace for ``chain`` (shape ``(n, WORK_BASE + n)``)."""
    n = chain.mass.shape[0]
    return np.zeros((n, WORK_BASE + n))


@njit(**INTERNAL_KERNEL)
def _vec3(w, o):
    """The 3-vector stored in ``w[o:o+3]``, as a tuple."""
    return w[o + 0], w[o + 1], w[o + 2]


@njit(**INTERNAL_KERNEL)
def _set3(w, o, x, y, z):
    """Store the 3-vector (x, y, z) into ``w[o:o+3]``."""
    w[o + 0] = x
    w[o + 1] = y
    w[o + 2] = z


@njit(**INTERNAL_KERNEL)
def _cross(ax, ay, az, bx, by, bz):
    """Cross product a x b of two 3-vectors."""
    return ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx


@njit(**INTERNAL_KERNEL)
def _mat3_vec(w, o, x, y, z):
    """Matrix-vector product A x for the 3x3 matrix A stored row-major in ``w[o:o+9]``."""
    return (
        w[o + 0] * x + w[o + 1] * y + w[o + 2] * z,
        w[o + 3] * x + w[o + 4] * y + w[o + 5] * z,
        w[o + 6] * x + w[o + 7] * y + w[o + 8] * z,
    )


@njit(**INTERNAL_KERNEL)
def _inertia_times(m, hx, hy, hz, w, o, ux, uy, uz, vx, vy, vz):
    """Spatial inertia times motion: I (u, v) = (m u - h x v, I_O v + h x u), h = m c, I_O in ``w[o:o+9]``."""
    c1, c2, c3 = _cross(hx, hy, hz, vx, vy, vz)
    d1, d2, d3 = _cross(hx, hy, hz, ux, uy, uz)
    a1, a2, a3 = _mat3_vec(w, o, vx, vy, vz)
    return m * ux - c1, m * uy - c2, m * uz - c3, a1 + d1, a2 + d2, a3 + d3


@njit(**INTERNAL_KERNEL)
def _motion_dot_force(w, ou, ow, fl0, fl1, fl2, fa0, fa1, fa2):
    """Power pairing s . f of the motion s = (w[ou:ou+3], w[ow:ow+3]) with the force f = (fl, fa)."""
    return (
        w[ou + 0] * fl0
        + w[ou + 1] * fl1
        + w[ou + 2] * fl2
        + w[ow + 0] * fa0
        + w[ow + 1] * fa1
        + w[ow + 2] * fa2
    )


@njit(**INTERNAL_KERNEL)
def _place_point(w, px, py, pz, x, y, z):
    """Rigid placement p + R r of the joint-frame point r, with R row-major in ``w[_R:_R+9]``."""
    return (
        px + w[_R + 0] * x + w[_R + 1] * y + w[_R + 2] * z,
        py + w[_R + 3] * x + w[_R + 4] * y + w[_R + 5] * z,
        pz + w[_R + 6] * x + w[_R + 7] * y + w[_R + 8] * z,
    )


@njit(**INTERNAL_KERNEL)
def _add_point_inertia(w, m, x, y, z):
    """Parallel axis: add m (|r|^2 E - r r^T) to the upper triangle of I_O in ``w[_IO:_IO+9]``."""
    rr = x * x + y * y + z * z
    w[_IO + 0] += m * (rr - x * x)
    w[_IO + 1] -= m * x * y
    w[_IO + 2] -= m * x * z
    w[_IO + 4] += m * (rr - y * y)
    w[_IO + 5] -= m * y * z
    w[_IO + 8] += m * (rr - z * z)


@njit(**INTERNAL_KERNEL)
def _kinematics(ch, q, dq, payload_mass, work, need_rot, need_vel):
    """Forward pass: world placements, S, link inertias (+payload) and (optionally) v, dS/dt."""
    n = ch.mass.shape[0]
    for i in range(n):
        w = work[i]
        _placement(ch, i, work)
        px, py, pz, sx, sy, sz, ox, oy, oz = _joint_motion(ch, i, q[i], w)
        _link_inertia(ch, i, w, px, py, pz, payload_mass, need_rot)
        if need_vel:
            _link_velocity(i, work, dq[i], sx, sy, sz, ox, oy, oz)


@njit(**INTERNAL_KERNEL)
def _placement(ch, i, work):
    """Joint ``i``'s placement in the world before its motion: ``Rp = Rprev @ Rj`` (into
    TMP), ``pw = pprev + Rprev @ pj`` (into P)."""
    w = work[i]
    R = ch.R
    pj = ch.p
    if i == 0:
        for a in range(3):
            w[_P + a] = pj[i, a]
            for b in range(3):
                w[_TMP + 3 * a + b] = R[i, a, b]
    else:
        wp = work[i - 1]
        x, y, z = _place_point(wp, wp[_P + 0], wp[_P + 1], wp[_P + 2], pj[i, 0], pj[i, 1], pj[i, 2])
        _set3(w, _P, x, y, z)
        for a in range(3):
            for b in range(3):
                s = 0.0
                for k in range(3):
                    s += wp[_R + 3 * a + k] * R[i, k, b]
                w[_TMP + 3 * a + b] = s


@njit(**INTERNAL_KERNEL)
def _joint_motion(ch, i, qi, w):
    """Joint ``i`` moved to ``qi``: its world rotation R, origin P and motion subspace S
    (SU, SW); returns the origin, S's linear and angular parts."""
    ax = ch.axis
    ux = ax[i, 0]
    uy = ax[i, 1]
    uz = ax[i, 2]
    # world axis (independent of q_i)
    ox, oy, oz = _mat3_vec(w, _TMP, ux, uy, uz)
    if ch.prismatic[i]:
        # Prismatic: S = (world axis, 0); the frame keeps the placement rotation and
        # its origin slides by q_i along the axis.
        for k in range(9):
            w[_R + k] = w[_TMP + k]
        px = w[_P + 0] + qi * ox
        py = w[_P + 1] + qi * oy
        pz = w[_P + 2] + qi * oz
        _set3(w, _P, px, py, pz)
        sx, sy, sz = ox, oy, oz
        ox, oy, oz = 0.0, 0.0, 0.0
        _set3(w, _SU, sx, sy, sz)
        _set3(w, _SW, ox, oy, oz)
    else:
        # Revolute: S = (p x axis, axis) for the axis through the joint origin p.
        px, py, pz = _vec3(w, _P)
        _set3(w, _SW, ox, oy, oz)
        sx, sy, sz = _cross(px, py, pz, ox, oy, oz)
        _set3(w, _SU, sx, sy, sz)
        # Rodrigues rotation about the local axis, then R_w = Rp @ Rq
        c = np.cos(qi)
        sn = np.sin(qi)
        t = 1.0 - c
        q00 = c + t * ux * ux
        q01 = t * ux * uy - sn * uz
        q02 = t * ux * uz + sn * uy
        q10 = t * uy * ux + sn * uz
        q11 = c + t * uy * uy
        q12 = t * uy * uz - sn * ux
        q20 = t * uz * ux - sn * uy
        q21 = t * uz * uy + sn * ux
        q22 = c + t * uz * uz
        for a in range(3):
            r0 = w[_TMP + 3 * a + 0]
            r1 = w[_TMP + 3 * a + 1]
            r2 = w[_TMP + 3 * a + 2]
            w[_R + 3 * a + 0] = r0 * q00 + r1 * q10 + r2 * q20
            w[_R + 3 * a + 1] = r0 * q01 + r1 * q11 + r2 * q21
            w[_R + 3 * a + 2] = r0 * q02 + r1 * q12 + r2 * q22
    return px, py, pz, sx, sy, sz, ox, oy, oz


@njit(**INTERNAL_KERNEL)
def _link_inertia(ch, i, w, px, py, pz, payload_mass, need_rot):
    """Link ``i``'s mass MS, first moment H and (``need_rot``) rotational inertia IO about
    the world origin, the payload added on its link."""
    m = ch.mass[i]
    cx, cy, cz = _place_point(w, px, py, pz, ch.com[i, 0], ch.com[i, 1], ch.com[i, 2])
    hx = m * cx
    hy = m * cy
    hz = m * cz
    if need_rot:
        # T = Rw @ Ic  (into TMP), IO = T @ Rw^T + m (|c|^2 E - c c^T)
        for a in range(3):
            for b in range(3):
                s = 0.0
                for k in range(3):
                    s += w[_R + 3 * a + k] * ch.inertia[i, k, b]
                w[_TMP + 3 * a + b] = s
        for a in range(3):
            for b in range(a, 3):
                s = 0.0
                for k in range(3):
                    s += w[_TMP + 3 * a + k] * w[_R + 3 * b + k]
                w[_IO + 3 * a + b] = s
        _add_point_inertia(w, m, cx, cy, cz)
    if i == ch.payload_idx:
        mp = payload_mass
        pp = ch.payload_point
        rx, ry, rz = _place_point(w, px, py, pz, pp[0], pp[1], pp[2])
        m += mp
        hx += mp * rx
        hy += mp * ry
        hz += mp * rz
        if need_rot:
            _add_point_inertia(w, mp, rx, ry, rz)
    if need_rot:
        w[_IO + 3] = w[_IO + 1]
        w[_IO + 6] = w[_IO + 2]
        w[_IO + 7] = w[_IO + 5]
    w[_MS] = m
    _set3(w, _H, hx, hy, hz)


@njit(**INTERNAL_KERNEL)
def _link_velocity(i, work, d, sx, sy, sz, ox, oy, oz):
    """Link ``i``'s spatial velocity v (VU, VW) and dS/dt = v x S (DSU, DSW), at joint rate ``d``."""
    w = work[i]
    if i == 0:
        vux = sx * d
        vuy = sy * d
        vuz = sz * d
        vwx = ox * d
        vwy = oy * d
        vwz = oz * d
    else:
        wp = work[i - 1]
        vux = wp[_VU + 0] + sx * d
        vuy = wp[_VU + 1] + sy * d
        vuz = wp[_VU + 2] + sz * d
        vwx = wp[_VW + 0] + ox * d
        vwy = wp[_VW + 1] + oy * d
        vwz = wp[_VW + 2] + oz * d
    _set3(w, _VU, vux, vuy, vuz)
    _set3(w, _VW, vwx, vwy, vwz)
    # dS/dt = v x S = (vw x su + vu x sw, vw x sw)
    a1, a2, a3 = _cross(vwx, vwy, vwz, sx, sy, sz)
    b1, b2, b3 = _cross(vux, vuy, vuz, ox, oy, oz)
    _set3(w, _DSU, a1 + b1, a2 + b2, a3 + b3)
    e1, e2, e3 = _cross(vwx, vwy, vwz, ox, oy, oz)
    _set3(w, _DSW, e1, e2, e3)


@njit(**INTERNAL_KERNEL)
def _crba(work, M_out):
    """Composite inertias (backward sums) and the mass matrix (needs _kinematics(need_rot))."""
    n = work.shape[0]
    for i in range(n - 1, -1, -1):
        w = work[i]
        if i == n - 1:
            w[_CM] = w[_MS]
            for k in range(3):
                w[_CH + k] = w[_H + k]
            for k in range(9):
                w[_CI + k] = w[_IO + k]
        else:
            wn = work[i + 1]
            w[_CM] = w[_MS] + wn[_CM]
            for k in range(3):
                w[_CH + k] = w[_H + k] + wn[_CH + k]
            for k in range(9):
                w[_CI + k] = w[_IO + k] + wn[_CI + k]
        # F = Ic S
        m = w[_CM]
        hx, hy, hz = _vec3(w, _CH)
        sux, suy, suz = _vec3(w, _SU)
        swx, swy, swz = _vec3(w, _SW)
        fl0, fl1, fl2, fa0, fa1, fa2 = _inertia_times(m, hx, hy, hz, w, _CI, sux, suy, suz, swx, swy, swz)
        for j in range(i + 1):
            v = _motion_dot_force(work[j], _SU, _SW, fl0, fl1, fl2, fa0, fa1, fa2)
            M_out[i, j] = v
            M_out[j, i] = v


@njit(**INTERNAL_KERNEL)
def _rnea_pass(ch, dq, ddq, use_ddq, work, tau_out):
    """RNEA on top of _kinematics(need_rot, need_vel); ddq ignored if not use_ddq."""
    n = work.shape[0]
    g = ch.gravity
    # forward: a_i = a_{i-1} + S ddq + dS dq ; a_0 = (-g, 0); f_i = I a + v x* (I v)
    aux = -g[0]
    auy = -g[1]
    auz = -g[2]
    awx = 0.0
    awy = 0.0
    awz = 0.0
    for i in range(n):
        w = work[i]
        d = 0.0
        if use_ddq:
            d = ddq[i]
        e = dq[i]  # dS/dt stored per unit dq: a += S ddq + (v x S) dq
        aux += w[_SU + 0] * d + w[_DSU + 0] * e
        auy += w[_SU + 1] * d + w[_DSU + 1] * e
        auz += w[_SU + 2] * d + w[_DSU + 2] * e
        awx += w[_SW + 0] * d + w[_DSW + 0] * e
        awy += w[_SW + 1] * d + w[_DSW + 1] * e
        awz += w[_SW + 2] * d + w[_DSW + 2] * e
        m = w[_MS]
        hx, hy, hz = _vec3(w, _H)
        # I a
        fl0, fl1, fl2, fa0, fa1, fa2 = _inertia_times(m, hx, hy, hz, w, _IO, aux, auy, auz, awx, awy, awz)
        # I v
        vux, vuy, vuz = _vec3(w, _VU)
        vwx, vwy, vwz = _vec3(w, _VW)
        pl0, pl1, pl2, pa0, pa1, pa2 = _inertia_times(m, hx, hy, hz, w, _IO, vux, vuy, vuz, vwx, vwy, vwz)
        # v x* p = (vw x pl, vu x pl + vw x pa)
        e1, e2, e3 = _cross(vwx, vwy, vwz, pl0, pl1, pl2)
        _set3(w, _FL, fl0 + e1, fl1 + e2, fl2 + e3)
        e1, e2, e3 = _cross(vux, vuy, vuz, pl0, pl1, pl2)
        k1, k2, k3 = _cross(vwx, vwy, vwz, pa0, pa1, pa2)
        _set3(w, _FA, fa0 + e1 + k1, fa1 + e2 + k2, fa2 + e3 + k3)
    # backward
    for i in range(n - 1, -1, -1):
        w = work[i]
        if i < n - 1:
            wn = work[i + 1]
            for k in range(3):
                w[_FL + k] += wn[_FL + k]
                w[_FA + k] += wn[_FA + k]
        tau_out[i] = _motion_dot_force(
            w, _SU, _SW, w[_FL + 0], w[_FL + 1], w[_FL + 2], w[_FA + 0], w[_FA + 1], w[_FA + 2]
        )


@njit(**INTERNAL_KERNEL)
def _gravity_pass(ch, work, g_out):
    """g_i = S_i . (Ic_i a0), a0 = (-gravity, 0); needs only composite mass and first moment."""
    n = work.shape[0]
    gx = ch.gravity[0]
    gy = ch.gravity[1]
    gz = ch.gravity[2]
    m = 0.0
    hx = 0.0
    hy = 0.0
    hz = 0.0
    for i in range(n - 1, -1, -1):
        w = work[i]
        m += w[_MS]
        hx += w[_H + 0]
        hy += w[_H + 1]
        hz += w[_H + 2]
        c1, c2, c3 = _cross(hx, hy, hz, gx, gy, gz)
        g_out[i] = -(
            m * (w[_SU + 0] * gx + w[_SU + 1] * gy + w[_SU + 2] * gz)
            + w[_SW + 0] * c1
            + w[_SW + 1] * c2
            + w[_SW + 2] * c3
        )


@njit(**INTERNAL_KERNEL)
def _coriolis_pass(work, C_out):
    """Pinocchio's computeCoriolisMatrix (Echeandia & Wensing) for a serial chain.

    Needs _kinematics(need_rot, need_vel) and _crba (composite inertias).
    Per link B_k = [[0, -[p_l]x], [0, B_aa]] with p = I_k v_k and
    B_aa = 1/2 (W I_O - I_O W - (h u^T + u h^T) + 2 (u.h) E - [p_a]x),
    u, w = linear/angular velocity, h = first moment (this is Pinocchio's
    ``I.variation(v/2)`` plus ``addForceCrossMatrix(I v / 2)`` written out).
    C[i, j>=i] = S_i . (Ic_j dS_j + Bc_j S_j);  C[i, j<i] = (Ic_i S_i) . dS_j + (S_i^T Bc_i) S_j.
    """
    n = work.shape[0]
    for i in range(n - 1, -1, -1):
        _composite_b(work, i, n)
        _coriolis_row(work, i, n, C_out)


@njit(**INTERNAL_KERNEL)
def _composite_b(work, i, n):
    """Link ``i``'s B_k added to the composite B of the links after it (BL, BA)."""
    w = work[i]
    m = w[_MS]
    hx, hy, hz = _vec3(w, _H)
    ux, uy, uz = _vec3(w, _VU)
    vx, vy, vz = _vec3(w, _VW)
    # p = I v
    pl0, pl1, pl2, pa0, pa1, pa2 = _inertia_times(m, hx, hy, hz, w, _IO, ux, uy, uz, vx, vy, vz)
    # X = W I_O (rows: (w x col_b)), then B_aa = 1/2 (X + X^T - h u^T - u h^T + 2(u.h)E - [pa]x)
    for b in range(3):
        e1, e2, e3 = _cross(vx, vy, vz, w[_IO + b], w[_IO + 3 + b], w[_IO + 6 + b])
        w[_TMP + b] = e1
        w[_TMP + 3 + b] = e2
        w[_TMP + 6 + b] = e3
    uh = ux * hx + uy * hy + uz * hz
    hv0 = hx
    hv1 = hy
    hv2 = hz
    uv0 = ux
    uv1 = uy
    uv2 = uz
    if i == n - 1:
        for k in range(3):
            w[_BL + k] = 0.0
        for k in range(9):
            w[_BA + k] = 0.0
    else:
        wn = work[i + 1]
        for k in range(3):
            w[_BL + k] = wn[_BL + k]
        for k in range(9):
            w[_BA + k] = wn[_BA + k]
    w[_BL + 0] += pl0
    w[_BL + 1] += pl1
    w[_BL + 2] += pl2
    hvec = (hv0, hv1, hv2)
    uvec = (uv0, uv1, uv2)
    for a in range(3):
        for b in range(3):
            val = w[_TMP + 3 * a + b] + w[_TMP + 3 * b + a] - hvec[a] * uvec[b] - uvec[a] * hvec[b]
            if a == b:
                val += 2.0 * uh
            w[_BA + 3 * a + b] += 0.5 * val
    # -[pa]x / 2
    w[_BA + 1] += 0.5 * pa2
    w[_BA + 2] -= 0.5 * pa1
    w[_BA + 3] -= 0.5 * pa2
    w[_BA + 5] += 0.5 * pa0
    w[_BA + 6] += 0.5 * pa1
    w[_BA + 7] -= 0.5 * pa0


@njit(**INTERNAL_KERNEL)
def _coriolis_row(work, i, n, C_out):
    """Row ``i`` of C: columns j >= i from dF/dv_i = Ic_i dS_i + Bc_i S_i, j < i from
    (Ic_i S_i) . dS_j + (S_i^T Bc_i) S_j."""
    w = work[i]
    # dFdv_i = Ic_i dS_i + Bc_i S_i
    cm = w[_CM]
    chx, chy, chz = _vec3(w, _CH)
    dux, duy, duz = _vec3(w, _DSU)
    dwx, dwy, dwz = _vec3(w, _DSW)
    sux, suy, suz = _vec3(w, _SU)
    swx, swy, swz = _vec3(w, _SW)
    # Ic dS (+ Bc S = (-BL x sw, BA sw) below)
    il0, il1, il2, ia0, ia1, ia2 = _inertia_times(cm, chx, chy, chz, w, _CI, dux, duy, duz, dwx, dwy, dwz)
    d1, d2, d3 = _cross(w[_BL + 0], w[_BL + 1], w[_BL + 2], swx, swy, swz)
    b1, b2, b3 = _mat3_vec(w, _BA, swx, swy, swz)
    _set3(w, _DFU, il0 - d1, il1 - d2, il2 - d3)
    _set3(w, _DFW, ia0 + b1, ia1 + b2, ia2 + b3)
    # row i, columns j >= i
    for j in range(i, n):
        C_out[i, j] = _motion_dot_force(work[j], _DFU, _DFW, sux, suy, suz, swx, swy, swz)
    if i == 0:
        return
    # F = Ic_i S_i
    fl0, fl1, fl2, fa0, fa1, fa2 = _inertia_times(cm, chx, chy, chz, w, _CI, sux, suy, suz, swx, swy, swz)
    # r = S_i^T Bc_i : angular part only = BL x su + BA^T sw
    e1, e2, e3 = _cross(w[_BL + 0], w[_BL + 1], w[_BL + 2], sux, suy, suz)
    r0 = e1 + w[_BA + 0] * swx + w[_BA + 3] * swy + w[_BA + 6] * swz
    r1 = e2 + w[_BA + 1] * swx + w[_BA + 4] * swy + w[_BA + 7] * swz
    r2 = e3 + w[_BA + 2] * swx + w[_BA + 5] * swy + w[_BA + 8] * swz
    for j in range(i):
        wj = work[j]
        C_out[i, j] = (
            fl0 * wj[_DSU + 0]
            + fl1 * wj[_DSU + 1]
            + fl2 * wj[_DSU + 2]
            + fa0 * wj[_DSW + 0]
            + fa1 * wj[_DSW + 1]
            + fa2 * wj[_DSW + 2]
            + r0 * wj[_SW + 0]
            + r1 * wj[_SW + 1]
            + r2 * wj[_SW + 2]
        )


@njit(**INTERNAL_KERNEL)
def cholesky_solve(A, b, x):
    """Solve A x = b for SPD A (n x n), factorising A in place (lower triangle). b and x may alias."""
    n = A.shape[0]
    for j in range(n):
        s = A[j, j]
        for k in range(j):
            s -= A[j, k] * A[j, k]
        d = np.sqrt(s)
        A[j, j] = d
        for i in range(j + 1, n):
            s = A[i, j]
            for k in range(j):
                s -= A[i, k] * A[j, k]
            A[i, j] = s / d
    for i in range(n):
        s = b[i]
        for k in range(i):
            s -= A[i, k] * x[k]
        x[i] = s / A[i, i]
    for i in range(n - 1, -1, -1):
        s = x[i]
        for k in range(i + 1, n):
            s -= A[k, i] * x[k]
        x[i] = s / A[i, i]


# --------------------------------------------------------------------------
# Public kernels
#
# The (n, n) outputs reach _crba, _add_armature and cholesky_solve as 'A'-layout views
# (``M_out[:, :]``): forward_dynamics' matrix scratch is a strided slice of the
# workspace, and one layout keeps each of them at one compiled specialisation.


@njit(**_KERNEL)
def mass_matrix(ch, q, payload_mass, M_out, work):
    """Joint-space inertia matrix M(q) (CRBA, full symmetric) into ``M_out`` (n, n)."""
    _kinematics(ch, q, q, payload_mass, work, True, False)
    _crba(work, M_out[:, :])
    _add_armature(ch, M_out[:, :])


@njit(**INTERNAL_KERNEL)
def _add_armature(ch, M):
    for i in range(ch.armature.shape[0]):
        M[i, i] += ch.armature[i]


@njit(**_KERNEL)
def gravity(ch, q, payload_mass, g_out, work):
    """Generalised gravity g(q) into ``g_out`` (n,)."""
    _kinematics(ch, q, q, payload_mass, work, False, False)
    _gravity_pass(ch, work, g_out)


@njit(**_KERNEL)
def rnea(ch, q, dq, ddq, payload_mass, tau_out, work):
    """Inverse dynamics tau = M ddq + C dq + g (RNEA) into ``tau_out`` (n,)."""
    _kinematics(ch, q, dq, payload_mass, work, True, True)
    _rnea_pass(ch, dq, ddq, True, work, tau_out)
    for i in range(ch.armature.shape[0]):
        tau_out[i] += ch.armature[i] * ddq[i]


@njit(**_KERNEL)
def coriolis_matrix(ch, q, dq, payload_mass, C_out, work):
    """Coriolis matrix C(q, dq) equal to ``pin.computeCoriolisMatrix`` into ``C_out`` (n, n)."""
    n = ch.mass.shape[0]
    _kinematics(ch, q, dq, payload_mass, work, True, True)
    _crba(work, work[:, WORK_BASE : WORK_BASE + n])
    _coriolis_pass(work, C_out)


@njit(**_KERNEL)
def dynamics_terms(ch, q, dq, payload_mass, M_out, C_out, g_out, work):
    """M(q), C(q, dq) and g(q) from one shared kinematics pass."""
    _kinematics(ch, q, dq, payload_mass, work, True, True)
    _crba(work, M_out[:, :])
    _coriolis_pass(work, C_out)
    _gravity_pass(ch, work, g_out)
    _add_armature(ch, M_out[:, :])


@njit(**INTERNAL_KERNEL)
def _payload_pass(ch, work, Mp_out, Cp_out, gp_out):
    """∂M/∂m_p, ∂C/∂m_p, ∂g/∂m_p of the payload point mass (needs _kinematics(need_vel)).

    M, C and g are linear in the inertial parameters, and a point mass at x contributes
    ``m_p Jᵀ J``, ``m_p Jᵀ dJ`` and ``−m_p Jᵀ g`` with J = ∂x/∂q (columns
    ``su_j + sw_j × x`` for the joints up to the payload's link, 0 beyond). ``Jᵀ dJ`` is
    the Christoffel-consistent C of a point mass, because ∂J_j/∂q_k = ∂²x/∂q_j∂q_k is
    symmetric in (j, k); so it is the payload part of Pinocchio's C.
    """
    n = work.shape[0]
    ip = ch.payload_idx
    w = work[ip]
    pp = ch.payload_point
    x, y, z = _place_point(w, w[_P + 0], w[_P + 1], w[_P + 2], pp[0], pp[1], pp[2])
    # velocity of the payload point
    c1, c2, c3 = _cross(w[_VW + 0], w[_VW + 1], w[_VW + 2], x, y, z)
    xdx = w[_VU + 0] + c1
    xdy = w[_VU + 1] + c2
    xdz = w[_VU + 2] + c3
    # J (3 x n) and dJ into the scratch columns of the workspace rows (TMP: 6 of its 9)
    for j in range(n):
        wj = work[j]
        if j <= ip:
            a1, a2, a3 = _cross(wj[_SW + 0], wj[_SW + 1], wj[_SW + 2], x, y, z)
            b1, b2, b3 = _cross(wj[_DSW + 0], wj[_DSW + 1], wj[_DSW + 2], x, y, z)
            d1, d2, d3 = _cross(wj[_SW + 0], wj[_SW + 1], wj[_SW + 2], xdx, xdy, xdz)
            _set3(wj, _TMP, wj[_SU + 0] + a1, wj[_SU + 1] + a2, wj[_SU + 2] + a3)
            _set3(wj, _TMP + 3, wj[_DSU + 0] + b1 + d1, wj[_DSU + 1] + b2 + d2, wj[_DSU + 2] + b3 + d3)
        else:
            _set3(wj, _TMP, 0.0, 0.0, 0.0)
            _set3(wj, _TMP + 3, 0.0, 0.0, 0.0)
    g = ch.gravity
    for i in range(n):
        wi = work[i]
        ji0, ji1, ji2 = _vec3(wi, _TMP)
        gp_out[i] = -(ji0 * g[0] + ji1 * g[1] + ji2 * g[2])
        for j in range(n):
            wj = work[j]
            Mp_out[i, j] = ji0 * wj[_TMP + 0] + ji1 * wj[_TMP + 1] + ji2 * wj[_TMP + 2]
            Cp_out[i, j] = ji0 * wj[_TMP + 3] + ji1 * wj[_TMP + 4] + ji2 * wj[_TMP + 5]


@njit(**_KERNEL)
def dynamics_terms_payload(ch, q, dq, payload_mass, M_out, C_out, g_out, Mp_out, Cp_out, gp_out, work):
    """:func:`dynamics_terms` plus the terms' derivatives with respect to the payload mass.

    Because M, C and g are linear in the payload mass, the terms at another payload
    ``m`` follow without a second pass: ``M(m) = M_out + (m − payload_mass) Mp_out``
    (likewise C, g). The simulator uses this to get the plant's terms from the
    controller's nominal ones.
    """
    dynamics_terms(ch, q, dq, payload_mass, M_out, C_out, g_out, work)
    _payload_pass(ch, work, Mp_out, Cp_out, gp_out)


@njit(**_KERNEL)
def forward_dynamics(ch, q, dq, tau, payload_mass, ddq_out, work):
    """ddq = M^-1 (tau - rnea(q, dq, 0)) into ``ddq_out`` (n,) (CRBA + RNEA bias + Cholesky)."""
    n = ch.mass.shape[0]
    _kinematics(ch, q, dq, payload_mass, work, True, True)
    A = work[:, WORK_BASE : WORK_BASE + n]
    _crba(work, A)
    _add_armature(ch, A)
    _rnea_pass(ch, dq, dq, False, work, ddq_out)
    for i in range(n):
        ddq_out[i] = tau[i] - ddq_out[i]
    cholesky_solve(A, ddq_out, ddq_out)
