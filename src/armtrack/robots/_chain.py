"""The constant data of a serial chain, extracted once from a Pinocchio model (private).

:class:`Chain` is what the compiled dynamics of :mod:`armtrack.robots._kernels` read (a
named tuple of C-contiguous arrays, one numba type for every robot);
:func:`chain_from_model` builds it and refuses, naming the joint, a model that is not a
serial chain of 1-DoF revolute or prismatic joints; :class:`ChainDynamics` wraps the
kernels for one chain, allocating (tests, interactive use). Plain Python and numpy:
nothing here is compiled.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from armtrack.errors import InputError

__all__ = ["Chain", "ChainDynamics", "chain_from_model"]


class Chain(NamedTuple):
    """Constant data of a serial chain of 1-DoF joints (float64 unless noted, C-contiguous).

    ``R[i]``, ``p[i]``: placement of joint ``i`` in its parent joint frame
    (``model.jointPlacements[i+1]``); ``axis[i]``: unit rotation (revolute) or
    translation (prismatic) axis in joint frame ``i``; ``prismatic[i]`` (bool):
    joint ``i`` translates along ``axis[i]`` instead of rotating about it; ``mass[i]``, ``com[i]``, ``inertia[i]``: link mass, centre of
    mass (joint frame) and rotational inertia about the com (joint-frame axes);
    ``gravity``: gravity acceleration (world, e.g. ``[0, 0, -9.81]``);
    ``payload_idx``: 0-based dof index of the link carrying the payload;
    ``payload_point``: payload position in that joint frame.
    """

    R: np.ndarray  # (n, 3, 3)
    p: np.ndarray  # (n, 3)
    axis: np.ndarray  # (n, 3)
    mass: np.ndarray  # (n,)
    com: np.ndarray  # (n, 3)
    inertia: np.ndarray  # (n, 3, 3)
    gravity: np.ndarray  # (3,)
    payload_idx: int
    payload_point: np.ndarray  # (3,)
    armature: np.ndarray  # (n,) rotor inertia on M's diagonal (pin.Model.armature)
    prismatic: np.ndarray  # (n,) bool: True for a prismatic joint

    @property
    def n(self) -> int:
        return int(self.mass.shape[0])


_REVOLUTE = ("JointModelRX", "JointModelRY", "JointModelRZ", "JointModelRevoluteUnaligned")
_PRISMATIC = ("JointModelPX", "JointModelPY", "JointModelPZ", "JointModelPrismaticUnaligned")


def chain_from_model(model, payload_joint_id: int, payload_point, gravity=None) -> Chain:
    """Extract a :class:`Chain` from a Pinocchio model of a serial revolute/prismatic chain.

    ``payload_joint_id`` is the Pinocchio joint id (1..n) of the link carrying
    the payload; ``payload_point`` (3,) is the payload position in that joint
    frame.  ``gravity`` (3,) overrides ``model.gravity.linear``.  Raises
    :class:`armtrack.errors.InputError` (a ``ValueError``) naming the offending
    joint if the model is not a serial chain of 1-DoF revolute or prismatic joints.
    """
    n = model.njoints - 1
    if n < 1:
        raise InputError("model has no joints")
    if model.nq != n or model.nv != n:
        bad = next(
            (model.names[k] for k in range(1, model.njoints) if model.joints[k].nq != 1 or model.joints[k].nv != 1),
            "?",
        )
        raise InputError(
            f"model must have nq == nv == njoints-1 (got nq={model.nq}, nv={model.nv}, "
            f"njoints={model.njoints}); joint {bad!r} is not 1-DoF"
        )
    R = np.empty((n, 3, 3))
    p = np.empty((n, 3))
    axis = np.empty((n, 3))
    mass = np.empty(n)
    com = np.empty((n, 3))
    inertia = np.empty((n, 3, 3))
    prismatic = np.zeros(n, dtype=np.bool_)
    for k in range(1, n + 1):
        jm = model.joints[k]
        name = model.names[k]
        kind = jm.shortname()
        if kind not in _REVOLUTE + _PRISMATIC:
            raise InputError(
                f"joint {name!r} (id {k}) is {kind}; only revolute {_REVOLUTE} and prismatic "
                f"{_PRISMATIC} joints are supported"
            )
        prismatic[k - 1] = kind in _PRISMATIC
        if model.parents[k] != k - 1:
            raise InputError(f"joint {name!r} (id {k}) has parent {model.parents[k]}, expected {k - 1} (serial chain)")
        if jm.nq != 1 or jm.nv != 1 or jm.idx_q != k - 1 or jm.idx_v != k - 1:
            raise InputError(f"joint {name!r} (id {k}) must be 1-DoF with idx_q == idx_v == {k - 1}")
        jd = jm.createData()
        jm.calc(jd, np.zeros(1))
        S = np.asarray(jd.S, dtype=float).reshape(6)
        # Pinocchio's motion subspace in the joint frame: (0, axis) or (axis, 0).
        zero_part, axis_part = (S[3:], S[:3]) if prismatic[k - 1] else (S[:3], S[3:])
        if np.linalg.norm(zero_part) > 1e-12 or abs(np.linalg.norm(axis_part) - 1.0) > 1e-9:
            what = "translation" if prismatic[k - 1] else "rotation"
            raise InputError(f"joint {name!r} (id {k}) motion subspace {S} is not a unit {what}")
        axis[k - 1] = axis_part / np.linalg.norm(axis_part)
        M = model.jointPlacements[k]
        R[k - 1] = np.asarray(M.rotation, dtype=float)
        p[k - 1] = np.asarray(M.translation, dtype=float)
        Y = model.inertias[k]
        mass[k - 1] = float(Y.mass)
        com[k - 1] = np.asarray(Y.lever, dtype=float)
        inertia[k - 1] = np.asarray(Y.inertia, dtype=float)
    if not 1 <= int(payload_joint_id) <= n:
        raise InputError(f"payload_joint_id must be in 1..{n}, got {payload_joint_id}")
    g = np.asarray(model.gravity.linear if gravity is None else gravity, dtype=float).reshape(3)
    pt = np.asarray(payload_point, dtype=float).reshape(3)
    return Chain(
        np.ascontiguousarray(R),
        np.ascontiguousarray(p),
        np.ascontiguousarray(axis),
        np.ascontiguousarray(mass),
        np.ascontiguousarray(com),
        np.ascontiguousarray(inertia),
        np.ascontiguousarray(g.copy()),
        int(payload_joint_id) - 1,
        np.ascontiguousarray(pt.copy()),
        # Reflected rotor inertia: Pinocchio adds it to M's diagonal in crba/aba/rnea.
        np.ascontiguousarray(np.array(model.armature, dtype=float).reshape(n)),
        np.ascontiguousarray(prismatic),
    )


# --------------------------------------------------------------------------
# Python convenience wrapper around the kernels (allocates; for tests and interactive use)


class ChainDynamics:
    """Allocating wrapper around the kernels for one :class:`Chain`.

    >>> dyn = ChainDynamics(chain_from_model(model, model.njoints - 1, np.zeros(3)))
    >>> M = dyn.mass_matrix(q, payload_mass=2.5)
    """

    def __init__(self, chain: Chain):
        from armtrack.robots import _kernels  # compiled on first use, not on import of the chain

        self._k = _kernels
        self.chain = chain
        self.n = chain.n
        self.work = _kernels.make_workspace(chain)

    @staticmethod
    def _v(x):
        return np.ascontiguousarray(x, dtype=np.float64)

    def mass_matrix(self, q, payload_mass=0.0):
        out = np.empty((self.n, self.n))
        self._k.mass_matrix(self.chain, self._v(q), float(payload_mass), out, self.work)
        return out

    def gravity(self, q, payload_mass=0.0):
        out = np.empty(self.n)
        self._k.gravity(self.chain, self._v(q), float(payload_mass), out, self.work)
        return out

    def rnea(self, q, dq, ddq, payload_mass=0.0):
        out = np.empty(self.n)
        self._k.rnea(self.chain, self._v(q), self._v(dq), self._v(ddq), float(payload_mass), out, self.work)
        return out

    def coriolis_matrix(self, q, dq, payload_mass=0.0):
        out = np.empty((self.n, self.n))
        self._k.coriolis_matrix(self.chain, self._v(q), self._v(dq), float(payload_mass), out, self.work)
        return out

    def forward_dynamics(self, q, dq, tau, payload_mass=0.0):
        out = np.empty(self.n)
        self._k.forward_dynamics(self.chain, self._v(q), self._v(dq), self._v(tau), float(payload_mass), out, self.work)
        return out

    def dynamics_terms(self, q, dq, payload_mass=0.0):
        M = np.empty((self.n, self.n))
        C = np.empty((self.n, self.n))
        g = np.empty(self.n)
        self._k.dynamics_terms(self.chain, self._v(q), self._v(dq), float(payload_mass), M, C, g, self.work)
        return M, C, g

    def dynamics_terms_payload(self, q, dq, payload_mass=0.0):
        """``(M, C, g, ∂M/∂m_p, ∂C/∂m_p, ∂g/∂m_p)`` at ``payload_mass``."""
        n = self.n
        out = (np.empty((n, n)), np.empty((n, n)), np.empty(n), np.empty((n, n)), np.empty((n, n)), np.empty(n))
        self._k.dynamics_terms_payload(self.chain, self._v(q), self._v(dq), float(payload_mass), *out, self.work)
        return out
