"""The arms of "Beyond the paper: other arms": the paper's friction step and load change
(Sec. 3.3) on the PUMA 560, the UR5 and the Panda, as shipped scenario files
``<arm>_friction_step.toml`` and ``<arm>_load_change.toml``.

Each file scales the paper's events to its arm: the friction step multiplies every joint's
Coulomb and viscous friction by the paper's k_f 0.75 → 1.0 at 10 s; the load change steps
the payload within the arm's rated payload (:data:`RATED_PAYLOAD_KG`) at 5 s and back at
17 s. The reference is 5-B through 12 waypoints every 2 s (the paper's timing), inside
every joint's limits. Friction, disturbance and armature are our choices (the paper gives
no plant for these arms); each file says where its values come from.
"""

from __future__ import annotations

__all__ = ["ARMS", "RATED_PAYLOAD_KG", "EXPERIMENTS", "scenario_name"]

#: The arms, in the report's order.
ARMS = ("puma560", "ur5", "panda")

#: The makers' rated payloads [kg]: Unimation PUMA 560 2.5 kg, Universal Robots UR5 5 kg,
#: Franka Emika Panda 3 kg.
RATED_PAYLOAD_KG = {"puma560": 2.5, "ur5": 5.0, "panda": 3.0}

#: The paper's two control experiments, as each arm's scenario files name them.
EXPERIMENTS = ("friction_step", "load_change")


def scenario_name(arm: str, experiment: str) -> str:
    """The shipped scenario of ``experiment`` on ``arm`` (for ``builtin_scenario_path``)."""
    if arm not in ARMS:
        raise ValueError(f"arm: {arm!r} is not one of {', '.join(ARMS)}")
    if experiment not in EXPERIMENTS:
        raise ValueError(f"experiment: {experiment!r} is not one of {', '.join(EXPERIMENTS)}")
    return f"{arm}_{experiment}"
