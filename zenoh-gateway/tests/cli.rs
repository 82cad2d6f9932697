//! `hilo-zenoh loop`'s bad input: one line naming the flag and why, exit 2, nothing
//! started. (Being an integration test, this also makes `cargo test --workspace`
//! build the `hilo-zenoh` binary that the root crate's tests/zenoh_loop.rs runs.)

use std::process::Command;

fn gateway(args: &[&str]) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_hilo-zenoh"))
        .args(args)
        .output()
        .expect("run hilo-zenoh");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn a_bad_endpoint_is_one_line_naming_it() {
    let (code, err) = gateway(&["loop", "--role", "plant", "--listen", "udp/127.0.0.1:9"]);
    assert_eq!(code, 2, "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(
        err.contains("udp/127.0.0.1:9") && err.contains("only tcp"),
        "{err}"
    );
}

#[test]
fn a_bad_link_name_is_refused() {
    let (code, err) = gateway(&[
        "loop",
        "--role",
        "controller",
        "--link",
        "a/b",
        "--connect",
        "tcp/127.0.0.1:9",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--link a/b"), "{err}");
}

#[test]
fn listen_and_connect_exclude_each_other() {
    let (code, err) = gateway(&[
        "loop",
        "--role",
        "plant",
        "--listen",
        "tcp/127.0.0.1:9",
        "--connect",
        "tcp/127.0.0.1:9",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("cannot be used with"), "{err}");
}
