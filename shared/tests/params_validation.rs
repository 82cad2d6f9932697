//! Parameter sets: presets, TOML overrides, and one test row per validation error.

use hilo_model::params::{Planar4Params, Quanser4Params, RobotKind, RobotParams};
use shared::error::HiloError;

fn table(src: &str) -> toml::Table {
    toml::from_str(src).expect("test TOML parses")
}

/// The error of `src` as an override of the robot's default preset (or as written,
/// if it names a preset itself).
fn err(kind: RobotKind, src: &str) -> String {
    let src = if src.contains("preset") {
        src.to_string()
    } else {
        format!("preset = \"{}\"\n{src}", kind.default_preset())
    };
    match RobotParams::from_table(kind, &table(&src), "p.toml", "robot.params.") {
        Ok(p) => panic!("expected an error for {src:?}, got {p:?}"),
        Err(e) => {
            assert_eq!(HiloError::from(e.clone()).exit_code(), 2);
            let s = e.to_string();
            assert!(!s.contains('\n'), "one line: {s}");
            assert!(
                s.starts_with("p.toml: field `robot.params."),
                "names file and field: {s}"
            );
            s
        }
    }
}

#[test]
fn every_planar4_validation_error_is_named() {
    use RobotKind::Planar4 as P;
    let cases: &[(&str, &str)] = &[
        ("bogus = 1", "field `robot.params.bogus`: unknown key"),
        ("m = [1, 2, 3]", "field `robot.params.m`: expected an array of 4 numbers, found 3 elements"),
        ("m = [1, 2, 3, 4, 5]", "found 5 elements"),
        ("m = 3.0", "field `robot.params.m`: expected an array of 4 numbers, found float"),
        ("m = [1, 2, \"x\", 4]", "field `robot.params.m[2]`: expected a number, found string"),
        ("l = [1, 2, true, 4]", "field `robot.params.l[2]`: expected a number, found boolean"),
        ("m = [1, 2, nan, 4]", "field `robot.params.m[2]`: must be a finite number, got NaN"),
        ("I = [1, 2, 3, inf]", "field `robot.params.I[3]`: must be a finite number, got inf"),
        ("m = [1, 0, 3, 4]", "field `robot.params.m[1]`: mass of link 2 must be > 0, got 0"),
        ("m = [1, 2, -3, 4]", "field `robot.params.m[2]`: mass of link 3 must be > 0, got -3"),
        ("I = [0.1, 0.1, 0.1, -0.1]", "field `robot.params.I[3]`: moment of inertia of link 4 must be > 0"),
        ("l = [1, -1, 1, 1]", "field `robot.params.l[1]`: length of link 2 must be > 0"),
        ("lc = [0.5, 0, 0.5, 0.5]", "field `robot.params.lc[1]`: centre-of-mass distance of link 2 must be > 0"),
        ("lc = [0.5, 0.5, 0.5, 2.0]", "field `robot.params.lc[3]`: centre-of-mass distance of link 4 must satisfy 0 < lc <= l = 0.92, got 2"),
        ("preset = \"table-9\"", "field `robot.params.preset`: unknown planar4 preset `table-9` (known: table-2.1, table-2.2, table-2.3, table-2.4)"),
        ("preset = 3", "field `robot.params.preset`: expected a preset name (string), found integer"),
    ];
    for (src, want) in cases {
        let got = err(P, src);
        assert!(
            got.contains(want),
            "input {src:?}\n  got:  {got}\n  want: {want}"
        );
    }
}

#[test]
fn every_quanser4_validation_error_is_named() {
    use RobotKind::Quanser4 as Q;
    let cases: &[(&str, &str)] = &[
        ("lambda4 = 1", "field `robot.params.lambda4`: unknown key"),
        ("m_l = 1", "field `robot.params.m_l`: unknown key"),
        ("m1 = \"heavy\"", "field `robot.params.m1`: expected a number, found string"),
        ("m2 = [1]", "field `robot.params.m2`: expected a number, found array"),
        ("m3 = nan", "field `robot.params.m3`: must be a finite number"),
        ("m_L = 0", "field `robot.params.m_L`: payload mass must be > 0, got 0"),
        ("m4 = -1", "field `robot.params.m4`: mass must be > 0"),
        ("I1A = 0", "field `robot.params.I1A`: moment of inertia must be > 0"),
        ("I4L = -1e-3", "field `robot.params.I4L`: moment of inertia must be > 0"),
        ("lambda1 = 0", "field `robot.params.lambda1`: base height must be > 0"),
        ("lambda2 = -0.3", "field `robot.params.lambda2`: upper-arm length must be > 0"),
        ("lambda3 = -inf", "field `robot.params.lambda3`: must be a finite number"),
        ("lambda_c1 = 0.2", "field `robot.params.lambda_c1`: centre-of-mass distance must satisfy 0 < lambda_c1 <= lambda1 = 0.14, got 0.2"),
        ("lambda_c2 = 0.5", "field `robot.params.lambda_c2`: centre-of-mass distance must satisfy 0 < lambda_c2 <= lambda2 = 0.35"),
        ("lambda_c3 = 0.3", "field `robot.params.lambda_c3`: centre-of-mass distance must satisfy 0 < lambda_c3 <= lambda3 = 0.25"),
        ("lambda3 = 0.04", "field `robot.params.lambda_c3`: centre-of-mass distance must satisfy 0 < lambda_c3 <= lambda3 = 0.04"),
        ("lambda_c4 = 0.26", "field `robot.params.lambda_c4`: centre-of-mass distance must satisfy 0 < lambda_c4 <= lambda3 = 0.25"),
        ("lambda_c4 = 0", "field `robot.params.lambda_c4`: centre-of-mass distance must be > 0"),
        ("preset = \"table-2.1\"", "field `robot.params.preset`: unknown quanser4 preset `table-2.1` (known: qarm, default)"),
    ];
    for (src, want) in cases {
        let got = err(Q, src);
        assert!(
            got.contains(want),
            "input {src:?}\n  got:  {got}\n  want: {want}"
        );
    }
}

#[test]
fn presets_are_the_seed_tables_with_lc_half_l() {
    let t21 = Planar4Params::preset("table-2.1").unwrap();
    assert_eq!(t21.l, [1.05, 0.96, 0.94, 0.92]);
    assert_eq!(t21.m, [3.0, 1.75, 1.02, 0.98]);
    assert_eq!(t21.inertia, [0.12, 0.07, 0.04, 0.03]);
    assert_eq!(t21.lc, [0.525, 0.48, 0.47, 0.46]);
    let t22 = Planar4Params::preset("table-2.2").unwrap();
    assert_eq!(t22.inertia, [0.12, 0.17, 0.15, 0.19]);
    let t23 = Planar4Params::preset("table-2.3").unwrap();
    assert_eq!(t23.l, [1.08, 0.98, 0.94, 0.92]);
    assert_eq!(t23.m, [3.12, 1.85, 1.02, 0.98]);
    let t24 = Planar4Params::preset("table-2.4").unwrap();
    assert_eq!(t24.inertia, [0.12, 0.17, 0.14, 0.19]);
    assert_eq!(t24.l, t22.l);
    for kind in [RobotKind::Planar4, RobotKind::Quanser4] {
        for name in kind.presets() {
            let p = RobotParams::load(kind, name).unwrap();
            assert_eq!(p.kind(), kind);
            p.validate("preset").unwrap();
        }
    }
    assert_eq!(
        RobotParams::load(RobotKind::Quanser4, "default").unwrap(),
        RobotParams::Quanser4(Quanser4Params::default())
    );
}

#[test]
fn overrides_start_from_a_preset() {
    let p = RobotParams::from_table(
        RobotKind::Planar4,
        &table("preset = \"table-2.3\"\nm = [1, 2, 3, 4]"),
        "f",
        "",
    )
    .unwrap();
    let RobotParams::Planar4(p) = p else { panic!() };
    assert_eq!(p.m, [1.0, 2.0, 3.0, 4.0]);
    assert_eq!(p.l, Planar4Params::preset("table-2.3").unwrap().l);
    // l without lc: lc follows l/2; l with lc: as given.
    let RobotParams::Planar4(p) = RobotParams::from_table(
        RobotKind::Planar4,
        &table("preset = \"table-2.1\"\nl = [2, 2, 2, 2]"),
        "f",
        "",
    )
    .unwrap() else {
        panic!()
    };
    assert_eq!(p.lc, [1.0; 4]);
    assert_eq!(p.m, Planar4Params::default().m, "the rest is table-2.1");
    let RobotParams::Planar4(p) = RobotParams::from_table(
        RobotKind::Planar4,
        &table("preset = \"table-2.2\"\nl = [2, 2, 2, 2]\nlc = [0.5, 1, 1.5, 2]"),
        "f",
        "",
    )
    .unwrap() else {
        panic!()
    };
    assert_eq!(p.lc, [0.5, 1.0, 1.5, 2.0]);
    let RobotParams::Quanser4(q) = RobotParams::from_table(
        RobotKind::Quanser4,
        &table("preset = \"qarm\"\nm_L = 0.5\nI4A = 1e-4"),
        "f",
        "",
    )
    .unwrap() else {
        panic!()
    };
    assert_eq!(q.m_l, 0.5);
    assert_eq!(q.i4a, 1e-4);
    assert_eq!(q.lambda2, 0.35);
}

#[test]
fn load_reads_files_and_names_unknown_presets() {
    let dir = std::env::temp_dir().join(format!("hilo-params-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let good = dir.join("good.toml");
    std::fs::write(&good, "preset = \"table-2.2\"\nlc = [0.4, 0.5, 0.2, 0.4]\n").unwrap();
    let RobotParams::Planar4(p) =
        RobotParams::load(RobotKind::Planar4, good.to_str().unwrap()).unwrap()
    else {
        panic!()
    };
    assert_eq!(p.lc, [0.4, 0.5, 0.2, 0.4]);

    let bad = dir.join("bad.toml");
    std::fs::write(&bad, "preset = \"table-2.1\"\nm = [1, 2, 3, -4]\n").unwrap();
    let e = RobotParams::load(RobotKind::Planar4, bad.to_str().unwrap())
        .unwrap_err()
        .to_string();
    assert_eq!(
        e,
        format!(
            "{}: field `m[3]`: mass of link 4 must be > 0, got -4",
            bad.display()
        )
    );

    let syntax = dir.join("syntax.toml");
    std::fs::write(&syntax, "m = [1, 2\n").unwrap();
    let e = RobotParams::load(RobotKind::Planar4, syntax.to_str().unwrap()).unwrap_err();
    assert!(
        e.to_string().contains("not valid TOML") && !e.to_string().contains('\n'),
        "{e}"
    );

    let missing = dir.join("missing.toml");
    let e = RobotParams::load(RobotKind::Planar4, missing.to_str().unwrap())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("missing.toml") && e.contains("cannot read"),
        "{e}"
    );

    let e = HiloError::from(RobotParams::load(RobotKind::Planar4, "table-9").unwrap_err());
    assert_eq!(e.exit_code(), 2);
    assert_eq!(
        e.to_string(),
        "unknown planar4 parameter preset `table-9` (known: table-2.1, table-2.2, table-2.3, table-2.4; or a path to a .toml file)"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn robot_kind_parses_and_names_unknown_robots() {
    assert_eq!("planar4".parse::<RobotKind>().unwrap(), RobotKind::Planar4);
    assert_eq!(
        "quanser4".parse::<RobotKind>().unwrap().as_str(),
        "quanser4"
    );
    let e = "puma560".parse::<RobotKind>().unwrap_err();
    assert_eq!(
        HiloError::from(e),
        HiloError::Usage("unknown robot `puma560` (expected planar4 or quanser4)".into())
    );
}

#[test]
fn params_round_trip_through_serde_with_seed_names() {
    let q = Quanser4Params::default();
    let s = toml::to_string(&q).unwrap();
    assert!(
        s.contains("m_L = ") && s.contains("I4A = ") && s.contains("lambda_c4 = "),
        "{s}"
    );
    let back: Quanser4Params = toml::from_str(&s).unwrap();
    assert_eq!(back, q);
    let p = Planar4Params::default();
    let s = toml::to_string(&p).unwrap();
    assert!(s.contains("I = ["), "{s}");
    // The serialised form is itself a valid parameter file.
    let RobotParams::Planar4(again) =
        RobotParams::from_table(RobotKind::Planar4, &table(&s), "f", "").unwrap()
    else {
        panic!()
    };
    assert_eq!(again, p);
}

/// A file that names no preset is the whole model: each field it forgets is named,
/// never filled in from a seed table.
#[test]
fn without_a_preset_every_field_is_required() {
    let planar =
        "l = [1, 1, 1, 1]\nlc = [0.5, 0.5, 0.5, 0.5]\nm = [2, 2, 2, 2]\nI = [0.1, 0.1, 0.1, 0.1]";
    let RobotParams::Planar4(p) =
        RobotParams::from_table(RobotKind::Planar4, &table(planar), "arm.toml", "").unwrap()
    else {
        panic!()
    };
    assert_eq!(
        (p.l, p.lc, p.m, p.inertia),
        ([1.0; 4], [0.5; 4], [2.0; 4], [0.1; 4])
    );
    for key in ["l", "lc", "m", "I"] {
        let src: Vec<&str> = planar
            .lines()
            .filter(|l| !l.starts_with(&format!("{key} ")))
            .collect();
        let e =
            RobotParams::from_table(RobotKind::Planar4, &table(&src.join("\n")), "arm.toml", "")
                .unwrap_err();
        assert_eq!(
            e.to_string(),
            format!(
                "arm.toml: field `{key}`: missing (no preset given, so every field is required)"
            )
        );
        assert_eq!(HiloError::from(e).exit_code(), 2);
    }
    // A misspelt field reads as misspelt, not as a missing one.
    let e = RobotParams::from_table(RobotKind::Planar4, &table("inertia = 1"), "arm.toml", "")
        .unwrap_err();
    assert!(
        e.to_string()
            .starts_with("arm.toml: field `inertia`: unknown key"),
        "{e}"
    );

    // quanser4: the serialised preset is a complete file; drop one field at a time.
    let full = toml::to_string(&Quanser4Params::default()).unwrap();
    let RobotParams::Quanser4(q) = RobotParams::from_table(
        RobotKind::Quanser4,
        &table(&full),
        "q.toml",
        "robot.params.",
    )
    .unwrap() else {
        panic!()
    };
    assert_eq!(q, Quanser4Params::default());
    for line in full.lines() {
        let key = line.split(" = ").next().unwrap();
        let src: Vec<&str> = full.lines().filter(|l| *l != line).collect();
        let e = RobotParams::from_table(
            RobotKind::Quanser4,
            &table(&src.join("\n")),
            "q.toml",
            "robot.params.",
        )
        .unwrap_err();
        assert_eq!(
            e.to_string(),
            format!("q.toml: field `robot.params.{key}`: missing (no preset given, so every field is required)")
        );
    }
}

#[test]
fn with_a_preset_any_subset_may_be_overridden() {
    for kind in [RobotKind::Planar4, RobotKind::Quanser4] {
        for name in kind.presets() {
            let p = RobotParams::from_table(kind, &table(&format!("preset = \"{name}\"")), "f", "")
                .unwrap();
            assert_eq!(p, RobotParams::preset(kind, name).unwrap());
        }
    }
    let RobotParams::Quanser4(q) = RobotParams::from_table(
        RobotKind::Quanser4,
        &table("preset = \"qarm\"\nm1 = 2.0"),
        "f",
        "",
    )
    .unwrap() else {
        panic!()
    };
    assert_eq!((q.m1, q.m2), (2.0, Quanser4Params::default().m2));
}
