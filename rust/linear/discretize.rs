//! Zero-order-hold discretisation (eq. 6: `A = exp(Al Ts)`, `B = int_0^Ts exp(Al t) dt Bl`)
//! through the block matrix exponential `exp([[Al, Bl], [0, 0]] Ts)`: for any size (`zoh`), and
//! for a plant's linearization in blocks (`Discretize`).

use nalgebra::allocator::Allocator;
use nalgebra::{Const, DefaultAllocator, Dim, DimAdd, DimMin, DimSum, OMatrix, SMatrix};

use super::structured::rigid_zoh;
use crate::error::{check_finite, check_positive, Error, Result};
use crate::plant::Linearization;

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

/// The discrete model `s(t+1) = A s(t) + B u(t)` (eq. 6) in `N x N` blocks, laid out as
/// `Linearization`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DiscreteModel<const N: usize, const K: usize> {
    pub a: [[SMatrix<f64, N, N>; K]; K],
    pub b: [SMatrix<f64, N, N>; K],
}

impl<const N: usize, const K: usize> DiscreteModel<N, K> {
    /// `A` and `B` as flat column-major vectors of `(NK)^2` and `NK N` entries.
    pub fn to_flat(&self) -> (Vec<f64>, Vec<f64>) {
        let s = N * K;
        let mut a = vec![0.0; s * s];
        let mut b = vec![0.0; s * N];
        for bj in 0..K {
            for bi in 0..K {
                for j in 0..N {
                    for i in 0..N {
                        a[(bj * N + j) * s + bi * N + i] = self.a[bi][bj][(i, j)];
                    }
                }
            }
        }
        for bi in 0..K {
            for j in 0..N {
                for i in 0..N {
                    b[j * s + bi * N + i] = self.b[bi][(i, j)];
                }
            }
        }
        (a, b)
    }

    /// The inverse of `to_flat` (column-major `A`, `B`; lengths checked by the caller).
    pub fn from_flat(a: &[f64], b: &[f64]) -> Self {
        let s = N * K;
        Self {
            a: std::array::from_fn(|bi| {
                std::array::from_fn(|bj| SMatrix::from_fn(|i, j| a[(bj * N + j) * s + bi * N + i]))
            }),
            b: std::array::from_fn(|bi| SMatrix::from_fn(|i, j| b[j * s + bi * N + i])),
        }
    }
}

/// `Dims<N, K>` carries the stacked sizes `NK` and `NK + N` that stable Rust cannot compute
/// from `N` and `K` in a type, so that the discretisation of a plant runs on stack matrices
/// (no allocation).
pub struct Dims<const N: usize, const K: usize>;

/// Zero-order hold of a plant's linearization, for the `(N, K)` that have it (one line of
/// `impl_discretize!` each).
pub trait Discretize<const N: usize, const K: usize> {
    fn discretize(lin: &Linearization<N, K>, ts: f64) -> Result<DiscreteModel<N, K>>;
}

/// The structured hold (structured.rs) when the linearization is a rigid arm's
/// (`K = 2`, `q' = q'` exactly: zero and identity top blocks, no input on positions) and inside
/// its proven range; `None` otherwise.
fn discrete_rigid<const N: usize, const K: usize>(
    lin: &Linearization<N, K>,
    ts: f64,
) -> Option<DiscreteModel<N, K>> {
    if K != 2
        || lin.a[0][0] != SMatrix::<f64, N, N>::zeros()
        || lin.a[0][1] != SMatrix::<f64, N, N>::identity()
        || lin.b[0] != SMatrix::<f64, N, N>::zeros()
    {
        return None;
    }
    let (a, b) = rigid_zoh(&lin.a[1][0], &lin.a[1][1], &lin.b[1], ts)?;
    if !a
        .iter()
        .flatten()
        .chain(b.iter())
        .all(|m| m.iter().all(|v| v.is_finite()))
    {
        return None;
    }
    Some(DiscreteModel {
        a: std::array::from_fn(|bi| std::array::from_fn(|bj| a[bi][bj])),
        b: std::array::from_fn(|bi| b[bi]),
    })
}

/// Stacks the blocks into `S x S` and `S x N` matrices (`S = N K`), discretises, splits again;
/// a rigid arm's linearization takes the structured route instead (same result to rounding,
/// several times faster).
#[inline]
fn discrete_static<const N: usize, const K: usize, const S: usize, const T: usize>(
    lin: &Linearization<N, K>,
    ts: f64,
) -> Result<DiscreteModel<N, K>>
where
    Const<S>: DimAdd<Const<N>, Output = Const<T>>,
    Const<T>: DimMin<Const<T>, Output = Const<T>>,
{
    const { assert!(S == N * K) };
    // A bad `Ts` takes no structured route (`rigid_zoh` refuses it) and is named below.
    if let Some(model) = discrete_rigid(lin, ts) {
        return Ok(model);
    }
    discrete_general::<N, K, S, T>(lin, ts)
}

/// The general route of `discrete_static`: the exponential of the stacked augmented matrix.
/// Out of line, so that the structured route inlines into its callers without it.
#[inline(never)]
fn discrete_general<const N: usize, const K: usize, const S: usize, const T: usize>(
    lin: &Linearization<N, K>,
    ts: f64,
) -> Result<DiscreteModel<N, K>>
where
    Const<S>: DimAdd<Const<N>, Output = Const<T>>,
    Const<T>: DimMin<Const<T>, Output = Const<T>>,
{
    check_positive("Ts", ts)?;
    let mut al = SMatrix::<f64, S, S>::zeros();
    let mut bl = SMatrix::<f64, S, N>::zeros();
    for bi in 0..K {
        for bj in 0..K {
            al.fixed_view_mut::<N, N>(bi * N, bj * N)
                .copy_from(&lin.a[bi][bj]);
        }
        bl.fixed_view_mut::<N, N>(bi * N, 0).copy_from(&lin.b[bi]);
    }
    // A stiff model (a flexible joint: large but oscillatory entries) beyond the norm the hold
    // accepts in one piece: the hold over `ts / 2^j`, squared `j` times
    // (`A_2h = A_h^2`, `B_2h = A_h B_h + B_h`); a truly unstable one still overflows and is
    // refused below. Rigid arms (`K = 2`) keep the plain refusal.
    let norm = (0..S)
        .map(|j| al.column(j).lp_norm(1) * ts)
        .chain((0..N).map(|j| bl.column(j).lp_norm(1) * ts))
        .fold(0.0, f64::max);
    let halvings = if K > 2 && norm.is_finite() && norm > ZOH_NORM_LIMIT {
        (norm / ZOH_NORM_LIMIT).log2().ceil().clamp(0.0, 64.0) as i32
    } else {
        0
    };
    let (mut a, mut b) = zoh(&al, &bl, ts / 2f64.powi(halvings))?;
    for _ in 0..halvings {
        b = a * b + b;
        a = a * a;
    }
    if !a.iter().chain(b.iter()).all(|v| v.is_finite()) {
        return Err(Error::parameter(
            "Al",
            "the discretisation overflows (the linearization is unstable over Ts)",
        ));
    }
    Ok(DiscreteModel {
        a: std::array::from_fn(|bi| {
            std::array::from_fn(|bj| a.fixed_view::<N, N>(bi * N, bj * N).into_owned())
        }),
        b: std::array::from_fn(|bi| b.fixed_view::<N, N>(bi * N, 0).into_owned()),
    })
}

macro_rules! impl_discretize {
    ($(($n:literal, $k:literal) => ($s:literal, $t:literal)),* $(,)?) => {$(
        impl Discretize<$n, $k> for Dims<$n, $k> {
            #[inline]
            fn discretize(lin: &Linearization<$n, $k>, ts: f64) -> Result<DiscreteModel<$n, $k>> {
                discrete_static::<$n, $k, $s, $t>(lin, ts)
            }
        }
    )*};
}

// Rigid arms (`K = 2`) with 1 to 7 joints. A plant with another state layout adds its line.
impl_discretize!(
    (1, 2) => (2, 3), (2, 2) => (4, 6), (3, 2) => (6, 9), (4, 2) => (8, 12),
    (5, 2) => (10, 15), (6, 2) => (12, 18), (7, 2) => (14, 21),
);
// Flexible-joint arms (`K = 4`: `[q, theta, q', theta']`).
impl_discretize!((1, 4) => (4, 5), (2, 4) => (8, 10));
// Hydraulic arms (`K = 3`: `[q, q', P_L]`).
impl_discretize!((1, 3) => (3, 4), (2, 3) => (6, 8));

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
