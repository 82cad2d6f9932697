//! Fixed-step classical RK4 for `M(q) q̈ + C(q, q̇) q̇ + G(q) = τ` (docs/design.md §5: the
//! plant holds τ_k constant over `[t_k, t_{k+1})` and integrates, sub-steps allowed).
//!
//! Allocation-free: four forward-dynamics evaluations on the stack per step.
//!
//! Forward dynamics can only fail if M(q) is not positive definite, which validated
//! parameters rule out (every body has positive mass and inertia), or if the state is
//! already non-finite. Rather than panic inside the real-time loop, such a step returns
//! the input state unchanged; the caller sees a frozen robot and the non-finite state
//! guards elsewhere (NaN checks on τ) keep garbage from entering in the first place.

use hilo_model::model::{RobotModel, Vec4};

/// One RK4 step of length `dt` with τ held constant. Returns `(q, q̇)` at `t + dt`, or
/// the input state unchanged if M was not positive definite at any stage (see module doc).
#[inline]
pub fn rk4_step<R: RobotModel<TD, NP>, const TD: usize, const NP: usize>(
    model: &R,
    q: &Vec4,
    qd: &Vec4,
    tau: &Vec4,
    dt: f64,
) -> (Vec4, Vec4) {
    try_rk4_step(model, q, qd, tau, dt).unwrap_or((*q, *qd))
}

/// As [`rk4_step`], but `None` if forward dynamics failed at any stage.
#[inline]
pub fn try_rk4_step<R: RobotModel<TD, NP>, const TD: usize, const NP: usize>(
    model: &R,
    q: &Vec4,
    qd: &Vec4,
    tau: &Vec4,
    dt: f64,
) -> Option<(Vec4, Vec4)> {
    let h2 = 0.5 * dt;
    // State x = (q, q̇), ẋ = (q̇, q̈(q, q̇, τ)).
    let k1v = *qd;
    let k1a = model.forward_dynamics(q, qd, tau)?;
    let q2 = q + k1v * h2;
    let v2 = qd + k1a * h2;
    let k2a = model.forward_dynamics(&q2, &v2, tau)?;
    let q3 = q + v2 * h2;
    let v3 = qd + k2a * h2;
    let k3a = model.forward_dynamics(&q3, &v3, tau)?;
    let q4 = q + v3 * dt;
    let v4 = qd + k3a * dt;
    let k4a = model.forward_dynamics(&q4, &v4, tau)?;
    let s = dt / 6.0;
    let q_next = q + (k1v + 2.0 * v2 + 2.0 * v3 + v4) * s;
    let qd_next = qd + (k1a + 2.0 * k2a + 2.0 * k3a + k4a) * s;
    Some((q_next, qd_next))
}

/// `n` equal RK4 sub-steps covering `dt` (τ constant throughout). `n = 0` is treated
/// as 1. A failing sub-step leaves the state where the last good sub-step put it.
#[inline]
pub fn rk4_substeps<R: RobotModel<TD, NP>, const TD: usize, const NP: usize>(
    model: &R,
    q: &Vec4,
    qd: &Vec4,
    tau: &Vec4,
    dt: f64,
    n: usize,
) -> (Vec4, Vec4) {
    let n = n.max(1);
    let h = dt / n as f64;
    let (mut q, mut qd) = (*q, *qd);
    for _ in 0..n {
        match try_rk4_step(model, &q, &qd, tau, h) {
            Some((qn, qdn)) => {
                q = qn;
                qd = qdn;
            }
            None => break,
        }
    }
    (q, qd)
}

#[cfg(test)]
mod tests {
    use super::*;
    use hilo_model::model::{Planar4, Quanser4};
    use hilo_model::params::{Planar4Params, Quanser4Params};

    /// Relative energy drift over `t_end` seconds of free motion (τ = 0).
    fn energy_drift<R: RobotModel<TD, NP>, const TD: usize, const NP: usize>(
        model: &R,
        q0: Vec4,
        qd0: Vec4,
        dt: f64,
        t_end: f64,
    ) -> f64 {
        let e0 = model.total_energy(&q0, &qd0);
        // Normalise by the energy scale of the motion, not by E0 alone (E0 depends on
        // the arbitrary zero of V).
        let scale = model.kinetic_energy(&q0, &qd0) + model.potential_energy(&q0).abs();
        let (mut q, mut qd) = (q0, qd0);
        let tau = Vec4::zeros();
        let steps = (t_end / dt).round() as usize;
        let mut worst = 0.0f64;
        for _ in 0..steps {
            (q, qd) = rk4_step(model, &q, &qd, &tau, dt);
            worst = worst.max((model.total_energy(&q, &qd) - e0).abs());
        }
        assert!(q.iter().all(|x| x.is_finite()));
        worst / scale.max(e0.abs())
    }

    #[test]
    fn free_motion_conserves_energy_planar4() {
        // Seed 001 Table 2.1: its parameters and its initial joint positions, released
        // from rest; the arm falls through several rad/s.
        let m = Planar4::new(Planar4Params::default());
        let pi = std::f64::consts::PI;
        let q0 = Vec4::new(pi / 8.0, pi / 10.0, pi / 11.0, pi / 8.0);
        let drift = energy_drift(&m, q0, Vec4::zeros(), 1e-4, 10.0);
        eprintln!("planar4 energy drift over 10 s: {drift:e}");
        assert!(drift <= 1e-9, "drift {drift:e}");
    }

    #[test]
    fn energy_error_shrinks_at_fourth_order() {
        // Halving dt must cut the energy error by ≈ 2⁴ = 16 (it is truncation, not
        // round-off or a modelling inconsistency).
        let m = Planar4::new(Planar4Params::default());
        let (q0, qd0) = (
            Vec4::new(0.4, 0.3, 0.3, 0.4),
            Vec4::new(0.5, -0.3, 0.2, 0.1),
        );
        let coarse = energy_drift(&m, q0, qd0, 4e-4, 2.0);
        let fine = energy_drift(&m, q0, qd0, 2e-4, 2.0);
        let ratio = coarse / fine;
        eprintln!("energy error ratio for dt halved: {ratio}");
        assert!((10.0..24.0).contains(&ratio), "ratio {ratio}");
    }

    #[test]
    fn free_motion_conserves_energy_quanser4() {
        let m = Quanser4::new(Quanser4Params::default());
        let q0 = Vec4::new(0.1, 0.4, -0.6, 0.2);
        let drift = energy_drift(&m, q0, Vec4::new(0.8, -0.5, 0.3, 1.0), 1e-4, 10.0);
        eprintln!("quanser4 energy drift over 10 s: {drift:e}");
        assert!(drift <= 1e-9, "drift {drift:e}");
    }

    fn gravity_hold<R: RobotModel<TD, NP>, const TD: usize, const NP: usize>(model: &R, q0: Vec4) {
        let (mut q, mut qd) = (q0, Vec4::zeros());
        for _ in 0..10_000 {
            let tau = model.gravity(&q);
            (q, qd) = rk4_substeps(model, &q, &qd, &tau, 1e-3, 2);
        }
        assert!(
            (q - q0).amax() < 1e-12 && qd.amax() < 1e-12,
            "{}: moved to {q:?}",
            model.name()
        );
    }

    #[test]
    fn gravity_compensation_holds_the_robot_still() {
        gravity_hold(
            &Planar4::new(Planar4Params::default()),
            Vec4::new(0.3, 0.7, -0.4, 1.1),
        );
        gravity_hold(
            &Quanser4::new(Quanser4Params::default()),
            Vec4::new(0.3, 0.7, -0.4, 1.1),
        );
    }

    #[test]
    fn substeps_converge_to_the_single_step() {
        let m = Planar4::new(Planar4Params::default());
        let (q0, qd0, tau) = (
            Vec4::new(0.1, 0.2, 0.3, 0.4),
            Vec4::new(1.0, -1.0, 0.5, 0.0),
            Vec4::new(1.0, 0.5, 0.2, 0.1),
        );
        let one = rk4_step(&m, &q0, &qd0, &tau, 1e-3);
        let four = rk4_substeps(&m, &q0, &qd0, &tau, 1e-3, 4);
        assert!((one.0 - four.0).amax() < 1e-11 && (one.1 - four.1).amax() < 1e-8);
        assert_eq!(rk4_substeps(&m, &q0, &qd0, &tau, 1e-3, 1), one);
    }

    #[test]
    fn non_finite_state_is_returned_unchanged() {
        let m = Quanser4::new(Quanser4Params::default());
        let q = Vec4::new(f64::NAN, 0.0, 0.0, 0.0);
        let qd = Vec4::zeros();
        // M depends on θ2, θ3 only, so NaN in θ2 breaks the factorisation.
        let q_bad = Vec4::new(0.0, f64::NAN, 0.0, 0.0);
        assert!(try_rk4_step(&m, &q_bad, &qd, &Vec4::zeros(), 1e-3).is_none());
        let (q1, qd1) = rk4_step(&m, &q_bad, &qd, &Vec4::zeros(), 1e-3);
        assert!(q1[1].is_nan() && qd1 == qd);
        // θ1 does not enter the dynamics: the step proceeds (q1 stays NaN).
        let _ = rk4_step(&m, &q, &qd, &Vec4::zeros(), 1e-3);
    }
}
