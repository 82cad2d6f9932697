//! The desired and actual end-effector paths: the last points of each, drawn as line
//! strips in the root frame.

use std::collections::VecDeque;

use foxglove::messages::{line_primitive, LinePrimitive, Point3, SceneEntity, SceneUpdate};
use hilo_model::rbd::spatial::Vec3;

use crate::geometry::{rgba, timestamp};

/// Points kept per path: 30 s at the 50 Hz a path is sampled at.
pub const PATH_POINTS: usize = 1500;

/// Entity id of the paths in the scene.
pub const PATHS_ENTITY: &str = "paths";

#[derive(Clone, Debug)]
pub struct PathTrace {
    cap: usize,
    pub actual: VecDeque<Vec3>,
    pub desired: VecDeque<Vec3>,
}

fn push(q: &mut VecDeque<Vec3>, cap: usize, p: Option<Vec3>) {
    if let Some(p) = p {
        if q.len() == cap {
            q.pop_front();
        }
        q.push_back(p);
    }
}

fn line(points: &VecDeque<Vec3>, color: foxglove::messages::Color) -> LinePrimitive {
    LinePrimitive {
        r#type: line_primitive::Type::LineStrip as i32,
        thickness: 2.0,
        scale_invariant: true,
        points: points
            .iter()
            .map(|p| Point3 {
                x: p.x,
                y: p.y,
                z: p.z,
            })
            .collect(),
        color: Some(color),
        ..Default::default()
    }
}

impl PathTrace {
    pub fn new(cap: usize) -> PathTrace {
        PathTrace {
            cap: cap.max(2),
            actual: VecDeque::with_capacity(cap),
            desired: VecDeque::with_capacity(cap),
        }
    }

    pub fn push(&mut self, actual: Option<Vec3>, desired: Option<Vec3>) {
        push(&mut self.actual, self.cap, actual);
        push(&mut self.desired, self.cap, desired);
    }

    /// A new plant run: the old paths are another experiment's.
    pub fn clear(&mut self) {
        self.actual.clear();
        self.desired.clear();
    }

    /// The paths as one entity of `root`'s frame: desired first (dashed orange in the
    /// layout's legend), actual second (blue).
    pub fn scene(&self, root: &str, t_ns: u64) -> SceneUpdate {
        let entity = SceneEntity {
            timestamp: Some(timestamp(t_ns)),
            frame_id: root.to_string(),
            id: PATHS_ENTITY.to_string(),
            lines: vec![
                line(&self.desired, rgba(0.95, 0.6, 0.1, 1.0)),
                line(&self.actual, rgba(0.15, 0.45, 0.95, 1.0)),
            ],
            ..Default::default()
        };
        SceneUpdate {
            deletions: Vec::new(),
            entities: vec![entity],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_trace_keeps_the_last_points_and_skips_missing_ones() {
        let mut t = PathTrace::new(3);
        for k in 0..5 {
            let p = Vec3::new(k as f64, 0.0, 0.0);
            t.push(Some(p), (k % 2 == 0).then_some(p * 2.0));
        }
        let xs: Vec<f64> = t.actual.iter().map(|p| p.x).collect();
        assert_eq!(xs, [2.0, 3.0, 4.0]);
        let ds: Vec<f64> = t.desired.iter().map(|p| p.x).collect();
        assert_eq!(ds, [0.0, 4.0, 8.0]);
        let s = t.scene("world", 5);
        assert_eq!(s.entities[0].lines[1].points.len(), 3);
        assert_eq!(s.entities[0].frame_id, "world");
    }
}
