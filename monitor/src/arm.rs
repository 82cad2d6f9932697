//! The arm drawn: `arm_filmstrip.png` (poses over the run overlaid, older ones faded,
//! with the desired and actual end-effector paths) and `arm.gif` (the arm moving, its
//! desired path and the actual path traced so far) of one recording.
//!
//! The link positions are forward kinematics of each link frame of hilo-model's closed
//! forms, with the parameter set whose tip best matches the recorded end effector (the
//! recording names the robot, not its parameter file): planar4 is drawn in its plane
//! (x–y); quanser4 as a side view, the x–z projection (the waist rotation about z
//! shows as the links shortening).

use std::borrow::Cow;
use std::path::Path;

use hilo_model::model::{Planar4, Vec4};
use hilo_model::params::{RobotKind, RobotParams};
use plotters::prelude::*;

use shared::error::{BoxError, HiloError, Result};

use crate::plot::{register_font, PALETTE};
use crate::recording::Recording;

/// Poses in the filmstrip.
pub const FILMSTRIP_POSES: usize = 10;
/// At most this many GIF frames (longer runs are decimated).
pub const GIF_MAX_FRAMES: usize = 60;
/// Filmstrip size, px.
pub const FILMSTRIP_SIZE: (u32, u32) = (1024, 640);
/// GIF frame size, px.
pub const GIF_SIZE: (u32, u32) = (480, 360);

/// Link geometry of one robot in its drawing plane.
#[derive(Clone, Debug)]
pub enum ArmGeometry {
    Planar4(Box<Planar4>),
    /// Shoulder height λ1, upper arm λ2, forearm λ3.
    Quanser4 {
        l1: f64,
        l2: f64,
        l3: f64,
    },
}

impl ArmGeometry {
    pub fn from_params(p: &RobotParams) -> ArmGeometry {
        match p {
            RobotParams::Planar4(p) => ArmGeometry::Planar4(Box::new(Planar4::new(p.clone()))),
            RobotParams::Quanser4(p) => ArmGeometry::Quanser4 {
                l1: p.lambda1,
                l2: p.lambda2,
                l3: p.lambda3,
            },
        }
    }

    /// Base, joints and tip in the drawing plane.
    pub fn points(&self, q: &[f64]) -> Vec<(f64, f64)> {
        let g = |i: usize| q.get(i).copied().unwrap_or(0.0);
        match self {
            ArmGeometry::Planar4(m) => {
                let q = Vec4::new(g(0), g(1), g(2), g(3));
                let mut out = vec![(0.0, 0.0)];
                out.extend(m.joint_positions(&q).iter().map(|p| (p.x, p.y)));
                out
            }
            ArmGeometry::Quanser4 { l1, l2, l3 } => {
                let c1 = g(0).cos();
                let (s2, c2) = g(1).sin_cos();
                let (s23, c23) = (g(1) + g(2)).sin_cos();
                let elbow_r = l2 * c2;
                let tip_r = elbow_r - l3 * s23;
                vec![
                    (0.0, 0.0),
                    (0.0, *l1),
                    (elbow_r * c1, l1 - l2 * s2),
                    (tip_r * c1, l1 - l2 * s2 - l3 * c23),
                ]
            }
        }
    }

    /// A task-space point (x, y(, z)) in the drawing plane.
    pub fn project(&self, x: &[f64]) -> (f64, f64) {
        let g = |i: usize| x.get(i).copied().unwrap_or(f64::NAN);
        match self {
            ArmGeometry::Planar4(_) => (g(0), g(1)),
            ArmGeometry::Quanser4 { .. } => (g(0), g(2)),
        }
    }

    /// Axis labels and what the view is.
    pub fn view(&self) -> (&'static str, &'static str, &'static str) {
        match self {
            ArmGeometry::Planar4(_) => ("x, m", "y, m", "plane x–y"),
            ArmGeometry::Quanser4 { .. } => ("x, m", "z, m", "side view: x–z projection"),
        }
    }
}

/// The geometry of the recorded robot: of its parameter presets, the one whose forward
/// kinematics best matches the recorded end effector (`None`: robot unknown).
pub fn geometry_of(r: &Recording) -> Option<ArmGeometry> {
    let robot = r.plant_info.as_ref().map(|p| p.robot.clone())?;
    let kind: RobotKind = robot.parse().ok()?;
    let by_seq: std::collections::HashMap<u64, &[f64]> = r
        .telemetry
        .iter()
        .map(|t| (t.seq, t.x.as_slice()))
        .collect();
    let mut best: Option<(f64, ArmGeometry)> = None;
    for name in kind.presets() {
        let Some(p) = RobotParams::preset(kind, name) else {
            continue;
        };
        let geo = ArmGeometry::from_params(&p);
        let mut err = 0.0;
        for s in r.states.iter().step_by((r.states.len() / 200).max(1)) {
            if let Some(x) = by_seq.get(&s.seq) {
                let tip = *geo.points(&s.q).last().expect("tip");
                let (px, py) = geo.project(x);
                let d = (tip.0 - px).hypot(tip.1 - py);
                if d.is_finite() {
                    err += d;
                }
            }
        }
        if best.as_ref().is_none_or(|(e, _)| err < *e) {
            best = Some((err, geo));
        }
    }
    best.map(|(_, g)| g)
}

/// What both drawings need: poses over time and the two end-effector paths.
struct Scene {
    geo: ArmGeometry,
    /// (t, arm points) of every state.
    poses: Vec<(f64, Vec<(f64, f64)>)>,
    /// The desired path from telemetry, split where telemetry samples are missing (a
    /// monitor may miss telemetry; it never misses a lockstep state).
    desired: Vec<Vec<(f64, (f64, f64))>>,
    /// The actual path: the tip of every pose (states).
    actual: Vec<(f64, (f64, f64))>,
    x_range: (f64, f64),
    y_range: (f64, f64),
    title: String,
}

fn finite(p: &(f64, f64)) -> bool {
    p.0.is_finite() && p.1.is_finite()
}

impl Scene {
    fn new(r: &Recording, title: &str) -> Option<Scene> {
        let geo = geometry_of(r)?;
        let poses: Vec<_> = r
            .states
            .iter()
            .map(|s| (s.t_sim, geo.points(&s.q)))
            .filter(|(t, p)| t.is_finite() && p.iter().all(finite))
            .collect();
        if poses.is_empty() {
            return None;
        }
        // Thick lines of pixel-short segments rasterise hatched: ≤ 600 points a path.
        let thin = |p: Vec<(f64, (f64, f64))>| -> Vec<(f64, (f64, f64))> {
            let stride = p.len().div_ceil(600).max(1);
            let last = p.last().copied();
            let mut out: Vec<_> = p.into_iter().step_by(stride).collect();
            if let Some(l) = last {
                if out.last() != Some(&l) {
                    out.push(l);
                }
            }
            out
        };
        let mut desired: Vec<Vec<(f64, (f64, f64))>> = Vec::new();
        let mut last_seq: Option<u64> = None;
        for t in &r.telemetry {
            let p = geo.project(&t.x_des);
            if !finite(&p) {
                continue;
            }
            if last_seq.is_none_or(|s| t.seq != s + 1) {
                desired.push(Vec::new());
            }
            last_seq = Some(t.seq);
            desired.last_mut().expect("pushed").push((t.t_sim, p));
        }
        let desired: Vec<_> = desired.into_iter().map(thin).collect();
        let actual = thin(
            poses
                .iter()
                .map(|(t, p)| (*t, *p.last().expect("tip")))
                .collect(),
        );
        let (mut x0, mut x1, mut y0, mut y1) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
        let all = poses
            .iter()
            .flat_map(|(_, p)| p.iter())
            .chain(desired.iter().flatten().map(|(_, p)| p))
            .chain(actual.iter().map(|(_, p)| p));
        for &(x, y) in all {
            (x0, x1, y0, y1) = (x0.min(x), x1.max(x), y0.min(y), y1.max(y));
        }
        let pad = 0.05 * (x1 - x0).max(y1 - y0).max(1e-3);
        let (_, _, view) = geo.view();
        Some(Scene {
            geo,
            poses,
            desired,
            actual,
            x_range: (x0 - pad, x1 + pad),
            y_range: (y0 - pad, y1 + pad),
            title: format!("{title} ({view})"),
        })
    }

    /// Equal-aspect ranges for a plot area of `w`×`h` px.
    fn ranges(&self, w: f64, h: f64) -> ((f64, f64), (f64, f64)) {
        let ((mut x0, mut x1), (mut y0, mut y1)) = (self.x_range, self.y_range);
        let (sx, sy) = ((x1 - x0) / w, (y1 - y0) / h);
        if sx > sy {
            let (c, half) = ((y0 + y1) / 2.0, sx * h / 2.0);
            (y0, y1) = (c - half, c + half);
        } else {
            let (c, half) = ((x0 + x1) / 2.0, sy * w / 2.0);
            (x0, x1) = (c - half, c + half);
        }
        ((x0, x1), (y0, y1))
    }

    /// Indices of `n` poses evenly spread over the run (first and last included).
    fn picks(&self, n: usize) -> Vec<usize> {
        let len = self.poses.len();
        if len <= n {
            return (0..len).collect();
        }
        let mut v: Vec<usize> = (0..n).map(|k| k * (len - 1) / (n - 1).max(1)).collect();
        v.dedup();
        v
    }

    /// Draw onto `area`: the desired path, the actual path up to `t_now`, and the arm in
    /// each pose of `poses` (with the given fade 0…1, 1 = full colour).
    fn draw<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, plotters::coord::Shift>,
        poses: &[(usize, f64)],
        t_now: f64,
        caption: &str,
        font: u32,
    ) -> std::result::Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        area.fill(&WHITE)?;
        let (w, h) = area.dim_in_pixel();
        let (xr, yr) = self.ranges(w as f64 - 80.0, h as f64 - 30.0 - 2.2 * font as f64);
        let (xl, yl, _) = self.geo.view();
        let mut chart = ChartBuilder::on(area)
            .caption(caption, ("sans-serif", font + 4))
            .margin(8)
            .x_label_area_size(font * 2 + 8)
            .y_label_area_size(font * 3 + 12)
            .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)?;
        chart
            .configure_mesh()
            .x_desc(xl)
            .y_desc(yl)
            .label_style(("sans-serif", font))
            .axis_desc_style(("sans-serif", font))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()?;
        // The desired path wide and light under the actual one, so both show where
        // they coincide.
        let h = |v: u8| ((v as u16 + 255) / 2) as u8;
        let red = RGBColor(h(PALETTE[3].0), h(PALETTE[3].1), h(PALETTE[3].2));
        let blue = PALETTE[0];
        for (k, seg) in self.desired.iter().enumerate() {
            let s = chart.draw_series(LineSeries::new(
                seg.iter().map(|(_, p)| *p),
                red.stroke_width(6),
            ))?;
            if k == 0 {
                s.label("desired end-effector path").legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], red.stroke_width(6))
                });
            }
        }
        chart
            .draw_series(LineSeries::new(
                self.actual
                    .iter()
                    .filter(|(t, _)| *t <= t_now)
                    .map(|(_, p)| *p),
                blue.stroke_width(2),
            ))?
            .label("actual end-effector path")
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], blue.stroke_width(2))
            });
        for &(i, fade) in poses {
            let pts = &self.poses[i].1;
            let mix = |c: RGBColor| {
                let f = |v: u8| (v as f64 * fade + 255.0 * (1.0 - fade)).round() as u8;
                RGBColor(f(c.0), f(c.1), f(c.2))
            };
            let link = mix(RGBColor(40, 40, 40));
            let joint = mix(PALETTE[1]);
            chart.draw_series(LineSeries::new(pts.iter().copied(), link.stroke_width(4)))?;
            chart.draw_series(
                pts.iter()
                    .map(|&p| Circle::new(p, 4, ShapeStyle::from(&joint).filled())),
            )?;
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", font))
            .position(SeriesLabelPosition::UpperRight)
            .draw()?;
        area.present()
    }
}

fn perr(path: &Path, e: impl Into<BoxError>) -> HiloError {
    HiloError::format(path, "cannot draw", e)
}

/// The GIF's palette (RGB triples): every colour the drawing uses and a ramp of greys
/// for text and faded strokes; each pixel maps to the nearest.
fn gif_palette() -> Vec<[u8; 3]> {
    let mut p: Vec<[u8; 3]> = (0..=15).map(|k| [k * 17; 3]).collect();
    for c in [PALETTE[0], PALETTE[1], PALETTE[3]] {
        p.push([c.0, c.1, c.2]);
        // Half-tones of the line colours (antialiased edges).
        let h = |v: u8| ((v as u16 + 255) / 2) as u8;
        p.push([h(c.0), h(c.1), h(c.2)]);
    }
    p.push([235, 235, 235]);
    p
}

fn index_pixels(rgb: &[u8], palette: &[[u8; 3]]) -> Vec<u8> {
    let mut cache = std::collections::HashMap::<[u8; 3], u8>::new();
    rgb.chunks_exact(3)
        .map(|px| {
            let key = [px[0], px[1], px[2]];
            *cache.entry(key).or_insert_with(|| {
                let d = |c: &[u8; 3]| -> i32 {
                    (0..3).map(|k| (c[k] as i32 - key[k] as i32).pow(2)).sum()
                };
                (0..palette.len())
                    .min_by_key(|&i| d(&palette[i]))
                    .expect("non-empty palette") as u8
            })
        })
        .collect()
}

/// Write `arm_filmstrip.png` and `arm.gif` of `r` into `out`; returns the files written
/// (none if the recording has no robot or no states).
pub fn draw_arm(r: &Recording, out: &Path, name: &str) -> Result<Vec<std::path::PathBuf>> {
    register_font();
    let Some(scene) = Scene::new(r, name) else {
        return Ok(Vec::new());
    };
    let t0 = scene.poses.first().map_or(0.0, |p| p.0);
    let t1 = scene.poses.last().map_or(0.0, |p| p.0);

    // Filmstrip: poses overlaid, older ones faded.
    let png = out.join("arm_filmstrip.png");
    {
        let picks = scene.picks(FILMSTRIP_POSES);
        let n = picks.len().max(2) as f64;
        let poses: Vec<(usize, f64)> = picks
            .iter()
            .enumerate()
            .map(|(k, &i)| (i, 0.2 + 0.8 * k as f64 / (n - 1.0)))
            .collect();
        let root = BitMapBackend::new(&png, FILMSTRIP_SIZE).into_drawing_area();
        let caption = format!(
            "{}: {} poses, t = {t0:.2}…{t1:.2} s (faded: earlier)",
            scene.title,
            poses.len()
        );
        scene
            .draw(&root, &poses, f64::INFINITY, &caption, 15)
            .map_err(|e| perr(&png, e))?;
    }

    // Animation: one frame per pick, real-time delays (at least 2 cs, the GIF minimum
    // most viewers honour).
    let gif_path = out.join("arm.gif");
    {
        let picks = scene.picks(GIF_MAX_FRAMES);
        let (w, h) = GIF_SIZE;
        let palette = gif_palette();
        let flat: Vec<u8> = palette.iter().flatten().copied().collect();
        let file = std::fs::File::create(&gif_path)
            .map_err(|e| HiloError::file(&gif_path, "cannot create", e))?;
        let mut enc = gif::Encoder::new(std::io::BufWriter::new(file), w as u16, h as u16, &flat)
            .map_err(|e| perr(&gif_path, e))?;
        enc.set_repeat(gif::Repeat::Infinite)
            .map_err(|e| perr(&gif_path, e))?;
        let delay_cs = ((t1 - t0) / picks.len().max(1) as f64 * 100.0)
            .round()
            .clamp(2.0, 100.0) as u16;
        let mut buf = vec![0u8; (w * h * 3) as usize];
        for &i in &picks {
            let t = scene.poses[i].0;
            {
                let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
                let caption = format!("{}  t = {t:.2} s", name);
                scene
                    .draw(&root, &[(i, 1.0)], t, &caption, 11)
                    .map_err(|e| perr(&gif_path, e))?;
            }
            let frame = gif::Frame {
                width: w as u16,
                height: h as u16,
                delay: delay_cs,
                buffer: Cow::Owned(index_pixels(&buf, &palette)),
                ..Default::default()
            };
            enc.write_frame(&frame).map_err(|e| perr(&gif_path, e))?;
        }
    }
    Ok(vec![png, gif_path])
}
