"""The hydraulic arm (issue 14): steady states against the model's closed form, the flow law at
and beyond the supply limit (no root of a negative number; leaving the range is reported), the
linearization against central differences, the zero-order hold against scipy, the inner
pressure loop, bad input, and the sampling zeros that make design (b) a negative control."""

import pickle

import numpy as np
import pytest
from scipy.linalg import eigvals
from scipy.signal import cont2discrete

import ditsmpc
from ditsmpc import Controller, HydraulicArm, Pendulums, Scenario, Sinusoids, simulate

MPA = 1e6


def valve_coefficient(p):
    return p.discharge_coefficient[0] * p.area_gradient[0] * p.spool_travel[0] / np.sqrt(p.density[0])


def run(p, s, u, seconds, dt=0.01):
    for _ in range(int(round(seconds / dt))):
        s = p.step(s, u, dt)
    return s


@pytest.mark.parametrize("u", [0.5, -0.3, 1.0, 1.7])
def test_steady_speed_for_a_constant_valve_command_equals_the_closed_form(u):
    # No gravity, viscous friction B_v: at steady speed w, D_m P_L = B_v w and
    # k u sqrt(P_s - sign(u) P_L) = C_tl P_L + D_m w, a quadratic in w (u saturated at 1).
    bv = 2.0
    p = HydraulicArm(Pendulums(1, inertia=2.0, coupling=0.0, gravity_torque=0.0), friction=bv, leakage=1e-12)
    k, dm, ctl, ps = valve_coefficient(p), p.displacement[0], p.leakage[0], p.supply_pressure[0]
    us = min(abs(u), 1.0)
    a, b = ctl * bv / dm + dm, bv / dm
    w = (-(k * us) ** 2 * b + np.sqrt((k * us) ** 4 * b**2 + 4 * a**2 * (k * us) ** 2 * ps)) / (2 * a**2)
    w *= np.sign(u)
    s = run(p, np.zeros(3), np.array([u]), 20.0)
    assert s[1] == pytest.approx(w, rel=1e-9)
    assert s[2] * MPA == pytest.approx(bv * w / dm, rel=1e-9)
    np.testing.assert_allclose(p.dynamics(s, [u])[1:], 0.0, atol=1e-9)


def test_blocked_actuator_settles_at_the_pressure_where_the_valve_feeds_the_leakage():
    # The valve fully open against a link that cannot move (a huge inertia, no gravity): P_L
    # rises towards the supply limit and settles where k sqrt(P_s - P_L) = C_tl P_L; the root's
    # argument goes to 0 without the model taking the root of a negative number.
    p = HydraulicArm(Pendulums(1, inertia=1e12, coupling=0.0, gravity_torque=0.0), leakage=1e-13)
    k, ctl, ps = valve_coefficient(p), p.leakage[0], p.supply_pressure[0]
    # k^2 (P_s - x) = C_tl^2 x^2.
    x = (-(k**2) + np.sqrt(k**4 + 4 * ctl**2 * k**2 * ps)) / (2 * ctl**2)
    s = run(p, np.zeros(3), np.array([1.0]), 2.0)
    assert np.all(np.isfinite(s)) and s[2] * MPA <= ps
    assert s[2] * MPA == pytest.approx(x, rel=1e-6)
    # At and beyond the limit the dynamics stay finite and the valve passes no flow.
    c = 4 * p.bulk_modulus[0] / p.total_volume[0]
    for pl in (ps, 1.2 * ps, -1.2 * ps):
        for u in (-1.0, 1.0):
            if np.sign(u) * pl <= 0:
                continue
            f = p.dynamics([0.0, 0.0, pl / MPA], [u])
            assert f[2] == pytest.approx(c * (-ctl * pl) / MPA, rel=1e-14)


def test_a_state_that_leaves_the_pressure_range_is_reported_never_a_nan():
    p = HydraulicArm()
    # The load drives the actuator backwards against the open valve: the pressure is pumped
    # past the supply.
    with pytest.raises(ditsmpc.ModelError, match="left the model's range"):
        p.step([0.0, -5.0, 9.9], [1.0], 0.01)
    # A closed loop on a supply too weak to carry gravity (0.5 MPa for 0.98 MPa): the link
    # falls, the run ends with success = False and a message, its metrics finite.
    weak = HydraulicArm(supply_pressure=5e5, pressure_loop=200.0, model="rigid")
    sc = Scenario(Sinusoids([[(0.3, 1.0, 0.0)]]), duration=3.0)
    res = simulate(Controller.stable("ditsmpc", weak), sc, seed=0)
    assert not res.success and "diverged" in res.message and np.isfinite(res.mse)


def fd_check(p, s, u):
    a, b = p.jacobians(s, u)
    for j in range(3):
        h = 1e-6 * (1 + abs(s[j]))
        e = np.zeros(3)
        e[j] = h
        fd = (p.dynamics(s + e, u) - p.dynamics(s - e, u)) / (2 * h)
        np.testing.assert_allclose(a[:, j], fd, rtol=1e-6, atol=1e-6 * np.abs(a).max())
    h = 1e-6 * (1 + abs(u[0]))
    fd = (p.dynamics(s, u + h) - p.dynamics(s, u - h)) / (2 * h)
    np.testing.assert_allclose(b[:, 0], fd, rtol=1e-6, atol=1e-6 * np.abs(b).max() + 1e-12)


@pytest.mark.parametrize("u", [0.4, -0.3, 0.02, 1.6])
def test_linearization_equals_central_differences_away_from_the_kink(u):
    p = HydraulicArm(friction=0.7)
    fd_check(p, np.array([0.3, -0.8, 2.5]), np.array([u]))
    fd_check(p, np.array([-1.0, 1.2, -6.0]), np.array([u]))


@pytest.mark.parametrize("tau", [30.0, -12.0, 3000.0])
def test_linearization_with_the_pressure_loop_equals_central_differences(tau):
    p = HydraulicArm(friction=0.7, pressure_loop=150.0)
    fd_check(p, np.array([0.3, -0.8, 2.5]), np.array([tau]))


def test_at_the_kink_the_linearization_takes_the_mean_of_the_one_sided_gains():
    p = HydraulicArm()
    s = np.array([0.0, 0.0, 4.0])
    _, b = p.jacobians(s, [0.0])
    h = 1e-7
    right = (p.dynamics(s, [h]) - p.dynamics(s, [0.0]))[2] / h
    left = (p.dynamics(s, [0.0]) - p.dynamics(s, [-h]))[2] / h
    assert right != pytest.approx(left, rel=0.1)
    assert b[2, 0] == pytest.approx(0.5 * (left + right), rel=1e-6)


@pytest.mark.parametrize("kw", [{}, {"bulk_modulus": 1e8}, {"supply_pressure": 2e6, "friction": 3.0},
                                {"pressure_loop": 300.0}])
def test_zoh_of_the_full_model_equals_scipy_in_scaled_units(kw):
    # The state holds the load pressure in MPa (the scaled unit: in Pa the matrices would span
    # 1e-10 to 1e13).
    p = HydraulicArm(**kw)
    s, u = p.equilibrium([0.4])
    a, b = p.jacobians(s, u)
    ad, bd = p.discretize(s, u, 0.01)
    ref = cont2discrete((a, b, np.eye(3), np.zeros((3, 1))), 0.01, method="zoh")
    assert np.linalg.norm(ad - ref[0]) <= 1e-12 * np.linalg.norm(ref[0])
    assert np.linalg.norm(bd - ref[1]) <= 1e-12 * np.linalg.norm(ref[1])


def test_the_pressure_loop_makes_the_torque_follow_its_command():
    # Unsaturated, P_L' = omega_p (tau / D_m - P_L) exactly, whatever the link does.
    wp = 150.0
    p = HydraulicArm(pressure_loop=wp, friction=0.5)
    s = np.array([0.2, 0.7, 1.5])
    tau = 25.0
    f = p.dynamics(s, [tau])
    assert f[2] == pytest.approx(wp * (tau / p.displacement[0] - s[2] * MPA) / MPA, rel=1e-12)
    # Saturated (a torque the supply cannot give), the valve is fully open.
    full = HydraulicArm(friction=0.5)
    np.testing.assert_array_equal(p.dynamics(s, [1e4]), full.dynamics(s, [1.0]))


def test_equilibrium_is_at_rest():
    for kw in ({}, {"pressure_loop": 100.0}):
        p = HydraulicArm(**kw)
        s, u = p.equilibrium([0.4])
        np.testing.assert_allclose(p.dynamics(s, u), 0.0, atol=1e-9)
        assert s[2] * MPA == pytest.approx(9.8 * np.cos(0.4) / p.displacement[0], rel=1e-14)


def test_energy_is_links_plus_oil_and_its_rate_is_the_valve_power_minus_the_losses():
    p = HydraulicArm(friction=0.3)
    s, u = np.array([0.3, 0.4, 2.0]), np.array([0.2])
    pl = s[2] * MPA
    c = 4 * p.bulk_modulus[0] / p.total_volume[0]
    rigid = p.rigid
    e = rigid.energy(s[:2]) + pl**2 / (2 * c)
    assert p.energy(s) == pytest.approx(e, rel=1e-14)
    # d/dt E = Q_L P_L - C_tl P_L^2 - B_v q'^2, with Q_L from the flow law written here.
    flow = valve_coefficient(p) * u[0] * np.sqrt(p.supply_pressure[0] - pl)
    rate = flow * pl - p.leakage[0] * pl**2 - p.friction[0] * s[1] ** 2
    h = 1e-6
    de = (p.energy(s + h * p.dynamics(s, u)) - p.energy(s - h * p.dynamics(s, u))) / (2 * h)
    assert de == pytest.approx(rate, rel=1e-6)


NAMES = ["displacement", "total_volume", "bulk_modulus", "supply_pressure", "discharge_coefficient",
         "area_gradient", "spool_travel", "density"]


def test_bad_parameters_raise_parameter_error_naming_them():
    for name in NAMES:
        for bad in (0.0, -1.0, float("nan")):
            with pytest.raises(ditsmpc.ParameterError, match=f"^{name}"):
                HydraulicArm(**{name: bad})
    for name in ("leakage", "friction", "pressure_loop"):
        with pytest.raises(ditsmpc.ParameterError, match=f"^{name}"):
            HydraulicArm(**{name: -1.0})
    with pytest.raises(ditsmpc.ParameterError, match="^model"):
        HydraulicArm(model="soft")
    with pytest.raises(ditsmpc.ParameterError, match="^model.*pressure_loop"):
        HydraulicArm(model="rigid")
    with pytest.raises(ditsmpc.ParameterError, match="^rigid"):
        HydraulicArm(Pendulums(3))
    with pytest.raises(ValueError, match="^bulk_modulus"):
        HydraulicArm(bulk_modulus=[1e9, 1e9])


def test_it_moves_as_json_and_pickles_with_its_class():
    p = HydraulicArm(bulk_modulus=3e8, pressure_loop=80.0, model="rigid")
    back = pickle.loads(pickle.dumps(p))
    assert back == p and type(back) is HydraulicArm and back.model == "rigid"
    assert ditsmpc.Plant.from_json(p.to_json()) == p
    assert type(p.rigid) is Pendulums and p.n_states == 3 and p.kind == "hydraulic_pendulums"
    np.testing.assert_array_equal(p.bulk_modulus, [3e8])


def test_negative_control_b_diverges_as_its_diagnostics_predict_and_the_surface_c_does_not():
    from ditsmpc.batch import monte_carlo
    from ditsmpc.study_hydraulic import SURFACE_WEIGHTS, controller, q_start, scenario

    # Aerated oil (beta_e = 1e8 Pa): the law on the full model with the link output.
    full = controller("full", bulk_modulus=1e8)
    assert np.abs(full.diagnostics(q_start())["zero_dynamics"]).max() > 1.0
    res = monte_carlo(full, scenario(), 10, progress=False)
    assert res.divergence_rate == 1.0
    one = simulate(full, scenario(), seed=0)
    assert not one.success and "diverged" in one.message and np.isfinite(one.mse)
    # (c): the regular-form surface; its zeros from the Rosenbrock pencil (scipy) are inside the
    # unit circle and equal the diagnostics'; no seed diverges.
    surface = controller("surface", bulk_modulus=1e8)
    p = surface.plant
    s, u = p.equilibrium(q_start())
    a, b = p.discretize(s, u, 0.01)
    from ditsmpc.study_compliance import sliding_surface

    c = sliding_surface(a, b, np.array(SURFACE_WEIGHTS))
    lhs = np.block([[a, b], [c, np.zeros((1, 1))]])
    rhs = np.block([[np.eye(3), np.zeros((3, 1))], [np.zeros((1, 4))]])
    ref = eigvals(lhs, rhs)
    ref = ref[np.isfinite(ref)]
    zd = np.asarray(surface.diagnostics(q_start())["zero_dynamics"])
    np.testing.assert_allclose(np.sort(np.abs(zd)), np.sort(np.abs(ref)), rtol=1e-6)
    assert np.abs(zd).max() < 1.0
    assert monte_carlo(surface, scenario(), 10, progress=False).divergence_rate == 0.0


def test_the_plant_chooses_its_substeps_and_refuses_what_it_cannot_integrate():
    p = HydraulicArm(friction=0.5, pressure_loop=50.0)
    s, u = np.array([0.2, 0.3, 1.0]), np.array([10.0])
    # The stated bound, written out: omega_h + (4 beta_e / V_t)(C_tl + g_p) + B_v / J + omega_p,
    # g_p the full-open valve's flow-pressure gain 1 % of P_s from the limit.
    c = 4 * p.bulk_modulus[0] / p.total_volume[0]
    mu = np.trace(np.linalg.inv(p.mass_matrix(s[:1])))
    g_p = valve_coefficient(p) / (2 * np.sqrt(0.01 * p.supply_pressure[0]))
    rho = np.sqrt(c * p.displacement[0] ** 2 * mu) + c * (p.leakage[0] + g_p) + p.friction[0] * mu + p.pressure_loop[0]
    n = int(np.ceil(0.01 * rho / 0.2))
    assert n > 1
    np.testing.assert_array_equal(p.step(s, u, 0.01), p.step(s, u, 0.01, n))
    np.testing.assert_array_equal(p.step(s, u, 0.01, 1), p.step(s, u, 0.01, n))
    assert not np.array_equal(p.step(s, u, 0.01, n + 1), p.step(s, u, 0.01, n))
    stiff = HydraulicArm(bulk_modulus=1e20)
    with pytest.raises(ditsmpc.ParameterError, match=r"^Ts: .*fastest mode"):
        stiff.step(stiff.equilibrium([0.0])[0], [0.0], 0.01)
