"""Joint-space trajectory planning (docs/method.md §2): ``plan(times, waypoints, method)``;
minimum-time timing under velocity, acceleration and jerk limits: ``plan_time_optimal``
(docs/time_optimal.md); straight-line Cartesian moves: ``plan_cartesian``
(:mod:`armtrack.planning.cartesian`, imported on first use: it needs Pinocchio); tool
waypoint files with orientation: ``read_tool_waypoints`` (:mod:`armtrack.planning.poses`)."""

from armtrack.planning.planners import METHODS, PROFILES, allocate_times, heuristic_via_slopes, plan
from armtrack.planning.time_optimal import TimeOptimalInfo, plan_time_optimal
from armtrack.planning.timing import plan_within_velocity
from armtrack.planning.trajectory import Trajectory, TrajectoryMeasures, TrajectorySample

__all__ = [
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

_LAZY = {"plan_cartesian": "armtrack.planning.cartesian", "read_tool_waypoints": "armtrack.planning.poses"}


def __getattr__(name):
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'armtrack.planning' has no attribute {name!r}")
