//! The seed's Figures 2.1–2.11 (seed 001, chapter 2), drawn from recordings of the
//! seed scenarios: `monitor seed-figures --runs DIR --out docs/figures`, where DIR holds
//! `<scenario>.mcap` files (scripts/seed-figures.sh runs the scenarios and calls this).
//! A figure whose recording is missing is skipped and said so.

use std::collections::BTreeMap;
use std::path::Path;

use shared::error::{HiloError, Result};

use crate::plot::{self, Figure};
use crate::recording::Recording;

#[derive(Clone, Copy, Debug)]
pub enum Kind {
    TaskPath,
    ThetaHat,
    ThetaHatDot,
    /// With the sub-task (this scenario) against the same run without it.
    Manipulability {
        without: &'static str,
    },
    JointTracking,
    TaskConvergence,
    JointVelocities,
}

#[derive(Clone, Copy, Debug)]
pub struct SeedFigure {
    pub number: &'static str,
    pub file: &'static str,
    pub scenario: &'static str,
    pub kind: Kind,
    pub title: &'static str,
}

/// Scenario of the run without the sub-task for Figure 2.5.
pub const NO_SUBTASK: &str = "manipulability-nosubtask";

pub const FIGURES: [SeedFigure; 11] = [
    SeedFigure {
        number: "2.1",
        file: "fig-2.1-task-tracking-type1.png",
        scenario: "adaptive-task-type1",
        kind: Kind::TaskPath,
        title: "Fig. 2.1: task-space tracking, trajectory type 1 (adaptive control)",
    },
    SeedFigure {
        number: "2.2",
        file: "fig-2.2-estimates-type1.png",
        scenario: "adaptive-task-type1",
        kind: Kind::ThetaHat,
        title: "Fig. 2.2: estimated coefficients, type 1",
    },
    SeedFigure {
        number: "2.3",
        file: "fig-2.3-task-tracking-type2.png",
        scenario: "adaptive-task-type2",
        kind: Kind::TaskPath,
        title: "Fig. 2.3: task-space tracking, trajectory type 2 (adaptive control)",
    },
    SeedFigure {
        number: "2.4",
        file: "fig-2.4-estimates-type2.png",
        scenario: "adaptive-task-type2",
        kind: Kind::ThetaHat,
        title: "Fig. 2.4: estimated coefficients, type 2",
    },
    SeedFigure {
        number: "2.5",
        file: "fig-2.5-manipulability.png",
        scenario: "manipulability",
        kind: Kind::Manipulability {
            without: NO_SUBTASK,
        },
        title: "Fig. 2.5: manipulability index, sub-task: singularity avoidance",
    },
    SeedFigure {
        number: "2.6",
        file: "fig-2.6-joint-tracking-adaptive.png",
        scenario: "adaptive-joint",
        kind: Kind::JointTracking,
        title: "Fig. 2.6: joint tracking, adaptive joint space (solid desired, dashed actual)",
    },
    SeedFigure {
        number: "2.7",
        file: "fig-2.7-estimate-rates.png",
        scenario: "adaptive-joint",
        kind: Kind::ThetaHatDot,
        title: "Fig. 2.7: time derivative of each estimate dΘ̂ᵢ/dt (dashed: ‖dΘ̂/dt‖)",
    },
    SeedFigure {
        number: "2.8",
        file: "fig-2.8-estimates-joint.png",
        scenario: "adaptive-joint",
        kind: Kind::ThetaHat,
        title: "Fig. 2.8: estimated coefficients, adaptive joint space",
    },
    SeedFigure {
        number: "2.9",
        file: "fig-2.9-impedance.png",
        scenario: "impedance",
        kind: Kind::TaskConvergence,
        title:
            "Fig. 2.9: impedance, the reference model X_m, the end effector X and the target X_eq",
    },
    SeedFigure {
        number: "2.10",
        file: "fig-2.10-joint-tracking-flpd.png",
        scenario: "fl-pd",
        kind: Kind::JointTracking,
        title: "Fig. 2.10: joint tracking, feedback linearization + PD",
    },
    SeedFigure {
        number: "2.11",
        file: "fig-2.11-joint-velocities-flpd.png",
        scenario: "fl-pd",
        kind: Kind::JointVelocities,
        title: "Fig. 2.11: joint velocities, feedback linearization + PD",
    },
];

/// Draw every seed figure whose recording is in `runs`; returns (written, skipped).
pub fn draw_all(runs: &Path, out: &Path) -> Result<(Vec<String>, Vec<String>)> {
    std::fs::create_dir_all(out).map_err(|e| HiloError::file(out, "cannot create folder", e))?;
    let mut cache: BTreeMap<&str, Option<Recording>> = BTreeMap::new();
    let mut load = |name: &'static str| -> Result<Option<Recording>> {
        if let Some(r) = cache.get(name) {
            return Ok(r.clone());
        }
        let p = runs.join(format!("{name}.mcap"));
        let r = if p.exists() {
            Some(Recording::load(&p)?)
        } else {
            None
        };
        cache.insert(name, r.clone());
        Ok(r)
    };
    let (mut written, mut skipped) = (Vec::new(), Vec::new());
    for f in FIGURES {
        let Some(r) = load(f.scenario)? else {
            skipped.push(format!(
                "Figure {}: no recording of scenario `{}`",
                f.number, f.scenario
            ));
            continue;
        };
        let fig: Figure = match f.kind {
            Kind::TaskPath => plot::task_path(&r, f.title),
            Kind::ThetaHat => plot::theta_hat(&r, f.title),
            Kind::ThetaHatDot => plot::theta_hat_dot(&r, f.title),
            Kind::Manipulability { without } => {
                let w = load(without)?;
                if w.is_none() {
                    skipped.push(format!(
                        "Figure {}: no recording `{without}`: drawn without the Ψ = 0 comparison",
                        f.number
                    ));
                }
                plot::manipulability(&r, w.as_ref(), f.title)
            }
            Kind::JointTracking => plot::joint_tracking(&r, f.title),
            Kind::TaskConvergence => plot::task_convergence(&r, f.title),
            Kind::JointVelocities => plot::joint_velocities(&r, f.title),
        };
        plot::draw(&out.join(f.file), &fig)?;
        written.push(f.file.to_string());
    }
    Ok((written, skipped))
}

pub fn run(runs: &Path, out: &Path) -> Result<()> {
    let (written, skipped) = draw_all(runs, out)?;
    for w in &written {
        shared::say!("monitor: wrote {}", out.join(w).display());
    }
    for s in &skipped {
        shared::say!("monitor: skipped {s}");
    }
    if written.is_empty() {
        return Err(HiloError::Usage(format!(
            "{}: no recordings of the seed scenarios (<scenario>.mcap)",
            runs.display()
        )));
    }
    Ok(())
}
