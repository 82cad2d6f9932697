//! hilo-model's placements as Foxglove's poses, and the primitives of a link.

use foxglove::messages::{
    Color, CylinderPrimitive, Pose, Quaternion, SpherePrimitive, Timestamp, Vector3,
};
use hilo_model::rbd::spatial::{Se3, Vec3};
use nalgebra::{Rotation3, UnitQuaternion};

/// A CLOCK_MONOTONIC time in ns as a Foxglove timestamp (the recordings' log times are
/// on the same clock, so a live view and a recording of it line up).
pub fn timestamp(t_ns: u64) -> Timestamp {
    let sec = u32::try_from(t_ns / 1_000_000_000).unwrap_or(u32::MAX);
    Timestamp::new(sec, (t_ns % 1_000_000_000) as u32)
}

pub fn vector(p: &Vec3) -> Vector3 {
    Vector3 {
        x: p.x,
        y: p.y,
        z: p.z,
    }
}

pub fn quaternion(r: &hilo_model::rbd::spatial::Mat3) -> Quaternion {
    let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*r));
    Quaternion {
        x: q.i,
        y: q.j,
        z: q.k,
        w: q.w,
    }
}

pub fn pose(m: &Se3) -> Pose {
    Pose {
        position: Some(vector(&m.p)),
        orientation: Some(quaternion(&m.r)),
    }
}

/// A cylinder of diameter `d` from the frame's origin to `end` (a link from its joint
/// to the next joint): centred halfway, its z axis (Foxglove's cylinder axis) along
/// the segment. `None` for a segment too short to draw.
pub fn link_cylinder(end: &Vec3, d: f64, color: Color) -> Option<CylinderPrimitive> {
    let len = end.norm();
    if len < 1e-9 {
        return None;
    }
    let z = Vec3::z();
    let rot = UnitQuaternion::rotation_between(&z, end)
        // Exactly opposite to z: any half turn about x.
        .unwrap_or_else(|| UnitQuaternion::from_axis_angle(&Vec3::x_axis(), std::f64::consts::PI));
    let mid = end * 0.5;
    Some(CylinderPrimitive {
        pose: Some(Pose {
            position: Some(vector(&mid)),
            orientation: Some(Quaternion {
                x: rot.i,
                y: rot.j,
                z: rot.k,
                w: rot.w,
            }),
        }),
        size: Some(Vector3 { x: d, y: d, z: len }),
        bottom_scale: 1.0,
        top_scale: 1.0,
        color: Some(color),
    })
}

/// A sphere of diameter `d` at `at` (a joint, the tip).
pub fn sphere(at: &Vec3, d: f64, color: Color) -> SpherePrimitive {
    SpherePrimitive {
        pose: Some(pose(&Se3::new(Se3::IDENTITY.r, *at))),
        size: Some(Vector3 { x: d, y: d, z: d }),
        color: Some(color),
    }
}

pub const fn rgba(r: f64, g: f64, b: f64, a: f64) -> Color {
    Color { r, g, b, a }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rotates v by the Foxglove quaternion q (q v q*).
    fn rotate(q: &Quaternion, v: Vec3) -> Vec3 {
        let u = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q.w, q.x, q.y, q.z));
        u * v
    }

    #[test]
    fn a_cylinder_spans_its_segment() {
        let end = Vec3::new(0.3, -0.4, 0.0);
        let c = link_cylinder(&end, 0.02, rgba(1.0, 1.0, 1.0, 1.0)).unwrap();
        let pose = c.pose.unwrap();
        let axis = rotate(&pose.orientation.unwrap(), Vec3::z());
        assert!((axis - end / 0.5).norm() < 1e-12, "{axis}");
        let p = pose.position.unwrap();
        assert!((Vec3::new(p.x, p.y, p.z) - end * 0.5).norm() < 1e-15);
        assert_eq!(c.size.unwrap().z, 0.5);
        let down =
            link_cylinder(&Vec3::new(0.0, 0.0, -2.0), 0.1, rgba(0.0, 0.0, 0.0, 1.0)).unwrap();
        let axis = rotate(&down.pose.unwrap().orientation.unwrap(), Vec3::z());
        assert!((axis + Vec3::z()).norm() < 1e-12, "{axis}");
        assert!(link_cylinder(&Vec3::zeros(), 0.1, rgba(0.0, 0.0, 0.0, 1.0)).is_none());
    }

    #[test]
    fn a_placement_keeps_its_rotation_as_a_quaternion() {
        let m = Se3::from_xyz_rpy([1.0, 2.0, 3.0], [0.3, -0.7, 1.9]);
        let q = quaternion(&m.r);
        for v in [Vec3::x(), Vec3::y(), Vec3::z()] {
            assert!((rotate(&q, v) - m.r * v).norm() < 1e-12);
        }
        let t = timestamp(12_345_678_901);
        assert_eq!((t.sec(), t.nsec()), (12, 345_678_901));
    }
}
