"""Names of the built-in robots, planners and controllers, without importing them (private).

The command line builds its parser (choices, help, defaults) from these tables, so that
``armtrack --help`` and the start of every command import neither Pinocchio, scipy,
numba nor matplotlib (start-up time); a command imports what it runs. The packages that
implement the names are the authorities; ``tests/test_catalog.py`` fails if a table here
differs from them (``robots.names()``, ``planning.METHODS``,
``control.names(builtin=True)``).
"""

from __future__ import annotations

__all__ = ["CONTROLLERS", "PAPER_CONTROLLERS", "PLANNERS", "ROBOTS"]

#: Built-in robots, sorted (``armtrack.robots.names()``).
ROBOTS = ("planar2", "puma560", "ur5")
#: Planners (``armtrack.planning.METHODS``, which is this tuple).
PLANNERS = ("cubic", "quintic", "bspline5")
#: Built-in controllers in the table order of docs/method.md §5 (``armtrack.control.names(builtin=True)``).
CONTROLLERS = ("pd", "ctc", "smc", "ntsm", "rbf", "afnnc")
#: The paper's four controllers, in the order ``compare`` runs and lists them first.
PAPER_CONTROLLERS = ("afnnc", "rbf", "ntsm", "smc")
