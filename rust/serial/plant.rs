//! `SerialArm<N>` as a plant of the open core: a `RigidArm<N>` (hence a `Plant<N, 2>` with the
//! state `[q, q']`), serialised as its `SerialChain` description.
//!
//! The true plant's acceleration includes joint friction and armature (`forward_dynamics`);
//! `mass_matrix` includes the armature, `coriolis` and `gravity` are the rigid-body terms
//! (friction is not part of `C q' + G`). The Jacobians are the analytic ones
//! (`derivatives.rs`, `rnea_derivatives.rs`), friction included.
//!
//! Scaling for parameter-mismatch studies (`Scenario.plant_scale`, physical names only):
//! `mass` (every body) or `mass[i]` (body `i`, 0-based from the base) multiplies the body's mass
//! and its rotational inertia together (a denser body of the same shape; the centre of mass
//! stays), `inertia[i]` the rotational inertia about the centre of mass only, `gravity` the
//! gravity vector, `viscous`, `coulomb`, `armature` every joint's coefficient. A payload is not a
//! factor on the model (the model has none): give the true arm with `with_payload` as
//! `Scenario.true_plant`.

use nalgebra::{SMatrix, SVector};
use std::collections::BTreeMap;

use super::model::{SerialArm, SerialChain};
use super::rnea::to_array;
use crate::error::{check_positive, Error, Result};
use crate::lanes::PlantTrig;
use crate::plant::{AccelJacobian, LaneArm, RigidArm, State};

impl<const N: usize> serde::Serialize for SerialArm<N> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        self.chain().serialize(s)
    }
}

impl<'de, const N: usize> serde::Deserialize<'de> for SerialArm<N> {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        let chain = SerialChain::deserialize(d)?;
        chain
            .try_into_static::<N>()
            .map_err(serde::de::Error::custom)
    }
}

/// The names `SerialArm::scaled` accepts, for messages (`i` a body index).
pub const SCALE_NAMES: [&str; 7] = [
    "mass",
    "mass[i]",
    "inertia[i]",
    "gravity",
    "viscous",
    "coulomb",
    "armature",
];

/// `"mass[3]"` -> `Some(("mass", 3))`.
fn indexed(name: &str) -> Option<(&str, usize)> {
    let (head, rest) = name.split_once('[')?;
    let idx = rest.strip_suffix(']')?.trim().parse().ok()?;
    Some((head, idx))
}

impl<const N: usize> SerialArm<N> {
    /// This arm with physical parameters multiplied by `scale` (names in the module doc).
    pub fn scaled_chain(&self, scale: &BTreeMap<String, f64>) -> Result<SerialChain> {
        let mut chain = self.chain().clone();
        for (name, &factor) in scale {
            let key = format!("plant_scale[{name}]");
            check_positive(&key, factor)?;
            let unknown = || {
                Error::parameter(
                    key.clone(),
                    format!(
                        "unknown SerialArm parameter; expected one of {SCALE_NAMES:?} with i in 0..{N} \
                         (a payload: SerialArm.with_payload as Scenario.true_plant)"
                    ),
                )
            };
            match name.as_str() {
                "mass" => chain.links.iter_mut().for_each(|l| {
                    l.body.mass *= factor;
                    l.body.inertia *= factor;
                }),
                "gravity" => chain.gravity *= factor,
                "viscous" => chain.links.iter_mut().for_each(|l| l.viscous *= factor),
                "coulomb" => chain.links.iter_mut().for_each(|l| l.coulomb *= factor),
                "armature" => chain.links.iter_mut().for_each(|l| l.armature *= factor),
                other => {
                    let (head, i) = indexed(other).ok_or_else(unknown)?;
                    let link = chain.links.get_mut(i).ok_or_else(unknown)?;
                    match head {
                        "mass" => {
                            link.body.mass *= factor;
                            link.body.inertia *= factor;
                        }
                        "inertia" => link.body.inertia *= factor,
                        _ => return Err(unknown()),
                    }
                }
            }
        }
        chain.validate()?;
        Ok(chain)
    }
}

impl<const N: usize> RigidArm<N> for SerialArm<N> {
    const KIND: &'static str = "serial";

    fn validate(&self) -> Result<()> {
        let mut chain = self.chain().clone();
        chain.validate()?;
        if chain.n_joints() != N {
            return Err(Error::shape(
                "joints",
                format!("{N} joints"),
                format!("{} joints", chain.n_joints()),
            ));
        }
        Ok(())
    }

    #[inline]
    fn mass_matrix(&self, q: &SVector<f64, N>) -> SMatrix<f64, N, N> {
        SerialArm::<N>::mass_matrix(self, q)
    }

    fn coriolis(&self, q: &SVector<f64, N>, dq: &SVector<f64, N>) -> SMatrix<f64, N, N> {
        SerialArm::<N>::coriolis(self, q, dq)
    }

    #[inline]
    fn gravity(&self, q: &SVector<f64, N>) -> SVector<f64, N> {
        SerialArm::<N>::gravity(self, q)
    }

    fn potential(&self, q: &SVector<f64, N>) -> f64 {
        SerialArm::<N>::potential(self, q)
    }

    fn accel_jacobians(&self, s: &State<N>, tau: &SVector<f64, N>) -> AccelJacobian<N> {
        match SerialArm::<N>::accel_jacobians(self, &s.q, &s.dq, tau) {
            Ok(j) => AccelJacobian {
                d_q: j.d_q,
                d_dq: j.d_dq,
                d_tau: j.d_tau,
            },
            // Not positive definite (non-finite state): NaN, which the callers refuse.
            Err(_) => AccelJacobian {
                d_q: SMatrix::repeat(f64::NAN),
                d_dq: SMatrix::repeat(f64::NAN),
                d_tau: SMatrix::repeat(f64::NAN),
            },
        }
    }

    fn scaled(&self, scale: &BTreeMap<String, f64>) -> Result<Self> {
        if scale.is_empty() {
            return Ok(self.clone());
        }
        self.scaled_chain(scale)?.try_into_static::<N>()
    }

    /// `q''` with friction and armature (one world-frame pass for `M` and the bias, a Cholesky
    /// solve); NaN where `M` is not positive definite: [`LaneArm::acceleration_lanes`] in one
    /// lane with [`PlantTrig`] (the lane loop's bits).
    #[inline]
    fn acceleration(&self, s: &State<N>, tau: &SVector<f64, N>) -> SVector<f64, N> {
        SVector::from(self.acceleration_lanes::<f64, PlantTrig>(
            to_array(&s.q),
            to_array(&s.dq),
            to_array(tau),
        ))
    }

    /// `M q'' + C q' + G` (armature in `M`, no friction) by one world-frame RNEA pass:
    /// [`LaneArm::inverse_dynamics_lanes`] in one lane with [`PlantTrig`]. The same values as
    /// the product of the three matrices within rounding (tested in `lanes.rs`), without the
    /// dual-number Coriolis matrix.
    #[inline]
    fn inverse_dynamics(
        &self,
        q: &SVector<f64, N>,
        dq: &SVector<f64, N>,
        ddq: &SVector<f64, N>,
    ) -> SVector<f64, N> {
        SVector::from(self.inverse_dynamics_lanes::<f64, PlantTrig>(
            to_array(q),
            to_array(dq),
            to_array(ddq),
        ))
    }
}
