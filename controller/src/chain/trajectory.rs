//! Joint references for an n-joint chain: the seed's cosine per joint, or hold.

use hilo_model::rbd::MAX_DOF;
use shared::scenario::TrajectoryConfig;

use super::Jv;

/// `q_d(t)`, `q̇_d(t)`, `q̈_d(t)` (leading n entries).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChainSetpoint {
    pub q: Jv,
    pub qd: Jv,
    pub qdd: Jv,
}

/// `q_d,i = o_i + a_i cos(ω_i t + φ_i)` (all zero amplitudes: hold `o`).
#[derive(Clone, Copy, Debug)]
pub struct ChainTrajectory {
    n: usize,
    offset: Jv,
    amplitude: Jv,
    omega: Jv,
    phase: Jv,
}

impl ChainTrajectory {
    /// From the scenario's (sized) joint trajectory; `hold` (or anything else) holds
    /// `q0`.
    pub fn from_config(cfg: &TrajectoryConfig, q0: &[f64]) -> Self {
        let n = q0.len();
        let fill = |xs: &[f64]| {
            let mut v = [0.0; MAX_DOF];
            v[..n].copy_from_slice(&xs[..n]);
            v
        };
        match cfg {
            TrajectoryConfig::JointCosine {
                offset,
                amplitude,
                omega,
                phase,
            } => ChainTrajectory {
                n,
                offset: fill(offset.as_slice()),
                amplitude: fill(amplitude.as_slice()),
                omega: fill(omega.as_slice()),
                phase: fill(phase.as_slice()),
            },
            _ => ChainTrajectory {
                n,
                offset: fill(q0),
                amplitude: [0.0; MAX_DOF],
                omega: [0.0; MAX_DOF],
                phase: [0.0; MAX_DOF],
            },
        }
    }

    #[inline]
    pub fn at(&self, t: f64) -> ChainSetpoint {
        let mut s = ChainSetpoint {
            q: [0.0; MAX_DOF],
            qd: [0.0; MAX_DOF],
            qdd: [0.0; MAX_DOF],
        };
        for i in 0..self.n {
            let (a, w) = (self.amplitude[i], self.omega[i]);
            let (sn, cs) = (w * t + self.phase[i]).sin_cos();
            s.q[i] = self.offset[i] + a * cs;
            s.qd[i] = -a * w * sn;
            s.qdd[i] = -a * w * w * cs;
        }
        s
    }
}
