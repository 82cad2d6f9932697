//! The docs quote the loop's sizes and periods by symbol, as "`NAME` = VALUE [unit]";
//! every such quote must match the constant in the code, so the docs cannot drift
//! from it again. A quote of a symbol this test does not know fails too: add it below.

use std::time::Duration;

/// Docs that quote constants.
const DOCS: [&str; 3] = ["docs/design.md", "docs/loop.md", "docs/monitor.md"];

/// Every constant the docs may quote, in base units (a count, or nanoseconds).
fn constants() -> Vec<(&'static str, f64)> {
    let ns = |d: Duration| d.as_nanos() as f64;
    vec![
        ("MONITOR_BATCH", hilo_wire::messages::MONITOR_BATCH as f64),
        ("MAX_JOINTS", hilo_wire::messages::MAX_JOINTS as f64),
        ("MAX_PARAMS", hilo_wire::messages::MAX_PARAMS as f64),
        (
            "MAX_TELEMETRY_VALUES",
            hilo_wire::telemetry::MAX_TELEMETRY_VALUES as f64,
        ),
        (
            "MONITOR_FEED_BUFFER",
            hilo_wire::session::MONITOR_FEED_BUFFER as f64,
        ),
        (
            "MONITOR_FEED_SUBSCRIBERS",
            hilo_wire::session::MONITOR_FEED_SUBSCRIBERS as f64,
        ),
        ("MONITOR_BUFFER", hilo_wire::session::MONITOR_BUFFER as f64),
        (
            "MAX_SUBSCRIBERS",
            hilo_wire::session::MAX_SUBSCRIBERS as f64,
        ),
        (
            "LOOP_SUBSCRIBERS",
            hilo_wire::session::LOOP_SUBSCRIBERS as f64,
        ),
        (
            "MAX_LOOP_SUBSCRIBERS",
            hilo_wire::session::MAX_LOOP_SUBSCRIBERS as f64,
        ),
        ("MAX_PUBLISHERS", hilo_wire::session::MAX_PUBLISHERS as f64),
        ("MAX_TUNABLES", hilo_wire::params::MAX_TUNABLES as f64),
        ("RING_CAPACITY", plant::tap::RING_CAPACITY as f64),
        ("DRAIN_PERIOD", ns(plant::tap::DRAIN_PERIOD)),
        ("POLL_MIN", ns(monitor::live::POLL_MIN)),
        ("POLL_MAX", ns(monitor::live::POLL_MAX)),
        ("POLL_MAX_RECORDING", ns(monitor::live::POLL_MAX_RECORDING)),
    ]
}

/// One "`NAME` = VALUE [unit]" in a doc.
#[derive(Debug, PartialEq)]
struct Quote {
    name: String,
    value: f64,
    line: usize,
}

/// Scale of a unit word after the number (none: a plain count).
fn unit_scale(word: &str) -> Option<f64> {
    Some(match word {
        "Ki" => 1024.0,
        "Mi" => 1024.0 * 1024.0,
        "ns" => 1.0,
        "µs" | "us" => 1e3,
        "ms" => 1e6,
        "s" => 1e9,
        _ => return None,
    })
}

/// All quotes in `text`: a backticked upper-case symbol, ` = `, a number, a unit.
fn quotes(text: &str) -> Vec<Quote> {
    let mut out = Vec::new();
    // Lines are joined so a quote broken over two lines still reads.
    let flat: Vec<(usize, &str)> = text.lines().enumerate().collect();
    let joined: String = flat.iter().map(|(_, l)| format!("{l} ")).collect();
    let mut offsets = Vec::new();
    let mut acc = 0;
    for (_, l) in &flat {
        offsets.push(acc);
        acc += l.len() + 1;
    }
    let mut rest = joined.as_str();
    let mut base = 0;
    while let Some(start) = rest.find('`') {
        let after = &rest[start + 1..];
        let Some(end) = after.find('`') else { break };
        let name = &after[..end];
        let tail = &after[end + 1..];
        let advance = start + 1 + end + 1;
        let is_symbol = !name.is_empty()
            && name
                .bytes()
                .all(|b| b.is_ascii_uppercase() || b.is_ascii_digit() || b == b'_');
        if let (true, Some(v)) = (is_symbol, tail.strip_prefix(" = ")) {
            let mut words = v.split_whitespace();
            let number = words.next().unwrap_or("");
            let number = number.trim_end_matches([',', ';', ')', '.']);
            if let Ok(n) = number.parse::<f64>() {
                let unit = words
                    .next()
                    .map(|w| w.trim_end_matches([',', ';', ')', '.', ':']))
                    .and_then(unit_scale)
                    .unwrap_or(1.0);
                let pos = base + start;
                let line = offsets.iter().rposition(|&o| o <= pos).unwrap_or(0) + 1;
                out.push(Quote {
                    name: name.to_string(),
                    value: n * unit,
                    line,
                });
            }
        }
        base += advance;
        rest = &rest[advance..];
    }
    out
}

#[test]
fn the_quote_reader_reads_counts_sizes_and_durations() {
    let q = quotes("a `A` = 64 batches, `B_2` = 32 Ki slots\nand `C` =\n2 ms; `lower` = 3, `D`");
    let got: Vec<(&str, f64, usize)> = q
        .iter()
        .map(|q| (q.name.as_str(), q.value, q.line))
        .collect();
    assert_eq!(
        got,
        vec![("A", 64.0, 1), ("B_2", 32768.0, 1), ("C", 2e6, 2)]
    );
}

#[test]
fn every_constant_quoted_in_the_docs_matches_the_code() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let known = constants();
    let mut seen = 0;
    let mut wrong = Vec::new();
    for doc in DOCS {
        let text = std::fs::read_to_string(root.join(doc)).expect(doc);
        for q in quotes(&text) {
            seen += 1;
            match known.iter().find(|(n, _)| *n == q.name) {
                Some((_, v)) if (v - q.value).abs() <= 1e-9 * v.abs().max(1.0) => {}
                Some((_, v)) => wrong.push(format!(
                    "{doc}:{}: `{}` = {} in the docs, {v} in the code",
                    q.line, q.name, q.value
                )),
                None => wrong.push(format!(
                    "{doc}:{}: `{}` is not a constant this test knows",
                    q.line, q.name
                )),
            }
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
    // The docs quote the sizes the monitor feed depends on; a reader that finds
    // nothing would pass vacuously.
    assert!(seen >= 10, "only {seen} quotes found");
}
