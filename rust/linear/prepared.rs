//! The linear model a law uses at one step (eqs. 3-6), prepared once: the output model, the
//! inverse of `CB` with its condition number, and what the law derives from it (DITSMPC's
//! predictive gains; nothing for the others).

use nalgebra::{SMatrix, SVector};

use super::binary::{exponent, power_of_two, MANTISSA};
use super::discretize::{Dims, DiscreteModel, Discretize};
use super::output::{OutputMap, OutputModel};
use crate::control::law::{AnyLaw, LawData};
use crate::error::{Error, Result};
use crate::plant::{FullState, Linearization, Plant};

/// Everything the law needs of one linearization. Absolute coordinates: the affine remainder
/// (gravity at the operating point, linearization error) stays inside `D` and is absorbed by the
/// delay estimate (eq. 15).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PreparedModel<const N: usize, const K: usize> {
    /// The discrete model `(A, B)` itself (the state observer `kalman_state` uses it).
    pub discrete: DiscreteModel<N, K>,
    pub output: OutputModel<N, K>,
    pub cb_inv: SMatrix<f64, N, N>,
    /// 1-norm condition number of `CB`.
    pub condition: f64,
    /// The law's own part of the model (e.g. DITSMPC's `K_h`, `K_g`).
    pub law: LawData<N>,
}

/// A small matrix on one line, row by row: `[[a, b], [c, d]]`.
fn rows<const N: usize>(m: &SMatrix<f64, N, N>) -> String {
    let row = |i: usize| {
        format!(
            "[{}]",
            (0..N)
                .map(|j| format!("{:e}", m[(i, j)]))
                .collect::<Vec<_>>()
                .join(", ")
        )
    };
    format!("[{}]", (0..N).map(row).collect::<Vec<_>>().join(", "))
}

/// `2f64.powi(x.log2().round() as i32)` for a finite `x > 0`, read from the exponent bits:
/// `2^e` or `2^(e+1)` for `x = m 2^e` as `m` lies below or above `sqrt 2`. Near that boundary
/// (within `2^-20` relative, where libm's rounded `log2` decides) and for subnormal `x` or a
/// result outside the normal range, the libm formula itself.
fn nearest_power_of_two(x: f64) -> f64 {
    const SQRT_2_MANTISSA: u64 = std::f64::consts::SQRT_2.to_bits() & MANTISSA;
    let mantissa = x.to_bits() & MANTISSA;
    let k = exponent(x) + i32::from(mantissa > SQRT_2_MANTISSA);
    if x.is_normal() && mantissa.abs_diff(SQRT_2_MANTISSA) > 1 << 32 && (-1022..=1023).contains(&k)
    {
        power_of_two(k)
    } else {
        2f64.powi(x.log2().round() as i32)
    }
}

impl<const N: usize, const K: usize> PreparedModel<N, K> {
    /// Inverts `CB` (refusing a singular or badly conditioned one, beyond `max_condition`) and
    /// lets the law prepare its part.
    #[inline]
    pub fn new(
        discrete: DiscreteModel<N, K>,
        output: OutputModel<N, K>,
        max_condition: f64,
        law: &AnyLaw<N>,
    ) -> Result<Self> {
        let cb = output.cb;
        if !cb.iter().all(|v| v.is_finite()) {
            return Err(Error::model(
                "CB",
                format!("C B = {} is not finite", rows(&cb)),
            ));
        }
        // Invert `CB / 2^k` with `2^k` near its largest entry, then divide by `2^k`: exact scaling
        // (bit-identical to the plain inverse when nothing over- or underflows) that keeps the
        // determinant of a very large or very small but well-conditioned `CB` representable.
        let largest = cb.amax();
        let scale = if largest > 0.0 {
            nearest_power_of_two(largest)
        } else {
            1.0
        };
        // `x / 2^k` and `x * 2^-k` are the same rounding of the same number (`2^-k` is exact):
        // one division instead of `2 N^2`.
        let inv_scale = 1.0 / scale;
        let inverse = (cb * inv_scale).try_inverse().map(|m| m * inv_scale);
        let Some(cb_inv) = inverse.filter(|m| m.iter().all(|v| v.is_finite())) else {
            return Err(Error::model(
                "CB",
                format!(
                    "C B = {} is singular (condition number infinite)",
                    rows(&cb)
                ),
            ));
        };
        let one_norm =
            |m: &SMatrix<f64, N, N>| m.column_iter().map(|c| c.lp_norm(1)).fold(0.0, f64::max);
        let condition = one_norm(&cb) * one_norm(&cb_inv);
        // A norm product below 1 means the computed inverse is not one (it under- or overflowed).
        if condition < 1.0 - 1e-9 {
            return Err(Error::model(
                "CB",
                format!("C B = {} could not be inverted accurately", rows(&cb)),
            ));
        }
        if !condition.is_finite() || condition > max_condition {
            return Err(Error::model(
                "CB",
                format!("C B is badly conditioned: condition number {condition:.3e} > max_condition = {:.3e}", max_condition),
            ));
        }
        let law = law.prepare(&cb)?;
        Ok(Self {
            discrete,
            output,
            cb_inv,
            condition,
            law,
        })
    }

    /// The model linearized at `(s, u)` and seen through `output`.
    #[inline]
    pub fn at_point<P: Plant<N, K>>(
        plant: &P,
        s: &FullState<N, K>,
        u: &SVector<f64, N>,
        ts: f64,
        output: &OutputMap<N, K>,
        max_condition: f64,
        law: &AnyLaw<N>,
    ) -> Result<Self>
    where
        Dims<N, K>: Discretize<N, K>,
    {
        Self::from_linearization(
            &plant.model_linearization(s, u),
            ts,
            output,
            max_condition,
            law,
        )
    }

    /// The model of the continuous linearization `lin`, held over `ts` and seen through
    /// `output`.
    #[inline]
    pub fn from_linearization(
        lin: &Linearization<N, K>,
        ts: f64,
        output: &OutputMap<N, K>,
        max_condition: f64,
        law: &AnyLaw<N>,
    ) -> Result<Self>
    where
        Dims<N, K>: Discretize<N, K>,
    {
        // Read where `discretize` returned it: a move out of the `Result` costs copies of the
        // 192-byte model on the 2-DOF arm (callgrind).
        let made = Dims::<N, K>::discretize(lin, ts);
        let d = match &made {
            Ok(d) => d,
            Err(err) => return Err(err.clone()),
        };
        Self::new(*d, output.project(d), max_condition, law)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// The formula `nearest_power_of_two` replaces.
    fn libm(x: f64) -> f64 {
        2f64.powi(x.log2().round() as i32)
    }

    #[test]
    fn nearest_power_of_two_is_the_libm_formula() {
        let boundary = std::f64::consts::SQRT_2.to_bits() & MANTISSA;
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let mut checked = 0;
        for exponent in 0..0x7ffu64 {
            // Random mantissas, the powers of two, and mantissas about the boundary and the
            // edges of the band left to libm.
            let mut mantissas: Vec<u64> = (0..64).map(|_| rng.random::<u64>() & MANTISSA).collect();
            mantissas.extend([0, 1, MANTISSA]);
            for centre in [boundary, boundary - (1 << 32), boundary + (1 << 32)] {
                mantissas.extend((0..16).map(|d| centre - 8 + d));
            }
            for m in mantissas {
                let x = f64::from_bits((exponent << 52) | m);
                assert_eq!(
                    nearest_power_of_two(x).to_bits(),
                    libm(x).to_bits(),
                    "x = {x:e}"
                );
                checked += 1;
            }
        }
        for x in [
            f64::MIN_POSITIVE,
            5e-324,
            1e-310,
            f64::MAX,
            1.0,
            1e300,
            1e-300,
        ] {
            assert_eq!(
                nearest_power_of_two(x).to_bits(),
                libm(x).to_bits(),
                "x = {x:e}"
            );
        }
        assert!(checked > 200_000);
    }
}
