"""One result type for a closed-loop time response (like python-control's TimeResponseData)."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from enum import Enum
from pathlib import Path
from typing import ClassVar

import numpy as np

__all__ = ["RunStatus", "SimResult"]


class RunStatus(str, Enum):
    """How a run ended.

    ``ok``: the run finished within the robot's limits. ``limits_exceeded``: it finished,
    but the applied torque was saturated on more than the allowed fraction of control steps
    on some joint, or a joint left its velocity or position limits (by less than the
    divergence margin); the result is not what a real arm would do. ``diverged``: the run
    stopped early (non-finite state, or a joint far outside its position limits).
    ``failed``: the run raised (a study keeps its error text); a simulation never returns
    it. The same four values are a run store's statuses.
    """

    OK = "ok"
    LIMITS_EXCEEDED = "limits_exceeded"
    DIVERGED = "diverged"
    FAILED = "failed"

    @property
    def is_failure(self) -> bool:
        """``diverged`` or ``failed``: what a study's failure rate counts (``limits_exceeded``
        runs finished; they are counted beside it)."""
        return self in (RunStatus.DIVERGED, RunStatus.FAILED)

    def __str__(self) -> str:
        return self.value

_ARRAYS = ("t", "q", "dq", "q_ref", "dq_ref", "ddq_ref", "tau", "tau_command", "saturated", "f_true", "f_hat")


@dataclass(frozen=True, eq=False)
class SimResult:
    """A logged closed-loop run, sampled at the control rate.

    Arrays are time-major: ``t`` has shape ``(k,)``; every other array ``(k, n)``.

    Attributes
    ----------
    t : time [s] of each control step (the state is logged before the step's torque acts)
    q, dq : joint position [rad] and velocity [rad/s]
    q_ref, dq_ref, ddq_ref : reference position, velocity, acceleration
    tau : torque applied to the plant after saturation [N·m]
    tau_command : torque the controller asked for [N·m]
    saturated : bool, where ``tau`` is at the effort limit (clipped by the plant, or already
        by the controller's own ``tau_limit``)
    f_true : true lumped unknown torque F (docs/method.md §5) [N·m]
    f_hat : the controller's estimate F̂ [N·m], all NaN for controllers without one
    controller : controller name
    joint_names : names of the joints
    events : list of ``{"time_s", "kind", "value"}`` dicts that fired during the run
    control_stats : dict or None
        With ``SimOptions.log_every > 1`` (the arrays above then hold every log_every-th
        control step): per-block reductions over every control step, for the metrics;
        each ``(rows, n)`` (``count``, ``any_saturated``: ``(rows,)``), row r covering the
        steps from ``t[r]`` up to the next row. None when every step is logged.
    status : RunStatus
        ``ok``, ``limits_exceeded`` or ``diverged``; ``message`` says why (time, joint, value)
    success : ``status is RunStatus.OK``
    """

    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    q_ref: np.ndarray
    dq_ref: np.ndarray
    ddq_ref: np.ndarray
    tau: np.ndarray
    tau_command: np.ndarray
    saturated: np.ndarray
    f_true: np.ndarray
    f_hat: np.ndarray
    controller: str = ""
    joint_names: tuple[str, ...] = ()
    events: tuple[dict, ...] = ()
    status: RunStatus = RunStatus.OK
    message: str = ""
    info: dict = field(default_factory=dict)
    control_stats: dict | None = field(default=None, repr=False)
    #: Temporary memory the metrics and figures of one run take beyond its logs, per
    #: sample and joint [bytes]: the tracking error and its absolute value, masked copies
    #: (measured with tracemalloc: 28.5; checked by ``tests/cli/test_cli_memory.py``).
    WORK_BYTES_PER_SAMPLE_JOINT: ClassVar[int] = 40
    #: Memory a command takes whatever the run's length [bytes]: a block of CSV text,
    #: the figure's raster and matplotlib's caches.
    WORK_BYTES_FIXED: ClassVar[int] = 24_000_000

    @staticmethod
    def nbytes_for(n_steps: int, n_dof: int, log_every: int = 1) -> int:
        """Bytes of the arrays of a run of ``n_steps`` control steps on ``n_dof`` joints:
        ``t`` and the reference's three arrays at the control rate, the six float logs and
        the saturation flags at the logging rate, and the per-block reductions
        (``control_stats``, 11 per joint and 2 more per row) when ``log_every > 1``."""
        K, n, L = int(n_steps) + 1, int(n_dof), int(log_every)
        rows = int(n_steps) // L + 1
        stats = rows * (11 * n + 2) * 8 if L > 1 else 0
        return K * (8 + 3 * 8 * n) + rows * (6 * 8 + 1) * n + stats

    def __post_init__(self):
        object.__setattr__(self, "status", RunStatus(self.status))

    @property
    def success(self) -> bool:
        """True only for a run that finished within the robot's limits."""
        return self.status is RunStatus.OK

    @property
    def completed(self) -> bool:
        """True if the run reached its end (``ok`` or ``limits_exceeded``)."""
        return self.status in (RunStatus.OK, RunStatus.LIMITS_EXCEEDED)

    @property
    def e(self) -> np.ndarray:
        """Tracking error ``q − q_ref`` [rad], shape ``(k, n)``."""
        return self.q - self.q_ref

    @property
    def n_dof(self) -> int:
        return self.q.shape[1]

    @property
    def has_estimate(self) -> bool:
        return bool(np.isfinite(self.f_hat).any())

    def __len__(self) -> int:
        return len(self.t)

    # -- persistence --------------------------------------------------------------------
    def csv_header(self) -> list[str]:
        cols = ["t"]
        for i in range(1, self.n_dof + 1):
            cols += [f"q{i}", f"dq{i}", f"q{i}_ref", f"dq{i}_ref", f"e{i}", f"tau{i}", f"f{i}", f"fhat{i}"]
        return cols

    def to_csv(self, path, *, block_rows: int = 4096, start: int = 0, stop: int | None = None,
               header: bool = True) -> Path:
        """Columns ``t`` then, per joint i = 1…n, ``q{i}, dq{i}, q{i}_ref, dq{i}_ref, e{i},
        tau{i}, f{i}, fhat{i}``; ``fhat{i}`` is empty for controllers without an estimate.
        Floats are written with 17 significant digits (exact round trip). The file is
        streamed ``block_rows`` rows at a time, so writing it takes little memory.

        ``start``, ``stop`` and ``header`` write a part: the samples ``start:stop``, with or
        without the header line. Every row is formatted on its own, so parts written one
        after the other make the same bytes as the whole file."""
        path = Path(path)
        n = self.n_dof
        stop = len(self.t) if stop is None else min(stop, len(self.t))
        row = ",".join(["%.17g"] * (1 + 8 * n)) + "\n"
        with path.open("w", encoding="utf-8", newline="\n") as fh:
            if header:
                fh.write(",".join(self.csv_header()) + "\n")
            for a in range(start, stop, block_rows):
                b = min(stop, a + block_rows)
                per_joint = np.stack([self.q[a:b], self.dq[a:b], self.q_ref[a:b], self.dq_ref[a:b],
                                      self.q[a:b] - self.q_ref[a:b], self.tau[a:b], self.f_true[a:b],
                                      self.f_hat[a:b]], axis=2)
                data = np.column_stack([self.t[a:b], per_joint.reshape(b - a, n * 8)])
                # One % per block, on Python floats: faster than one per row on numpy
                # scalars, same bytes. NaN (no estimate) becomes an empty field, as the column
                # contract says ("nan" cannot straddle two rows).
                fh.write(((row * (b - a)) % tuple(data.ravel().tolist())).replace("nan", ""))
        return path

    def decimated(self, max_samples: int = 50_000) -> "SimResult":
        """A view of at most about ``max_samples`` evenly strided samples (no copy), for plots."""
        step = max(1, -(-len(self.t) // max_samples))
        if step == 1:
            return self
        import dataclasses

        return dataclasses.replace(self, **{name: getattr(self, name)[::step] for name in _ARRAYS})

    def save(self, path) -> Path:
        """Save every array and the labels to a compressed ``.npz`` file."""
        path = Path(path)
        meta = dict(
            controller=self.controller,
            joint_names=list(self.joint_names),
            events=list(self.events),
            status=self.status.value,
            message=self.message,
            info=self.info,
        )
        np.savez_compressed(path, meta=np.array(json.dumps(meta)), **{k: getattr(self, k) for k in _ARRAYS})
        return path

    @classmethod
    def load(cls, path) -> "SimResult":
        with np.load(path, allow_pickle=False) as z:
            meta = json.loads(str(z["meta"]))
            arrays = {k: z[k] for k in _ARRAYS}
        meta["joint_names"] = tuple(meta["joint_names"])
        if "success" in meta:  # files written before the status enum
            meta["status"] = RunStatus.OK if meta.pop("success") else RunStatus.DIVERGED
        meta["events"] = tuple(meta["events"])
        return cls(**arrays, **meta)

    def truncated(self, k: int, *, message: str) -> "SimResult":
        """The first ``k`` samples, marked as a failed run with ``message``."""
        arrays = {name: getattr(self, name)[:k] for name in _ARRAYS}
        stats = None if self.control_stats is None else {n: v[:k] for n, v in self.control_stats.items()}
        return SimResult(
            **arrays,
            controller=self.controller,
            joint_names=self.joint_names,
            events=tuple(ev for ev in self.events if ev["time_s"] <= (arrays["t"][-1] if k else -np.inf)),
            status=RunStatus.DIVERGED,
            message=message,
            info=self.info,
            control_stats=stats,
        )
