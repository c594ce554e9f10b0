use nalgebra::{SMatrix, SVector, Vector2};

use super::robots;
use super::*;
use crate::error::Error;
use crate::plant::{Arm2, Plant};

fn rel(a: f64, b: f64, scale: f64) -> f64 {
    (a - b).abs() / scale.max(1e-300)
}

fn lcg(seed: &mut u64) -> f64 {
    *seed = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    ((*seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
}

fn random<const N: usize>(seed: &mut u64, scale: f64) -> SVector<f64, N> {
    SVector::from_fn(|_, _| scale * lcg(seed))
}

#[test]
fn arm2_equals_the_papers_arm() {
    let arm = robots::arm2().unwrap().try_into_static::<2>().unwrap();
    let p = Arm2::default();
    let mut seed = 7;
    for _ in 0..200 {
        let q: Vector2<f64> = random(&mut seed, 3.0);
        let dq: Vector2<f64> = random(&mut seed, 3.0);
        let (m, mp) = (arm.mass_matrix(&q), p.mass_matrix(&q));
        let (c, cp) = (arm.coriolis(&q, &dq), p.coriolis(&q, &dq));
        let (g, gp) = (arm.gravity(&q), p.gravity(&q));
        let ms = mp.abs().max();
        assert!((m - mp).abs().max() <= 1e-12 * ms, "M {m} {mp}");
        let cs = cp.abs().max().max(1e-12);
        assert!(
            (c - cp).abs().max() <= 1e-12 * cs.max(ms * dq.abs().max()),
            "C {c} {cp}"
        );
        let gs = gp.abs().max().max(p.g * (p.g1 + p.g2));
        assert!((g - gp).abs().max() <= 1e-12 * gs, "G {g} {gp}");
        assert!(
            rel(
                arm.potential(&q),
                crate::plant::RigidArm::potential(&p, &q),
                p.g * (p.g1 + p.g2)
            ) <= 1e-12
        );
    }
}

#[test]
fn arm2_mapping_of_the_papers_values() {
    let p = robots::arm2_physical(13.33, 8.98, 8.75, 15.0, 8.75).unwrap();
    assert!((p.l1 - 1.0).abs() < 1e-15 && (p.m1 - 10.0).abs() < 1e-12);
    assert!(
        (p.lc2 - 0.875).abs() < 1e-12
            && (p.i2 - 1.32375).abs() < 1e-12
            && (p.i1 - 0.83).abs() < 1e-12
    );
}

fn forward_inverse<const N: usize>(arm: &SerialArm<N>) {
    let mut seed = 11;
    for _ in 0..50 {
        let q = random::<N>(&mut seed, 3.0);
        let dq = random::<N>(&mut seed, 2.0);
        let ddq = random::<N>(&mut seed, 5.0);
        let tau = arm.rnea(&q, &dq, &ddq);
        let back = arm.forward_dynamics(&q, &dq, &tau).unwrap();
        assert!(
            (back - ddq).abs().max() <= 1e-9 * ddq.abs().max(),
            "{back} {ddq}"
        );
        // M q'' + C q' + G (+ friction) = RNEA
        let m = arm.mass_matrix(&q);
        let c = arm.coriolis(&q, &dq);
        let sum = m * ddq + c * dq + arm.gravity(&q) + arm.friction(&dq);
        assert!(
            (sum - tau).abs().max() <= 1e-10 * tau.abs().max().max(1.0),
            "{sum} {tau}"
        );
        // M' - 2C skew
        let s = arm.mass_matrix_dot(&q, &dq) - 2.0 * c;
        assert!((s + s.transpose()).abs().max() <= 1e-12 * s.abs().max().max(1e-12));
        // M symmetric positive definite
        assert!((m - m.transpose()).abs().max() <= 1e-14 * m.abs().max());
        assert!(m.cholesky().is_some());
    }
}

#[test]
fn forward_inverse_and_coriolis_on_every_robot() {
    forward_inverse(&robots::panda().unwrap().try_into_static::<7>().unwrap());
    forward_inverse(&robots::ur5().unwrap().try_into_static::<6>().unwrap());
    forward_inverse(&robots::puma560().unwrap().try_into_static::<6>().unwrap());
    forward_inverse(&robots::planar(3).unwrap().try_into_static::<3>().unwrap());
    let mut chain = robots::panda().unwrap();
    for (k, l) in chain.links.iter_mut().enumerate() {
        l.armature = 0.1 * (k + 1) as f64;
        l.viscous = 0.5;
        l.coulomb = 0.3;
    }
    forward_inverse(&chain.try_into_static::<7>().unwrap());
}

#[test]
fn jacobians_match_central_differences() {
    let mut chain = robots::panda().unwrap();
    chain.links[2].viscous = 0.7;
    chain.links[4].coulomb = 0.2;
    chain.links[5].armature = 0.3;
    let arm = chain.try_into_static::<7>().unwrap();
    let mut seed = 3;
    let q = random::<7>(&mut seed, 2.0);
    let dq = random::<7>(&mut seed, 0.5);
    let tau = random::<7>(&mut seed, 10.0);
    let j = arm.accel_jacobians(&q, &dq, &tau).unwrap();
    let h = 1e-6;
    for k in 0..7 {
        let e = SVector::<f64, 7>::from_fn(|i, _| if i == k { h } else { 0.0 });
        let f = |q: SVector<f64, 7>, dq: SVector<f64, 7>, t: SVector<f64, 7>| {
            arm.forward_dynamics(&q, &dq, &t).unwrap()
        };
        let cq = (f(q + e, dq, tau) - f(q - e, dq, tau)) / (2.0 * h);
        let cdq = (f(q, dq + e, tau) - f(q, dq - e, tau)) / (2.0 * h);
        let ct = (f(q, dq, tau + e) - f(q, dq, tau - e)) / (2.0 * h);
        assert!((cq - j.d_q.column(k)).abs().max() <= 1e-5 * j.d_q.abs().max());
        assert!((cdq - j.d_dq.column(k)).abs().max() <= 1e-5 * j.d_dq.abs().max());
        assert!((ct - j.d_tau.column(k)).abs().max() <= 1e-5 * j.d_tau.abs().max());
    }
    let dm = arm.mass_matrix_derivatives(&q);
    for (k, d) in dm.iter().enumerate() {
        let e = SVector::<f64, 7>::from_fn(|i, _| if i == k { h } else { 0.0 });
        let c: SMatrix<f64, 7, 7> =
            (arm.mass_matrix(&(q + e)) - arm.mass_matrix(&(q - e))) / (2.0 * h);
        assert!((c - d).abs().max() <= 1e-6 * d.abs().max().max(1e-3));
    }
}

/// The analytic RNEA derivatives equal the dual-number ones (an independent computation: the
/// same RNEA differentiated by forward-mode arithmetic) on every shipped robot, with friction,
/// armature and prismatic joints mixed in.
fn analytic_derivatives_equal_dual<const N: usize>(arm: &SerialArm<N>, seed: &mut u64) {
    for _ in 0..200 {
        let q = random::<N>(seed, 3.0);
        let dq = random::<N>(seed, 2.0);
        let ddq = random::<N>(seed, 5.0);
        let (aq, av) = arm.rnea_derivatives(&q, &dq, &ddq);
        let (dq_ref, dv_ref) = arm.rnea_derivatives_dual(&q, &dq, &ddq);
        let sq = dq_ref.abs().max().max(1e-300);
        let sv = dv_ref.abs().max().max(1e-300);
        assert!(
            (aq - dq_ref).abs().max() <= 1e-12 * sq,
            "d/dq {aq} {dq_ref}"
        );
        assert!(
            (av - dv_ref).abs().max() <= 1e-12 * sv,
            "d/dq' {av} {dv_ref}"
        );
        // The fused pass of accel_jacobians: its M, q'' and Jacobians against CRBA, the
        // Cholesky forward dynamics and -M^-1 times the dual derivatives.
        let tau = random::<N>(seed, 20.0);
        let j = arm.accel_jacobians(&q, &dq, &tau).unwrap();
        let ddq_ref = arm.forward_dynamics(&q, &dq, &tau).unwrap();
        let minv = arm.mass_inverse(&q).unwrap();
        let (rq, rv) = arm.rnea_derivatives_dual(&q, &dq, &ddq_ref);
        let close = |a: SMatrix<f64, N, N>, b: SMatrix<f64, N, N>| {
            (a - b).abs().max() <= 1e-10 * b.abs().max().max(1e-300)
        };
        assert!((j.ddq - ddq_ref).abs().max() <= 1e-10 * ddq_ref.abs().max().max(1.0));
        assert!(close(j.d_tau, minv), "d/dtau");
        assert!(close(j.d_q, -(minv * rq)), "d/dq");
        assert!(close(j.d_dq, -(minv * rv)), "d/dq'");
    }
}

#[test]
fn analytic_rnea_derivatives_equal_dual_numbers() {
    let mut seed = 11;
    for chain in [
        robots::panda(),
        robots::ur5(),
        robots::puma560(),
        robots::puma560_geared(),
    ] {
        let mut chain = chain.unwrap();
        let n = chain.n_joints();
        for (k, l) in chain.links.iter_mut().enumerate() {
            l.viscous = 0.1 * k as f64;
            l.coulomb = if k % 2 == 0 { 0.3 } else { 0.0 };
            l.armature += 0.05;
        }
        if n == 7 {
            analytic_derivatives_equal_dual(&chain.try_into_static::<7>().unwrap(), &mut seed);
        } else {
            analytic_derivatives_equal_dual(&chain.try_into_static::<6>().unwrap(), &mut seed);
        }
    }
    // Prismatic joints inside the chain (the Panda with joints 2 and 5 sliding).
    let mut chain = robots::panda().unwrap();
    chain.links[1].kind = JointKind::Prismatic;
    chain.links[4].kind = JointKind::Prismatic;
    analytic_derivatives_equal_dual(&chain.try_into_static::<7>().unwrap(), &mut seed);
    analytic_derivatives_equal_dual(
        &robots::planar(3).unwrap().try_into_static::<3>().unwrap(),
        &mut seed,
    );
    analytic_derivatives_equal_dual(
        &robots::arm2().unwrap().try_into_static::<2>().unwrap(),
        &mut seed,
    );
}

#[test]
fn energy_is_conserved_without_friction() {
    // Classical RK4 is fourth order: the energy drift over a fixed time is O(h^4). Over 1 s of
    // the unforced Panda, h = 1 ms must give a drift (normalised by the largest kinetic
    // energy) below 1e-6 and halving h must divide it by 2^4 = 16 (accepted: 8 to 32).
    let arm = robots::panda().unwrap().try_into_static::<7>().unwrap();
    let drift = |h: f64| {
        let mut q = SVector::<f64, 7>::from_column_slice(&[0.3, -0.5, 0.2, -1.8, 0.1, 1.2, 0.4]);
        let mut dq = SVector::<f64, 7>::from_element(0.5);
        let e0 = arm.kinetic(&q, &dq) + arm.potential(&q);
        let mut kmax = arm.kinetic(&q, &dq);
        for _ in 0..(1.0 / h).round() as usize {
            (q, dq) = arm.rk4(&q, &dq, &SVector::zeros(), h, 1).unwrap();
            kmax = kmax.max(arm.kinetic(&q, &dq));
        }
        ((arm.kinetic(&q, &dq) + arm.potential(&q)) - e0).abs() / kmax
    };
    let (d1, d2) = (drift(1e-3), drift(5e-4));
    assert!(d1 < 1e-6, "drift {d1}");
    assert!((8.0..32.0).contains(&(d1 / d2)), "order: {d1} / {d2}");
}

#[test]
fn payload_adds_mass_at_the_tip() {
    let base = robots::planar(2).unwrap();
    let heavy = base
        .clone()
        .with_payload(
            2.0,
            nalgebra::Vector3::new(1.0, 0.0, 0.0),
            nalgebra::Matrix3::identity() * 1e-3,
        )
        .unwrap();
    let (a, b) = (
        base.try_into_static::<2>().unwrap(),
        heavy.try_into_static::<2>().unwrap(),
    );
    let q = Vector2::new(0.0, 0.0);
    // Extra gravity torque at joint 2 from 2 kg at 1 m: 2 * 9.81 * 1
    assert!(((b.gravity(&q) - a.gravity(&q))[1] - 2.0 * 9.81).abs() < 1e-12);
    assert!(robots::planar(2)
        .unwrap()
        .with_payload(
            -1.0,
            nalgebra::Vector3::zeros(),
            nalgebra::Matrix3::identity()
        )
        .is_err());
}

const GOOD: &str = r#"<robot name="r">
  <link name="base"/>
  <link name="a"><inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
  <link name="b">INERTIAL_B</link>
  <link name="hand"><inertial><origin xyz="0 0 0.1"/><mass value="0.5"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <joint name="j1" type="JTYPE"><parent link="base"/><child link="a"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><origin xyz="0 0 0.3"/><parent link="a"/><child link="b"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="jh" type="fixed"><origin xyz="0 0 0.2"/><parent link="b"/><child link="hand"/></joint>
</robot>"#;

fn urdf(b: &str, jtype: &str) -> String {
    GOOD.replace("INERTIAL_B", b).replace("JTYPE", jtype)
}

const B_OK: &str = r#"<inertial><mass value="2"/><inertia ixx="0.2" ixy="0" ixz="0" iyy="0.2" iyz="0" izz="0.2"/></inertial>"#;

fn model_error_naming(r: crate::error::Result<SerialChain>, name: &str) {
    match r {
        Err(Error::Model { name: n, message }) | Err(Error::Parameter { name: n, message }) => {
            assert!(
                n == name || message.contains(name),
                "{n}: {message} does not name {name}"
            )
        }
        other => panic!("expected an error naming {name}, got {other:?}"),
    }
}

#[test]
fn urdf_builds_and_merges_fixed_children() {
    let c = SerialChain::from_urdf_str(&urdf(B_OK, "revolute"), None, None, None).unwrap();
    assert_eq!(c.n_joints(), 2);
    assert_eq!(c.links[1].name, "b");
    // b (2 kg at 0) + hand (0.5 kg at z = 0.3 in b): mass 2.5, com z = 0.06
    assert!((c.links[1].body.mass - 2.5).abs() < 1e-15);
    assert!((c.links[1].body.com.z - 0.06).abs() < 1e-15);
    // parallel axis: ixx = 0.2 + 0.01 + 2 * 0.06^2 + 0.5 * 0.24^2
    let ixx = 0.2 + 0.01 + 2.0 * 0.06f64.powi(2) + 0.5 * 0.24f64.powi(2);
    assert!((c.links[1].body.inertia[(0, 0)] - ixx).abs() < 1e-15);
    let c = SerialChain::from_urdf_str(&urdf(B_OK, "continuous"), None, Some("a"), None).unwrap();
    assert_eq!(c.n_joints(), 1);
}

#[test]
fn urdf_bad_input_is_refused_by_name() {
    // b has no <inertial> and the merged hand is massless: a moving body without mass.
    let massless_hand = urdf("", "revolute")
        .replace("value=\"0.5\"", "value=\"0\"")
        .replace(
            "ixx=\"0.01\" ixy=\"0\" ixz=\"0\" iyy=\"0.01\" iyz=\"0\" izz=\"0.01\"",
            "ixx=\"0\" ixy=\"0\" ixz=\"0\" iyy=\"0\" iyz=\"0\" izz=\"0\"",
        );
    model_error_naming(
        SerialChain::from_urdf_str(&massless_hand, None, None, None),
        "b",
    );
    // with the hand's mass merged, b is fine
    assert!(SerialChain::from_urdf_str(&urdf("", "revolute"), None, None, None).is_ok());
    let bad = r#"<inertial><mass value="2"/><inertia ixx="0.2" ixy="0" ixz="0" iyy="0.2" iyz="0" izz="-0.2"/></inertial>"#;
    model_error_naming(
        SerialChain::from_urdf_str(&urdf(bad, "revolute"), None, None, None),
        "b",
    );
    let tri = r#"<inertial><mass value="2"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.5"/></inertial>"#;
    model_error_naming(
        SerialChain::from_urdf_str(&urdf(tri, "revolute"), None, None, None),
        "b",
    );
    model_error_naming(
        SerialChain::from_urdf_str(&urdf(B_OK, "floating"), None, None, None),
        "j1",
    );
    model_error_naming(
        SerialChain::from_urdf_str(&urdf(B_OK, "planar"), None, None, None),
        "j1",
    );
    model_error_naming(
        SerialChain::from_urdf_str(&urdf(B_OK, "revolute"), Some("nope"), None, None),
        "nope",
    );
    model_error_naming(
        SerialChain::from_urdf_str(&urdf(B_OK, "revolute"), None, Some("nope"), None),
        "nope",
    );
    model_error_naming(
        SerialChain::from_urdf_str(&urdf(B_OK, "revolute"), None, None, Some("yes")),
        "friction",
    );
    model_error_naming(
        SerialChain::from_urdf_str("<robot", None, None, None),
        "urdf",
    );
    // > 7 joints
    let mut s = String::from("<robot name=\"long\"><link name=\"l0\"/>");
    for k in 1..=8 {
        s += &format!("<link name=\"l{k}\"><inertial><mass value=\"1\"/><inertia ixx=\"0.1\" ixy=\"0\" ixz=\"0\" iyy=\"0.1\" iyz=\"0\" izz=\"0.1\"/></inertial></link>");
        s += &format!("<joint name=\"j{k}\" type=\"revolute\"><parent link=\"l{}\"/><child link=\"l{k}\"/><axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint>", k - 1);
    }
    s += "</robot>";
    model_error_naming(SerialChain::from_urdf_str(&s, None, None, None), "j8");
    assert_eq!(
        SerialChain::from_urdf_str(&s, None, Some("l7"), None)
            .unwrap()
            .n_joints(),
        7
    );
}

#[test]
fn any_arm_dispatches_by_joint_count() {
    let a = AnySerialArm::new(&robots::ur5().unwrap()).unwrap();
    assert_eq!(a.n_joints(), 6);
    assert!(a.mass_matrix(&[0.0; 5]).is_err());
    assert!(a.mass_matrix(&[f64::NAN; 6]).is_err());
    assert_eq!(a.mass_matrix(&[0.1; 6]).unwrap().len(), 36);
}

#[test]
fn dh_standard_and_modified_agree_on_a_planar_arm() {
    // Two-link planar arm: standard (a along x of frame i) vs modified (a_{i-1} in row i).
    let i = nalgebra::Matrix3::identity() * 0.01;
    let std_rows = [
        DhLink::revolute(1.0, 0.0, 0.0, 0.0, 1.0, [-0.5, 0.0, 0.0], i),
        DhLink::revolute(0.8, 0.0, 0.0, 0.0, 2.0, [-0.4, 0.0, 0.0], i),
    ];
    let mod_rows = [
        DhLink::revolute(0.0, 0.0, 0.0, 0.0, 1.0, [0.5, 0.0, 0.0], i),
        DhLink::revolute(1.0, 0.0, 0.0, 0.0, 2.0, [0.4, 0.0, 0.0], i),
    ];
    let a = SerialChain::from_dh(&std_rows, DhConvention::Standard)
        .unwrap()
        .try_into_static::<2>()
        .unwrap();
    let b = SerialChain::from_dh(&mod_rows, DhConvention::Modified)
        .unwrap()
        .try_into_static::<2>()
        .unwrap();
    let q = Vector2::new(0.4, -1.1);
    assert!((a.mass_matrix(&q) - b.mass_matrix(&q)).abs().max() < 1e-14);
    assert!((a.gravity(&q) - b.gravity(&q)).abs().max() < 1e-14);
}
