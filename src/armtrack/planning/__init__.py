"""Joint-space trajectory planning (docs/method.md §2): ``plan(times, waypoints, method)``;
minimum-time timing under velocity, acceleration and jerk limits: ``plan_time_optimal``
(docs/time_optimal.md); straight-line Cartesian moves: ``plan_cartesian``
(:mod:`armtrack.planning.cartesian`); tool
waypoint files with orientation: ``read_tool_waypoints`` (:mod:`armtrack.planning.poses`)."""

from armtrack._lazy import attach
from armtrack.planning.methods import DEFAULT_METHOD, METHODS, PROFILES

__all__ = [
    "DEFAULT_METHOD",
    "METHODS",
    "PROFILES",
    "Trajectory",
    "TrajectoryMeasures",
    "TrajectorySample",
    "TimeOptimalInfo",
    "plan_time_optimal",
    "allocate_times",
    "heuristic_via_slopes",
    "plan",
    "plan_within_velocity",
    "plan_cartesian",
    "read_tool_waypoints",
]

# The planners import scipy (and plan_cartesian Pinocchio): each name is imported on first
# use, so that the names of the planners are known without them.
__getattr__, __dir__ = attach(__name__, {
    "allocate_times": "planners", "heuristic_via_slopes": "planners", "plan": "planners",
    "TimeOptimalInfo": "time_optimal", "plan_time_optimal": "time_optimal",
    "plan_within_velocity": "timing",
    "Trajectory": "trajectory", "TrajectoryMeasures": "trajectory", "TrajectorySample": "trajectory",
    "plan_cartesian": "cartesian", "read_tool_waypoints": "poses",
})
