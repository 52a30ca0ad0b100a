"""Exception types shared by every layer.

Every error a user can cause is a ``ValueError`` or ``TypeError`` subclass so that
callers who do not know armtrack can still catch it; the CLI turns any
:class:`ArmtrackError` into one readable line and exit status 2, except
:class:`InfrastructureError` (a lost machine, not the user's mistake), which gives exit 1.
"""

from __future__ import annotations


class ArmtrackError(Exception):
    """Base class of every error armtrack raises on purpose."""


class InputError(ArmtrackError, ValueError):
    """A value given by the caller is invalid (names the argument, index and value)."""


class InputTypeError(ArmtrackError, TypeError):
    """A value given by the caller has the wrong type."""


class IKError(InputError):
    """Inverse kinematics did not reach its target (names the target and the residual)."""


class LimitError(InputError):
    """A trajectory or waypoint exceeds a robot's joint limits (names joint and time)."""


class PositionLimitError(LimitError):
    """A planned curve leaves a joint's position limits.

    Attributes
    ----------
    fact : str
        The message without its hint (what happened: joint, time, value, limit).
    joint : int
        The joint (0-based) that goes furthest beyond its limit.
    time_s, value_rad, limit_rad : float
        When it reaches its extremum [s], the extremum [rad] and the limit it passes [rad].
    """

    def __init__(self, fact: str, hint: str = "", *, joint: int, time_s: float, value_rad: float, limit_rad: float):
        super().__init__(f"{fact}; {hint}" if hint else fact)
        self.fact, self.hint = fact, hint
        self.joint, self.time_s, self.value_rad, self.limit_rad = joint, time_s, value_rad, limit_rad

    def __reduce__(self):  # picklable (process pools send errors back)
        return _position_limit_error, (self.fact, self.hint, self.joint, self.time_s, self.value_rad, self.limit_rad)


def _position_limit_error(fact, hint, joint, time_s, value_rad, limit_rad):
    return PositionLimitError(fact, hint, joint=joint, time_s=time_s, value_rad=value_rad, limit_rad=limit_rad)


class SimulationError(ArmtrackError, RuntimeError):
    """A simulation stopped early; ``partial`` holds what was logged until then."""

    def __init__(self, message: str, partial=None):
        super().__init__(message)
        self.partial = partial


class InfrastructureError(ArmtrackError, RuntimeError):
    """A study lost the processes it ran on (a worker, the pool, the scheduler): not the
    user's mistake and not a controller's failure; the command line exits 1. Nothing lost
    is stored, and the same command resumes.

    Attributes
    ----------
    cause : str, what was lost
    remaining : int, runs still to do
    """

    def __init__(self, message: str, *, cause: str = "", remaining: int = 0):
        super().__init__(message)
        self.cause = cause
        self.remaining = remaining

    def __reduce__(self):  # keeps its attributes through pickling (process pools, Dask)
        return (_infrastructure_error, (str(self), self.cause, self.remaining))


def _infrastructure_error(message: str, cause: str, remaining: int) -> InfrastructureError:
    return InfrastructureError(message, cause=cause, remaining=remaining)
