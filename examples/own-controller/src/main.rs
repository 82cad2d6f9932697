//! A controller of one's own: PD + gravity compensation for planar4,
//! τ = K_P (q_d − q) + K_D (q̇_d − q̇) + g(q), built on hilo's Rust SDK
//! (`controller::serve`), so it has `hilo controller`'s command line, handshake,
//! timing stamps, telemetry, report and restart behaviour. Its own flags: `--kp`, `--kd`,
//! which are also its tunable parameters (`hilo param set --session S kp=900`).

use controller::law::{finite, Command, ControlError, ControlLaw, LawInput, Tunable};
use controller::trajectory::JointTrajectory;
use hilo_model::model::{Planar4, RobotModel, Vec4};
use hilo_model::params::RobotParams;
use shared::scenario::Scenario;

/// This controller's own flags, next to the standard ones.
#[derive(clap::Args, Debug)]
struct Gains {
    /// Proportional gain, N·m/rad (every joint).
    #[arg(long, default_value_t = 800.0)]
    kp: f64,
    /// Derivative gain, N·m·s/rad (every joint).
    #[arg(long, default_value_t = 100.0)]
    kd: f64,
}

struct PdGravity {
    model: Planar4,
    kp: f64,
    kd: f64,
    reference: JointTrajectory,
}

impl ControlLaw for PdGravity {
    fn name(&self) -> &'static str {
        "own-pd-gravity"
    }
    fn start(&mut self, _initial: &LawInput) {}
    fn update(&mut self, x: &LawInput, _period: f64) -> Result<Command, ControlError> {
        x.check()?;
        let r = self.reference.at(x.t);
        let tau: Vec4 = (r.q - x.q) * self.kp + (r.qd - x.qd) * self.kd + self.model.gravity(&x.q);
        Ok(Command {
            tau: finite(tau)?,
            q_des: Some(r.q),
            x_des: None,
        })
    }
    /// What `hilo param` may change between two cycles (checked against the ranges
    /// before `set_param` is called).
    fn tunables(&self) -> &'static [Tunable] {
        const T: &[Tunable] = &[
            Tunable {
                name: "kp",
                unit: "N·m/rad",
                min: 0.0,
                max: 1e5,
            },
            Tunable {
                name: "kd",
                unit: "N·m·s/rad",
                min: 0.0,
                max: 1e4,
            },
        ];
        T
    }
    fn param(&self, i: usize) -> f64 {
        [self.kp, self.kd][i]
    }
    fn set_param(&mut self, i: usize, v: f64) {
        *[&mut self.kp, &mut self.kd][i] = v;
    }
}

fn build(sc: &Scenario, g: &Gains) -> Result<(Planar4, PdGravity), String> {
    let RobotParams::Planar4(p) = &sc.robot else {
        return Err(format!(
            "{}: field `robot.name`: this controller is for planar4",
            sc.file
        ));
    };
    if !(g.kp.is_finite() && g.kp >= 0.0 && g.kd.is_finite() && g.kd >= 0.0) {
        return Err("--kp and --kd must be finite and ≥ 0".into());
    }
    let model = Planar4::new(p.clone());
    let law = PdGravity {
        model: model.clone(),
        kp: g.kp,
        kd: g.kd,
        reference: JointTrajectory::from_config(&sc.trajectory, sc.q0.four()),
    };
    Ok((model, law))
}

fn main() {
    std::process::exit(controller::serve("own-controller", build));
}
