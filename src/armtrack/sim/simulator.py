"""Closed-loop simulation (docs/method.md §4): digital control with zero-order hold, RK4 plant.

Two engines run the same loop:

* ``engine="compiled"`` (default): the whole loop is one numba function
  (:mod:`armtrack.sim._kernels`) calling compiled rigid-body dynamics
  (:mod:`armtrack.robots._kernels`) and the controller's compiled kernel. Python
  overhead per control step is what limits speed here, so there is none.
* ``engine="reference"``: plain Python calling Pinocchio through the robot and the
  controller's numpy ``step``; slow and readable, and the reference the compiled engine
  is tested against.

One control step at ``t_k = k · control_dt_s``: log the state and reference, let the
controller compute τ from them (the controller sees M̂, Ĉ, Ĝ of the *nominal* robot),
saturate τ at the effort limits (a joint is logged as saturated while its applied torque
is at the limit, whether the plant clipped it or the controller's own ``tau_limit``
already did), log the true lumped unknown torque F, then integrate
the plant over one control period with τ held (``substeps`` RK4 steps). Events take
effect at the first control instant at or after their time.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from armtrack._validate import check_count, check_scalar, joint_vector
from armtrack.errors import InputError, SimulationError
from armtrack.sim.plant import VECTOR_EVENT_KINDS, Event, PlantSpec, disturbance_torque, friction_torque, true_robot
from armtrack.sim.result import RunStatus, SimResult

__all__ = ["ENGINES", "SimOptions", "event_steps", "initial_state", "sample_reference", "simulate", "warm_up"]

#: The two loops :func:`simulate` can run (see the module docstring).
ENGINES = ("compiled", "reference")


#: Fewest control periods of a run: fewer cannot track anything (a control period as long
#: as the run is one open-loop step).
MIN_CONTROL_STEPS = 10
#: Most control periods of a run; a mistyped ``control_dt_s`` (1e-300) is refused before
#: any allocation instead of failing inside numpy.
MAX_CONTROL_STEPS = 1_000_000_000


@dataclass(frozen=True)
class SimOptions:
    """Timing and safety of a run.

    Parameters
    ----------
    duration_s : run length [s]; the run logs ``round(duration_s / control_dt_s) + 1`` samples
    control_dt_s : control period [s] (default 1 ms)
    substeps : RK4 steps per control period
    position_margin_rad : a run stops when a joint leaves its position limits by more
    max_saturated_fraction : a finished run whose applied torque was saturated on more
        than this fraction of its control steps, on any joint, is ``limits_exceeded``
    log_every : log every this many control steps (default 1: all). The logs are
        preallocated at that rate; the window metrics (errors, effort, chattering,
        saturation, limits) stay computed at the control rate from per-block reductions
        (``SimResult.control_stats``), the times metrics (convergence, response) at the
        logging rate.
    """

    duration_s: float
    control_dt_s: float = 1e-3
    substeps: int = 1
    position_margin_rad: float = 0.5
    max_saturated_fraction: float = 0.05
    log_every: int = 1

    def __post_init__(self):
        number = dict(what="a number", type_error=InputError)  # SimOptions' mistakes are InputErrors
        for name in ("duration_s", "control_dt_s"):
            check_scalar(getattr(self, name), name, gt=0.0, **number)
        check_count(self.log_every, "log_every")
        check_count(self.substeps, "substeps")
        check_scalar(self.position_margin_rad, "position_margin_rad", ge=0.0, **number)
        check_scalar(self.max_saturated_fraction, "max_saturated_fraction", ge=0.0, le=1.0, **number)
        # The run logs whole control periods: a duration that is not one would silently be
        # rounded (0.2005 s at 1 ms ran 0.2 s; anything below one period ran 0 s).
        periods = self.duration_s / self.control_dt_s
        if periods > MAX_CONTROL_STEPS:
            # before anything is allocated (np.arange of 2e301 steps is a raw ValueError)
            raise InputError(
                f"control_dt_s: {self.control_dt_s!r} s over duration_s = {self.duration_s!r} s gives "
                f"{periods:.3g} control steps; must give at most {MAX_CONTROL_STEPS:.0e} (use a larger control_dt_s)"
            )
        if periods < MIN_CONTROL_STEPS - 1e-6:
            # either key may be the mistake: both named, whatever the ratio (one 22 s period
            # "diverged at t = 22 s" with 0 s logged before it)
            raise InputError(
                f"control_dt_s, duration_s: a run needs at least {MIN_CONTROL_STEPS} control periods, got "
                f"control_dt_s = {self.control_dt_s!r} s for duration_s = {self.duration_s!r} s (control_dt_s "
                f"at most {self.duration_s / MIN_CONTROL_STEPS:g} s, or duration_s at least "
                f"{MIN_CONTROL_STEPS * self.control_dt_s:g} s)"
            )
        if abs(periods - round(periods)) > 1e-6:
            raise InputError(
                f"duration_s: must be a whole number of control periods "
                f"(control_dt_s = {self.control_dt_s!r}), got {self.duration_s!r}"
            )

    @property
    def n_steps(self) -> int:
        return int(round(self.duration_s / self.control_dt_s))


def event_steps(events: Sequence[Event], dt: float, n_steps: int, n: int) -> list[tuple[int, Event]]:
    """``(control step, event)`` pairs, sorted: an event takes effect at the first control
    instant at or after its time; events after the run's end are refused, and so are two
    events of one kind at one control instant (only one value could apply: the last would
    silently win), naming both."""
    for i, ev in enumerate(events):
        if ev.kind in VECTOR_EVENT_KINDS:
            joint_vector(ev.value, f"events[{i}].value", n)
    steps = check_event_times(events, dt, n_steps)
    return sorted(zip(steps, events), key=lambda x: x[0])


def check_event_times(events, dt: float, n_steps: int) -> list[int]:
    """The control step of each event (anything with ``time_s``, ``kind`` and ``value``:
    an :class:`Event`, or a scenario file's event before any robot is built); refuses an
    event after the run's end, and two of one kind at one control instant, naming both."""
    def value(ev):
        return ev.as_dict()["value"] if hasattr(ev, "as_dict") else ev.value

    for i, ev in enumerate(events):
        if ev.time_s > n_steps * dt + 1e-9:
            raise InputError(
                f"events[{i}].time_s: {ev.time_s!r} is after the end of the run ({n_steps * dt:g} s)"
            )
    steps = [int(math.ceil(ev.time_s / dt - 1e-9)) for ev in events]
    seen: dict[tuple[str, int], int] = {}
    for i, (ev, k) in enumerate(zip(events, steps)):
        j = seen.setdefault((ev.kind, k), i)
        if j != i:
            other = events[j]
            when = (f"t = {ev.time_s:g} s" if ev.time_s == other.time_s else
                    f"the same control instant t = {k * dt:g} s (at {other.time_s:g} s and {ev.time_s:g} s)")
            raise InputError(
                f"events[{j}] and events[{i}]: both set {ev.kind} at {when}, to {value(other)!r} and "
                f"{value(ev)!r}; only one can apply: drop one or give them different times"
            )
    return steps


def sample_reference(reference, n_steps: int, dt: float, n: int):
    """``(t, q_d, dq_d, ddq_d)`` of ``reference`` at the ``n_steps + 1`` control instants."""
    t = dt * np.arange(n_steps + 1)
    if reference.n_dof != n:
        raise InputError(f"reference: has {reference.n_dof} joints, the robot has {n}")
    if reference.t0 > 1e-12:
        raise InputError(f"reference: starts at t = {reference.t0:g} s; it must start at 0")
    if t[-1] > reference.tf + 1e-9:
        raise InputError(
            f"duration_s: {t[-1]:g} s is not covered by the reference trajectory, which ends at {reference.tf:g} s"
        )
    return t, reference(t, 0, clamp=True), reference(t, 1, clamp=True), reference(t, 2, clamp=True)


def initial_state(q0, dq0, qd0, n):
    """Initial ``(q, dq)``: the given values, or the reference's start and rest."""
    q = qd0.copy() if q0 is None else joint_vector(q0, "q0", n)
    dq = np.zeros(n) if dq0 is None else joint_vector(dq0, "dq0", n)
    return q, dq


def simulate(robot, reference, controller, *, plant: PlantSpec | None = None, events: Sequence[Event] = (), q0=None,
             dq0=None, options: SimOptions, engine: str = "compiled", progress: Callable[[float], None] | None = None,
             raise_on_failure: bool = True) -> SimResult:
    """Simulate ``controller`` tracking ``reference`` on ``robot``'s real dynamics.

    Parameters
    ----------
    robot : armtrack.robots.Robot
        The nominal robot: its payload is what the controller's model assumes.
    reference : armtrack.planning.Trajectory
        Desired joint trajectory, starting at t = 0 and covering ``options.duration_s``.
    controller : armtrack.control.Controller
    plant : PlantSpec, optional
        Friction, disturbance and true initial payload; default: none of them, nominal payload.
    events : sequence of Event
    q0, dq0 : array_like, shape (n,), optional
        Initial state; default ``q_d(0)`` and zero.
    options : SimOptions
    engine : {"compiled", "reference"}
        A controller without a compiled kernel always runs on ``"reference"``
        (``result.info["engine"]`` says which engine ran).
    progress : callable, optional
        Called with the fraction done (0…1) now and then (reference engine: every 1 %).
    raise_on_failure : bool
        If False, a diverged run returns its partial result (``status == "diverged"``)
        instead of raising.

    Returns
    -------
    SimResult

    Raises
    ------
    SimulationError
        Only with ``raise_on_failure=True``: if the state becomes non-finite or a joint leaves its position limits by more
        than ``options.position_margin_rad``; ``error.partial`` is the run logged so far.
    """
    n = robot.dof
    if plant is None:
        plant = PlantSpec(n_dof=n)
    if plant.n_dof != n:
        raise InputError(f"plant: has n_dof = {plant.n_dof}, the robot has {n}")
    if getattr(controller, "n_dof", n) != n:
        raise InputError(f"controller: built for {controller.n_dof} joints, the robot has {n}")
    dt, N = options.control_dt_s, options.n_steps
    t, qd, dqd, ddqd = sample_reference(reference, N, dt, n)
    q, dq = initial_state(q0, dq0, qd[0], n)
    ev_steps = event_steps(events, dt, N, n)
    run, engine = _engine(engine, controller)
    logs, k_done, status, joint = run(robot, controller, plant, ev_steps, t, qd, dqd, ddqd, q, dq, options, progress)
    result, rows = _result(robot, controller, plant, options, engine, logs, k_done, ev_steps, t, qd, dqd, ddqd)
    if status != 0:
        t_fail = (k_done) * dt
        why = "became non-finite" if status == 1 else "left its position limits"
        msg = f"simulation diverged at t = {t_fail:.6g} s: joint {joint + 1} {why}"
        partial = result.truncated(rows, message=msg)
        if raise_on_failure:
            raise SimulationError(msg, partial=partial)
        return partial
    msg = limits_message(robot, result, options.max_saturated_fraction)
    if msg:
        result = dataclasses.replace(result, status=RunStatus.LIMITS_EXCEEDED, message=msg)
    return result


def _engine(engine: str, controller):
    """The loop that runs ``engine`` and its name: a controller without a compiled kernel
    runs on the reference engine."""
    if engine == "reference":
        return _run_reference, engine
    if engine == "compiled":
        if controller.kernel() is None:
            # A numpy-only controller (registered without a kernel): the Python path.
            return _run_reference, "reference"
        from armtrack.sim._kernels import run_compiled

        return run_compiled, engine
    raise InputError(f"engine: unknown {engine!r}; valid: {', '.join(ENGINES)}")


def _result(robot, controller, plant, options, engine, logs, k_done, ev_steps, t, qd, dqd, ddqd):
    """The run's logs as a :class:`SimResult` (every ``log_every``-th sample): ``(result,
    logged rows)``."""
    dt, L = options.control_dt_s, options.log_every
    if L > 1 and "control_stats" not in logs:  # the reference engine logs every step: reduce here
        logs = _decimate(logs, L, k_done, qd)
    stats = logs.pop("control_stats", None)
    rows = (k_done - 1) // L + 1 if k_done else 0
    fired = tuple(ev.as_dict() for k, ev in ev_steps if k < k_done)
    # The reference is sampled once (above): the result holds strided views of it.
    result = SimResult(
        t=t[:k_done:L], q_ref=qd[:k_done:L], dq_ref=dqd[:k_done:L], ddq_ref=ddqd[:k_done:L],
        **{name: arr[:rows] for name, arr in logs.items()},
        controller=getattr(controller, "name", type(controller).__name__),
        joint_names=tuple(robot.joint_names),
        events=fired,
        info={"engine": engine, "control_dt_s": dt, "substeps": options.substeps, "log_every": L,
              # what the events change, before the first (figures label events "old→new")
              "plant_initial": {k: (list(v) if isinstance(v, tuple) else v)
                                for k, v in dataclasses.asdict(plant.initial_state(robot.payload_mass_kg)).items()}},
        control_stats=None if stats is None else {k: v[:rows] for k, v in stats.items()},
    )
    return result, rows


def limits_message(robot, result: SimResult, max_saturated_fraction: float = 0.05) -> str:
    """Why a finished run is ``limits_exceeded``, or "" if it stayed within the limits.

    Checks, per joint: the fraction of control steps with saturated torque against
    ``max_saturated_fraction``, the peak |dq| against the velocity limit, and q against
    the position limits. Each violation names the joint (from 1) and the value.
    """
    parts = []
    cs = result.control_stats  # at the control rate when the run logged every n-th step
    if len(result):
        sat = result.saturated.mean(axis=0) if cs is None else cs["saturated"].sum(axis=0) / cs["count"].sum()
        for j in np.flatnonzero(sat > max_saturated_fraction):
            parts.append(f"joint {j + 1} torque saturated on {100 * sat[j]:.3g} % of steps "
                         f"(allowed {100 * max_saturated_fraction:.3g} %)")
        vmax = np.abs(result.dq).max(axis=0) if cs is None else cs["max_abs_dq"].max(axis=0)
        for j in np.flatnonzero(vmax > robot.velocity_limit):
            parts.append(f"joint {j + 1} velocity {vmax[j]:.4g} rad/s exceeds its limit {robot.velocity_limit[j]:.4g}")
        lo, hi = (result.q.min(axis=0), result.q.max(axis=0)) if cs is None else (
            cs["min_q"].min(axis=0), cs["max_q"].max(axis=0))
        for j in np.flatnonzero((lo < robot.position_lower) | (hi > robot.position_upper)):
            parts.append(f"joint {j + 1} position range [{lo[j]:.4g}, {hi[j]:.4g}] rad leaves its limits "
                         f"[{robot.position_lower[j]:.4g}, {robot.position_upper[j]:.4g}]")
    return "limits exceeded: " + "; ".join(parts) if parts else ""


def _decimate(logs: dict, L: int, k_done: int, qd: np.ndarray) -> dict:
    """Full-rate logs → every L-th row plus the per-block reductions of
    :data:`armtrack.sim._kernels.STATS`, in numpy (the compiled loop reduces as it goes)."""
    from armtrack.sim._kernels import STATS

    k = k_done
    rows = (k - 1) // L + 1
    q, dq, tau = logs["q"][:k], logs["dq"][:k], logs["tau"][:k]
    e = q - qd[:k]
    starts = np.arange(rows) * L
    dtau = np.abs(np.diff(tau, axis=0, prepend=tau[:1]))
    first = np.zeros(k, bool)
    first[starts] = True
    fe = np.abs(logs["f_true"][:k] - logs["f_hat"][:k])
    red = {
        "max_abs_e": np.maximum.reduceat(np.abs(e), starts), "sum_e2": np.add.reduceat(e * e, starts),
        "sum_abs_e": np.add.reduceat(np.abs(e), starts), "sum_tau2": np.add.reduceat(tau * tau, starts),
        "tv_tau_in": dtau[starts], "tv_tau_within": np.add.reduceat(np.where(first[:, None], 0.0, dtau), starts),
        "saturated": np.add.reduceat(logs["saturated"][:k].astype(float), starts),
        "max_abs_dq": np.maximum.reduceat(np.abs(dq), starts), "min_q": np.minimum.reduceat(q, starts),
        "max_q": np.maximum.reduceat(q, starts), "max_abs_f_err": np.fmax.reduceat(fe, starts),
    }
    assert tuple(red) == STATS
    red["count"] = np.add.reduceat(np.ones(k), starts)
    red["any_saturated"] = np.add.reduceat(logs["saturated"][:k].any(axis=1).astype(float), starts)
    out = {name: arr[:k:L].copy() for name, arr in logs.items()}
    out["control_stats"] = red
    return out


def _alloc_logs(K: int, n: int) -> dict[str, np.ndarray]:
    logs = {name: np.zeros((K, n)) for name in ("q", "dq", "tau", "tau_command", "f_true")}
    logs["f_hat"] = np.full((K, n), np.nan)
    logs["saturated"] = np.zeros((K, n), bool)
    return logs


def _run_reference(robot, controller, plant, ev_steps, t, qd, dqd, ddqd, q, dq, options, progress):
    """The plain-Python loop on Pinocchio: the reference the compiled engine must match."""
    n, K = robot.dof, len(t)
    dt, h = options.control_dt_s, options.control_dt_s / options.substeps
    logs = _alloc_logs(K, n)
    nominal = robot
    ps = plant.initial_state(robot.payload_mass_kg)
    real = true_robot(robot, plant)  # link model error (nominal payload bookkeeping kept)
    true = real if plant.payload_mass_kg is None else real.with_payload(plant.payload_mass_kg)
    lam = np.broadcast_to(np.asarray(controller.lam, dtype=float), (n,))
    state = controller.init_state()
    tau_cmd, fhat = np.zeros(n), np.full(n, np.nan)
    lo = robot.position_lower - options.position_margin_rad
    hi = robot.position_upper + options.position_margin_rad
    effort = robot.effort_limit
    pending = list(ev_steps)
    every = max(1, K // 100)

    def accel(tt, qq, vv, tau):
        bias = friction_torque(plant, ps, vv) + disturbance_torque(plant, ps, tt)
        return true.forward_dynamics(qq, vv, tau - bias)

    for k in range(K):
        while pending and pending[0][0] <= k:
            ev = pending.pop(0)[1]
            ps = ps.apply(ev)
            if ev.kind == "payload_mass_kg":
                true = real.with_payload(ps.payload_mass_kg)
        tk = t[k]
        logs["q"][k], logs["dq"][k] = q, dq
        Mh, Ch, Gh = nominal.mass_matrix(q), nominal.coriolis_matrix(q, dq), nominal.gravity(q)
        fhat[:] = np.nan
        controller.step(tk, dt, q, dq, qd[k], dqd[k], ddqd[k], Mh, Ch, Gh, state, tau_cmd, fhat)
        tau = np.clip(tau_cmd, -effort, effort) if plant.saturate else tau_cmd.copy()
        logs["tau_command"][k], logs["tau"][k], logs["f_hat"][k] = tau_cmd, tau, fhat
        # At the effort limit, whether the plant clipped the command or the controller
        # (which knows its drives' limits, ``tau_limit``) already did.
        logs["saturated"][k] = (np.abs(tau_cmd) >= effort) if plant.saturate else False
        # True lumped unknown torque F (docs/method.md §5) at this instant.
        e, de = q - qd[k], dq - dqd[k]
        dq_r, ddq_r = dqd[k] - lam * e, ddqd[k] - lam * de
        logs["f_true"][k] = (
            friction_torque(plant, ps, dq)
            + disturbance_torque(plant, ps, tk)
            + (true.mass_matrix(q) - Mh) @ ddq_r
            + (true.coriolis_matrix(q, dq) - Ch) @ dq_r
            + (true.gravity(q) - Gh)
        )
        if progress is not None and k % every == 0:
            progress(k / K)
        if k == K - 1:
            break
        for i in range(options.substeps):
            ts = tk + i * h
            k1q, k1v = dq, accel(ts, q, dq, tau)
            k2q, k2v = dq + 0.5 * h * k1v, accel(ts + 0.5 * h, q + 0.5 * h * k1q, dq + 0.5 * h * k1v, tau)
            k3q, k3v = dq + 0.5 * h * k2v, accel(ts + 0.5 * h, q + 0.5 * h * k2q, dq + 0.5 * h * k2v, tau)
            k4q, k4v = dq + h * k3v, accel(ts + h, q + h * k3q, dq + h * k3v, tau)
            q = q + (h / 6) * (k1q + 2 * k2q + 2 * k3q + k4q)
            dq = dq + (h / 6) * (k1v + 2 * k2v + 2 * k3v + k4v)
        bad = ~np.isfinite(q) | ~np.isfinite(dq)
        if bad.any():
            return logs, k + 1, 1, int(np.flatnonzero(bad)[0])
        out = (q < lo) | (q > hi)
        if out.any():
            return logs, k + 1, 2, int(np.flatnonzero(out)[0])
    if progress is not None:
        progress(1.0)
    return logs, K, 0, -1


def warm_up(controllers=None) -> list[str]:
    """Compile (or load from numba's cache) the compiled loop with each controller's kernel:
    a 10 ms planar2 run each, so that later runs in this process, and later processes once
    the cache holds them, start warm.

    Parameters
    ----------
    controllers : sequence of str, optional
        Registered controller names; default every registered one that has a kernel.

    Returns
    -------
    list of str
        The controllers warmed.
    """
    from armtrack import control, robots
    from armtrack.planning import plan

    names = [n for n in control.names() if control.entry(n).kernel is not None] if controllers is None else list(controllers)
    robot = robots.load("planar2")
    ref = plan([0.0, 0.01], [[0.0, 0.0], [0.0, 0.0]], "cubic")
    for name in names:
        simulate(robot, ref, control.make(name, 2), plant=PlantSpec(2, coulomb_nm=1.0),
                 options=SimOptions(duration_s=0.01))
    return names
