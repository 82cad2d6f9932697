//! Compares the closed-form robot models against an independent Pinocchio reference.
//!
//! `tests/data/reference.json` is produced by `scripts/gen_reference.py`, which builds
//! both robots as rigid-body chains in Pinocchio from the conventions in docs/design.md §3 and
//! the physical chain tables in docs/models.md "Errata" (not from any printed closed form).
//! This test needs neither Python nor Pinocchio: it only reads the committed JSON.
//! See docs/reference-data.md.
//!
//! Tolerance: for every quantity (τ, M, C q̇, G, x, J, forward-dynamics q̈) and every entry
//! i, both
//!   |rust_i − ref_i| / max(1, |ref_i|)   ≤ 1e-10   (per-entry), and
//!   |rust_i − ref_i| / ‖ref‖_∞           ≤ 1e-10   (relative to the quantity's norm),
//! must hold, so a quantity of small magnitude (the Quanser arm's M is ~1e-2) is held to a
//! relative bound, and one of large magnitude to an absolute bound of 1e-10 on its small
//! entries.

use std::collections::BTreeMap;

use hilo_model::model::{Planar4, Quanser4, RobotModel, Vec4};
use hilo_model::params::{Planar4Params, Quanser4Params, RobotKind, RobotParams};
use nalgebra::{SMatrix, SVector};
use serde_json::Value;

const REFERENCE: &str = include_str!("data/reference.json");
const TOL: f64 = 1e-10;

fn floats(v: &Value, what: &str) -> Vec<f64> {
    v.as_array()
        .unwrap_or_else(|| panic!("{what}: not an array"))
        .iter()
        .map(|x| x.as_f64().unwrap_or_else(|| panic!("{what}: not a number")))
        .collect()
}

fn vec4(v: &Value, what: &str) -> Vec4 {
    let f = floats(v, what);
    assert_eq!(f.len(), 4, "{what}: expected 4 entries");
    Vec4::from_column_slice(&f)
}

/// Worst errors seen, keyed by (robot, quantity).
#[derive(Default)]
struct Worst {
    by_key: BTreeMap<(String, &'static str), (f64, f64)>,
    failures: Vec<String>,
}

impl Worst {
    /// `got` and `want` are the same quantity flattened row-major.
    fn compare(
        &mut self,
        robot: &str,
        set: &str,
        state: usize,
        what: &'static str,
        got: &[f64],
        want: &[f64],
    ) {
        assert_eq!(
            got.len(),
            want.len(),
            "{robot}/{set}/{state}/{what}: length"
        );
        let norm = want.iter().fold(0.0_f64, |a, w| a.max(w.abs()));
        let (mut per_entry, mut per_norm) = (0.0_f64, 0.0_f64);
        for (g, w) in got.iter().zip(want) {
            let d = (g - w).abs();
            per_entry = per_entry.max(d / w.abs().max(1.0));
            per_norm = per_norm.max(if norm > 0.0 { d / norm } else { d });
            if !d.is_finite() {
                per_entry = f64::INFINITY;
                per_norm = f64::INFINITY;
            }
        }
        let e = self
            .by_key
            .entry((robot.to_string(), what))
            .or_insert((0.0, 0.0));
        e.0 = e.0.max(per_entry);
        e.1 = e.1.max(per_norm);
        if per_entry > TOL || per_norm > TOL {
            self.failures.push(format!(
                "{robot} set {set} state {state} {what}: per-entry rel err {per_entry:.3e}, \
                 norm rel err {per_norm:.3e}\n    rust      {got:?}\n    pinocchio {want:?}"
            ));
        }
    }
}

fn row_major<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> Vec<f64> {
    let mut out = Vec::with_capacity(R * C);
    for i in 0..R {
        for j in 0..C {
            out.push(m[(i, j)]);
        }
    }
    out
}

fn check_states<const TD: usize, const NP: usize, R: RobotModel<TD, NP>>(
    model: &R,
    robot: &str,
    set: &str,
    states: &[Value],
    worst: &mut Worst,
) {
    for (k, s) in states.iter().enumerate() {
        let q = vec4(&s["q"], "q");
        let qd = vec4(&s["qd"], "qd");
        let qdd = vec4(&s["qdd"], "qdd");
        let tau_test = vec4(&s["tau_test"], "tau_test");

        let tau = model.inverse_dynamics(&q, &qd, &qdd);
        worst.compare(
            robot,
            set,
            k,
            "tau",
            tau.as_slice(),
            &floats(&s["tau"], "tau"),
        );

        let m = model.mass_matrix(&q);
        worst.compare(robot, set, k, "M", &row_major(&m), &floats(&s["M"], "M"));

        let cqd = model.coriolis(&q, &qd) * qd;
        worst.compare(
            robot,
            set,
            k,
            "cqd",
            cqd.as_slice(),
            &floats(&s["cqd"], "cqd"),
        );

        let g = model.gravity(&q);
        worst.compare(robot, set, k, "g", g.as_slice(), &floats(&s["g"], "g"));

        let x: SVector<f64, TD> = model.forward_kinematics(&q);
        worst.compare(
            robot,
            set,
            k,
            "x_ee",
            x.as_slice(),
            &floats(&s["x_ee"], "x_ee"),
        );

        let j = model.jacobian(&q);
        worst.compare(robot, set, k, "J", &row_major(&j), &floats(&s["J"], "J"));

        match model.forward_dynamics(&q, &qd, &tau_test) {
            Some(qdd_fd) => worst.compare(
                robot,
                set,
                k,
                "qdd_fd",
                qdd_fd.as_slice(),
                &floats(&s["qdd_fd"], "qdd_fd"),
            ),
            None => worst.failures.push(format!(
                "{robot} set {set} state {k} qdd_fd: forward_dynamics returned None"
            )),
        }
    }
}

#[test]
fn models_match_pinocchio_reference() {
    let doc: Value = serde_json::from_str(REFERENCE).expect("reference.json parses");
    let sets = doc["sets"].as_array().expect("sets");
    let mut worst = Worst::default();
    let (mut n_states, mut n_planar, mut n_quanser, mut n_presets) = (0, 0, 0, 0);

    for set in sets {
        let robot = set["robot"].as_str().expect("robot");
        let name = set["name"].as_str().expect("name");
        let states = set["states"].as_array().expect("states");
        assert!(!states.is_empty(), "set {name} has no states");
        n_states += states.len();
        match robot {
            "planar4" => {
                let p: Planar4Params = serde_json::from_value(set["params"].clone())
                    .unwrap_or_else(|e| panic!("set {name}: planar params: {e}"));
                if let Some(preset) = set["preset"].as_str() {
                    match RobotParams::load(RobotKind::Planar4, preset) {
                        Ok(RobotParams::Planar4(rp)) => {
                            let fields = [
                                ("l", rp.l, p.l),
                                ("lc (default l/2)", rp.lc, p.lc),
                                ("m", rp.m, p.m),
                                ("I", rp.inertia, p.inertia),
                            ];
                            for (field, rust, seed) in fields {
                                // Exact: the presets must be the seed's table values.
                                if rust != seed {
                                    worst.failures.push(format!(
                                        "preset {preset}: {field} is {rust:?} in Rust, {seed:?} in the seed table"
                                    ));
                                }
                            }
                        }
                        Ok(_) => worst.failures.push(format!(
                            "preset {preset}: RobotParams::load(Planar4) gave another robot"
                        )),
                        Err(e) => worst
                            .failures
                            .push(format!("preset {preset}: RobotParams::load failed: {e}")),
                    }
                    n_presets += 1;
                }
                n_planar += 1;
                check_states(&Planar4::new(p), robot, name, states, &mut worst);
            }
            "quanser4" => {
                let p: Quanser4Params = serde_json::from_value(set["params"].clone())
                    .unwrap_or_else(|e| panic!("set {name}: quanser params: {e}"));
                n_quanser += 1;
                check_states(&Quanser4::new(p), robot, name, states, &mut worst);
            }
            other => panic!("set {name}: unknown robot {other}"),
        }
    }

    assert!(
        n_planar >= 5,
        "expected the 4 planar presets and custom-lc, got {n_planar} planar sets"
    );
    assert!(n_quanser >= 1, "expected a quanser4 set");
    assert_eq!(n_presets, 4, "expected presets table-2.1 … table-2.4");

    eprintln!(
        "reference_pinocchio: {} sets ({n_planar} planar4, {n_quanser} quanser4), {n_states} states, \
         {n_presets} presets checked against RobotParams::load; pinocchio {}",
        sets.len(),
        doc["pinocchio_version"].as_str().unwrap_or("?")
    );
    eprintln!("  worst relative error (per-entry vs max(1,|ref|) / vs ‖ref‖∞), tolerance {TOL:e}:");
    for ((robot, what), (pe, pn)) in &worst.by_key {
        eprintln!("    {robot:9} {what:7} {pe:.2e} / {pn:.2e}");
    }
    if !worst.failures.is_empty() {
        const SHOWN: usize = 25;
        panic!(
            "{} comparisons fail (tolerance {TOL:e}); the first {}:\n{}",
            worst.failures.len(),
            SHOWN.min(worst.failures.len()),
            worst.failures[..SHOWN.min(worst.failures.len())].join("\n")
        );
    }
}
