//! The constant half of Pinocchio's split: a serial chain of 1-DOF joints with the
//! inertia of every rigidly attached link already merged into the body it moves with.
//! Built once (by [`crate::urdf`] or by hand), never mutated by an algorithm.

use super::spatial::{Inertia, Mat3, Motion, Se3, Vec3};

/// Most joints a chain may have: the message limit of the loop, and the capacity of
/// every fixed-size array in [`super::Data`].
pub const MAX_DOF: usize = 16;

/// Standard gravity (m/s²), along −z of the root frame.
pub const GRAVITY: f64 = 9.81;

/// How a chain joint moves its body.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation by q about the axis (URDF `revolute`, and `continuous`: the same motion
    /// with no position limit; q is the angle, not Pinocchio's (cos, sin) pair).
    Revolute,
    /// Translation by q along the axis.
    Prismatic,
}

/// Limits of one joint. A missing bound is ±∞ (only `continuous` joints lack position
/// limits; a joint without `<limit>` has no velocity or effort limit).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointLimits {
    pub lower: f64,
    pub upper: f64,
    pub velocity: f64,
    pub effort: f64,
}

/// One moving joint of the chain and the body behind it.
#[derive(Clone, Debug, PartialEq)]
pub struct Joint {
    pub name: String,
    pub kind: JointKind,
    /// `true` for URDF `continuous` (no position limit).
    pub continuous: bool,
    /// Placement of the joint frame at q = 0 in the previous body's frame (the root
    /// frame for the first joint).
    pub placement: Se3,
    /// Unit axis in the joint frame.
    pub axis: Vec3,
    /// Inertia of the body this joint moves, in the joint (body) frame, with every link
    /// rigidly attached to it merged in.
    pub inertia: Inertia,
    pub limits: JointLimits,
    /// Precomputed by [`Joint::new`] for [`Joint::transform`].
    rot: [Mat3; 3],
    /// `Some(k)` if the axis is the unit vector e_k (every Panda joint is z, the
    /// UR5's y or z): the transform then needs no Rodrigues terms (Pinocchio's
    /// revolute-X/Y/Z joint types), and products with S touch one entry
    /// ([`super::subspace`]).
    pub(super) unit_axis: Option<usize>,
}

impl Joint {
    /// Motion subspace `S` in the body frame (a unit twist).
    #[inline(always)]
    pub fn subspace(&self) -> Motion {
        match self.kind {
            JointKind::Revolute => Motion::new(Vec3::zeros(), self.axis),
            JointKind::Prismatic => Motion::new(self.axis, Vec3::zeros()),
        }
    }

    /// Motion subspace in the frame `o` is expressed in, given `o` = this body's
    /// placement (`o.act_motion(&self.subspace())`, without the rotation product
    /// for a unit axis).
    #[inline(always)]
    pub fn subspace_in(&self, o: &Se3) -> Motion {
        let z = match self.unit_axis {
            Some(k) => o.r.column(k).into_owned(),
            None => o.r * self.axis,
        };
        match self.kind {
            JointKind::Revolute => Motion::new(o.p.cross(&z), z),
            JointKind::Prismatic => Motion::new(z, Vec3::zeros()),
        }
    }

    /// Placement of this body in the previous body's frame at joint position q:
    /// `placement · exp(S q)`.
    #[inline(always)]
    pub fn transform(&self, q: f64) -> Se3 {
        match self.kind {
            JointKind::Revolute => {
                let (s, c) = q.sin_cos();
                // About e_k: columns k+1, k+2 (cyclic) of R₀ rotate in their plane,
                // column k stays.
                // Matched to a constant axis: with k a run-time index the two columns
                // went through the stack (a store-forwarding stall per joint).
                match self.unit_axis {
                    Some(0) => return self.turn::<1, 2>(c, s),
                    Some(1) => return self.turn::<2, 0>(c, s),
                    Some(_) => return self.turn::<0, 1>(c, s),
                    None => {}
                }
                // Rodrigues, premultiplied by the placement's rotation at build time:
                // R₀ (c 1 + s [a]× + (1 − c) a aᵀ) = K₀ + c K_c + s K_s.
                let k = &self.rot;
                Se3 {
                    r: k[0] + k[1] * c + k[2] * s,
                    p: self.placement.p,
                }
            }
            JointKind::Prismatic => Se3 {
                r: self.placement.r,
                p: self.placement.p + self.rot[0].column(0) * q,
            },
        }
    }

    /// `placement · exp(S q)` about the unit axis e_k, (A, B) = (k + 1, k + 2) mod 3:
    /// columns A and B of R₀ turn in their plane, column k stays.
    #[inline(always)]
    fn turn<const A: usize, const B: usize>(&self, c: f64, s: f64) -> Se3 {
        let r0 = &self.placement.r;
        let (ca, cb) = (r0.column(A), r0.column(B));
        let mut r = *r0;
        r.set_column(A, &(ca * c + cb * s));
        r.set_column(B, &(cb * c - ca * s));
        Se3 {
            r,
            p: self.placement.p,
        }
    }

    /// A joint; precomputes the rotation terms of [`Self::transform`].
    pub fn new(
        name: String,
        kind: JointKind,
        continuous: bool,
        placement: Se3,
        axis: Vec3,
        inertia: Inertia,
        limits: JointLimits,
    ) -> Self {
        let r0 = placement.r;
        let a = axis;
        let rot = match kind {
            JointKind::Revolute => {
                let aat = r0 * (a * a.transpose());
                [aat, r0 - aat, r0 * super::spatial::skew(&a)]
            }
            // Column 0 holds R₀ a, the translation direction.
            JointKind::Prismatic => [
                Mat3::from_columns(&[r0 * a, Vec3::zeros(), Vec3::zeros()]),
                Mat3::zeros(),
                Mat3::zeros(),
            ],
        };
        let unit_axis = (0..3).find(|&k| axis[k] == 1.0 && axis.norm_squared() == 1.0);
        Joint {
            name,
            kind,
            continuous,
            placement,
            axis,
            inertia,
            limits,
            rot,
            unit_axis,
        }
    }
}

/// A named frame rigidly attached to a body (`body = None`: the root).
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    pub name: String,
    pub body: Option<usize>,
    /// Placement of the frame in its body's frame.
    pub placement: Se3,
}

/// A primitive shape kept for drawing (meshes are dropped at load).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shape {
    Box { size: [f64; 3] },
    Cylinder { radius: f64, length: f64 },
    Sphere { radius: f64 },
}

/// A visual primitive of a link, placed in its body's frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Visual {
    pub link: String,
    pub body: Option<usize>,
    pub placement: Se3,
    pub shape: Shape,
}

/// A serial chain from the root link to the tip link.
#[derive(Clone, Debug, PartialEq)]
pub struct Model {
    /// The URDF's robot name.
    pub name: String,
    /// Root link (its frame is the world frame of every algorithm).
    pub root: String,
    pub joints: Vec<Joint>,
    /// The tip link's frame (its origin is the point the Jacobian is taken at).
    pub tip: Frame,
    /// Every link of the URDF, with the body it is attached to (joints off the chain
    /// locked at 0).
    pub frames: Vec<Frame>,
    pub visuals: Vec<Visual>,
    /// Gravity in the root frame, (0, 0, −9.81).
    pub gravity: Vec3,
}

impl Model {
    /// Number of joints (= nq = nv).
    #[inline(always)]
    pub fn nv(&self) -> usize {
        self.joints.len()
    }

    pub fn joint_names(&self) -> Vec<&str> {
        self.joints.iter().map(|j| j.name.as_str()).collect()
    }

    /// Index in [`Self::frames`] of the link named `name`.
    pub fn frame_index(&self, name: &str) -> Option<usize> {
        self.frames.iter().position(|f| f.name == name)
    }

    /// The standard inertial parameters Θ ∈ R^{10n}: per body, in the body frame and
    /// about its origin, `[m, m cx, m cy, m cz, Ixx, Ixy, Iyy, Ixz, Iyz, Izz]`.
    pub fn parameters(&self) -> Vec<f64> {
        self.joints
            .iter()
            .flat_map(|j| j.inertia.to_parameters())
            .collect()
    }
}
