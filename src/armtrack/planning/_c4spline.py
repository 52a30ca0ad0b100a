"""The C⁴ quintic spline of :func:`armtrack.planning.plan_time_optimal` as a function of its
intervals ``h`` (private): the quintic Hermite basis of one segment, the C³/C⁴ system
``G(h) z = b(h)`` fixing the interior velocities and accelerations, its derivatives in
``h``, and the per-segment values and stationary points the limits are taken at
(``docs/time_optimal.md``). Numbers only: no limits, no optimiser, no Trajectory.
"""

from __future__ import annotations

import math

import numpy as np

# ------------------------------------------------------------------ quintic Hermite basis
# A segment in s ∈ [0, 1] with scaled end data p = (q0, h v0, h² a0, q1, h v1, h² a1):
# ascending monomial coefficients c = _HINV @ p.
_POW = np.arange(6)
_PW = np.array([0, 1, 2, 0, 1, 2])  # power of h in each entry of p


def _conditions() -> np.ndarray:
    rows = []
    for s in (0.0, 1.0):
        for d in range(3):
            rows.append([math.perm(k, d) * s ** (k - d) if k >= d else 0.0 for k in _POW])
    return np.array(rows)  # rows (q(0), q'(0), q''(0), q(1), q'(1), q''(1))


_HINV = np.linalg.inv(_conditions())


def _basis_rows(s: np.ndarray, nu: int) -> np.ndarray:
    """``E[..., j]``: ν-th s-derivative at ``s`` of the basis function of entry ``j`` of p."""
    s = np.asarray(s, dtype=float)
    mono = np.zeros(s.shape + (6,))
    for k in range(nu, 6):
        mono[..., k] = math.perm(k, nu) * s ** (k - nu)
    return mono @ _HINV


_E_END = {d: (_basis_rows(np.array(1.0), d), _basis_rows(np.array(0.0), d)) for d in (3, 4)}


# ------------------------------------------------------------------ the C⁴ system in h
class _Spline:
    """The C⁴ quintic through fixed waypoints as a function of the knot intervals ``h``."""

    def __init__(self, Q: np.ndarray, v0, vf, a0, af):
        self.Q = Q
        m1, n = Q.shape
        self.m, self.n = m1 - 1, n
        m = self.m
        self.ends = (v0, a0, vf, af)
        # Terms of the residual F = Σ coeff · h[seg]**power · X[knot, kind] (kind 0 q, 1 v,
        # 2 a), one row per continuity condition: C³ and C⁴ at each interior knot.
        rows, seg, knot, kind, coeff, power = [], [], [], [], [], []
        for i in range(1, m):
            for r, d in ((2 * (i - 1), 3), (2 * (i - 1) + 1, 4)):
                left, right = _E_END[d]
                for sign, e, sg, base in ((1.0, left, i - 1, i - 1), (-1.0, right, i, i)):
                    for j in range(6):
                        rows.append(r)
                        seg.append(sg)
                        knot.append(base + (j >= 3))
                        kind.append(j % 3)
                        coeff.append(sign * e[j])
                        power.append(_PW[j] - d)
        self.t_row, self.t_seg = np.array(rows, int), np.array(seg, int)
        self.t_knot, self.t_kind = np.array(knot, int), np.array(kind, int)
        self.t_coeff, self.t_pow = np.array(coeff), np.array(power, float)
        # Column of each v/a term among the interior unknowns z = (v_1, a_1, …, v_{m-1},
        # a_{m-1}); -1 for known values (positions, end conditions).
        interior = (self.t_kind > 0) & (self.t_knot > 0) & (self.t_knot < m)
        self.t_col = np.where(interior, 2 * (self.t_knot - 1) + self.t_kind - 1, -1)

    def knot_data(self, h: np.ndarray, grad: bool):
        """Velocities and accelerations at every knot, ``(m+1, n)`` each, and their
        derivatives ``(m+1, n, m)`` with respect to ``h`` (``None`` if not ``grad``)."""
        m, n = self.m, self.n
        V, A = np.zeros((m + 1, n)), np.zeros((m + 1, n))
        v0, a0, vf, af = self.ends
        V[0], A[0], V[-1], A[-1] = v0, a0, vf, af
        dV = dA = None
        if grad:
            dV, dA = np.zeros((m + 1, n, m)), np.zeros((m + 1, n, m))
        if m == 1:
            return V, A, dV, dA
        hp = h[self.t_seg] ** self.t_pow
        w = self.t_coeff * hp
        unknown = self.t_col >= 0
        size = 2 * (m - 1)
        G = np.zeros((size, size))
        np.add.at(G, (self.t_row[unknown], self.t_col[unknown]), w[unknown])
        X = np.stack([self.Q, V, A])  # (3, m+1, n) with the interior v, a still zero
        known = ~unknown
        b = np.zeros((size, n))
        np.add.at(b, self.t_row[known], -w[known, None] * X[self.t_kind[known], self.t_knot[known]])
        # An explicit inverse of this small matrix (2(m-1) square) serves both solves;
        # LAPACK's multi-right-hand-side solve is slower here under thread contention.
        Ginv = np.linalg.inv(G)
        self._Ginv, self._w = Ginv, w
        z = Ginv @ b
        V[1:-1], A[1:-1] = z[0::2], z[1::2]
        if grad:
            X = np.stack([self.Q, V, A])
            dw = self.t_coeff * self.t_pow * h[self.t_seg] ** (self.t_pow - 1)
            dF = np.zeros((size, m, n))
            np.add.at(dF, (self.t_row, self.t_seg), dw[:, None] * X[self.t_kind, self.t_knot])
            dz = -(Ginv @ dF.reshape(size, m * n)).reshape(size, m, n)
            dV[1:-1] = np.moveaxis(dz[0::2], 1, 2)
            dA[1:-1] = np.moveaxis(dz[1::2], 1, 2)
        return V, A, dV, dA

    def segments(self, h: np.ndarray, grad: bool):
        """Segment end data ``P (m, n, 6)`` = (q0, v0, a0, q1, v1, a1) and ``dP/dh
        (m, n, 6, m)``."""
        V, A, dV, dA = self.knot_data(h, grad)
        Q = self.Q
        P = np.stack([Q[:-1], V[:-1], A[:-1], Q[1:], V[1:], A[1:]], axis=-1)
        dP = None
        if grad:
            zero = np.zeros_like(dV[:-1])
            dP = np.stack([zero, dV[:-1], dA[:-1], zero, dV[1:], dA[1:]], axis=2)
        return P, dP


def _position_sensitivity(sp: _Spline, virtual: np.ndarray) -> np.ndarray:
    """``dP/dq_v`` of the segment end data with respect to the positions of the knots
    ``virtual`` (the same for every joint: joints are decoupled), ``(m, 6, nv)``.

    Uses the last :meth:`_Spline.knot_data` call: ``dz/dq = -G⁻¹ ∂F/∂q``.
    """
    m, nv = sp.m, virtual.size
    dQ = np.zeros((m + 1, nv))
    dQ[virtual, np.arange(nv)] = 1.0
    dV, dA = np.zeros((m + 1, nv)), np.zeros((m + 1, nv))
    if m > 1:
        size = 2 * (m - 1)
        Bq = np.zeros((size, nv))
        sel = sp.t_kind == 0
        col = np.full(m + 1, -1)
        col[virtual] = np.arange(nv)
        c = col[sp.t_knot]
        sel &= c >= 0
        np.add.at(Bq, (sp.t_row[sel], c[sel]), sp._w[sel])
        dz = -(sp._Ginv @ Bq)
        dV[1:-1], dA[1:-1] = dz[0::2], dz[1::2]
    return np.stack([dQ[:-1], dV[:-1], dA[:-1], dQ[1:], dV[1:], dA[1:]], axis=1)


def _values_q(h, s, nu, dPq):
    """Gradient of the ν-th derivative at fixed ``s (m, n, k)`` with respect to the free
    knot positions of the same joint, ``(m, n, k, nv)``."""
    E = _basis_rows(s, nu)
    coef = E * (h[:, None] ** (_PW - nu))[:, None, None, :]
    return np.einsum("mnkj,mjv->mnkv", coef, dPq)


def _values(h, P, dP, s, nu):
    """ν-th time derivative at local points ``s (m, n, k)`` and its gradient in ``h``.

    Returns ``f (m, n, k)`` and ``df (m, n, k, m)`` (``None`` without ``dP``); the points
    are held fixed, which is the exact gradient of a maximum at a stationary point or at a
    segment end (envelope theorem).
    """
    m = h.size
    E = _basis_rows(s, nu)  # (m, n, k, 6)
    hp = h[:, None] ** (_PW - nu)  # (m, 6)
    coef = E * hp[:, None, None, :]
    f = np.einsum("mnkj,mnj->mnk", coef, P)
    if dP is None:
        return f, None
    df = np.einsum("mnkj,mnjl->mnkl", coef, dP)
    own = np.einsum("mnkj,mj,mnj->mnk", E, (_PW - nu) * h[:, None] ** (_PW - nu - 1), P)
    df[np.arange(m), :, :, np.arange(m)] += own
    return f, df


def _unit_roots(c: np.ndarray, last_seg_end: bool) -> np.ndarray:
    """Candidate extremum points in [0, 1] of polynomials whose derivative has ascending
    coefficients ``c (m, n, d+1)``: 0, the derivative's real roots inside (0, 1) (0 in
    the unused slots), and 1 on the last segment (a segment's end is the next one's
    start, so it is not counted twice). Only true stationary points and ends, so the
    envelope theorem gives the gradient of the maximum.
    """
    m, n, d1 = c.shape
    deg = d1 - 1
    if deg == 1:
        with np.errstate(divide="ignore", invalid="ignore"):
            r = (-c[..., 0] / c[..., 1])[..., None]
    else:
        scale = np.max(np.abs(c), axis=-1)
        lead = c[..., -1]
        tiny = np.abs(lead) <= 1e-13 * scale
        lead = np.where(tiny, np.where(lead < 0, -1.0, 1.0) * 1e-13 * np.where(scale > 0, scale, 1.0), lead)
        comp = np.zeros((m, n, deg, deg))
        comp[..., 0, :] = -c[..., -2::-1] / lead[..., None]
        idx = np.arange(deg - 1)
        comp[..., idx + 1, idx] = 1.0
        z = np.linalg.eigvals(comp)
        # Complex pairs are no stationary points; a double real root may come out with an
        # imaginary part near √eps, and is an inflection (no extremum) anyway.
        r = np.where(np.abs(z.imag) <= 1e-7 * np.maximum(1.0, np.abs(z.real)), z.real, np.nan)
    r = np.where(np.isfinite(r) & (r > 0.0) & (r < 1.0), r, 0.0)
    ends = np.zeros((m, n, 2))
    if last_seg_end:
        ends[-1, :, 1] = 1.0
    return np.concatenate([ends, r], axis=-1)


def _poly_coeffs(h, P):
    """Ascending s-coefficients of q on every segment, ``(m, n, 6)``."""
    return np.einsum("kj,mnj->mnk", _HINV, P * h[:, None, None] ** _PW)


def _deriv(c: np.ndarray, times: int = 1) -> np.ndarray:
    for _ in range(times):
        c = c[..., 1:] * np.arange(1, c.shape[-1])
    return c
