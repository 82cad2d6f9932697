//! The live terminal view (ratatui + crossterm): Θ̂ beside Θ, convergence charts,
//! tracking errors, latency percentiles (last second and cumulative), deadline misses,
//! fallback state, liveness, lost samples, progress.
//!
//! Keys: `q` (or Esc, Ctrl-C) quit — under `hilo run` this stops the run —, `p` pause
//! the display (data keeps being taken and recorded), `r` reset the statistics, `?` help.
//! Laid out for 80×24; a smaller terminal gets a compact text view that says so.

use std::time::Duration;

use ratatui::crossterm::event::{self, Event, KeyCode, KeyEventKind, KeyModifiers};
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::{Color, Modifier, Style};
use ratatui::symbols::Marker;
use ratatui::text::{Line, Span};
use ratatui::widgets::{
    Axis, Block, Borders, Cell, Chart, Clear, Dataset, GraphType, Paragraph, Row, Table, Wrap,
};
use ratatui::Frame;

use hilo_wire::messages::get_str;
use shared::clock::now_ns;
use shared::error::{HiloError, Result};
use shared::histogram::{fmt_ns, Summary};
use shared::signals;

use crate::app::MonitorArgs;
use crate::headless::{age, status_line};
use crate::live::Live;
use crate::model::{Liveness, Model, Series};

/// The full layout needs this much.
pub const MIN_W: u16 = 80;
pub const MIN_H: u16 = 24;
const FRAME_NS: u64 = 100_000_000;

fn io(e: std::io::Error) -> HiloError {
    HiloError::Terminal(e)
}

/// Run the view until the plant's final state (unless `--stay`), a signal, or `q`.
/// Returns true if the user quit.
pub fn watch(live: &mut Live, args: &MonitorArgs) -> Result<bool> {
    let mut terminal = ratatui::try_init().map_err(io)?;
    let result = (|| -> Result<bool> {
        let mut frozen: Option<Model> = None;
        let mut next_draw = 0u64;
        loop {
            live.poll()?;
            if signals::stop_requested() || (live.model.finished && !args.stay) {
                return Ok(false);
            }
            let mut redraw = false;
            while event::poll(Duration::ZERO).map_err(io)? {
                match event::read().map_err(io)? {
                    Event::Key(k) if k.kind == KeyEventKind::Press => match k.code {
                        KeyCode::Char('q') | KeyCode::Esc => return Ok(true),
                        KeyCode::Char('c') if k.modifiers.contains(KeyModifiers::CONTROL) => {
                            return Ok(true)
                        }
                        KeyCode::Char('p') => {
                            frozen = match frozen {
                                Some(_) => None,
                                None => {
                                    let mut m = live.model.clone();
                                    m.paused = true;
                                    Some(m)
                                }
                            };
                            redraw = true;
                        }
                        KeyCode::Char('r') => {
                            live.model.reset();
                            redraw = true;
                        }
                        KeyCode::Char('?') | KeyCode::Char('h') => {
                            live.model.help = !live.model.help;
                            if let Some(f) = &mut frozen {
                                f.help = live.model.help;
                            }
                            redraw = true;
                        }
                        _ => {}
                    },
                    Event::Resize(..) => redraw = true,
                    _ => {}
                }
            }
            let now = now_ns();
            if redraw || (frozen.is_none() && now >= next_draw) {
                next_draw = now + FRAME_NS;
                let m = frozen.as_ref().unwrap_or(&live.model);
                terminal.draw(|f| render(f, m, now)).map_err(io)?;
            }
            std::thread::sleep(live.poll_period());
        }
    })();
    ratatui::restore();
    result
}

fn live_span(name: &str, l: Liveness) -> Span<'static> {
    let (text, color) = match l {
        Liveness::NotSeen => (format!("{name}: not seen"), Color::Yellow),
        Liveness::Alive(a) => (format!("{name}: alive {}ms", a / 1_000_000), Color::Green),
        Liveness::Stale(a) => (format!("{name}: STALE {:.1}s", a as f64 / 1e9), Color::Red),
        Liveness::Finished => (format!("{name}: finished"), Color::Cyan),
    };
    Span::styled(text, Style::default().fg(color))
}

/// Draw the whole view for `m` at monitor time `now`.
pub fn render(f: &mut Frame, m: &Model, now: u64) {
    let area = f.area();
    if area.width < MIN_W || area.height < MIN_H {
        render_compact(f, m, now, area);
    } else {
        render_full(f, m, now, area);
    }
    if m.help {
        render_help(f, area);
    }
}

fn header_line(m: &Model) -> Line<'static> {
    let robot = m
        .info
        .map(|i| get_str(&i.robot))
        .unwrap_or_else(|| "?".into());
    let scen = m.info.map(|i| get_str(&i.scenario)).unwrap_or_default();
    let mode = match m.info {
        Some(i) if i.lockstep != 0 => "lockstep".to_string(),
        Some(i) => format!("{} Hz", i.rate_hz),
        None => String::new(),
    };
    let t = m.state.map_or(0.0, |s| s.t_sim);
    let (done, planned) = m.progress();
    let progress = if planned > 0 {
        let frac = (done as f64 / planned as f64).clamp(0.0, 1.0);
        let filled = (frac * 10.0).round() as usize;
        format!(
            " [{}{}] {:.0}%",
            "#".repeat(filled),
            "-".repeat(10 - filled),
            frac * 100.0
        )
    } else {
        String::new()
    };
    let mut spans = vec![
        Span::styled(
            "hilo monitor ",
            Style::default().add_modifier(Modifier::BOLD),
        ),
        Span::raw(format!("{robot} · {scen} · {mode} · t={t:.2} s{progress}")),
    ];
    if m.paused {
        spans.push(Span::styled(
            "  PAUSED",
            Style::default().fg(Color::Black).bg(Color::Yellow),
        ));
    }
    Line::from(spans)
}

fn status_spans(m: &Model, now: u64) -> Line<'static> {
    let fb = m.fallback_state();
    let fb_style = match fb {
        "normal" => Style::default().fg(Color::Green),
        "-" => Style::default(),
        _ => Style::default().fg(Color::Red).add_modifier(Modifier::BOLD),
    };
    Line::from(vec![
        live_span("plant", m.plant_liveness(now)),
        Span::raw(" · "),
        live_span("controller", m.controller_liveness(now)),
        Span::raw(" · "),
        Span::styled(
            if fb == "normal" {
                "no fallback".to_string()
            } else {
                fb.to_string()
            },
            fb_style,
        ),
        Span::raw(format!(" · misses {} · lost {}", m.misses(), m.lost())),
    ])
}

/// Rows of the parameter table: (index, θ̂, Θ, relative error).
pub fn param_rows(m: &Model) -> Vec<(usize, f64, Option<f64>)> {
    let Some(t) = &m.tel else { return Vec::new() };
    let n = t.theta_hat().len();
    (0..n)
        .map(|i| {
            let truth = m.info.and_then(|p| p.theta().get(i).copied());
            (i + 1, t.theta_hat[i], truth)
        })
        .collect()
}

fn param_table(m: &Model) -> Table<'static> {
    let rows: Vec<Row> = param_rows(m)
        .into_iter()
        .map(|(i, est, truth)| {
            let (tv, err) = match truth {
                Some(v) => (
                    format!("{v:>10.4}"),
                    if v != 0.0 {
                        let pct = (est - v) / v.abs() * 100.0;
                        if pct.abs() < 1e4 {
                            format!("{pct:>+8.2}%")
                        } else {
                            format!("{:>+8.1e}x", pct / 100.0)
                        }
                    } else {
                        format!("{:>+9.2e}", est - v)
                    },
                ),
                None => ("         ?".into(), String::new()),
            };
            Row::new(vec![
                Cell::from(format!("θ{i}")),
                Cell::from(format!("{est:>10.4}")),
                Cell::from(tv),
                Cell::from(err),
            ])
        })
        .collect();
    let title = if rows.is_empty() {
        " Θ̂ vs Θ: no estimates (non-adaptive controller) "
    } else {
        " Θ̂ vs Θ "
    };
    Table::new(
        rows,
        [
            Constraint::Length(4),
            Constraint::Length(10),
            Constraint::Length(10),
            Constraint::Length(10),
        ],
    )
    .header(
        Row::new(vec!["", "     θ̂", "  Θ (true)", "    error"])
            .style(Style::default().add_modifier(Modifier::BOLD)),
    )
    .block(
        Block::default()
            .borders(Borders::TOP | Borders::RIGHT)
            .title(title),
    )
}

fn chart<'a>(title: String, s: &'a Series, color: Color) -> Chart<'a> {
    let (x0, x1) = match (s.points.first(), s.points.last()) {
        (Some(a), Some(b)) if b.0 > a.0 => (a.0, b.0),
        (Some(a), _) => (a.0, a.0 + 1.0),
        _ => (0.0, 1.0),
    };
    let (_, hi) = s.y_range().unwrap_or((0.0, 1.0));
    let hi = if hi > 0.0 { hi * 1.05 } else { 1.0 };
    let ds = Dataset::default()
        .marker(Marker::Braille)
        .graph_type(GraphType::Line)
        .style(Style::default().fg(color))
        .data(&s.points);
    Chart::new(vec![ds])
        .block(Block::default().borders(Borders::TOP).title(title))
        .x_axis(
            Axis::default()
                .bounds([x0, x1])
                .labels([format!("{x0:.1}s"), format!("{x1:.1}s")]),
        )
        .y_axis(
            Axis::default()
                .bounds([0.0, hi])
                .labels(["0".to_string(), format!("{hi:.2e}")]),
        )
}

fn latency_rows(m: &Model) -> Vec<Row<'static>> {
    let row = |name: &str, last: Summary, cum: Summary| {
        Row::new(vec![
            name.to_string(),
            fmt_ns(last.p50),
            fmt_ns(last.p99),
            fmt_ns(cum.p50),
            fmt_ns(cum.p99),
            fmt_ns(cum.p999),
            fmt_ns(cum.max),
        ])
    };
    vec![
        row(
            "round trip",
            m.round_trip.last.summary(),
            m.round_trip.cum.summary(),
        ),
        row("compute", m.compute.last.summary(), m.compute.cum.summary()),
    ]
}

fn latency_table(m: &Model) -> Table<'static> {
    let w = Constraint::Length(9);
    Table::new(latency_rows(m), [Constraint::Length(10), w, w, w, w, w, w])
        .header(
            Row::new(vec!["", "1 s p50", "1 s p99", "p50", "p99", "p99.9", "max"])
                .style(Style::default().add_modifier(Modifier::BOLD)),
        )
        .block(Block::default().borders(Borders::TOP).title(format!(
            " latency: last second | cumulative (n={}) ",
            m.round_trip.cum.count()
        )))
}

fn tracking_line(m: &Model) -> Line<'static> {
    let Some(t) = &m.tel else {
        return Line::raw("tracking: no telemetry yet");
    };
    let td = (t.task_dim as usize).min(3);
    let task: f64 = t.task_err[..td].iter().map(|e| e * e).sum::<f64>().sqrt();
    let joint: f64 = t.joint_err().iter().map(|e| e * e).sum::<f64>().sqrt();
    Line::raw(format!(
        "tracking: ‖q_d−q‖ {} rad  ‖x_d−x‖ {task:.2e} m  w {:.3}  ‖Θ̂̇‖ {:.2e}{}",
        dash_if_absent(joint, 2),
        t.manipulability,
        t.theta_hat_dot_norm,
        param_text(t)
    ))
}

/// The last `hilo param set` and the values in use (declaration order; `hilo param
/// list` names them), or nothing for a law without tunables.
pub fn param_text(t: &hilo_wire::messages::TelemetryMsg) -> String {
    if t.n_params == 0 {
        return String::new();
    }
    let vals: Vec<String> = t.params().iter().map(|v| format!("{v}")).collect();
    match t.param_rev {
        0 => format!("  params [{}]", vals.join(", ")),
        rev => format!(
            "  params change #{rev} at cycle {}: [{}]",
            t.param_seq,
            vals.join(", ")
        ),
    }
}

/// `v` in scientific notation, or "–" when absent: NaN in the telemetry's `q_des` /
/// `joint_err` means the law has no joint reference (task-space laws).
fn dash_if_absent(v: f64, digits: usize) -> String {
    if v.is_nan() {
        "–".into()
    } else {
        format!("{v:.digits$e}")
    }
}

fn render_full(f: &mut Frame, m: &Model, now: u64, area: Rect) {
    let [head, status, track, middle, bottom, foot] = Layout::vertical([
        Constraint::Length(1),
        Constraint::Length(1),
        Constraint::Length(1),
        Constraint::Min(10),
        Constraint::Length(4),
        Constraint::Length(1),
    ])
    .areas(area);
    f.render_widget(Paragraph::new(header_line(m)), head);
    f.render_widget(Paragraph::new(status_spans(m, now)), status);
    f.render_widget(Paragraph::new(tracking_line(m)), track);

    let [left, right] =
        Layout::horizontal([Constraint::Length(38), Constraint::Min(20)]).areas(middle);
    f.render_widget(param_table(m), left);
    let [c1, c2] =
        Layout::vertical([Constraint::Percentage(50), Constraint::Percentage(50)]).areas(right);
    let has_estimates = m.tel.is_some_and(|t| t.n_theta > 0);
    if has_estimates {
        let rel = m.rel_err.last().map_or(f64::NAN, |p| p.1);
        let dot = m.theta_dot.last().map_or(f64::NAN, |p| p.1);
        f.render_widget(
            chart(format!(" ‖Θ̂−Θ‖/‖Θ‖ = {rel:.3e} "), &m.rel_err, Color::Cyan),
            c1,
        );
        f.render_widget(
            chart(format!(" ‖Θ̂̇‖ = {dot:.3e} "), &m.theta_dot, Color::Magenta),
            c2,
        );
    } else {
        let je = m.joint_err.last().map_or(f64::NAN, |p| p.1);
        let te = m.task_err.last().map_or(f64::NAN, |p| p.1);
        f.render_widget(
            chart(
                format!(" ‖q_d − q‖ = {} rad ", dash_if_absent(je, 3)),
                &m.joint_err,
                Color::Cyan,
            ),
            c1,
        );
        f.render_widget(
            chart(
                format!(" ‖x_d − x‖ = {te:.3e} m "),
                &m.task_err,
                Color::Magenta,
            ),
            c2,
        );
    }

    f.render_widget(latency_table(m), bottom);
    f.render_widget(
        Paragraph::new(Line::from(vec![Span::styled(
            " q quit  p pause  r reset stats  ? help",
            Style::default().fg(Color::DarkGray),
        )])),
        foot,
    );
}

fn render_compact(f: &mut Frame, m: &Model, now: u64, area: Rect) {
    let mut lines = vec![
        Line::styled(
            format!(
                "terminal {}x{} < {MIN_W}x{MIN_H}: compact view (enlarge for the table and charts)",
                area.width, area.height
            ),
            Style::default().fg(Color::Yellow),
        ),
        header_line(m),
        Line::raw(status_line(m, now)),
        Line::raw(format!(
            "plant {} · controller {} ago",
            age(m.plant_liveness(now)),
            age(m.controller_liveness(now))
        )),
    ];
    if let Some((_, rel)) = m.rel_err.last() {
        lines.push(Line::raw(format!("‖Θ̂−Θ‖/‖Θ‖ = {rel:.3e}")));
    }
    lines.push(Line::raw("q quit  p pause  r reset  ? help"));
    f.render_widget(Paragraph::new(lines).wrap(Wrap { trim: true }), area);
}

fn render_help(f: &mut Frame, area: Rect) {
    let w = area.width.min(52);
    let h = area.height.min(10);
    let r = Rect {
        x: area.x + (area.width - w) / 2,
        y: area.y + (area.height - h) / 2,
        width: w,
        height: h,
    };
    f.render_widget(Clear, r);
    f.render_widget(
        Paragraph::new(vec![
            Line::raw("q / Esc   quit (under `hilo run`: stop the run)"),
            Line::raw("p         pause / resume the display"),
            Line::raw("r         reset statistics and charts"),
            Line::raw("?         this help"),
            Line::raw(""),
            Line::raw("latency: monitor's own histograms, last 1 s"),
            Line::raw("and cumulative since start or reset"),
        ])
        .wrap(Wrap { trim: false })
        .block(Block::default().borders(Borders::ALL).title(" help ")),
        r,
    );
}

#[cfg(test)]
mod tests {
    use super::*;
    use hilo_wire::messages::{put_str, PlantInfoMsg, StateMsg, TelemetryMsg};
    use ratatui::backend::TestBackend;
    use ratatui::Terminal;

    fn text(t: &Terminal<TestBackend>) -> String {
        let buf = t.backend().buffer();
        let mut s = String::new();
        for y in 0..buf.area.height {
            for x in 0..buf.area.width {
                s.push_str(buf[(x, y)].symbol());
            }
            s.push('\n');
        }
        s
    }

    fn model(now: u64) -> Model {
        let mut m = Model::default();
        let mut info = PlantInfoMsg::zeroed();
        put_str(&mut info.robot, "planar4");
        put_str(&mut info.scenario, "adaptive-test");
        info.n_theta = 3;
        info.theta[..3].copy_from_slice(&[1.25, 2.5, -0.75]);
        info.task_dim = 2;
        info.rate_hz = 1000.0;
        info.planned_cycles = 4000;
        m.on_info(&info);
        let mut s = StateMsg::zeroed();
        s.run_id = 1;
        s.seq = 1000;
        s.t_sim = 1.0;
        s.prev_round_trip_ns = 42_000;
        m.on_state(&s, now - 3_000_000);
        let mut t = TelemetryMsg::zeroed();
        t.seq = 1000;
        t.t_sim = 1.0;
        t.n_theta = 3;
        t.task_dim = 2;
        t.theta_hat[..3].copy_from_slice(&[1.125, 2.75, -0.5]);
        m.on_telemetry(&t, 0);
        m.last_tel_rx = 0; // the controller has not been heard from
        m
    }

    #[test]
    fn a_parameter_change_shows_with_its_cycle() {
        let mut t = TelemetryMsg::zeroed();
        assert_eq!(param_text(&t), "", "a law without tunables shows nothing");
        t.set_params(&[100.0, 20.0]);
        assert_eq!(param_text(&t), "  params [100, 20]");
        (t.param_rev, t.param_seq) = (2, 1234);
        t.set_params(&[120.0, 20.0]);
        assert_eq!(
            param_text(&t),
            "  params change #2 at cycle 1234: [120, 20]"
        );
    }

    #[test]
    fn full_frame_shows_estimates_beside_truth_and_liveness() {
        let now = 10_000_000_000;
        let m = model(now);
        let mut term = Terminal::new(TestBackend::new(80, 24)).unwrap();
        term.draw(|f| render(f, &m, now)).unwrap();
        let s = text(&term);
        for want in [
            "planar4",
            "adaptive-test",
            "θ1",
            "θ3",
            "1.1250",
            "1.2500",
            "2.7500",
            "2.5000",
            "-0.5000",
            "-0.7500",
            "-10.00%",
            "+10.00%",
            "plant: alive 3ms",
            "controller: not seen",
            "round trip",
            "42.02µs",
            "tracking:",
            "25%",
        ] {
            assert!(s.contains(want), "missing `{want}` in\n{s}");
        }
        assert!(!s.contains("compact view"), "{s}");
        eprintln!("{s}");
    }

    #[test]
    fn stale_plant_small_terminal_and_help() {
        let now = 10_000_000_000;
        let mut m = model(now);
        m.last_state_rx = now - 2_000_000_000;
        let mut term = Terminal::new(TestBackend::new(60, 16)).unwrap();
        term.draw(|f| render(f, &m, now)).unwrap();
        let s = text(&term);
        assert!(s.contains("compact view"), "{s}");
        assert!(s.contains("60x16"), "{s}");
        m.help = true;
        let mut term = Terminal::new(TestBackend::new(80, 24)).unwrap();
        term.draw(|f| render(f, &m, now)).unwrap();
        let s = text(&term);
        assert!(s.contains("plant: STALE 2.0s"), "{s}");
        assert!(s.contains("pause / resume"), "{s}");
    }
}
