//! The seed robots (planar4, quanser4) written as URDF from their physical parameters,
//! so the generic algorithms can be checked against the closed forms and any tool that
//! reads URDF can show them.
//!
//! Frames:
//! * planar4 lives in the seed's plane with gravity along the seed's −y. A URDF's
//!   gravity is −z of the root, so the root link `world` carries the seed frame `base`
//!   through a fixed joint with rpy (π/2, 0, 0): seed x = root x, seed y = root z, the
//!   joint axes (seed +z) point along root −y. A closed-form (x, y) is root (x, z).
//! * quanser4 is already z-up with gravity −z: the root link `base` is the seed frame.
//!
//! Both chains use `continuous` joints: the closed forms have no position limits (the
//! QArm's are kept beside its parameters and are not part of the dynamics).

use std::fmt::Write;

use crate::params::RobotParams;

/// Name of the tip link of [`planar4_urdf`] (the end effector, (l4, 0, 0) of link 4).
pub const PLANAR4_TIP: &str = "tip";
/// Name of the tip link of [`quanser4_urdf`] (the payload point, (0, 0, −λ3) of link 4).
pub const QUANSER4_TIP: &str = "payload";

/// planar4 parameters: link lengths, CoM distances from the proximal joint, masses,
/// moments of inertia about the CoM (same meaning as the closed form's).
#[derive(Clone, Debug, PartialEq)]
pub struct Planar4Urdf {
    pub l: [f64; 4],
    pub lc: [f64; 4],
    pub m: [f64; 4],
    pub inertia: [f64; 4],
}

/// quanser4 parameters (same symbols as the closed form's).
#[derive(Clone, Debug, PartialEq)]
pub struct Quanser4Urdf {
    pub lambda1: f64,
    pub lambda_c1: f64,
    pub lambda2: f64,
    pub lambda_c2: f64,
    pub lambda3: f64,
    pub lambda_c3: f64,
    pub lambda_c4: f64,
    pub m1: f64,
    pub m2: f64,
    pub m3: f64,
    pub m4: f64,
    pub m_l: f64,
    pub i1a: f64,
    pub i2a: f64,
    pub i2l: f64,
    pub i3a: f64,
    pub i3l: f64,
    pub i4a: f64,
    pub i4l: f64,
}

fn link(out: &mut String, name: &str, mass: f64, com: [f64; 3], diag: [f64; 3]) {
    // `{}` of an f64 is the shortest text that parses back to the same number.
    let _ = writeln!(
        out,
        "  <link name=\"{name}\">\n    <inertial>\n      <origin xyz=\"{} {} {}\" rpy=\"0 0 0\"/>\n      \
         <mass value=\"{mass}\"/>\n      <inertia ixx=\"{}\" ixy=\"0\" ixz=\"0\" iyy=\"{}\" iyz=\"0\" izz=\"{}\"/>\n    \
         </inertial>\n  </link>",
        com[0], com[1], com[2], diag[0], diag[1], diag[2]
    );
}

// One URDF <joint> element: its eight fields are the arguments.
#[allow(clippy::too_many_arguments)]
fn joint(
    out: &mut String,
    name: &str,
    kind: &str,
    parent: &str,
    child: &str,
    xyz: [f64; 3],
    rpy: &str,
    axis: &str,
) {
    let _ = writeln!(
        out,
        "  <joint name=\"{name}\" type=\"{kind}\">\n    <parent link=\"{parent}\"/>\n    <child link=\"{child}\"/>\n    \
         <origin xyz=\"{} {} {}\" rpy=\"{rpy}\"/>{}\n  </joint>",
        xyz[0],
        xyz[1],
        xyz[2],
        if axis.is_empty() {
            String::new()
        } else {
            format!("\n    <axis xyz=\"{axis}\"/>")
        }
    );
}

/// The planar arm as URDF (`name` is the robot name, e.g. the preset).
pub fn planar4_urdf(p: &Planar4Urdf, name: &str) -> String {
    let mut out = format!(
        "<?xml version=\"1.0\"?>\n<!-- planar4 (seed 001) {name}, written by hilo model urdf. The fixed joint \
         world_to_base turns the seed's plane upright: seed (x, y, z) = root (x, z, -y), so \
         gravity -z of the root is the seed's -y. -->\n<robot name=\"planar4-{name}\">\n  <link name=\"world\"/>\n  \
         <link name=\"base\"/>\n"
    );
    joint(
        &mut out,
        "world_to_base",
        "fixed",
        "world",
        "base",
        [0.0; 3],
        "1.5707963267948966 0 0",
        "",
    );
    for i in 0..4 {
        let li = format!("link{}", i + 1);
        link(
            &mut out,
            &li,
            p.m[i],
            [p.lc[i], 0.0, 0.0],
            [p.inertia[i]; 3],
        );
        let parent = if i == 0 {
            "base".to_string()
        } else {
            format!("link{i}")
        };
        let at = if i == 0 { 0.0 } else { p.l[i - 1] };
        joint(
            &mut out,
            &format!("joint{}", i + 1),
            "continuous",
            &parent,
            &li,
            [at, 0.0, 0.0],
            "0 0 0",
            "0 0 1",
        );
    }
    let _ = writeln!(out, "  <link name=\"{PLANAR4_TIP}\"/>");
    joint(
        &mut out,
        "tip_joint",
        "fixed",
        "link4",
        PLANAR4_TIP,
        [p.l[3], 0.0, 0.0],
        "0 0 0",
        "",
    );
    out.push_str("</robot>\n");
    out
}

/// The Quanser arm as URDF: the physical chain of the closed form (waist about z,
/// shoulder and elbow about y, wrist roll about the forearm's −z), the payload a point
/// mass m_L at the tip.
pub fn quanser4_urdf(p: &Quanser4Urdf, name: &str) -> String {
    let mut out = format!(
        "<?xml version=\"1.0\"?>\n<!-- quanser4 (seed 000) {name}, written by hilo model urdf. z up, gravity -z. \
         -->\n<robot name=\"quanser4-{name}\">\n  <link name=\"base\"/>\n"
    );
    link(
        &mut out,
        "link1",
        p.m1,
        [0.0, 0.0, p.lambda1 - p.lambda_c1],
        [p.i1a; 3],
    );
    joint(
        &mut out,
        "waist",
        "continuous",
        "base",
        "link1",
        [0.0; 3],
        "0 0 0",
        "0 0 1",
    );
    link(
        &mut out,
        "link2",
        p.m2,
        [p.lambda2 - p.lambda_c2, 0.0, 0.0],
        [p.i2a, p.i2l, p.i2l],
    );
    joint(
        &mut out,
        "shoulder",
        "continuous",
        "link1",
        "link2",
        [0.0, 0.0, p.lambda1],
        "0 0 0",
        "0 1 0",
    );
    link(
        &mut out,
        "link3",
        p.m3,
        [0.0, 0.0, -p.lambda_c3],
        [p.i3l, p.i3l, p.i3a],
    );
    joint(
        &mut out,
        "elbow",
        "continuous",
        "link2",
        "link3",
        [p.lambda2, 0.0, 0.0],
        "0 0 0",
        "0 1 0",
    );
    link(
        &mut out,
        "link4",
        p.m4,
        [0.0, 0.0, -(p.lambda3 - p.lambda_c4)],
        [p.i4l, p.i4l, p.i4a],
    );
    joint(
        &mut out,
        "wrist",
        "continuous",
        "link3",
        "link4",
        [0.0; 3],
        "0 0 0",
        "0 0 -1",
    );
    link(&mut out, QUANSER4_TIP, p.m_l, [0.0; 3], [0.0; 3]);
    joint(
        &mut out,
        "payload_joint",
        "fixed",
        "link4",
        QUANSER4_TIP,
        [0.0, 0.0, -p.lambda3],
        "0 0 0",
        "",
    );
    out.push_str("</robot>\n");
    out
}

/// The URDF text of a seed robot's parameter set (`hilo model urdf`, and the live
/// Foxglove view, which draws the seed robots through the generic chain).
pub fn seed_urdf(params: &RobotParams, name: &str) -> String {
    match params {
        RobotParams::Planar4(p) => planar4_urdf(
            &Planar4Urdf {
                l: p.l,
                lc: p.lc,
                m: p.m,
                inertia: p.inertia,
            },
            name,
        ),
        RobotParams::Quanser4(p) => quanser4_urdf(
            &Quanser4Urdf {
                lambda1: p.lambda1,
                lambda_c1: p.lambda_c1,
                lambda2: p.lambda2,
                lambda_c2: p.lambda_c2,
                lambda3: p.lambda3,
                lambda_c3: p.lambda_c3,
                lambda_c4: p.lambda_c4,
                m1: p.m1,
                m2: p.m2,
                m3: p.m3,
                m4: p.m4,
                m_l: p.m_l,
                i1a: p.i1a,
                i2a: p.i2a,
                i2l: p.i2l,
                i3a: p.i3a,
                i3l: p.i3l,
                i4a: p.i4a,
                i4l: p.i4l,
            },
            name,
        ),
    }
}
