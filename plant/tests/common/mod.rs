//! What the offline-tool tests share: run `plant dynamics` on some input, read arrays.
#![allow(dead_code)]

use std::io::Write;
use std::process::{Command, Output, Stdio};

pub fn plant() -> Command {
    Command::new(env!("CARGO_BIN_EXE_plant"))
}

/// `plant dynamics ARGS` with `stdin` as its input.
pub fn dynamics(args: &[&str], stdin: &str) -> Output {
    let mut child = plant()
        .arg("dynamics")
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn plant");
    child
        .stdin
        .take()
        .unwrap()
        .write_all(stdin.as_bytes())
        .unwrap();
    child.wait_with_output().unwrap()
}

/// The numbers of array `key` of a JSON object.
pub fn nums(v: &serde_json::Value, key: &str) -> Vec<f64> {
    v[key]
        .as_array()
        .unwrap_or_else(|| panic!("missing {key}"))
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}
