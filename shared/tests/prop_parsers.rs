//! Property tests: the scenario and parameter parsers never panic, whatever they are
//! fed, and every error they return is one line that names the file.

use hilo_model::params::{RobotKind, RobotParams};
use proptest::prelude::*;
use shared::scenario::Scenario;

/// Values a hand-written TOML file might contain, good and bad.
fn toml_value() -> impl Strategy<Value = String> {
    prop_oneof![
        any::<f64>().prop_map(|x| format!("{x:?}")),
        (-1e3f64..1e3).prop_map(|x| format!("{x}")),
        any::<i64>().prop_map(|x| x.to_string()),
        Just("nan".to_string()),
        Just("inf".to_string()),
        Just("-inf".to_string()),
        Just("true".to_string()),
        "\"[a-z0-9.\\-]{0,12}\"".prop_map(|s| s),
        prop::collection::vec(-10.0f64..10.0, 0..6).prop_map(|v| format!("{v:?}")),
        Just("[1, \"x\", 3, 4]".to_string()),
        Just("{ a = 1 }".to_string()),
    ]
}

fn key() -> impl Strategy<Value = &'static str> {
    prop::sample::select(vec![
        "rate_hz",
        "duration_s",
        "substeps",
        "lockstep",
        "deadline_fraction",
        "q",
        "qd",
        "kind",
        "kp",
        "kd",
        "name",
        "params",
        "offset",
        "amplitude",
        "omega",
        "hold_cycles",
        "safe",
        "damping",
        "torque_limit",
        "l",
        "lc",
        "m",
        "I",
        "bogus",
    ])
}

fn section() -> impl Strategy<Value = &'static str> {
    prop::sample::select(vec![
        "",
        "run",
        "robot",
        "initial",
        "controller",
        "trajectory",
        "fallback",
        "robot.params",
        "nonsense",
    ])
}

fn scenario_text() -> impl Strategy<Value = String> {
    prop::collection::vec((section(), key(), toml_value()), 0..8).prop_map(|entries| {
        let mut text = String::new();
        for (sec, k, v) in entries {
            if !sec.is_empty() {
                text.push_str(&format!("[{sec}]\n"));
            }
            text.push_str(&format!("{k} = {v}\n"));
        }
        text
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    #[test]
    fn scenario_parser_never_panics_and_errors_are_one_line(text in scenario_text()) {
        match Scenario::from_toml_str(&text, "prop.toml", None) {
            Ok(s) => {
                prop_assert!(s.run.rate_hz > 0.0 && s.run.rate_hz.is_finite());
                prop_assert!(s.run.duration_s > 0.0);
                prop_assert!(s.q0.iter().all(|x| x.is_finite()));
            }
            Err(e) => {
                let m = e.to_string();
                prop_assert!(!m.contains('\n'), "multi-line error: {m:?}");
                prop_assert!(m.starts_with("prop.toml") || m.contains("prop.toml") || m.contains("preset"), "{m}");
                prop_assert_eq!(e.exit_code(), 2);
            }
        }
    }

    #[test]
    fn arbitrary_bytes_never_panic_the_scenario_parser(text in "\\PC{0,200}") {
        let _ = Scenario::from_toml_str(&text, "junk.toml", None);
    }

    #[test]
    fn parameter_tables_validate_or_name_the_field(
        m in prop::collection::vec(prop_oneof![-5.0f64..5.0, Just(f64::NAN), Just(0.0)], 4),
        l in prop::collection::vec(prop_oneof![-2.0f64..3.0, Just(f64::INFINITY)], 4),
    ) {
        let text = format!("m = [{}]\nl = [{}]\n",
            m.iter().map(|x| format!("{x:?}")).collect::<Vec<_>>().join(", ").replace("NaN", "nan"),
            l.iter().map(|x| format!("{x:?}")).collect::<Vec<_>>().join(", "));
        let table: toml::Table = text.parse().unwrap();
        match RobotParams::from_table(RobotKind::Planar4, &table, "p.toml", "") {
            Ok(RobotParams::Planar4(p)) => {
                prop_assert!(p.m.iter().all(|x| *x > 0.0 && x.is_finite()));
                prop_assert!(p.l.iter().all(|x| *x > 0.0 && x.is_finite()));
                prop_assert!(p.lc.iter().zip(&p.l).all(|(c, l)| *c > 0.0 && c <= l));
            }
            Ok(_) => prop_assert!(false, "wrong robot"),
            Err(e) => {
                let s = e.to_string();
                prop_assert!(s.starts_with("p.toml: field `"), "{s}");
                prop_assert!(!s.contains('\n'));
            }
        }
    }
}
