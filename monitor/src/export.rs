//! `monitor export FILE.mcap --csv DIR`: one CSV per channel (`state.csv`,
//! `torque.csv`, `telemetry.csv`, `stats.csv`, `plant_info.csv`, `gap.csv`).
//!
//! Columns: `log_time_ns`, then the record's fields flattened — arrays as `q_0, q_1, …`,
//! objects as `hist_round_trip_p99` — in the order they first appear. Numbers are
//! written exactly as in the recording's JSON (shortest round-trip form), so a CSV value
//! parses back to the very recorded value; `null` (a non-finite float) is an empty cell.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};

use serde_json::Value;

use shared::error::{HiloError, Result};

use crate::recording::read_raw;

/// Flatten a JSON value into (column, cell) pairs.
pub fn flatten(prefix: &str, v: &Value, out: &mut Vec<(String, String)>) {
    let join = |k: &str| {
        if prefix.is_empty() {
            k.to_string()
        } else {
            format!("{prefix}_{k}")
        }
    };
    match v {
        Value::Object(m) => {
            for (k, x) in m {
                flatten(&join(k), x, out);
            }
        }
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                flatten(&join(&i.to_string()), x, out);
            }
        }
        Value::Null => out.push((prefix.to_string(), String::new())),
        Value::String(s) => out.push((prefix.to_string(), csv_quote(s))),
        Value::Bool(b) => out.push((prefix.to_string(), b.to_string())),
        Value::Number(n) => out.push((prefix.to_string(), n.to_string())),
    }
}

fn csv_quote(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// Column names in order of first appearance, and the rows (column → cell).
type Table = (Vec<String>, Vec<BTreeMap<String, String>>);

/// Write the CSVs; returns the files written.
pub fn export_csv(file: &Path, dir: &Path) -> Result<Vec<PathBuf>> {
    let (raw, _) = read_raw(file)?;
    std::fs::create_dir_all(dir).map_err(|source| HiloError::File {
        path: dir.to_path_buf(),
        action: "cannot create folder",
        source,
    })?;
    // topic → rows of (column, cell); the column order is that of first appearance.
    let mut tables: BTreeMap<String, Table> = BTreeMap::new();
    for m in &raw {
        let mut cells = vec![("log_time_ns".to_string(), m.log_time.to_string())];
        flatten("", &m.json, &mut cells);
        let (cols, rows) = tables.entry(m.topic.clone()).or_default();
        for (c, _) in &cells {
            if !cols.contains(c) {
                cols.push(c.clone());
            }
        }
        rows.push(cells.into_iter().collect());
    }
    let mut written = Vec::new();
    for (topic, (cols, rows)) in tables {
        let name = topic.trim_start_matches('/').replace('/', "_");
        let path = dir.join(format!("{name}.csv"));
        let ioerr = |source| HiloError::File {
            path: path.clone(),
            action: "cannot write CSV",
            source,
        };
        let f = std::fs::File::create(&path).map_err(ioerr)?;
        let mut w = std::io::BufWriter::new(f);
        writeln!(w, "{}", cols.join(",")).map_err(ioerr)?;
        for r in &rows {
            let line: Vec<&str> = cols
                .iter()
                .map(|c| r.get(c).map_or("", String::as_str))
                .collect();
            writeln!(w, "{}", line.join(",")).map_err(ioerr)?;
        }
        w.flush().map_err(ioerr)?;
        written.push(path);
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flattening_names_arrays_and_objects() {
        let v: Value = serde_json::json!({"seq": 3, "q": [0.5, -1e-17], "h": {"p99": 7}, "s": "a,b", "n": null});
        let mut out = Vec::new();
        flatten("", &v, &mut out);
        let m: BTreeMap<_, _> = out.into_iter().collect();
        assert_eq!(m["seq"], "3");
        assert_eq!(m["q_0"], "0.5");
        assert_eq!(m["q_1"].parse::<f64>().unwrap(), -1e-17);
        assert_eq!(m["h_p99"], "7");
        assert_eq!(m["s"], "\"a,b\"");
        assert_eq!(m["n"], "");
    }
}
