//! The n-joint impedance law (controller/src/chain/impedance.rs) on the 7-joint Panda,
//! offline, no processes, checked against what the closed loop must do rather than
//! against its own formulas: zero error is gravity alone, a constant tip force settles
//! the tip at X_eq + f/k (the target impedance's compliance) while the tip follows the
//! reference model, a self-motion of the redundant arm dies out (and would not without
//! K), and `start` restarts the reference model. The plant is RK4 on rbd ABA at 1 kHz
//! with the force applied as Jᵀf.

use controller::chain::{ChainImpedanceForm, ChainInput, ChainLaw, ImpedanceN};
use controller::law::ControlError;
use hilo_model::rbd::spatial::Vec3;
use hilo_model::rbd::{self, Data, Hessian, Model};
use hilo_model::urdf;
use shared::scenario::ReferenceModel;

fn panda() -> Model {
    let path = format!("{}/../models/panda.urdf", env!("CARGO_MANIFEST_DIR"));
    urdf::load_file(&path, Some("panda_hand_tcp")).unwrap_or_else(|e| panic!("{e}"))
}

/// About the Panda's "ready" pose, off the symmetric posture.
const Q0: [f64; 7] = [0.3, -0.585, 0.3, -2.156, 0.3, 1.771, 1.085];
/// Critically damped, ω = 10 rad/s: a 10 N push deflects the tip by 0.1 m.
const RM: ReferenceModel = ReferenceModel {
    mass: 1.0,
    damping: 20.0,
    stiffness: 100.0,
};
/// K on s: small at the wrist, whose inertia is ≈ 10⁻² kg m² (K T / M_ii < 2 keeps the
/// sampled damping stable).
const KS: [f64; 7] = [10.0, 10.0, 10.0, 10.0, 2.0, 2.0, 1.0];
const DT: f64 = 1e-3;

fn tip(model: &Model, q: &[f64]) -> Vec3 {
    let mut data = Data::new(model);
    rbd::forward_kinematics(model, &mut data, q);
    data.o_m_tip.p
}

fn law(model: &Model, x_eq: Vec3, ks: &[f64], form: ChainImpedanceForm) -> ImpedanceN {
    ImpedanceN::new(model.clone(), ks, 10.0, &RM, x_eq.into()).with_form(form)
}

/// What a closed-loop run shows.
struct Run {
    q: Vec<f64>,
    qd: Vec<f64>,
    /// max ‖X − X_m‖ over the run.
    max_model_err: f64,
}

/// `seconds` of the loop from (q0, q̇0) with the constant tip force `f` (measured
/// exactly by the law).
fn closed_loop(mut law: ImpedanceN, q0: &[f64], qd0: &[f64], f: [f64; 3], seconds: f64) -> Run {
    let model = law.model().clone();
    let n = model.nv();
    let mut data = Data::new(&model);
    let (mut q, mut qd) = (q0.to_vec(), qd0.to_vec());
    law.start(&ChainInput::new(0.0, &q, &qd, f));
    let mut max_model_err: f64 = 0.0;
    let accel = |data: &mut Data, q: &[f64], v: &[f64], tau: &[f64]| -> Vec<f64> {
        rbd::tip_jacobian(&model, data, q);
        let total: Vec<f64> = (0..n)
            .map(|i| tau[i] + (0..3).map(|r| data.j[(r, i)] * f[r]).sum::<f64>())
            .collect();
        rbd::aba(&model, data, q, v, &total).to_vec()
    };
    let add = |a: &[f64], b: &[f64], s: f64| -> Vec<f64> {
        a.iter().zip(b).map(|(x, y)| x + s * y).collect()
    };
    for k in 0..(seconds / DT).round() as usize {
        let x = ChainInput::new(k as f64 * DT, &q, &qd, f);
        let tau = law.update(&x, DT).unwrap().tau[..n].to_vec();
        let x_m = Vec3::from(law.reference_model_position().unwrap());
        max_model_err = max_model_err.max((tip(&model, &q) - x_m).norm());
        let a1 = accel(&mut data, &q, &qd, &tau);
        let (q2, v2) = (add(&q, &qd, DT / 2.0), add(&qd, &a1, DT / 2.0));
        let a2 = accel(&mut data, &q2, &v2, &tau);
        let (q3, v3) = (add(&q, &v2, DT / 2.0), add(&qd, &a2, DT / 2.0));
        let a3 = accel(&mut data, &q3, &v3, &tau);
        let (q4, v4) = (add(&q, &v3, DT), add(&qd, &a3, DT));
        let a4 = accel(&mut data, &q4, &v4, &tau);
        for i in 0..n {
            q[i] += DT / 6.0 * (qd[i] + 2.0 * v2[i] + 2.0 * v3[i] + v4[i]);
            qd[i] += DT / 6.0 * (a1[i] + 2.0 * a2[i] + 2.0 * a3[i] + a4[i]);
        }
    }
    Run {
        q,
        qd,
        max_model_err,
    }
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

#[test]
fn zero_error_is_gravity_alone() {
    let model = panda();
    let x_eq = tip(&model, &Q0);
    let mut law = law(&model, x_eq, &KS, ChainImpedanceForm::Standard);
    let still = [0.0; 7];
    let g = rbd::generalized_gravity(&model, &mut Data::new(&model), &Q0).to_vec();
    law.start(&ChainInput::new(0.0, &Q0, &still, [0.0; 3]));
    for k in 0..3 {
        let cmd = law
            .update(&ChainInput::new(k as f64 * DT, &Q0, &still, [0.0; 3]), DT)
            .unwrap();
        // A task-space law: its target, no joint reference (the telemetry's x_des, "–").
        assert_eq!(cmd.x_des, Some(<[f64; 3]>::from(x_eq)), "k={k}");
        assert_eq!(cmd.q_des, None, "k={k}");
        let tau = &cmd.tau[..7];
        let worst = tau
            .iter()
            .zip(&g)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(worst < 1e-9, "k={k}: τ − G = {worst:e}");
    }
    // The same state off X_eq is not gravity alone (the check can fail).
    let mut off = self::law(
        &model,
        x_eq + Vec3::new(0.05, 0.0, 0.0),
        &KS,
        ChainImpedanceForm::Standard,
    );
    off.start(&ChainInput::new(0.0, &Q0, &still, [0.0; 3]));
    let tau = off
        .update(&ChainInput::new(0.0, &Q0, &still, [0.0; 3]), DT)
        .unwrap()
        .tau;
    let dev = tau[..7]
        .iter()
        .zip(&g)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(dev > 1e-3, "{dev:e}");
}

#[test]
fn a_constant_tip_force_deflects_the_tip_by_f_over_k() {
    let model = panda();
    let x_eq = tip(&model, &Q0);
    let f = [5.0, -3.0, 4.0];
    let run = closed_loop(
        law(&model, x_eq, &KS, ChainImpedanceForm::Standard),
        &Q0,
        &[0.0; 7],
        f,
        3.0,
    );
    let want = x_eq + Vec3::from(f) / RM.stiffness;
    let got = tip(&model, &run.q);
    // The deflection is 7.1 cm; after 3 s (30 time constants of the critically damped
    // model) what is left is the sampled loop's, far below 10 µm.
    assert!((got - want).norm() < 1e-5, "tip {got:?}, want {want:?}");
    assert!(
        norm(&run.qd) < 1e-4,
        "still moving: ‖q̇‖ = {:e}",
        norm(&run.qd)
    );
    // On its way the tip follows the reference model (s ≡ 0 up to sampling), which the
    // law without M q̈_r + C q̇_r does not.
    let degraded = closed_loop(
        law(&model, x_eq, &KS, ChainImpedanceForm::NoInertia),
        &Q0,
        &[0.0; 7],
        f,
        3.0,
    );
    assert!(
        run.max_model_err < 1e-3,
        "‖X − X_m‖ {:e}",
        run.max_model_err
    );
    // The law's sampled loop trails X_m by ≈ 1.2e-4 m, the degraded one by ≈ 1.8e-2 m.
    assert!(
        degraded.max_model_err > 1e-3,
        "degraded {:e} passes the law's bound",
        degraded.max_model_err
    );
}

/// A joint velocity of the Panda that moves the tip not at all at Q0: N v.
fn self_motion(model: &Model) -> Vec<f64> {
    let mut hs = Hessian::new(model);
    rbd::position_jacobian(model, &mut Data::new(model), &Q0, &[0.0; 7], &mut hs);
    assert!(rbd::pseudo_inverse(&mut hs, 1e-12));
    let v = [0.3, -0.2, 0.4, 0.1, -0.3, 0.2, 0.1];
    let jv: Vec3 = (0..7).map(|i| hs.jp[i] * v[i]).sum();
    (0..7).map(|i| v[i] - hs.jpinv[i].dot(&jv)).collect()
}

#[test]
fn a_self_motion_of_the_redundant_arm_dies_out() {
    let model = panda();
    let x_eq = tip(&model, &Q0);
    let qd0 = self_motion(&model);
    assert!(norm(&qd0) > 0.1);
    let damped = closed_loop(
        law(&model, x_eq, &KS, ChainImpedanceForm::Standard),
        &Q0,
        &qd0,
        [0.0; 3],
        3.0,
    );
    let left = norm(&damped.qd) / norm(&qd0);
    assert!(left < 1e-3, "‖q̇‖ kept {left:e} of its start");
    assert!((tip(&model, &damped.q) - x_eq).norm() < 1e-4);
    // Without K nothing dissipates the self-motion (M ṡ + C s = 0 keeps ½ sᵀM s).
    let undamped = closed_loop(
        law(&model, x_eq, &[0.0; 7], ChainImpedanceForm::Standard),
        &Q0,
        &qd0,
        [0.0; 3],
        3.0,
    );
    let kept = norm(&undamped.qd) / norm(&qd0);
    assert!(kept > 0.2, "without K ‖q̇‖ kept {kept:e}");
}

#[test]
fn start_restarts_the_reference_model_at_the_arm() {
    let model = panda();
    let x_eq = tip(&model, &Q0);
    let mut law = law(&model, x_eq, &KS, ChainImpedanceForm::Standard);
    let still = [0.0; 7];
    let push = [10.0, 0.0, 0.0];
    law.start(&ChainInput::new(0.0, &Q0, &still, push));
    assert_eq!(law.reference_model_position(), None);
    for k in 0..200 {
        law.update(&ChainInput::new(k as f64 * DT, &Q0, &still, push), DT)
            .unwrap();
    }
    let moved = Vec3::from(law.reference_model_position().unwrap()) - x_eq;
    assert!(moved.x > 0.01, "the force moved X_m: {moved:?}");
    let mut q1 = Q0;
    q1[1] += 0.1;
    let x1 = ChainInput::new(0.0, &q1, &still, [0.0; 3]);
    law.start(&x1);
    assert_eq!(law.reference_model_position(), None);
    law.update(&x1, DT).unwrap();
    let x_m = Vec3::from(law.reference_model_position().unwrap());
    assert!((x_m - tip(&model, &q1)).norm() < 1e-12, "{x_m:?}");
}

#[test]
fn a_state_of_the_wrong_size_is_an_error_not_a_panic() {
    let model = panda();
    let mut law = law(&model, tip(&model, &Q0), &KS, ChainImpedanceForm::Standard);
    let x = ChainInput::new(0.0, &Q0[..6], &[0.0; 6], [0.0; 3]);
    law.start(&x);
    assert_eq!(law.update(&x, DT).err(), Some(ControlError::WrongLength));
}
