//! A lockstep run recorded by the monitor: exactly one state and one torque per cycle,
//! no gaps; the CSV export equals the recorded values; the histogram log holds every
//! cycle's round trip; `monitor plot` writes its figures.

mod common;
use common::*;
use std::collections::BTreeMap;
use std::time::Duration;

use monitor::hdrhistogram::serialization::interval_log::{IntervalLogIterator, LogEntry};
use monitor::hdrhistogram::serialization::Deserializer;
use monitor::hdrhistogram::Histogram;

const CYCLES: u64 = 3000;

#[test]
fn lockstep_recording_is_lossless_and_exports_exactly() {
    let s = session("rec");
    let dir = tmpdir("rec");
    let sum = dir.join("summary.json");
    let rec = dir.join("run.mcap");
    let hlog = dir.join("run.hlog");
    let (sum_s, rec_s, hlog_s) = (
        sum.display().to_string(),
        rec.display().to_string(),
        hlog.display().to_string(),
    );
    let out = run(
        &[
            "run",
            "--lockstep",
            "--headless",
            "--wait",
            "event",
            "--duration",
            "3",
            "--session",
            &s,
            "--summary",
            &sum_s,
            "--record",
            &rec_s,
            "--hlog",
            &hlog_s,
        ],
        Duration::from_secs(120),
    );
    assert!(out.status.success(), "{}", describe(&out));
    remove_session_files(&s);
    let summary = summary(&sum);
    assert_eq!(summary["cycles"], CYCLES, "{summary}");
    assert_eq!(summary["lost_samples"], 0, "{summary}");

    // --- read back with the mcap crate ---
    let bytes = std::fs::read(&rec).unwrap();
    let mut per_topic: BTreeMap<String, Vec<(u64, serde_json::Value)>> = BTreeMap::new();
    for m in monitor::mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        assert_eq!(m.channel.message_encoding, "json");
        let schema = m
            .channel
            .schema
            .as_ref()
            .expect("every channel has a schema");
        assert_eq!(schema.encoding, "jsonschema");
        let v: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
        per_topic
            .entry(m.channel.topic.clone())
            .or_default()
            .push((m.log_time, v));
    }
    assert!(
        !per_topic.contains_key("/gap"),
        "gaps recorded: {:?}",
        per_topic.get("/gap")
    );
    let seqs = |topic: &str| -> BTreeMap<u64, usize> {
        let mut c = BTreeMap::new();
        for (_, v) in &per_topic[topic] {
            *c.entry(v["seq"].as_u64().unwrap()).or_insert(0) += 1;
        }
        c
    };
    let states = seqs("/state");
    let torques = seqs("/torque");
    // Cycles 0..CYCLES, plus the final state (seq = CYCLES) that ends the run.
    for k in 0..=CYCLES {
        assert_eq!(states.get(&k), Some(&1), "state {k}");
    }
    assert_eq!(states.len() as u64, CYCLES + 1);
    for k in 0..CYCLES {
        assert_eq!(torques.get(&k), Some(&1), "torque {k}");
    }
    assert_eq!(torques.len() as u64, CYCLES);
    // The plant's tap hands the monitors the handshake state as it was answered, not
    // its re-sends, and the answer it took (not repeats of it).
    assert_eq!(states[&0], 1, "handshake state");
    assert_eq!(torques[&0], 1, "handshake torque");
    assert_eq!(seqs("/telemetry").len() as u64, CYCLES);
    assert_eq!(per_topic["/plant_info"].len(), 1);
    // Log time = the message's monotonic timestamp.
    for (t, v) in &per_topic["/state"] {
        assert_eq!(*t, v["t_pub_ns"].as_u64().unwrap());
    }
    for (t, v) in &per_topic["/torque"] {
        assert_eq!(*t, v["t_compute_end_ns"].as_u64().unwrap());
    }
    // The last recorded state is the plant's final one.
    let last = &per_topic["/state"].last().unwrap().1;
    assert_eq!(last["q"], summary["final_q"], "final q");

    // --- CSV export equals the recorded values ---
    let csv = dir.join("csv");
    let csv_s = csv.display().to_string();
    let out = run(
        &["monitor", "export", &rec_s, "--csv", &csv_s],
        Duration::from_secs(60),
    );
    assert!(out.status.success(), "{}", describe(&out));
    for (topic, msgs) in &per_topic {
        let name = topic.trim_start_matches('/');
        let text = std::fs::read_to_string(csv.join(format!("{name}.csv"))).unwrap();
        let mut lines = text.lines();
        let cols: Vec<&str> = lines.next().unwrap().split(',').collect();
        let rows: Vec<&str> = lines.collect();
        assert_eq!(rows.len(), msgs.len(), "{topic}: one row per message");
        for (row, (t, v)) in rows.iter().zip(msgs) {
            let cells: Vec<&str> = row.split(',').collect();
            assert_eq!(cells.len(), cols.len(), "{topic}: {row}");
            assert_eq!(cells[0].parse::<u64>().unwrap(), *t);
            let mut flat = Vec::new();
            monitor::export::flatten("", v, &mut flat);
            for (col, want) in flat {
                let i = cols.iter().position(|c| *c == col).unwrap();
                match (want.parse::<f64>(), cells[i].parse::<f64>()) {
                    (Ok(w), Ok(got)) => assert_eq!(got, w, "{topic} {col}"),
                    _ => assert_eq!(cells[i], want, "{topic} {col}"),
                }
            }
        }
    }
    let state_csv = std::fs::read_to_string(csv.join("state.csv")).unwrap();
    assert_eq!(state_csv.lines().count() - 1, per_topic["/state"].len());

    // --- histogram log: every cycle's round trip and compute time ---
    let text = std::fs::read(&hlog).unwrap();
    let mut rtt: Option<Histogram<u64>> = None;
    let mut comp: Option<Histogram<u64>> = None;
    let mut de = Deserializer::new();
    for e in IntervalLogIterator::new(&text) {
        if let LogEntry::Interval(h) = e.unwrap() {
            let decoded: Histogram<u64> = de
                .deserialize(&mut base64_decode(h.encoded_histogram()).as_slice())
                .unwrap();
            let slot = match h.tag().map(|t| t.as_str()) {
                Some("round_trip") => &mut rtt,
                Some("compute") => &mut comp,
                other => panic!("unexpected tag {other:?}"),
            };
            match slot {
                Some(acc) => acc.add(&decoded).unwrap(),
                None => *slot = Some(decoded),
            }
        }
    }
    let rtt = rtt.expect("round-trip intervals");
    let comp = comp.expect("compute intervals");
    assert_eq!(
        rtt.len(),
        summary["round_trip_ns"]["count"].as_u64().unwrap()
    );
    assert_eq!(comp.len(), summary["compute_ns"]["count"].as_u64().unwrap());
    assert_eq!(rtt.max(), summary["round_trip_ns"]["max"].as_u64().unwrap());

    // --- figures ---
    let png = dir.join("png");
    let png_s = png.display().to_string();
    let out = run(
        &["monitor", "plot", &rec_s, "--out", &png_s],
        Duration::from_secs(60),
    );
    assert!(out.status.success(), "{}", describe(&out));
    for f in [
        "task_path.png",
        "task_convergence.png",
        "joint_tracking.png",
        "joint_velocities.png",
        "manipulability.png",
        "latency.png",
    ] {
        let b = std::fs::read(png.join(f)).unwrap_or_else(|e| panic!("{f}: {e}"));
        assert_eq!(&b[1..4], b"PNG", "{f}");
        let w = u32::from_be_bytes(b[16..20].try_into().unwrap());
        let h = u32::from_be_bytes(b[20..24].try_into().unwrap());
        assert_eq!((w, h), (1024, 640), "{f}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

fn base64_decode(s: &str) -> Vec<u8> {
    const T: &[u8] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = Vec::new();
    let (mut acc, mut bits) = (0u32, 0);
    for c in s.bytes().filter(|c| *c != b'=') {
        let v = T.iter().position(|&t| t == c).expect("base64") as u32;
        acc = (acc << 6) | v;
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            out.push((acc >> bits) as u8);
            acc &= (1 << bits) - 1;
        }
    }
    out
}
