"""The compiled closed-loop engine: the simulator's whole control loop in one numba function.

Python overhead per control step is what limits a 1 kHz simulation in Python (every
Pinocchio or numpy call on a small vector costs microseconds), so the loop runs in
machine code: rigid-body dynamics from :mod:`armtrack.robots._kernels` (tested against
Pinocchio), the controller's own compiled kernel (tested against its numpy ``step``),
friction and disturbance from the closed forms of :mod:`armtrack.sim.plant` (the same
functions the reference engine runs on arrays), events, saturation and RK4. Nothing is
allocated per step. The loop runs in chunks so that Python can report progress between
them; all state that crosses a chunk boundary lives in explicit arrays.

Work per control step (where the time goes): one pass of the nominal model gives M̂,
Ĉ, Ĝ for the controller *and* their derivatives with respect to the payload mass, from
which the plant's M, C, G follow exactly (the terms are linear in the payload mass); those
give the logged F and RK4's first stage without further dynamics. Stages 2–4 each cost one
forward-dynamics pass. Only under a link model error (the plant's links differ from the
controller's) is a second M, C, G pass needed.

The loop takes named tuples: :class:`LoopPlant`, :class:`LoopReference`,
:class:`LoopController`, :class:`LoopEvents`, :class:`LoopLogs`.

The plain-Python engine in :mod:`armtrack.sim.simulator` is the reference this one is
tested against (``tests/sim/test_simulator.py``).
"""

from __future__ import annotations

import math
import sys
from typing import NamedTuple

import numpy as np
from numba import njit, typeof, types
from numba.core import event as nb_event
from numba.core.types import FunctionType

from armtrack import _jit  # noqa: F401  (a writable numba cache folder, before any @njit)
from armtrack.control._kernels import KERNEL_TYPE, compile_kernel
from armtrack.robots._kernels import (INTERNAL_KERNEL, Chain, WORK_BASE, cholesky_solve, chain_from_model, dynamics_terms,
                                      dynamics_terms_payload, forward_dynamics)
from armtrack.sim.plant import (EVENT_KINDS, VECTOR_EVENT_KINDS, disturbance_closed_form, friction_closed_form,
                                true_robot)

__all__ = ["run_compiled", "chain_of", "plant_state_slots", "stats_dict", "COMPILING_MESSAGE", "STATS"]

COMPILING_MESSAGE = "compiling the simulation kernels (first run only) …"

# The closed forms of sim/plant.py, compiled for per-joint scalars.
_friction = njit(**INTERNAL_KERNEL)(friction_closed_form)
_disturbance = njit(**INTERNAL_KERNEL)(disturbance_closed_form)

# Plant-state vector: one slot per scalar event kind, then n slots per vector kind, in the
# order of EVENT_KINDS (the one list of kinds). The loop applies an event by writing its
# value into its slots; it reads the parameters below from their slots.
_SCALAR_KINDS = tuple(k for k in EVENT_KINDS if k not in VECTOR_EVENT_KINDS)
_KF, _MP, _DSCALE, _CS, _VS = (_SCALAR_KINDS.index(k) for k in (
    "friction_coefficient", "payload_mass_kg", "disturbance_scale", "coulomb_scale", "viscous_scale"))


def plant_state_slots(kind: str, n: int) -> tuple[int, int]:
    """``(first slot, width)`` of event kind ``kind`` in the plant-state vector of an n-joint plant."""
    if kind in VECTOR_EVENT_KINDS:
        return len(_SCALAR_KINDS) + n * VECTOR_EVENT_KINDS.index(kind), n
    return _SCALAR_KINDS.index(kind), 1


class LoopPlant(NamedTuple):
    """The plant, its limits and the timing."""

    nominal: Chain          # the controller's model
    true: Chain             # the plant's links (the same object unless a link model error)
    same_links: bool        # true is nominal: the plant's terms follow from the nominal pass
    mp_nominal: float       # payload mass the controller's model assumes [kg]
    coulomb: np.ndarray     # (n,) Fc [N·m]
    viscous: np.ndarray     # (n,) Fv [N·m·s/rad]
    stribeck: float         # v_s [rad/s]
    dist_amp: np.ndarray    # (n,) A [N·m]
    dist_freq: np.ndarray   # (n,) ω [rad/s]
    dist_phase: np.ndarray  # (n,) φ [rad]
    effort: np.ndarray      # (n,) effort limits [N·m]
    saturate: bool
    lower: np.ndarray       # (n,) position bounds (limits widened by the divergence margin) [rad]
    upper: np.ndarray
    dt: float               # control period [s]
    substeps: int           # RK4 steps per control period


class LoopReference(NamedTuple):
    """The reference sampled once at every control instant, each (K, n)."""

    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray


class LoopController(NamedTuple):
    p: np.ndarray       # params_vector()
    state: np.ndarray   # advanced in place
    lam: np.ndarray     # (n,) Λ of the logged F


class LoopEvents(NamedTuple):
    """Timed changes of the plant state, sorted by step."""

    step: np.ndarray    # (m,) int64 control step at which each takes effect
    slot: np.ndarray    # (m,) int64 first slot in the plant-state vector
    width: np.ndarray   # (m,) int64 slots written (1, or n for a per-joint kind)
    value: np.ndarray   # (m, n) values (scalars in column 0)


class LoopLogs(NamedTuple):
    """Logs, preallocated once at the logging rate: row r holds control step r·every.

    With ``every > 1`` the loop also reduces every control step into ``stats`` (row r
    covers steps r·every … r·every + every − 1, see :data:`STATS`), so that the metrics
    stay computed at the control rate; ``stats`` has no rows otherwise.
    """

    every: int
    q: np.ndarray
    dq: np.ndarray
    tau: np.ndarray
    tau_command: np.ndarray
    saturated: np.ndarray
    f_true: np.ndarray
    f_hat: np.ndarray
    stats: np.ndarray       # (rows, len(STATS), n)
    counts: np.ndarray      # (rows, 2): control steps in the block, steps with any joint saturated
    prev_tau: np.ndarray    # (n,) applied torque of the previous control step


#: Per-block reductions at the control rate (``SimResult.control_stats``), per joint.
STATS = ("max_abs_e", "sum_e2", "sum_abs_e", "sum_tau2", "tv_tau_in", "tv_tau_within", "saturated",
         "max_abs_dq", "min_q", "max_q", "max_abs_f_err")
(_S_MAXE, _S_SE2, _S_SAE, _S_ST2, _S_TVIN, _S_TVW, _S_SAT, _S_MAXDQ, _S_QMIN, _S_QMAX, _S_MAXFE) = range(len(STATS))


_DSTEP_BASE = len(_SCALAR_KINDS)
_DSTEP_N = VECTOR_EVENT_KINDS.index("disturbance_step_nm")


@njit(**INTERNAL_KERNEL)  # allocates nothing; no Python wrapper (see robots/_kernels.py)
def _stage(fd, plant, t, q, v, tau, ps, tau_eff, acc, work):
    """RK4 stage: ddq of the true plant at (t, q, v) under the held torque ``tau``."""
    n = q.shape[0]
    od = _DSTEP_BASE + _DSTEP_N * n  # first slot of the step disturbance
    for i in range(n):
        f = _friction(ps[_KF], ps[_CS], ps[_VS], plant.coulomb[i], plant.viscous[i], plant.stribeck, v[i])
        d = _disturbance(ps[_DSCALE], plant.dist_amp[i], plant.dist_freq[i], plant.dist_phase[i], ps[od + i], t)
        tau_eff[i] = tau[i] - f - d
    fd(plant.true, q, v, tau_eff, ps[_MP], acc, work)


class Scratch(NamedTuple):
    """Work arrays of one run, allocated once (nothing is allocated per step)."""

    work: np.ndarray
    Mh: np.ndarray
    Ch: np.ndarray
    Gh: np.ndarray
    Mp: np.ndarray
    Cp: np.ndarray
    Gp: np.ndarray
    M: np.ndarray
    C: np.ndarray
    G: np.ndarray
    A: np.ndarray
    cmd: np.ndarray
    tau: np.ndarray
    fhat: np.ndarray
    bias: np.ndarray
    tau_eff: np.ndarray
    k1v: np.ndarray
    k2v: np.ndarray
    k3v: np.ndarray
    k4v: np.ndarray
    k2q: np.ndarray
    k3q: np.ndarray
    k4q: np.ndarray
    qs: np.ndarray
    vs: np.ndarray


def make_scratch(n: int) -> Scratch:
    mats = {"Mh", "Ch", "Mp", "Cp", "M", "C", "A"}
    return Scratch(*(np.zeros((n, WORK_BASE + n)) if f == "work" else np.zeros((n, n)) if f in mats else np.zeros(n)
                     for f in Scratch._fields))


@njit(**INTERNAL_KERNEL)  # allocates nothing; no Python wrapper (see robots/_kernels.py)
def _apply_events(events, ps, k, ev):
    """Write the values of the events due at step ``k`` into their plant-state slots."""
    while ev < events.step.shape[0] and events.step[ev] <= k:
        s0 = events.slot[ev]
        for i in range(events.width[ev]):
            ps[s0 + i] = events.value[ev, i]
        ev += 1
    return ev


@njit(**INTERNAL_KERNEL)  # allocates nothing; no Python wrapper (see robots/_kernels.py)
def _model(terms_payload, terms, plant, ps, q, dq, S):
    """M̂, Ĉ, Ĝ of the nominal model (for the controller) and M, C, G of the plant."""
    n = q.shape[0]
    terms_payload(plant.nominal, q, dq, plant.mp_nominal, S.Mh, S.Ch, S.Gh, S.Mp, S.Cp, S.Gp, S.work)
    if plant.same_links:  # the terms are linear in the payload mass
        dm = ps[_MP] - plant.mp_nominal
        for i in range(n):
            S.G[i] = S.Gh[i] + dm * S.Gp[i]
            for j in range(n):
                S.M[i, j] = S.Mh[i, j] + dm * S.Mp[i, j]
                S.C[i, j] = S.Ch[i, j] + dm * S.Cp[i, j]
    else:
        terms(plant.true, q, dq, ps[_MP], S.M, S.C, S.G, S.work)


@njit(**INTERNAL_KERNEL)  # allocates nothing; no Python wrapper (see robots/_kernels.py)
def _record(plant, ref, ctl, logs, ps, S, k, t, q, dq):
    """Saturate the command, evaluate friction + disturbance, log and reduce step ``k``."""
    n = q.shape[0]
    qd, dqd, ddqd = ref.q[k], ref.dq[k], ref.ddq[k]
    cmd, tau, fhat, bias = S.cmd, S.tau, S.fhat, S.bias
    M, C, G, Mh, Ch, Gh = S.M, S.C, S.G, S.Mh, S.Ch, S.Gh
    od = _DSTEP_BASE + _DSTEP_N * n  # first slot of the step disturbance
    every = logs.every
    stats = logs.stats.shape[0] > 0
    log = k % every == 0
    r = k // every
    for i in range(n):
        tau[i] = cmd[i]
        if plant.saturate:
            if tau[i] > plant.effort[i]:
                tau[i] = plant.effort[i]
            elif tau[i] < -plant.effort[i]:
                tau[i] = -plant.effort[i]
        # friction + disturbance now: in the logged F and in RK4's first stage
        bias[i] = _friction(ps[_KF], ps[_CS], ps[_VS], plant.coulomb[i], plant.viscous[i], plant.stribeck, dq[i])
        bias[i] += _disturbance(ps[_DSCALE], plant.dist_amp[i], plant.dist_freq[i], plant.dist_phase[i],
                                ps[od + i], t)
    if log or stats:
        any_sat = False
        for i in range(n):
            # at the effort limit, clipped here or already by the controller's tau_limit
            sat = plant.saturate and abs(cmd[i]) >= plant.effort[i]
            any_sat = any_sat or sat
            # True lumped unknown torque F = f + d + (M − M̂) ddq_r + (C − Ĉ) dq_r + (G − Ĝ).
            fi = bias[i] + G[i] - Gh[i]
            for j in range(n):
                ej = q[j] - qd[j]
                dej = dq[j] - dqd[j]
                fi += (M[i, j] - Mh[i, j]) * (ddqd[j] - ctl.lam[j] * dej)
                fi += (C[i, j] - Ch[i, j]) * (dqd[j] - ctl.lam[j] * ej)
            if log:
                logs.q[r, i] = q[i]
                logs.dq[r, i] = dq[i]
                logs.tau_command[r, i] = cmd[i]
                logs.tau[r, i] = tau[i]
                logs.saturated[r, i] = sat
                logs.f_hat[r, i] = fhat[i]
                logs.f_true[r, i] = fi
            if stats:
                st = logs.stats[r]
                e = q[i] - qd[i]
                ae = abs(e)
                dtau = abs(tau[i] - logs.prev_tau[i]) if k > 0 else 0.0
                fe = abs(fi - fhat[i])
                if log:  # first step of the block
                    st[_S_MAXE, i] = ae
                    st[_S_SE2, i] = e * e
                    st[_S_SAE, i] = ae
                    st[_S_ST2, i] = tau[i] * tau[i]
                    st[_S_TVIN, i] = dtau
                    st[_S_TVW, i] = 0.0
                    st[_S_SAT, i] = 1.0 if sat else 0.0
                    st[_S_MAXDQ, i] = abs(dq[i])
                    st[_S_QMIN, i] = q[i]
                    st[_S_QMAX, i] = q[i]
                    st[_S_MAXFE, i] = fe
                else:
                    st[_S_MAXE, i] = max(st[_S_MAXE, i], ae)
                    st[_S_SE2, i] += e * e
                    st[_S_SAE, i] += ae
                    st[_S_ST2, i] += tau[i] * tau[i]
                    st[_S_TVW, i] += dtau
                    st[_S_SAT, i] += 1.0 if sat else 0.0
                    st[_S_MAXDQ, i] = max(st[_S_MAXDQ, i], abs(dq[i]))
                    st[_S_QMIN, i] = min(st[_S_QMIN, i], q[i])
                    st[_S_QMAX, i] = max(st[_S_QMAX, i], q[i])
                    if fe > st[_S_MAXFE, i]:  # NaN (no estimate) stays NaN
                        st[_S_MAXFE, i] = fe
                logs.prev_tau[i] = tau[i]
        if stats:
            if log:
                logs.counts[r, 0] = 0.0
                logs.counts[r, 1] = 0.0
            logs.counts[r, 0] += 1.0
            logs.counts[r, 1] += 1.0 if any_sat else 0.0


@njit(**INTERNAL_KERNEL)  # allocates nothing; no Python wrapper (see robots/_kernels.py)
def _integrate(fd, plant, ps, S, t, q, dq):
    """Advance (q, dq) over one control period under the held torque (RK4, ``substeps``)."""
    n = q.shape[0]
    h = plant.dt / plant.substeps
    tau, k1v, k2v, k3v, k4v = S.tau, S.k1v, S.k2v, S.k3v, S.k4v
    k2q, k3q, k4q, qs, vs_ = S.k2q, S.k3q, S.k4q, S.qs, S.vs
    for s in range(plant.substeps):
        ts = t + s * h
        if s == 0:
            # first stage at (t, q, dq): ddq = M⁻¹ (τ − f − d − C dq − G) from the terms of _model
            for i in range(n):
                acc = tau[i] - S.bias[i] - S.G[i]
                for j in range(n):
                    acc -= S.C[i, j] * dq[j]
                    S.A[i, j] = S.M[i, j]
                k1v[i] = acc
            cholesky_solve(S.A[:, :], k1v, k1v)  # 'A' layout, as forward_dynamics calls it
        else:
            _stage(fd, plant, ts, q, dq, tau, ps, S.tau_eff, k1v, S.work)
        for i in range(n):
            qs[i] = q[i] + 0.5 * h * dq[i]
            k2q[i] = dq[i] + 0.5 * h * k1v[i]
            vs_[i] = k2q[i]
        _stage(fd, plant, ts + 0.5 * h, qs, vs_, tau, ps, S.tau_eff, k2v, S.work)
        for i in range(n):
            qs[i] = q[i] + 0.5 * h * k2q[i]
            k3q[i] = dq[i] + 0.5 * h * k2v[i]
            vs_[i] = k3q[i]
        _stage(fd, plant, ts + 0.5 * h, qs, vs_, tau, ps, S.tau_eff, k3v, S.work)
        for i in range(n):
            qs[i] = q[i] + h * k3q[i]
            k4q[i] = dq[i] + h * k3v[i]
            vs_[i] = k4q[i]
        _stage(fd, plant, ts + h, qs, vs_, tau, ps, S.tau_eff, k4v, S.work)
        for i in range(n):
            q[i] += (h / 6.0) * (dq[i] + 2.0 * k2q[i] + 2.0 * k3q[i] + k4q[i])
            dq[i] += (h / 6.0) * (k1v[i] + 2.0 * k2v[i] + 2.0 * k3v[i] + k4v[i])


@njit(**INTERNAL_KERNEL)  # allocates nothing; no Python wrapper (see robots/_kernels.py)
def _check(plant, q, dq):
    """``(status, joint)``: 1 non-finite state, 2 a position bound left, else ``(0, -1)``."""
    for i in range(q.shape[0]):
        if not (math.isfinite(q[i]) and math.isfinite(dq[i])):
            return 1, i
    for i in range(q.shape[0]):
        if q[i] < plant.lower[i] or q[i] > plant.upper[i]:
            return 2, i
    return 0, -1


@njit(cache=True, fastmath=False, nogil=True, _nrt=False, error_model="numpy")
def _loop(control, fd, terms_payload, terms, plant, ref, ctl, events, logs, ps, S, q, dq, k_start, k_end, ev):
    """Control steps ``k_start … k_end-1``; returns ``(k_next, status, joint, next event)``.

    status 0: fine; 1: non-finite state; 2: position limit left (``joint`` names it).
    ``q, dq`` are advanced in place, ``ps`` (the plant-state vector) follows the events.
    ``control`` is the controller's kernel as a first-class function
    (:data:`armtrack.control._kernels.KERNEL_TYPE`): the loop is compiled (and cached) once
    for every controller, built-in or a user's, and each kernel once on its own. Without
    the GIL: the loop touches no Python object, and a Dask worker runs its task in a
    thread beside its event loop, which otherwise fights the task for the GIL
    (benchmarks/bench_studies.py measures it). Without numba's reference counting, like
    the kernels: it allocates nothing, and counting the references of the reference rows
    it hands the controller costs atomic operations every step (``armtrack bench``).
    """
    n = q.shape[0]
    K = ref.q.shape[0]
    dt = plant.dt
    for k in range(k_start, k_end):
        ev = _apply_events(events, ps, k, ev)
        t = k * dt
        _model(terms_payload, terms, plant, ps, q, dq, S)
        for i in range(n):
            S.fhat[i] = np.nan
        control(t, dt, q, dq, ref.q[k], ref.dq[k], ref.ddq[k], S.Mh, S.Ch, S.Gh, ctl.p, ctl.state, S.cmd, S.fhat)
        _record(plant, ref, ctl, logs, ps, S, k, t, q, dq)
        if k == K - 1:
            return K, 0, -1, ev
        _integrate(fd, plant, ps, S, t, q, dq)
        status, joint = _check(plant, q, dq)
        if status != 0:
            return k + 1, status, joint, ev
    return k_end, 0, -1, ev


def _chain_type():
    n = 1  # a Chain's numba type does not depend on its number of joints
    z = np.zeros
    return typeof(Chain(z((n, 3, 3)), z((n, 3)), z((n, 3)), z(n), z((n, 3)), z((n, 3, 3)), z(3), 0, z(3), z(n),
                        z(n, np.bool_)))


#: The numba type of every :class:`~armtrack.robots._kernels.Chain` (of any robot).
CHAIN_TYPE = _chain_type()


def dynamics_signatures(chain_type):
    """``(kernel, signature)`` of the dynamics kernels the loop calls, for chains of ``chain_type``."""
    v, m, f = types.float64[::1], types.float64[:, ::1], types.float64
    return ((forward_dynamics, types.void(chain_type, v, v, v, f, v, m)),
            (dynamics_terms_payload, types.void(chain_type, v, v, f, m, m, v, m, m, v, m)),
            (dynamics_terms, types.void(chain_type, v, v, f, m, m, v, m)))


def _loop_entry(kernel, controller_name, args):
    """The compiled loop for these argument types, and the kernels it calls, compiled.

    The loop is called through its compiled overload's entry point with the controller's
    kernel typed as :data:`~armtrack.control._kernels.KERNEL_TYPE` and the dynamics kernels
    as first-class functions of their signatures too: a plain call would type a kernel as
    its own dispatcher, which numba compiles once per kernel and cannot cache. Calling the
    dynamics through function pointers also keeps them out of the loop's compiled library
    (numba optimises and generates machine code for a function together with everything it
    calls directly, so each caller of forward dynamics compiled it again).
    """
    dynamics = dynamics_signatures(typeof(args[0].nominal))
    with _jit.kernel_compile_settings():
        compile_kernel(kernel, controller_name)  # or load it from the cache
        sig = (KERNEL_TYPE,) + tuple(FunctionType(s) for _, s in dynamics) + tuple(typeof(a) for a in args)
        loop = _loop.compile(sig)
        for dispatcher, s in dynamics:
            dispatcher.compile(s.args)  # or load them from the cache
    return loop, tuple(d for d, _ in dynamics)


class _CompileNotice(nb_event.Listener):
    """Prints :data:`COMPILING_MESSAGE` when numba starts compiling (not on a cache load),
    once per process: a study or ``reproduce`` compiles each controller's kernel on its
    first run, and one line says all there is to say."""

    shown = False  # per process (class attribute): the notice is about this process's cache

    def on_start(self, event):
        if not _CompileNotice.shown:
            _CompileNotice.shown = True
            print(COMPILING_MESSAGE, file=sys.stderr, flush=True)

    def on_end(self, event):
        pass


def chain_of(robot):
    """The compiled-dynamics chain of ``robot`` (cached on the robot's base model)."""
    return chain_from_model(robot.base_model, robot.payload_joint_id, robot.payload_point, robot.gravity_vector)


def _f64(a) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float64)


def run_compiled(robot, controller, plant, ev_steps, t, qd, dqd, ddqd, q, dq, options, progress, chunk=2000):
    """Run the compiled loop; returns ``(logs dict, steps done, status, joint)``."""
    n, K = robot.dof, len(t)
    chain = chain_of(robot)
    real = true_robot(robot, plant)
    chain_true = chain if real is robot else chain_of(real)
    log_every = options.log_every
    rows = (K - 1) // log_every + 1
    logs = LoopLogs(log_every, *(np.zeros((rows, n)) for _ in range(4)), np.zeros((rows, n), np.bool_),
                    np.zeros((rows, n)), np.full((rows, n), np.nan),
                    np.zeros((rows if log_every > 1 else 0, len(STATS), n)), np.zeros((rows if log_every > 1 else 0, 2)),
                    np.zeros(n))
    kernel = controller.kernel()
    ctl = LoopController(_f64(controller.params_vector()), _f64(controller.init_state()),
                         _f64(np.broadcast_to(np.asarray(controller.lam, dtype=float), (n,))))
    ps0 = plant.initial_state(robot.payload_mass_kg)
    pstate = np.zeros(len(_SCALAR_KINDS) + n * len(VECTOR_EVENT_KINDS))
    for kind in EVENT_KINDS:
        s0, width = plant_state_slots(kind, n)
        pstate[s0:s0 + width] = getattr(ps0, kind)
    slots = [plant_state_slots(e.kind, n) for _, e in ev_steps]
    value = np.zeros((len(ev_steps), n))
    for row, (_, e) in zip(value, ev_steps):
        row[:] = e.value  # a scalar fills the row; its column 0 is what the loop reads
    events = LoopEvents(np.array([k for k, _ in ev_steps], dtype=np.int64),
                        np.array([s for s, _ in slots], dtype=np.int64),
                        np.array([w for _, w in slots], dtype=np.int64), value)
    lp = LoopPlant(
        chain, chain_true, chain_true is chain, float(robot.payload_mass_kg),
        _f64(plant.coulomb_nm), _f64(plant.viscous_nms), float(plant.stribeck_velocity),
        _f64(plant.disturbance_amplitude_nm), _f64(plant.disturbance_frequency_rad_s), _f64(plant.disturbance_phase_rad),
        _f64(robot.effort_limit), bool(plant.saturate),
        _f64(robot.position_lower - options.position_margin_rad), _f64(robot.position_upper + options.position_margin_rad),
        float(options.control_dt_s), int(options.substeps),
    )
    ref = LoopReference(*(_f64(a) for a in (qd, dqd, ddqd)))
    q, dq = _f64(q).copy(), _f64(dq).copy()
    k, ev, status, joint = 0, 0, 0, -1
    scratch = make_scratch(n)
    args = (lp, ref, ctl, events, logs, pstate, scratch, q, dq, 0, K, 0)
    with nb_event.install_listener("numba:compile", _CompileNotice()):
        loop, dynamics = _loop_entry(kernel, controller.name, args)
    while k < K:
        k_end = min(K, k + chunk) if progress is not None else K
        k, status, joint, ev = loop(kernel, *dynamics, lp, ref, ctl, events, logs, pstate, scratch, q, dq, k, k_end, ev)
        if progress is not None:
            progress(k / K)
        if status != 0:
            break
    names = ("q", "dq", "tau", "tau_command", "saturated", "f_true", "f_hat")
    out = {name: getattr(logs, name) for name in names}
    if log_every > 1:
        out["control_stats"] = stats_dict(logs.stats, logs.counts)
    return out, k, status, joint


def stats_dict(stats: np.ndarray, counts: np.ndarray) -> dict:
    """``SimResult.control_stats`` from the loop's arrays: one (rows, n) array per name of
    :data:`STATS`, plus ``count`` and ``any_saturated`` (rows,)."""
    d = {name: stats[:, i, :] for i, name in enumerate(STATS)}
    d["count"] = counts[:, 0]
    d["any_saturated"] = counts[:, 1]
    return d
