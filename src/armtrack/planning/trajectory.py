"""The joint-space trajectory value object.

A :class:`Trajectory` is immutable, like :class:`scipy.interpolate.BSpline`: it wraps one
scipy piecewise-polynomial object (``PPoly``, ``BPoly`` or ``BSpline``, all vector
valued over the joints) and evaluates position and its derivatives up to jerk. It is
built by :func:`armtrack.planning.plan` (which validates once), by
:func:`armtrack.planning.plan_time_optimal`, and read back by :meth:`Trajectory.load`.
Its files and messages (CSV, JSON, ROS 2) are :mod:`armtrack.planning.trajectory_io`, which
the methods of the same names delegate to.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import NamedTuple

import numpy as np
from scipy.interpolate import BPoly, BSpline, PPoly

from armtrack._validate import as_float_array, renamed_keywords
from armtrack.errors import InputError, InputTypeError, LimitError, PositionLimitError

__all__ = [
    "Trajectory", "TrajectorySample", "TrajectoryMeasures", "PositionExtrema", "duration_sec_nanosec",
    "TRAJECTORY_FORMAT", "POSITION_ATOL", "POSITION_HINT",
]

#: One spelling of the limit arguments across ``armtrack.planning``: ``max_velocity``,
#: ``max_acceleration``, ``max_jerk``. A function taking them is decorated with this, so
#: an old name (``velocity_limit=`` …) gets a one-line TypeError naming the new keyword.
one_limit_spelling = renamed_keywords(velocity_limit="max_velocity", acceleration_limit="max_acceleration",
                                      jerk_limit="max_jerk")

# Points per knot interval of Gauss-Legendre quadrature: exact for polynomials of
# degree <= 9, so exact for jerk**2 of every planner here (jerk degree <= 2).
_GAUSS_NODES, _GAUSS_WEIGHTS = np.polynomial.legendre.leggauss(5)

#: Absolute tolerance of the position limits [rad]: a curve that touches a limit passes
#: although its extremum, computed in floating point, may lie a few ulps beyond it.
POSITION_ATOL = 1e-9
#: What helps when a plan leaves the position limits, in the library's words (callers
#: such as the command line pass their own ``hint``).
POSITION_HINT = (
    "plan_time_optimal(..., position_lower=, position_upper=) chooses times that keep positions inside; "
    "or add waypoints where the curve overshoots"
)

#: Most samples :meth:`Trajectory.sample` (and so ``to_csv``) will produce; beyond this a
#: mistyped ``dt`` would exhaust memory instead of giving an error.
MAX_SAMPLES = 10_000_000


class TrajectorySample(NamedTuple):
    """A trajectory sampled on a uniform grid; arrays are time-major ``(n_samples, n)``."""

    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray
    dddq: np.ndarray


@dataclass(frozen=True)
class TrajectoryMeasures:
    """Per-joint smoothness measures of a trajectory, each an array of shape ``(n,)``.

    Attributes
    ----------
    max_velocity : max |dq| [rad/s]
    max_acceleration : max |ddq| [rad/s²]
    max_jerk : max |dddq| [rad/s³]
    jerk_squared_integral : ∫ dddq² dt over the whole trajectory [rad²/s⁵]
    """

    max_velocity: np.ndarray
    max_acceleration: np.ndarray
    max_jerk: np.ndarray
    jerk_squared_integral: np.ndarray

    def as_dict(self) -> dict[str, list[float]]:
        return {k: [float(x) for x in getattr(self, k)] for k in self.__dataclass_fields__}


class PositionExtrema(NamedTuple):
    """Exact per-joint extrema of position, each an array of shape ``(n,)``.

    ``q_min[j]`` [rad] is the lowest position of joint ``j`` over ``[t0, tf]``, reached
    at ``t_min[j]`` [s]; likewise ``q_max``, ``t_max``.
    """

    q_min: np.ndarray
    t_min: np.ndarray
    q_max: np.ndarray
    t_max: np.ndarray


def _readonly(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.flags.writeable = False
    return a


@dataclass(frozen=True, eq=False)
class Trajectory:
    """A joint-space trajectory through waypoints.

    Evaluate with ``traj(t, nu=0)``: ``t`` a scalar gives shape ``(n,)``, an array of
    shape ``(k,)`` gives ``(k, n)``. ``nu`` is the derivative order, 0…3 (position,
    velocity, acceleration, jerk) in rad, rad/s, rad/s², rad/s³.

    Attributes
    ----------
    method : str
        ``"cubic"``, ``"quintic"`` or ``"bspline5"``.
    times : ndarray, shape (m+1,)
        Waypoint times [s], strictly increasing.
    waypoints : ndarray, shape (m+1, n)
        Joint waypoints [rad].
    """

    method: str
    times: np.ndarray
    waypoints: np.ndarray
    curve: PPoly | BPoly | BSpline = field(repr=False)
    _derivatives: tuple = field(init=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "times", _readonly(self.times))
        object.__setattr__(self, "waypoints", _readonly(self.waypoints))
        # Derivative curves built once: evaluating them is then a single scipy call.
        derivs = (self.curve,) + tuple(self.curve.derivative(nu) for nu in (1, 2, 3))
        object.__setattr__(self, "_derivatives", derivs)

    # -- basic properties -------------------------------------------------------------
    @property
    def n_dof(self) -> int:
        return self.waypoints.shape[1]

    @property
    def t0(self) -> float:
        return float(self.times[0])

    @property
    def tf(self) -> float:
        return float(self.times[-1])

    @property
    def duration(self) -> float:
        """``tf - t0`` [s]."""
        return self.tf - self.t0

    # -- evaluation ---------------------------------------------------------------------
    def __call__(self, t, nu: int = 0, *, clamp: bool = False) -> np.ndarray:
        """Evaluate the ``nu``-th time derivative at ``t``.

        Parameters
        ----------
        t : float or array_like, shape (k,)
            Times [s] in ``[t0, tf]``.
        nu : int
            Derivative order 0…3.
        clamp : bool
            If true, times outside ``[t0, tf]`` are clamped to the interval instead of
            raising; derivatives are then those at the end point.

        Returns
        -------
        ndarray, shape (n,) or (k, n)
        """
        if isinstance(nu, bool) or not isinstance(nu, (int, np.integer)):
            raise InputTypeError(f"nu: must be an integer 0..3, got {nu!r}")
        if not 0 <= nu <= 3:
            raise InputError(f"nu: must be 0, 1, 2 or 3, got {nu}")
        t_arr = as_float_array(t, "t", "a time or an array of times [s]")
        if t_arr.ndim > 1:
            raise InputError(f"t: must be a scalar or 1-D array, got shape {t_arr.shape}")
        if not np.all(np.isfinite(t_arr)):
            bad = int(np.flatnonzero(~np.isfinite(np.atleast_1d(t_arr)))[0])
            raise InputError(f"t[{bad}]: must be finite, got {float(np.atleast_1d(t_arr)[bad])!r}")
        if clamp:
            t_arr = np.clip(t_arr, self.t0, self.tf)
        else:
            # Allow round-off at the ends (a few ulps of the time scale), then clip.
            eps = 8 * np.finfo(float).eps * max(1.0, abs(self.tf), abs(self.t0))
            flat = np.atleast_1d(t_arr)
            out = (flat < self.t0 - eps) | (flat > self.tf + eps)
            if out.any():
                i = int(np.flatnonzero(out)[0])
                where = f"t[{i}]" if t_arr.ndim else "t"
                raise InputError(
                    f"{where}: {float(flat[i])!r} is outside the trajectory's time range "
                    f"[{self.t0}, {self.tf}] s (pass clamp=True to clamp)"
                )
            t_arr = np.clip(t_arr, self.t0, self.tf)
        return np.asarray(self._derivatives[nu](t_arr), dtype=float)

    def sample(self, dt: float) -> TrajectorySample:
        """Sample on ``t0, t0+dt, …`` up to and including ``tf``.

        Parameters
        ----------
        dt : float
            Sampling step [s], > 0.
        """
        if isinstance(dt, bool) or not (isinstance(dt, (int, float, np.integer, np.floating)) and np.isfinite(dt) and dt > 0):
            raise InputError(f"dt: must be a finite number > 0, got {dt!r}")
        count = self.duration / dt
        if count + 1 > MAX_SAMPLES:
            raise InputError(
                f"dt: {float(dt)!r} s over the {self.duration:.6g} s trajectory gives {count + 1:.3g} samples; "
                f"at most {MAX_SAMPLES} are allowed (use a larger dt)"
            )
        n = int(np.floor(count + 1e-9)) + 1
        t = self.t0 + dt * np.arange(n)
        if self.tf - t[-1] > 1e-9 * max(1.0, dt):
            t = np.append(t, self.tf)
        return TrajectorySample(t, *(self(t, nu) for nu in range(4)))

    # -- per-joint scalar polynomials (for exact extrema and crossings) ------------------
    def joint_ppoly(self, joint: int, nu: int = 0) -> PPoly:
        """The ``nu``-th derivative of joint ``joint`` (0-based) as a 1-D ``PPoly``."""
        c = self.curve
        if isinstance(c, BSpline):
            pp = PPoly.from_spline(BSpline(c.t, c.c[:, joint], c.k))
        elif isinstance(c, BPoly):
            pp = PPoly.from_bernstein_basis(BPoly(c.c[:, :, joint], c.x))
        else:
            pp = PPoly(c.c[:, :, joint], c.x)
        return pp.derivative(nu) if nu else pp

    def _max_abs(self, joint: int, nu: int) -> float:
        """sup |d^nu q_joint / dt^nu|, including one-sided limits at breakpoints."""
        pp = self.joint_ppoly(joint, nu)
        c, h = pp.c, np.diff(pp.x)
        powers = h[None, :] ** np.arange(c.shape[0] - 1, -1, -1)[:, None]
        ends = np.concatenate([c[-1], np.sum(c * powers, axis=0)])  # left and right ends
        best = float(np.max(np.abs(ends)))
        if c.shape[0] > 1:
            r = pp.derivative().roots(extrapolate=False)
            r = r[np.isfinite(r)]
            if r.size:
                best = max(best, float(np.max(np.abs(pp(r)))))
        return best

    def max_derivative_jump(self, nu: int = 2) -> np.ndarray:
        """Largest jump of the ``nu``-th derivative across an interior breakpoint, per joint.

        Exact: at each breakpoint ``b`` strictly inside ``(t0, tf)`` the right-hand value
        is the next piece's constant coefficient and the left-hand value the previous
        piece evaluated at its length (zero-length pieces, such as a B-spline's repeated
        knots, are skipped); no finite differences. ``0`` for a plan that is C^nu.

        Returns
        -------
        ndarray, shape ``(n,)``, [rad/s^nu]
        """
        if not (isinstance(nu, (int, np.integer)) and not isinstance(nu, bool) and nu >= 0):
            raise InputError(f"nu: must be an integer >= 0, got {nu!r}")
        out = np.zeros(self.n_dof)
        for j in range(self.n_dof):
            pp = self.joint_ppoly(j, int(nu))
            c, h = pp.c, np.diff(pp.x)
            live = np.flatnonzero(h > 0)
            if live.size < 2:
                continue
            powers = h[live][None, :] ** np.arange(c.shape[0] - 1, -1, -1)[:, None]
            left = np.sum(c[:, live] * powers, axis=0)[:-1]  # each live piece at its right end
            right = c[-1, live[1:]]                           # the next live piece at its left end
            out[j] = float(np.max(np.abs(right - left)))
        return out

    def position_extrema(self) -> PositionExtrema:
        """Exact lowest and highest position of every joint, and when they are reached.

        Each polynomial piece is examined at its two ends and at the real roots of its
        derivative inside it (``PPoly.roots``), so nothing between samples is missed.
        """
        n = self.n_dof
        out = [np.empty(n) for _ in range(4)]
        for j in range(n):
            pp = self.joint_ppoly(j)
            cand = [pp.x]
            if pp.c.shape[0] > 1:
                r = pp.derivative().roots(extrapolate=False)
                cand.append(r[np.isfinite(r)])
            # one ulp inside the right end of every piece: the left piece's value there
            cand.append(np.nextafter(pp.x[1:], -np.inf))
            t = np.clip(np.concatenate(cand), self.t0, self.tf)
            v = pp(t)
            lo, hi = int(np.argmin(v)), int(np.argmax(v))
            out[0][j], out[1][j], out[2][j], out[3][j] = v[lo], t[lo], v[hi], t[hi]
        return PositionExtrema(*out)

    def check_position_limits(self, position_lower=None, position_upper=None, *, joint_names=None,
                              hint: str = POSITION_HINT) -> None:
        """Raise :class:`LimitError` if a joint leaves its position limits anywhere on the curve.

        Checked exactly (:meth:`position_extrema`), with :data:`POSITION_ATOL` of
        tolerance, so a curve that touches a limit passes.

        Parameters
        ----------
        position_lower, position_upper : float or array_like, shape (n,), optional
            Limits [rad] (``-inf``/``inf`` or None for none).
        joint_names : sequence of str, length n, optional
            Named in the message beside the joint number.
        hint : str
            What helps, appended to the message (the default speaks of the Python API).

        Raises
        ------
        PositionLimitError
            A :class:`LimitError` for the joint that goes furthest beyond a limit: its
            number (1-based) and name, the time and value of its extremum, and the limit
            (also as attributes; ``fact`` is the message without the hint).
        """
        n = self.n_dof
        lo = self._position_vector(position_lower, "position_lower", -np.inf)
        hi = self._position_vector(position_upper, "position_upper", np.inf)
        bad = np.flatnonzero(lo > hi)
        if bad.size:
            j = int(bad[0])
            raise InputError(f"position_lower[{j}] (joint {j + 1}): must be <= position_upper[{j}] = "
                             f"{float(hi[j])!r}, got {float(lo[j])!r}")
        if joint_names is not None and len(joint_names) != n:
            raise InputError(f"joint_names: must hold {n} names (one per joint), got {len(joint_names)}")
        ext = self.position_extrema()
        below, above = lo - ext.q_min, ext.q_max - hi
        excess = np.maximum(below, above)
        if not np.any(excess > POSITION_ATOL):
            return
        j = int(np.argmax(excess))
        low = below[j] >= above[j]
        value, when, limit = (ext.q_min[j], ext.t_min[j], lo[j]) if low else (ext.q_max[j], ext.t_max[j], hi[j])
        name = f" ({joint_names[j]})" if joint_names is not None else ""
        others = int(np.count_nonzero(excess > POSITION_ATOL)) - 1
        fact = (
            f"joint {j + 1}{name} leaves its position limits [{lo[j]:.6g}, {hi[j]:.6g}] rad: "
            f"it reaches {value:.6g} rad at t = {when:.6g} s, {abs(value - limit):.4g} rad "
            f"{'below the lower' if low else 'above the upper'} limit {limit:.6g} rad"
            + (f" ({others} other joint{'s' if others > 1 else ''} outside too)" if others else "")
        )
        raise PositionLimitError(fact, hint, joint=j, time_s=float(when), value_rad=float(value), limit_rad=float(limit))

    def _position_vector(self, value, name: str, default: float) -> np.ndarray:
        if value is None:
            return np.full(self.n_dof, default)
        v = as_float_array(value, name)
        if v.ndim == 0:
            v = np.full(self.n_dof, float(v))
        if v.shape != (self.n_dof,):
            raise InputError(f"{name}: must have shape ({self.n_dof},), got shape {v.shape}")
        bad = np.flatnonzero(np.isnan(v))
        if bad.size:
            j = int(bad[0])
            raise InputError(f"{name}[{j}] (joint {j + 1}): must be a number (inf for none), got nan")
        return v

    def measures(self) -> TrajectoryMeasures:
        """Exact per-joint max |velocity|, |acceleration|, |jerk| and ∫ jerk² dt."""
        n = self.n_dof
        vmax = np.array([self._max_abs(j, 1) for j in range(n)])
        amax = np.array([self._max_abs(j, 2) for j in range(n)])
        jmax = np.array([self._max_abs(j, 3) for j in range(n)])
        # Gauss-Legendre on every polynomial piece (exact, see _GAUSS_NODES).
        x = np.unique(np.concatenate([self.times, self.joint_ppoly(0).x]))
        a, b = x[:-1], x[1:]
        half = 0.5 * (b - a)
        nodes = (0.5 * (a + b))[:, None] + half[:, None] * _GAUSS_NODES[None, :]
        jerk = self(nodes.ravel(), 3).reshape(nodes.shape + (n,))
        integral = np.einsum("k,ikj,i->j", _GAUSS_WEIGHTS, jerk**2, half)
        return TrajectoryMeasures(vmax, amax, jmax, integral)

    @one_limit_spelling
    def check_limits(self, max_velocity, max_acceleration=None, *, position_lower=None,
                     position_upper=None, joint_names=None) -> None:
        """Raise :class:`LimitError` at the first time a joint exceeds a limit.

        Parameters
        ----------
        max_velocity : array_like, shape (n,)
            Max |dq| per joint [rad/s] (``inf`` for none).
        max_acceleration : array_like, shape (n,), optional
            Max |ddq| per joint [rad/s²]. (The old keywords ``velocity_limit=`` and
            ``acceleration_limit=`` are refused with a pointer to these.)
        position_lower, position_upper : array_like, shape (n,), optional
            Position limits [rad], checked after the others by
            :meth:`check_position_limits` (exactly, with its default hint).
        joint_names : sequence of str, optional
            For the position message.

        Raises
        ------
        LimitError
            Names the quantity, the joint (1-based), the time of the first violation and
            the value there.
        """
        checks = [("velocity", 1, max_velocity, "rad/s")]
        if max_acceleration is not None:
            checks.append(("acceleration", 2, max_acceleration, "rad/s²"))
        first = None
        for label, nu, lim, unit in checks:
            lim = self._limit_vector(lim, f"max_{label}")
            for j in range(self.n_dof):
                if not np.isfinite(lim[j]):
                    continue
                pp = self.joint_ppoly(j, nu)
                if abs(pp(self.t0)) > lim[j]:
                    tv = self.t0
                else:
                    crossings = np.concatenate(
                        [pp.solve(lim[j], extrapolate=False), pp.solve(-lim[j], extrapolate=False)]
                    )
                    crossings = crossings[np.isfinite(crossings)]
                    # A crossing counts only if the limit is really exceeded just after it.
                    tv = None
                    for tc in np.sort(crossings):
                        probe = min(tc + 1e-9 * max(1.0, self.duration), self.tf)
                        if abs(pp(probe)) > lim[j] * (1 + 1e-12):
                            tv = float(tc)
                            break
                    if tv is None:
                        continue
                if first is None or tv < first[0]:
                    peak = self._max_abs(j, nu)
                    first = (tv, label, j, peak, lim[j], unit)
        if first is not None:
            tv, label, j, peak, lim, unit = first
            raise LimitError(
                f"joint {j + 1} exceeds its {label} limit {lim:g} {unit} first at "
                f"t = {tv:.6g} s (peak |{label}| {peak:.6g} {unit})"
            )
        if position_lower is not None or position_upper is not None:
            self.check_position_limits(position_lower, position_upper, joint_names=joint_names)

    def _limit_vector(self, value, name: str) -> np.ndarray:
        """One limit per joint, ``>= 0``; ``inf`` means no limit, NaN is an error."""
        lim = as_float_array(value, name)
        if lim.shape != (self.n_dof,):
            raise InputError(f"{name}: must have shape ({self.n_dof},), got shape {lim.shape}")
        bad = np.flatnonzero(np.isnan(lim) | (lim < 0))
        if bad.size:
            j = int(bad[0])
            raise InputError(f"{name}[{j}] (joint {j + 1}): must be >= 0 (inf for none), got {float(lim[j])!r}")
        return lim

    # -- files and ROS 2 messages: armtrack.planning.trajectory_io ------------------------
    def to_csv(self, path, dt: float = 0.001) -> Path:
        """Write ``t, q1…qn, dq1…, ddq1…, dddq1…`` sampled every ``dt`` seconds
        (:func:`armtrack.planning.trajectory_io.to_csv`)."""
        return trajectory_io.to_csv(self, path, dt)

    def to_dict(self) -> dict:
        """The trajectory as plain data (what :meth:`save` writes; units in the keys;
        :func:`armtrack.planning.trajectory_io.to_dict`)."""
        return trajectory_io.to_dict(self)

    def save(self, path, *, position_lower=None, position_upper=None, joint_names=None,
             hint: str = POSITION_HINT) -> Path:
        """Write the exact curve as JSON (format in ``docs/time_optimal.md`` §File formats),
        refused first if it leaves the given position limits
        (:func:`armtrack.planning.trajectory_io.save`)."""
        return trajectory_io.save(self, path, position_lower=position_lower, position_upper=position_upper,
                                  joint_names=joint_names, hint=hint)

    @classmethod
    def load(cls, path) -> "Trajectory":
        """Read a file written by :meth:`save`; the curve is rebuilt from its knots and
        coefficients, so it evaluates identically (:func:`armtrack.planning.trajectory_io.load`)."""
        return trajectory_io.load(path, cls)

    @classmethod
    def from_dict(cls, data, source: str = "trajectory") -> "Trajectory":
        """The inverse of :meth:`to_dict` (validated; errors name ``source`` and the key;
        :func:`armtrack.planning.trajectory_io.from_dict`)."""
        return trajectory_io.from_dict(data, source, cls)

    def to_joint_trajectory(self, joint_names, dt: float, *, position_lower=None, position_upper=None,
                            hint: str = POSITION_HINT) -> dict:
        """The fields of a ROS 2 ``trajectory_msgs/msg/JointTrajectory``, sampled every ``dt``
        (:func:`armtrack.planning.trajectory_io.to_joint_trajectory`)."""
        return trajectory_io.to_joint_trajectory(self, joint_names, dt, position_lower=position_lower,
                                                 position_upper=position_upper, hint=hint)


# the file and message formats live beside the value type (imported after it: they build it)
from armtrack.planning import trajectory_io  # noqa: E402
from armtrack.planning.trajectory_io import TRAJECTORY_FORMAT, TRAJECTORY_FORMAT_VERSION, duration_sec_nanosec  # noqa: E402,F401
