//! planar4 (seed 001): regressor identity, Christoffel structure, finite-difference
//! derivatives, and M and V against the physical chain computed independently.

mod common;

use common::{check_all, check_kinetic_energy, Rng};
use hilo_model::model::{Planar4, RobotModel, Vec4, GRAVITY, PLANAR4_NP};
use hilo_model::params::{Planar4Params, PLANAR4_PRESETS};
use nalgebra::Vector2;

fn presets() -> Vec<Planar4Params> {
    PLANAR4_PRESETS
        .iter()
        .map(|n| Planar4Params::preset(n).unwrap())
        .collect()
}

/// Random physical parameters with lc ≠ l/2.
fn random_params(rng: &mut Rng) -> Planar4Params {
    let l = [
        rng.uniform(0.2, 1.5),
        rng.uniform(0.2, 1.5),
        rng.uniform(0.2, 1.5),
        rng.uniform(0.2, 1.5),
    ];
    let mut lc = [0.0; 4];
    for i in 0..4 {
        lc[i] = l[i] * rng.uniform(0.05, 1.0);
    }
    Planar4Params {
        l,
        lc,
        m: [
            rng.uniform(0.1, 4.0),
            rng.uniform(0.1, 4.0),
            rng.uniform(0.1, 4.0),
            rng.uniform(0.1, 4.0),
        ],
        inertia: [
            rng.uniform(0.001, 0.3),
            rng.uniform(0.001, 0.3),
            rng.uniform(0.001, 0.3),
            rng.uniform(0.001, 0.3),
        ],
    }
}

/// CoM positions of the four links straight from the geometry (eq. 2, Fig. 1.1).
fn com_positions(p: &Planar4Params, q: &Vec4) -> [Vector2<f64>; 4] {
    let mut out = [Vector2::zeros(); 4];
    let mut joint = Vector2::zeros();
    let mut ang = 0.0;
    for i in 0..4 {
        ang += q[i];
        let e = Vector2::new(ang.cos(), ang.sin());
        out[i] = joint + p.lc[i] * e;
        joint += p.l[i] * e;
    }
    out
}

fn kinetic_energy_chain(p: &Planar4Params, q: &Vec4, qd: &Vec4) -> f64 {
    let h = 1e-6;
    let plus = com_positions(p, &(q + qd * h));
    let minus = com_positions(p, &(q - qd * h));
    let mut ke = 0.0;
    let mut omega = 0.0;
    for i in 0..4 {
        omega += qd[i];
        let v = (plus[i] - minus[i]) / (2.0 * h);
        ke += 0.5 * p.m[i] * v.norm_squared() + 0.5 * p.inertia[i] * omega * omega;
    }
    ke
}

#[test]
fn presets_satisfy_all_identities() {
    for (i, p) in presets().into_iter().enumerate() {
        check_all(&Planar4::new(p), 100 + i as u64, 1000);
    }
}

#[test]
fn random_parameters_satisfy_all_identities() {
    let mut rng = Rng::new(7);
    for i in 0..5 {
        check_all(&Planar4::new(random_params(&mut rng)), 200 + i, 1000);
    }
}

#[test]
fn mass_matrix_matches_kinetic_energy_of_the_chain() {
    let mut rng = Rng::new(11);
    let mut sets = presets();
    sets.push(random_params(&mut rng));
    for p in sets {
        let r = Planar4::new(p.clone());
        check_kinetic_energy(&r, &mut rng, 300, |q, qd| kinetic_energy_chain(&p, q, qd));
    }
}

#[test]
fn potential_energy_matches_the_chain() {
    let mut rng = Rng::new(12);
    let p = random_params(&mut rng);
    let r = Planar4::new(p.clone());
    for _ in 0..300 {
        let q = rng.angles();
        let v_chain: f64 = com_positions(&p, &q)
            .iter()
            .zip(p.m)
            .map(|(c, m)| m * GRAVITY * c.y)
            .sum();
        assert!((r.potential_energy(&q) - v_chain).abs() < 1e-12 * (1.0 + v_chain.abs()));
    }
}

#[test]
fn forward_kinematics_is_eq_2() {
    let p = Planar4Params::preset("table-2.1").unwrap();
    let r = Planar4::new(p.clone());
    let mut rng = Rng::new(13);
    for _ in 0..100 {
        let q = rng.angles();
        let (q1, q12, q123, q1234) = (q[0], q[0] + q[1], q[0] + q[1] + q[2], q.sum());
        let x = p.l[0] * q1.cos() + p.l[1] * q12.cos() + p.l[2] * q123.cos() + p.l[3] * q1234.cos();
        let y = p.l[0] * q1.sin() + p.l[1] * q12.sin() + p.l[2] * q123.sin() + p.l[3] * q1234.sin();
        let fk = r.forward_kinematics(&q);
        assert!((fk.x - x).abs() < 1e-13 && (fk.y - y).abs() < 1e-13);
        let tip = r.joint_positions(&q)[3];
        assert!((tip - fk).amax() < 1e-13);
    }
    // Stretched along +x at q = 0.
    let fk0 = r.forward_kinematics(&Vec4::zeros());
    assert!((fk0.x - p.l.iter().sum::<f64>()).abs() < 1e-15 && fk0.y == 0.0);
}

#[test]
fn theta_is_section_1_8() {
    let p = Planar4Params::preset("table-2.1").unwrap();
    let th = Planar4::new(p.clone()).theta();
    assert_eq!(th.len(), PLANAR4_NP);
    let [l1, l2, l3, _] = p.l;
    let [lc1, lc2, lc3, lc4] = p.lc;
    let [m1, m2, m3, m4] = p.m;
    let [i1, i2, i3, i4] = p.inertia;
    let expect = [
        m2 * l1 * lc2 + m3 * l1 * l2 + m4 * l1 * l2,
        m4 * l1 * l3 + m3 * l1 * lc3,
        m4 * l1 * lc4,
        m3 * l2 * lc3 + m4 * l2 * l3,
        m4 * l2 * lc4,
        m4 * l3 * lc4,
        m1 * lc1.powi(2)
            + m2 * (l1.powi(2) + lc2.powi(2))
            + m3 * (l1.powi(2) + l2.powi(2) + lc3.powi(2))
            + m4 * (l1.powi(2) + l2.powi(2) + l3.powi(2) + lc4.powi(2))
            + i1
            + i2
            + i3
            + i4,
        m2 * lc2.powi(2)
            + m3 * (l2.powi(2) + lc3.powi(2))
            + m4 * (l2.powi(2) + l3.powi(2) + lc4.powi(2))
            + i2
            + i3
            + i4,
        m3 * lc3.powi(2) + m4 * (l3.powi(2) + lc4.powi(2)) + i3 + i4,
        m4 * lc4.powi(2) + i4,
        m1 * lc1 + (m2 + m3 + m4) * l1,
        m2 * lc2 + (m3 + m4) * l2,
        m3 * lc3 + m4 * l3,
        m4 * lc4,
    ];
    for (i, e) in expect.iter().enumerate() {
        assert!((th[i] - e).abs() < 1e-14 * e.abs(), "θ{}", i + 1);
    }
}

#[test]
fn gravity_row_one_uses_corrected_eq_25() {
    // Erratum: the c123 coefficient is m3 lc3 + m4 l3 (printed m3 lc3 + m4 lc4).
    let p = Planar4Params {
        lc: [0.3, 0.2, 0.1, 0.4],
        ..Planar4Params::preset("table-2.1").unwrap()
    };
    let r = Planar4::new(p.clone());
    // q = (0, 0, 0, π/2): c1 = c12 = c123 = 1, c1234 = 0.
    let q = Vec4::new(0.0, 0.0, 0.0, std::f64::consts::FRAC_PI_2);
    let [m1, m2, m3, m4] = p.m;
    let [l1, l2, l3, _] = p.l;
    let [lc1, lc2, lc3, _] = p.lc;
    let g1 = GRAVITY
        * ((m1 * lc1 + (m2 + m3 + m4) * l1) + (m2 * lc2 + (m3 + m4) * l2) + (m3 * lc3 + m4 * l3));
    assert!((r.gravity(&q)[0] - g1).abs() < 1e-12);
}

#[test]
fn models_are_clone_debug_send_sync() {
    fn check<T: Clone + std::fmt::Debug + Send + Sync + 'static>() {}
    check::<Planar4>();
    check::<hilo_model::model::Quanser4>();
    check::<hilo_model::model::AnyRobot>();
    let any = hilo_model::model::AnyRobot::from_params(
        &hilo_model::params::RobotParams::default_for(hilo_model::params::RobotKind::Quanser4),
    );
    assert_eq!(
        (any.name(), any.task_dim(), any.n_params()),
        ("quanser4", 3, 9)
    );
    assert_eq!(any.theta_vec().len(), 9);
}
