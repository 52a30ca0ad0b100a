"""Closed-loop simulation: plant, simulator, result type, metrics."""

from armtrack.sim import metrics
from armtrack.sim.plant import EVENT_KINDS, VECTOR_EVENT_KINDS, Event, PlantSpec, PlantState
from armtrack.sim.result import RunStatus, SimResult
from armtrack.sim.simulator import SimOptions, simulate, warm_up

__all__ = ["EVENT_KINDS", "VECTOR_EVENT_KINDS", "Event", "PlantSpec", "PlantState", "RunStatus", "SimOptions",
           "SimResult", "metrics", "simulate", "warm_up"]
