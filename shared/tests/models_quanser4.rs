//! quanser4 (seed 000, physical chain of docs/models.md "Errata"): regressor identity, Christoffel
//! structure, finite-difference derivatives, and M and V against the chain computed
//! independently with rotation matrices.

mod common;

use common::{check_all, check_kinetic_energy, Rng};
use hilo_model::model::{Quanser4, RobotModel, Vec4, GRAVITY, QUANSER4_NP};
use hilo_model::params::{Quanser4Params, QARM_JOINT_LIMITS};
use nalgebra::{Matrix3, Rotation3, Vector3};

fn random_params(rng: &mut Rng) -> Quanser4Params {
    let lambda1 = rng.uniform(0.05, 0.5);
    let lambda2 = rng.uniform(0.1, 0.6);
    let lambda3 = rng.uniform(0.1, 0.6);
    Quanser4Params {
        lambda1,
        lambda_c1: lambda1 * rng.uniform(0.05, 1.0),
        lambda2,
        lambda_c2: lambda2 * rng.uniform(0.05, 1.0),
        lambda3,
        lambda_c3: lambda3 * rng.uniform(0.05, 1.0),
        lambda_c4: lambda3 * rng.uniform(0.05, 1.0),
        m1: rng.uniform(0.1, 3.0),
        m2: rng.uniform(0.1, 3.0),
        m3: rng.uniform(0.1, 3.0),
        m4: rng.uniform(0.05, 1.0),
        m_l: rng.uniform(0.01, 1.0),
        i1a: rng.uniform(1e-4, 1e-2),
        i2a: rng.uniform(1e-4, 1e-2),
        i2l: rng.uniform(1e-4, 1e-2),
        i3a: rng.uniform(1e-4, 1e-2),
        i3l: rng.uniform(1e-4, 1e-2),
        i4a: rng.uniform(1e-5, 1e-3),
        i4l: rng.uniform(1e-5, 1e-3),
    }
}

struct Body {
    /// World rotation of the body frame.
    rot: Rotation3<f64>,
    /// World CoM position.
    com: Vector3<f64>,
    mass: f64,
    /// Inertia about the CoM in the body frame.
    inertia: Matrix3<f64>,
}

/// The chain of docs/models.md "Errata", table by table: joint origins, axes, CoMs, inertias.
fn bodies(p: &Quanser4Params, q: &Vec4) -> Vec<Body> {
    let r1 = Rotation3::from_axis_angle(&Vector3::z_axis(), q[0]);
    let o1 = Vector3::zeros();
    let r2 = r1 * Rotation3::from_axis_angle(&Vector3::y_axis(), q[1]);
    let o2 = o1 + r1 * Vector3::new(0.0, 0.0, p.lambda1);
    let r3 = r2 * Rotation3::from_axis_angle(&Vector3::y_axis(), q[2]);
    let o3 = o2 + r2 * Vector3::new(p.lambda2, 0.0, 0.0);
    let r4 = r3 * Rotation3::from_axis_angle(&-Vector3::z_axis(), q[3]);
    let o4 = o3;
    vec![
        Body {
            rot: r1,
            com: o1 + r1 * Vector3::new(0.0, 0.0, p.lambda1 - p.lambda_c1),
            mass: p.m1,
            inertia: Matrix3::from_diagonal(&Vector3::new(0.0, 0.0, p.i1a)),
        },
        Body {
            rot: r2,
            com: o2 + r2 * Vector3::new(p.lambda2 - p.lambda_c2, 0.0, 0.0),
            mass: p.m2,
            inertia: Matrix3::from_diagonal(&Vector3::new(p.i2a, p.i2l, p.i2l)),
        },
        Body {
            rot: r3,
            com: o3 + r3 * Vector3::new(0.0, 0.0, -p.lambda_c3),
            mass: p.m3,
            inertia: Matrix3::from_diagonal(&Vector3::new(p.i3l, p.i3l, p.i3a)),
        },
        Body {
            rot: r4,
            com: o4 + r4 * Vector3::new(0.0, 0.0, -(p.lambda3 - p.lambda_c4)),
            mass: p.m4,
            inertia: Matrix3::from_diagonal(&Vector3::new(p.i4l, p.i4l, p.i4a)),
        },
        Body {
            rot: r4,
            com: o4 + r4 * Vector3::new(0.0, 0.0, -p.lambda3),
            mass: p.m_l,
            inertia: Matrix3::zeros(),
        },
    ]
}

/// KE from body velocities: v by central differences, body angular velocity from
/// `Rᵀ Ṙ` (vee of the skew matrix).
fn kinetic_energy_chain(p: &Quanser4Params, q: &Vec4, qd: &Vec4) -> f64 {
    let h = 1e-6;
    let plus = bodies(p, &(q + qd * h));
    let minus = bodies(p, &(q - qd * h));
    let now = bodies(p, q);
    let mut ke = 0.0;
    for ((b, bp), bm) in now.iter().zip(&plus).zip(&minus) {
        let v = (bp.com - bm.com) / (2.0 * h);
        let rdot = (bp.rot.matrix() - bm.rot.matrix()) / (2.0 * h);
        let w = b.rot.matrix().transpose() * rdot;
        let omega = Vector3::new(w[(2, 1)], w[(0, 2)], w[(1, 0)]);
        ke += 0.5 * b.mass * v.norm_squared() + 0.5 * omega.dot(&(b.inertia * omega));
    }
    ke
}

#[test]
fn default_parameters_satisfy_all_identities() {
    check_all(&Quanser4::new(Quanser4Params::default()), 300, 1000);
}

#[test]
fn random_parameters_satisfy_all_identities() {
    let mut rng = Rng::new(17);
    for i in 0..5 {
        check_all(&Quanser4::new(random_params(&mut rng)), 400 + i, 1000);
    }
}

#[test]
fn mass_matrix_matches_kinetic_energy_of_the_chain() {
    let mut rng = Rng::new(19);
    let mut sets = vec![Quanser4Params::default()];
    for _ in 0..3 {
        sets.push(random_params(&mut rng));
    }
    for p in sets {
        let r = Quanser4::new(p.clone());
        check_kinetic_energy(&r, &mut rng, 300, |q, qd| kinetic_energy_chain(&p, q, qd));
    }
}

#[test]
fn potential_energy_and_tip_match_the_chain() {
    let mut rng = Rng::new(23);
    for _ in 0..4 {
        let p = random_params(&mut rng);
        let r = Quanser4::new(p.clone());
        for _ in 0..100 {
            let q = rng.angles();
            let bs = bodies(&p, &q);
            let v_chain: f64 = bs.iter().map(|b| b.mass * GRAVITY * b.com.z).sum();
            assert!((r.potential_energy(&q) - v_chain).abs() < 1e-12 * (1.0 + v_chain.abs()));
            let tip = bs[4].com;
            assert!(
                (r.forward_kinematics(&q) - tip).amax() < 1e-13,
                "payload point is the tip"
            );
        }
    }
}

#[test]
fn qarm_geometry_at_home_pose() {
    let r = Quanser4::new(Quanser4Params::default());
    // q = 0: upper arm along +x, forearm straight down.
    let x = r.forward_kinematics(&Vec4::zeros());
    assert!((x - Vector3::new(0.35, 0.0, 0.14 - 0.25)).amax() < 1e-15);
    assert_eq!(r.theta().len(), QUANSER4_NP);
    // Joint limits as published (degrees).
    let deg = QARM_JOINT_LIMITS.map(|[lo, hi]| [lo.to_degrees().round(), hi.to_degrees().round()]);
    assert_eq!(
        deg,
        [
            [-170.0, 170.0],
            [-85.0, 85.0],
            [-95.0, 75.0],
            [-160.0, 160.0]
        ]
    );
}
