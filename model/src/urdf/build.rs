//! Link/joint records → the chain [`Model`].
//!
//! The locking rule (Pinocchio's `buildReducedModel` semantics): the model is the path
//! from the root link to the tip link. Its revolute, continuous and prismatic joints
//! move; every other joint — fixed joints anywhere, and every joint off the path, of
//! whatever type — is locked at q = 0, and the inertia of the links behind it is merged
//! into the body it hangs from. Links that end up rigidly attached to the root carry no
//! dynamics.

use std::collections::HashMap;

use super::error::UrdfError;
use super::parse::{RawJoint, RawRobot};
use crate::rbd::spatial::{Inertia, Se3};
use crate::rbd::{Data, Frame, Joint, JointKind, JointLimits, Model, Visual, GRAVITY, MAX_DOF};

fn is_moving(kind: &str) -> bool {
    matches!(kind, "revolute" | "continuous" | "prismatic")
}

pub(crate) fn build(file: &str, raw: RawRobot, tip: Option<&str>) -> Result<Model, UrdfError> {
    let f = || file.to_string();
    let invalid = |element: &str, reason: String| UrdfError::Invalid {
        file: f(),
        element: element.to_string(),
        reason,
    };

    let mut link_index = HashMap::new();
    for (i, l) in raw.links.iter().enumerate() {
        if link_index.insert(l.name.as_str(), i).is_some() {
            return Err(invalid(&l.element, "duplicate link name".into()));
        }
    }
    // parent_joint[link] = the joint whose child it is; children[link] = its joints.
    let mut parent_joint: Vec<Option<usize>> = vec![None; raw.links.len()];
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); raw.links.len()];
    let mut joint_names = HashMap::new();
    for (j, joint) in raw.joints.iter().enumerate() {
        if joint_names.insert(joint.name.as_str(), j).is_some() {
            return Err(invalid(&joint.element, "duplicate joint name".into()));
        }
        let p = *link_index.get(joint.parent.as_str()).ok_or_else(|| {
            invalid(
                &joint.element,
                format!("parent link `{}` does not exist", joint.parent),
            )
        })?;
        let c = *link_index.get(joint.child.as_str()).ok_or_else(|| {
            invalid(
                &joint.element,
                format!("child link `{}` does not exist", joint.child),
            )
        })?;
        if let Some(other) = parent_joint[c] {
            return Err(invalid(
                &joint.element,
                format!(
                    "link `{}` is already the child of joint `{}` (a URDF is a tree)",
                    joint.child, raw.joints[other].name
                ),
            ));
        }
        parent_joint[c] = Some(j);
        children[p].push(j);
    }
    let roots: Vec<usize> = (0..raw.links.len())
        .filter(|&l| parent_joint[l].is_none())
        .collect();
    let root = match roots.as_slice() {
        [r] => *r,
        [] => {
            return Err(invalid(
                "<robot>",
                "no root link (the joints form a cycle)".into(),
            ))
        }
        _ => {
            let names: Vec<&str> = roots.iter().map(|&r| raw.links[r].name.as_str()).collect();
            return Err(invalid(
                "<robot>",
                format!(
                    "several root links ({}): the links must form one tree",
                    names.join(", ")
                ),
            ));
        }
    };

    let tip_link = match tip {
        Some(t) => *link_index.get(t).ok_or_else(|| UrdfError::NoSuchTip {
            file: f(),
            tip: t.to_string(),
        })?,
        None => {
            let leaves: Vec<usize> = (0..raw.links.len())
                .filter(|&l| children[l].is_empty())
                .collect();
            if leaves.len() != 1 {
                let names: Vec<&str> = leaves.iter().map(|&l| raw.links[l].name.as_str()).collect();
                return Err(UrdfError::SeveralLeaves {
                    file: f(),
                    leaves: names.join(", "),
                });
            }
            leaves[0]
        }
    };

    // The path root → tip, as joint indices in order.
    let mut path = Vec::new();
    let mut link = tip_link;
    while let Some(j) = parent_joint[link] {
        path.push(j);
        link = link_index[raw.joints[j].parent.as_str()];
        if path.len() > raw.joints.len() {
            return Err(invalid("<robot>", "the joints form a cycle".into()));
        }
    }
    if link != root {
        return Err(invalid(
            "<robot>",
            "the tip is not connected to the root".into(),
        ));
    }
    path.reverse();
    let mut on_path = vec![false; raw.joints.len()];
    for &j in &path {
        on_path[j] = true;
        let joint = &raw.joints[j];
        if !is_moving(&joint.kind) && joint.kind != "fixed" {
            return Err(UrdfError::UnsupportedJoint {
                file: f(),
                element: joint.element.clone(),
                kind: joint.kind.clone(),
            });
        }
        if joint.mimic {
            return Err(UrdfError::Mimic {
                file: f(),
                element: joint.element.clone(),
            });
        }
    }
    let moving: Vec<usize> = path
        .iter()
        .copied()
        .filter(|&j| is_moving(&raw.joints[j].kind))
        .collect();
    let (root_name, tip_name) = (&raw.links[root].name, &raw.links[tip_link].name);
    if moving.is_empty() {
        return Err(UrdfError::NoJoints {
            file: f(),
            root: root_name.clone(),
            tip: tip_name.clone(),
        });
    }
    if moving.len() > MAX_DOF {
        return Err(UrdfError::TooLong {
            file: f(),
            root: root_name.clone(),
            tip: tip_name.clone(),
            n: moving.len(),
            max: MAX_DOF,
        });
    }
    let body_of_joint: HashMap<usize, usize> =
        moving.iter().enumerate().map(|(k, &j)| (j, k)).collect();

    // Inertias: every link's must be physically possible; a link of the chain that
    // carries others must say what it weighs.
    for l in &raw.links {
        if let Some(i) = &l.inertial {
            let eig = i.inertia.symmetric_eigenvalues();
            let scale = eig.iter().fold(0.0_f64, |a, e| a.max(e.abs())).max(1e-300);
            if eig.iter().any(|&e| e < -1e-12 * scale) {
                let mut e: Vec<f64> = eig.iter().copied().collect();
                e.sort_by(f64::total_cmp);
                return Err(UrdfError::InertiaNotPositive {
                    file: f(),
                    element: format!("{} <inertial>", l.element),
                    moments: format!("{:.6e}, {:.6e}, {:.6e}", e[0], e[1], e[2]),
                });
            }
        }
    }
    // Links of the chain behind the first moving joint (the ones whose mass matters).
    let mut moves = false;
    for &j in &path {
        moves |= is_moving(&raw.joints[j].kind);
        let c = link_index[raw.joints[j].child.as_str()];
        let l = &raw.links[c];
        if moves && l.inertial.is_none() && !children[c].is_empty() {
            return Err(UrdfError::MissingInertial {
                file: f(),
                element: l.element.clone(),
            });
        }
    }

    // Walk the tree from the root: each link gets its body (None = the root) and its
    // placement in that body's frame; locked joints are taken at q = 0.
    let n = moving.len();
    let mut inertia = vec![Inertia::ZERO; n];
    let mut placement = vec![Se3::IDENTITY; n];
    let mut frames = Vec::with_capacity(raw.links.len());
    let mut visuals = Vec::new();
    let mut tip_frame = None;
    let mut stack = vec![(root, None::<usize>, Se3::IDENTITY)];
    while let Some((l, body, b_m_l)) = stack.pop() {
        let link = &raw.links[l];
        if let (Some(b), Some(i)) = (body, &link.inertial) {
            let ic = i.origin.r * i.inertia * i.origin.r.transpose();
            let local = Inertia::from_com(i.mass, i.origin.p, ic);
            inertia[b] = inertia[b].add(&b_m_l.act_inertia(&local));
        }
        for (origin, shape) in &link.visuals {
            visuals.push(Visual {
                link: link.name.clone(),
                body,
                placement: b_m_l.compose(origin),
                shape: *shape,
            });
        }
        let frame = Frame {
            name: link.name.clone(),
            body,
            placement: b_m_l,
        };
        if l == tip_link {
            tip_frame = Some(frame.clone());
        }
        frames.push(frame);
        for &j in &children[l] {
            let joint = &raw.joints[j];
            let c = link_index[joint.child.as_str()];
            let at = b_m_l.compose(&joint.origin);
            match body_of_joint.get(&j) {
                Some(&k) if on_path[j] => {
                    placement[k] = at;
                    stack.push((c, Some(k), Se3::IDENTITY));
                }
                _ => stack.push((c, body, at)),
            }
        }
    }
    frames.sort_by_key(|fr| link_index[fr.name.as_str()]);

    let mut joints = Vec::with_capacity(n);
    for (k, &j) in moving.iter().enumerate() {
        let joint = &raw.joints[j];
        joints.push(Joint::new(
            joint.name.clone(),
            if joint.kind == "prismatic" {
                JointKind::Prismatic
            } else {
                JointKind::Revolute
            },
            joint.kind == "continuous",
            placement[k],
            joint.axis,
            inertia[k],
            limits(file, joint)?,
        ));
    }
    let model = Model {
        name: raw.name.clone(),
        root: root_name.clone(),
        joints,
        tip: tip_frame.expect("the tip is reachable from the root"),
        frames,
        visuals,
        gravity: crate::rbd::spatial::Vec3::new(0.0, 0.0, -GRAVITY),
    };
    check_positive_mass_matrix(file, &model, &raw, &moving)?;
    Ok(model)
}

/// Position, velocity and effort limits. Revolute and prismatic joints must give all
/// four (a missing position limit would silently become 0 … 0); continuous joints have
/// no position limit and may omit `<limit>` (then no velocity or effort limit either).
fn limits(file: &str, joint: &RawJoint) -> Result<JointLimits, UrdfError> {
    let invalid = |reason: String| UrdfError::Invalid {
        file: file.to_string(),
        element: joint.element.clone(),
        reason,
    };
    let inf = f64::INFINITY;
    if joint.kind == "continuous" {
        let l = joint.limit.as_ref();
        return Ok(JointLimits {
            lower: -inf,
            upper: inf,
            velocity: l.and_then(|l| l.velocity).unwrap_or(inf),
            effort: l.and_then(|l| l.effort).unwrap_or(inf),
        });
    }
    let l = joint
        .limit
        .as_ref()
        .ok_or_else(|| invalid(format!("a {} joint needs <limit>", joint.kind)))?;
    let need = |v: Option<f64>, attr: &str| {
        v.ok_or_else(|| invalid(format!("<limit> is missing attribute `{attr}`")))
    };
    let out = JointLimits {
        lower: need(l.lower, "lower")?,
        upper: need(l.upper, "upper")?,
        velocity: need(l.velocity, "velocity")?,
        effort: need(l.effort, "effort")?,
    };
    if out.lower > out.upper {
        return Err(invalid(format!(
            "<limit> lower {} is above upper {}",
            out.lower, out.upper
        )));
    }
    if out.velocity < 0.0 || out.effort < 0.0 {
        return Err(invalid("<limit> velocity and effort must be >= 0".into()));
    }
    Ok(out)
}

/// M(0) must be positive definite: a zero Cholesky pivot at joint k means the links
/// behind joint k have no inertia about its axis (e.g. a massless last link).
fn check_positive_mass_matrix(
    file: &str,
    model: &Model,
    raw: &RawRobot,
    moving: &[usize],
) -> Result<(), UrdfError> {
    let n = model.nv();
    let mut data = Data::new(model);
    crate::rbd::crba(model, &mut data, &vec![0.0; n]);
    let m = data.m.view((0, 0), (n, n)).into_owned();
    let scale = (0..n).fold(0.0_f64, |a, i| a.max(m[(i, i)].abs()));
    let mut l = nalgebra::DMatrix::<f64>::zeros(n, n);
    for k in 0..n {
        let mut d = m[(k, k)];
        for p in 0..k {
            d -= l[(k, p)] * l[(k, p)];
        }
        // NaN pivots fail too.
        if d.is_nan() || d <= 1e-12 * scale {
            return Err(UrdfError::Massless {
                file: file.to_string(),
                element: raw.joints[moving[k]].element.clone(),
            });
        }
        let dk = d.sqrt();
        l[(k, k)] = dk;
        for i in (k + 1)..n {
            let mut s = m[(i, k)];
            for p in 0..k {
                s -= l[(i, p)] * l[(k, p)];
            }
            l[(i, k)] = s / dk;
        }
    }
    Ok(())
}
