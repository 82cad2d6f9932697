//! The seed robots written as URDF by `hilo model urdf`, run through the generic
//! algorithms of hilo-model, equal their closed forms to 1e-12 for every preset: M, C
//! (matrix and C q̇), G, the end-effector position and its Jacobian rows, forward
//! dynamics, and `Y_urdf Θ_urdf` = RNEA = the closed form's `Y Θ` (also for v ≠ q̇).

use std::process::Command;

use hilo_model::model::{Planar4, Quanser4, RobotModel, Vec4};
use hilo_model::params::{RobotKind, RobotParams};
use hilo_model::rbd::{self, Data, Model};
use nalgebra::SVector;

const TOL: f64 = 1e-12;

fn close(what: &str, got: f64, want: f64) {
    assert!(
        (got - want).abs() <= TOL * want.abs().max(1.0),
        "{what}: generic {got} vs closed form {want} (diff {:e})",
        (got - want).abs()
    );
}

/// `hilo model urdf` for a preset, loaded back.
fn urdf_model(robot: &str, preset: &str, tip: &str) -> Model {
    let dir = std::env::temp_dir().join(format!("hilo-urdf-seed-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(format!("{robot}-{preset}.urdf"));
    let out = Command::new(env!("CARGO_BIN_EXE_hilo"))
        .args([
            "model", "urdf", "--robot", robot, "--params", preset, "--out",
        ])
        .arg(&path)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let model = hilo_model::urdf::load_file(&path, Some(tip)).unwrap_or_else(|e| panic!("{e}"));
    let _ = std::fs::remove_file(&path);
    model
}

struct Rng(u64);
impl Rng {
    fn vec4(&mut self, scale: f64) -> Vec4 {
        Vec4::from_fn(|_, _| {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            scale * ((self.0 >> 11) as f64 / (1u64 << 52) as f64 - 1.0)
        })
    }
}

/// Compares one robot; `rows` maps the closed form's task rows to rows of the
/// URDF's 6×n Jacobian / root-frame position.
fn compare<R: RobotModel<TD, NP>, const TD: usize, const NP: usize>(
    name: &str,
    closed: &R,
    model: &Model,
    rows: [usize; TD],
) {
    assert_eq!(model.nv(), 4, "{name}: 4 joints");
    let mut data = Data::new(model);
    let theta = model.parameters();
    let mut rng = Rng(0x2545f4914f6cdd1d);
    for s in 0..200 {
        let (q, qd, qdd) = (rng.vec4(3.2), rng.vec4(2.0), rng.vec4(2.0));
        let (v, a) = (rng.vec4(2.0), rng.vec4(2.0));
        let (qs, qds, qdds) = (q.as_slice(), qd.as_slice(), qdd.as_slice());
        let w = |what: &str| format!("{name} state {s}: {what}");

        rbd::crba(model, &mut data, qs);
        let m = closed.mass_matrix(&q);
        rbd::coriolis_matrix(model, &mut data, qs, qds);
        let c = closed.coriolis(&q, &qd);
        for i in 0..4 {
            for j in 0..4 {
                close(&w(&format!("M[{i},{j}]")), data.m[(i, j)], m[(i, j)]);
                close(&w(&format!("C[{i},{j}]")), data.c[(i, j)], c[(i, j)]);
            }
        }
        let cqd = c * qd;
        let gen_cqd = rbd::coriolis_times(model, &mut data, qs, qds, qds).to_vec();
        let g = closed.gravity(&q);
        let gen_g = rbd::generalized_gravity(model, &mut data, qs).to_vec();
        let tau = closed.inverse_dynamics(&q, &qd, &qdd);
        let gen_tau = rbd::rnea(model, &mut data, qs, qds, qdds).to_vec();
        let fd = closed.forward_dynamics(&q, &qd, &tau).unwrap();
        let gen_fd = rbd::aba(model, &mut data, qs, qds, tau.as_slice()).to_vec();
        let yta: SVector<f64, 4> = closed.regressor(&q, &qd, &v, &a) * closed.theta();
        rbd::regressor(model, &mut data, qs, qds, v.as_slice(), a.as_slice());
        let yt_urdf: Vec<f64> = (0..4)
            .map(|i| (0..40).map(|k| data.y[(i, k)] * theta[k]).sum())
            .collect();
        rbd::regressor(model, &mut data, qs, qds, qds, qdds);
        let y_rnea: Vec<f64> = (0..4)
            .map(|i| (0..40).map(|k| data.y[(i, k)] * theta[k]).sum())
            .collect();
        for i in 0..4 {
            close(&w(&format!("Cq̇[{i}]")), gen_cqd[i], cqd[i]);
            close(&w(&format!("G[{i}]")), gen_g[i], g[i]);
            close(&w(&format!("τ[{i}]")), gen_tau[i], tau[i]);
            close(&w(&format!("ABA q̈[{i}]")), gen_fd[i], fd[i]);
            close(&w(&format!("Y(q̇,q̈)Θ = RNEA [{i}]")), y_rnea[i], gen_tau[i]);
            close(&w(&format!("Y(v,a)Θ [{i}]")), yt_urdf[i], yta[i]);
        }
        rbd::tip_jacobian(model, &mut data, qs);
        let x = closed.forward_kinematics(&q);
        let jac = closed.jacobian(&q);
        for (r, &row) in rows.iter().enumerate() {
            close(&w(&format!("x[{r}]")), data.o_m_tip.p[row], x[r]);
            for k in 0..4 {
                close(&w(&format!("J[{r},{k}]")), data.j[(row, k)], jac[(r, k)]);
            }
        }
    }
}

#[test]
fn planar4_presets_as_urdf_equal_the_closed_form() {
    for &preset in RobotKind::Planar4.presets() {
        let RobotParams::Planar4(p) = RobotParams::load(RobotKind::Planar4, preset).unwrap() else {
            unreachable!()
        };
        let model = urdf_model("planar4", preset, "tip");
        // The seed's plane is turned upright: seed (x, y) = root (x, z).
        compare(
            &format!("planar4/{preset}"),
            &Planar4::new(p),
            &model,
            [0, 2],
        );
    }
}

#[test]
fn quanser4_presets_as_urdf_equal_the_closed_form() {
    for &preset in RobotKind::Quanser4.presets() {
        let RobotParams::Quanser4(p) = RobotParams::load(RobotKind::Quanser4, preset).unwrap()
        else {
            unreachable!()
        };
        let model = urdf_model("quanser4", preset, "payload");
        compare(
            &format!("quanser4/{preset}"),
            &Quanser4::new(p),
            &model,
            [0, 1, 2],
        );
    }
}

#[test]
fn model_urdf_rejects_an_unknown_robot_with_one_line() {
    let out = Command::new(env!("CARGO_BIN_EXE_hilo"))
        .args(["model", "urdf", "--robot", "delta3"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(err.contains("unknown robot `delta3`"), "{err}");
}

#[test]
fn committed_seed_urdfs_are_the_generator_output() {
    for (robot, preset) in [("planar4", "table-2.1"), ("quanser4", "qarm")] {
        let out = Command::new(env!("CARGO_BIN_EXE_hilo"))
            .args(["model", "urdf", "--robot", robot, "--params", preset])
            .output()
            .unwrap();
        assert!(out.status.success());
        let path = format!(
            "{}/models/{robot}-{preset}.urdf",
            env!("CARGO_MANIFEST_DIR")
        );
        let committed = std::fs::read_to_string(&path).unwrap();
        assert_eq!(
            String::from_utf8(out.stdout).unwrap(),
            committed,
            "{path} is stale: rerun `hilo model urdf --robot {robot} --params {preset} --out {path}`"
        );
    }
}
