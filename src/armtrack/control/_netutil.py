"""Helpers shared by the learning controllers (``rbf``, ``afnnc``)."""

from __future__ import annotations

import numpy as np

from dataclasses import dataclass

from armtrack._validate import check_choice, check_int, check_scalar
from armtrack.control.base import ControllerBase
from armtrack.errors import InputError, InputTypeError

#: Network inputs: name -> (kernel code, input dimension as a function of n)
INPUT_MODES = {"q_dq": 0, "e_de": 1, "s": 2}
CENTRE_RULES = ("2b-8", "b-4", "0.5b-2")
W_INITS = ("zeros", "tens", "random")


def input_dim(inputs: str, n: int) -> int:
    """Input dimension n1 for an input mode: 2n for ``q_dq``/``e_de``, n for ``s``."""
    return n if inputs == "s" else 2 * n


def network_input(inputs: str, lam, q, dq, qd, dqd) -> np.ndarray:
    """The network input ``x`` (shape (n1,)) for an input mode."""
    if inputs == "q_dq":
        return np.concatenate([q, dq])
    if inputs == "e_de":
        return np.concatenate([q - qd, dq - dqd])
    return (dq - dqd) + lam * (q - qd)


def centre_rule(rule: str, m: int) -> np.ndarray:
    """Centres ``c_b`` for b = 1..m by the paper's Table 2 rules ``2b-8``, ``b-4``, ``0.5b-2``."""
    check_choice(rule, "c_init", CENTRE_RULES)
    b = np.arange(1, m + 1, dtype=np.float64)
    if rule == "2b-8":
        return 2.0 * b - 8.0
    if rule == "b-4":
        return b - 4.0
    return 0.5 * b - 2.0


def initial_weights(w_init: str, n: int, m: int, seed: int) -> np.ndarray:
    """Ŵ(0), shape (n, m): all 0, all 10, or uniform [0, 10] from ``seed``."""
    if w_init == "zeros":
        return np.zeros((n, m))
    if w_init == "tens":
        return np.full((n, m), 10.0)
    return np.random.default_rng(seed).uniform(0.0, 10.0, size=(n, m))


def check_seed(seed) -> int:
    """A seed is a non-negative int."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
        raise InputTypeError(f"seed: must be a non-negative integer, got {seed!r}")
    return check_int(int(seed), "seed", ge=0)


def check_sign(value) -> float:
    """``adaptation_sign`` is +1 or −1."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputTypeError(f"adaptation_sign: must be 1.0 or -1.0, got {value!r}") from None
    if v not in (1.0, -1.0) or isinstance(value, bool):
        raise InputError(f"adaptation_sign: must be 1.0 or -1.0, got {value!r}")
    return v


@dataclass(frozen=True, eq=False)
class LearningControllerBase(ControllerBase):
    """Fields and checks the two network controllers share (``rbf``, ``afnnc``).

    Parameters
    ----------
    inputs : {"q_dq", "e_de", "s"}
        Network input: ``[q; dq]`` (default, n1 = 2n), ``[e; de]`` (n1 = 2n) or ``s`` (n1 = n).
    c_init : {"2b-8", "b-4", "0.5b-2"}
        Centre rule in the node/rule index b (paper Table 2), the same for every input.
    gamma_w : float
        Γ_w > 0, weight adaptation gain. Default 1e5.
    w_init : {"zeros", "tens", "random"}
        Ŵ(0): all 0, all 10, or uniform [0, 10] drawn from ``seed``.
    seed : int
        Seed for ``w_init="random"``. Default 0.
    leakage : float
        σ-modification ϱ ≥ 0. Default 0 (off).
    adaptation_sign : float
        Verification only: −1 flips every adaptive law (destabilising). Default +1.
    """

    inputs: str = "q_dq"
    c_init: str = "b-4"
    gamma_w: float = 1e5
    w_init: str = "zeros"
    seed: int = 0
    leakage: float = 0.0
    adaptation_sign: float = 1.0

    def __post_init__(self) -> None:
        super().__post_init__()
        check_choice(self.inputs, "inputs", tuple(INPUT_MODES))
        check_choice(self.c_init, "c_init", CENTRE_RULES)
        self._set("gamma_w", check_scalar(self.gamma_w, "gamma_w", gt=0.0))
        check_choice(self.w_init, "w_init", W_INITS)
        self._set("seed", check_seed(self.seed))
        self._set("leakage", check_scalar(self.leakage, "leakage", ge=0.0))
        self._set("adaptation_sign", check_sign(self.adaptation_sign))

    @property
    def has_estimate(self) -> bool:
        return True

    @property
    def n1(self) -> int:
        """Input dimension."""
        return input_dim(self.inputs, self.n_dof)
