//! A URDF chain's joint limits as the live plant enforces them after every RK4
//! sub-step: velocity limits are the drives' speed saturation, position limits hard
//! stops. Both are inelastic (they only ever remove kinetic energy), and every
//! control period in which one acted is counted for the run report.

use hilo_model::rbd::{Model, MAX_DOF};

use crate::offline::urdf_simulate::State;

/// Control periods in which a limit acted on at least one joint.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LimitCycles {
    /// A joint was put back on a position limit.
    pub position: u64,
    /// A joint's speed was cut to its velocity limit.
    pub velocity: u64,
}

/// Per joint bounds (±∞ where the URDF gives none) and the period's hits.
pub struct JointLimits {
    n: usize,
    lower: State,
    upper: State,
    /// |q̇| bound, rad/s or m/s; ∞ for a joint without a (positive) velocity limit.
    speed: State,
    hit_position: bool,
    hit_velocity: bool,
    cycles: LimitCycles,
}

impl JointLimits {
    pub fn new(model: &Model) -> Self {
        let mut l = JointLimits {
            n: model.nv(),
            lower: [f64::NEG_INFINITY; MAX_DOF],
            upper: [f64::INFINITY; MAX_DOF],
            speed: [f64::INFINITY; MAX_DOF],
            hit_position: false,
            hit_velocity: false,
            cycles: LimitCycles::default(),
        };
        for (i, j) in model.joints.iter().enumerate() {
            l.lower[i] = j.limits.lower;
            l.upper[i] = j.limits.upper;
            // A zero velocity limit is how some URDF writers spell "none" (urdfdom's
            // default): read as no limit, never as a locked joint.
            if j.limits.velocity.is_finite() && j.limits.velocity > 0.0 {
                l.speed[i] = j.limits.velocity;
            }
        }
        l
    }

    /// After one sub-step of length `h` from (`q0`, `q̇0`) to (`q`, `q̇`). Speed first:
    /// |q̇ᵢ| > q̇ᵢ,max is cut to ±q̇ᵢ,max, keeping the sign — a drive at its speed limit
    /// delivers no torque that would accelerate the joint further, and the excess
    /// kinetic energy is absorbed by it, as by a stop. The RK4 stages inside the
    /// sub-step moved such a joint faster than that, so its position is re-taken as
    /// the trapezoid of the two bounded velocities, `qᵢ = q0ᵢ + h (q̇0ᵢ + q̇ᵢ)/2`: a
    /// saturated joint covers at most q̇ᵢ,max·h per sub-step. Then position: a joint
    /// past a stop is put back on it and its velocity into the stop removed
    /// (continuous joints have none).
    pub fn enforce(&mut self, q0: &State, qd0: &State, h: f64, q: &mut State, qd: &mut State) {
        for i in 0..self.n {
            if qd[i].abs() > self.speed[i] {
                qd[i] = self.speed[i].copysign(qd[i]);
                q[i] = q0[i] + 0.5 * h * (qd0[i] + qd[i]);
                self.hit_velocity = true;
            }
            if q[i] < self.lower[i] {
                q[i] = self.lower[i];
                qd[i] = qd[i].max(0.0);
                self.hit_position = true;
            } else if q[i] > self.upper[i] {
                q[i] = self.upper[i];
                qd[i] = qd[i].min(0.0);
                self.hit_position = true;
            }
        }
    }

    /// Close a control period: count the limits that acted during it.
    pub fn end_period(&mut self) {
        self.cycles.position += u64::from(self.hit_position);
        self.cycles.velocity += u64::from(self.hit_velocity);
        self.hit_position = false;
        self.hit_velocity = false;
    }

    pub fn cycles(&self) -> LimitCycles {
        self.cycles
    }
}
