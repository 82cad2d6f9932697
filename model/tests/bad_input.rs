//! Bad URDF input: each case is a one-line error naming the file, the element and the
//! reason.

use hilo_model::urdf::{self, UrdfError};

const FILE: &str = "bad.urdf";

fn link(name: &str) -> String {
    link_ixx(name, "0.01")
}

fn link_ixx(name: &str, ixx: &str) -> String {
    format!(
        r#"<link name="{name}"><inertial><origin xyz="0 0 0.1"/><mass value="1"/>
           <inertia ixx="{ixx}" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>"#
    )
}

fn joint(name: &str, kind: &str, parent: &str, child: &str, extra: &str) -> String {
    format!(
        r#"<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>
           <origin xyz="0 0 0.2"/><axis xyz="0 1 0"/>
           <limit lower="-1" upper="1" effort="10" velocity="2"/>{extra}</joint>"#
    )
}

/// A two-joint arm base → l1 → l2 with `mutate` applied to its text.
fn arm(j2_kind: &str, j2_extra: &str) -> String {
    format!(
        "<robot name=\"arm\"><link name=\"base\"/>{}{}{}{}</robot>",
        link("l1"),
        link("l2"),
        joint("j1", "revolute", "base", "l1", ""),
        joint("j2", j2_kind, "l1", "l2", j2_extra)
    )
}

fn err(text: &str, tip: Option<&str>) -> (UrdfError, String) {
    let e = urdf::from_str(text, FILE, tip).expect_err("must be rejected");
    let msg = e.to_string();
    assert!(!msg.contains('\n'), "one line: {msg}");
    assert!(msg.starts_with("bad.urdf: "), "names the file: {msg}");
    (e, msg)
}

#[test]
fn the_base_case_loads() {
    let m = urdf::from_str(&arm("revolute", ""), FILE, None).unwrap();
    assert_eq!(m.nv(), 2);
    assert_eq!(m.tip.name, "l2");
    assert_eq!(m.joints[1].limits.effort, 10.0);
}

#[test]
fn malformed_xml() {
    let (e, msg) = err("<robot name=\"x\"><link name=\"a\"></robot>", None);
    assert!(matches!(e, UrdfError::Xml { .. }), "{msg}");
    assert!(msg.contains("malformed XML"), "{msg}");
}

#[test]
fn chain_link_without_inertial_that_carries_others() {
    let text = arm("revolute", "").replacen(&link("l1"), r#"<link name="l1"/>"#, 1);
    let (e, msg) = err(&text, None);
    assert!(matches!(e, UrdfError::MissingInertial { .. }), "{msg}");
    assert!(
        msg.contains("link `l1`") && msg.contains("no <inertial>"),
        "{msg}"
    );
}

#[test]
fn massless_last_link() {
    let text = arm("revolute", "").replacen(
        &link("l2"),
        r#"<link name="l2"><inertial><mass value="0"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>"#,
        1,
    );
    let (e, msg) = err(&text, None);
    assert!(matches!(e, UrdfError::Massless { .. }), "{msg}");
    assert!(
        msg.contains("joint `j2`") && msg.contains("zero mass"),
        "{msg}"
    );
}

#[test]
fn non_positive_definite_inertia() {
    let text = arm("revolute", "").replacen(&link("l2"), &link_ixx("l2", "-0.01"), 1);
    let (e, msg) = err(&text, None);
    assert!(matches!(e, UrdfError::InertiaNotPositive { .. }), "{msg}");
    assert!(
        msg.contains("link `l2`") && msg.contains("not positive semi-definite"),
        "{msg}"
    );
}

#[test]
fn unknown_joint_types_on_the_chain() {
    for kind in ["planar", "floating", "spherical", "hinge"] {
        let (e, msg) = err(&arm(kind, ""), None);
        assert!(matches!(e, UrdfError::UnsupportedJoint { .. }), "{msg}");
        assert!(
            msg.contains("joint `j2`") && msg.contains(&format!("`{kind}`")),
            "{msg}"
        );
    }
}

#[test]
fn mimic_joint_on_the_chain() {
    let (e, msg) = err(&arm("revolute", r#"<mimic joint="j1"/>"#), None);
    assert!(matches!(e, UrdfError::Mimic { .. }), "{msg}");
    assert!(msg.contains("joint `j2`") && msg.contains("mimic"), "{msg}");
}

#[test]
fn tip_that_does_not_exist() {
    let (e, msg) = err(&arm("revolute", ""), Some("hand"));
    assert!(matches!(e, UrdfError::NoSuchTip { .. }), "{msg}");
    assert!(msg.contains("`hand` does not exist"), "{msg}");
}

#[test]
fn several_leaves_need_a_tip() {
    let text = arm("revolute", "").replace(
        "</robot>",
        &format!(
            "{}{}</robot>",
            link("l3"),
            joint("j3", "revolute", "l1", "l3", "")
        ),
    );
    let (e, msg) = err(&text, None);
    assert!(matches!(e, UrdfError::SeveralLeaves { .. }), "{msg}");
    assert!(msg.contains("l2") && msg.contains("l3"), "{msg}");
    // With a tip the other branch is locked and merged: still 2 joints.
    let m = urdf::from_str(&text, FILE, Some("l3")).unwrap();
    assert_eq!(m.joint_names(), ["j1", "j3"]);
    assert!(
        (m.joints[0].inertia.m - 2.0).abs() < 1e-15,
        "l2 merged into l1"
    );
}

#[test]
fn chain_longer_than_sixteen() {
    let mut body = String::from("<robot name=\"long\"><link name=\"l0\"/>");
    for i in 1..=17 {
        body += &link(&format!("l{i}"));
        body += &joint(
            &format!("j{i}"),
            "revolute",
            &format!("l{}", i - 1),
            &format!("l{i}"),
            "",
        );
    }
    body += "</robot>";
    let (e, msg) = err(&body, None);
    assert!(
        matches!(e, UrdfError::TooLong { n: 17, max: 16, .. }),
        "{msg}"
    );
    assert!(msg.contains("17 moving joints"), "{msg}");
}

#[test]
fn missing_physical_numbers_are_errors_not_defaults() {
    let no_limit = arm("revolute", "").replacen(
        r#"<limit lower="-1" upper="1" effort="10" velocity="2"/>"#,
        "",
        2,
    );
    let (_, msg) = err(&no_limit, None);
    assert!(
        msg.contains("joint `j1`") && msg.contains("needs <limit>"),
        "{msg}"
    );
    let no_lower = arm("prismatic", "").replace(r#"lower="-1" "#, "");
    let (_, msg) = err(&no_lower, None);
    assert!(msg.contains("missing attribute `lower`"), "{msg}");
    let no_mass = arm("revolute", "").replacen(r#"<mass value="1"/>"#, "<mass/>", 1);
    let (_, msg) = err(&no_mass, None);
    assert!(
        msg.contains("<mass>") && msg.contains("missing attribute `value`"),
        "{msg}"
    );
    let bad_number = arm("revolute", "").replacen(r#"izz="0.01""#, r#"izz="heavy""#, 1);
    let (_, msg) = err(&bad_number, None);
    assert!(
        msg.contains("<inertia>") && msg.contains("`heavy` is not a number"),
        "{msg}"
    );
    // A continuous joint needs no <limit>: no position limit, no velocity/effort limit.
    let cont = arm("continuous", "").replacen(
        r#"<limit lower="-1" upper="1" effort="10" velocity="2"/></joint>"#,
        "</joint>",
        2,
    );
    let text = cont.replacen(r#"type="revolute""#, r#"type="continuous""#, 1);
    let m = urdf::from_str(&text, FILE, None).unwrap();
    assert!(m
        .joints
        .iter()
        .all(|j| j.continuous && j.limits.upper == f64::INFINITY));
}

#[test]
fn unreadable_file() {
    let e = urdf::load_file("/nonexistent/robot.urdf", None).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.starts_with("/nonexistent/robot.urdf: cannot read"),
        "{msg}"
    );
}
