//! The serial arm's dynamics written once over [`Lane`] (issue 18, docs/SIMD.md): the
//! world-frame kinematics of `rnea_derivatives.rs`, `M(q)` and the bias torques from them, the
//! Cholesky factorisation and solve of `M` (nalgebra's algorithm, operation for operation), and
//! the inverse dynamics from the same pass. The scalar `RigidArm::acceleration` and
//! `inverse_dynamics` of `SerialArm` are the `f64` instances with
//! [`PlantTrig`](crate::lanes::PlantTrig), and so are the kinematics the Jacobians start from
//! (`SerialArm::kinematics`): every lane of the lane loop computes the bits of the scalar path.
//!
//! Every branch here is on the arm (revolute or prismatic, the axis, friction present), never on
//! a lane's values: the lanes of a group run the same operations. A lane where `M` is not
//! positive definite (what `Cholesky::new` refuses: a pivot that is not `> 0`, NaN included)
//! gives NaN in every entry of `q''`, as the scalar path does.

#![allow(clippy::needless_range_loop)] // index recursions over parent/child bodies

use super::model::{JointData, SerialArm};
use crate::lanes::{Lane, LaneMask, TrigSource};
use crate::plant::LaneArm;

/// A 3-vector of lanes.
pub(crate) type V3L<L> = [L; 3];
/// A 3x3 matrix of lanes, row-major (`m[row][col]`).
pub(crate) type M3L<L> = [[L; 3]; 3];
/// A spatial vector `[w; v]` (motion) or `[n; f]` (force) of lanes.
pub(crate) type S6<L> = [L; 6];

#[inline(always)]
fn zero<L: Lane>() -> L {
    L::splat(0.0)
}

#[inline(always)]
fn cross<L: Lane>(a: V3L<L>, b: V3L<L>) -> V3L<L> {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

#[inline(always)]
fn dot3<L: Lane>(a: V3L<L>, b: V3L<L>) -> L {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

#[inline(always)]
fn add3<L: Lane>(a: V3L<L>, b: V3L<L>) -> V3L<L> {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

#[inline(always)]
fn sub3<L: Lane>(a: V3L<L>, b: V3L<L>) -> V3L<L> {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

#[inline(always)]
fn scale3<L: Lane>(a: V3L<L>, s: L) -> V3L<L> {
    [a[0] * s, a[1] * s, a[2] * s]
}

/// `m v`.
#[inline(always)]
fn mat_vec<L: Lane>(m: &M3L<L>, v: V3L<L>) -> V3L<L> {
    [dot3(m[0], v), dot3(m[1], v), dot3(m[2], v)]
}

/// `m c` for a constant vector `c`.
#[inline(always)]
fn mat_vec_f<L: Lane>(m: &M3L<L>, c: [f64; 3]) -> V3L<L> {
    let c = [L::splat(c[0]), L::splat(c[1]), L::splat(c[2])];
    mat_vec(m, c)
}

/// `a b` for a constant `b` (row-major `b[row][col]`).
#[inline(always)]
fn mat_mul_f<L: Lane>(a: &M3L<L>, b: &[[f64; 3]; 3]) -> M3L<L> {
    let mut out = [[zero::<L>(); 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            out[i][j] = a[i][0] * L::splat(b[0][j])
                + a[i][1] * L::splat(b[1][j])
                + a[i][2] * L::splat(b[2][j]);
        }
    }
    out
}

#[inline(always)]
fn add6<L: Lane>(a: S6<L>, b: S6<L>) -> S6<L> {
    [
        a[0] + b[0],
        a[1] + b[1],
        a[2] + b[2],
        a[3] + b[3],
        a[4] + b[4],
        a[5] + b[5],
    ]
}

#[inline(always)]
fn scale6<L: Lane>(a: S6<L>, s: L) -> S6<L> {
    [a[0] * s, a[1] * s, a[2] * s, a[3] * s, a[4] * s, a[5] * s]
}

#[inline(always)]
fn dot6<L: Lane>(a: S6<L>, b: S6<L>) -> L {
    (a[0] * b[0] + a[1] * b[1] + a[2] * b[2]) + (a[3] * b[3] + a[4] * b[4] + a[5] * b[5])
}

#[inline(always)]
fn split<L: Lane>(a: S6<L>) -> (V3L<L>, V3L<L>) {
    ([a[0], a[1], a[2]], [a[3], a[4], a[5]])
}

#[inline(always)]
fn join<L: Lane>(a: V3L<L>, b: V3L<L>) -> S6<L> {
    [a[0], a[1], a[2], b[0], b[1], b[2]]
}

/// `a x b` for motions `[w; v]`.
#[inline(always)]
fn cross_m<L: Lane>(a: S6<L>, b: S6<L>) -> S6<L> {
    let ((aw, av), (bw, bv)) = (split(a), split(b));
    join(cross(aw, bw), add3(cross(aw, bv), cross(av, bw)))
}

/// `a x* f` for a motion `a` and a force `f = [n; f]`.
#[inline(always)]
fn cross_f<L: Lane>(a: S6<L>, f: S6<L>) -> S6<L> {
    let ((aw, av), (n, ff)) = (split(a), split(f));
    join(add3(cross(aw, n), cross(av, ff)), cross(aw, ff))
}

/// A spatial inertia about the world origin: mass, first moment `h`, rotational inertia `j`
/// (symmetric).
#[derive(Clone, Copy)]
pub(crate) struct BodyL<L> {
    pub m: L,
    pub h: V3L<L>,
    pub j: M3L<L>,
}

impl<L: Lane> BodyL<L> {
    /// `I x` for a motion `x`.
    #[inline(always)]
    fn mul(&self, x: S6<L>) -> S6<L> {
        let (w, v) = split(x);
        join(
            add3(mat_vec(&self.j, w), cross(self.h, v)),
            sub3(scale3(v, self.m), cross(self.h, w)),
        )
    }

    #[inline(always)]
    fn add(&self, o: &Self) -> Self {
        let mut j = self.j;
        for r in 0..3 {
            for c in 0..3 {
                j[r][c] = j[r][c] + o.j[r][c];
            }
        }
        Self {
            m: self.m + o.m,
            h: add3(self.h, o.h),
            j,
        }
    }
}

/// The world-frame kinematics of one configuration and velocity in every lane (the
/// accelerations without `q''`, gravity included: `a_0 = -g`).
#[derive(Clone, Copy)]
pub(crate) struct KinematicsL<L, const N: usize> {
    /// Joint axes `S_i` in the world.
    pub s: [S6<L>; N],
    pub v: [S6<L>; N],
    pub a0: [S6<L>; N],
    pub body: [BodyL<L>; N],
    /// Momenta `I_i v_i`.
    pub p: [S6<L>; N],
    /// Composite inertias `Ic_i = sum_{k >= i} I_k`.
    pub ic: [BodyL<L>; N],
}

/// Every joint's `(sin q, cos q)` from `T`, two at a time (`sin_cos2`: the kernel's SSE2 pair
/// on the scalar path); a prismatic joint's entry is computed and not read.
#[inline(always)]
fn joint_angles<L: Lane, T: TrigSource, const N: usize>(q: &[L; N]) -> [(L, L); N] {
    let mut sc = [(zero::<L>(), zero::<L>()); N];
    let mut i = 0;
    while i + 2 <= N {
        let (a, b) = T::sin_cos2(q[i], q[i + 1]);
        (sc[i], sc[i + 1]) = (a, b);
        i += 2;
    }
    if i < N {
        sc[i] = T::sin_cos(q[i]);
    }
    sc
}

/// `a Rot(axis, q)` from `(s, c) = (sin q, cos q)`: the body-to-world rotation after a revolute
/// joint, `a` the world rotation of its joint frame. About `z` (every DH chain, most URDFs), the
/// two columns a rotation about `z` mixes; otherwise Rodrigues' `c 1 + s [u]x + (1 - c) u u^T`
/// and the product.
#[inline(always)]
fn turn<L: Lane>(a: &M3L<L>, u: [f64; 3], (s, c): (L, L)) -> M3L<L> {
    let mut out = *a;
    if u == [0.0, 0.0, 1.0] {
        for r in 0..3 {
            out[r][0] = a[r][0] * c + a[r][1] * s;
            out[r][1] = a[r][1] * c - a[r][0] * s;
        }
        return out;
    }
    let one_c = L::splat(1.0) - c;
    let mut rot = [[zero::<L>(); 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            rot[i][j] = one_c * L::splat(u[i] * u[j]);
        }
        rot[i][i] = rot[i][i] + c;
    }
    // + s [u]x
    rot[0][1] = rot[0][1] - s * L::splat(u[2]);
    rot[0][2] = rot[0][2] + s * L::splat(u[1]);
    rot[1][0] = rot[1][0] + s * L::splat(u[2]);
    rot[1][2] = rot[1][2] - s * L::splat(u[0]);
    rot[2][0] = rot[2][0] - s * L::splat(u[1]);
    rot[2][1] = rot[2][1] + s * L::splat(u[0]);
    for r in 0..3 {
        for k in 0..3 {
            out[r][k] = a[r][0] * rot[0][k] + a[r][1] * rot[1][k] + a[r][2] * rot[2][k];
        }
    }
    out
}

/// Body `j`'s inertia (about its own origin, body axes) in the world: body-to-world rotation
/// `rot`, origin `pos`. `J = R Jb R^T - (r hr^T + hr r^T) - m r r^T + (2 hr . r + m r . r) 1`
/// (`hr = R h`), `h = hr + m r`: the parallel-axis theorem about the world origin.
#[inline(always)]
fn world_body<L: Lane>(jd: &JointData, rot: &M3L<L>, pos: V3L<L>) -> BodyL<L> {
    let ib = &jd.inertia;
    let m = L::splat(ib.m);
    let hr = mat_vec_f(rot, ib.h.0);
    // t = R Jb, then t R^T (symmetric: the upper triangle, mirrored).
    let t = mat_mul_f(rot, &ib.ibar.0);
    let mut j = [[zero::<L>(); 3]; 3];
    let d = (hr[0] * pos[0] + hr[1] * pos[1] + hr[2] * pos[2]) * L::splat(2.0) + m * dot3(pos, pos);
    for r in 0..3 {
        for c in r..3 {
            let rr = dot3(t[r], rot[c]);
            let v = rr - (pos[r] * hr[c] + hr[r] * pos[c]) - m * (pos[r] * pos[c]);
            j[r][c] = v;
            j[c][r] = v;
        }
        j[r][r] = j[r][r] + d;
    }
    BodyL {
        m,
        h: add3(hr, scale3(pos, m)),
        j,
    }
}

/// The world-frame kinematics at `(q, q')` in every lane, sines and cosines from `T`.
#[inline(always)]
pub(crate) fn kinematics_lanes<L: Lane, T: TrigSource, const N: usize>(
    arm: &SerialArm<N>,
    q: &[L; N],
    dq: &[L; N],
) -> KinematicsL<L, N> {
    let z6 = [zero::<L>(); 6];
    let zb = BodyL {
        m: zero::<L>(),
        h: [zero::<L>(); 3],
        j: [[zero::<L>(); 3]; 3],
    };
    let mut k = KinematicsL {
        s: [z6; N],
        v: [z6; N],
        a0: [z6; N],
        body: [zb; N],
        p: [z6; N],
        ic: [zb; N],
    };
    let sc = joint_angles::<L, T, N>(q);
    let g = arm.gravity;
    let base = [
        zero::<L>(),
        zero::<L>(),
        zero::<L>(),
        L::splat(-g[0]),
        L::splat(-g[1]),
        L::splat(-g[2]),
    ];
    let mut rot = [[zero::<L>(); 3]; 3];
    for (i, row) in rot.iter_mut().enumerate() {
        row[i] = L::splat(1.0);
    }
    let mut pos = [zero::<L>(); 3];
    for i in 0..N {
        let jd = &arm.joints[i];
        // The joint frame in the world: R_tree = e_tree^T after the parent's rotation.
        let mut tree = [[0.0; 3]; 3];
        for (r, row) in tree.iter_mut().enumerate() {
            for (c, x) in row.iter_mut().enumerate() {
                *x = jd.e_tree[(c, r)];
            }
        }
        let trans = [jd.translation[0], jd.translation[1], jd.translation[2]];
        let axis = [jd.axis[0], jd.axis[1], jd.axis[2]];
        let mut r = mat_vec_f(&rot, trans);
        if !jd.revolute {
            let ap = [jd.axis_parent[0], jd.axis_parent[1], jd.axis_parent[2]];
            r = add3(r, scale3(mat_vec_f(&rot, ap), q[i]));
        }
        pos = if i == 0 { r } else { add3(pos, r) };
        let frame = if i == 0 {
            let mut f = [[zero::<L>(); 3]; 3];
            for r in 0..3 {
                for c in 0..3 {
                    f[r][c] = L::splat(tree[r][c]);
                }
            }
            f
        } else {
            mat_mul_f(&rot, &tree)
        };
        let s = if jd.revolute {
            rot = turn(&frame, axis, sc[i]);
            let w = mat_vec_f(&rot, axis);
            join(w, cross(pos, w))
        } else {
            rot = frame;
            join([zero::<L>(); 3], mat_vec_f(&rot, axis))
        };
        k.s[i] = s;
        let (vp, ap) = if i == 0 {
            (z6, base)
        } else {
            (k.v[i - 1], k.a0[i - 1])
        };
        k.v[i] = add6(vp, scale6(s, dq[i]));
        k.a0[i] = add6(ap, scale6(cross_m(k.v[i], s), dq[i]));
        k.body[i] = world_body(jd, &rot, pos);
        k.p[i] = k.body[i].mul(k.v[i]);
    }
    k.ic = k.body;
    for i in (1..N).rev() {
        k.ic[i - 1] = k.ic[i - 1].add(&k.ic[i]);
    }
    k
}

/// Joint `j`'s friction `b q' + f_c tanh(q' / v_c)` (`rnea::friction`'s operations; `tanh`
/// lane by lane with `f64::tanh`, the scalar's bits).
#[inline(always)]
pub(crate) fn friction_lanes<L: Lane>(jd: &JointData, dq: L, v_c: f64) -> L {
    let mut t = dq * L::splat(jd.viscous);
    if jd.coulomb != 0.0 {
        let mut x = (dq * L::splat(1.0 / v_c)).to_array();
        for v in x.as_mut() {
            *v = v.tanh();
        }
        t = t + L::from_array(x) * L::splat(jd.coulomb);
    }
    t
}

/// `M(q)` (armature included; `M_ij = S_i . Ic_j S_j` for `i <= j`) and the bias torques
/// `C q' + G + friction` (`S_j . F0_j`, `F0` the subtree sums of `I a0 + v x* I v`).
#[inline(always)]
#[allow(clippy::type_complexity)]
pub(crate) fn mass_and_bias_lanes<L: Lane, const N: usize>(
    arm: &SerialArm<N>,
    k: &KinematicsL<L, N>,
    dq: &[L; N],
) -> ([[L; N]; N], [L; N]) {
    let mut m = [[zero::<L>(); N]; N];
    let mut bias = [zero::<L>(); N];
    let mut f0 = [zero::<L>(); 6];
    for j in (0..N).rev() {
        let ics = k.ic[j].mul(k.s[j]);
        for i in 0..=j {
            let mij = dot6(k.s[i], ics);
            m[i][j] = mij;
            m[j][i] = mij;
        }
        let jd = &arm.joints[j];
        m[j][j] = m[j][j] + L::splat(jd.armature);
        f0 = add6(f0, add6(k.body[j].mul(k.a0[j]), cross_f(k.v[j], k.p[j])));
        bias[j] = dot6(k.s[j], f0) + friction_lanes(jd, dq[j], arm.coulomb_velocity);
    }
    (m, bias)
}

/// The lower Cholesky factor of `m` (read from its lower triangle) in every lane, by
/// nalgebra's `Cholesky::new` operation for operation (right-looking: column `j` less
/// `L_jk` times column `k` for every `k < j`, then the pivot's root and the division of the
/// column below it), and the lanes whose every pivot was `> 0` (nalgebra refuses a pivot that
/// is zero or fails `>= 0`, NaN included). The strict upper triangle is left as it was.
#[inline(always)]
pub(crate) fn cholesky_lanes<L: Lane, const N: usize>(
    mut a: [[L; N]; N],
) -> ([[L; N]; N], L::Mask) {
    let mut ok = L::splat(1.0).gt(zero::<L>());
    for j in 0..N {
        for k in 0..j {
            let f = a[j][k];
            for i in j..N {
                a[i][j] = a[i][j] - f * a[i][k];
            }
        }
        let d = a[j][j];
        ok = ok & d.gt(zero::<L>());
        let root = d.sqrt();
        a[j][j] = root;
        for i in j + 1..N {
            a[i][j] = a[i][j] / root;
        }
    }
    (a, ok)
}

/// `x` with `L L^T x = b` for the lower factor `l`: nalgebra's `Cholesky::solve` operation for
/// operation (forward substitution by columns, then the back substitution whose dot products
/// start from `+0`).
#[inline(always)]
pub(crate) fn cholesky_solve_lanes<L: Lane, const N: usize>(
    l: &[[L; N]; N],
    mut b: [L; N],
) -> [L; N] {
    for i in 0..N {
        let c = b[i] / l[i][i];
        b[i] = c;
        for r in i + 1..N {
            b[r] = b[r] - c * l[r][i];
        }
    }
    for i in (0..N).rev() {
        let mut dot = zero::<L>();
        for r in i + 1..N {
            dot = dot + l[r][i] * b[r];
        }
        b[i] = (b[i] - dot) / l[i][i];
    }
    b
}

/// `q'' = M^-1 (tau - bias)` from the kinematics, the Cholesky factor it was solved with and
/// the lanes where `M` is positive definite (elsewhere the solve's values mean nothing).
#[inline(always)]
#[allow(clippy::type_complexity)]
pub(crate) fn solve_dynamics<L: Lane, const N: usize>(
    arm: &SerialArm<N>,
    k: &KinematicsL<L, N>,
    dq: &[L; N],
    tau: &[L; N],
) -> ([L; N], [[L; N]; N], L::Mask) {
    let (m, bias) = mass_and_bias_lanes(arm, k, dq);
    let (l, ok) = cholesky_lanes(m);
    let mut rhs = *tau;
    for i in 0..N {
        rhs[i] = tau[i] - bias[i];
    }
    (cholesky_solve_lanes(&l, rhs), l, ok)
}

/// `q'' = M^-1 (tau - bias)` from the kinematics; NaN in every entry of a lane where `M` is not
/// positive definite.
#[inline(always)]
pub(crate) fn acceleration_from<L: Lane, const N: usize>(
    arm: &SerialArm<N>,
    k: &KinematicsL<L, N>,
    dq: &[L; N],
    tau: &[L; N],
) -> [L; N] {
    let (mut x, _, ok) = solve_dynamics(arm, k, dq, tau);
    if (!ok).any() {
        let nan = L::splat(f64::NAN);
        for v in &mut x {
            *v = L::select(ok, *v, nan);
        }
    }
    x
}

impl<const N: usize> LaneArm<N> for SerialArm<N> {
    /// One world-frame pass (one sine and cosine per joint) for `M` and the bias, then the
    /// Cholesky solve; friction (viscous and the smooth Coulomb law) and armature included.
    #[inline(always)]
    fn acceleration_lanes<L: Lane, T: TrigSource>(
        &self,
        q: [L; N],
        dq: [L; N],
        tau: [L; N],
    ) -> [L; N] {
        let k = kinematics_lanes::<L, T, N>(self, &q, &dq);
        acceleration_from(self, &k, &dq, &tau)
    }

    /// `M q'' + C q' + G` (armature in `M`, no friction) by the world-frame RNEA of the same
    /// pass: `tau_i = S_i . sum_{k >= i} (I_k a_k + v_k x* I_k v_k) + J_m,i q''_i` with
    /// `a_k = a0_k + sum_{m <= k} S_m q''_m`.
    #[inline(always)]
    fn inverse_dynamics_lanes<L: Lane, T: TrigSource>(
        &self,
        q: [L; N],
        dq: [L; N],
        ddq: [L; N],
    ) -> [L; N] {
        let k = kinematics_lanes::<L, T, N>(self, &q, &dq);
        let mut force = [[zero::<L>(); 6]; N];
        let mut acc = [zero::<L>(); 6];
        for i in 0..N {
            acc = add6(acc, scale6(k.s[i], ddq[i]));
            let a = add6(k.a0[i], acc);
            force[i] = add6(k.body[i].mul(a), cross_f(k.v[i], k.p[i]));
        }
        let mut tau = [zero::<L>(); N];
        let mut f = [zero::<L>(); 6];
        for i in (0..N).rev() {
            f = add6(f, force[i]);
            tau[i] = dot6(k.s[i], f) + ddq[i] * L::splat(self.joints[i].armature);
        }
        tau
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lanes::testing::{bits_nan_as_nan, vector_paths_here};
    use crate::lanes::{run_on, LaneTask, Path};
    use crate::plant::{RigidArm, State};
    use crate::serial::{robots, JointKind, SerialChain};
    use nalgebra::{Cholesky, SMatrix, SVector, Vector3};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// One input row: `[q, q', tau or q'']`.
    type Row<const N: usize> = [[f64; N]; 3];

    /// `acceleration_lanes` (or `inverse_dynamics_lanes`) of every row, lane group by lane
    /// group, with `PlantTrig`.
    struct Dynamics<'a, const N: usize> {
        arm: &'a SerialArm<N>,
        rows: &'a [Row<N>],
        inverse: bool,
    }

    impl<const N: usize> LaneTask for Dynamics<'_, N> {
        type Output = Vec<[f64; N]>;
        #[inline(always)]
        fn run<L: Lane>(self) -> Vec<[f64; N]> {
            let mut out = Vec::with_capacity(self.rows.len());
            for group in self.rows.chunks_exact(L::LANES) {
                let mut x = [[zero::<L>(); N]; 3];
                for (b, xb) in x.iter_mut().enumerate() {
                    for (i, v) in xb.iter_mut().enumerate() {
                        let mut a = zero::<L>().to_array();
                        for (lane, row) in a.as_mut().iter_mut().zip(group) {
                            *lane = row[b][i];
                        }
                        *v = L::from_array(a);
                    }
                }
                let y = if self.inverse {
                    self.arm
                        .inverse_dynamics_lanes::<L, PlantTrig>(x[0], x[1], x[2])
                } else {
                    self.arm
                        .acceleration_lanes::<L, PlantTrig>(x[0], x[1], x[2])
                };
                let y = y.map(|v| v.to_array());
                for lane in 0..L::LANES {
                    let mut r = [0.0; N];
                    for (ri, yi) in r.iter_mut().zip(&y) {
                        *ri = yi.as_ref()[lane];
                    }
                    out.push(r);
                }
            }
            out
        }
    }

    use crate::lanes::PlantTrig;

    /// 4096 rows: random positions (several turns), velocities and torques or accelerations,
    /// every 13th row made special in one or more entries (signed zeros, NaN, infinities,
    /// huge angles beyond the kernel's range, huge velocities), so that lane groups mix them
    /// with ordinary lanes.
    fn rows<const N: usize>(seed: u64) -> Vec<Row<N>> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let specials = [
            0.0,
            -0.0,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            1e300,
            -3e5,
            2.5e5,
            1e200,
            f64::MAX,
            5e-324,
        ];
        (0..4096)
            .map(|k| {
                let mut r: Row<N> = [[0.0; N]; 3];
                for (b, scale) in [8.0, 6.0, 100.0].into_iter().enumerate() {
                    for v in r[b].iter_mut() {
                        *v = scale * (rng.random::<f64>() - 0.5);
                    }
                }
                if k % 13 == 4 {
                    let count = 1 + k / 13 % 3;
                    for _ in 0..count {
                        let b = rng.random_range(0..3);
                        let i = rng.random_range(0..N);
                        r[b][i] = specials[rng.random_range(0..specials.len())];
                    }
                }
                if k % 61 == 9 {
                    r = [[-0.0; N], [0.0; N], [-0.0; N]];
                }
                r
            })
            .collect()
    }

    fn state<const N: usize>(r: &Row<N>) -> (State<N>, SVector<f64, N>) {
        (
            State::new(SVector::from(r[0]), SVector::from(r[1])),
            SVector::from(r[2]),
        )
    }

    /// Both lane forms equal the scalar `RigidArm` methods bit for bit (NaN as NaN) on every
    /// path; returns the number of finite scalar results of each.
    fn lanes_are_the_scalar<const N: usize>(name: &str, arm: &SerialArm<N>) -> (usize, usize) {
        let rows = rows::<N>(N as u64 * 7 + 1);
        let accel: Vec<[f64; N]> = rows
            .iter()
            .map(|r| {
                let (s, tau) = state(r);
                RigidArm::acceleration(arm, &s, &tau).into()
            })
            .collect();
        let inverse: Vec<[f64; N]> = rows
            .iter()
            .map(|r| {
                let (s, ddq) = state(r);
                RigidArm::inverse_dynamics(arm, &s.q, &s.dq, &ddq).into()
            })
            .collect();
        let finite = |v: &[[f64; N]]| v.iter().filter(|r| r.iter().all(|x| x.is_finite())).count();
        for path in [Path::Scalar]
            .into_iter()
            .chain(vector_paths_here("serial lane forms"))
        {
            for (inv, want) in [(false, &accel), (true, &inverse)] {
                let task = Dynamics {
                    arm,
                    rows: &rows,
                    inverse: inv,
                };
                let got = run_on(path, task);
                let (g, w) = (bits_nan_as_nan(&got), bits_nan_as_nan(want));
                for (k, (a, b)) in g.iter().zip(&w).enumerate() {
                    assert_eq!(
                        a, b,
                        "{name}, {path:?}, inverse {inv}, row {k} {:?}: {:?} against {:?}",
                        rows[k], got[k], want[k]
                    );
                }
                assert_eq!(g.len(), w.len());
            }
        }
        (finite(&accel), finite(&inverse))
    }

    /// A 3-joint planar arm with its middle joint prismatic (along its frame's x, turned 0.3 rad
    /// about z), its last joint about a tilted axis, friction on the prismatic joint.
    fn with_prismatic() -> SerialArm<3> {
        let mut chain = robots::planar(3).unwrap();
        let l = &mut chain.links[1];
        l.kind = JointKind::Prismatic;
        l.axis = Vector3::x();
        l.rotation = nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), 0.3).into_inner();
        l.viscous = 0.4;
        l.coulomb = 0.2;
        chain.links[2].axis = Vector3::new(0.0, 0.6, 0.8);
        chain.try_into_static::<3>().unwrap()
    }

    /// The Panda with armature and friction (viscous and Coulomb) on every joint.
    fn panda_with_friction() -> SerialArm<7> {
        let mut chain = robots::panda().unwrap();
        for (k, l) in chain.links.iter_mut().enumerate() {
            l.armature = 0.1 * (k + 1) as f64;
            l.viscous = 0.5;
            l.coulomb = 0.3 + 0.1 * k as f64;
        }
        chain.try_into_static::<7>().unwrap()
    }

    fn arm<const N: usize>(c: SerialChain) -> SerialArm<N> {
        c.try_into_static::<N>().unwrap()
    }

    /// `acceleration_lanes` and `inverse_dynamics_lanes` are the scalar `RigidArm::acceleration`
    /// and `inverse_dynamics` bit for bit (NaN as NaN) on every path, for arms of 1, 2, 3 (one
    /// prismatic joint, a tilted axis, friction), 6 (the UR5: axes that are not `z`) and 7
    /// joints (the Panda, bare and with friction and armature), on random rows and special ones.
    #[test]
    fn lane_forms_are_the_scalar_arms() {
        let counts = [
            lanes_are_the_scalar("planar 1", &arm::<1>(robots::planar(1).unwrap())),
            lanes_are_the_scalar("arm2", &arm::<2>(robots::arm2().unwrap())),
            lanes_are_the_scalar("prismatic 3", &with_prismatic()),
            lanes_are_the_scalar("ur5", &arm::<6>(robots::ur5().unwrap())),
            lanes_are_the_scalar("panda", &arm::<7>(robots::panda().unwrap())),
            lanes_are_the_scalar("panda with friction", &panda_with_friction()),
        ];
        for (a, i) in counts {
            // Most rows are ordinary; the specials give NaN and infinities in the rest.
            assert!(a > 3000 && i > 3000, "{counts:?}");
            assert!(a < 4096 && i < 4096, "{counts:?}");
        }
    }

    /// The factor and the solve of `cholesky_lanes` in one lane (`f64`) are nalgebra's
    /// `Cholesky::new` and `solve` bit for bit (NaN as NaN), and it refuses exactly the matrices
    /// nalgebra refuses; every vector path gives the `f64` bits. Random positive definite
    /// matrices (well and badly conditioned), and indefinite, semidefinite, negative, zero,
    /// NaN, infinite and huge ones, of sizes 1, 2, 3 and 7.
    #[test]
    fn cholesky_is_nalgebras() {
        cholesky_case::<1>();
        cholesky_case::<2>();
        cholesky_case::<3>();
        cholesky_case::<7>();
    }

    struct Chol<'a, const N: usize>(&'a [([[f64; N]; N], [f64; N])]);

    impl<const N: usize> LaneTask for Chol<'_, N> {
        type Output = Vec<([f64; N], bool)>;
        #[inline(always)]
        fn run<L: Lane>(self) -> Self::Output {
            let mut out = Vec::new();
            for group in self.0.chunks_exact(L::LANES) {
                let mut m = [[zero::<L>(); N]; N];
                let mut b = [zero::<L>(); N];
                for i in 0..N {
                    let mut bi = zero::<L>().to_array();
                    for (lane, (_, rb)) in bi.as_mut().iter_mut().zip(group) {
                        *lane = rb[i];
                    }
                    b[i] = L::from_array(bi);
                    for j in 0..N {
                        let mut a = zero::<L>().to_array();
                        for (lane, (rm, _)) in a.as_mut().iter_mut().zip(group) {
                            *lane = rm[i][j];
                        }
                        m[i][j] = L::from_array(a);
                    }
                }
                let (l, ok) = cholesky_lanes(m);
                let x = cholesky_solve_lanes(&l, b).map(|v| v.to_array());
                for lane in 0..L::LANES {
                    let mut r = [0.0; N];
                    for (ri, xi) in r.iter_mut().zip(&x) {
                        *ri = xi.as_ref()[lane];
                    }
                    out.push((r, ok.bitmask() >> lane & 1 == 1));
                }
            }
            out
        }
    }

    fn cholesky_case<const N: usize>() {
        let mut rng = ChaCha8Rng::seed_from_u64(70 + N as u64);
        let mut cases: Vec<([[f64; N]; N], [f64; N])> = Vec::new();
        for k in 0..2048 {
            let a = SMatrix::<f64, N, N>::from_fn(|_, _| rng.random::<f64>() - 0.5);
            let shift = [1e-3, 1.0, 1e-12, 0.0, -0.5][k % 5];
            let mut m = a * a.transpose() + SMatrix::<f64, N, N>::identity() * shift;
            let b: [f64; N] = std::array::from_fn(|_| 10.0 * (rng.random::<f64>() - 0.5));
            if k % 7 == 3 {
                let (i, j) = (rng.random_range(0..N), rng.random_range(0..N));
                let v = [f64::NAN, f64::INFINITY, -1.0, 0.0, -0.0, 1e300, 1e-310][k / 7 % 7];
                m[(i, j)] = v;
                m[(j, i)] = v;
            }
            cases.push((
                std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)])),
                b,
            ));
        }
        let want: Vec<([u64; N], bool)> = cases
            .iter()
            .map(|(m, b)| {
                let m = SMatrix::<f64, N, N>::from_fn(|i, j| m[i][j]);
                match Cholesky::new(m) {
                    Some(c) => {
                        let x: [f64; N] = c.solve(&SVector::from(*b)).into();
                        (bits_nan_as_nan(&[x])[0], true)
                    }
                    None => ([0; N], false),
                }
            })
            .collect();
        let refused = want.iter().filter(|w| !w.1).count();
        assert!(refused > 300 && refused < 1500, "{N}: {refused}");
        let scalar = run_on(Path::Scalar, Chol(&cases));
        for path in [Path::Scalar]
            .into_iter()
            .chain(vector_paths_here("cholesky_lanes"))
        {
            let got = run_on(path, Chol(&cases));
            assert_eq!(got.len(), cases.len());
            for (k, ((x, ok), w)) in got.iter().zip(&want).enumerate() {
                assert_eq!(*ok, w.1, "{N}, {path:?}, case {k}: {:?}", cases[k]);
                if *ok {
                    assert_eq!(bits_nan_as_nan(&[*x])[0], w.0, "{N}, {path:?}, case {k}");
                } else {
                    // A refused lane: the same (meaningless) bits as the scalar twin's.
                    let s = bits_nan_as_nan(&[scalar[k].0])[0];
                    assert_eq!(bits_nan_as_nan(&[*x])[0], s, "{N}, {path:?}, case {k}");
                }
            }
        }
    }

    /// The one-pass inverse dynamics is the product of the three matrices `M q'' + C q' + G`
    /// (the trait default it replaces; `C` the Christoffel matrix of the dual CRBA) within
    /// 2e-14 of the terms' size, and the RNEA's `tau` less friction within 2e-14 too; `q''`
    /// is `M^-1 (tau - C q' - G - friction)` by the CRBA and nalgebra's Cholesky within 1e-11
    /// of its size. Random states on the shipped robots and the test arms.
    #[test]
    fn one_pass_forms_agree_with_the_compositions() {
        compositions("panda", &arm::<7>(robots::panda().unwrap()));
        compositions("panda with friction", &panda_with_friction());
        compositions("ur5", &arm::<6>(robots::ur5().unwrap()));
        compositions("puma560", &arm::<6>(robots::puma560().unwrap()));
        compositions("prismatic 3", &with_prismatic());
        compositions("planar 1", &arm::<1>(robots::planar(1).unwrap()));
    }

    fn compositions<const N: usize>(name: &str, arm: &SerialArm<N>) {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let mut worst = [0.0f64; 3];
        for _ in 0..2000 {
            let mut draw =
                |s: f64| SVector::<f64, N>::from_fn(|_, _| s * (rng.random::<f64>() - 0.5));
            let (q, dq, ddq, tau) = (draw(8.0), draw(6.0), draw(20.0), draw(100.0));
            let m = arm.mass_matrix(&q);
            let (mq, cq, g) = (m * ddq, arm.coriolis(&q, &dq) * dq, arm.gravity(&q));
            let id = RigidArm::inverse_dynamics(arm, &q, &dq, &ddq);
            let scale = mq.abs().max() + cq.abs().max() + g.abs().max();
            let e0 = (id - (mq + cq + g)).abs().max() / scale;
            let e1 = (id - (arm.rnea(&q, &dq, &ddq) - arm.friction(&dq)))
                .abs()
                .max()
                / scale;
            let rhs = tau - arm.nonlinear(&q, &dq) - arm.friction(&dq);
            let x = Cholesky::new(m).unwrap().solve(&rhs);
            let a = RigidArm::acceleration(arm, &State::new(q, dq), &tau);
            let e2 = (a - x).abs().max() / x.abs().max().max(1.0);
            for (w, e) in worst.iter_mut().zip([e0, e1, e2]) {
                *w = w.max(e);
            }
        }
        eprintln!("{name}: worst relative differences {worst:?}");
        assert!(worst[0] <= 2e-14 && worst[1] <= 2e-14, "{name}: {worst:?}");
        assert!(worst[2] <= 1e-11, "{name}: {worst:?}");
    }
}
