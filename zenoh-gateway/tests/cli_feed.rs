//! The `hilo-zenoh` binary refuses bad input with one line naming it, before it joins a
//! session or opens Zenoh. (Also what makes `cargo test --workspace` build the binary
//! that `hilo bridge zenoh` and `hilo monitor --zenoh` run: tests/zenoh_monitor.rs.)

use std::process::Command;

fn hilo_zenoh(args: &[&str]) -> (i32, String) {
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
fn bad_endpoints_and_sessions_are_one_line_errors() {
    let cases: [(&[&str], &str); 3] = [
        (
            &[
                "feed",
                "mirror",
                "--connect",
                "udp/127.0.0.1:1",
                "--session",
                "x",
            ],
            "udp/127.0.0.1:1",
        ),
        (
            &[
                "feed",
                "publish",
                "--session",
                "s",
                "--listen",
                "tcp/localhost:7447",
            ],
            "tcp/localhost:7447",
        ),
        (&["feed", "publish", "--session", "no spaces"], "no spaces"),
    ];
    for (args, named) in cases {
        let (code, err) = hilo_zenoh(args);
        assert_eq!(code, 1, "{args:?}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{args:?}: {err}");
        assert!(err.contains(named), "{args:?}: {err}");
    }
}
