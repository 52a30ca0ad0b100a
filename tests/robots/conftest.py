import numpy as np
import pytest

import armtrack.robots as robots


@pytest.fixture(scope="session")
def all_robots():
    return {n: robots.load(n) for n in robots.names()}


def _random_q(robot, rng, margin=0.1):
    lo = np.maximum(robot.position_lower, -np.pi) + margin
    hi = np.minimum(robot.position_upper, np.pi) - margin
    return rng.uniform(lo, hi)


@pytest.fixture(scope="session")
def random_q():
    """random_q(robot, rng, margin=0.1) -> joint vector strictly inside the limits (and |q| < π)."""
    return _random_q
