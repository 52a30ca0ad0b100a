"""armtrack: joint-space trajectory planning, manipulator simulation and adaptive tracking control.

Layers (data walks one way): ``robots`` (Pinocchio models, kinematics, IK) ←
``planning`` (cubic, quintic, quintic B-spline) and ``control`` (tracking controllers)
← ``sim`` (plant, simulator, metrics) ← ``experiments`` ← ``report`` / ``cli``.
"""

from armtrack.errors import ArmtrackError, IKError, InputError, LimitError, PositionLimitError, SimulationError

__version__ = "0.1.0"

__all__ = ["ArmtrackError", "IKError", "InputError", "LimitError", "PositionLimitError", "SimulationError", "__version__"]
