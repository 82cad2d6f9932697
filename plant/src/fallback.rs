//! The plant as safety authority (docs/design.md §6): a torque that is late, missing,
//! NaN/Inf or beyond the limit never reaches the integrator. Instead the plant holds
//! the last good torque for a bounded number of cycles, then applies the safe torque.
//!
//! The safe torque is held over a whole period like any other (zero-order hold), so its
//! damping −d·q̇_k is sampled feedback: on a joint of inertia m the velocity changes by
//! the factor (1 − d·T/m) per period, which diverges once d·T/m > 2. The Quanser wrist
//! (m ≈ 7e-5 kg·m², T = 1 ms) with the default d = 2 N·m·s/rad has d·T/m ≈ 29: the
//! "safe" torque blew it up within a few cycles of the first long stall. So the damping
//! of each joint is capped at ½·M_ii(q)/T (factor ≥ ½: monotone decay, no overshoot).

use hilo_model::model::{RobotModel, Vec4};
use shared::scenario::{FallbackConfig, SafeTorque};

/// Why a cycle had no usable controller torque.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fault {
    /// No torque for this seq by the deadline.
    Missing,
    /// NaN or ±Inf in the torque.
    NonFinite,
    /// |τ_i| beyond the per-joint limit.
    OverLimit,
}

/// Check a controller torque against the policy.
#[inline]
pub fn validate(tau: &[f64; 4], limit: &[f64; 4]) -> Result<Vec4, Fault> {
    let mut out = Vec4::zeros();
    for i in 0..4 {
        if !tau[i].is_finite() {
            return Err(Fault::NonFinite);
        }
        if tau[i].abs() > limit[i] {
            return Err(Fault::OverLimit);
        }
        out[i] = tau[i];
    }
    Ok(out)
}

/// Largest fraction of a joint's velocity the held safe damping removes per period.
const SAFE_DAMPING_PER_PERIOD: f64 = 0.5;

/// The fallback state machine. Allocation-free; one `apply` per cycle.
#[derive(Clone, Debug)]
pub struct Fallback {
    cfg: FallbackConfig,
    /// The period over which the plant holds each torque, s.
    period_s: f64,
    last_good: Vec4,
    have_good: bool,
    /// Consecutive cycles without a good torque (0 = normal operation).
    bad_streak: u64,
}

/// What the plant applies this cycle and how it got there.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Applied {
    pub tau: Vec4,
    /// Not the controller's torque for this cycle.
    pub fallback: bool,
    /// The safe torque (hold time exhausted).
    pub safe_mode: bool,
}

impl Fallback {
    /// `period_s`: how long the plant holds each torque (the control period).
    pub fn new(cfg: FallbackConfig, period_s: f64) -> Self {
        Fallback {
            cfg,
            period_s,
            last_good: Vec4::zeros(),
            have_good: false,
            bad_streak: 0,
        }
    }

    /// The per-joint |τ| limits (the seed robots' four).
    pub fn limits(&self) -> [f64; 4] {
        self.cfg.torque_limit.four()
    }

    pub fn in_fallback(&self) -> bool {
        self.bad_streak > 0
    }

    /// The torque to integrate this cycle, given the controller's torque (already
    /// validated) or the fault that replaced it.
    pub fn apply<R: RobotModel<TD, NP>, const TD: usize, const NP: usize>(
        &mut self,
        input: Result<Vec4, Fault>,
        model: &R,
        q: &Vec4,
        qd: &Vec4,
    ) -> Applied {
        match input {
            Ok(tau) => {
                self.last_good = tau;
                self.have_good = true;
                self.bad_streak = 0;
                Applied {
                    tau,
                    fallback: false,
                    safe_mode: false,
                }
            }
            Err(_) => {
                self.bad_streak += 1;
                if self.have_good && self.bad_streak <= self.cfg.hold_cycles {
                    Applied {
                        tau: self.last_good,
                        fallback: true,
                        safe_mode: false,
                    }
                } else {
                    Applied {
                        tau: self.safe_torque(model, q, qd),
                        fallback: true,
                        safe_mode: true,
                    }
                }
            }
        }
    }

    /// Gravity compensation plus joint damping, or zero — whichever is configured. The
    /// damping is the configured one, capped per joint so that held over a period it
    /// cannot overshoot (module docs).
    pub fn safe_torque<R: RobotModel<TD, NP>, const TD: usize, const NP: usize>(
        &self,
        model: &R,
        q: &Vec4,
        qd: &Vec4,
    ) -> Vec4 {
        match self.cfg.safe {
            SafeTorque::Zero => Vec4::zeros(),
            SafeTorque::GravityDamping => {
                let d = self.damping(model, q);
                model.gravity(q) - d.component_mul(qd)
            }
        }
    }
}

impl Fallback {
    /// The damping the safe torque applies at `q`: per joint the configured value or
    /// ½·M_ii(q)/T, whichever is smaller.
    pub fn damping<R: RobotModel<TD, NP>, const TD: usize, const NP: usize>(
        &self,
        model: &R,
        q: &Vec4,
    ) -> Vec4 {
        let m = model.mass_matrix(q);
        Vec4::from_fn(|i, _| {
            let cap = SAFE_DAMPING_PER_PERIOD * m[(i, i)] / self.period_s;
            self.cfg.damping.as_slice()[i].min(cap)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrator::rk4_substeps;
    use hilo_model::model::{Planar4, Quanser4};
    use hilo_model::params::{Planar4Params, Quanser4Params};

    fn cfg(damping: f64) -> FallbackConfig {
        FallbackConfig {
            hold_cycles: 5,
            safe: SafeTorque::GravityDamping,
            damping: [damping; 4].into(),
            torque_limit: shared::scenario::Joints::from([100.0; 4]),
        }
    }

    /// Hold the safe torque period after period, as the plant does; return the
    /// largest |q̇| seen after the first second and whether all stayed finite.
    fn coast<R: RobotModel<TD, NP>, const TD: usize, const NP: usize>(
        model: &R,
        fb: &mut Fallback,
        period: f64,
    ) -> (f64, f64) {
        let mut q = Vec4::new(0.3, 0.4, -0.5, 0.2);
        let mut qd = Vec4::new(1.0, -1.0, 1.0, 2.0);
        let start = qd.amax();
        let mut late_max: f64 = 0.0;
        let steps = (2.0 / period) as usize;
        for k in 0..steps {
            let a = fb.apply(Err(Fault::Missing), model, &q, &qd);
            assert!(a.fallback && a.safe_mode);
            let (qn, qdn) = rk4_substeps(model, &q, &qd, &a.tau, period, 1);
            q = qn;
            qd = qdn;
            if !qd.iter().all(|v| v.is_finite()) {
                return (start, f64::INFINITY);
            }
            if k * 2 >= steps {
                late_max = late_max.max(qd.amax());
            }
        }
        (start, late_max)
    }

    #[test]
    fn the_safe_torque_stops_the_quanser_wrist_instead_of_blowing_it_up() {
        let model = Quanser4::new(Quanser4Params::preset("qarm").unwrap());
        let period = 1e-3;
        // What the plant does: the cap keeps the held damping stable.
        let (start, late) = coast(&model, &mut Fallback::new(cfg(2.0), period), period);
        assert!(late < 1e-3 * start, "|q̇| after 1 s: {late} (from {start})");
        // The same damping without the cap (a period so short the cap never binds,
        // held over the real one) diverges: the test can tell the two apart.
        let (_, uncapped) = coast(&model, &mut Fallback::new(cfg(2.0), 1e-9), period);
        assert!(
            uncapped.is_nan() || uncapped >= 1.0,
            "uncapped |q̇| after 1 s: {uncapped}"
        );
    }

    #[test]
    fn the_cap_leaves_a_damping_that_is_stable_alone() {
        // The planar arm's joints are heavy enough for d = 2 at 1 kHz: unchanged.
        let model = Planar4::new(Planar4Params::default());
        let fb = Fallback::new(cfg(2.0), 1e-3);
        let q = Vec4::new(0.1, 0.5, -0.3, 0.2);
        let m = model.mass_matrix(&q);
        assert_eq!(fb.damping(&model, &q), Vec4::repeat(2.0), "M diagonal {m}");
        // …while the same damping on the Quanser wrist is capped, to ½·M_44/T.
        let qm = Quanser4::new(Quanser4Params::preset("qarm").unwrap());
        let d = fb.damping(&qm, &q);
        let m44 = qm.mass_matrix(&q)[(3, 3)];
        assert!((d[3] - 0.5 * m44 / 1e-3).abs() < 1e-15 && d[3] < 0.1, "{d}");
        let (start, late) = coast(&model, &mut Fallback::new(cfg(2.0), 1e-3), 1e-3);
        assert!(late < 0.5 * start, "{late} from {start}");
        // A valid torque always passes through untouched and ends the fallback.
        let mut fb = Fallback::new(cfg(2.0), 1e-3);
        let tau = Vec4::new(1.0, 2.0, 3.0, 4.0);
        let a = fb.apply(Ok(tau), &model, &q, &Vec4::zeros());
        assert_eq!((a.tau, a.fallback, a.safe_mode), (tau, false, false));
        // Then a miss holds it for hold_cycles, then the safe torque.
        for k in 1..=6 {
            let a = fb.apply(Err(Fault::Missing), &model, &q, &Vec4::zeros());
            assert!(a.fallback);
            assert_eq!(a.safe_mode, k > 5, "cycle {k}");
            if k <= 5 {
                assert_eq!(a.tau, tau);
            }
        }
    }
}
