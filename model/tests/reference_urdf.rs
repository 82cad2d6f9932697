//! The generic algorithms on the committed Panda and UR5 URDFs against Pinocchio 4.1
//! (`scripts/gen_reference_urdf.py` → `tests/data/reference_urdf.json`; cargo needs no
//! Python). Every entry of every quantity must satisfy both
//! `|got − want| / max(1, |want|) ≤ 1e-10` and `|got − want| / ‖want‖∞ ≤ 1e-10`.

use hilo_model::rbd::{self, Data, Model};
use hilo_model::urdf;
use serde_json::Value;

const REFERENCE: &str = include_str!("data/reference_urdf.json");
const TOL: f64 = 1e-10;

fn floats(v: &Value, key: &str) -> Vec<f64> {
    v[key]
        .as_array()
        .unwrap_or_else(|| panic!("{key}: not an array"))
        .iter()
        .map(|x| x.as_f64().expect("number"))
        .collect()
}

fn check(what: &str, got: &[f64], want: &[f64], worst: &mut f64) {
    assert_eq!(got.len(), want.len(), "{what}: length");
    let norm = want.iter().fold(0.0_f64, |a, w| a.max(w.abs()));
    for (k, (g, w)) in got.iter().zip(want).enumerate() {
        let d = (g - w).abs();
        let e = (d / w.abs().max(1.0)).max(if norm > 0.0 { d / norm } else { d });
        assert!(e <= TOL, "{what}[{k}]: got {g}, want {w} (error {e:.2e})");
        *worst = worst.max(e);
    }
}

fn load(robot: &Value) -> Model {
    let file = robot["file"].as_str().unwrap();
    let tip = robot["tip"].as_str().unwrap();
    let path = format!("{}/../{file}", env!("CARGO_MANIFEST_DIR"));
    urdf::load_file(&path, Some(tip)).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn panda_and_ur5_match_pinocchio() {
    let doc: Value = serde_json::from_str(REFERENCE).unwrap();
    for robot in doc["robots"].as_array().unwrap() {
        let name = robot["robot"].as_str().unwrap();
        let model = load(robot);
        let n = model.nv();
        let mut data = Data::new(&model);
        let mut worst = 0.0_f64;
        let names: Vec<&str> = robot["joints"]
            .as_array()
            .unwrap()
            .iter()
            .map(|j| j.as_str().unwrap())
            .collect();
        assert_eq!(model.joint_names(), names, "{name}: chain joints");
        // The merged inertial parameters (the locking rule) equal Pinocchio's.
        check(
            &format!("{name} theta"),
            &model.parameters(),
            &floats(robot, "theta"),
            &mut worst,
        );
        let lim = |f: fn(&rbd::JointLimits) -> f64| -> Vec<f64> {
            model.joints.iter().map(|j| f(&j.limits)).collect()
        };
        assert_eq!(lim(|l| l.lower), floats(robot, "lower"), "{name}: lower");
        assert_eq!(lim(|l| l.upper), floats(robot, "upper"), "{name}: upper");
        assert_eq!(
            lim(|l| l.velocity),
            floats(robot, "velocity"),
            "{name}: velocity"
        );
        assert_eq!(lim(|l| l.effort), floats(robot, "effort"), "{name}: effort");
        for (s, st) in robot["states"].as_array().unwrap().iter().enumerate() {
            let w = |what: &str| format!("{name}/{s}/{what}");
            let (q, qd, qdd) = (floats(st, "q"), floats(st, "qd"), floats(st, "qdd"));
            let (v, a) = (floats(st, "v"), floats(st, "a"));

            let tau = rbd::rnea(&model, &mut data, &q, &qd, &qdd).to_vec();
            check(&w("tau"), &tau, &floats(st, "tau"), &mut worst);

            rbd::crba(&model, &mut data, &q);
            let m: Vec<f64> = (0..n * n).map(|k| data.m[(k / n, k % n)]).collect();
            check(&w("M"), &m, &floats(st, "M"), &mut worst);

            let g = rbd::generalized_gravity(&model, &mut data, &q).to_vec();
            check(&w("g"), &g, &floats(st, "g"), &mut worst);

            let cqd = rbd::coriolis_times(&model, &mut data, &q, &qd, &qd).to_vec();
            check(&w("cqd"), &cqd, &floats(st, "cqd"), &mut worst);
            let nle = rbd::nonlinear_effects(&model, &mut data, &q, &qd).to_vec();
            let nle_ref: Vec<f64> = floats(st, "cqd")
                .iter()
                .zip(floats(st, "g"))
                .map(|(c, g)| c + g)
                .collect();
            check(&w("nle"), &nle, &nle_ref, &mut worst);

            let cv = rbd::coriolis_times(&model, &mut data, &q, &qd, &v).to_vec();
            check(&w("cv"), &cv, &floats(st, "cv"), &mut worst);
            rbd::coriolis_matrix(&model, &mut data, &q, &qd);
            let cmv: Vec<f64> = (0..n)
                .map(|i| (0..n).map(|j| data.c[(i, j)] * v[j]).sum())
                .collect();
            check(&w("C v"), &cmv, &floats(st, "cv"), &mut worst);
            let yt = rbd::reference_torque(&model, &mut data, &q, &qd, &v, &a).to_vec();
            check(&w("M a + C v + G"), &yt, &floats(st, "y_theta"), &mut worst);

            let ddq = rbd::aba(&model, &mut data, &q, &qd, &floats(st, "tau_test")).to_vec();
            check(&w("ddq"), &ddq, &floats(st, "ddq"), &mut worst);

            rbd::jacobian_time_variation(&model, &mut data, &q, &qd);
            check(
                &w("x_tip"),
                data.o_m_tip.p.as_slice(),
                &floats(st, "x_tip"),
                &mut worst,
            );
            let r: Vec<f64> = (0..9).map(|k| data.o_m_tip.r[(k / 3, k % 3)]).collect();
            check(&w("R_tip"), &r, &floats(st, "R_tip"), &mut worst);
            let j: Vec<f64> = (0..6 * n).map(|k| data.j[(k / n, k % n)]).collect();
            check(&w("J"), &j, &floats(st, "J"), &mut worst);
            check(
                &w("djdq"),
                data.dj_dq.as_slice(),
                &floats(st, "djdq"),
                &mut worst,
            );

            // Y(q, q̇, q̇, q̈) equals Pinocchio's joint torque regressor entry by entry
            // (same parameters, same frames), and Y Θ with v ≠ q̇ equals M a + C v + G.
            rbd::regressor(&model, &mut data, &q, &qd, &qd, &qdd);
            let y: Vec<f64> = (0..n * 10 * n)
                .map(|k| data.y[(k / (10 * n), k % (10 * n))])
                .collect();
            check(&w("Y"), &y, &floats(st, "Y"), &mut worst);
            rbd::regressor(&model, &mut data, &q, &qd, &v, &a);
            let theta = model.parameters();
            let ytheta: Vec<f64> = (0..n)
                .map(|i| (0..10 * n).map(|k| data.y[(i, k)] * theta[k]).sum())
                .collect();
            check(
                &w("Y(v,a) theta"),
                &ytheta,
                &floats(st, "y_theta"),
                &mut worst,
            );

            let ke = rbd::kinetic_energy(&model, &mut data, &q, &qd);
            let pe = rbd::potential_energy(&model, &mut data, &q);
            check(
                &w("kinetic"),
                &[ke],
                &[st["kinetic"].as_f64().unwrap()],
                &mut worst,
            );
            check(
                &w("potential"),
                &[pe],
                &[st["potential"].as_f64().unwrap()],
                &mut worst,
            );
        }
        println!("{name}: worst error {worst:.2e} over all quantities");
    }
}
