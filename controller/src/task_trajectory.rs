//! Desired end-effector trajectories with analytic derivatives: the seed's task-space
//! Type 1 and Type 2 (seed 001 2.1.1, eq. 1) as cosines, and a constant point
//! (X_eq of the impedance regulation, eq. 10).

use nalgebra::Vector2;
use shared::scenario::TrajectoryConfig;

/// `x_d(t)`, `ẋ_d(t)`, `ẍ_d(t)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TaskSetpoint {
    pub x: Vector2<f64>,
    pub xd: Vector2<f64>,
    pub xdd: Vector2<f64>,
}

#[derive(Clone, Debug, PartialEq)]
pub enum TaskTrajectory {
    /// `x_d,i = o_i + a_i cos(ω_i t + φ_i)`.
    Cosine {
        offset: Vector2<f64>,
        amplitude: Vector2<f64>,
        omega: Vector2<f64>,
        phase: Vector2<f64>,
    },
    Point {
        x: Vector2<f64>,
    },
}

impl TaskTrajectory {
    /// `None` for a joint-space configuration.
    pub fn from_config(cfg: &TrajectoryConfig) -> Option<Self> {
        match cfg {
            TrajectoryConfig::TaskCosine {
                offset,
                amplitude,
                omega,
                phase,
            } => Some(TaskTrajectory::Cosine {
                offset: Vector2::from(*offset),
                amplitude: Vector2::from(*amplitude),
                omega: Vector2::from(*omega),
                phase: Vector2::from(*phase),
            }),
            TrajectoryConfig::Point { x } => Some(TaskTrajectory::Point {
                x: Vector2::from(*x),
            }),
            TrajectoryConfig::JointCosine { .. } | TrajectoryConfig::Hold => None,
        }
    }

    #[inline]
    pub fn at(&self, t: f64) -> TaskSetpoint {
        match self {
            TaskTrajectory::Cosine {
                offset,
                amplitude,
                omega,
                phase,
            } => {
                let mut s = TaskSetpoint {
                    x: Vector2::zeros(),
                    xd: Vector2::zeros(),
                    xdd: Vector2::zeros(),
                };
                for i in 0..2 {
                    let (sn, cs) = (omega[i] * t + phase[i]).sin_cos();
                    s.x[i] = offset[i] + amplitude[i] * cs;
                    s.xd[i] = -amplitude[i] * omega[i] * sn;
                    s.xdd[i] = -amplitude[i] * omega[i] * omega[i] * cs;
                }
                s
            }
            TaskTrajectory::Point { x } => TaskSetpoint {
                x: *x,
                xd: Vector2::zeros(),
                xdd: Vector2::zeros(),
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seed_type1_and_type2_are_the_printed_curves() {
        let pi = std::f64::consts::PI;
        let t1 = TaskTrajectory::from_config(&TrajectoryConfig::task_type1()).unwrap();
        let t2 = TaskTrajectory::from_config(&TrajectoryConfig::task_type2()).unwrap();
        for k in 0..40 {
            let t = 0.173 * k as f64;
            let a = t1.at(t).x;
            assert!((a[0] - (1.0 + 0.3 * (pi * t).cos())).abs() < 1e-12);
            assert!((a[1] - (3.0 + 0.3 * (pi * t).sin())).abs() < 1e-12);
            let b = t2.at(t).x;
            assert!((b[0] - (1.0 + (0.2 * pi * t).cos())).abs() < 1e-12);
            assert!((b[1] - (3.1 + 0.2 * (pi * t).sin())).abs() < 1e-12);
        }
    }

    #[test]
    fn derivatives_match_central_differences() {
        let tr = TaskTrajectory::from_config(&TrajectoryConfig::task_type2()).unwrap();
        let h = 1e-5;
        for k in 0..50 {
            let t = 0.29 * k as f64;
            let (a, b, c) = (tr.at(t - h), tr.at(t), tr.at(t + h));
            assert!(((c.x - a.x) / (2.0 * h) - b.xd).amax() < 1e-8, "t={t}");
            assert!(((c.xd - a.xd) / (2.0 * h) - b.xdd).amax() < 1e-8, "t={t}");
        }
        let p = TaskTrajectory::from_config(&TrajectoryConfig::Point { x: [1.0, 2.0] }).unwrap();
        assert_eq!(p.at(3.0).x, Vector2::new(1.0, 2.0));
        assert_eq!(p.at(3.0).xd, Vector2::zeros());
    }
}
