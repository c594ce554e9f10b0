//! Zero-order-hold discretisation (eq. 6: `A = exp(Al Ts)`, `B = int_0^Ts exp(Al t) dt Bl`)
//! through the block matrix exponential `exp([[Al, Bl], [0, 0]] Ts)`, and the output model
//! that the laws use.

use nalgebra::allocator::Allocator;
use nalgebra::{Const, DefaultAllocator, Dim, DimAdd, DimMin, DimSum, OMatrix, SMatrix, SVector};

use crate::error::{check_finite, check_non_negative, check_positive, Error, Result};
use crate::plant::AccelJacobian;

/// Largest 1-norm of `[[Al, Bl], [0, 0]] Ts` accepted. nalgebra's `exp` picks its squaring count
/// from the norm and unwraps an LU solve; beyond this bound the result overflows anyway
/// (`exp(700)` is the largest finite double), so such inputs are refused instead.
pub const ZOH_NORM_LIMIT: f64 = 500.0;

/// A discrete pair `(A, B)` with `S` states and `M` inputs.
pub type DiscretePair<S, M> = (OMatrix<f64, S, S>, OMatrix<f64, S, M>);

/// `(A, B)` of the zero-order hold of `s' = Al s + Bl u` over `ts`, for static or dynamic sizes.
pub fn zoh<S, M>(
    al: &OMatrix<f64, S, S>,
    bl: &OMatrix<f64, S, M>,
    ts: f64,
) -> Result<DiscretePair<S, M>>
where
    S: Dim + DimAdd<M>,
    M: Dim,
    DimSum<S, M>: DimMin<DimSum<S, M>, Output = DimSum<S, M>>,
    DefaultAllocator: Allocator<S, S>
        + Allocator<S, M>
        + Allocator<DimSum<S, M>, DimSum<S, M>>
        + Allocator<DimSum<S, M>>,
{
    check_positive("Ts", ts)?;
    check_finite("Al", al.iter())?;
    check_finite("Bl", bl.iter())?;
    let (s_dim, m_dim) = bl.shape_generic();
    if al.nrows() != bl.nrows() {
        return Err(Error::shape(
            "Bl",
            format!("({}, m)", al.nrows()),
            format!("{:?}", bl.shape()),
        ));
    }
    let n = s_dim.value();
    let m = m_dim.value();
    let t_dim = s_dim.add(m_dim);
    let mut aug = OMatrix::<f64, DimSum<S, M>, DimSum<S, M>>::zeros_generic(t_dim, t_dim);
    for j in 0..n {
        for i in 0..n {
            aug[(i, j)] = al[(i, j)] * ts;
        }
    }
    for j in 0..m {
        for i in 0..n {
            aug[(i, n + j)] = bl[(i, j)] * ts;
        }
    }
    let norm = aug.column_iter().map(|c| c.lp_norm(1)).fold(0.0, f64::max);
    if !norm.is_finite() || norm > ZOH_NORM_LIMIT {
        return Err(Error::parameter(
            "Al",
            format!("||[Al Bl] Ts||_1 = {norm:.3e} exceeds {ZOH_NORM_LIMIT}: the discretisation would overflow"),
        ));
    }
    let e = aug.exp();
    check_finite("Al", e.iter())?;
    let mut a = OMatrix::<f64, S, S>::zeros_generic(s_dim, s_dim);
    let mut b = OMatrix::<f64, S, M>::zeros_generic(s_dim, m_dim);
    for j in 0..n {
        for i in 0..n {
            a[(i, j)] = e[(i, j)];
        }
    }
    for j in 0..m {
        for i in 0..n {
            b[(i, j)] = e[(i, n + j)];
        }
    }
    Ok((a, b))
}

/// The discrete model seen through the output `y = C s`, `C = [I, kappa I]` (eq. 6 and the lead
/// output of pitfall P1; `kappa = 0` is the paper's `y = q`): `y(t+1) = CA_q q + CA_dq q' + CB u + C D`.
/// This is all the laws need of `(A, B)`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct OutputModel<const N: usize> {
    pub ca_q: SMatrix<f64, N, N>,
    pub ca_dq: SMatrix<f64, N, N>,
    pub cb: SMatrix<f64, N, N>,
}

impl<const N: usize> OutputModel<N> {
    /// `C A s + C B u` without the disturbance.
    pub fn predict(
        &self,
        q: &SVector<f64, N>,
        dq: &SVector<f64, N>,
        u: &SVector<f64, N>,
    ) -> SVector<f64, N> {
        self.ca_q * q + self.ca_dq * dq + self.cb * u
    }
}

/// `Joints<N>` carries the sizes `2N` and `3N` that stable Rust cannot compute from `N` in a
/// type, so that the discretisation of an `N`-joint arm runs on stack matrices (no allocation).
pub struct Joints<const N: usize>;

/// Discretisation of a rigid arm's continuous linearization, for joint counts that have it.
pub trait Discretize<const N: usize> {
    /// The full discrete `(A, B)` as flat column-major vectors of `(2N)^2` and `2N * N` entries.
    fn discrete_ab(jac: &AccelJacobian<N>, ts: f64) -> Result<(Vec<f64>, Vec<f64>)>;
    /// The output model for `C = [I, kappa I]`. Allocation-free.
    fn output_model(jac: &AccelJacobian<N>, ts: f64, kappa: f64) -> Result<OutputModel<N>>;
}

/// `Al = [[0, I], [d_q, d_dq]]`, `Bl = [[0], [d_tau]]` as stack matrices of size `S = 2N`.
fn continuous<const N: usize, const S: usize>(
    jac: &AccelJacobian<N>,
) -> (SMatrix<f64, S, S>, SMatrix<f64, S, N>) {
    const { assert!(S == 2 * N) };
    let mut al = SMatrix::<f64, S, S>::zeros();
    let mut bl = SMatrix::<f64, S, N>::zeros();
    al.fixed_view_mut::<N, N>(0, N).fill_with_identity();
    al.fixed_view_mut::<N, N>(N, 0).copy_from(&jac.d_q);
    al.fixed_view_mut::<N, N>(N, N).copy_from(&jac.d_dq);
    bl.fixed_view_mut::<N, N>(N, 0).copy_from(&jac.d_tau);
    (al, bl)
}

fn discrete_static<const N: usize, const S: usize, const T: usize>(
    jac: &AccelJacobian<N>,
    ts: f64,
) -> Result<(SMatrix<f64, S, S>, SMatrix<f64, S, N>)>
where
    Const<S>: DimAdd<Const<N>, Output = Const<T>>,
    Const<T>: DimMin<Const<T>, Output = Const<T>>,
{
    let (al, bl) = continuous::<N, S>(jac);
    zoh(&al, &bl, ts)
}

fn output_static<const N: usize, const S: usize, const T: usize>(
    jac: &AccelJacobian<N>,
    ts: f64,
    kappa: f64,
) -> Result<OutputModel<N>>
where
    Const<S>: DimAdd<Const<N>, Output = Const<T>>,
    Const<T>: DimMin<Const<T>, Output = Const<T>>,
{
    check_non_negative("kappa", kappa)?;
    let (a, b) = discrete_static::<N, S, T>(jac, ts)?;
    // C = [I, kappa I]: C X = X_top + kappa X_bottom.
    let ca = a.fixed_view::<N, S>(0, 0) + a.fixed_view::<N, S>(N, 0) * kappa;
    let cb = b.fixed_view::<N, N>(0, 0) + b.fixed_view::<N, N>(N, 0) * kappa;
    Ok(OutputModel {
        ca_q: ca.fixed_view::<N, N>(0, 0).into_owned(),
        ca_dq: ca.fixed_view::<N, N>(0, N).into_owned(),
        cb,
    })
}

macro_rules! impl_discretize {
    ($($n:literal => ($s:literal, $t:literal)),* $(,)?) => {$(
        impl Discretize<$n> for Joints<$n> {
            fn discrete_ab(jac: &AccelJacobian<$n>, ts: f64) -> Result<(Vec<f64>, Vec<f64>)> {
                let (a, b) = discrete_static::<$n, $s, $t>(jac, ts)?;
                Ok((a.as_slice().to_vec(), b.as_slice().to_vec()))
            }
            fn output_model(jac: &AccelJacobian<$n>, ts: f64, kappa: f64) -> Result<OutputModel<$n>> {
                output_static::<$n, $s, $t>(jac, ts, kappa)
            }
        }
    )*};
}

impl_discretize!(1 => (2, 3), 2 => (4, 6), 3 => (6, 9), 4 => (8, 12), 5 => (10, 15), 6 => (12, 18), 7 => (14, 21));

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{DMatrix, Matrix2};

    #[test]
    fn double_integrator_has_closed_form() {
        let al = Matrix2::new(0.0, 1.0, 0.0, 0.0);
        let bl = SMatrix::<f64, 2, 1>::new(0.0, 1.0);
        let h = 0.01;
        let (a, b) = zoh(&al, &bl, h).unwrap();
        assert_eq!(a, Matrix2::identity() + al * h);
        let expected = bl * h + al * bl * (h * h / 2.0);
        assert!((b - expected).amax() <= 4.0 * f64::EPSILON * h);
    }

    #[test]
    fn static_and_dynamic_sizes_agree() {
        let al = SMatrix::<f64, 3, 3>::new(0.1, -0.4, 0.2, 0.3, -1.0, 0.5, 0.0, 0.7, -0.2);
        let bl = SMatrix::<f64, 3, 2>::new(1.0, 0.0, 0.5, -0.3, 0.2, 0.9);
        let (a, b) = zoh(&al, &bl, 0.1).unwrap();
        let ad = DMatrix::from_column_slice(3, 3, al.as_slice());
        let bd = DMatrix::from_column_slice(3, 2, bl.as_slice());
        let (a2, b2) = zoh(&ad, &bd, 0.1).unwrap();
        assert_eq!(a.as_slice(), a2.as_slice());
        assert_eq!(b.as_slice(), b2.as_slice());
    }

    #[test]
    fn refuses_bad_inputs_instead_of_panicking() {
        let al = DMatrix::from_element(2, 2, 1e6);
        let bl = DMatrix::from_element(2, 1, 1.0);
        assert!(matches!(zoh(&al, &bl, 1.0), Err(Error::Parameter { .. })));
        let nan = DMatrix::from_element(2, 2, f64::NAN);
        assert!(matches!(zoh(&nan, &bl, 0.1), Err(Error::Parameter { .. })));
        assert!(matches!(zoh(&al, &bl, 0.0), Err(Error::Parameter { .. })));
        let wrong = DMatrix::from_element(3, 1, 1.0);
        assert!(matches!(zoh(&al, &wrong, 0.1), Err(Error::Shape { .. })));
    }
}
