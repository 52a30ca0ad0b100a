"""Structural properties of the dynamics and kinematics of every built-in robot."""

import dataclasses

import numpy as np
import pinocchio as pin
import pytest

import armtrack.robots as robots

NAMES = ["planar2", "ur5", "puma560"]


@pytest.mark.parametrize("name", NAMES)
def test_mass_matrix_spd_and_skew(name, all_robots, random_q):
    rob = all_robots[name]
    rng = np.random.default_rng(2)
    h = 1e-6
    for _ in range(10):
        q = random_q(rob, rng)
        dq = rng.uniform(-2, 2, rob.dof)
        M = rob.mass_matrix(q)
        assert M.shape == (rob.dof, rob.dof) and M.dtype == np.float64
        # Independent of CRBA: column j of M is RNEA with unit acceleration j, minus gravity.
        # Its symmetry is then a real check (mass_matrix itself symmetrises CRBA's triangle).
        g = rob.gravity(q)
        cols = np.column_stack([rob.inverse_dynamics(q, np.zeros(rob.dof), e) - g for e in np.eye(rob.dof)])
        np.testing.assert_allclose(cols, M, atol=1e-10 * max(1.0, np.abs(M).max()))
        np.testing.assert_allclose(cols, cols.T, atol=1e-10 * max(1.0, np.abs(M).max()))
        assert np.linalg.eigvalsh(M).min() > 0
        Mdot = (rob.mass_matrix(q + h * dq) - rob.mass_matrix(q - h * dq)) / (2 * h)
        N = Mdot - 2 * rob.coriolis_matrix(q, dq)
        scale = max(1.0, np.abs(Mdot).max())
        np.testing.assert_allclose(N + N.T, 0.0, atol=1e-7 * scale)


@pytest.mark.parametrize("name", NAMES)
def test_inverse_forward_dynamics_consistent(name, all_robots, random_q):
    rob = all_robots[name]
    rng = np.random.default_rng(3)
    for _ in range(10):
        q = random_q(rob, rng)
        dq = rng.uniform(-2, 2, rob.dof)
        ddq = rng.normal(size=rob.dof)
        tau = rob.inverse_dynamics(q, dq, ddq)
        M, C, G = rob.mass_matrix(q), rob.coriolis_matrix(q, dq), rob.gravity(q)
        np.testing.assert_allclose(tau, M @ ddq + C @ dq + G, atol=1e-9)
        np.testing.assert_allclose(rob.nonlinear_effects(q, dq), C @ dq + G, atol=1e-9)
        np.testing.assert_allclose(rob.forward_dynamics(q, dq, tau), ddq, atol=1e-8)
        np.testing.assert_allclose(rob.inverse_dynamics(q, np.zeros(rob.dof), np.zeros(rob.dof)), G, atol=1e-10)


@pytest.mark.parametrize("name", NAMES)
def test_jacobian_against_finite_differences(name, all_robots, random_q):
    rob = all_robots[name]
    rng = np.random.default_rng(4)
    h = 1e-6
    for _ in range(5):
        q = random_q(rob, rng)
        J = rob.jacobian(q)
        assert J.shape == (6, rob.dof)
        for k in range(rob.dof):
            e = np.zeros(rob.dof)
            e[k] = h
            Tp, Tm = rob.fk(q + e), rob.fk(q - e)
            np.testing.assert_allclose(J[:3, k], (Tp[:3, 3] - Tm[:3, 3]) / (2 * h), atol=1e-8)
            w = pin.log3(Tp[:3, :3] @ Tm[:3, :3].T) / (2 * h)
            np.testing.assert_allclose(J[3:, k], w, atol=1e-8)


def test_gravity_does_work_against_potential(all_robots, random_q):
    """G = dV/dq with V = sum m g z_com: check by finite differences of pin's potential energy."""
    for rob in all_robots.values():
        rng = np.random.default_rng(5)
        q = random_q(rob, rng)
        h = 1e-6
        data = rob.model.createData()
        V = lambda x: pin.computePotentialEnergy(rob.model, data, x)  # noqa: E731
        num = np.array([(V(q + h * e) - V(q - h * e)) / (2 * h) for e in np.eye(rob.dof)])
        np.testing.assert_allclose(rob.gravity(q), num, atol=1e-6)


def _dh(theta, d, a, alpha):
    ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
    return np.array([[ct, -st * ca, st * sa, a * ct], [st, ct * ca, -ct * sa, a * st], [0, sa, ca, d], [0, 0, 0, 1]])


UR5_DH = dict(d=[0.089159, 0, 0, 0.10915, 0.09465, 0.0823], a=[0, -0.425, -0.39225, 0, 0, 0],
              alpha=[np.pi / 2, 0, 0, np.pi / 2, -np.pi / 2, 0])
PUMA_DH = dict(d=[0, 0, 0.15005, 0.4318, 0, 0], a=[0, 0.4318, 0.0203, 0, 0, 0],
               alpha=[np.pi / 2, 0, -np.pi / 2, np.pi / 2, -np.pi / 2, 0])


@pytest.mark.parametrize("name,dh", [("ur5", UR5_DH), ("puma560", PUMA_DH)])
def test_fk_matches_dh_product(name, dh, all_robots, random_q):
    rob = all_robots[name]
    rng = np.random.default_rng(6)
    for q in [np.zeros(6)] + [random_q(rob, rng) for _ in range(5)]:
        T = np.eye(4)
        for i in range(6):
            T = T @ _dh(q[i], dh["d"][i], dh["a"][i], dh["alpha"][i])
        np.testing.assert_allclose(rob.fk(q), T, atol=1e-12)


def test_ur5_fk_zero_closed_form(all_robots, random_q):
    T = all_robots["ur5"].fk(np.zeros(6))
    d1, a2, a3, d4, d5, d6 = 0.089159, -0.425, -0.39225, 0.10915, 0.09465, 0.0823
    np.testing.assert_allclose(T[:3, 3], [a2 + a3, -(d4 + d6), d1 - d5], atol=1e-12)
    np.testing.assert_allclose(T[:3, :3], [[1, 0, 0], [0, 0, -1], [0, 1, 0]], atol=1e-12)


def test_ur5_published_masses(all_robots, random_q):
    rob = all_robots["ur5"]
    masses = [rob.base_model.inertias[i].mass for i in range(1, 7)]
    np.testing.assert_allclose(masses, [3.7, 8.393, 2.275, 1.219, 1.219, 0.1879])
    # upper-arm CoM (0.2125, 0, 0.11336) in DH frame 2 -> at q=0 in base frame
    data = rob.model.createData()
    pin.forwardKinematics(rob.model, data, np.zeros(6))
    c2 = data.oMi[2].act(rob.base_model.inertias[2].lever)
    A2 = _dh(0, 0, -0.425, 0)
    T1 = _dh(0, 0.089159, 0, np.pi / 2)
    expected = (T1 @ A2 @ np.array([0.2125, 0, 0.11336, 1.0]))[:3]
    np.testing.assert_allclose(c2, expected, atol=1e-12)


def test_puma560_gravity_load_matches_toolbox(all_robots, random_q):
    """Corke's toolbox: p560.gravload(qz) = [0, 37.4837, 0.2489, 0, 0, 0] N·m (link side)."""
    G = all_robots["puma560"].gravity(np.zeros(6))
    np.testing.assert_allclose(G, [0, 37.4837, 0.2489, 0, 0, 0], atol=1e-3)
    assert all_robots["puma560"].base_model.inertias[1].mass == 0.0


def test_results_are_new_arrays_and_robot_is_immutable(all_robots, random_q):
    rob = all_robots["ur5"]
    q = np.full(6, 0.1)
    M = rob.mass_matrix(q)
    M[:] = 0
    assert rob.mass_matrix(q)[0, 0] > 0
    T = rob.fk(q)
    T2 = rob.fk(q + 0.1)
    assert not np.allclose(T, T2)
    with pytest.raises(ValueError):
        rob.position_upper[0] = 1.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        rob.payload_mass_kg = 3.0
    assert rob.position_lower.dtype == np.float64 and rob.effort_limit.shape == (6,)


def test_names_and_table():
    assert robots.names() == ["panda", "planar2", "puma560", "ur5"]
    table = robots.builtin_table()
    assert [(n, d) for n, d, _ in table] == [("panda", 7), ("planar2", 2), ("puma560", 6), ("ur5", 6)]
    assert all(isinstance(s, str) and s for _, _, s in table)
    for n in robots.names():
        assert robots.load(n).source


@pytest.mark.parametrize("name", NAMES)
def test_payload_is_tool_point_mass(name, all_robots, random_q):
    """G(q; m) - G(q; 0) = J_p(q)ᵀ (0, 0, m g) and M(q; m) - M(q; 0) = m J_pᵀ J_p."""
    rob = all_robots[name]
    empty, loaded = rob.with_payload(0.0), rob.with_payload(1.7)
    rng = np.random.default_rng(7)
    for _ in range(5):
        q = random_q(rob, rng)
        Jp = rob.jacobian(q)[:3]
        np.testing.assert_allclose(loaded.gravity(q) - empty.gravity(q), Jp.T @ np.array([0, 0, 1.7 * 9.81]), atol=1e-10)
        np.testing.assert_allclose(loaded.mass_matrix(q) - empty.mass_matrix(q), 1.7 * Jp.T @ Jp, atol=1e-10)


def test_pickle_round_trip(all_robots):
    import pickle

    rob = all_robots["puma560"].with_payload(0.5)
    clone = pickle.loads(pickle.dumps(rob))
    q = np.linspace(-0.5, 0.5, 6)
    np.testing.assert_array_equal(clone.mass_matrix(q), rob.mass_matrix(q))
    assert clone.payload_mass_kg == 0.5 and clone.source == rob.source
