//! Tip references in space for an n-joint chain: the 3-D form of
//! `crate::task_trajectory` (a cosine per coordinate x, y, z, or a constant point),
//! entered by the same quintic blend from where the tip starts.

// Index loops over x, y, z mirror the subscripts of the formulas.
#![allow(clippy::needless_range_loop)]

use shared::scenario::TrajectoryConfig;

use crate::adaptive_task_n::TaskPoint;

type V3 = [f64; 3];

/// `x_d,i = o_i + a_i cos(ω_i t + φ_i)` (a point: a = 0), plus the approach
/// `(x₀ − x_shape(0)) β(t/T)`, β = 1 − (10τ³ − 15τ⁴ + 6τ⁵) for τ < 1 (β̇ = β̈ = 0 at
/// both ends, so the error starts without a step and the curve is joined smoothly).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChainTaskTrajectory {
    offset: V3,
    amplitude: V3,
    omega: V3,
    phase: V3,
    /// `x₀ − x_shape(0)` and T; T = 0: no approach.
    approach: (V3, f64),
}

impl ChainTaskTrajectory {
    /// From the scenario's (validated, 3-D) task trajectory; `x0` is the tip at q(0).
    /// `None` for a joint-space configuration.
    pub fn from_config(cfg: &TrajectoryConfig, x0: V3) -> Option<Self> {
        let mut tr = match cfg {
            TrajectoryConfig::TaskCosine {
                offset,
                amplitude,
                omega,
                phase,
                approach_s,
            } => ChainTaskTrajectory {
                offset: offset.three(),
                amplitude: amplitude.three(),
                omega: omega.three(),
                phase: phase.three(),
                approach: ([0.0; 3], *approach_s),
            },
            TrajectoryConfig::Point { x } => ChainTaskTrajectory {
                offset: x.three(),
                amplitude: [0.0; 3],
                omega: [0.0; 3],
                phase: [0.0; 3],
                approach: ([0.0; 3], 0.0),
            },
            TrajectoryConfig::JointCosine { .. } | TrajectoryConfig::Hold => return None,
        };
        if tr.approach.1 > 0.0 {
            let start = tr.shape(0.0).x;
            tr.approach.0 = std::array::from_fn(|i| x0[i] - start[i]);
        }
        Some(tr)
    }

    /// The curve without the approach.
    #[inline]
    fn shape(&self, t: f64) -> TaskPoint {
        let mut p = TaskPoint::default();
        for i in 0..3 {
            let (a, w) = (self.amplitude[i], self.omega[i]);
            let (sn, cs) = (w * t + self.phase[i]).sin_cos();
            p.x[i] = self.offset[i] + a * cs;
            p.xd[i] = -a * w * sn;
            p.xdd[i] = -a * w * w * cs;
        }
        p
    }

    /// `x_d(t)`, `ẋ_d(t)`, `ẍ_d(t)`.
    #[inline]
    pub fn at(&self, t: f64) -> TaskPoint {
        let mut p = self.shape(t);
        let (dx, big_t) = self.approach;
        if t < big_t {
            let u = (t / big_t).max(0.0);
            let (u2, u3) = (u * u, u * u * u);
            let b = 1.0 - (10.0 * u3 - 15.0 * u3 * u + 6.0 * u3 * u2);
            let bd = -(30.0 * u2 - 60.0 * u3 + 30.0 * u2 * u2) / big_t;
            let bdd = -(60.0 * u - 180.0 * u2 + 120.0 * u3) / (big_t * big_t);
            for i in 0..3 {
                p.x[i] += dx[i] * b;
                p.xd[i] += dx[i] * bd;
                p.xdd[i] += dx[i] * bdd;
            }
        }
        p
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn curve(approach_s: f64) -> TrajectoryConfig {
        TrajectoryConfig::TaskCosine {
            offset: [0.4, 0.1, 0.5].into(),
            amplitude: [0.1, 0.08, 0.05].into(),
            omega: [1.2, 1.2, 2.4].into(),
            phase: [0.0, -std::f64::consts::FRAC_PI_2, 0.3].into(),
            approach_s,
        }
    }

    /// Starts at x₀, is the plain curve after T, and ẋ_d, ẍ_d are the derivatives of
    /// x_d (central differences) throughout, across the end of the approach too.
    #[test]
    fn approach_starts_at_the_tip_and_derivatives_match() {
        let x0 = [0.3, -0.2, 0.6];
        let tr = ChainTaskTrajectory::from_config(&curve(1.5), x0).unwrap();
        let plain = ChainTaskTrajectory::from_config(&curve(0.0), x0).unwrap();
        for (a, b) in tr.at(0.0).x.iter().zip(&x0) {
            assert!((a - b).abs() < 1e-12, "x_d(0) {a} vs x0 {b}");
        }
        assert_ne!(plain.at(0.0).x, x0);
        assert_eq!(tr.at(2.0), plain.at(2.0));
        let h = 1e-5;
        for k in 0..40 {
            let t = 0.011 + 0.077 * k as f64;
            let (a, b, c) = (tr.at(t - h), tr.at(t), tr.at(t + h));
            for i in 0..3 {
                assert!(
                    ((c.x[i] - a.x[i]) / (2.0 * h) - b.xd[i]).abs() < 1e-7,
                    "t={t}"
                );
                assert!(
                    ((c.xd[i] - a.xd[i]) / (2.0 * h) - b.xdd[i]).abs() < 1e-6,
                    "t={t}"
                );
            }
        }
        let p = TrajectoryConfig::Point {
            x: [0.5, 0.0, 0.4].into(),
        };
        let p = ChainTaskTrajectory::from_config(&p, x0).unwrap();
        assert_eq!(p.at(3.0).x, [0.5, 0.0, 0.4]);
        assert_eq!(p.at(3.0).xd, [0.0; 3]);
        assert!(ChainTaskTrajectory::from_config(&TrajectoryConfig::Hold, x0).is_none());
    }
}
