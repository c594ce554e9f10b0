"""The hydraulic arm on the paper's 2-DOF arm (issue 14): the linearization against central
differences, the zero-order hold against scipy in scaled units, the steady state against the
paper's gravity written here, the actuator sizing rule of the study, and a closed-loop run of
each design under every law."""

import math

import numpy as np
import pytest
from scipy.signal import cont2discrete

import ditsmpc
from ditsmpc import Arm2, HydraulicArm, Pendulums, simulate

MPA = 1e6


def paper_gravity(q):
    # Eq. (85) with the paper's values: g = 9.8, g1 = 15, g2 = 8.75.
    c12 = math.cos(q[0] + q[1])
    return np.array([15.0 * 9.8 * math.cos(q[0]) + 8.75 * 9.8 * c12, 8.75 * 9.8 * c12])


def sized(**kw):
    from ditsmpc.study_hydraulic import arm2_sizing

    sizes = arm2_sizing()
    sizes.update(kw)
    return HydraulicArm(Arm2(), **sizes)


def fd_check(p, s, u):
    a, b = p.jacobians(s, u)
    n = len(s)
    for j in range(n):
        h = 1e-6 * (1 + abs(s[j]))
        e = np.zeros(n)
        e[j] = h
        fd = (p.dynamics(s + e, u) - p.dynamics(s - e, u)) / (2 * h)
        np.testing.assert_allclose(a[:, j], fd, rtol=1e-6, atol=1e-6 * np.abs(a).max())
    for j in range(len(u)):
        h = 1e-6 * (1 + abs(u[j]))
        e = np.zeros(len(u))
        e[j] = h
        fd = (p.dynamics(s, u + e) - p.dynamics(s, u - e)) / (2 * h)
        np.testing.assert_allclose(b[:, j], fd, rtol=1e-6, atol=1e-6 * np.abs(b).max() + 1e-12)


def test_it_is_built_on_arm2_and_moves_as_json():
    p = sized(friction=[0.5, 0.2])
    assert type(p.rigid) is Arm2 and p.n_joints == 2 and p.n_states == 6 and p.kind == "hydraulic_arm2"
    assert ditsmpc.Plant.from_json(p.to_json()) == p
    np.testing.assert_array_equal(p.friction, [0.5, 0.2])
    with pytest.raises(ditsmpc.ParameterError, match="^rigid: .*Arm2 and Pendulums\\(1\\)"):
        HydraulicArm(Pendulums(2))
    with pytest.raises(ditsmpc.ParameterError, match=r"^bulk_modulus\[1\]"):
        HydraulicArm(Arm2(), bulk_modulus=[7e8, -1.0])
    with pytest.raises(ditsmpc.ShapeError, match="^displacement: expected shape \\(2,\\)"):
        HydraulicArm(Arm2(), displacement=[1e-5, 1e-5, 1e-5])


@pytest.mark.parametrize("u", [[0.4, -0.3], [0.02, 1.6], [-0.7, 0.1]])
def test_linearization_equals_central_differences(u):
    p = sized(friction=[0.7, 0.3])
    fd_check(p, np.array([0.3, -0.4, -0.8, 0.5, 2.5, -1.0]), np.array(u))
    fd_check(p, np.array([-1.0, 0.9, 1.2, -0.3, -6.0, 3.0]), np.array(u))


@pytest.mark.parametrize("tau", [[30.0, -12.0], [-150.0, 40.0], [1e5, -1e5]])
def test_linearization_with_the_pressure_loop_equals_central_differences(tau):
    p = sized(friction=[0.7, 0.3], pressure_loop=[150.0, 200.0])
    fd_check(p, np.array([0.3, -0.4, -0.8, 0.5, 2.5, -1.0]), np.array(tau))


@pytest.mark.parametrize("kw", [{}, {"bulk_modulus": 1e8}, {"supply_pressure": 2e6, "friction": 3.0},
                                {"pressure_loop": 300.0}])
def test_zoh_equals_scipy_in_scaled_units(kw):
    p = sized(**kw)
    s, u = p.equilibrium([0.4, -0.2])
    a, b = p.jacobians(s, u)
    ad, bd = p.discretize(s, u, 0.01)
    ref = cont2discrete((a, b, np.eye(6), np.zeros((6, 2))), 0.01, method="zoh")
    assert np.linalg.norm(ad - ref[0]) <= 1e-12 * np.linalg.norm(ref[0])
    assert np.linalg.norm(bd - ref[1]) <= 1e-12 * np.linalg.norm(ref[1])


@pytest.mark.parametrize("kw", [{}, {"pressure_loop": 100.0}])
def test_steady_state_carries_the_paper_gravity(kw):
    p = sized(**kw)
    q = np.array([0.4, -0.2])
    s, u = p.equilibrium(q)
    np.testing.assert_allclose(p.dynamics(s, u), 0.0, atol=1e-9)
    np.testing.assert_allclose(s[4:] * MPA, paper_gravity(q) / p.displacement, rtol=1e-13)
    # Held there, it stays (the plant's own RK4 over one second).
    x = s.copy()
    for _ in range(100):
        x = p.step(x, u, 0.01)
    np.testing.assert_allclose(x, s, atol=1e-8)


def test_the_study_sizes_each_actuator_against_its_joint_gravity_along_the_reference():
    from ditsmpc.study_hydraulic import AMPLITUDE, P_S0, TORQUE_MARGIN

    t = np.linspace(0.0, 2 * math.pi, 20001)
    g = np.array([paper_gravity([AMPLITUDE * math.sin(x), AMPLITUDE * math.cos(x)]) for x in t])
    peak = np.abs(g).max(axis=0)
    p = sized()
    np.testing.assert_allclose(P_S0 * p.displacement, TORQUE_MARGIN * peak, rtol=1e-6)
    d = HydraulicArm()
    scale = p.displacement / d.displacement[0]
    np.testing.assert_allclose(p.total_volume, d.total_volume[0] * scale, rtol=1e-14)
    np.testing.assert_allclose(p.area_gradient, d.area_gradient[0] * scale, rtol=1e-14)
    # The no-load speed C_d w x_max sqrt(P_s / rho) / D_m is the one-joint default's.
    speed = p.discharge_coefficient * p.area_gradient * p.spool_travel * np.sqrt(p.supply_pressure / p.density)
    ref = d.discharge_coefficient * d.area_gradient * d.spool_travel * np.sqrt(d.supply_pressure / d.density)
    np.testing.assert_allclose(speed / p.displacement, np.repeat(ref / d.displacement, 2), rtol=1e-14)


# (DITSMC and ADITSMC through the pressure loop, design (a)+(d), diverge on both plants: a result
# of the study, docs/COMPLIANCE.md.)
@pytest.mark.parametrize("law, design", [("ditsmpc", "rigid"), ("ditsmpc", "surface"), ("ditsmc", "surface"),
                                         ("aditsmc", "surface")])
def test_a_closed_loop_run_of_each_working_design_tracks(law, design):
    from ditsmpc.study_hydraulic import controller, scenario

    ctrl = controller(design, law, "arm2")
    run = simulate(ctrl, scenario(arm="arm2"), seed=3)
    assert run.success, run.message
    assert np.asarray(run.q).shape[1] == 2
    assert run.max_abs_error < 0.05


def test_the_negative_control_on_arm2_has_zeros_outside_the_unit_circle_and_diverges():
    from ditsmpc.study_hydraulic import controller, q_start, scenario

    full = controller("full", "ditsmpc", "arm2", bulk_modulus=1e8)
    assert np.abs(full.diagnostics(q_start("arm2"))["zero_dynamics"]).max() > 1.0
    run = simulate(full, scenario(arm="arm2"), seed=0)
    assert not run.success and "diverged" in run.message
