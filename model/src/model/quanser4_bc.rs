//! The Quanser arm's configuration-space form (seed 000 eqs. 6–7):
//! `τ = M(q) q̈ + B(q)[q̇q̇] + C(q)[q̇²] + G(q)`, where `[q̇q̇]` is the vector of the six
//! products `q̇ᵢq̇ⱼ` (i < j, in the order 12, 13, 14, 23, 24, 34) and `[q̇²]` that of the
//! squares. B (4×6, "Coriolis") and C (4×4, "centrifugal") depend on q alone.
//!
//! Both come from the Christoffel symbols of the first kind of M,
//! `b_kij = ½(∂M_kj/∂qᵢ + ∂M_ki/∂qⱼ − ∂M_ij/∂q_k)`: `B_k,(ij) = 2 b_kij` (i < j, the
//! symmetric pair counted once) and `C_ki = b_kii`. M depends on θ2 and θ3 only, so
//! only ∂M/∂q2 and ∂M/∂q3 are non-zero; they are written out below from the mass
//! matrix of [`Quanser4`] (corrected eq. 1). The model's own `C(q, q̇)` is coded
//! separately (a hand-simplified Christoffel matrix), so `B[q̇q̇] + C[q̇²] = C(q, q̇) q̇`
//! is a check of one against the other.

use nalgebra::SMatrix;

use super::{Mat4, Quanser4, Vec4};

/// Order of the products in `[q̇q̇]` (0-based joint indices).
pub const PAIRS: [(usize, usize); 6] = [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)];

/// B(q) of eq. 6 (4 × 6, columns in [`PAIRS`] order).
pub type BMatrix = SMatrix<f64, 4, 6>;

/// `(∂M/∂q2, ∂M/∂q3)` of the Quanser mass matrix.
pub fn mass_matrix_partials(model: &Quanser4, q: &Vec4) -> (Mat4, Mat4) {
    let [a, k, lkm, i4a, _i1a, i2a, i34a, _, _] = model.theta_array();
    let (s2, c2) = q[1].sin_cos();
    let c3 = q[2].cos();
    let (s23, c23) = (q[1] + q[2]).sin_cos();
    let c2p23 = (2.0 * q[1] + q[2]).cos();
    // M11 = I1A + I2A s2² + (I3A+I4A) c23² + A c2² + K s23² − 2 λ2Km c2 s23
    let d11_2 = 2.0 * (i2a - a) * s2 * c2 + 2.0 * (k - i34a) * s23 * c23 - 2.0 * lkm * c2p23;
    let d11_3 = 2.0 * (k - i34a) * s23 * c23 - 2.0 * lkm * c2 * c23;
    // M14 = −I4A c23; M22 = A + K − 2 λ2Km s3; M23 = K − λ2Km s3.
    let d14 = i4a * s23;
    let mut dm2 = Mat4::zeros();
    dm2[(0, 0)] = d11_2;
    dm2[(0, 3)] = d14;
    dm2[(3, 0)] = d14;
    let mut dm3 = Mat4::zeros();
    dm3[(0, 0)] = d11_3;
    dm3[(0, 3)] = d14;
    dm3[(3, 0)] = d14;
    dm3[(1, 1)] = -2.0 * lkm * c3;
    dm3[(1, 2)] = -lkm * c3;
    dm3[(2, 1)] = -lkm * c3;
    (dm2, dm3)
}

/// B(q) and C(q) of seed 000 eqs. 6–7.
pub fn coriolis_centrifugal(model: &Quanser4, q: &Vec4) -> (BMatrix, Mat4) {
    let (dm2, dm3) = mass_matrix_partials(model, q);
    let dm = |i: usize| -> Mat4 {
        match i {
            1 => dm2,
            2 => dm3,
            _ => Mat4::zeros(),
        }
    };
    let gamma = |kk: usize, i: usize, j: usize| -> f64 {
        0.5 * (dm(i)[(kk, j)] + dm(j)[(kk, i)] - dm(kk)[(i, j)])
    };
    let mut b = BMatrix::zeros();
    let mut c = Mat4::zeros();
    for kk in 0..4 {
        for (col, &(i, j)) in PAIRS.iter().enumerate() {
            b[(kk, col)] = 2.0 * gamma(kk, i, j);
        }
        for i in 0..4 {
            c[(kk, i)] = gamma(kk, i, i);
        }
    }
    (b, c)
}

/// `[q̇q̇]` and `[q̇²]` of eq. 6.
pub fn velocity_products(qd: &Vec4) -> (SMatrix<f64, 6, 1>, Vec4) {
    let pairs = SMatrix::<f64, 6, 1>::from_fn(|r, _| qd[PAIRS[r].0] * qd[PAIRS[r].1]);
    (pairs, qd.component_mul(qd))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::RobotModel;
    use crate::params::Quanser4Params;

    fn arm() -> Quanser4 {
        Quanser4::new(Quanser4Params::preset("qarm").unwrap())
    }

    fn states() -> impl Iterator<Item = (Vec4, Vec4)> {
        (0..40).map(|n| {
            let f = n as f64;
            (
                Vec4::new(0.3 * f, 0.7 - 0.11 * f, -0.4 + 0.13 * f, 0.9 * f.sin()),
                Vec4::new(
                    1.1 * f.cos(),
                    -0.6 + 0.07 * f,
                    0.8 * f.sin(),
                    1.5 - 0.05 * f,
                ),
            )
        })
    }

    /// The identity of eq. 6 against the model's own Coriolis matrix.
    #[test]
    fn b_and_c_reproduce_the_models_coriolis_torque() {
        let m = arm();
        for (q, qd) in states() {
            let (b, c) = coriolis_centrifugal(&m, &q);
            let (pairs, squares) = velocity_products(&qd);
            let lhs = b * pairs + c * squares;
            let rhs = m.coriolis(&q, &qd) * qd;
            let scale = 1.0 + rhs.amax();
            assert!(
                (lhs - rhs).amax() < 1e-12 * scale,
                "q {q:?}: {lhs:?} vs {rhs:?}"
            );
        }
    }

    /// ∂M/∂q2, ∂M/∂q3 match central differences of the model's M, and M does not
    /// depend on q1, q4.
    #[test]
    fn mass_matrix_partials_match_finite_differences() {
        let m = arm();
        let h = 1e-6;
        for (q, _) in states() {
            let (d2, d3) = mass_matrix_partials(&m, &q);
            for (i, an) in [(0, Mat4::zeros()), (1, d2), (2, d3), (3, Mat4::zeros())] {
                let mut e = Vec4::zeros();
                e[i] = h;
                let fd = (m.mass_matrix(&(q + e)) - m.mass_matrix(&(q - e))) / (2.0 * h);
                assert!((fd - an).amax() < 1e-7, "∂M/∂q{}: {fd:?} vs {an:?}", i + 1);
            }
        }
    }

    /// The zero pattern of eq. 7: B and C are non-zero exactly where the seed prints a
    /// symbol (the seed's pattern, transcribed here, against the computed matrices).
    #[test]
    fn zero_pattern_is_that_of_eq_7() {
        // 1-based (row, column) of the symbols printed in eq. 7.
        let b_nonzero = [
            (1, 1),
            (1, 2),
            (1, 5),
            (1, 6),
            (2, 3),
            (2, 4),
            (3, 3),
            (4, 1),
            (4, 2),
        ];
        let c_nonzero = [(2, 1), (2, 3), (3, 1), (3, 2)];
        let m = arm();
        for (q, _) in states() {
            let (b, c) = coriolis_centrifugal(&m, &q);
            for r in 0..4 {
                for col in 0..6 {
                    if !b_nonzero.contains(&(r + 1, col + 1)) {
                        assert_eq!(b[(r, col)], 0.0, "B{}{}", r + 1, col + 1);
                    }
                }
                for col in 0..4 {
                    if !c_nonzero.contains(&(r + 1, col + 1)) {
                        assert_eq!(c[(r, col)], 0.0, "C{}{}", r + 1, col + 1);
                    }
                }
            }
        }
        // And the printed entries do occur (somewhere along the states).
        let mut seen_b = [false; 9];
        let mut seen_c = [false; 4];
        for (q, _) in states() {
            let (b, c) = coriolis_centrifugal(&m, &q);
            for (n, &(r, col)) in b_nonzero.iter().enumerate() {
                seen_b[n] |= b[(r - 1, col - 1)].abs() > 1e-9;
            }
            for (n, &(r, col)) in c_nonzero.iter().enumerate() {
                seen_c[n] |= c[(r - 1, col - 1)].abs() > 1e-9;
            }
        }
        assert!(
            seen_b.iter().all(|s| *s) && seen_c.iter().all(|s| *s),
            "{seen_b:?} {seen_c:?}"
        );
    }
}
