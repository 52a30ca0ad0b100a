"""Every study of the reproduction (full and quick) loads: each base scenario's and each
grid value's reference stays inside the robot's position limits (a sweep checks them at
load), with no allow_limit_violation anywhere."""

import json

import pytest

from armtrack.experiments.reproduce import Settings, study_definitions
from armtrack.studies import Sweep


@pytest.mark.parametrize("quick", [False, True])
def test_every_reproduction_study_keeps_its_references_inside_the_limits(quick):
    for name, d in study_definitions(Settings(quick=quick)).items():
        sweep = Sweep.from_dict(d)
        assert len(sweep) > 0, name
        assert "allow_limit_violation" not in json.dumps(sweep.normalized()), name
