"""DITSMPC's predictive gains (eqs. 66-74) against the dense formula in mpmath at 40 digits.

The library computes `K_h`, `K_g` of `u_mp = -K_h h - K_g G` from `CB` without forming the
`n Nh x n Nh` problem (rust/control/law/predictive.rs: a closed form on two joints, one
Cholesky solve per eigenvalue of `L^T L` on more). The reference here builds that problem as
the paper writes it, `Phi = L (x) P`, `Psi = 1 (x) I`, `Gamma = L (x) lambda1 I`, `P = lambda1 CB`,
and takes the first block row of `(Phi^T Phi + Y I)^-1 Phi^T [Psi, Gamma Psi]` in exact-enough
arithmetic, from the `CB` the controller itself reports (so the hold is not under test).
"""

import mpmath
import numpy as np
import pytest

import ditsmpc
from ditsmpc import Controller, robots

mpmath.mp.dps = 40


def dense_gains(cb, lambda1, y, nh):
    n = cb.shape[0]
    big = n * nh
    p = mpmath.matrix(cb.tolist()) * lambda1
    phi = mpmath.zeros(big, big)
    gamma = mpmath.zeros(big, big)
    psi = mpmath.zeros(big, n)
    for i in range(nh):
        for j in range(i + 1):
            for a in range(n):
                gamma[i * n + a, j * n + a] = lambda1
                for b in range(n):
                    phi[i * n + a, j * n + b] = p[a, b]
        for a in range(n):
            psi[i * n + a, a] = 1
    hess = phi.T * phi + mpmath.eye(big) * y
    w = mpmath.inverse(hess) * phi.T
    kh = (w * psi)[0:n, 0:n]
    kg = (w * gamma * psi)[0:n, 0:n]
    return kh, kg


def relative(got, want):
    diff = mpmath.mnorm(mpmath.matrix(np.asarray(got).tolist()) - want, "f")
    return float(diff / mpmath.mnorm(want, "f"))


@pytest.mark.parametrize("y", [0.0, 1e-9, 1e-3, 1.0, 4500.0])
@pytest.mark.parametrize("nh", [1, 3, 10])
def test_two_joint_gains_against_mpmath(y, nh):
    rng = np.random.default_rng(int(y * 1000) % 97 + nh)
    c = Controller.stable("ditsmpc", Y=y, N=nh)
    lambda1 = c.config["lambda1"]
    worst = 0.0
    for _ in range(4):
        d = c.diagnostics(q=rng.uniform(-np.pi, np.pi, 2))
        kh, kg = dense_gains(np.asarray(d["CB"]), lambda1, y, nh)
        worst = max(worst, relative(d["K_h"], kh), relative(d["K_g"], kg))
    # The weights `a_k`, `b_k` come once per horizon from nalgebra's symmetric
    # eigen-decomposition of `L^T L`, whose small eigenvalues cluster near 1/4 (smallest gap
    # 0.018 against `||L^T L|| = 44.8` at Nh = 10): eigenvectors good to about
    # `eps ||L^T L|| / gap = 5e-13`, the same for every route. Where `Y` dominates, the gains
    # see the weights only through sums that orthogonality keeps exact (`sum_k a_k =
    # (Q Q^T L^T 1)_0`); as `Y -> 0` they are weighted by `1 / l_k` (`K_h -> P^-1`) and the
    # eigenvector errors show: up to 9e-14 measured, against that bound of 5e-13.
    tol = 1e-14 if y >= 1e-3 else 2e-13
    assert worst <= tol, worst


@pytest.mark.parametrize("y", [0.0, 1.0])
def test_seven_joint_gains_against_mpmath(y):
    rng = np.random.default_rng(7)
    c = Controller.stable("ditsmpc", plant=robots.panda(), Y=y, N=3)
    lambda1 = c.config["lambda1"]
    q = rng.uniform(-1.0, 1.0, 7)
    d = c.diagnostics(q=q)
    cb = np.asarray(d["CB"])
    kh, kg = dense_gains(cb, lambda1, y, 3)
    cond = np.linalg.cond(cb)
    # The Cholesky route on `l P^T P + Y I`: its error grows with cond(P)^2 when Y is small.
    bound = 1e-15 * max(cond, 1.0) ** 2
    assert relative(d["K_h"], kh) <= bound
    assert relative(d["K_g"], kg) <= bound

