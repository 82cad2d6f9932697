//! Desired joint trajectories with analytic derivatives (seed 001, eqs. 7 and 12).

use hilo_model::model::Vec4;
use shared::scenario::TrajectoryConfig;

/// `q_d(t)`, `q̇_d(t)`, `q̈_d(t)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointSetpoint {
    pub q: Vec4,
    pub qd: Vec4,
    pub qdd: Vec4,
}

#[derive(Clone, Debug)]
pub enum JointTrajectory {
    /// `q_d,i = o_i + a_i cos(ω_i t + φ_i)`.
    Cosine {
        offset: Vec4,
        amplitude: Vec4,
        omega: Vec4,
        phase: Vec4,
    },
    Hold {
        q: Vec4,
    },
}

impl JointTrajectory {
    pub fn from_config(cfg: &TrajectoryConfig, q0: [f64; 4]) -> Self {
        match cfg {
            TrajectoryConfig::JointCosine {
                offset,
                amplitude,
                omega,
                phase,
            } => JointTrajectory::Cosine {
                offset: Vec4::from(offset.four()),
                amplitude: Vec4::from(amplitude.four()),
                omega: Vec4::from(omega.four()),
                phase: Vec4::from(phase.four()),
            },
            // Task-space references belong to task-space laws (the scenario checks
            // the pairing); a joint-space view of one is "stay where you are".
            TrajectoryConfig::Hold
            | TrajectoryConfig::TaskCosine { .. }
            | TrajectoryConfig::Point { .. } => JointTrajectory::Hold { q: Vec4::from(q0) },
        }
    }

    #[inline]
    pub fn at(&self, t: f64) -> JointSetpoint {
        match self {
            JointTrajectory::Cosine {
                offset,
                amplitude,
                omega,
                phase,
            } => {
                let mut s = JointSetpoint {
                    q: Vec4::zeros(),
                    qd: Vec4::zeros(),
                    qdd: Vec4::zeros(),
                };
                for i in 0..4 {
                    let (sn, cs) = (omega[i] * t + phase[i]).sin_cos();
                    s.q[i] = offset[i] + amplitude[i] * cs;
                    s.qd[i] = -amplitude[i] * omega[i] * sn;
                    s.qdd[i] = -amplitude[i] * omega[i] * omega[i] * cs;
                }
                s
            }
            JointTrajectory::Hold { q } => JointSetpoint {
                q: *q,
                qd: Vec4::zeros(),
                qdd: Vec4::zeros(),
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cosine_derivatives_match_central_differences() {
        let tr = JointTrajectory::Cosine {
            offset: Vec4::new(0.55, 0.85, 0.75, 1.0),
            amplitude: Vec4::new(0.1, 0.1, 0.1, 0.01),
            omega: Vec4::new(0.157, 0.314, 0.471, 1.571),
            phase: Vec4::new(0.0, 0.3, -0.2, 1.0),
        };
        let h = 1e-5;
        for k in 0..50 {
            let t = 0.37 * k as f64;
            let (a, b, c) = (tr.at(t - h), tr.at(t), tr.at(t + h));
            let qd_fd = (c.q - a.q) / (2.0 * h);
            let qdd_fd = (c.qd - a.qd) / (2.0 * h);
            assert!((qd_fd - b.qd).amax() < 1e-8, "t={t}");
            assert!((qdd_fd - b.qdd).amax() < 1e-8, "t={t}");
        }
    }

    #[test]
    fn hold_is_constant() {
        let tr = JointTrajectory::from_config(&TrajectoryConfig::Hold, [0.1, 0.2, 0.3, 0.4]);
        let s = tr.at(12.0);
        assert_eq!(s.q, Vec4::new(0.1, 0.2, 0.3, 0.4));
        assert_eq!(s.qd, Vec4::zeros());
    }
}
