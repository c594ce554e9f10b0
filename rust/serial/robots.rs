//! Robots that ship: PUMA 560, Franka Panda, UR5, n-link planar arms and the paper's 2-DOF arm.
//!
//! Sources:
//! - `puma560`: B. Armstrong, O. Khatib and J. Burdick, "The explicit dynamic model and
//!   inertial parameters of the PUMA 560 arm", Proc. IEEE ICRA 1986, pp. 510-518: modified DH
//!   parameters, link masses, centres of mass and inertias about the centres of mass, as
//!   transcribed in P. Corke's Robotics Toolbox (`puma560akb`, "using the data and conventions
//!   of Armstrong, Khatib and Burdick 1986"). Link 1's mass is not reported there (0 in the
//!   toolbox; only its inertia about joint axis 1, Izz = 0.35 kg m^2, enters the dynamics):
//!   here it is a 1 kg placeholder at the frame origin, on joint axis 1, with Ixx = Iyy =
//!   0.175 kg m^2 so the tensor is physical; since body 1 only spins about that fixed axis
//!   through a fixed centre of mass, neither changes M, C or G. `puma560` has no motor
//!   inertia and no friction; `puma560_geared` adds each motor's rotor inertia reflected through
//!   its gear, `Jm G^2` on `M`'s diagonal, with the motor inertias `Jm` and gear ratios `G` of
//!   the same paper (as transcribed in `puma560akb`: Jm = 291, 409, 299, 35, 35, 35 x 1e-6
//!   kg m^2, G = -62.6111, 107.815, -53.7063, 76.0364, 71.923, 76.686). Without it the wrist
//!   (link 6: 4e-5 kg m^2 about its axis) is unphysically light for a geared arm.
//! - `panda`, `ur5`: the URDFs of the `example-robot-data` package 6.0.0 (BSD-2-Clause; the
//!   Panda description Apache-2.0 from franka_ros, the UR5 from ros-industrial
//!   universal_robot), vendored without geometry in `python/ditsmpc/data/robots/`.
//! - `planar(n)`, `arm2()`: defined here (see their docs).

use nalgebra::{Matrix3, Vector3};
use std::f64::consts::FRAC_PI_2;

use super::dh::{DhConvention, DhLink};
use super::model::{BodyInertia, ChainLink, JointKind, SerialChain, MAX_JOINTS};
use crate::error::{Error, Result};

/// The vendored Panda URDF (geometry removed).
pub const PANDA_URDF: &str = include_str!("../../python/ditsmpc/data/robots/panda.urdf");
/// The vendored UR5 URDF (geometry removed).
pub const UR5_URDF: &str = include_str!("../../python/ditsmpc/data/robots/ur5.urdf");

fn diag(x: f64, y: f64, z: f64) -> Matrix3<f64> {
    Matrix3::from_diagonal(&Vector3::new(x, y, z))
}

/// `(alpha_{i-1}, a_{i-1}, d_i, mass, com, principal inertias)`.
type Row = (f64, f64, f64, f64, [f64; 3], [f64; 3]);

/// The PUMA 560 of Armstrong, Khatib and Burdick (1986), modified DH (6 joints).
pub fn puma560_dh() -> [DhLink; 6] {
    // (alpha_{i-1}, a_{i-1}, d_i, m, r, (Ixx, Iyy, Izz)): AKB 1986 via Corke's puma560akb.
    let rows: [Row; 6] = [
        (0.0, 0.0, 0.0, 1.0, [0.0, 0.0, 0.0], [0.175, 0.175, 0.35]),
        (
            -FRAC_PI_2,
            0.0,
            0.2435,
            17.4,
            [0.068, 0.006, -0.016],
            [0.13, 0.524, 0.539],
        ),
        (
            0.0,
            0.4318,
            -0.0934,
            4.8,
            [0.0, -0.070, 0.014],
            [0.066, 0.0125, 0.066],
        ),
        (
            FRAC_PI_2,
            -0.0203,
            0.4331,
            0.82,
            [0.0, 0.0, -0.019],
            [1.8e-3, 1.8e-3, 1.3e-3],
        ),
        (
            -FRAC_PI_2,
            0.0,
            0.0,
            0.34,
            [0.0, 0.0, 0.0],
            [0.3e-3, 0.3e-3, 0.4e-3],
        ),
        (
            FRAC_PI_2,
            0.0,
            0.0,
            0.09,
            [0.0, 0.0, 0.032],
            [0.15e-3, 0.15e-3, 0.04e-3],
        ),
    ];
    rows.map(|(alpha, a, d, m, r, i)| {
        DhLink::revolute(a, alpha, d, 0.0, m, r, diag(i[0], i[1], i[2]))
    })
}

/// PUMA 560 (6 joints), gravity `[0, 0, -9.81]`.
pub fn puma560() -> Result<SerialChain> {
    SerialChain::from_dh(&puma560_dh(), DhConvention::Modified)
}

/// Motor inertias `Jm` (kg m^2) and gear ratios `G` of the PUMA 560 (AKB 1986).
const PUMA560_MOTORS: [(f64, f64); 6] = [
    (291e-6, -62.6111),
    (409e-6, 107.815),
    (299e-6, -53.7063),
    (35e-6, 76.0364),
    (35e-6, 71.923),
    (35e-6, 76.686),
];

/// PUMA 560 with its motors' rotor inertias reflected through the gears (armature `Jm G^2`:
/// 1.14, 4.75, 0.862, 0.202, 0.181, 0.206 kg m^2).
pub fn puma560_geared() -> Result<SerialChain> {
    let mut rows = puma560_dh();
    for (row, (jm, g)) in rows.iter_mut().zip(PUMA560_MOTORS) {
        row.armature = jm * g * g;
    }
    SerialChain::from_dh(&rows, DhConvention::Modified)
}

/// Franka Emika Panda: the 7 arm joints; link 8, the hand and the fingers (locked at 0) merged
/// into link 7.
pub fn panda() -> Result<SerialChain> {
    SerialChain::from_urdf_str(PANDA_URDF, None, Some("panda_hand"), None)
}

/// Universal Robots UR5 (6 joints), base `world`, tip `wrist_3_link` (the deepest moving link).
pub fn ur5() -> Result<SerialChain> {
    SerialChain::from_urdf_str(UR5_URDF, None, None, None)
}

/// An `n`-link planar arm in the vertical x-y plane (gravity `[0, -9.81, 0]`, joints about z):
/// uniform solid cylinders of length 1 m, radius 0.05 m, mass 1 kg along each link's x axis.
pub fn planar(n: usize) -> Result<SerialChain> {
    if n == 0 || n > MAX_JOINTS {
        return Err(Error::parameter(
            "n",
            format!("must be in [1, {MAX_JOINTS}], got {n}"),
        ));
    }
    let (l, r, m) = (1.0, 0.05, 1.0);
    let ia = m * r * r / 2.0;
    let it = m * (3.0 * r * r + l * l) / 12.0;
    let links = (0..n)
        .map(|i| {
            ChainLink::new(
                format!("link{}", i + 1),
                format!("joint{}", i + 1),
                JointKind::Revolute,
                Vector3::z(),
                Matrix3::identity(),
                Vector3::new(if i == 0 { 0.0 } else { l }, 0.0, 0.0),
                BodyInertia {
                    mass: m,
                    com: Vector3::new(l / 2.0, 0.0, 0.0),
                    inertia: diag(ia, it, it),
                },
            )
        })
        .collect();
    let mut chain = SerialChain::new(links)?;
    chain.gravity = Vector3::new(0.0, -9.81, 0.0);
    Ok(chain)
}

/// Physical link parameters of a planar 2-link arm whose `M`, `C`, `G` equal `Arm2`'s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Arm2Physical {
    pub l1: f64,
    pub m1: f64,
    pub lc1: f64,
    pub i1: f64,
    pub m2: f64,
    pub lc2: f64,
    pub i2: f64,
}

/// The mapping from the lumped `Arm2` parameters to a planar arm in the vertical plane
/// (link `k`: mass `m_k`, centre of mass `lc_k` along the link, inertia `I_k` about it, first
/// link length `l1`). The planar arm has
/// `M11 = m1 lc1^2 + I1 + m2 (l1^2 + lc2^2 + 2 l1 lc2 cos q2) + I2`,
/// `M12 = m2 (lc2^2 + l1 lc2 cos q2) + I2`, `M22 = m2 lc2^2 + I2`,
/// `G1 = (m1 lc1 + m2 l1) g cos q1 + m2 lc2 g cos(q1 + q2)`, `G2 = m2 lc2 g cos(q1 + q2)`, so
/// `q01 = m2 lc2^2 + I2`, `q02 = m2 l1 lc2`, `v = m1 lc1^2 + I1 + m2 l1^2`,
/// `g1 = m1 lc1 + m2 l1`, `g2 = m2 lc2`. Hence `l1 = q02 / g2` (forced); the two free choices
/// are `lc1 = l1 / 2` and `m1 = m2 = m`, giving `m = g1 / (1.5 l1)`, `lc2 = g2 / m`,
/// `I2 = q01 - m lc2^2`, `I1 = v - m lc1^2 - m l1^2` (both must be > 0). For the paper's values:
/// `l1 = 1 m`, `m1 = m2 = 10 kg`, `lc1 = 0.5 m`, `lc2 = 0.875 m`, `I1 = 0.83`,
/// `I2 = 1.32375 kg m^2`.
pub fn arm2_physical(v: f64, q01: f64, q02: f64, g1: f64, g2: f64) -> Result<Arm2Physical> {
    for (name, x) in [("v", v), ("q01", q01), ("q02", q02), ("g1", g1), ("g2", g2)] {
        crate::error::check_positive(name, x)?;
    }
    let l1 = q02 / g2;
    let lc1 = l1 / 2.0;
    let m = g1 / (1.5 * l1);
    let lc2 = g2 / m;
    let i2 = q01 - m * lc2 * lc2;
    let i1 = v - m * lc1 * lc1 - m * l1 * l1;
    if !(i1 > 0.0 && i2 > 0.0) {
        return Err(Error::parameter(
            "v, q01",
            format!("no planar arm with lc1 = l1/2 and m1 = m2 has these parameters (I1 = {i1}, I2 = {i2})"),
        ));
    }
    Ok(Arm2Physical {
        l1,
        m1: m,
        lc1,
        i1,
        m2: m,
        lc2,
        i2,
    })
}

/// The paper's 2-DOF arm (`Arm2::default()`) as a serial arm: `arm2_physical` of its
/// parameters, gravity `[0, -9.8, 0]`, joints about z, isotropic link inertias (only `Izz`
/// enters planar motion).
pub fn arm2() -> Result<SerialChain> {
    let a = crate::plant::Arm2::default();
    arm2_from(&a)
}

/// `arm2()` for any valid `Arm2`.
pub fn arm2_from(a: &crate::plant::Arm2) -> Result<SerialChain> {
    let p = arm2_physical(a.v, a.q01, a.q02, a.g1, a.g2)?;
    let body = |m: f64, lc: f64, i: f64| BodyInertia {
        mass: m,
        com: Vector3::new(lc, 0.0, 0.0),
        inertia: diag(i, i, i),
    };
    let links = vec![
        ChainLink::new(
            "link1",
            "joint1",
            JointKind::Revolute,
            Vector3::z(),
            Matrix3::identity(),
            Vector3::zeros(),
            body(p.m1, p.lc1, p.i1),
        ),
        ChainLink::new(
            "link2",
            "joint2",
            JointKind::Revolute,
            Vector3::z(),
            Matrix3::identity(),
            Vector3::new(p.l1, 0.0, 0.0),
            body(p.m2, p.lc2, p.i2),
        ),
    ];
    let mut chain = SerialChain::new(links)?;
    chain.gravity = Vector3::new(0.0, -a.g, 0.0);
    Ok(chain)
}

/// A shipped robot by name: "puma560", "puma560_geared", "panda", "ur5", "arm2", or "planar" with `n` links.
pub fn by_name(name: &str, n: usize) -> Result<SerialChain> {
    match name {
        "puma560" => puma560(),
        "puma560_geared" => puma560_geared(),
        "panda" => panda(),
        "ur5" => ur5(),
        "arm2" => arm2(),
        "planar" => planar(n),
        _ => Err(Error::parameter(
            "name",
            format!("unknown robot {name:?} (puma560, puma560_geared, panda, ur5, arm2, planar)"),
        )),
    }
}
