"""The flexible-joint arm (issue 14): energy, the stiff limit against an independent rigid
integration with M + B, the linearization against central differences, the zero-order hold
against scipy, the plant's own substeps, bad input, and the sampling zeros that make the
link-position output a negative control (design (b))."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.linalg import eigvals
from scipy.signal import cont2discrete

import ditsmpc
from ditsmpc import Arm2, Controller, FlexibleJointArm, Pendulums, Scenario, Sinusoids, simulate


def flex_arm(stiffness=2e3, damping=0.0, **kw):
    return FlexibleJointArm(Arm2(), stiffness=stiffness, damping=damping, rotor_inertia=[0.4, 0.6], **kw)


def test_energy_of_links_rotors_and_springs_is_conserved_without_input_or_damping():
    p = flex_arm()
    s = np.array([0.3, -0.7, 0.35, -0.72, 0.5, -0.4, 1.0, 0.2])
    # Energy written out: the rigid arm's 1/2 q'M q' + P(q), the rotors, the springs.
    q, th, dq, dth = s.reshape(4, 2)
    e0 = Arm2().energy(np.concatenate([q, dq])) + 0.5 * dth @ (p.rotor_inertia * dth) + 0.5 * (th - q) @ (p.stiffness * (th - q))
    assert p.energy(s) == pytest.approx(e0, rel=1e-14)
    scale = 0.5 * dq @ p.mass_matrix(q) @ dq + 0.5 * dth @ (p.rotor_inertia * dth) + 0.5 * (th - q) @ (p.stiffness * (th - q))

    def drift(factor):
        x, worst, n_total = s.copy(), 0.0, 0
        for _ in range(1000):  # 10 s
            mu = 1 / p.rotor_inertia + np.trace(np.linalg.inv(p.mass_matrix(x[:2])))
            n = int(np.ceil(0.01 * np.sqrt(p.stiffness * mu).max() / 0.2)) * factor
            n_total += n
            x = p.step(x, np.zeros(2), 0.01, n)
            worst = max(worst, abs(p.energy(x) - e0))
        return worst, n_total

    # The stated bound: RK4 loses (omega h)^6 / 72 of an oscillator's energy per step, so with
    # omega h <= 0.2 the drift stays below n_substeps * 0.2^6 / 72 of the oscillating energy.
    own, n_total = drift(1)
    assert own <= n_total * 0.2**6 / 72 * scale, (own, n_total, scale)
    # And it is the integrator's: four times the substeps, 4^5 = 1024 times less (>= 500 asked).
    finer, _ = drift(4)
    assert finer * 500 < own, (own, finer)


def rigid_mb_trajectory(p, q0, torques, dt):
    """The rigid arm with M + B under the same piecewise-constant torque, by scipy (independent)."""
    b = p.rotor_inertia

    def f(_t, x, tau):
        q, dq = x[:2], x[2:]
        m = p.mass_matrix(q) + np.diag(b)
        ddq = np.linalg.solve(m, tau - p.coriolis(q, dq) @ dq - p.gravity(q))
        return np.concatenate([dq, ddq])

    x = np.concatenate([q0, np.zeros(2)])
    out = [x[:2]]
    for tau in torques:
        x = solve_ivp(f, (0.0, dt), x, args=(tau,), rtol=1e-12, atol=1e-13, method="DOP853").y[:, -1]
        out.append(x[:2])
    return np.array(out)


def test_stiff_limit_approaches_the_rigid_arm_with_m_plus_b():
    q0 = np.array([0.2, -0.5])
    dt, n = 0.01, 100
    t = np.arange(n) * dt
    g0 = Arm2().gravity(q0)
    torques = g0 + np.stack([5.0 * np.sin(3.0 * t), 2.0 * np.cos(2.0 * t) - 2.0], axis=1)
    errors = []
    for k in (1e3, 1e4, 1e5, 1e6):
        p = flex_arm(stiffness=k, damping=0.0)
        s, _ = p.equilibrium(q0)  # theta_0 = q_0 + K^-1 G(q_0)
        np.testing.assert_allclose(s[2:4], q0 + g0 / k, rtol=1e-15)
        qs = [s[:2]]
        for tau in torques:
            s = p.step(s, tau, dt)
            qs.append(s[:2])
        ref = rigid_mb_trajectory(p, q0, torques, dt)
        errors.append(np.abs(np.array(qs) - ref).max())
    assert all(b < a for a, b in zip(errors, errors[1:])), errors
    assert errors[-1] < 1e-4, errors


def test_linearization_equals_central_differences():
    for model in ("full", "rigid"):
        p = flex_arm(damping=0.8, deflection_damping=[0.3, 0.1], model=model)
        s = np.array([0.3, -0.7, 0.31, -0.68, 0.9, -1.3, 0.5, -1.1])
        u = np.array([12.0, -4.0])
        a, b = p.jacobians(s, u)  # the plant's own (model only changes the controller's)
        for j in range(8):
            h = 1e-6 * (1 + abs(s[j]))
            e = np.zeros(8)
            e[j] = h
            fd = (p.dynamics(s + e, u) - p.dynamics(s - e, u)) / (2 * h)
            np.testing.assert_allclose(a[:, j], fd, rtol=1e-6, atol=1e-6 * np.abs(a).max())
        for j in range(2):
            e = np.zeros(2)
            e[j] = 1e-6 * (1 + abs(u[j]))
            fd = (p.dynamics(s, u + e) - p.dynamics(s, u - e)) / (2 * e[j])
            np.testing.assert_allclose(b[:, j], fd, rtol=1e-6, atol=1e-12)


@pytest.mark.parametrize("stiffness", [1e2, 1e4, 1e6])
def test_zoh_of_the_full_model_equals_scipy(stiffness):
    p = flex_arm(stiffness=stiffness, damping=1.0)
    s, u = p.equilibrium([0.4, -0.9])
    a, b = p.jacobians(s, u)
    ad, bd = p.discretize(s, u, 0.01)
    ref = cont2discrete((a, b, np.eye(8), np.zeros((8, 2))), 0.01, method="zoh")
    assert np.linalg.norm(ad - ref[0]) <= 1e-12 * np.linalg.norm(ref[0])
    assert np.linalg.norm(bd - ref[1]) <= 1e-12 * np.linalg.norm(ref[1])


def test_the_plant_chooses_its_substeps_and_refuses_what_it_cannot_integrate():
    p = flex_arm(stiffness=1e5, damping=0.0)
    s, u = p.equilibrium([0.1, 0.2])
    s = s + np.array([0, 0, 1e-3, 0, 0, 0, 0, 0])
    # The plant's own count equals the explicit one at |lambda| h <= 0.2 (and more is closer).
    mu = 1 / p.rotor_inertia + np.trace(np.linalg.inv(p.mass_matrix(s[:2])))
    n = int(np.ceil(0.01 * np.sqrt(p.stiffness * mu).max() / 0.2))
    assert n > 1
    # Fewer are raised to the plant's count, more are taken as asked.
    np.testing.assert_array_equal(p.step(s, u, 0.01), p.step(s, u, 0.01, n))
    np.testing.assert_array_equal(p.step(s, u, 0.01, 1), p.step(s, u, 0.01, n))
    assert not np.array_equal(p.step(s, u, 0.01, 2 * n), p.step(s, u, 0.01, n))
    stiff = flex_arm(stiffness=1e14)
    with pytest.raises(ditsmpc.ParameterError, match=r"^Ts: .*fastest mode"):
        stiff.step(stiff.equilibrium([0.0, 0.0])[0], np.zeros(2), 1.0)
    sc = Scenario(Sinusoids([[(0.1, 1.0, 0.0)], [(0.1, 1.0, 0.0)]]), duration=2.0, Ts=1.0)
    with pytest.raises(ditsmpc.ParameterError, match=r"^Ts: .*fastest mode"):
        simulate(Controller.stable("ditsmpc", stiff, Ts=1.0), sc)


def test_bad_parameters_raise_parameter_error_naming_them():
    for kw, name in [({"stiffness": 0.0}, "stiffness"), ({"stiffness": [1e3, -1.0]}, r"stiffness\[1\]"),
                     ({"rotor_inertia": -1.0}, "rotor_inertia"), ({"damping": -0.1}, "damping"),
                     ({"stiffness": float("nan")}, "stiffness"), ({"model": "soft"}, "model"),
                     ({"stiffness": [1.0, 2.0, 3.0]}, "stiffness")]:
        with pytest.raises(ValueError, match=f"^{name}"):
            FlexibleJointArm(Arm2(), **kw)
    with pytest.raises(ditsmpc.ParameterError, match="^rigid"):
        FlexibleJointArm(Pendulums(2))


def test_it_moves_as_json_and_pickles_with_its_class():
    import pickle

    p = flex_arm(deflection_damping=0.5, model="rigid")
    back = pickle.loads(pickle.dumps(p))
    assert back == p and type(back) is FlexibleJointArm and back.model == "rigid"
    assert ditsmpc.Plant.from_json(p.to_json()) == p
    assert type(p.rigid) is Arm2 and p.n_states == 8 and p.kind == "flexible_arm2"
    np.testing.assert_array_equal(p.deflection_damping, [0.5, 0.5])


def link_zeros(a, b, kappa):
    """Invariant zeros of (A, B, C = [1, 0, kappa, 0]) from the Rosenbrock pencil (scipy)."""
    n = a.shape[0]
    c = np.zeros((1, n))
    c[0, 0], c[0, 2] = 1.0, kappa
    lhs = np.block([[a, b], [c, np.zeros((1, 1))]])
    rhs = np.block([[np.eye(n), np.zeros((n, 1))], [np.zeros((1, n + 1))]])
    z = eigvals(lhs, rhs)
    return z[np.isfinite(z)]


@pytest.mark.parametrize("stiffness,largest", [(1e2, 4.2), (1e4, 3.9), (1e5, 1.10)])
def test_link_output_has_sampling_zeros_outside_the_unit_circle(stiffness, largest):
    # The case: one joint, M = 10, B = 1, Ts = 0.01, kappa = 0.02, no gravity, no damping.
    p = FlexibleJointArm(Pendulums(1, inertia=10.0, coupling=0.0, gravity_torque=0.0),
                         stiffness=stiffness, damping=0.0, rotor_inertia=1.0)
    c = Controller.stable("ditsmpc", p, kappa=0.02, Ts=0.01)
    zd = np.asarray(c.diagnostics()["zero_dynamics"])
    a, b = p.discretize(np.zeros(4), np.zeros(1), 0.01)
    ref = link_zeros(a, b, 0.02)
    np.testing.assert_allclose(np.sort(np.abs(zd)), np.sort(np.abs(ref)), rtol=1e-6)
    assert np.abs(zd).max() == pytest.approx(largest, abs=0.05)


def test_negative_control_b_diverges_as_its_diagnostics_predict_and_the_surface_c_does_not():
    from ditsmpc.study_compliance import sliding_surface

    p = FlexibleJointArm(Pendulums(1, inertia=10.0, coupling=0.0, gravity_torque=9.8),
                         stiffness=1e3, damping=1.0, rotor_inertia=1.0)
    sc = Scenario(Sinusoids([[(0.3, 1.0, 0.0)]], offset=[0.2]), duration=3.0, torque_noise_sigma=0.05)
    full = Controller.stable("ditsmpc", p)
    assert np.abs(full.diagnostics()["zero_dynamics"]).max() > 1.0
    res = simulate(full, sc, seed=1)
    assert not res.success and "diverged" in res.message and np.isfinite(res.mse)
    # (c): an output of relative degree one designed in regular form; its zeros, computed here
    # from the Rosenbrock pencil, are inside the unit circle and equal the diagnostics'.
    s, u = p.equilibrium([0.2])
    a, b = p.discretize(s, u, 0.01)
    c = sliding_surface(a, b, np.array([1.0, 1e-2, 1e-3, 1e-5]))
    lhs = np.block([[a, b], [c, np.zeros((1, 1))]])
    rhs = np.block([[np.eye(4), np.zeros((4, 1))], [np.zeros((1, 5))]])
    ref = eigvals(lhs, rhs)
    ref = ref[np.isfinite(ref)]
    surface = Controller.stable("ditsmpc", p, output_matrix=c.tolist())
    zd = np.asarray(surface.diagnostics([0.2])["zero_dynamics"])
    np.testing.assert_allclose(np.sort(np.abs(zd)), np.sort(np.abs(ref)), rtol=1e-6)
    assert np.abs(zd).max() < 1.0
    assert simulate(surface, sc, seed=1).success
