//! `monitor plot FILE.mcap --out DIR`: PNG figures of one recording (plotters, bitmap
//! backend; text in DejaVu Sans, bundled by the `dejavu` crate, so no system font is
//! needed).
//!
//! Always written: `task_path.png` (end-effector path vs desired), `task_convergence.png`
//! (x, y(, z) over time vs desired; for a law with a reference model — impedance —
//! its trajectory X_m, the measured X and the target X_eq it publishes as x_des),
//! `joint_tracking.png` (solid desired, dashed actual), `joint_velocities.png`,
//! `manipulability.png` (with `--compare`: with and without the sub-task),
//! `latency.png` (round-trip and compute percentile distributions). With parameter
//! estimates (adaptive controllers): `theta_hat.png` (Θ̂ over time, dashed truth) and
//! `theta_hat_dot.png` (each dΘ̂ᵢ/dt, dashed ‖dΘ̂/dt‖). With a known robot, the arm drawn (`crate::arm`):
//! `arm_filmstrip.png` (poses over the run) and `arm.gif` (the arm moving).

use std::path::{Path, PathBuf};
use std::sync::Once;

use plotters::coord::Shift;
use plotters::prelude::*;

use shared::error::{BoxError, HiloError, Result};
use shared::histogram::LatencyHistogram;

use crate::recording::Recording;
use crate::wire::TelemetryRec;

/// Figure size, px.
pub const WIDTH: u32 = 1024;
pub const HEIGHT: u32 = 640;
/// At most this many points per drawn line (longer series are decimated).
const MAX_POINTS: usize = 4000;

pub const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

static FONT: Once = Once::new();

/// Register the bundled font for plotters' text (once per process).
pub fn register_font() {
    FONT.call_once(|| {
        for style in [FontStyle::Normal, FontStyle::Bold] {
            let _ = plotters::style::register_font("sans-serif", style, dejavu::sans::regular());
        }
    });
}

/// One line of a figure.
#[derive(Clone, Debug)]
pub struct Curve {
    /// Empty: not in the legend.
    pub label: String,
    pub color: RGBColor,
    pub dashed: bool,
    pub points: Vec<(f64, f64)>,
}

impl Curve {
    pub fn new(label: impl Into<String>, color: RGBColor, points: Vec<(f64, f64)>) -> Curve {
        Curve {
            label: label.into(),
            color,
            dashed: false,
            points: decimate(points),
        }
    }
    pub fn dashed(mut self) -> Curve {
        self.dashed = true;
        self
    }
}

/// A linear-axes figure.
#[derive(Clone, Debug, Default)]
pub struct Figure {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub curves: Vec<Curve>,
    /// Same scale on both axes (paths in the plane).
    pub equal_aspect: bool,
}

fn decimate(p: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    let p: Vec<_> = p
        .into_iter()
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .collect();
    if p.len() <= MAX_POINTS {
        return p;
    }
    let stride = p.len().div_ceil(MAX_POINTS);
    let last = *p.last().expect("non-empty");
    let mut out: Vec<_> = p.into_iter().step_by(stride).collect();
    if out.last() != Some(&last) {
        out.push(last);
    }
    out
}

fn perr(path: &Path, e: impl Into<BoxError>) -> HiloError {
    HiloError::format(path, "cannot draw", e)
}

fn padded(lo: f64, hi: f64) -> (f64, f64) {
    if !(lo.is_finite() && hi.is_finite()) {
        return (0.0, 1.0);
    }
    let span = hi - lo;
    let pad = if span > 0.0 {
        span * 0.05
    } else {
        lo.abs().max(1e-3) * 0.05
    };
    (lo - pad, hi + pad)
}

fn bounds(curves: &[Curve]) -> ((f64, f64), (f64, f64)) {
    let mut xs = (f64::INFINITY, f64::NEG_INFINITY);
    let mut ys = (f64::INFINITY, f64::NEG_INFINITY);
    for c in curves {
        for &(x, y) in &c.points {
            xs = (xs.0.min(x), xs.1.max(x));
            ys = (ys.0.min(y), ys.1.max(y));
        }
    }
    (padded(xs.0, xs.1), padded(ys.0, ys.1))
}

fn fill_white(root: &DrawingArea<BitMapBackend<'_>, Shift>, path: &Path) -> Result<()> {
    root.fill(&WHITE).map_err(|e| perr(path, e))
}

/// Draw a linear figure to `path` (PNG, `WIDTH`×`HEIGHT`).
pub fn draw(path: &Path, fig: &Figure) -> Result<()> {
    register_font();
    let root = BitMapBackend::new(path, (WIDTH, HEIGHT)).into_drawing_area();
    fill_white(&root, path)?;
    let ((mut x0, mut x1), (mut y0, mut y1)) = bounds(&fig.curves);
    if fig.equal_aspect {
        // Plot area ≈ (WIDTH − 110) × (HEIGHT − 110) px: widen the shorter span.
        let (pw, ph) = ((WIDTH - 110) as f64, (HEIGHT - 110) as f64);
        let (sx, sy) = ((x1 - x0) / pw, (y1 - y0) / ph);
        if sx > sy {
            let c = (y0 + y1) / 2.0;
            let h = sx * ph / 2.0;
            (y0, y1) = (c - h, c + h);
        } else {
            let c = (x0 + x1) / 2.0;
            let w = sy * pw / 2.0;
            (x0, x1) = (c - w, c + w);
        }
    }
    let mut chart = ChartBuilder::on(&root)
        .caption(&fig.title, ("sans-serif", 24))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(75)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|e| perr(path, e))?;
    chart
        .configure_mesh()
        .x_desc(fig.x_label.as_str())
        .y_desc(fig.y_label.as_str())
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 17))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(|e| perr(path, e))?;
    let mut any_label = false;
    for c in &fig.curves {
        let style = ShapeStyle::from(&c.color).stroke_width(2);
        let label = c.label.clone();
        let color = c.color;
        if c.dashed {
            let s = chart
                .draw_series(DashedLineSeries::new(c.points.iter().copied(), 8, 5, style))
                .map_err(|e| perr(path, e))?;
            if !label.is_empty() {
                any_label = true;
                s.label(label).legend(move |(x, y)| {
                    EmptyElement::at((x, y))
                        + PathElement::new(vec![(0, 0), (7, 0)], color.stroke_width(2))
                        + PathElement::new(vec![(13, 0), (20, 0)], color.stroke_width(2))
                });
            }
        } else {
            let s = chart
                .draw_series(LineSeries::new(c.points.iter().copied(), style))
                .map_err(|e| perr(path, e))?;
            if !label.is_empty() {
                any_label = true;
                s.label(label).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                });
            }
        }
    }
    if any_label {
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 14))
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(|e| perr(path, e))?;
    }
    root.present().map_err(|e| perr(path, e))
}

/// Percentile distribution (HdrHistogram style): x = 1/(1−p) on a log axis, y on a log axis.
pub fn draw_latency(path: &Path, title: &str, hists: &[(&str, &LatencyHistogram)]) -> Result<()> {
    register_font();
    let root = BitMapBackend::new(path, (WIDTH, HEIGHT)).into_drawing_area();
    fill_white(&root, path)?;
    let mut curves: Vec<(String, Vec<(f64, f64)>)> = Vec::new();
    let mut xmax: f64 = 10.0;
    let (mut ylo, mut yhi) = (f64::INFINITY, 0.0f64);
    for (name, h) in hists {
        let n = h.count();
        if n == 0 {
            continue;
        }
        let inner = h.inner();
        let top = (n as f64).max(10.0);
        let mut pts = Vec::new();
        let steps = (top.log10() * 40.0).ceil() as usize;
        for k in 0..=steps {
            let x = 10f64.powf(k as f64 / 40.0).min(top);
            let q = 1.0 - 1.0 / x;
            let v = inner.value_at_quantile(q) as f64 / 1e3; // µs
            pts.push((x, v.max(1e-3)));
        }
        pts.push((top, inner.max() as f64 / 1e3));
        for &(_, v) in &pts {
            ylo = ylo.min(v);
            yhi = yhi.max(v);
        }
        xmax = xmax.max(top);
        let label = format!(
            "{name}: p50 {:.1} µs, p99 {:.1} µs, max {:.1} µs (n={n})",
            inner.value_at_quantile(0.5) as f64 / 1e3,
            inner.value_at_quantile(0.99) as f64 / 1e3,
            inner.max() as f64 / 1e3
        );
        curves.push((label, pts));
    }
    if !ylo.is_finite() {
        (ylo, yhi) = (1.0, 10.0);
    }
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 24))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(75)
        .build_cartesian_2d(
            (1.0..xmax * 1.2).log_scale(),
            (ylo * 0.8..yhi * 1.25).log_scale(),
        )
        .map_err(|e| perr(path, e))?;
    chart
        .configure_mesh()
        .x_desc("percentile: 1/(1−p)  (10 = p90, 100 = p99, 1000 = p99.9)")
        .y_desc("latency, µs")
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 17))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(|e| perr(path, e))?;
    for (i, (label, pts)) in curves.into_iter().enumerate() {
        let color = PALETTE[i % PALETTE.len()];
        chart
            .draw_series(LineSeries::new(pts, color.stroke_width(2)))
            .map_err(|e| perr(path, e))?
            .label(label)
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
            });
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .position(SeriesLabelPosition::UpperLeft)
        .draw()
        .map_err(|e| perr(path, e))?;
    root.present().map_err(|e| perr(path, e))
}

// ---- figures of one recording -------------------------------------------------------

fn axis_name(i: usize) -> &'static str {
    ["x", "y", "z"][i.min(2)]
}

fn task_dim(r: &Recording) -> usize {
    r.plant_info
        .as_ref()
        .map(|p| p.task_dim as usize)
        .or_else(|| r.telemetry.first().map(|t| t.task_dim as usize))
        .unwrap_or(2)
        .clamp(1, 3)
}

fn label_of(r: &Recording) -> String {
    let s = r.scenario();
    if s.is_empty() {
        "recording".into()
    } else {
        s
    }
}

pub fn task_path(r: &Recording, title: &str) -> Figure {
    let des: Vec<_> = r
        .telemetry
        .iter()
        .map(|t| (t.x_des[0], t.x_des[1]))
        .collect();
    let act: Vec<_> = r.telemetry.iter().map(|t| (t.x[0], t.x[1])).collect();
    Figure {
        title: title.into(),
        x_label: "x, m".into(),
        y_label: "y, m".into(),
        curves: vec![
            Curve::new("desired", PALETTE[3], des),
            Curve::new("end effector", PALETTE[0], act).dashed(),
        ],
        equal_aspect: true,
    }
}

/// True if the recording's law published a reference-model position X_m (the
/// impedance law; telemetry v3 on).
fn has_reference_model(r: &Recording) -> bool {
    r.telemetry
        .iter()
        .any(|t| t.x_m.first().is_some_and(|v| v.is_finite()))
}

pub fn task_convergence(r: &Recording, title: &str) -> Figure {
    if has_reference_model(r) {
        return model_convergence(r, title);
    }
    let mut curves = Vec::new();
    for (i, &c) in PALETTE.iter().enumerate().take(task_dim(r)) {
        curves.push(Curve::new(
            format!("{} desired / reference", axis_name(i)),
            c,
            r.telemetry.iter().map(|t| (t.t_sim, t.x_des[i])).collect(),
        ));
        curves.push(
            Curve::new(
                format!("{} end effector", axis_name(i)),
                c,
                r.telemetry.iter().map(|t| (t.t_sim, t.x[i])).collect(),
            )
            .dashed(),
        );
    }
    Figure {
        title: title.into(),
        x_label: "t, s".into(),
        y_label: "position, m".into(),
        curves,
        equal_aspect: false,
    }
}

/// A law with a reference model (Fig. 2.9): per axis the reference model's X_m
/// (solid), the measured X (dashed) and the target X_eq the model settles at (grey).
fn model_convergence(r: &Recording, title: &str) -> Figure {
    let mut curves = Vec::new();
    for (i, &c) in PALETTE.iter().enumerate().take(task_dim(r)) {
        let a = axis_name(i);
        let series = |f: &dyn Fn(&TelemetryRec) -> f64| -> Vec<(f64, f64)> {
            r.telemetry.iter().map(|t| (t.t_sim, f(t))).collect()
        };
        curves.push(Curve::new(
            format!("{a} target X_eq"),
            PALETTE[7],
            series(&|t| t.x_des[i]),
        ));
        curves.push(Curve::new(
            format!("{a} reference model X_m"),
            c,
            series(&|t| t.x_m.get(i).copied().unwrap_or(f64::NAN)),
        ));
        curves.push(Curve::new(format!("{a} end effector X"), c, series(&|t| t.x[i])).dashed());
    }
    Figure {
        title: title.into(),
        x_label: "t, s".into(),
        y_label: "position, m".into(),
        curves,
        equal_aspect: false,
    }
}

/// The recording's joint count (its states carry the run's n joints).
fn joints_of(r: &Recording) -> usize {
    r.states.first().map_or(0, |s| s.q.len())
}

pub fn joint_tracking(r: &Recording, title: &str) -> Figure {
    let mut curves = Vec::new();
    for j in 0..joints_of(r) {
        let c = PALETTE[j % PALETTE.len()];
        // A task-space law has no joint reference: no desired curve, not a fake one.
        if r.telemetry
            .iter()
            .any(|t| t.q_des.get(j).is_some_and(|x| x.is_finite()))
        {
            curves.push(Curve::new(
                format!("q{} desired", j + 1),
                c,
                r.telemetry
                    .iter()
                    .filter_map(|t| t.q_des.get(j).map(|&q| (t.t_sim, q)))
                    .collect(),
            ));
        }
        curves.push(
            Curve::new(
                format!("q{}", j + 1),
                c,
                r.states.iter().map(|s| (s.t_sim, s.q[j])).collect(),
            )
            .dashed(),
        );
    }
    Figure {
        title: title.into(),
        x_label: "t, s".into(),
        y_label: "joint position, rad".into(),
        curves,
        equal_aspect: false,
    }
}

pub fn joint_velocities(r: &Recording, title: &str) -> Figure {
    let curves = (0..joints_of(r))
        .map(|j| {
            Curve::new(
                format!("q̇{}", j + 1),
                PALETTE[j % PALETTE.len()],
                r.states.iter().map(|s| (s.t_sim, s.qd[j])).collect(),
            )
        })
        .collect();
    Figure {
        title: title.into(),
        x_label: "t, s".into(),
        y_label: "joint velocity, rad/s".into(),
        curves,
        equal_aspect: false,
    }
}

pub fn theta_hat(r: &Recording, title: &str) -> Figure {
    let n = r.telemetry.first().map_or(0, |t| t.theta_hat.len());
    let t_end = r.telemetry.last().map_or(1.0, |t| t.t_sim);
    let t_start = r.telemetry.first().map_or(0.0, |t| t.t_sim);
    let truth = r
        .plant_info
        .as_ref()
        .map(|p| p.theta.clone())
        .unwrap_or_default();
    let mut curves = Vec::new();
    for i in 0..n {
        let c = PALETTE[i % PALETTE.len()];
        curves.push(Curve::new(
            format!("θ̂{}", i + 1),
            c,
            r.telemetry
                .iter()
                .map(|t| (t.t_sim, t.theta_hat.get(i).copied().unwrap_or(f64::NAN)))
                .collect(),
        ));
        if let Some(&v) = truth.get(i) {
            curves.push(Curve::new("", c, vec![(t_start, v), (t_end, v)]).dashed());
        }
    }
    Figure {
        title: format!("{title} (dashed: true values)"),
        x_label: "t, s".into(),
        y_label: "estimate".into(),
        curves,
        equal_aspect: false,
    }
}

/// Each coefficient's rate dΘ̂ᵢ/dt (finite differences of the recorded Θ̂ between
/// consecutive samples) and, dashed, the norm ‖dΘ̂/dt‖ the law publishes.
pub fn theta_hat_dot(r: &Recording, title: &str) -> Figure {
    let n = r.telemetry.first().map_or(0, |t| t.theta_hat.len());
    let mut curves = Vec::new();
    for i in 0..n {
        let pts = r
            .telemetry
            .windows(2)
            .filter_map(|w| {
                let dt = w[1].t_sim - w[0].t_sim;
                let (a, b) = (w[0].theta_hat.get(i)?, w[1].theta_hat.get(i)?);
                (dt > 0.0).then(|| (w[1].t_sim, (b - a) / dt))
            })
            .collect();
        curves.push(Curve::new(
            format!("dΘ̂{}/dt", i + 1),
            PALETTE[i % PALETTE.len()],
            pts,
        ));
    }
    curves.push(
        Curve::new(
            "‖dΘ̂/dt‖",
            RGBColor(0, 0, 0),
            r.telemetry
                .iter()
                .map(|t| (t.t_sim, t.theta_hat_dot_norm))
                .collect(),
        )
        .dashed(),
    );
    Figure {
        title: title.into(),
        x_label: "t, s".into(),
        y_label: "dΘ̂ᵢ/dt".into(),
        curves,
        equal_aspect: false,
    }
}

pub fn manipulability(r: &Recording, without: Option<&Recording>, title: &str) -> Figure {
    let series = |r: &Recording| -> Vec<(f64, f64)> {
        r.telemetry
            .iter()
            .map(|t| (t.t_sim, t.manipulability))
            .collect()
    };
    let mut curves = vec![Curve::new(
        if without.is_some() {
            "with sub-task (Ψ ≠ 0)".to_string()
        } else {
            label_of(r)
        },
        PALETTE[2],
        series(r),
    )];
    if let Some(w) = without {
        curves.push(Curve::new("without sub-task (Ψ = 0)", PALETTE[3], series(w)).dashed());
    }
    Figure {
        title: title.into(),
        x_label: "t, s".into(),
        y_label: "manipulability √det(J Jᵀ)".into(),
        curves,
        equal_aspect: false,
    }
}

/// Per-cycle round trip (from state v2) and compute (from torques) of a recording.
pub fn latency_histograms(r: &Recording) -> (LatencyHistogram, LatencyHistogram) {
    let mut rtt = LatencyHistogram::new();
    let mut comp = LatencyHistogram::new();
    let mut last: Option<(u64, u64)> = None;
    for s in &r.states {
        let new = last.is_none_or(|(run, seq)| run != s.run_id || s.seq > seq);
        if new && s.prev_round_trip_ns > 0 {
            rtt.record(s.prev_round_trip_ns);
        }
        last = Some((s.run_id, s.seq));
    }
    let mut last: Option<(u64, u64)> = None;
    for t in &r.torques {
        let new = last.is_none_or(|(run, seq)| run != t.run_id || t.seq > seq);
        if new {
            comp.record(t.t_compute_end_ns.saturating_sub(t.t_compute_start_ns));
        }
        last = Some((t.run_id, t.seq));
    }
    (rtt, comp)
}

/// Write every figure of `file` into `out`; returns the files written.
pub fn plot_recording(file: &Path, out: &Path, compare: Option<&Path>) -> Result<Vec<PathBuf>> {
    let r = Recording::load(file)?;
    let other = match compare {
        Some(p) => Some(Recording::load(p)?),
        None => None,
    };
    std::fs::create_dir_all(out).map_err(|e| HiloError::file(out, "cannot create folder", e))?;
    let name = label_of(&r);
    let mut written = Vec::new();
    let mut put = |file: &str, fig: Figure| -> Result<()> {
        let p = out.join(file);
        draw(&p, &fig)?;
        written.push(p);
        Ok(())
    };
    put(
        "task_path.png",
        task_path(&r, &format!("{name}: end-effector path vs desired")),
    )?;
    put(
        "task_convergence.png",
        task_convergence(
            &r,
            &format!("{name}: end effector vs desired (impedance: X_eq)"),
        ),
    )?;
    put(
        "joint_tracking.png",
        joint_tracking(
            &r,
            &format!("{name}: joint tracking (solid desired, dashed actual)"),
        ),
    )?;
    put(
        "joint_velocities.png",
        joint_velocities(&r, &format!("{name}: joint velocities")),
    )?;
    put(
        "manipulability.png",
        manipulability(&r, other.as_ref(), &format!("{name}: manipulability index")),
    )?;
    if r.telemetry.first().is_some_and(|t| !t.theta_hat.is_empty()) {
        put(
            "theta_hat.png",
            theta_hat(&r, &format!("{name}: parameter estimates")),
        )?;
        put(
            "theta_hat_dot.png",
            theta_hat_dot(
                &r,
                &format!("{name}: dΘ̂ᵢ/dt per coefficient (dashed: ‖dΘ̂/dt‖)"),
            ),
        )?;
    }
    let (rtt, comp) = latency_histograms(&r);
    let p = out.join("latency.png");
    draw_latency(
        &p,
        &format!("{name}: latency percentiles"),
        &[("round trip", &rtt), ("compute", &comp)],
    )?;
    written.push(p);
    written.extend(crate::arm::draw_arm(&r, out, &name)?);
    Ok(written)
}

#[cfg(test)]
mod joint_figures {
    use super::*;
    use crate::wire::{StateRec, TelemetryRec};

    /// A 7-joint recording of a task-space law: states carry 7 joints, telemetry no
    /// joint reference.
    fn seven_joints(q_des: Vec<f64>) -> Recording {
        let states = (0..3)
            .map(|k| StateRec {
                seq: k,
                t_sim: k as f64 * 1e-3,
                q: (0..7).map(|j| j as f64 + k as f64).collect(),
                qd: vec![0.5; 7],
                ..Default::default()
            })
            .collect();
        let telemetry = (0..3)
            .map(|k| TelemetryRec {
                seq: k,
                t_sim: k as f64 * 1e-3,
                q_des: q_des.clone(),
                ..Default::default()
            })
            .collect();
        Recording {
            states,
            telemetry,
            ..Default::default()
        }
    }

    #[test]
    fn every_joint_of_an_n_joint_run_is_drawn() {
        let r = seven_joints(Vec::new());
        let labels: Vec<String> = joint_velocities(&r, "v")
            .curves
            .into_iter()
            .map(|c| c.label)
            .collect();
        assert_eq!(labels.len(), 7, "{labels:?}");
        assert_eq!(labels[6], "q̇7");
        let tracking = joint_tracking(&r, "t");
        assert_eq!(tracking.curves.len(), 7, "actual only: no joint reference");
        assert!(tracking.curves.iter().all(|c| !c.label.contains("desired")));
        assert_eq!(tracking.curves[6].points[2].1, 8.0, "q7 at the third state");
    }

    #[test]
    fn a_joint_reference_gets_its_desired_curves() {
        let r = seven_joints(vec![0.25; 7]);
        let tracking = joint_tracking(&r, "t");
        assert_eq!(tracking.curves.len(), 14);
        assert_eq!(tracking.curves[12].label, "q7 desired");
        assert_eq!(tracking.curves[12].points.len(), 3);
    }
}
