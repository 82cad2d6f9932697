//! Spatial algebra in Pinocchio's conventions: a motion is `[v; ω]` (linear first), a
//! force `[f; n]`, a placement `aMb = (R, p)` maps coordinates of frame b into frame a
//! (`x_a = R x_b + p`). Inertias are stored as `(m, h = m c, I_o)` — mass, first moment
//! and rotational inertia about the frame origin — because that form adds and transforms
//! without dividing by the mass (massless links are legal).
//!
//! Everything is fixed-size nalgebra (`Matrix3`, `Vector3`): no allocation anywhere.

use nalgebra::{Matrix3, Rotation3, Vector3};

pub type Vec3 = Vector3<f64>;
pub type Mat3 = Matrix3<f64>;

/// `[x]×`, the matrix of `y ↦ x × y`.
#[inline(always)]
pub fn skew(x: &Vec3) -> Mat3 {
    Mat3::new(0.0, -x.z, x.y, x.z, 0.0, -x.x, -x.y, x.x, 0.0)
}

/// A rigid placement `aMb`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Se3 {
    pub r: Mat3,
    pub p: Vec3,
}

impl Se3 {
    pub const IDENTITY: Se3 = Se3 {
        r: Mat3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0),
        p: Vec3::new(0.0, 0.0, 0.0),
    };

    pub fn new(r: Mat3, p: Vec3) -> Self {
        Se3 { r, p }
    }

    /// URDF `<origin xyz rpy>`: `R = Rz(yaw) Ry(pitch) Rx(roll)`.
    pub fn from_xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Self {
        let r = Rotation3::from_euler_angles(rpy[0], rpy[1], rpy[2]).into_inner();
        Se3 {
            r,
            p: Vec3::new(xyz[0], xyz[1], xyz[2]),
        }
    }

    /// `aMb * bMc = aMc`.
    #[inline(always)]
    pub fn compose(&self, other: &Se3) -> Se3 {
        Se3 {
            r: self.r * other.r,
            p: self.r * other.p + self.p,
        }
    }

    #[inline(always)]
    pub fn inverse(&self) -> Se3 {
        let rt = self.r.transpose();
        Se3 {
            r: rt,
            p: -(rt * self.p),
        }
    }

    #[inline(always)]
    pub fn act_point(&self, x: &Vec3) -> Vec3 {
        self.r * x + self.p
    }

    /// Motion in frame b → frame a.
    #[inline(always)]
    pub fn act_motion(&self, m: &Motion) -> Motion {
        let ang = self.r * m.ang;
        Motion {
            lin: self.r * m.lin + self.p.cross(&ang),
            ang,
        }
    }

    /// Motion in frame a → frame b.
    #[inline(always)]
    pub fn act_inv_motion(&self, m: &Motion) -> Motion {
        Motion {
            lin: self.r.tr_mul(&(m.lin - self.p.cross(&m.ang))),
            ang: self.r.tr_mul(&m.ang),
        }
    }

    /// Force in frame b → frame a.
    #[inline(always)]
    pub fn act_force(&self, f: &Force) -> Force {
        let lin = self.r * f.lin;
        Force {
            lin,
            ang: self.r * f.ang + self.p.cross(&lin),
        }
    }

    /// Inertia in frame b → frame a (`I_a = X* I_b X⁻¹`).
    #[inline(always)]
    pub fn act_inertia(&self, i: &Inertia) -> Inertia {
        let h = self.r * i.h;
        let rot = self.r * i.io * self.r.transpose();
        let p = &self.p;
        // I_o' = R I_o Rᵀ − ([h']×[p]× + [p]×[h']×) − m [p]×²  (parallel-axis theorem
        // written for the first moment, so m = 0 needs no special case), with the skew
        // products in closed form, [a]×[b]× = b aᵀ − (a·b) 1, instead of 3×3 products.
        let hp = h.dot(p);
        let pp = p.dot(p);
        let mut io = rot - p * h.transpose() - h * p.transpose() - i.m * (p * p.transpose());
        let diag = 2.0 * hp + i.m * pp;
        io[(0, 0)] += diag;
        io[(1, 1)] += diag;
        io[(2, 2)] += diag;
        Inertia {
            m: i.m,
            h: h + i.m * self.p,
            io,
        }
    }
}

/// A spatial motion vector (twist or acceleration) `[v; ω]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Motion {
    pub lin: Vec3,
    pub ang: Vec3,
}

impl Motion {
    pub const ZERO: Motion = Motion {
        lin: Vec3::new(0.0, 0.0, 0.0),
        ang: Vec3::new(0.0, 0.0, 0.0),
    };

    #[inline(always)]
    pub fn new(lin: Vec3, ang: Vec3) -> Self {
        Motion { lin, ang }
    }

    /// `self × m` (motion cross product).
    #[inline(always)]
    pub fn cross(&self, m: &Motion) -> Motion {
        Motion {
            lin: self.ang.cross(&m.lin) + self.lin.cross(&m.ang),
            ang: self.ang.cross(&m.ang),
        }
    }

    /// `self ×* f` (force cross product).
    #[inline(always)]
    pub fn cross_force(&self, f: &Force) -> Force {
        Force {
            lin: self.ang.cross(&f.lin),
            ang: self.ang.cross(&f.ang) + self.lin.cross(&f.lin),
        }
    }

    #[inline(always)]
    pub fn scale(&self, s: f64) -> Motion {
        Motion {
            lin: self.lin * s,
            ang: self.ang * s,
        }
    }

    #[inline(always)]
    pub fn add(&self, m: &Motion) -> Motion {
        Motion {
            lin: self.lin + m.lin,
            ang: self.ang + m.ang,
        }
    }

    /// `self · f` (power pairing).
    #[inline(always)]
    pub fn dot(&self, f: &Force) -> f64 {
        self.lin.dot(&f.lin) + self.ang.dot(&f.ang)
    }
}

/// A spatial force vector `[f; n]` (moment about the frame origin).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Force {
    pub lin: Vec3,
    pub ang: Vec3,
}

impl Force {
    pub const ZERO: Force = Force {
        lin: Vec3::new(0.0, 0.0, 0.0),
        ang: Vec3::new(0.0, 0.0, 0.0),
    };

    #[inline(always)]
    pub fn add(&self, f: &Force) -> Force {
        Force {
            lin: self.lin + f.lin,
            ang: self.ang + f.ang,
        }
    }

    #[inline(always)]
    pub fn scale(&self, s: f64) -> Force {
        Force {
            lin: self.lin * s,
            ang: self.ang * s,
        }
    }
}

/// A rigid-body spatial inertia `(m, h = m c, I_o)` expressed in some frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Inertia {
    pub m: f64,
    pub h: Vec3,
    /// Rotational inertia about the frame origin (symmetric).
    pub io: Mat3,
}

impl Inertia {
    pub const ZERO: Inertia = Inertia {
        m: 0.0,
        h: Vec3::new(0.0, 0.0, 0.0),
        io: Mat3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    };

    /// From mass, centre of mass `c` and rotational inertia `ic` about the CoM, all in
    /// the same frame.
    pub fn from_com(m: f64, c: Vec3, ic: Mat3) -> Self {
        let cx = skew(&c);
        Inertia {
            m,
            h: m * c,
            io: ic - m * (cx * cx),
        }
    }

    #[inline(always)]
    pub fn add(&self, o: &Inertia) -> Inertia {
        Inertia {
            m: self.m + o.m,
            h: self.h + o.h,
            io: self.io + o.io,
        }
    }

    /// `I · v` (momentum).
    #[inline(always)]
    pub fn mul_motion(&self, v: &Motion) -> Force {
        // f = m v − h × ω,  n = I_o ω + h × v.
        Force {
            lin: self.m * v.lin - self.h.cross(&v.ang),
            ang: self.io * v.ang + self.h.cross(&v.lin),
        }
    }

    /// Centre of mass (undefined for m = 0: returns the origin).
    pub fn com(&self) -> Vec3 {
        if self.m > 0.0 {
            self.h / self.m
        } else {
            Vec3::zeros()
        }
    }

    /// Standard inertial parameters in Pinocchio's order
    /// `[m, m cx, m cy, m cz, Ixx, Ixy, Iyy, Ixz, Iyz, Izz]`, inertia about the frame
    /// origin.
    pub fn to_parameters(&self) -> [f64; 10] {
        let i = &self.io;
        [
            self.m,
            self.h.x,
            self.h.y,
            self.h.z,
            i[(0, 0)],
            i[(0, 1)],
            i[(1, 1)],
            i[(0, 2)],
            i[(1, 2)],
            i[(2, 2)],
        ]
    }

    /// The 6×6 matrix `[[m I, −[h]×], [[h]×, I_o]]` (for the articulated-body algorithm).
    pub fn matrix(&self) -> Mat6 {
        let hx = skew(&self.h);
        Mat6 {
            a: Mat3::identity() * self.m,
            b: -hx,
            c: self.io,
        }
    }
}

/// A symmetric 6×6 spatial matrix in 3×3 blocks `[[a, b], [bᵀ, c]]`, acting on
/// `[v; ω]` to give `[f; n]` (articulated inertias).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mat6 {
    pub a: Mat3,
    pub b: Mat3,
    pub c: Mat3,
}

impl Mat6 {
    pub const ZERO: Mat6 = Mat6 {
        a: Mat3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
        b: Mat3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
        c: Mat3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    };

    #[inline(always)]
    pub fn mul_motion(&self, v: &Motion) -> Force {
        Force {
            lin: self.a * v.lin + self.b * v.ang,
            ang: self.b.tr_mul(&v.lin) + self.c * v.ang,
        }
    }

    /// `self − u uᵀ / d` for a force-like 6-vector `u`.
    #[inline(always)]
    pub fn sub_rank1(&self, u: &Force, inv_d: f64) -> Mat6 {
        let ul = u.lin * inv_d;
        let ua = u.ang * inv_d;
        Mat6 {
            a: self.a - ul * u.lin.transpose(),
            b: self.b - ul * u.ang.transpose(),
            c: self.c - ua * u.ang.transpose(),
        }
    }

    #[inline(always)]
    pub fn add(&self, o: &Mat6) -> Mat6 {
        Mat6 {
            a: self.a + o.a,
            b: self.b + o.b,
            c: self.c + o.c,
        }
    }

    /// `X* M X⁻¹` for the placement `aMb` (M expressed in b → in a), M symmetric (its
    /// diagonal blocks a, c symmetric, as every articulated inertia).
    ///
    /// With `T = [[1, 0], [P, 1]]` (`P = [p]×`) and the rotated blocks `a' = R a Rᵀ`,
    /// `b' = R b Rᵀ`, `c' = R c Rᵀ`, the result is `T [[a', b'], [b'ᵀ, c']] Tᵀ`:
    /// `[[a', b' − a'P], [·, c' + P b' + (P b')ᵀ − P a' P]]` (`b'ᵀP = −(P b')ᵀ` since
    /// `Pᵀ = −P`). The products with P are cross products with p (row i of `a'P` is
    /// `a'ᵢ × p` for a' symmetric), and a', c' only need their upper triangles.
    #[inline(always)]
    pub fn act(&self, x: &Se3) -> Mat6 {
        let r = &x.r;
        let a = rotate_symmetric(&self.a, r);
        let b = r * self.b * r.transpose();
        let c = rotate_symmetric(&self.c, r);
        let p = &x.p;
        // a'P by rows, then P (a'P) and P b' by columns.
        let ap = Mat3::from_rows(&[
            a.row(0).transpose().cross(p).transpose(),
            a.row(1).transpose().cross(p).transpose(),
            a.row(2).transpose().cross(p).transpose(),
        ]);
        let cross_cols = |m: &Mat3| {
            Mat3::from_columns(&[
                p.cross(&m.column(0)),
                p.cross(&m.column(1)),
                p.cross(&m.column(2)),
            ])
        };
        let pb = cross_cols(&b);
        let pap = cross_cols(&ap);
        Mat6 {
            a,
            b: b - ap,
            c: c + pb + pb.transpose() - pap,
        }
    }
}

/// `R S Rᵀ` for a symmetric S: `T = R S`, then the upper triangle of `T Rᵀ`, mirrored
/// (45 products instead of 54, and an exactly symmetric result).
#[inline(always)]
fn rotate_symmetric(s: &Mat3, r: &Mat3) -> Mat3 {
    let t = r * s;
    let e =
        |i: usize, j: usize| t[(i, 0)] * r[(j, 0)] + t[(i, 1)] * r[(j, 1)] + t[(i, 2)] * r[(j, 2)];
    let (xx, xy, xz, yy, yz, zz) = (e(0, 0), e(0, 1), e(0, 2), e(1, 1), e(1, 2), e(2, 2));
    Mat3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz)
}

/// A spatial inertia as its 10 independent numbers: `m`, `h = m c` and the symmetric
/// rotational inertia about the frame origin as `[xx, xy, yy, xz, yz, zz]` (the
/// parameter order of [`Inertia::to_parameters`]). CRBA's composite inertias live in
/// this form: adding two is 10 additions and rotating one touches 6 entries, not a
/// 3×3 (or 6×6) matrix.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SymInertia {
    pub m: f64,
    pub h: Vec3,
    pub i: [f64; 6],
}

impl SymInertia {
    pub const ZERO: SymInertia = SymInertia {
        m: 0.0,
        h: Vec3::new(0.0, 0.0, 0.0),
        i: [0.0; 6],
    };

    /// The 10 numbers of `i` (its rotational inertia assumed symmetric).
    #[inline(always)]
    pub fn from_inertia(i: &Inertia) -> Self {
        let o = &i.io;
        SymInertia {
            m: i.m,
            h: i.h,
            i: [
                o[(0, 0)],
                o[(0, 1)],
                o[(1, 1)],
                o[(0, 2)],
                o[(1, 2)],
                o[(2, 2)],
            ],
        }
    }

    /// Inertia in frame b → frame a, for the placement `aMb`: `R I Rᵀ` on the six
    /// entries (`A = R I`, then only the upper triangle of `A Rᵀ`: 45 products instead
    /// of 54), then the parallel-axis shift to the new origin written for the first
    /// moment (`I' = R I Rᵀ + (2 h·p + m p·p) 1 − p hᵀ − h pᵀ − m p pᵀ` with `h = R h_b`,
    /// as [`Se3::act_inertia`]), again on six entries.
    #[inline(always)]
    pub fn act(&self, x: &Se3) -> SymInertia {
        let r = &x.r;
        let [xx, xy, yy, xz, yz, zz] = self.i;
        // Rows of A = R I (I symmetric).
        let a = |k: usize| {
            let (r0, r1, r2) = (r[(k, 0)], r[(k, 1)], r[(k, 2)]);
            [
                r0 * xx + r1 * xy + r2 * xz,
                r0 * xy + r1 * yy + r2 * yz,
                r0 * xz + r1 * yz + r2 * zz,
            ]
        };
        let (a0, a1, a2) = (a(0), a(1), a(2));
        let dot = |a: &[f64; 3], k: usize| a[0] * r[(k, 0)] + a[1] * r[(k, 1)] + a[2] * r[(k, 2)];
        let h = r * self.h;
        let p = &x.p;
        let m = self.m;
        // With g = h + (m/2) p the shift is symmetric in p and g:
        // (2 h·p + m p·p) δ_ab − (p_a h_b + h_a p_b + m p_a p_b) = 2 p·g δ_ab − (p_a g_b + g_a p_b),
        // two products per entry instead of four.
        let mp = p * m;
        let g = h + mp * 0.5;
        let diag = 2.0 * p.dot(&g);
        let shift = |a: usize, b: usize| -(p[a] * g[b] + g[a] * p[b]);
        let own = |a: usize| diag - 2.0 * (p[a] * g[a]);
        SymInertia {
            m,
            h: h + mp,
            i: [
                dot(&a0, 0) + own(0),
                dot(&a0, 1) + shift(0, 1),
                dot(&a1, 1) + own(1),
                dot(&a0, 2) + shift(0, 2),
                dot(&a1, 2) + shift(1, 2),
                dot(&a2, 2) + own(2),
            ],
        }
    }

    #[inline(always)]
    pub fn add(&self, o: &SymInertia) -> SymInertia {
        let (a, b) = (&self.i, &o.i);
        SymInertia {
            m: self.m + o.m,
            h: self.h + o.h,
            i: [
                a[0] + b[0],
                a[1] + b[1],
                a[2] + b[2],
                a[3] + b[3],
                a[4] + b[4],
                a[5] + b[5],
            ],
        }
    }

    /// `I · v` (momentum): `f = m v − h × ω`, `n = I_o ω + h × v`.
    #[inline(always)]
    pub fn mul_motion(&self, v: &Motion) -> Force {
        let [xx, xy, yy, xz, yz, zz] = self.i;
        let w = &v.ang;
        let iw = Vec3::new(
            xx * w.x + xy * w.y + xz * w.z,
            xy * w.x + yy * w.y + yz * w.z,
            xz * w.x + yz * w.y + zz * w.z,
        );
        Force {
            lin: self.m * v.lin - self.h.cross(w),
            ang: iw + self.h.cross(&v.lin),
        }
    }
}
