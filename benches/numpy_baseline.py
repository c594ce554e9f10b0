"""Plain NumPy/SciPy baseline of the closed loop: 2-DOF arm + discrete sliding-mode laws.

This is the benchmark BASELINE for the Rust package ``ditsmpc``. It is written the way
a researcher would write the paper's MATLAB code: one Python loop over the control
steps, ``np.linalg.solve`` for every linear system, ``scipy.linalg.expm`` for the
zero-order hold, and the DITSMPC gain built from dense block matrices every step.
It is meant to be clear and plainly correct, not fast.

Paper: J. Xu, Z. Sui, F. Xu, Sensors 2025, 25(5), 1351 (see /work/shared/paper/EQUATIONS.md).

Conventions (shared with the Rust package):
  * plant  M(q) qdd + C(q, dq) dq + G(q) = tau + d, with the factor 2 in M11;
  * state  s = [q1, q2, dq1, dq2]; classical RK4, torque held over Ts, ``substeps``
    RK4 steps of Ts/substeps each;
  * linear model in absolute coordinates, s(k+1) = A s(k) + B u(k) + D(k), obtained by
    ZOH of the analytic Jacobians at an equilibrium (q*, dq = 0, tau = G(q*));
  * output y = q + kappa dq  (kappa = 0 is the paper's y = q);
  * the delay estimate C D(k-1) = y(k) - y_pred, where y_pred = CA s(k-1) + CB u(k-1)
    used the model of step k-1.

The switching parameters ``reach_rate`` and ``reach_gain`` of the "reaching" variant
of DITSMC are not in the paper; the defaults below (10 1/s and 1e-3) are choices of
this baseline, which keep the law h(k+1) = (1 - reach_rate Ts) h(k) - reach_gain Ts
sign(h(k)) contractive (reach_rate Ts < 1).
"""

import math
import time

import numpy as np
import scipy.linalg


# --------------------------------------------------------------------------------------
# Plant: two-link arm (eqs. 1, 83-85), parameters of the paper
# --------------------------------------------------------------------------------------

ARM2 = dict(v=13.33, q01=8.98, q02=8.75, g=9.8, g1=15.0, g2=8.75)


def mass_matrix(q, p=ARM2):
    c2 = math.cos(q[1])
    m11 = p["v"] + p["q01"] + 2.0 * p["q02"] * c2
    m12 = p["q01"] + p["q02"] * c2
    m22 = p["q01"]
    return np.array([[m11, m12], [m12, m22]])


def coriolis_matrix(q, dq, p=ARM2):
    s2 = math.sin(q[1])
    q02 = p["q02"]
    return np.array([
        [-q02 * dq[1] * s2, -q02 * (dq[0] + dq[1]) * s2],
        [q02 * dq[0] * s2, 0.0],
    ])


def gravity(q, p=ARM2):
    g, g1, g2 = p["g"], p["g1"], p["g2"]
    c12 = math.cos(q[0] + q[1])
    return np.array([g1 * g * math.cos(q[0]) + g2 * g * c12, g2 * g * c12])


def potential_energy(q, p=ARM2):
    """P(q) with G = dP/dq (used only for the energy check)."""
    g, g1, g2 = p["g"], p["g1"], p["g2"]
    return g1 * g * math.sin(q[0]) + g2 * g * math.sin(q[0] + q[1])


def accel(s, tau, p=ARM2):
    """qdd = M^-1 (tau - C dq - G)."""
    q, dq = s[:2], s[2:]
    M = mass_matrix(q, p)
    rhs = tau - coriolis_matrix(q, dq, p) @ dq - gravity(q, p)
    return np.linalg.solve(M, rhs)


def state_derivative(s, tau, p=ARM2):
    return np.concatenate([s[2:], accel(s, tau, p)])


def rk4_step(s, tau, dt, p=ARM2):
    k1 = state_derivative(s, tau, p)
    k2 = state_derivative(s + 0.5 * dt * k1, tau, p)
    k3 = state_derivative(s + 0.5 * dt * k2, tau, p)
    k4 = state_derivative(s + dt * k3, tau, p)
    return s + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def integrate(s, tau, Ts, substeps=1, p=ARM2):
    """Advance the plant by one sampling period with the torque held constant."""
    dt = Ts / substeps
    for _ in range(substeps):
        s = rk4_step(s, tau, dt, p)
    return s


# --------------------------------------------------------------------------------------
# Analytic Jacobians and ZOH discretisation (eqs. 2-7)
# --------------------------------------------------------------------------------------

def continuous_jacobians(s, tau, p=ARM2):
    """Al = d j / d s and Bl = d j / d tau of j(s, tau) = [dq; qdd], analytic.

    With qdd = M^-1 (tau - c - G), c = C(q, dq) dq:
      d qdd / d q_k  = M^-1 (-dM/dq_k qdd - dc/dq_k - dG/dq_k)
      d qdd / d dq   = -M^-1 dc/d dq
      d qdd / d tau  = M^-1
    """
    q, dq = s[:2], s[2:]
    q02 = p["q02"]
    g, g1, g2 = p["g"], p["g1"], p["g2"]
    s2, c2 = math.sin(q[1]), math.cos(q[1])
    s1, s12 = math.sin(q[0]), math.sin(q[0] + q[1])

    M = mass_matrix(q, p)
    qdd = accel(s, tau, p)

    # c = [-q02 sin q2 (2 dq1 dq2 + dq2^2),  q02 sin q2 dq1^2]
    dc_dq1 = np.zeros(2)
    dc_dq2 = q02 * c2 * np.array([-(2.0 * dq[0] * dq[1] + dq[1] ** 2), dq[0] ** 2])
    dc_ddq = q02 * s2 * np.array([
        [-2.0 * dq[1], -2.0 * (dq[0] + dq[1])],
        [2.0 * dq[0], 0.0],
    ])

    dM_dq1 = np.zeros((2, 2))
    dM_dq2 = -q02 * s2 * np.array([[2.0, 1.0], [1.0, 0.0]])

    dG_dq1 = np.array([-g1 * g * s1 - g2 * g * s12, -g2 * g * s12])
    dG_dq2 = np.array([-g2 * g * s12, -g2 * g * s12])

    dqdd_dq = np.zeros((2, 2))
    dqdd_dq[:, 0] = np.linalg.solve(M, -dM_dq1 @ qdd - dc_dq1 - dG_dq1)
    dqdd_dq[:, 1] = np.linalg.solve(M, -dM_dq2 @ qdd - dc_dq2 - dG_dq2)
    dqdd_ddq = -np.linalg.solve(M, dc_ddq)
    Minv = np.linalg.solve(M, np.eye(2))

    Al = np.zeros((4, 4))
    Al[0:2, 2:4] = np.eye(2)
    Al[2:4, 0:2] = dqdd_dq
    Al[2:4, 2:4] = dqdd_ddq
    Bl = np.zeros((4, 2))
    Bl[2:4, :] = Minv
    return Al, Bl


def zoh(Al, Bl, Ts):
    """A = exp(Al Ts), B = int_0^Ts exp(Al t) dt Bl, via expm of the augmented matrix."""
    n, m = Bl.shape
    aug = np.zeros((n + m, n + m))
    aug[:n, :n] = Al
    aug[:n, n:] = Bl
    E = scipy.linalg.expm(aug * Ts)
    return E[:n, :n], E[:n, n:]


def output_model(q_lin, Ts, kappa, p=ARM2):
    """CA, CB of the ZOH model linearised at the equilibrium (q_lin, 0, G(q_lin))."""
    s_lin = np.array([q_lin[0], q_lin[1], 0.0, 0.0])
    tau_lin = gravity(q_lin, p)
    Al, Bl = continuous_jacobians(s_lin, tau_lin, p)
    A, B = zoh(Al, Bl, Ts)
    Cout = np.hstack([np.eye(2), kappa * np.eye(2)])
    return Cout @ A, Cout @ B


# --------------------------------------------------------------------------------------
# Reference trajectory
# --------------------------------------------------------------------------------------

def reference(reference_terms, t):
    """q_r(t), dq_r(t); reference_terms[i] is a list of (a, w, phi) for joint i."""
    qr = np.zeros(len(reference_terms))
    dqr = np.zeros(len(reference_terms))
    for i, terms in enumerate(reference_terms):
        for (a, w, phi) in terms:
            qr[i] += a * math.sin(w * t + phi)
            dqr[i] += a * w * math.cos(w * t + phi)
    return qr, dqr


# --------------------------------------------------------------------------------------
# DITSMPC gain (eqs. 66-74), dense, as printed
# --------------------------------------------------------------------------------------

def ditsmpc_correction(CB, h, innovation, lambda1, Y, N):
    """u_mp = V (-(Phi^T Phi + Y I)^-1 Phi^T (Psi h + Gamma Xi_hat)), V = [I 0 ... 0]."""
    n = CB.shape[0]
    Phi = np.zeros((n * N, n * N))
    Gamma = np.zeros((n * N, n * N))
    for i in range(N):
        for j in range(i + 1):
            Phi[i * n:(i + 1) * n, j * n:(j + 1) * n] = lambda1 * CB
            Gamma[i * n:(i + 1) * n, j * n:(j + 1) * n] = lambda1 * np.eye(n)
    Psi = np.vstack([np.eye(n)] * N)
    Xi_hat = np.concatenate([innovation] * N)
    H_free = Psi @ h + Gamma @ Xi_hat
    U = -np.linalg.solve(Phi.T @ Phi + Y * np.eye(n * N), Phi.T @ H_free)
    return U[:n]


# --------------------------------------------------------------------------------------
# Closed loop
# --------------------------------------------------------------------------------------

def simulate_numpy(law, reference_terms, Ts, n_steps, d, *,
                   lambda1=0.975, lambda2=1.247, alpha=15.0 / 21.0,
                   varsigma=98.0, beta=0.04, Y=4500.0, N=10,
                   kappa=0.0, integral_scale=1.0, model="fixed",
                   switching="constant", reach_rate=10.0, reach_gain=1e-3,
                   substeps=1, settling_time=0.0, params=ARM2):
    """Simulate the arm under one law for n_steps control steps.

    law: "ditsmc" | "aditsmc" | "ditsmpc"; switching ("constant" | "reaching") applies
    to "ditsmc" only. model: "fixed" (linearise once at q_r(0)) | "reference"
    (re-linearise at q_r(k Ts) every step). d: (n_steps, 2) torque disturbance added
    to u(k) in the plant.

    Returns a dict: t, q, dq (rows 0..steps), tau, e, h (rows 0..steps-1), mse, iafv,
    max_abs_error, success, steps_completed. If the state becomes non-finite or exceeds
    1e4 in absolute value the run stops early with success=False; the arrays then hold
    the steps computed (the last q/dq row is the offending state) and the metrics are
    taken over the completed steps.
    """
    if law not in ("ditsmc", "aditsmc", "ditsmpc"):
        raise ValueError(f"unknown law {law!r}")
    if model not in ("fixed", "reference"):
        raise ValueError(f"unknown model {model!r}")
    if switching not in ("constant", "reaching"):
        raise ValueError(f"unknown switching {switching!r}")
    d = np.asarray(d, dtype=float)
    if d.shape != (n_steps, 2):
        raise ValueError(f"d must have shape ({n_steps}, 2), got {d.shape}")

    n = 2
    t = np.arange(n_steps + 1) * Ts
    q_hist = np.zeros((n_steps + 1, n))
    dq_hist = np.zeros((n_steps + 1, n))
    tau_hist = np.zeros((n_steps, n))
    e_hist = np.zeros((n_steps, n))
    h_hist = np.zeros((n_steps, n))

    # initial state on the reference
    qr0, dqr0 = reference(reference_terms, 0.0)
    s = np.concatenate([qr0, dqr0])
    q_hist[0], dq_hist[0] = s[:2], s[2:]

    if model == "fixed":
        CA, CB = output_model(qr0, Ts, kappa, params)

    # controller memory
    F_prev = np.zeros(n)
    y_pred = None
    cd_prev = np.zeros(n)

    success = True
    steps = n_steps
    for k in range(n_steps):
        qr, dqr = reference(reference_terms, k * Ts)
        qr_next, dqr_next = reference(reference_terms, (k + 1) * Ts)
        if model == "reference":
            CA, CB = output_model(qr, Ts, kappa, params)

        q, dq = s[:2], s[2:]
        y = q + kappa * dq
        y_r = qr + kappa * dqr
        y_r_next = qr_next + kappa * dqr_next

        e = y - y_r                                                     # eq. 9
        h = lambda1 * e + lambda2 * F_prev                              # eq. 10
        F = F_prev + integral_scale * np.sign(e) * np.abs(e) ** alpha   # eq. 11
        cd = np.zeros(n) if y_pred is None else y - y_pred              # eq. 15
        innovation = cd - cd_prev                                       # eqs. 71-72

        u_eq = np.linalg.solve(
            CB, h / lambda1 - (lambda2 / lambda1) * F + y_r_next - CA @ s - cd)  # eq. 16

        if law == "ditsmc":
            if switching == "constant":
                u = u_eq - np.linalg.solve(CB, beta * np.sign(h))       # eqs. 16-17
            else:
                u = u_eq + np.linalg.solve(
                    CB, -reach_rate * Ts * h - reach_gain * Ts * np.sign(h)) / lambda1
        elif law == "aditsmc":
            J = Ts * varsigma * np.abs(h) * np.sign(h)                  # eq. 18
            u = u_eq - np.linalg.solve(CB, J)                           # eq. 19
        else:  # ditsmpc
            u = u_eq + ditsmpc_correction(CB, h, innovation, lambda1, Y, N)  # eq. 74

        y_pred = CA @ s + CB @ u
        cd_prev = cd
        F_prev = F

        tau_hist[k] = u
        e_hist[k] = q - qr
        h_hist[k] = h

        try:
            with np.errstate(all="ignore"):
                s = integrate(s, u + d[k], Ts, substeps, params)
        except (ValueError, OverflowError, np.linalg.LinAlgError):
            # math.cos(inf) etc. inside a diverging RK4 stage: treat as a non-finite state
            s = np.full(4, np.nan)
        q_hist[k + 1], dq_hist[k + 1] = s[:2], s[2:]
        if not np.all(np.isfinite(s)) or np.max(np.abs(s)) > 1e4:
            success = False
            steps = k + 1
            break

    t = t[:steps + 1]
    q_hist, dq_hist = q_hist[:steps + 1], dq_hist[:steps + 1]
    tau_hist, e_hist, h_hist = tau_hist[:steps], e_hist[:steps], h_hist[:steps]

    mse = float(np.mean(e_hist ** 2))
    iafv = float(np.sum(np.abs(np.diff(tau_hist, axis=0))))
    settled = t[:steps] >= settling_time
    max_abs_error = float(np.max(np.abs(e_hist[settled]))) if np.any(settled) else float("nan")

    return dict(t=t, q=q_hist, dq=dq_hist, tau=tau_hist, e=e_hist, h=h_hist,
                mse=mse, iafv=iafv, max_abs_error=max_abs_error,
                success=success, steps_completed=steps)


# --------------------------------------------------------------------------------------
# Demo / benchmark
# --------------------------------------------------------------------------------------

if __name__ == "__main__":
    terms = [[(1.0, 0.05, 0.0)], [(1.0, 0.05, math.pi / 2.0)]]   # [sin 0.05t, cos 0.05t]
    Ts = 0.01
    n_steps = 3000
    d = 1.0 * np.random.default_rng(0).standard_normal((n_steps, 2))

    cases = [
        ("ditsmc", dict()),
        ("ditsmc", dict(switching="reaching")),
        ("aditsmc", dict()),
        ("ditsmpc", dict()),
    ]
    print(f"q_r = [sin 0.05t, cos 0.05t], Ts = {Ts}, {n_steps} steps, d ~ N(0, 1) (seed 0), "
          "kappa = 0.02, integral_scale = 0.01, model = reference")
    print(f"{'law':<18} {'ok':>3} {'mse':>12} {'iafv':>12} {'max|e|':>12} {'wall [s]':>9}")
    for law, extra in cases:
        t0 = time.perf_counter()
        res = simulate_numpy(law, terms, Ts, n_steps, d, kappa=0.02,
                             integral_scale=0.01, model="reference", **extra)
        wall = time.perf_counter() - t0
        name = law + ("(" + extra["switching"] + ")" if "switching" in extra else "")
        print(f"{name:<18} {('yes' if res['success'] else 'NO'):>3} {res['mse']:12.4e} "
              f"{res['iafv']:12.4e} {res['max_abs_error']:12.4e} {wall:9.3f}")
