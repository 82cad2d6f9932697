//! `hilo-zenoh`'s bad input, `loop` and `feed`: one line naming the flag and why, a
//! non-zero exit, nothing started. (Being an integration test, this also makes `cargo
//! test --workspace` build the `hilo-zenoh` binary that the root crate's
//! tests/zenoh_loop.rs and tests/zenoh_monitor.rs run.)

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
fn a_bad_endpoint_is_one_line_naming_it() {
    let (code, err) = hilo_zenoh(&["loop", "--role", "plant", "--listen", "udp/127.0.0.1:9"]);
    assert_eq!(code, 2, "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(
        err.contains("udp/127.0.0.1:9") && err.contains("only tcp"),
        "{err}"
    );
}

#[test]
fn a_bad_link_name_is_refused() {
    let (code, err) = hilo_zenoh(&[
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
    let (code, err) = hilo_zenoh(&[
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

#[test]
fn the_feed_names_a_bad_endpoint_or_session_in_one_line() {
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
