"""Joint-space trajectory planning (docs/method.md §2): ``plan(times, waypoints, method)``;
minimum-time timing under velocity, acceleration and jerk limits: ``plan_time_optimal``
(docs/time_optimal.md)."""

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
]
