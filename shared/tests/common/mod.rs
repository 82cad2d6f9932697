//! Shared checks for the model tests: a seeded PRNG and robot-independent identities
//! (regressor, Christoffel structure, finite-difference derivatives).
#![allow(dead_code)]

use hilo_model::model::{Mat4, RobotModel, Vec4};
use nalgebra::{SMatrix, SVector};

/// splitmix64: tiny, seeded, good enough for test states.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Rng(seed)
    }
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        let u = (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
        lo + (hi - lo) * u
    }
    pub fn vec4(&mut self, lo: f64, hi: f64) -> Vec4 {
        Vec4::new(
            self.uniform(lo, hi),
            self.uniform(lo, hi),
            self.uniform(lo, hi),
            self.uniform(lo, hi),
        )
    }
    pub fn angles(&mut self) -> Vec4 {
        self.vec4(-std::f64::consts::PI, std::f64::consts::PI)
    }
}

pub fn rel_err<const R: usize, const C: usize>(
    a: &SMatrix<f64, R, C>,
    b: &SMatrix<f64, R, C>,
) -> f64 {
    (a - b).amax() / b.amax().max(1e-300)
}

/// `Y(q, q̇, v, a) Θ = M a + C v + G` at `n` random states with v ≠ q̇.
pub fn check_regressor<R: RobotModel<TD, NP>, const TD: usize, const NP: usize>(
    r: &R,
    rng: &mut Rng,
    n: usize,
) {
    let theta = r.theta();
    let mut worst = 0.0f64;
    for _ in 0..n {
        let q = rng.angles();
        let qd = rng.vec4(-3.0, 3.0);
        let v = rng.vec4(-3.0, 3.0);
        let a = rng.vec4(-5.0, 5.0);
        let lhs = r.regressor(&q, &qd, &v, &a) * theta;
        let rhs = r.mass_matrix(&q) * a + r.coriolis(&q, &qd) * v + r.gravity(&q);
        let e = (lhs - rhs).amax() / rhs.amax();
        worst = worst.max(e);
        assert!(
            e <= 1e-12,
            "{}: Y Θ vs M a + C v + G: rel err {e:e} at q={q:?} qd={qd:?}",
            r.name()
        );
        // v = q̇, a = q̈ is the inverse dynamics.
        let tau = r.inverse_dynamics(&q, &qd, &a);
        let y = r.regressor(&q, &qd, &qd, &a) * theta;
        let e2 = (tau - y).amax() / tau.amax();
        assert!(
            e2 <= 1e-12,
            "{}: inverse dynamics vs Y(q,q̇,q̇,q̈)Θ: {e2:e}",
            r.name()
        );
    }
    eprintln!(
        "{}: regressor worst rel err {worst:e} over {n} states",
        r.name()
    );
}

/// The overridden inverse/forward dynamics agree with the trait's matrix defaults, and
/// forward ∘ inverse = identity.
pub fn check_dynamics_consistency<R: RobotModel<TD, NP>, const TD: usize, const NP: usize>(
    r: &R,
    rng: &mut Rng,
    n: usize,
) {
    for _ in 0..n {
        let q = rng.angles();
        let qd = rng.vec4(-3.0, 3.0);
        let qdd = rng.vec4(-5.0, 5.0);
        let m = r.mass_matrix(&q);
        let tau_ref = m * qdd + r.coriolis(&q, &qd) * qd + r.gravity(&q);
        let tau = r.inverse_dynamics(&q, &qd, &qdd);
        assert!(
            rel_err(&tau, &tau_ref) < 1e-12,
            "{}: inverse dynamics override",
            r.name()
        );
        let back = r.forward_dynamics(&q, &qd, &tau).expect("M is PD");
        assert!(
            (back - qdd).amax() < 1e-8 * (1.0 + qdd.amax()),
            "{}: FD∘ID: {back:?} vs {qdd:?}",
            r.name()
        );
        // Against nalgebra's own Cholesky.
        let rhs = tau - r.coriolis(&q, &qd) * qd - r.gravity(&q);
        let ref_qdd = m.cholesky().expect("PD").solve(&rhs);
        assert!((back - ref_qdd).amax() < 1e-9 * (1.0 + ref_qdd.amax()));
    }
}

/// M symmetric positive definite.
pub fn check_mass_matrix<R: RobotModel<TD, NP>, const TD: usize, const NP: usize>(
    r: &R,
    rng: &mut Rng,
    n: usize,
) {
    for _ in 0..n {
        let q = rng.angles();
        let m = r.mass_matrix(&q);
        assert!(
            (m - m.transpose()).amax() == 0.0,
            "{}: M not symmetric",
            r.name()
        );
        let eig = m.symmetric_eigen();
        let min = eig.eigenvalues.min();
        assert!(
            min > 0.0,
            "{}: M not PD (min eigenvalue {min}) at {q:?}",
            r.name()
        );
    }
}

/// `Ṁ − 2C` skew-symmetric (Ṁ by central differences along q̇), and C equals the
/// Christoffel matrix of finite-difference ∂M/∂q.
pub fn check_coriolis<R: RobotModel<TD, NP>, const TD: usize, const NP: usize>(
    r: &R,
    rng: &mut Rng,
    n: usize,
) {
    let h = 1e-6;
    for _ in 0..n {
        let q = rng.angles();
        let qd = rng.vec4(-3.0, 3.0);
        let mdot = (r.mass_matrix(&(q + qd * h)) - r.mass_matrix(&(q - qd * h))) / (2.0 * h);
        let c = r.coriolis(&q, &qd);
        let n_mat = mdot - 2.0 * c;
        let skew = n_mat + n_mat.transpose();
        let scale = c.amax().max(mdot.amax()).max(1e-12);
        assert!(
            skew.amax() / scale < 1e-7,
            "{}: Ṁ−2C not skew: {skew}",
            r.name()
        );
        // Christoffel symbols from ∂M/∂q_k.
        let mut dm = [Mat4::zeros(); 4];
        for (k, dmk) in dm.iter_mut().enumerate() {
            let mut e = Vec4::zeros();
            e[k] = h;
            *dmk = (r.mass_matrix(&(q + e)) - r.mass_matrix(&(q - e))) / (2.0 * h);
        }
        let mut c_ref = Mat4::zeros();
        for i in 0..4 {
            for j in 0..4 {
                let mut s = 0.0;
                for k in 0..4 {
                    s += 0.5 * (dm[k][(i, j)] + dm[j][(i, k)] - dm[i][(k, j)]) * qd[k];
                }
                c_ref[(i, j)] = s;
            }
        }
        assert!(
            (c - c_ref).amax() / scale < 1e-7,
            "{}: C vs Christoffel(FD M):\n{c}\n{c_ref}",
            r.name()
        );
    }
}

/// `G = ∂V/∂q`, `J = ∂FK/∂q`, `J̇ = dJ/dt`, `J̇ q̇`, against central differences.
pub fn check_derivatives<R: RobotModel<TD, NP>, const TD: usize, const NP: usize>(
    r: &R,
    rng: &mut Rng,
    n: usize,
) {
    let h = 1e-6;
    for _ in 0..n {
        let q = rng.angles();
        let qd = rng.vec4(-3.0, 3.0);
        let g = r.gravity(&q);
        let j = r.jacobian(&q);
        let mut g_fd = Vec4::zeros();
        let mut j_fd = SMatrix::<f64, TD, 4>::zeros();
        for k in 0..4 {
            let mut e = Vec4::zeros();
            e[k] = h;
            g_fd[k] = (r.potential_energy(&(q + e)) - r.potential_energy(&(q - e))) / (2.0 * h);
            let col: SVector<f64, TD> =
                (r.forward_kinematics(&(q + e)) - r.forward_kinematics(&(q - e))) / (2.0 * h);
            j_fd.set_column(k, &col);
        }
        assert!(
            (g - g_fd).amax() < 1e-6 * (1.0 + g.amax()),
            "{}: G vs ∂V/∂q: {g:?} {g_fd:?}",
            r.name()
        );
        assert!(
            (j - j_fd).amax() < 1e-8 * (1.0 + j.amax()),
            "{}: J vs ∂FK/∂q",
            r.name()
        );
        let jdot = r.jacobian_dot(&q, &qd);
        let jdot_fd = (r.jacobian(&(q + qd * h)) - r.jacobian(&(q - qd * h))) / (2.0 * h);
        assert!(
            (jdot - jdot_fd).amax() < 1e-7 * (1.0 + jdot.amax()),
            "{}: J̇ vs FD",
            r.name()
        );
        // J̇ q̇ = d²x/dt² along the straight line q + t q̇ (q̈ = 0): second central difference.
        let jdqd = r.jdot_qdot(&q, &qd);
        let h2 = 1e-4;
        let x_dd = (r.forward_kinematics(&(q + qd * h2)) - 2.0 * r.forward_kinematics(&q)
            + r.forward_kinematics(&(q - qd * h2)))
            / (h2 * h2);
        assert!(
            (jdqd - jdot * qd).amax() < 1e-12 * (1.0 + jdqd.amax()),
            "{}: J̇q̇ vs J̇·q̇",
            r.name()
        );
        assert!(
            (jdqd - x_dd).amax() < 1e-5 * (1.0 + jdqd.amax()),
            "{}: J̇q̇ vs FD: {jdqd:?} {x_dd:?}",
            r.name()
        );
    }
}

/// Kinetic energy `½ q̇ᵀ M q̇` equals `ke_ref(q, q̇)` computed independently from the
/// physical chain (body velocities by finite differences).
pub fn check_kinetic_energy<R: RobotModel<TD, NP>, const TD: usize, const NP: usize>(
    r: &R,
    rng: &mut Rng,
    n: usize,
    ke_ref: impl Fn(&Vec4, &Vec4) -> f64,
) {
    for _ in 0..n {
        let q = rng.angles();
        let qd = rng.vec4(-3.0, 3.0);
        let ke = r.kinetic_energy(&q, &qd);
        let ke_chain = ke_ref(&q, &qd);
        assert!(
            (ke - ke_chain).abs() < 1e-7 * ke.abs().max(1e-9),
            "{}: KE {ke} vs chain {ke_chain}",
            r.name()
        );
    }
}

/// All robot-independent checks.
pub fn check_all<R: RobotModel<TD, NP>, const TD: usize, const NP: usize>(
    r: &R,
    seed: u64,
    n_regressor: usize,
) {
    let mut rng = Rng::new(seed);
    check_regressor(r, &mut rng, n_regressor);
    check_dynamics_consistency(r, &mut rng, 200);
    check_mass_matrix(r, &mut rng, 200);
    check_coriolis(r, &mut rng, 200);
    check_derivatives(r, &mut rng, 200);
}
