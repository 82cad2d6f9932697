//! The arm in 3-D: forward kinematics of every link of the chain as one
//! `foxglove.FrameTransforms` per pose, and the links as primitives fixed in their link
//! frames (so only the transforms move; the body scene is re-sent for late viewers).
//!
//! Transforms form a flat tree: each link's placement in the root frame, `oMl =
//! oMi(q) · iMl` (body placement from FK, then the link's fixed placement in its body).
//! The links are drawn from the chain's own lengths, a cylinder from each joint to the
//! next (the last to the tip) and a sphere per joint, unless the URDF gives primitive
//! visuals, which are drawn as they are.

use std::sync::Arc;

use foxglove::messages::{
    Color, CubePrimitive, FrameTransform, FrameTransforms, SceneEntity, SceneUpdate, Vector3,
};
use hilo_model::rbd::spatial::{Se3, Vec3};
use hilo_model::rbd::{forward_kinematics, Data, Model, Shape};

use crate::geometry::{link_cylinder, pose, quaternion, rgba, sphere, timestamp, vector};

/// How a telemetry task point (`x`, `x_des`) sits in the chain's root frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TaskFrame {
    /// The seed's planar arm: its plane is turned upright in the URDF, task (x, y) is
    /// the root's (x, z).
    Planar,
    /// Task coordinates are the root's (x, y, z) (quanser4, any URDF chain).
    Spatial,
}

impl TaskFrame {
    /// The task point in the root frame; `None` if it has no finite coordinates.
    pub fn point(self, x: &[f64]) -> Option<Vec3> {
        let g = |i: usize| x.get(i).copied().unwrap_or(0.0);
        let p = match self {
            TaskFrame::Planar => Vec3::new(g(0), 0.0, g(1)),
            TaskFrame::Spatial => Vec3::new(g(0), g(1), g(2)),
        };
        (!x.is_empty() && p.iter().all(|v| v.is_finite())).then_some(p)
    }
}

const LINK_COLOR: Color = rgba(0.55, 0.62, 0.70, 1.0);
const JOINT_COLOR: Color = rgba(0.95, 0.55, 0.15, 1.0);
const TIP_COLOR: Color = rgba(0.85, 0.15, 0.15, 1.0);
/// Link diameter as a fraction of the arm's reach (thick enough to see, thin enough
/// not to hide the paths).
const DIAMETER_OF_REACH: f64 = 0.04;

pub struct ArmScene {
    model: Arc<Model>,
    data: Data,
    pub task: TaskFrame,
    /// The link frame of each body (the joint's child link, at the body's origin).
    body_frames: Vec<String>,
    diameter: f64,
}

impl ArmScene {
    pub fn new(model: Arc<Model>, task: TaskFrame) -> ArmScene {
        let body_frames = (0..model.nv())
            .map(|i| {
                model
                    .frames
                    .iter()
                    .find(|f| f.body == Some(i) && f.placement == Se3::IDENTITY)
                    .map(|f| f.name.clone())
                    .expect("a chain joint's child link sits at its body's origin")
            })
            .collect();
        let reach: f64 = (0..model.nv()).map(|i| segment_end(&model, i).norm()).sum();
        ArmScene {
            data: Data::new(&model),
            model,
            task,
            body_frames,
            diameter: (reach * DIAMETER_OF_REACH).max(1e-3),
        }
    }

    pub fn model(&self) -> &Model {
        &self.model
    }

    /// Every link's placement in the root frame at `q` (`None` if `q` is short or not
    /// finite: nothing to draw).
    pub fn transforms(&mut self, q: &[f64], t_ns: u64) -> Option<FrameTransforms> {
        let n = self.model.nv();
        let q = q.get(..n)?;
        if !q.iter().all(|v| v.is_finite()) {
            return None;
        }
        forward_kinematics(&self.model, &mut self.data, q);
        let stamp = timestamp(t_ns);
        let transforms = self
            .model
            .frames
            .iter()
            .filter(|f| f.name != self.model.root)
            .map(|f| {
                let o_m_l = match f.body {
                    Some(b) => self.data.o_m_i[b].compose(&f.placement),
                    None => f.placement,
                };
                FrameTransform {
                    timestamp: Some(stamp),
                    parent_frame_id: self.model.root.clone(),
                    child_frame_id: f.name.clone(),
                    translation: Some(vector(&o_m_l.p)),
                    rotation: Some(quaternion(&o_m_l.r)),
                }
            })
            .collect();
        Some(FrameTransforms { transforms })
    }

    /// The arm's bodies: one entity per link frame, fixed in it.
    pub fn body(&self, t_ns: u64) -> SceneUpdate {
        let entities = if self.model.visuals.is_empty() {
            self.skeleton(t_ns)
        } else {
            self.visuals(t_ns)
        };
        SceneUpdate {
            deletions: Vec::new(),
            entities,
        }
    }

    fn entity(&self, frame: &str, t_ns: u64) -> SceneEntity {
        SceneEntity {
            timestamp: Some(timestamp(t_ns)),
            frame_id: frame.to_string(),
            id: format!("arm/{frame}"),
            frame_locked: true,
            ..Default::default()
        }
    }

    /// From the link lengths: the pillar from the root to the first joint, then per
    /// body a joint sphere and a cylinder to the next joint (the last one to the tip).
    fn skeleton(&self, t_ns: u64) -> Vec<SceneEntity> {
        let d = self.diameter;
        let mut base = self.entity(&self.model.root, t_ns);
        let first = self.model.joints[0].placement.p;
        base.cylinders.extend(link_cylinder(&first, d, LINK_COLOR));
        let mut out = vec![base];
        for (i, frame) in self.body_frames.iter().enumerate() {
            let mut e = self.entity(frame, t_ns);
            e.spheres.push(sphere(&Vec3::zeros(), d * 1.6, JOINT_COLOR));
            let end = segment_end(&self.model, i);
            e.cylinders.extend(link_cylinder(&end, d, LINK_COLOR));
            if i + 1 == self.model.nv() {
                e.spheres.push(sphere(&end, d * 1.4, TIP_COLOR));
            }
            out.push(e);
        }
        out
    }

    /// The URDF's primitive visuals, each in its link's frame, and the joint spheres.
    fn visuals(&self, t_ns: u64) -> Vec<SceneEntity> {
        let mut out: Vec<SceneEntity> = Vec::new();
        for v in &self.model.visuals {
            let Some(link) = self.model.frames.iter().find(|f| f.name == v.link) else {
                continue;
            };
            let at = pose(&link.placement.inverse().compose(&v.placement));
            let e = match out.iter_mut().position(|e| e.frame_id == v.link) {
                Some(k) => &mut out[k],
                None => {
                    out.push(self.entity(&v.link, t_ns));
                    out.last_mut().expect("just pushed")
                }
            };
            let size = |x: f64, y: f64, z: f64| Some(Vector3 { x, y, z });
            match v.shape {
                Shape::Box { size: s } => e.cubes.push(CubePrimitive {
                    pose: Some(at),
                    size: size(s[0], s[1], s[2]),
                    color: Some(LINK_COLOR),
                }),
                Shape::Cylinder { radius, length } => {
                    e.cylinders.push(foxglove::messages::CylinderPrimitive {
                        pose: Some(at),
                        size: size(2.0 * radius, 2.0 * radius, length),
                        bottom_scale: 1.0,
                        top_scale: 1.0,
                        color: Some(LINK_COLOR),
                    })
                }
                Shape::Sphere { radius } => e.spheres.push(foxglove::messages::SpherePrimitive {
                    pose: Some(at),
                    size: size(2.0 * radius, 2.0 * radius, 2.0 * radius),
                    color: Some(LINK_COLOR),
                }),
            }
        }
        for frame in &self.body_frames {
            let mut e = self.entity(frame, t_ns);
            e.id = format!("arm/joint/{frame}");
            e.spheres
                .push(sphere(&Vec3::zeros(), self.diameter * 1.6, JOINT_COLOR));
            out.push(e);
        }
        out
    }
}

/// Where link `i` ends in its body's frame: the next joint's origin, or the tip's for
/// the last body (a tip on another body: the body's origin, nothing to draw).
fn segment_end(model: &Model, i: usize) -> Vec3 {
    match model.joints.get(i + 1) {
        Some(next) => next.placement.p,
        None if model.tip.body == Some(i) => model.tip.placement.p,
        None => Vec3::zeros(),
    }
}
