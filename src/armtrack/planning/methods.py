"""The planners' names, without importing scipy (scenario files validate against them)."""

#: The interpolating planners (the paper's three).
METHODS = ("cubic", "quintic", "bspline5")
#: Velocity profiles ``plan`` also takes, resting at every waypoint; not interpolators, so
#: not among the planners the studies, scenarios and the rectangle compare.
PROFILES = ("trapezoidal",)
#: The planner ``plan`` uses when none is named.
DEFAULT_METHOD = "bspline5"
