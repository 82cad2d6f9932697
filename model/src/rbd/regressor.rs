//! The Slotine–Li regressor `Y(q, q̇, v, a)` (n × 10n) with
//! `Y Θ = M(q) a + C(q, q̇) v + G(q)` for independent `v`, `a`, `C` the Christoffel
//! matrix of [`super::coriolis`].
//!
//! Θ stacks, per body i (the link moved by joint i, rigidly attached links merged), the
//! standard inertial parameters in the body frame about its origin, Pinocchio's order
//! `[m, m cx, m cy, m cz, Ixx, Ixy, Iyy, Ixz, Iyz, Izz]` ([`super::Model::parameters`]).
//! The body force of the reference recursion is linear in them, `fᵢ = Φᵢ θᵢ`, with
//! `Φᵢ = A(ᾱᵢ) + ½ (Vᵢ ×* A(Wᵢ) + Wᵢ ×* A(Vᵢ))` and `I x = A(x) θ`; block (j, i) of Y
//! is `Sⱼᵀ ⱼX*ᵢ Φᵢ` for j ≤ i (zero above the chain).

use super::coriolis::reference_forward;
use super::data::Data;
use super::model::Model;
use super::spatial::{Force, Motion, Vec3};

/// The 10 columns of `A(x)`: the force `I(θ) x` is `Σ_k θ_k A(x)_k`.
#[inline(always)]
fn a_columns(x: &Motion) -> [Force; 10] {
    let (v, w) = (&x.lin, &x.ang);
    let z = Vec3::zeros();
    let e = [Vec3::x(), Vec3::y(), Vec3::z()];
    // f = m v − h × ω = m v + ω × h;  n = I_o ω + h × v.
    let h = |k: usize| Force {
        lin: w.cross(&e[k]),
        ang: e[k].cross(v),
    };
    let n = |x: f64, y: f64, zz: f64| Force {
        lin: z,
        ang: Vec3::new(x, y, zz),
    };
    [
        Force { lin: *v, ang: z },
        h(0),
        h(1),
        h(2),
        n(w.x, 0.0, 0.0),
        n(w.y, w.x, 0.0),
        n(0.0, w.y, 0.0),
        n(w.z, 0.0, w.x),
        n(0.0, w.z, w.y),
        n(0.0, 0.0, w.z),
    ]
}

/// `Y(q, q̇, v, a)` into `data.y` (rows 0..n, columns 0..10n).
pub fn regressor(model: &Model, data: &mut Data, q: &[f64], qd: &[f64], v: &[f64], a: &[f64]) {
    let n = model.nv();
    debug_assert!(q.len() == n && qd.len() == n && v.len() == n && a.len() == n);
    reference_forward(model, data, q, qd, v, a, model.gravity, false);
    for i in 0..n {
        let (vi, wi) = (data.v[i], data.w[i]);
        let base = a_columns(&data.a[i]);
        let av = a_columns(&vi);
        let aw = a_columns(&wi);
        for k in 0..10 {
            let gyro = vi
                .cross_force(&aw[k])
                .add(&wi.cross_force(&av[k]))
                .scale(0.5);
            data.phi[i][k] = base[k].add(&gyro);
        }
    }
    for i in 0..n {
        // Carry body i's columns up the chain: row j gets Sⱼᵀ ⱼX*ᵢ Φᵢ.
        let mut cols = data.phi[i];
        for j in (0..=i).rev() {
            let s = model.joints[j].subspace();
            for (k, col) in cols.iter_mut().enumerate() {
                data.y[(j, 10 * i + k)] = s.dot(col);
                if j > 0 {
                    *col = data.li_m_i[j].act_force(col);
                }
            }
        }
        for j in (i + 1)..n {
            for k in 0..10 {
                data.y[(j, 10 * i + k)] = 0.0;
            }
        }
    }
}
