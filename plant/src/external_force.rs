//! External end-effector force profiles (none, step, pulse train, samples from a CSV
//! file). The plant applies `Jᵀ(q) f` to the joints, held over each period like τ,
//! and reports `f` in the state as a wrist force sensor would.

use hilo_model::model::{RobotModel, Vec4};
use shared::scenario::ExternalForce;

/// `Jᵀ(q) f`: the joint torques an end-effector force f produces (the first TD
/// components of f: x, y for the planar arm).
#[inline]
pub fn joint_torque<R: RobotModel<TD, NP>, const TD: usize, const NP: usize>(
    model: &R,
    q: &Vec4,
    f: &[f64; 3],
) -> Vec4 {
    let j = model.jacobian(q);
    let mut tau = Vec4::zeros();
    for i in 0..4 {
        for (r, fr) in f.iter().enumerate().take(TD.min(3)) {
            tau[i] += j[(r, i)] * fr;
        }
    }
    tau
}

/// A profile ready for the loop: evaluation is allocation-free (samples are owned,
/// looked up by binary search).
#[derive(Clone, Debug, PartialEq)]
pub struct ForceProfile {
    cfg: ExternalForce,
}

impl ForceProfile {
    pub fn new(cfg: &ExternalForce) -> Self {
        ForceProfile { cfg: cfg.clone() }
    }

    pub fn is_none(&self) -> bool {
        self.cfg == ExternalForce::None
    }

    /// f(t), N.
    #[inline]
    pub fn at(&self, t: f64) -> [f64; 3] {
        match &self.cfg {
            ExternalForce::None => [0.0; 3],
            ExternalForce::Step {
                start_s,
                end_s,
                force,
            } => {
                if t >= *start_s && end_s.is_none_or(|e| t < e) {
                    *force
                } else {
                    [0.0; 3]
                }
            }
            ExternalForce::PulseTrain {
                start_s,
                period_s,
                width_s,
                force,
            } => {
                if t >= *start_s && (t - start_s).rem_euclid(*period_s) < *width_s {
                    *force
                } else {
                    [0.0; 3]
                }
            }
            ExternalForce::Samples { samples, .. } => interpolate(samples, t),
        }
    }
}

/// Linear interpolation, constant outside the samples' time range.
#[inline]
fn interpolate(samples: &[(f64, [f64; 3])], t: f64) -> [f64; 3] {
    let Some(first) = samples.first() else {
        return [0.0; 3];
    };
    if t <= first.0 {
        return first.1;
    }
    // First sample with time > t.
    let i = samples.partition_point(|(ts, _)| *ts <= t);
    if i >= samples.len() {
        return samples[samples.len() - 1].1;
    }
    let (t0, f0) = samples[i - 1];
    let (t1, f1) = samples[i];
    let a = (t - t0) / (t1 - t0);
    std::array::from_fn(|k| f0[k] + a * (f1[k] - f0[k]))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn step_pulse_and_samples() {
        let step = ForceProfile::new(&ExternalForce::Step {
            start_s: 1.0,
            end_s: Some(2.0),
            force: [3.0, 0.0, 0.0],
        });
        assert_eq!(step.at(0.99), [0.0; 3]);
        assert_eq!(step.at(1.0), [3.0, 0.0, 0.0]);
        assert_eq!(step.at(2.0), [0.0; 3]);
        let pulses = ForceProfile::new(&ExternalForce::PulseTrain {
            start_s: 0.5,
            period_s: 1.0,
            width_s: 0.25,
            force: [0.0, -2.0, 0.0],
        });
        assert_eq!(pulses.at(0.4), [0.0; 3]);
        assert_eq!(pulses.at(0.6), [0.0, -2.0, 0.0]);
        assert_eq!(pulses.at(0.8), [0.0; 3]);
        assert_eq!(pulses.at(1.6), [0.0, -2.0, 0.0]);
        let csv = ForceProfile::new(&ExternalForce::Samples {
            file: "f.csv".into(),
            samples: vec![
                (1.0, [0.0, 0.0, 0.0]),
                (2.0, [4.0, 2.0, 0.0]),
                (3.0, [0.0; 3]),
            ],
        });
        assert_eq!(csv.at(0.0), [0.0; 3]);
        assert_eq!(csv.at(1.5), [2.0, 1.0, 0.0]);
        assert_eq!(csv.at(2.0), [4.0, 2.0, 0.0]);
        assert_eq!(csv.at(2.75), [1.0, 0.5, 0.0]);
        assert_eq!(csv.at(9.0), [0.0; 3]);
        assert!(ForceProfile::new(&ExternalForce::None).is_none());
    }
}
