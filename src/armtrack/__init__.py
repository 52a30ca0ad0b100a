"""armtrack: joint-space trajectory planning, manipulator simulation and adaptive tracking control.

Layers (data walks one way: each imports only those before it; docs/architecture.md,
checked by tests/test_layers.py): base (this package's own modules: ``errors``,
validation, files, the numba cache, ``docs``) ← ``robots`` (Pinocchio models, kinematics,
IK, self-collision) ← ``planning`` (cubic, quintic, quintic B-spline, time-optimal
timing, ROS export) and ``control`` (tracking controllers behind one protocol) ← ``sim``
(plant, simulator, results, metric functions) ← ``scenario`` (one run described,
validated, resolved, run) ← ``studies`` (sweeps, Monte Carlo draws, tuning, executors,
run stores) ← ``experiments`` (the rectangle benchmark, the paper's evaluation, its
claims) ← ``report`` (figures, pages, animations) ← ``cli`` (the ``armtrack`` command).
"""

from armtrack.errors import ArmtrackError, IKError, InputError, LimitError, PositionLimitError, SimulationError

__version__ = "0.1.0"

__all__ = ["ArmtrackError", "IKError", "InputError", "LimitError", "PositionLimitError", "SimulationError", "__version__"]
