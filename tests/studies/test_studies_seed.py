"""``monte_carlo.seed`` decides the plants a sweep draws: two sweeps that differ only in it
simulate different plants (and keep their own run ids); the same seed gives the same plants."""

import copy
import dataclasses

import numpy as np
from conftest import mc_sweep

from armtrack.scenario import parse_scenario, resolve
from armtrack.sim.plant import true_robot
from armtrack.studies import Sweep


def _with_seed(seed: int) -> Sweep:
    d = copy.deepcopy(mc_sweep(samples=3))
    d["monte_carlo"]["seed"] = seed
    return Sweep.from_dict(d)


def _plant_of(spec):
    """What the run simulates: its resolved plant, initial state and true link masses."""
    sc = resolve(parse_scenario(spec.scenario_dict))
    masses = [Y.mass for Y in true_robot(sc.robot, sc.plant).base_model.inertias[1:]]
    return sc.plant, sc.q0, np.array(masses)


def test_sweeps_differing_only_in_the_seed_draw_different_plants():
    a, b, a2 = _with_seed(11), _with_seed(12), _with_seed(11)
    assert a.hash != b.hash
    for di in range(a.n_draws):
        da, db = a.draw(di), b.draw(di)
        assert da.keys() == db.keys() and len(da) == 6
        for k in da:  # every drawn parameter changes with the seed
            assert not np.array_equal(da[k], db[k]), k
        sa, sb, sa2 = (s.spec("afnnc", 0, di) for s in (a, b, a2))
        assert sa.run_id != sb.run_id and sa.run_id == sa2.run_id
        pa, qa, ma = _plant_of(sa)
        pb, qb, mb = _plant_of(sb)
        pa2, qa2, ma2 = _plant_of(sa2)
        assert not np.array_equal(pa.coulomb_nm, pb.coulomb_nm)
        assert pa.payload_mass_kg != pb.payload_mass_kg
        assert not np.array_equal(pa.disturbance_amplitude_nm, pb.disturbance_amplitude_nm)
        assert not np.array_equal(ma, mb) and not np.array_equal(qa, qb)
        # the same seed: the same plant, to the bit
        np.testing.assert_array_equal(pa.coulomb_nm, pa2.coulomb_nm)
        np.testing.assert_array_equal(ma, ma2)
        np.testing.assert_array_equal(qa, qa2)
        for f in dataclasses.fields(pa):
            np.testing.assert_array_equal(getattr(pa, f.name), getattr(pa2, f.name), err_msg=f.name)
