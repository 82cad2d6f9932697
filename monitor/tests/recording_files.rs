//! A recording written by the recorder from known messages reads back with the same
//! values, exports to CSV with the same values, and plots to real PNG images.

use std::path::{Path, PathBuf};

use hilo_wire::messages::{
    put_str, role, stat, PlantInfoMsg, StateMsg, StatsMsg, TelemetryMsg, TorqueMsg,
};
use monitor::record::Recorder;
use monitor::recording::Recording;

const N: u64 = 1500;

fn tmp(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("hilo-mon-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A synthetic adaptive task-space run: circle-like path, estimates converging.
fn write_recording(path: &Path) {
    let mut r = Recorder::create(path).unwrap();
    let mut info = PlantInfoMsg::zeroed();
    put_str(&mut info.robot, "planar4");
    put_str(&mut info.scenario, "synthetic");
    info.run_id = 9;
    info.start_ns = 1_000;
    info.n_theta = 3;
    info.theta[..3].copy_from_slice(&[1.0, 2.0, 0.5]);
    info.task_dim = 2;
    info.rate_hz = 1000.0;
    info.dt = 1e-3;
    info.planned_cycles = N;
    r.plant_info(&info, 1_000).unwrap();
    for k in 0..N {
        let t = k as f64 * 1e-3;
        let t0 = 2_000_000 + k * 50_000;
        let mut s = StateMsg::zeroed();
        s.seq = k;
        s.run_id = 9;
        s.t_sim = t;
        s.t_pub_ns = t0;
        let q = [
            0.3 * t.sin(),
            0.2 * t.cos(),
            0.1 + t,
            -0.01 * k as f64 / 7.0,
        ];
        s.set_joints(&q, &[0.3 * t.cos(), -0.2 * t.sin(), 1.0, 1e-300], &[0.0; 4]);
        s.prev_round_trip_ns = if k == 0 { 0 } else { 20_000 + (k % 97) * 100 };
        r.state(&s).unwrap();
        let mut tq = TorqueMsg::zeroed();
        (tq.seq, tq.run_id, tq.controller_id) = (k, 9, 4);
        (tq.t_state_pub_ns, tq.t_recv_ns) = (t0, t0 + 5_000);
        tq.t_compute_start_ns = t0 + 5_100;
        tq.t_compute_end_ns = t0 + 5_100 + 800 + (k % 13) * 10;
        tq.set_tau(&[1.0 / 3.0, -2.5e-9, 1e10, 0.0]);
        r.torque(&tq).unwrap();
        let mut tel = TelemetryMsg::zeroed();
        tel.seq = k;
        tel.t_sim = t;
        tel.n_theta = 3;
        tel.task_dim = 2;
        let c = (-3.0 * t).exp();
        tel.theta_hat[..3].copy_from_slice(&[1.0 - 0.1 * c, 2.0 - 0.2 * c, 0.5 + 0.05 * c]);
        tel.theta_hat_dot_norm = 0.3 * c;
        tel.x = [
            1.0 + 0.3 * (3.0 * t).cos(),
            3.0 + 0.3 * (3.0 * t).sin(),
            0.0,
        ];
        tel.x_des = [
            1.0 + 0.31 * (3.0 * t).cos(),
            3.0 + 0.31 * (3.0 * t).sin(),
            0.0,
        ];
        tel.task_err = [0.01, -0.01, 0.0];
        // A reference model between the two, absent (NaN) for the first cycles.
        tel.x_m = if k < 3 {
            [f64::NAN; 3]
        } else {
            [
                1.0 + 0.305 * (3.0 * t).cos(),
                3.0 + 0.305 * (3.0 * t).sin(),
                0.0,
            ]
        };
        tel.set_joints(
            &[0.3 * t.sin() + 0.01, 0.2 * t.cos(), 0.1 + t, 0.0],
            &[0.0; 4],
        );
        tel.manipulability = 0.5 + 0.1 * t;
        tel.compute_ns = 800;
        r.telemetry(&tel, 0).unwrap();
        if k % 500 == 499 {
            let mut st = StatsMsg::zeroed(role::PLANT);
            st.t_ns = t0 + 9;
            st.cycles = k + 1;
            st.hist[stat::ROUND_TRIP].p99 = 29_000;
            st.hist[stat::ROUND_TRIP].count = k;
            r.stats(&st).unwrap();
        }
    }
    r.finish(&[]).unwrap();
}

#[test]
fn recording_reads_back_and_exports_exact_values() {
    let d = tmp("rec");
    let f = d.join("run.mcap");
    write_recording(&f);
    let rec = Recording::load(&f).unwrap();
    assert_eq!(rec.states.len() as u64, N);
    assert_eq!(rec.torques.len() as u64, N);
    assert_eq!(rec.telemetry.len() as u64, N);
    assert_eq!(rec.stats.len(), 3);
    assert!(rec.gaps.is_empty());
    assert_eq!(rec.scenario(), "synthetic");
    assert_eq!(rec.plant_info.as_ref().unwrap().theta, vec![1.0, 2.0, 0.5]);
    assert_eq!(rec.torques[7].tau, vec![1.0 / 3.0, -2.5e-9, 1e10, 0.0]);
    assert_eq!(rec.states[3].qd[3], 1e-300);
    assert_eq!(
        rec.metadata.get("messages.state").map(String::as_str),
        Some("1500")
    );
    assert_eq!(rec.metadata.get("gaps").map(String::as_str), Some("0"));

    let csv = d.join("csv");
    let files = monitor::export::export_csv(&f, &csv).unwrap();
    assert_eq!(files.len(), 5, "{files:?}"); // no gap channel without gaps
    let text = std::fs::read_to_string(csv.join("state.csv")).unwrap();
    let mut lines = text.lines();
    let cols: Vec<&str> = lines.next().unwrap().split(',').collect();
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len() as u64, N);
    let col = |name: &str| cols.iter().position(|c| *c == name).unwrap();
    for (row, s) in rows.iter().zip(&rec.states) {
        assert_eq!(row[col("seq")].parse::<u64>().unwrap(), s.seq);
        assert_eq!(row[col("log_time_ns")].parse::<u64>().unwrap(), s.t_pub_ns);
        for j in 0..4 {
            assert_eq!(row[col(&format!("q_{j}"))].parse::<f64>().unwrap(), s.q[j]);
            assert_eq!(
                row[col(&format!("qd_{j}"))].parse::<f64>().unwrap(),
                s.qd[j]
            );
        }
    }
    // Telemetry is stamped with its cycle's torque publication time.
    let tel = std::fs::read_to_string(csv.join("telemetry.csv")).unwrap();
    let second = tel.lines().nth(2).unwrap();
    assert!(
        second.starts_with(&format!("{},", rec.torques[1].t_compute_end_ns)),
        "{second}"
    );
    // X_m (telemetry v3): an absent one is an empty cell, a present one exact.
    let cols: Vec<&str> = tel.lines().next().unwrap().split(',').collect();
    let xm1 = cols
        .iter()
        .position(|c| *c == "x_m_1")
        .expect("x_m_1 column");
    let rows: Vec<Vec<&str>> = tel
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    assert_eq!(rows[0][xm1], "");
    assert!(rec.telemetry[0].x_m[1].is_nan());
    assert_eq!(
        rows[7][xm1].parse::<f64>().unwrap(),
        rec.telemetry[7].x_m[1]
    );
    assert_eq!(
        rec.telemetry[7].x_m[1],
        3.0 + 0.305 * (3.0 * rec.telemetry[7].t_sim).sin()
    );
    // Fig. 2.9's drawing: with an X_m, the reference model, the end effector and the
    // target per axis; the same recording without one draws desired and actual only.
    let labels = |r: &monitor::recording::Recording| -> Vec<String> {
        monitor::plot::task_convergence(r, "t")
            .curves
            .iter()
            .map(|c| c.label.clone())
            .collect()
    };
    let with = labels(&rec);
    assert!(
        with.contains(&"y reference model X_m".to_string()),
        "{with:?}"
    );
    assert!(with.contains(&"x target X_eq".to_string()), "{with:?}");
    let mut no_model = rec.clone();
    no_model
        .telemetry
        .iter_mut()
        .for_each(|t| t.x_m = vec![f64::NAN; 3]);
    let without = labels(&no_model);
    assert!(without.iter().all(|l| !l.contains("X_m")), "{without:?}");
    assert_eq!(without.len(), 4, "{without:?}");
    let _ = std::fs::remove_dir_all(&d);
}

fn decode(path: &Path) -> (u32, u32, Vec<u8>, png::ColorType) {
    let dec = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = dec.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf, info.color_type)
}

#[test]
fn plot_writes_the_expected_real_images() {
    let d = tmp("plot");
    let f = d.join("run.mcap");
    write_recording(&f);
    let out = d.join("png");
    let files = monitor::plot::plot_recording(&f, &out, Some(&f)).unwrap();
    let mut names: Vec<String> = files
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(
        names,
        [
            "arm.gif",
            "arm_filmstrip.png",
            "joint_tracking.png",
            "joint_velocities.png",
            "latency.png",
            "manipulability.png",
            "task_convergence.png",
            "task_path.png",
            "theta_hat.png",
            "theta_hat_dot.png",
        ]
    );
    if let Some(keep) = std::env::var_os("HILO_KEEP_PLOTS") {
        for p in &files {
            std::fs::copy(p, Path::new(&keep).join(p.file_name().unwrap())).unwrap();
        }
    }
    // The animation is checked by tests/monitor_arm.rs; here its first bytes.
    let gif = std::fs::read(out.join("arm.gif")).unwrap();
    assert_eq!(&gif[..6], b"GIF89a");
    for p in files
        .iter()
        .filter(|p| p.extension().is_some_and(|e| e == "png"))
    {
        let (w, h, px, ct) = decode(p);
        assert_eq!(
            (w, h),
            (monitor::plot::WIDTH, monitor::plot::HEIGHT),
            "{}",
            p.display()
        );
        assert_eq!(ct, png::ColorType::Rgb, "{}", p.display());
        let non_white = px.chunks(3).filter(|c| c != &[255, 255, 255]).count();
        let frac = non_white as f64 / (w * h) as f64;
        // Axes, text and curves: clearly more than a frame, far less than a fill.
        assert!(
            frac > 0.01 && frac < 0.6,
            "{}: {frac:.4} non-white",
            p.display()
        );
        let colored = px
            .chunks(3)
            .filter(|c| {
                let (mx, mn) = (*c.iter().max().unwrap(), *c.iter().min().unwrap());
                mx - mn > 60
            })
            .count();
        assert!(
            colored > 500,
            "{}: no coloured curve ({colored} px)",
            p.display()
        );
    }
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn seed_figures_skip_missing_scenarios_and_draw_present_ones() {
    let d = tmp("seed");
    let runs = d.join("runs");
    std::fs::create_dir_all(&runs).unwrap();
    write_recording(&runs.join("fl-pd.mcap"));
    let out = d.join("figs");
    let (written, skipped) = monitor::seed_figures::draw_all(&runs, &out).unwrap();
    assert_eq!(
        written,
        [
            "fig-2.10-joint-tracking-flpd.png",
            "fig-2.11-joint-velocities-flpd.png"
        ]
    );
    assert_eq!(skipped.len(), 9, "{skipped:?}");
    for w in &written {
        let (wd, ht, _, _) = decode(&out.join(w));
        assert_eq!((wd, ht), (monitor::plot::WIDTH, monitor::plot::HEIGHT));
    }
    let _ = std::fs::remove_dir_all(&d);
}
