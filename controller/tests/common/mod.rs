//! In-process closed loop (no IPC): the scenario's law against its robot model,
//! integrated by RK4 with τ (and Jᵀ f_ext) held over each period, as the plant does.
#![allow(dead_code)]

use controller::build::{with_law, BuildOptions, LawVisitor};
use controller::law::{ControlLaw, LawInput};
use hilo_model::model::{manipulability, RobotModel, Vec4};
use shared::scenario::Scenario;

pub fn scenario(name: &str) -> Scenario {
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../scenarios")
        .join(format!("{name}.toml"));
    Scenario::load(Some(&p)).unwrap_or_else(|e| panic!("{e}"))
}

/// Figures of one simulated run.
#[derive(Debug, Default, Clone)]
pub struct Sim {
    /// RMS over the last 2 s.
    pub rms_joint: f64,
    pub rms_task: f64,
    pub final_task: f64,
    pub rate_first_s: f64,
    pub rate_last_s: f64,
    pub theta_norm_max: f64,
    pub w_mean: f64,
    pub max_tau: f64,
    pub final_x: [f64; 2],
    pub errors: u64,
}

/// f_ext as a function of t (planar x, y).
pub type Force = fn(f64) -> [f64; 3];

pub fn no_force(_: f64) -> [f64; 3] {
    [0.0; 3]
}

struct Run {
    sc: Scenario,
    force: Force,
}

impl LawVisitor for Run {
    type Out = Sim;
    fn visit<R, L, const TD: usize, const NP: usize>(self, model: R, mut law: L) -> Sim
    where
        R: RobotModel<TD, NP> + Clone,
        L: ControlLaw,
    {
        let sc = &self.sc;
        let dt = sc.run.dt();
        let n = sc.run.cycles();
        let mut q = Vec4::from(sc.q0.four());
        let mut qd = Vec4::from(sc.qd0.four());
        let mut out = Sim::default();
        let win = (2.0 * sc.run.rate_hz) as u64;
        let (mut js, mut ts, mut cnt) = (0.0, 0.0, 0u64);
        let (mut r_first, mut n_first, mut r_last, mut n_last) = (0.0, 0u64, 0.0, 0u64);
        let mut w_sum = 0.0;
        let mut tau = Vec4::zeros();
        law.start(&LawInput {
            t: 0.0,
            q,
            qd,
            f_ext: (self.force)(0.0),
        });
        let mut q_des: Option<Vec4> = None;
        let mut x_des: Option<[f64; 3]> = None;
        for k in 0..n {
            let t = k as f64 * dt;
            let f = (self.force)(t);
            let input = LawInput { t, q, qd, f_ext: f };
            match law.update(&input, dt) {
                Ok(c) => {
                    tau = c.tau;
                    q_des = c.q_des;
                    x_des = c.x_des;
                }
                Err(_) => out.errors += 1,
            }
            out.max_tau = out.max_tau.max(tau.amax());
            let x = model.forward_kinematics(&q);
            let xd = match (x_des, q_des) {
                (Some(v), _) => v,
                (None, Some(qr)) => {
                    let h = model.forward_kinematics(&qr);
                    std::array::from_fn(|i| if i < TD { h[i] } else { 0.0 })
                }
                (None, None) => [f64::NAN; 3],
            };
            let te: f64 = (0..TD).map(|i| (xd[i] - x[i]).powi(2)).sum::<f64>().sqrt();
            // No joint reference (task-space laws): absent, NaN.
            let je = q_des.map_or(f64::NAN, |qr| (qr - q).norm());
            if k >= n.saturating_sub(win) {
                js += je * je;
                ts += te * te;
                cnt += 1;
            }
            out.final_task = te;
            if t < 1.0 {
                r_first += law.theta_hat_dot_norm();
                n_first += 1;
            }
            if t >= sc.run.duration_s - 1.0 {
                r_last += law.theta_hat_dot_norm();
                n_last += 1;
            }
            let th: f64 = law.theta_hat().iter().map(|v| v * v).sum::<f64>().sqrt();
            out.theta_norm_max = out.theta_norm_max.max(th);
            w_sum += manipulability(&model.jacobian(&q));
            if std::env::var("SIM_TRACE").is_ok()
                && (k % 100 == 0 || (k < 40 && std::env::var("SIM_EARLY").is_ok()))
            {
                eprintln!(
                    "t {t:.3} e {te:.4} w {:.4} qd {:?} tau {:?} rate {:.3}",
                    manipulability(&model.jacobian(&q)),
                    qd.as_slice(),
                    tau.as_slice(),
                    law.theta_hat_dot_norm()
                );
            }
            // Plant: τ + Jᵀf held over the period, RK4.
            let j = model.jacobian(&q);
            let mut tau_ext = Vec4::zeros();
            for i in 0..4 {
                for r in 0..TD.min(3) {
                    tau_ext[i] += j[(r, i)] * f[r];
                }
            }
            let u = tau + tau_ext;
            if !(q.iter().chain(qd.iter()).all(|v| v.is_finite()) && u.amax() < 1e7) {
                out.errors += 1_000_000; // diverged
                break;
            }
            let acc = |q: &Vec4, v: &Vec4| {
                model
                    .forward_dynamics(q, v, &u)
                    .unwrap_or(Vec4::repeat(f64::NAN))
            };
            let k1a = acc(&q, &qd);
            let k2a = acc(&(q + qd * (dt / 2.0)), &(qd + k1a * (dt / 2.0)));
            let v2 = qd + k1a * (dt / 2.0);
            let v3 = qd + k2a * (dt / 2.0);
            let k3a = acc(&(q + v2 * (dt / 2.0)), &v3);
            let v4 = qd + k3a * dt;
            let k4a = acc(&(q + v3 * dt), &v4);
            q += (qd + v2 * 2.0 + v3 * 2.0 + v4) * (dt / 6.0);
            qd += (k1a + k2a * 2.0 + k3a * 2.0 + k4a) * (dt / 6.0);
        }
        let x = model.forward_kinematics(&q);
        out.final_x = [x[0], x[1]];
        out.rms_joint = (js / cnt as f64).sqrt();
        out.rms_task = (ts / cnt as f64).sqrt();
        out.rate_first_s = r_first / n_first.max(1) as f64;
        out.rate_last_s = r_last / n_last.max(1) as f64;
        out.w_mean = w_sum / n as f64;
        out
    }
}

pub fn simulate(sc: &Scenario, opts: BuildOptions, force: Force) -> Sim {
    with_law(
        sc,
        opts,
        Run {
            sc: sc.clone(),
            force,
        },
    )
    .unwrap()
}
