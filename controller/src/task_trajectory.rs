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

/// The reference: a shape, optionally entered by a quintic blend from where the end
/// effector starts: `x_d = x_shape(t) + (x₀ − x_shape(0)) β(t/T)`, β = 1 − (10τ³ −
/// 15τ⁴ + 6τ⁵) for τ < 1 (β, β̇, β̈ continuous; β̇ = β̈ = 0 at both ends), so a start
/// far from the curve is a smooth approach instead of a step in the error.
#[derive(Clone, Debug, PartialEq)]
pub struct TaskTrajectory {
    shape: TaskShape,
    approach: Option<(Vector2<f64>, f64)>,
}

#[derive(Clone, Debug, PartialEq)]
pub enum TaskShape {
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
    /// `None` for a joint-space configuration. `x0`: the initial end-effector position
    /// (where an approach starts).
    pub fn from_config(cfg: &TrajectoryConfig, x0: [f64; 2]) -> Option<Self> {
        let (shape, approach_s) = match cfg {
            TrajectoryConfig::TaskCosine {
                offset,
                amplitude,
                omega,
                phase,
                approach_s,
            } => (
                TaskShape::Cosine {
                    offset: Vector2::from(offset.two()),
                    amplitude: Vector2::from(amplitude.two()),
                    omega: Vector2::from(omega.two()),
                    phase: Vector2::from(phase.two()),
                },
                *approach_s,
            ),
            TrajectoryConfig::Point { x } => (
                TaskShape::Point {
                    x: Vector2::from(x.two()),
                },
                0.0,
            ),
            TrajectoryConfig::JointCosine { .. } | TrajectoryConfig::Hold => return None,
        };
        let approach =
            (approach_s > 0.0).then(|| (Vector2::from(x0) - shape.at(0.0).x, approach_s));
        Some(TaskTrajectory { shape, approach })
    }

    #[inline]
    pub fn at(&self, t: f64) -> TaskSetpoint {
        let mut s = self.shape.at(t);
        if let Some((dx, big_t)) = self.approach {
            if t < big_t {
                let u = (t / big_t).max(0.0);
                let (u2, u3) = (u * u, u * u * u);
                let b = 1.0 - (10.0 * u3 - 15.0 * u3 * u + 6.0 * u3 * u2);
                let bd = -(30.0 * u2 - 60.0 * u3 + 30.0 * u2 * u2) / big_t;
                let bdd = -(60.0 * u - 180.0 * u2 + 120.0 * u3) / (big_t * big_t);
                s.x += dx * b;
                s.xd += dx * bd;
                s.xdd += dx * bdd;
            }
        }
        s
    }
}

impl TaskShape {
    #[inline]
    pub fn at(&self, t: f64) -> TaskSetpoint {
        match self {
            TaskShape::Cosine {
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
            TaskShape::Point { x } => TaskSetpoint {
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
        let t1 = TaskTrajectory::from_config(&TrajectoryConfig::task_type1(), [0.0; 2]).unwrap();
        let t2 = TaskTrajectory::from_config(&TrajectoryConfig::task_type2(), [0.0; 2]).unwrap();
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
        let mut cfg = TrajectoryConfig::task_type2();
        if let TrajectoryConfig::TaskCosine { approach_s, .. } = &mut cfg {
            *approach_s = 2.0;
        }
        let tr = TaskTrajectory::from_config(&cfg, [2.4, 2.7]).unwrap();
        assert!((tr.at(0.0).x - Vector2::new(2.4, 2.7)).amax() < 1e-12);
        let plain = TaskTrajectory::from_config(&TrajectoryConfig::task_type2(), [0.0; 2]).unwrap();
        assert_eq!(tr.at(2.5), plain.at(2.5));
        let h = 1e-5;
        for k in 0..50 {
            let t = 0.013 + 0.29 * k as f64;
            let (a, b, c) = (tr.at(t - h), tr.at(t), tr.at(t + h));
            assert!(((c.x - a.x) / (2.0 * h) - b.xd).amax() < 1e-8, "t={t}");
            assert!(((c.xd - a.xd) / (2.0 * h) - b.xdd).amax() < 1e-8, "t={t}");
        }
        let p = TaskTrajectory::from_config(
            &TrajectoryConfig::Point {
                x: [1.0, 2.0].into(),
            },
            [0.0; 2],
        )
        .unwrap();
        assert_eq!(p.at(3.0).x, Vector2::new(1.0, 2.0));
        assert_eq!(p.at(3.0).xd, Vector2::zeros());
    }
}
