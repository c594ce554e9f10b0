//! Test inputs and the path comparison shared by the lane kernels' tests and the lane plants'.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::trig::SIN_COS_LIMIT;
use super::{Lane, Path};

/// The spacing of the doubles at `|v|` (the distance to the next larger magnitude).
pub fn ulp(v: f64) -> f64 {
    let a = v.abs();
    if !a.is_finite() {
        return f64::NAN;
    }
    f64::from_bits(a.to_bits() + 1) - a
}

/// The special values every kernel sees.
pub fn specials() -> Vec<f64> {
    let mut v = vec![
        0.0,
        -0.0,
        f64::from_bits(1),
        -f64::from_bits(1),
        f64::MIN_POSITIVE,
        f64::MIN_POSITIVE / 3.0,
        -f64::MIN_POSITIVE,
        1.0,
        -1.0,
        f64::MAX,
        f64::MIN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NAN,
        -f64::NAN,
        f64::from_bits(0x7ff0_0000_dead_beef),
        1e300,
        -1e300,
        1e22,
    ];
    v.extend((0..64).map(|e| f64::from_bits(1u64 << e)));
    v
}

/// The neighbours `v - 3 ulp ..= v + 3 ulp` of `v`.
fn neighbours(v: f64, out: &mut Vec<f64>) {
    let b = v.to_bits();
    for d in 0..=6u64 {
        out.push(f64::from_bits((b + d).wrapping_sub(3)));
    }
}

/// At least `n` sin/cos inputs: multiples of `pi/2` and the quadrant boundaries
/// `(k + 1/2) pi/2` over the kernel's range with 3 neighbours each side, uniform over
/// `|x| <= 10` and `|x| <= LIMIT`, log-uniform magnitudes over `[1e-320, 1e10]`, random bit
/// patterns (every binade, NaN, inf), the specials. A length not a multiple of 4.
pub fn trig_inputs(n: usize) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(18);
    let mut x = specials();
    let hp = std::f64::consts::FRAC_PI_2;
    let kmax = (SIN_COS_LIMIT / hp) as i64 + 2;
    let step = (kmax / 20_000).max(1);
    let mut k = -kmax;
    while k <= kmax {
        neighbours(k as f64 * hp, &mut x);
        neighbours((k as f64 + 0.5) * hp, &mut x);
        k += step;
    }
    for k in -64..=64 {
        neighbours(k as f64 * hp, &mut x);
        neighbours((k as f64 + 0.5) * hp, &mut x);
    }
    let rest = n.saturating_sub(x.len());
    for i in 0..rest {
        let v = match i % 4 {
            0 => rng.random_range(-10.0..10.0),
            1 => rng.random_range(-SIN_COS_LIMIT..SIN_COS_LIMIT),
            2 => {
                let m = 10f64.powf(rng.random_range(-320.0..10.0));
                if rng.random::<bool>() {
                    m
                } else {
                    -m
                }
            }
            _ => f64::from_bits(rng.random::<u64>()),
        };
        x.push(v);
    }
    if x.len().is_multiple_of(4) {
        x.push(0.1);
    }
    x
}

/// At least `n` `x` for `pow_positive`: log-uniform over `[1e-310, 1e308]`, uniform over
/// `[0, 4]`, exact powers of two and their neighbours, values near 1, random bit patterns,
/// the specials. A length not a multiple of 4.
pub fn pow_inputs(n: usize) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(19);
    let mut x = specials();
    for e in -1074..1024 {
        neighbours(2f64.powi(e), &mut x);
    }
    for i in 1..1000 {
        neighbours(1.0 + i as f64 * 1e-6, &mut x);
        neighbours(1.0 - i as f64 * 1e-6, &mut x);
    }
    let rest = n.saturating_sub(x.len());
    for i in 0..rest {
        let v = match i % 4 {
            0 | 1 => 10f64.powf(rng.random_range(-310.0..308.0)),
            2 => rng.random_range(0.0..4.0),
            _ => f64::from_bits(rng.random::<u64>()),
        };
        x.push(v);
    }
    if x.len().is_multiple_of(4) {
        x.push(0.1);
    }
    x
}

/// The vector paths this CPU can run; a printed note, naming `what`, for each it lacks.
pub fn vector_paths_here(what: &str) -> Vec<Path> {
    Path::VECTOR
        .into_iter()
        .filter(|p| {
            if !p.available() {
                eprintln!(
                    "note: {what}: this CPU has no {}, its path is not tested",
                    p.name()
                );
            }
            p.available()
        })
        .collect()
}

/// The slice kernel `f` gives the same bits on every vector path the CPU has as on the scalar
/// twin (also on a 3-entry prefix; the full length is not a multiple of the lane counts); a
/// printed note for each path the CPU lacks.
pub fn assert_paths_agree<const M: usize>(
    name: &str,
    x: &[f64],
    f: impl Fn(Path, &[f64], &mut [f64], &mut [f64]) -> crate::Result<()>,
) {
    for path in vector_paths_here(name) {
        for len in [x.len(), 3] {
            let x = &x[..len];
            let run = |p| {
                let (mut a, mut b) = (vec![7.0; len], vec![7.0; len]);
                f(p, x, &mut a, &mut b).expect("path");
                (a, b)
            };
            let (sa, sb) = run(Path::Scalar);
            let (va, vb) = run(path);
            let mut bad = 0usize;
            for i in 0..len {
                for (s, v) in [(sa[i], va[i]), (sb[i], vb[i])].iter().take(M) {
                    if s.to_bits() != v.to_bits() {
                        if bad < 10 {
                            eprintln!(
                                "{name}: x = {:e} ({:#x}): scalar {s:e} {} {v:e}",
                                x[i],
                                x[i].to_bits(),
                                path.name()
                            );
                        }
                        bad += 1;
                    }
                }
            }
            assert_eq!(
                bad,
                0,
                "{name}: {bad} of {len} inputs differ between scalar and {}",
                path.name()
            );
        }
    }
}

/// `n` rigid-arm inputs `[q1, q2, q1', q2', tau1, tau2]` for the lane forms of the plants: wide
/// (several turns, fast, large torques), then every 97th replaced by a special one (+-0, NaN,
/// infinities, an angle beyond the trigonometric kernel's range), so that lane groups mix them
/// with ordinary lanes.
pub fn arm_inputs(n: usize, seed: u64) -> Vec<[f64; 6]> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let scale = [20.0, 20.0, 10.0, 10.0, 200.0, 200.0];
    let specials = [
        [0.0, -0.0, -0.0, 0.0, -0.0, 0.0],
        [f64::NAN, 0.3, 0.1, 0.0, 1.0, 2.0],
        [0.2, 0.3, f64::INFINITY, 0.0, 1.0, 2.0],
        [0.2, -0.3, 0.1, 0.0, f64::NEG_INFINITY, 2.0],
        [2.5e5, -0.3, 0.1, 0.2, 1.0, 2.0],
        [0.7, -3e5, 0.1, 0.2, 1.0, 2.0],
    ];
    (0..n)
        .map(|i| {
            if i % 97 == 5 {
                specials[(i / 97) % specials.len()]
            } else {
                std::array::from_fn(|j| scale[j] * (rng.random::<f64>() - 0.5))
            }
        })
        .collect()
}

/// Column `j` of a lane group of `L::LANES` rows as a lane.
pub fn lane_of<L: Lane, const M: usize>(group: &[[f64; M]], j: usize) -> L {
    let mut a = L::splat(0.0).to_array();
    for (v, row) in a.as_mut().iter_mut().zip(group) {
        *v = row[j];
    }
    L::from_array(a)
}

/// The bit patterns of `v`, every NaN as the canonical one (x86 leaves a NaN result's payload
/// to the operand order, so paths agree on NaN only as NaN: docs/SIMD.md).
pub fn bits_nan_as_nan<const M: usize>(v: &[[f64; M]]) -> Vec<[u64; M]> {
    v.iter()
        .map(|a| {
            a.map(|x| {
                if x.is_nan() {
                    f64::NAN.to_bits()
                } else {
                    x.to_bits()
                }
            })
        })
        .collect()
}
