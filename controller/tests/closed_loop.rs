//! Each scenario's law closing the loop on its model in process (no IPC): the same
//! thresholds as the three-process tests, reached without the transport.

mod common;
use common::*;
use controller::build::BuildOptions;

fn show(name: &str, s: &Sim) {
    eprintln!("{name}: {s:?}");
}

#[test]
fn adaptive_joint_tracks_and_its_estimate_settles() {
    let s = simulate(
        &scenario("adaptive-joint"),
        BuildOptions::default(),
        no_force,
    );
    show("adaptive-joint", &s);
    assert!(s.rms_joint <= 1e-3, "{s:?}");
    assert!(s.rate_last_s <= 0.1 * s.rate_first_s, "{s:?}");
    assert_eq!(s.errors, 0);
}

#[test]
fn adaptive_task_type1_and_type2_track_and_estimates_settle() {
    for name in ["adaptive-task-type1", "adaptive-task-type2"] {
        let s = simulate(&scenario(name), BuildOptions::default(), no_force);
        show(name, &s);
        assert!(s.rms_task <= 1e-3, "{name}: {s:?}");
        assert!(s.rate_last_s <= 0.1 * s.rate_first_s, "{name}: {s:?}");
        assert!(s.theta_norm_max < 100.0, "{name}: {s:?}");
        assert_eq!(s.errors, 0);
    }
}

#[test]
fn manipulability_subtask_raises_mean_manipulability() {
    let sc = scenario("manipulability");
    let with = simulate(&sc, BuildOptions { subtask: true }, no_force);
    let without = simulate(&sc, BuildOptions { subtask: false }, no_force);
    eprintln!(
        "manipulability: with {} without {}",
        with.w_mean, without.w_mean
    );
    assert!(
        with.w_mean >= 1.2 * without.w_mean,
        "{with:?} vs {without:?}"
    );
    // The scenario's own [expect] bound on the task error (its gains since the ×3 rule:
    // the law ≈ 5e-4 m, without adaptation ≈ 8e-3 m).
    assert!(
        with.rms_task <= 2e-3 && without.rms_task <= 2e-3,
        "{with:?} vs {without:?}"
    );
}

fn push_x(t: f64) -> [f64; 3] {
    if t >= 1.0 {
        [10.0, 0.0, 0.0]
    } else {
        [0.0; 3]
    }
}

#[test]
fn impedance_regulates_and_complies_like_the_reference_model() {
    let sc = scenario("impedance");
    let free = simulate(&sc, BuildOptions::default(), no_force);
    show("impedance free", &free);
    assert!(free.final_task <= 1e-3, "{free:?}");
    let pushed = simulate(&sc, BuildOptions::default(), push_x);
    show("impedance pushed", &pushed);
    // f/k = 10 N / 100 N/m = 0.1 m along +x.
    let dx = pushed.final_x[0] - 1.8;
    let dy = pushed.final_x[1] - 2.6;
    assert!((dx - 0.1).abs() <= 0.05 * 0.1, "{pushed:?}");
    assert!(dy.abs() <= 0.005, "{pushed:?}");
}

#[test]
fn quanser_fl_pd_and_adaptive_track_inside_the_joint_limits() {
    for name in ["quanser-fl-pd", "quanser-adaptive"] {
        let s = simulate(&scenario(name), BuildOptions::default(), no_force);
        show(name, &s);
        assert!(s.rms_joint <= 1e-3, "{name}: {s:?}");
        assert_eq!(s.errors, 0);
    }
}

#[test]
fn joint_trajectories_of_the_quanser_scenarios_stay_inside_the_limits() {
    use hilo_model::params::QARM_JOINT_LIMITS;
    for name in ["quanser-fl-pd", "quanser-adaptive"] {
        let sc = scenario(name);
        let tr = controller::trajectory::JointTrajectory::from_config(&sc.trajectory, sc.q0.four());
        for k in 0..2000 {
            let q = tr.at(k as f64 * 0.01).q;
            for i in 0..4 {
                let [lo, hi] = QARM_JOINT_LIMITS[i];
                assert!(q[i] > lo && q[i] < hi, "{name}: joint {i} at {}", q[i]);
            }
        }
    }
}
