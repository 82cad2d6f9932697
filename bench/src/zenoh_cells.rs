//! Same-run cells of the loop over Zenoh beside iceoryx2: the same plant and
//! controller, hybrid wait, lockstep and paced 1 kHz, once through shared memory and
//! once through the two `hilo-zenoh loop` gateways over TCP on loopback (each role in
//! its own local session, as on two machines). Zenoh's shared-memory transport is not
//! compiled in (the `zenoh` dependency has only `transport_tcp`), so there is no
//! Zenoh-SHM cell. Without the `hilo-zenoh` binary beside `hilo` the Zenoh cells say
//! "not built" and are not a failure.

use std::fmt::Write as _;
use std::path::Path;

use hilo_cli::WaitMode;
use shared::histogram::fmt_ns;

use crate::matrix::{CellResult, CellSpec, Controller, Mode};
use crate::{BenchArgs, Item};

/// What a Zenoh cell's transport is called in the report.
pub const TRANSPORT: &str = "zenoh-tcp";
pub const NOT_BUILT: &str =
    "not built: `cargo build --release -p hilo-zenoh` puts hilo-zenoh beside hilo";
pub const SHM_NOTE: &str =
    "Zenoh's shared-memory transport is not compiled in (feature off): TCP loopback only.";

/// Lockstep cycles of the pairs (a Zenoh round trip is ~100× iceoryx2's).
fn lockstep_cycles(a: &BenchArgs) -> u64 {
    if a.quick {
        2000
    } else {
        5000
    }
}

/// The four cells, interleaved: iceoryx2 and Zenoh lockstep, then paced 1 kHz. Not
/// pinned and no SCHED_FIFO: the gateways run unpinned beside the roles, and FIFO
/// roles spinning on both cores would starve them.
pub fn items(a: &BenchArgs, r: &Controller) -> Vec<Item> {
    let paced_s = if a.quick {
        3.0
    } else {
        a.cell_seconds.max(5.0)
    };
    let cell = |mode, zenoh| {
        Item::Cell(CellSpec {
            wait: WaitMode::Hybrid,
            mode,
            controller: r.clone(),
            monitors: 0,
            rt: false,
            seconds: paced_s,
            cycles: lockstep_cycles(a),
            soak: false,
            direct_feed: false,
            pair: None,
            zenoh,
        })
    };
    vec![
        cell(Mode::Lockstep, false),
        cell(Mode::Lockstep, true),
        cell(Mode::Paced(1000), false),
        cell(Mode::Paced(1000), true),
    ]
}

/// `hilo-zenoh` beside the bench's `hilo`, if built.
pub fn gateway_built(exe: &Path) -> bool {
    hilo_cli::transport::zenoh_exe_beside(exe).is_some()
}

/// The controller's own local session across the link.
pub fn controller_session(session: &str) -> String {
    format!("{session}z")
}

/// The roles' extra arguments across the link: (plant, controller). The controller's
/// `--session` is replaced by [`controller_session`] by the caller (clap takes it once).
pub fn role_args(session: &str, endpoint: &str) -> (Vec<String>, Vec<String>) {
    let link = format!("--link={session}");
    let plant = vec![
        "--transport=zenoh".into(),
        format!("--listen={endpoint}"),
        link.clone(),
    ];
    let controller = vec![
        "--transport=zenoh".into(),
        format!("--connect={endpoint}"),
        link,
    ];
    (plant, controller)
}

/// A loopback endpoint on a free port.
pub fn free_endpoint() -> Result<String, String> {
    let l = std::net::TcpListener::bind("127.0.0.1:0").map_err(|e| format!("no free port: {e}"))?;
    let port = l.local_addr().map_err(|e| e.to_string())?.port();
    Ok(format!("tcp/127.0.0.1:{port}"))
}

/// The iceoryx2 cell a Zenoh cell is compared with (same mode, same controller).
fn twin<'a>(cells: &'a [CellResult], z: &CellResult) -> Option<&'a CellResult> {
    cells.iter().find(|c| {
        c.transport != TRANSPORT
            && c.pair.is_none()
            && c.monitors == 0
            && !c.rt
            && c.wait == z.wait
            && c.mode == z.mode
            && c.rate_hz == z.rate_hz
            && c.scenario == z.scenario
    })
}

fn mode_label(c: &CellResult) -> String {
    if c.is_lockstep() {
        "lockstep".into()
    } else {
        format!("paced {} Hz", c.rate_hz)
    }
}

/// The report's section: round trip p50/p99 over iceoryx2 and Zenoh, same run.
pub fn markdown(cells: &[CellResult]) -> String {
    let mut m = String::new();
    let zs: Vec<&CellResult> = cells.iter().filter(|c| c.transport == TRANSPORT).collect();
    if zs.is_empty() {
        return m;
    }
    let _ = writeln!(m, "\n## The loop over Zenoh vs iceoryx2 (same run)\n");
    let _ = writeln!(
        m,
        "Round trip on the plant's clock (state published → torque received), hybrid wait, \
         no pinning. Zenoh: each role beside its `hilo-zenoh loop` gateway, TCP on loopback. {SHM_NOTE}\n"
    );
    let _ = writeln!(
        m,
        "| mode | iceoryx2 p50 | iceoryx2 p99 | Zenoh p50 | Zenoh p99 | Zenoh misses | load |\n|---|---|---|---|---|---|---|"
    );
    for z in zs {
        let i = twin(cells, z);
        let fig = |c: Option<&CellResult>, f: fn(&CellResult) -> u64| {
            c.map_or("—".to_string(), |c| fmt_ns(f(c)))
        };
        let zcol = |f: fn(&CellResult) -> u64| match &z.note {
            Some(n) => n.clone(),
            None => fmt_ns(f(z)),
        };
        let _ = writeln!(
            m,
            "| {} | {} | {} | {} | {} | {} | {:.2} |",
            mode_label(z),
            fig(i, |c| c.round_trip_ns.p50),
            fig(i, |c| c.round_trip_ns.p99),
            zcol(|c| c.round_trip_ns.p50),
            zcol(|c| c.round_trip_ns.p99),
            z.deadline_misses,
            z.load1
        );
    }
    m
}

/// Lines for the bench's closing summary on stdout.
pub fn summary_lines(cells: &[CellResult]) -> Vec<String> {
    cells
        .iter()
        .filter(|c| c.transport == TRANSPORT)
        .map(|z| {
            let i = twin(cells, z);
            let pair = |c: &CellResult| {
                format!(
                    "p50 {} p99 {}",
                    fmt_ns(c.round_trip_ns.p50),
                    fmt_ns(c.round_trip_ns.p99)
                )
            };
            format!(
                "  round trip {:<13} iceoryx2 {:<28} zenoh-tcp {}",
                mode_label(z),
                i.map_or("—".into(), pair),
                z.note.clone().unwrap_or_else(|| pair(z))
            )
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_controller_moves_to_its_own_session_and_both_share_the_link() {
        let (p, c) = role_args("bench1c2", "tcp/127.0.0.1:9");
        assert!(
            p.contains(&"--listen=tcp/127.0.0.1:9".into()) && p.contains(&"--link=bench1c2".into())
        );
        assert!(
            c.contains(&"--link=bench1c2".into())
                && c.contains(&"--connect=tcp/127.0.0.1:9".into())
        );
        assert_eq!(controller_session("bench1c2"), "bench1c2z");
    }

    #[test]
    fn a_zenoh_cell_is_shown_beside_its_iceoryx2_twin() {
        let mk = |t: &str, p50| CellResult {
            wait: "hybrid".into(),
            mode: "lockstep".into(),
            scenario: "fl-pd".into(),
            transport: t.into(),
            round_trip_ns: shared::histogram::Summary {
                p50,
                p99: 2 * p50,
                ..Default::default()
            },
            ..CellResult::default()
        };
        let cells = [mk("iceoryx2", 10_000), mk(TRANSPORT, 300_000)];
        let md = markdown(&cells);
        assert!(
            md.contains("| lockstep | 10.00µs | 20.00µs | 300.00µs | 600.00µs |"),
            "{md}"
        );
        let mut nb = mk(TRANSPORT, 0);
        nb.note = Some(NOT_BUILT.into());
        assert!(markdown(&[nb]).contains("not built"));
    }
}
