//! Analytic derivatives of the RNEA, `d tau / d q` and `d tau / d q'` at `(q, q', q'')`, in
//! the world (base) frame, in the spirit of Carpentier and Mansard, "Analytical derivatives of
//! rigid body dynamics algorithms" (RSS 2018). Derivation (checked by tests against the dual
//! numbers of `derivatives.rs` and against Pinocchio):
//!
//! In world coordinates `v_k = sum_{m <= k} S_m q'_m`, `a_k = a_0 + sum_{m <= k} (S_m q''_m +
//! v_m x S_m q'_m)` (`a_0 = -g`), `f_k = I_k a_k + v_k x* I_k v_k`, `F_i = sum_{k >= i} f_k`,
//! `tau_i = S_i . F_i`. Moving `q_j` turns the subtree of `j` by the screw `S_j`: its axes and
//! inertias turn rigidly (`dS_k = S_j x S_k`), but its velocities and accelerations turn only
//! in the part joint `j` and its children contribute. With `p` the parent of `j`,
//! `w_j = v_p x S_j` and `u_j = S_j x a_p + w_j x v_p`, the rigid turn cancels in the pairing
//! `S_i . F_i` and what remains is
//!
//! - `d tau_i / d q_j = S_i . (B_i w_j - Ic_i u_j)` for `i >= j`, and
//!   `S_i . (S_j x* F_j + B_j w_j - Ic_j u_j)` for `i < j`;
//! - `d tau_i / d q'_j = S_i . (2 Ic_k w_j + B_k S_j)` with `k = max(i, j)`;
//!
//! where `Ic_i = sum_{k >= i} I_k` (the composite inertia) and
//! `B_i = sum_{k >= i} (v_k x* I_k - I_k v_k x + (I_k v_k) x-bar*)`, the last term the matrix of
//! `w -> w x* (I_k v_k)`. With `I_k = [[J, h x], [-h x, m 1]]`, `v_k = [w; v]` and the momentum
//! `I_k v_k = [n; f]`, the blocks work out to `B_k = [[w x J - J w x - (v x h x + h x v x) - n x, 0],
//! [-2 f x, 0]]`, so `B` acts on the angular part only and is kept as one 3 x 3 block and one
//! 3-vector. Friction adds its derivative to `d tau / d q'`'s diagonal; the armature term
//! `J_m q''` depends on neither.
//!
//! The same world-frame pass gives `M_ij = S_i . Ic_max(i,j) S_j` and the bias torques, so
//! `accel_jacobians` needs one pass of kinematics (one sine and cosine per joint) for `M`, `q''`
//! and the derivatives. Cost on the Panda: `benches/serial.rs`; no allocation.

#![allow(clippy::needless_range_loop)] // index recursions over parent/child bodies

use nalgebra::{Cholesky, Const, Matrix3, SMatrix, SVector, Vector3, Vector6};

use super::lanes::{kinematics_lanes, solve_dynamics, BodyL, KinematicsL};
use super::model::SerialArm;
use super::rnea::to_array;
use crate::error::{Error, Result};
use crate::lanes::PlantTrig;

/// The error of a mass matrix that is not positive definite.
pub(crate) fn not_positive_definite() -> Error {
    Error::parameter(
        "q",
        "the mass matrix is not positive definite at this q (non-finite input?)",
    )
}

#[inline]
fn skew(a: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -a[2], a[1], a[2], 0.0, -a[0], -a[1], a[0], 0.0)
}

#[inline]
fn top(x: &Vector6<f64>) -> Vector3<f64> {
    Vector3::new(x[0], x[1], x[2])
}

#[inline]
fn bottom(x: &Vector6<f64>) -> Vector3<f64> {
    Vector3::new(x[3], x[4], x[5])
}

#[inline]
fn stack(a: &Vector3<f64>, b: &Vector3<f64>) -> Vector6<f64> {
    Vector6::new(a[0], a[1], a[2], b[0], b[1], b[2])
}

/// `a x b` for motions `[w; v]`.
#[inline]
fn cross_m(a: &Vector6<f64>, b: &Vector6<f64>) -> Vector6<f64> {
    let (aw, av, bw, bv) = (top(a), bottom(a), top(b), bottom(b));
    stack(&aw.cross(&bw), &(aw.cross(&bv) + av.cross(&bw)))
}

/// `a x* f` for a motion `a` and a force `f = [n; f]`.
#[inline]
fn cross_f(a: &Vector6<f64>, f: &Vector6<f64>) -> Vector6<f64> {
    let (aw, av, n, ff) = (top(a), bottom(a), top(f), bottom(f));
    stack(&(aw.cross(&n) + av.cross(&ff)), &aw.cross(&ff))
}

/// A spatial inertia in nalgebra form: mass, first moment `h`, rotational inertia `j` about the
/// origin.
#[derive(Clone, Copy)]
struct Body {
    m: f64,
    h: Vector3<f64>,
    j: Matrix3<f64>,
}

impl Body {
    /// `I x` for a motion `x`.
    #[inline]
    fn mul(&self, x: &Vector6<f64>) -> Vector6<f64> {
        let (w, v) = (top(x), bottom(x));
        stack(
            &(self.j * w + self.h.cross(&v)),
            &(v * self.m - self.h.cross(&w)),
        )
    }
}

/// `B = sum_k B_k` in its two non-zero blocks: `B x = [b11 x_w; -2 f x x_w]`.
#[derive(Clone, Copy)]
struct Coriolis {
    b11: Matrix3<f64>,
    f: Vector3<f64>,
}

impl Coriolis {
    /// `B_k` of one body with inertia `i`, velocity `v` and momentum `p = I v`.
    #[inline]
    fn of(i: &Body, v: &Vector6<f64>, p: &Vector6<f64>) -> Self {
        let (w, lin) = (top(v), bottom(v));
        let wj = skew(&w) * i.j;
        let hv = i.h * lin.transpose();
        let mut b11 = wj + wj.transpose() - hv - hv.transpose() - skew(&top(p));
        let d = 2.0 * lin.dot(&i.h);
        for k in 0..3 {
            b11[(k, k)] += d;
        }
        Self { b11, f: bottom(p) }
    }
    #[inline]
    fn add(&mut self, o: &Self) {
        self.b11 += o.b11;
        self.f += o.f;
    }
    /// `B x`.
    #[inline]
    fn mul(&self, x: &Vector6<f64>) -> Vector6<f64> {
        let w = top(x);
        stack(&(self.b11 * w), &(self.f.cross(&w) * -2.0))
    }
    /// `B^T y`.
    #[inline]
    fn tr_mul(&self, y: &Vector6<f64>) -> Vector6<f64> {
        stack(
            &(self.b11.tr_mul(&top(y)) + self.f.cross(&bottom(y)) * 2.0),
            &Vector3::zeros(),
        )
    }
}

/// The world-frame kinematics of one configuration and velocity (accelerations without `q''`).
pub(crate) struct Kinematics<const N: usize> {
    /// Joint axes `S_i`.
    s: [Vector6<f64>; N],
    v: [Vector6<f64>; N],
    /// Accelerations with `q'' = 0`, gravity included (`a_0 = -g`).
    a0: [Vector6<f64>; N],
    body: [Body; N],
    /// Momenta `I_i v_i`.
    p: [Vector6<f64>; N],
    /// Composite inertias `Ic_i`.
    ic: [Body; N],
    base: Vector6<f64>,
}

impl<const N: usize> SerialArm<N> {
    /// The world-frame kinematics: the `f64` instance of the lane form (`lanes.rs`, sines and
    /// cosines from `PlantTrig`), in nalgebra form for the derivatives.
    fn kinematics(&self, q: &SVector<f64, N>, dq: &SVector<f64, N>) -> Kinematics<N> {
        self.kinematics_of(&kinematics_lanes::<f64, PlantTrig, N>(
            self,
            &to_array(q),
            &to_array(dq),
        ))
    }

    /// The nalgebra form of the lane kinematics of one lane.
    fn kinematics_of(&self, k: &KinematicsL<f64, N>) -> Kinematics<N> {
        let body = |b: &BodyL<f64>| Body {
            m: b.m,
            h: Vector3::from(b.h),
            j: Matrix3::from_fn(|r, c| b.j[r][c]),
        };
        Kinematics {
            s: k.s.map(Vector6::from),
            v: k.v.map(Vector6::from),
            a0: k.a0.map(Vector6::from),
            body: k.body.each_ref().map(body),
            p: k.p.map(Vector6::from),
            ic: k.ic.each_ref().map(body),
            base: stack(&Vector3::zeros(), &(-self.gravity)),
        }
    }

    /// The derivatives at `q''` from the kinematics.
    fn derivatives_from(
        &self,
        k: &Kinematics<N>,
        dq: &SVector<f64, N>,
        ddq: &SVector<f64, N>,
    ) -> (SMatrix<f64, N, N>, SMatrix<f64, N, N>) {
        // Full accelerations and forces, then subtree sums of forces and of B.
        let mut a = k.a0;
        let mut acc = Vector6::<f64>::zeros();
        let mut force = [Vector6::<f64>::zeros(); N];
        let mut bc = [Coriolis {
            b11: Matrix3::zeros(),
            f: Vector3::zeros(),
        }; N];
        for i in 0..N {
            acc += k.s[i] * ddq[i];
            a[i] += acc;
            force[i] = k.body[i].mul(&a[i]) + cross_f(&k.v[i], &k.p[i]);
            bc[i] = Coriolis::of(&k.body[i], &k.v[i], &k.p[i]);
        }
        for i in (1..N).rev() {
            let (f, b) = (force[i], bc[i]);
            force[i - 1] += f;
            bc[i - 1].add(&b);
        }
        let mut w = [Vector6::<f64>::zeros(); N];
        let mut u = [Vector6::<f64>::zeros(); N];
        for j in 0..N {
            let (vp, ap) = if j == 0 {
                (Vector6::zeros(), k.base)
            } else {
                (k.v[j - 1], a[j - 1])
            };
            w[j] = cross_m(&vp, &k.s[j]);
            u[j] = cross_m(&k.s[j], &ap) + cross_m(&w[j], &vp);
        }
        let mut d_q = SMatrix::<f64, N, N>::zeros();
        let mut d_v = SMatrix::<f64, N, N>::zeros();
        for i in 0..N {
            // Row i, columns j <= i: S_i^T B_i and (Ic_i S_i)^T (Ic symmetric).
            let sb = bc[i].tr_mul(&k.s[i]);
            let si = k.ic[i].mul(&k.s[i]);
            for j in 0..=i {
                d_q[(i, j)] = sb.dot(&w[j]) - si.dot(&u[j]);
                d_v[(i, j)] = 2.0 * si.dot(&w[j]) + sb.dot(&k.s[j]);
            }
        }
        for j in 1..N {
            // Column j, rows i < j: S_i . (vector of the subtree of j).
            let gq = cross_f(&k.s[j], &force[j]) + bc[j].mul(&w[j]) - k.ic[j].mul(&u[j]);
            let gv = k.ic[j].mul(&(w[j] * 2.0)) + bc[j].mul(&k.s[j]);
            for i in 0..j {
                d_q[(i, j)] = k.s[i].dot(&gq);
                d_v[(i, j)] = k.s[i].dot(&gv);
            }
        }
        for i in 0..N {
            let jd = &self.joints[i];
            let mut df = jd.viscous;
            if jd.coulomb != 0.0 {
                let t = (dq[i] / self.coulomb_velocity).tanh();
                df += jd.coulomb * (1.0 - t * t) / self.coulomb_velocity;
            }
            d_v[(i, i)] += df;
        }
        (d_q, d_v)
    }

    /// `d RNEA / d q` and `d RNEA / d q'` at `(q, q', q'')` (friction and armature included), by
    /// the analytic recursion in the module's documentation.
    pub fn rnea_derivatives(
        &self,
        q: &SVector<f64, N>,
        dq: &SVector<f64, N>,
        ddq: &SVector<f64, N>,
    ) -> (SMatrix<f64, N, N>, SMatrix<f64, N, N>) {
        self.derivatives_from(&self.kinematics(q, dq), dq, ddq)
    }

    /// `q''` for `tau` and the Cholesky factor of `M` it was solved with, from one world-frame
    /// pass (one sine and cosine per joint for both `M` and the bias): the `f64` instance of the
    /// lane form (`lanes.rs`: nalgebra's Cholesky operation for operation, tested there).
    pub(crate) fn forward_dynamics_world(
        &self,
        q: &SVector<f64, N>,
        dq: &SVector<f64, N>,
        tau: &SVector<f64, N>,
    ) -> Result<(Kinematics<N>, Cholesky<f64, Const<N>>, SVector<f64, N>)> {
        let dq_a = to_array(dq);
        let kl = kinematics_lanes::<f64, PlantTrig, N>(self, &to_array(q), &dq_a);
        let (ddq, l, ok) = solve_dynamics(self, &kl, &dq_a, &to_array(tau));
        if !ok {
            return Err(not_positive_definite());
        }
        let chol =
            Cholesky::pack_dirty(SMatrix::from_fn(|r, c| if r >= c { l[r][c] } else { 0.0 }));
        Ok((self.kinematics_of(&kl), chol, SVector::from(ddq)))
    }

    /// From one world-frame pass: the Cholesky factor of `M(q)` (armature included), `q''` for
    /// `tau` (friction included) and `d RNEA / d q`, `d RNEA / d q'` there.
    #[allow(clippy::type_complexity)]
    pub(crate) fn dynamics_and_derivatives(
        &self,
        q: &SVector<f64, N>,
        dq: &SVector<f64, N>,
        tau: &SVector<f64, N>,
    ) -> Result<(
        Cholesky<f64, Const<N>>,
        SVector<f64, N>,
        SMatrix<f64, N, N>,
        SMatrix<f64, N, N>,
    )> {
        let (k, chol, ddq) = self.forward_dynamics_world(q, dq, tau)?;
        let (d_q, d_v) = self.derivatives_from(&k, dq, &ddq);
        Ok((chol, ddq, d_q, d_v))
    }
}
