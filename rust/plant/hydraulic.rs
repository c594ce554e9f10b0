//! A hydraulic arm (issue 14): each joint of a rigid arm is driven by a rotary hydraulic
//! actuator (vane or gear motor, displacement `D_m` per radian, no moment arm) through a
//! four-way critically lapped servo valve: the third-order model of H. E. Merritt, *Hydraulic
//! Control Systems* (Wiley, 1967), sections 5.2 (valve-controlled motor) and 3.2 (critical-centre
//! spool, sharp-edged orifices):
//!
//! ```text
//! valve:     Q_L = C_d w x_v sqrt((P_s - sign(x_v) P_L) / rho),   |x_v| <= x_max (saturated)
//! pressure:  (V_t / (4 beta_e)) P_L' = Q_L - C_tl P_L - D_m q'
//! links:     M(q) q'' + C(q, q') q' + G(q) = D_m P_L - B_v q'
//! ```
//!
//! The spool dynamics are ignored (a servo valve's bandwidth, 100-300 Hz, is far above the
//! load's): the input is the valve command `u = x_v / x_max`, the spool position, saturated at
//! `|u| <= 1` as a physical limit of the plant (the command beyond it is not an error). State
//! `[q, q', p]` (`K = 3` blocks) with `p = P_L / 1e6`, the load pressure in MPa (in Pa the
//! state-space matrices would span 1e-10 to 1e13).
//!
//! Physical range: the model holds for both chamber pressures in `[0, P_s]`, i.e.
//! `|P_L| <= P_s`. The flow law's root is taken of `max(0, P_s - sign(x_v) P_L)` (never of a
//! negative number: at the limit the valve passes no flow); a step that ends with `|P_L| > P_s`
//! (the load drove the actuator past the supply: cavitation, outside the model) returns a state
//! of NaN, which a closed-loop run reports as a divergence and `Plant.step` as a `ModelError`.
//!
//! `pressure_loop = omega_p > 0` adds the inner pressure loop of design (d): the input is then a
//! torque command `tau`, the valve command is the flow-law inversion of
//! `Q* = D_m q' + C_tl P_L + (V_t / (4 beta_e)) omega_p (tau / D_m - P_L)`,
//! `u = Q* / (C_d w x_max sqrt((P_s - sign(Q*) P_L) / rho))`, saturated at `|u| <= 1` (and `u =
//! sign(Q*)` where the root's argument is not positive), so that unsaturated
//! `P_L' = omega_p (tau / D_m - P_L)`: the torque follows its command with bandwidth `omega_p`.
//! It is idealised as continuous (a valve amplifier's analogue or kHz-rate loop).
//!
//! `model` says which linearization the controller's model is made from: `"full"` (this
//! plant's own) or `"rigid"` (the rigid arm driven by the torque command, `p` held: needs the
//! pressure loop, designs (a) and (d) of docs/COMPLIANCE.md).
//!
//! Linearization at the flow law's kink (`u = 0` with `P_L != 0`, where the one-sided flow gains
//! `sqrt(P_s -+ P_L)` differ): the mean of the two one-sided gains; `dQ_L/dP_L = 0` there (both
//! sides agree). At `|u| = 1` exactly, the unsaturated side's gains.
//!
//! Integration: RK4 in at least `ceil(dt rho / 0.2)` substeps, `rho` a bound of the fastest
//! mode (the hydraulic natural frequency `sqrt(4 beta_e D_m^2 / (V_t J))` plus the pressure
//! mode's rate), as the flexible-joint arm does.

use nalgebra::{SMatrix, SVector};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

use super::{block, FullState, Linearization, Plant, RigidArm, State};
use crate::error::{check_non_negative, check_positive, Error, Result};

/// Pa per unit of the pressure state (the state holds MPa).
pub const PRESSURE_UNIT: f64 = 1.0e6;
/// The largest `|lambda| h` the plant accepts for its fastest mode (RK4 is stable to 2.8).
pub const OMEGA_H: f64 = 0.2;
/// The most RK4 substeps the plant takes over one `dt`.
pub const MAX_SUBSTEPS: usize = 100_000;
/// The flow-pressure gain used for the substep bound is taken at least this fraction of `P_s`
/// from the supply limit (the root law's gain is unbounded at the limit itself).
const LIMIT_MARGIN: f64 = 1.0e-2;

/// Which linearization the controller's model comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum HydraulicModel {
    /// The full model's linearization (`3N` states).
    #[default]
    Full,
    /// The rigid arm driven by the torque command, embedded in the `3N` layout (`p` held).
    Rigid,
}

/// The name of a hydraulic arm on a rigid arm, in JSON documents.
pub trait HydraulicBase<const N: usize>: RigidArm<N> {
    const HYDRAULIC_KIND: &'static str;
}

impl HydraulicBase<2> for super::Arm2 {
    const HYDRAULIC_KIND: &'static str = "hydraulic_arm2";
}

impl<const N: usize> HydraulicBase<N> for super::Pendulums<N> {
    const HYDRAULIC_KIND: &'static str = "hydraulic_pendulums";
}

/// The per-joint parameters, in the order of `PARAMETERS` (SI units).
pub const PARAMETERS: [&str; 11] = [
    "displacement",
    "total_volume",
    "bulk_modulus",
    "leakage",
    "supply_pressure",
    "discharge_coefficient",
    "area_gradient",
    "spool_travel",
    "density",
    "friction",
    "pressure_loop",
];

/// Default values, in the order of `PARAMETERS`. Merritt's form; the values are assumptions of
/// the order of a small industrial rotary actuator and servo valve, except where cited:
/// `D_m = 1e-5` m^3/rad (100 N m at 10 MPa: ten times the default pendulum's gravity torque);
/// `V_t = 1e-4` m^3 (both chambers and the lines); `beta_e = 7e8` Pa (Merritt's recommended
/// effective bulk modulus with entrained air and hoses, 1e5 psi, section 2.4); `C_tl = 1e-13`
/// m^3/(s Pa) (0.06 l/min at 10 MPa); `P_s = 1e7` Pa (100 bar); `C_d = 0.61` (Merritt's
/// sharp-edged orifice, section 3.2); `w = 6e-4` m and `x_max = 5e-4` m (no-load flow
/// `C_d w x_max sqrt(P_s / rho) = 1.2` l/min, no-load speed 2 rad/s); `rho = 870` kg/m^3
/// (mineral oil); `B_v = 0` N m s/rad; `omega_p = 0` (no pressure loop: the input is the valve
/// command). With the default `Pendulums(1)` (`J = 2` kg m^2) the hydraulic natural frequency
/// is `sqrt(4 beta_e D_m^2 / (V_t J)) = 37` rad/s.
pub const DEFAULTS: [f64; 11] = [
    1.0e-5, 1.0e-4, 7.0e8, 1.0e-13, 1.0e7, 0.61, 6.0e-4, 5.0e-4, 870.0, 0.0, 0.0,
];

/// A valve-controlled rotary actuator on each joint of the rigid arm `R`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HydraulicArm<R, const N: usize> {
    pub rigid: R,
    /// Actuator displacement `D_m` (m^3/rad): torque `D_m P_L`.
    pub displacement: SVector<f64, N>,
    /// Total compressed volume `V_t` of both chambers and lines (m^3).
    pub total_volume: SVector<f64, N>,
    /// Effective bulk modulus `beta_e` (Pa).
    pub bulk_modulus: SVector<f64, N>,
    /// Total leakage coefficient `C_tl` (m^3/(s Pa)).
    pub leakage: SVector<f64, N>,
    /// Supply pressure `P_s` (Pa; return at 0).
    pub supply_pressure: SVector<f64, N>,
    /// Orifice discharge coefficient `C_d`.
    pub discharge_coefficient: SVector<f64, N>,
    /// Orifice area gradient `w` (m).
    pub area_gradient: SVector<f64, N>,
    /// Spool travel `x_max` (m): the valve command is `x_v / x_max`.
    pub spool_travel: SVector<f64, N>,
    /// Oil density `rho` (kg/m^3).
    pub density: SVector<f64, N>,
    /// Viscous friction `B_v` on the link (N m s/rad).
    pub friction: SVector<f64, N>,
    /// Bandwidth `omega_p` of the inner pressure loop (1/s); 0: none, the input is the valve
    /// command.
    pub pressure_loop: SVector<f64, N>,
    /// The controller's model: `"full"` or `"rigid"`.
    #[serde(default)]
    pub model: HydraulicModel,
}

/// The valve's state at one joint: the spool command it ends at and the flow law's gains.
struct Valve {
    /// Spool position `x_v / x_max`, in `[-1, 1]`.
    u: f64,
    /// `Q_L` (m^3/s).
    flow: f64,
    /// `dQ_L / du` (m^3/s), 0 when saturated.
    d_u: f64,
    /// `dQ_L / dP_L` (m^3/(s Pa)).
    d_p: f64,
}

impl<R: HydraulicBase<N>, const N: usize> HydraulicArm<R, N> {
    /// Validated constructor; `values` in the order of `PARAMETERS`: `leakage`, `friction` and
    /// `pressure_loop` finite and >= 0, the others finite and > 0; `model = "rigid"` needs a
    /// pressure loop (its input is a torque).
    pub fn new(rigid: R, values: [SVector<f64, N>; 11], model: HydraulicModel) -> Result<Self> {
        rigid.validate()?;
        for (name, value) in PARAMETERS.iter().zip(&values) {
            for (i, v) in value.iter().enumerate() {
                let label = if N == 1 {
                    name.to_string()
                } else {
                    format!("{name}[{i}]")
                };
                if matches!(*name, "leakage" | "friction" | "pressure_loop") {
                    check_non_negative(&label, *v)?;
                } else {
                    check_positive(&label, *v)?;
                }
            }
        }
        let [displacement, total_volume, bulk_modulus, leakage, supply_pressure, discharge_coefficient, area_gradient, spool_travel, density, friction, pressure_loop] =
            values;
        if model == HydraulicModel::Rigid && pressure_loop.iter().any(|w| *w <= 0.0) {
            return Err(Error::parameter(
                "model",
                "\"rigid\" drives the rigid arm by torque: it needs pressure_loop > 0 (the inner \
                 loop that turns the torque into a valve command)",
            ));
        }
        Ok(Self {
            rigid,
            displacement,
            total_volume,
            bulk_modulus,
            leakage,
            supply_pressure,
            discharge_coefficient,
            area_gradient,
            spool_travel,
            density,
            friction,
            pressure_loop,
            model,
        })
    }

    /// The defaults (`DEFAULTS`) on the rigid arm `rigid`.
    pub fn with_defaults(rigid: R) -> Result<Self> {
        Self::new(rigid, DEFAULTS.map(SVector::repeat), HydraulicModel::Full)
    }

    /// The parameters in the order of `PARAMETERS`.
    pub fn values(&self) -> [SVector<f64, N>; 11] {
        [
            self.displacement,
            self.total_volume,
            self.bulk_modulus,
            self.leakage,
            self.supply_pressure,
            self.discharge_coefficient,
            self.area_gradient,
            self.spool_travel,
            self.density,
            self.friction,
            self.pressure_loop,
        ]
    }

    /// The valve coefficient `C_d w x_max / sqrt(rho)` of joint `i`: `Q_L = k u sqrt(dP)`.
    #[inline]
    fn valve_coefficient(&self, i: usize) -> f64 {
        self.discharge_coefficient[i] * self.area_gradient[i] * self.spool_travel[i]
            / self.density[i].sqrt()
    }

    /// `4 beta_e / V_t` of joint `i` (Pa/m^3).
    #[inline]
    fn capacitance_inverse(&self, i: usize) -> f64 {
        4.0 * self.bulk_modulus[i] / self.total_volume[i]
    }

    /// The flow law at spool position `u` (clamped to `[-1, 1]`) and load pressure `pl` (Pa).
    fn open_valve(&self, i: usize, u: f64, pl: f64) -> Valve {
        let k = self.valve_coefficient(i);
        let ps = self.supply_pressure[i];
        let saturated = u.abs() > 1.0;
        let u = u.clamp(-1.0, 1.0);
        let root = |dp: f64| dp.max(0.0).sqrt();
        let drop = ps - u.signum() * pl;
        if u == 0.0 {
            // The kink: the mean of the one-sided flow gains.
            let gain = 0.5 * k * (root(ps - pl) + root(ps + pl));
            return Valve {
                u,
                flow: 0.0,
                d_u: if saturated { 0.0 } else { gain },
                d_p: 0.0,
            };
        }
        let r = root(drop);
        Valve {
            u,
            flow: k * u * r,
            d_u: if saturated { 0.0 } else { k * r },
            d_p: if r > 0.0 {
                -k * u.abs() / (2.0 * r)
            } else {
                0.0
            },
        }
    }

    /// The valve at joint `i` for input `v` (the valve command, or the torque command through
    /// the pressure loop) at load pressure `pl` (Pa) and link speed `dq`; with the loop,
    /// `d_u` is `None` when the inversion is unsaturated (then `P_L' = omega_p (v / D_m - P_L)`).
    fn valve(&self, i: usize, v: f64, pl: f64, dq: f64) -> (Valve, bool) {
        let wp = self.pressure_loop[i];
        if wp <= 0.0 {
            return (self.open_valve(i, v, pl), false);
        }
        let dm = self.displacement[i];
        let target =
            dm * dq + self.leakage[i] * pl + wp / self.capacitance_inverse(i) * (v / dm - pl);
        let avail = self.supply_pressure[i] - target.signum() * pl;
        let k = self.valve_coefficient(i);
        if target == 0.0 {
            return (self.open_valve(i, 0.0, pl), true);
        }
        if avail > 0.0 {
            let u = target / (k * avail.sqrt());
            if u.abs() < 1.0 {
                let valve = self.open_valve(i, u, pl);
                return (valve, true);
            }
        }
        // Saturated: the spool at its travel, in the direction of the wanted flow.
        (self.open_valve(i, 2.0 * target.signum(), pl), false)
    }

    /// The spool positions `x_v / x_max` the plant applies at state `s` for input `u`.
    pub fn spool(&self, s: &FullState<N, 3>, u: &SVector<f64, N>) -> SVector<f64, N> {
        let (dq, p) = (block(s, 1), block(s, 2));
        SVector::from_fn(|i, _| self.valve(i, u[i], p[i] * PRESSURE_UNIT, dq[i]).0.u)
    }

    /// The actuators' torque `D_m P_L - B_v q'` on the links.
    #[inline]
    fn torque(&self, s: &FullState<N, 3>) -> SVector<f64, N> {
        let (dq, p) = (block(s, 1), block(s, 2));
        self.displacement.component_mul(&p) * PRESSURE_UNIT - self.friction.component_mul(&dq)
    }

    /// A bound of the fastest mode's `|lambda|` (1/s) at link position `q`: per joint,
    /// `sqrt(4 beta_e D_m^2 mu / V_t) + (4 beta_e / V_t) (C_tl + g_p) + B_v mu + omega_p`, with
    /// `mu = trace(M(q)^-1)` and `g_p` the full-open valve's flow-pressure gain 1 % of `P_s`
    /// from the supply limit.
    pub fn fastest_mode(&self, q: &SVector<f64, N>) -> f64 {
        let Some(mu) = RigidArm::mass_matrix(&self.rigid, q)
            .cholesky()
            .map(|c| c.inverse().trace())
            .filter(|t| t.is_finite() && *t > 0.0)
        else {
            return f64::INFINITY;
        };
        (0..N)
            .map(|i| {
                let c = self.capacitance_inverse(i);
                let omega = (c * self.displacement[i].powi(2) * mu).sqrt();
                let g_p = self.valve_coefficient(i)
                    / (2.0 * (LIMIT_MARGIN * self.supply_pressure[i]).sqrt());
                omega + c * (self.leakage[i] + g_p) + self.friction[i] * mu + self.pressure_loop[i]
            })
            .fold(0.0, f64::max)
    }

    /// The substeps that keep `rho h <= OMEGA_H` over `dt` (at least `requested`), `None`
    /// beyond `MAX_SUBSTEPS`.
    pub fn needed_substeps(&self, q: &SVector<f64, N>, dt: f64, requested: usize) -> Option<usize> {
        let n = (dt * self.fastest_mode(q) / OMEGA_H).ceil();
        if !n.is_finite() || n > MAX_SUBSTEPS as f64 {
            return None;
        }
        Some((n as usize).max(requested).max(1))
    }

    /// The joints whose load pressure lies outside `[-P_s, P_s]`, as a message.
    pub fn range_error(&self, s: &FullState<N, 3>) -> Option<String> {
        let p = block(s, 2);
        (0..N)
            .find(|&i| p[i].is_nan() || p[i].abs() * PRESSURE_UNIT > self.supply_pressure[i])
            .map(|i| {
                format!(
                    "the load pressure of joint {i} ({:.4e} Pa) left the model's range [-P_s, P_s] \
                     (P_s = {:.4e} Pa: a chamber below 0 or above the supply)",
                    p[i] * PRESSURE_UNIT,
                    self.supply_pressure[i]
                )
            })
    }

    /// The load pressure (Pa) that carries the links' static and velocity torques at `r`.
    fn holding_pressure(&self, r: &State<N>) -> SVector<f64, N> {
        let tau = RigidArm::gravity(&self.rigid, &r.q)
            + RigidArm::coriolis(&self.rigid, &r.q, &r.dq) * r.dq
            + self.friction.component_mul(&r.dq);
        tau.component_div(&self.displacement)
    }
}

impl<R: HydraulicBase<N>, const N: usize> Plant<N, 3> for HydraulicArm<R, N> {
    const KIND: &'static str = R::HYDRAULIC_KIND;
    const POSITION_BLOCK: usize = 0;
    const VELOCITY_BLOCK: usize = 1;

    fn validate(&self) -> Result<()> {
        Self::new(self.rigid.clone(), self.values(), self.model).map(|_| ())
    }

    #[inline]
    fn dynamics(&self, s: &FullState<N, 3>, u: &SVector<f64, N>) -> FullState<N, 3> {
        let (q, dq, p) = (block(s, 0), block(s, 1), block(s, 2));
        let ddq = self.rigid.acceleration(&State::new(q, dq), &self.torque(s));
        let dp = SVector::from_fn(|i, _| {
            let pl = p[i] * PRESSURE_UNIT;
            let (valve, _) = self.valve(i, u[i], pl, dq[i]);
            self.capacitance_inverse(i)
                * (valve.flow - self.leakage[i] * pl - self.displacement[i] * dq[i])
                / PRESSURE_UNIT
        });
        FullState::from_columns(&[dq, ddq, dp])
    }

    fn linearization(&self, s: &FullState<N, 3>, u: &SVector<f64, N>) -> Linearization<N, 3> {
        let (q, dq, p) = (block(s, 0), block(s, 1), block(s, 2));
        let jac = self
            .rigid
            .accel_jacobians(&State::new(q, dq), &self.torque(s));
        let zero = SMatrix::zeros();
        let mut p_dq = SVector::<f64, N>::zeros();
        let mut p_p = SVector::<f64, N>::zeros();
        let mut p_u = SVector::<f64, N>::zeros();
        for i in 0..N {
            let pl = p[i] * PRESSURE_UNIT;
            let c = self.capacitance_inverse(i);
            let (valve, inverted) = self.valve(i, u[i], pl, dq[i]);
            if inverted {
                let wp = self.pressure_loop[i];
                p_p[i] = -wp;
                p_u[i] = wp / (self.displacement[i] * PRESSURE_UNIT);
            } else {
                p_dq[i] = -c * self.displacement[i] / PRESSURE_UNIT;
                p_p[i] = c * (valve.d_p - self.leakage[i]);
                p_u[i] = if self.pressure_loop[i] > 0.0 {
                    0.0
                } else {
                    c * valve.d_u / PRESSURE_UNIT
                };
            }
        }
        Linearization {
            a: [
                [zero, SMatrix::identity(), zero],
                [
                    jac.d_q,
                    jac.d_dq - jac.d_tau * SMatrix::from_diagonal(&self.friction),
                    jac.d_tau * SMatrix::from_diagonal(&(self.displacement * PRESSURE_UNIT)),
                ],
                [
                    zero,
                    SMatrix::from_diagonal(&p_dq),
                    SMatrix::from_diagonal(&p_p),
                ],
            ],
            b: [zero, zero, SMatrix::from_diagonal(&p_u)],
        }
    }

    fn model_linearization(&self, s: &FullState<N, 3>, u: &SVector<f64, N>) -> Linearization<N, 3> {
        match self.model {
            HydraulicModel::Full => self.linearization(s, u),
            HydraulicModel::Rigid => {
                // The rigid arm with the friction, driven by the torque command `u`.
                let link = State::new(block(s, 0), block(s, 1));
                let jac = self
                    .rigid
                    .accel_jacobians(&link, &(u - self.friction.component_mul(&link.dq)));
                let zero = SMatrix::zeros();
                Linearization {
                    a: [
                        [zero, SMatrix::identity(), zero],
                        [
                            jac.d_q,
                            jac.d_dq - jac.d_tau * SMatrix::from_diagonal(&self.friction),
                            zero,
                        ],
                        [zero, zero, zero],
                    ],
                    b: [zero, jac.d_tau, zero],
                }
            }
        }
    }

    /// At rest at `q`: `P_L = G(q) / D_m`; the input holds it against the leakage (valve:
    /// `C_tl P_L` of flow, clamped to the travel if the supply cannot; loop: `tau = G(q)`).
    fn equilibrium(&self, q: &SVector<f64, N>) -> (FullState<N, 3>, SVector<f64, N>) {
        let zero = SVector::zeros();
        let pl = self.holding_pressure(&State::new(*q, zero));
        let u = SVector::from_fn(|i, _| {
            if self.pressure_loop[i] > 0.0 {
                return pl[i] * self.displacement[i];
            }
            let flow = self.leakage[i] * pl[i];
            let drop = self.supply_pressure[i] - pl[i].signum() * pl[i];
            if flow == 0.0 {
                0.0
            } else if drop > 0.0 {
                (flow / (self.valve_coefficient(i) * drop.sqrt())).clamp(-1.0, 1.0)
            } else {
                flow.signum()
            }
        });
        (FullState::from_columns(&[*q, zero, pl / PRESSURE_UNIT]), u)
    }

    /// The reference's links, the load pressure carrying their static and velocity torques.
    #[inline]
    fn reference_state(&self, r: &State<N>) -> FullState<N, 3> {
        FullState::from_columns(&[r.q, r.dq, self.holding_pressure(r) / PRESSURE_UNIT])
    }

    fn mass_matrix(&self, q: &SVector<f64, N>) -> SMatrix<f64, N, N> {
        RigidArm::mass_matrix(&self.rigid, q)
    }

    fn coriolis(&self, q: &SVector<f64, N>, dq: &SVector<f64, N>) -> SMatrix<f64, N, N> {
        RigidArm::coriolis(&self.rigid, q, dq)
    }

    fn gravity(&self, q: &SVector<f64, N>) -> SVector<f64, N> {
        RigidArm::gravity(&self.rigid, q)
    }

    /// Links and oil: `1/2 q'^T M q' + P(q) + sum V_t P_L^2 / (8 beta_e)` (the oil's
    /// compression energy); its rate is `Q_L P_L - C_tl P_L^2 - B_v q'^2`.
    fn energy(&self, s: &FullState<N, 3>) -> f64 {
        let (q, dq, p) = (block(s, 0), block(s, 1), block(s, 2));
        self.rigid.rigid_energy(&State::new(q, dq))
            + (0..N)
                .map(|i| (p[i] * PRESSURE_UNIT).powi(2) / (2.0 * self.capacitance_inverse(i)))
                .sum::<f64>()
    }

    /// The names of `PARAMETERS` scale every joint's value; any other name scales the rigid
    /// arm's parameter.
    fn scaled(&self, scale: &BTreeMap<String, f64>) -> Result<Self> {
        let mut values = self.values();
        let mut rest = BTreeMap::new();
        for (name, factor) in scale {
            check_positive(&format!("plant_scale[{name}]"), *factor)?;
            match PARAMETERS.iter().position(|p| p == name) {
                Some(k) => values[k] *= *factor,
                None => {
                    rest.insert(name.clone(), *factor);
                }
            }
        }
        let rigid = if rest.is_empty() {
            self.rigid.clone()
        } else {
            RigidArm::scaled(&self.rigid, &rest)?
        };
        Self::new(rigid, values, self.model)
    }

    fn substeps(&self, s: &FullState<N, 3>, dt: f64, requested: usize) -> Result<usize> {
        let q = block(s, 0);
        self.needed_substeps(&q, dt, requested).ok_or_else(|| {
            Error::parameter(
                "Ts",
                format!(
                    "the hydraulic actuators' fastest mode (|lambda| <= {:.3e} 1/s) needs more \
                     than {MAX_SUBSTEPS} RK4 substeps over {dt} s for |lambda| h <= {OMEGA_H}; use \
                     a shorter Ts",
                    self.fastest_mode(&q)
                ),
            )
        })
    }

    fn step_error(
        &self,
        s: &FullState<N, 3>,
        u: &SVector<f64, N>,
        dt: f64,
        substeps: usize,
    ) -> Option<String> {
        let n = self
            .needed_substeps(&block(s, 0), dt, substeps)
            .unwrap_or(MAX_SUBSTEPS.max(substeps));
        self.range_error(&super::rk4(self, s, u, dt, n))
    }

    /// RK4 with at least the substeps that keep `rho h <= 0.2`; a state that leaves the
    /// pressure range is returned as NaN (see the module's documentation).
    #[inline]
    fn step(
        &self,
        s: &FullState<N, 3>,
        u: &SVector<f64, N>,
        dt: f64,
        substeps: usize,
    ) -> FullState<N, 3> {
        let n = self
            .needed_substeps(&block(s, 0), dt, substeps)
            .unwrap_or(MAX_SUBSTEPS.max(substeps));
        let next = super::rk4(self, s, u, dt, n);
        if self.range_error(&next).is_some() {
            return FullState::repeat(f64::NAN);
        }
        next
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::Pendulums;

    fn arm(loop_bandwidth: f64) -> HydraulicArm<Pendulums<1>, 1> {
        let mut v = DEFAULTS.map(SVector::repeat);
        v[9] = SVector::repeat(0.7);
        v[10] = SVector::repeat(loop_bandwidth);
        HydraulicArm::new(Pendulums::default(), v, HydraulicModel::Full).unwrap()
    }

    fn check_fd(p: &HydraulicArm<Pendulums<1>, 1>, s: &FullState<1, 3>, u: &SVector<f64, 1>) {
        let lin = p.linearization(s, u);
        for col in 0..3 {
            let h = 1e-6 * (1.0 + s[col].abs());
            let (mut sp, mut sm) = (*s, *s);
            sp[col] += h;
            sm[col] -= h;
            let fd = (p.dynamics(&sp, u) - p.dynamics(&sm, u)) / (2.0 * h);
            for row in 0..3 {
                let exact = lin.a[row][col][(0, 0)];
                assert!(
                    (fd[row] - exact).abs() <= 1e-6 * exact.abs().max(1.0),
                    "A[{row}, {col}]: {exact} vs {}",
                    fd[row]
                );
            }
        }
        let h = 1e-6 * (1.0 + u[0].abs());
        let fd =
            (p.dynamics(s, &(u.add_scalar(h))) - p.dynamics(s, &(u.add_scalar(-h)))) / (2.0 * h);
        for row in 0..3 {
            let exact = lin.b[row][(0, 0)];
            assert!(
                (fd[row] - exact).abs() <= 1e-6 * exact.abs().max(1.0),
                "B[{row}]"
            );
        }
    }

    #[test]
    fn linearization_matches_central_differences() {
        let s = FullState::<1, 3>::from_column_slice(&[0.3, -0.8, 2.5]);
        check_fd(&arm(0.0), &s, &SVector::from([0.4]));
        check_fd(&arm(0.0), &s, &SVector::from([-0.3]));
        check_fd(&arm(0.0), &s, &SVector::from([1.7]));
        // The pressure loop, unsaturated and saturated.
        check_fd(&arm(150.0), &s, &SVector::from([30.0]));
        check_fd(&arm(150.0), &s, &SVector::from([3000.0]));
    }

    #[test]
    fn equilibrium_is_at_rest() {
        for w in [0.0, 150.0] {
            let p = arm(w);
            let (s, u) = p.equilibrium(&SVector::from([0.4]));
            let f = p.dynamics(&s, &u);
            assert!(f.amax() < 1e-9, "{f}");
        }
    }

    #[test]
    fn the_flow_law_never_takes_a_negative_root() {
        let p = arm(0.0);
        // At and beyond the supply limit the dynamics stay finite.
        for pl in [10.0, 10.5, -10.5, 1e3] {
            let s = FullState::<1, 3>::from_column_slice(&[0.0, 0.0, pl]);
            for u in [-2.0, -1.0, 0.0, 1.0, 2.0] {
                assert!(p
                    .dynamics(&s, &SVector::from([u]))
                    .iter()
                    .all(|v| v.is_finite()));
            }
        }
        assert!(p
            .range_error(&FullState::<1, 3>::from_column_slice(&[0.0, 0.0, 10.5]))
            .is_some());
        // The load drives the actuator backwards with the valve open: the pressure is pumped
        // past the supply, the step ends in the marked state and says why.
        let s = FullState::<1, 3>::from_column_slice(&[0.0, -5.0, 9.9]);
        let u = SVector::from([1.0]);
        assert!(p.step(&s, &u, 0.01, 1).iter().all(|v| v.is_nan()));
        let msg = p.step_error(&s, &u, 0.01, 1).unwrap();
        assert!(msg.contains("left the model's range"), "{msg}");
    }

    #[test]
    fn bad_parameters_are_named() {
        for (k, name) in PARAMETERS.iter().enumerate() {
            let mut v = DEFAULTS.map(SVector::<f64, 1>::repeat);
            v[k] = SVector::repeat(-1.0);
            let err =
                HydraulicArm::new(Pendulums::<1>::default(), v, HydraulicModel::Full).unwrap_err();
            assert!(err.to_string().contains(name), "{err}");
        }
        let err = HydraulicArm::new(
            Pendulums::<1>::default(),
            DEFAULTS.map(SVector::<f64, 1>::repeat),
            HydraulicModel::Rigid,
        )
        .unwrap_err();
        assert!(err.to_string().contains("model"), "{err}");
    }
}
