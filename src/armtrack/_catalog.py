"""Names of the built-in robots, planners and controllers, without importing them (private).

The command line builds its parser (choices, help, defaults) from these tables, so that
``armtrack --help`` and the start of every command import neither Pinocchio, scipy,
numba nor matplotlib (start-up time); a command imports what it runs. The packages that
implement the robots and planners are the authorities for them; ``tests/test_catalog.py``
fails if a table here differs (``robots.names()``, ``planning.METHODS``). For the
controllers this table is the registration itself (``BUILTIN_CONTROLLERS``).
"""

from __future__ import annotations

__all__ = ["BUILTIN_CONTROLLERS", "CONTROLLERS", "PAPER_CONTROLLERS", "PLANNERS", "ROBOTS"]

#: Built-in robots, sorted (``armtrack.robots.names()``).
ROBOTS = ("planar2", "puma560", "ur5")
#: Planners (``armtrack.planning.METHODS``, which is this tuple).
PLANNERS = ("cubic", "quintic", "bspline5")
#: The built-in controllers, one line each, in the table order of docs/method.md §5: name,
#: module of ``armtrack.control``, and in it the class, the kernel and the parameter layout
#: (``None``: no own parameters). ``armtrack.control.registry`` registers exactly these, so
#: a new built-in controller is its module plus one line here.
BUILTIN_CONTROLLERS = (
    ("pd", "classical", "PD", "pd_kernel", "PD_LAYOUT"),
    ("ctc", "classical", "CTC", "ctc_kernel", None),
    ("smc", "classical", "SMC", "smc_kernel", None),
    ("ntsm", "ntsm", "NTSM", "ntsm_kernel", "LAYOUT"),
    ("rbf", "rbf", "RBF", "rbf_kernel", "LAYOUT"),
    ("afnnc", "afnnc", "AFNNC", "afnnc_kernel", "LAYOUT"),
)
#: Their names (``armtrack.control.names(builtin=True)``).
CONTROLLERS = tuple(row[0] for row in BUILTIN_CONTROLLERS)
#: The paper's four controllers, in the order ``compare`` runs and lists them first.
PAPER_CONTROLLERS = ("afnnc", "rbf", "ntsm", "smc")
