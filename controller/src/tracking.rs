//! Tracking-error bookkeeping: a ring buffer sized at configure time, so the loop
//! never allocates; at the end, figures over the last 2 s (or the last half of a
//! shorter run).

use shared::report::Tracking;

#[derive(Clone, Copy, Debug, Default)]
struct Sample {
    joint_sq: f64,
    joint_max: f64,
    task_sq: f64,
}

pub struct TrackingWindow {
    buf: Vec<Sample>,
    head: usize,
    len: usize,
    total: u64,
    rate_hz: f64,
    last_task: f64,
    /// Σ‖X − X_m‖² and its count over the whole run (laws with a reference model).
    model_sq: f64,
    model_n: u64,
}

impl TrackingWindow {
    /// Keep up to `window_s` seconds of samples at `rate_hz`.
    pub fn new(rate_hz: f64, window_s: f64) -> Self {
        let cap = ((rate_hz * window_s).ceil() as usize).max(1);
        TrackingWindow {
            buf: vec![Sample::default(); cap],
            head: 0,
            len: 0,
            total: 0,
            rate_hz,
            last_task: 0.0,
            model_sq: 0.0,
            model_n: 0,
        }
    }

    /// One cycle's errors. A NaN in `joint_err` means the law has no joint reference
    /// (the telemetry convention): the joint figures of a window holding such a cycle
    /// are NaN (`null` in the summary), never 0.
    #[inline]
    pub fn push(&mut self, joint_err: &[f64], task_err_norm: f64) {
        let joint_sq: f64 = joint_err.iter().map(|e| e * e).sum();
        // f64::max drops NaN, so carry "absent" through explicitly.
        let joint_max = if joint_sq.is_nan() {
            f64::NAN
        } else {
            joint_err.iter().fold(0.0f64, |m, e| m.max(e.abs()))
        };
        self.buf[self.head] = Sample {
            joint_sq,
            joint_max,
            task_sq: task_err_norm * task_err_norm,
        };
        self.head = (self.head + 1) % self.buf.len();
        self.len = (self.len + 1).min(self.buf.len());
        self.total += 1;
        self.last_task = task_err_norm;
    }

    /// One cycle's distance from the tip to the law's reference model X_m. Over the
    /// whole run, not the window: the reference model's transient is the part that
    /// shows whether the arm follows it (by the window it has settled).
    #[inline]
    pub fn push_model_err(&mut self, d: f64) {
        self.model_sq += d * d;
        self.model_n += 1;
    }

    /// Figures over the last min(capacity, half of all samples) samples.
    pub fn summary(&self) -> Tracking {
        let n = self
            .len
            .min(((self.total as usize) / 2).max(1))
            .min(self.len);
        if n == 0 {
            return Tracking::default();
        }
        let cap = self.buf.len();
        let (mut js, mut jm, mut ts) = (0.0, 0.0f64, 0.0);
        for i in 0..n {
            let s = &self.buf[(self.head + cap - 1 - i) % cap];
            js += s.joint_sq;
            jm = if s.joint_max.is_nan() || jm.is_nan() {
                f64::NAN
            } else {
                jm.max(s.joint_max)
            };
            ts += s.task_sq;
        }
        Tracking {
            rms_joint_rad: (js / n as f64).sqrt(),
            max_joint_rad: jm,
            rms_task_m: (ts / n as f64).sqrt(),
            final_task_m: self.last_task,
            window_s: n as f64 / self.rate_hz,
            rms_model_m: (self.model_n > 0).then(|| (self.model_sq / self.model_n as f64).sqrt()),
        }
    }
}

/// Run-long figures of the estimate and the arm: mean ‖Θ̂̇‖ over the first and over
/// the last second, mean manipulability, the largest ‖Θ̂‖. Fixed memory (a one-second
/// ring buffer sized at configure time).
pub struct RunMeans {
    t_first: Option<f64>,
    first_sum: f64,
    first_n: u64,
    last: Vec<f64>,
    head: usize,
    len: usize,
    w_sum: f64,
    w_n: u64,
    theta_norm_max: f64,
}

impl RunMeans {
    pub fn new(rate_hz: f64) -> Self {
        RunMeans {
            t_first: None,
            first_sum: 0.0,
            first_n: 0,
            last: vec![0.0; (rate_hz.ceil() as usize).max(1)],
            head: 0,
            len: 0,
            w_sum: 0.0,
            w_n: 0,
            theta_norm_max: 0.0,
        }
    }

    #[inline]
    pub fn push(&mut self, t: f64, rate_norm: f64, manipulability: f64, theta_hat: &[f64]) {
        let t0 = *self.t_first.get_or_insert(t);
        if t - t0 < 1.0 {
            self.first_sum += rate_norm;
            self.first_n += 1;
        }
        self.last[self.head] = rate_norm;
        self.head = (self.head + 1) % self.last.len();
        self.len = (self.len + 1).min(self.last.len());
        self.w_sum += manipulability;
        self.w_n += 1;
        let n = theta_hat.iter().map(|v| v * v).sum::<f64>().sqrt();
        self.theta_norm_max = self.theta_norm_max.max(n);
    }

    pub fn rate_first_s(&self) -> f64 {
        self.first_sum / self.first_n.max(1) as f64
    }
    pub fn rate_last_s(&self) -> f64 {
        self.last[..self.len].iter().sum::<f64>() / self.len.max(1) as f64
    }
    pub fn manipulability_mean(&self) -> f64 {
        self.w_sum / self.w_n.max(1) as f64
    }
    pub fn theta_hat_norm_max(&self) -> f64 {
        self.theta_norm_max
    }
}

/// The Lyapunov oracle: follows V over a run and keeps its largest relative rise
/// and the largest ‖Θ̃‖ (for the bound V implies). No allocation after `new`.
#[derive(Clone, Debug, Default)]
pub struct LyapunovWatch {
    v0: Option<f64>,
    v_min: f64,
    max_rise: f64,
    theta_tilde_max: f64,
}

impl LyapunovWatch {
    pub fn new() -> Self {
        Self::default()
    }

    /// A new run: forget the last one's V.
    pub fn restart(&mut self) {
        *self = Self::default();
    }

    /// V at this cycle (`None`: the law has none) and Θ̂ against the true Θ.
    #[inline]
    pub fn push(&mut self, v: Option<f64>, theta_hat: &[f64], theta: &[f64]) {
        let Some(v) = v.filter(|v| v.is_finite()) else {
            return;
        };
        match self.v0 {
            None => {
                self.v0 = Some(v);
                self.v_min = v;
            }
            Some(_) => {
                if self.v_min > 0.0 {
                    self.max_rise = self.max_rise.max((v - self.v_min) / self.v_min);
                }
                self.v_min = self.v_min.min(v);
            }
        }
        if theta_hat.len() == theta.len() {
            let d = theta_hat
                .iter()
                .zip(theta)
                .map(|(a, b)| (a - b) * (a - b))
                .sum::<f64>()
                .sqrt();
            self.theta_tilde_max = self.theta_tilde_max.max(d);
        }
    }

    /// V at the first cycle (None if the law has no V).
    pub fn initial(&self) -> Option<f64> {
        self.v0
    }
    /// `max_k (V_k − min_{j≤k} V_j) / min_{j≤k} V_j` (None if the law has no V).
    pub fn max_rise(&self) -> Option<f64> {
        self.v0.map(|_| self.max_rise)
    }
    pub fn theta_tilde_norm_max(&self) -> Option<f64> {
        self.v0.map(|_| self.theta_tilde_max)
    }
    /// `√(2 Γ_max V(0))`: `½Θ̃ᵀΓ⁻¹Θ̃ ≥ ‖Θ̃‖²/(2Γ_max)` and V never exceeds V(0).
    pub fn theta_tilde_bound(&self, gamma_max: f64) -> Option<f64> {
        self.v0.map(|v0| (2.0 * gamma_max * v0).sqrt())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A V that only falls has rise 0; one bump of 10 % over the running minimum (not
    /// over V(0)) reads 0.1.
    #[test]
    fn lyapunov_rise_is_measured_against_the_running_minimum() {
        let mut w = LyapunovWatch::new();
        for k in 0..100 {
            w.push(Some(10.0 - 0.05 * k as f64), &[1.0], &[1.0]);
        }
        assert_eq!(w.max_rise(), Some(0.0));
        // Minimum so far 5.05; a rise to 5.555 is +10 %.
        w.push(Some(5.05 * 1.1), &[1.0, 2.0], &[1.0, 0.0]);
        assert!((w.max_rise().unwrap() - 0.1).abs() < 1e-12);
        assert_eq!(w.initial(), Some(10.0));
        assert!((w.theta_tilde_norm_max().unwrap() - 2.0).abs() < 1e-12);
        assert!((w.theta_tilde_bound(0.5).unwrap() - 10f64.sqrt()).abs() < 1e-12);
        let mut none = LyapunovWatch::new();
        none.push(None, &[], &[]);
        assert_eq!(none.max_rise(), None);
    }

    /// A cycle without a joint reference makes the window's joint figures absent.
    #[test]
    fn absent_joint_reference_reads_nan_not_zero() {
        let mut w = TrackingWindow::new(100.0, 2.0);
        for _ in 0..10 {
            w.push(&[f64::NAN; 4], 0.01);
        }
        let s = w.summary();
        assert!(
            s.rms_joint_rad.is_nan() && s.max_joint_rad.is_nan(),
            "{s:?}"
        );
        assert!((s.rms_task_m - 0.01).abs() < 1e-12);
        let json = serde_json::to_value(&s).unwrap();
        assert!(json["rms_joint_rad"].is_null());
        let back: shared::report::Tracking = serde_json::from_value(json).unwrap();
        assert!(back.rms_joint_rad.is_nan());
    }

    #[test]
    fn window_covers_the_last_two_seconds_only() {
        let mut w = TrackingWindow::new(100.0, 2.0);
        // 8 s: large errors first, then 1e-3 everywhere for the last 2 s.
        for k in 0..800 {
            let e = if k < 600 { 1.0 } else { 1e-3 };
            w.push(&[e, 0.0, 0.0, 0.0], 2.0 * e);
        }
        let s = w.summary();
        assert!((s.rms_joint_rad - 1e-3).abs() < 1e-12, "{s:?}");
        assert!((s.rms_task_m - 2e-3).abs() < 1e-12);
        assert!((s.window_s - 2.0).abs() < 1e-12);
    }

    /// The reference-model figure covers the whole run (not the window) and is absent
    /// (`null`) for a law that never reported an X_m.
    #[test]
    fn model_error_covers_the_whole_run_and_is_absent_without_a_model() {
        let mut w = TrackingWindow::new(100.0, 2.0);
        for k in 0..800 {
            w.push(&[0.0; 4], 0.0);
            // 3e-2 in the first 2 s, 0 after: the run-long RMS is 3e-2·√(200/800).
            w.push_model_err(if k < 200 { 3e-2 } else { 0.0 });
        }
        let s = w.summary();
        assert!((s.rms_model_m.unwrap() - 1.5e-2).abs() < 1e-12, "{s:?}");
        let mut none = TrackingWindow::new(100.0, 2.0);
        none.push(&[0.0; 4], 0.0);
        let json = serde_json::to_value(none.summary()).unwrap();
        assert!(json["rms_model_m"].is_null(), "{json}");
    }

    #[test]
    fn run_means_cover_the_first_and_last_second() {
        let mut m = RunMeans::new(100.0);
        // 5 s at 100 Hz: rate 10 in the first second, 1 in the last, 5 between.
        for k in 0..500 {
            let t = k as f64 / 100.0;
            let r = if t < 1.0 {
                10.0
            } else if t >= 4.0 {
                1.0
            } else {
                5.0
            };
            m.push(t, r, 0.5, &[3.0, 4.0]);
        }
        assert!((m.rate_first_s() - 10.0).abs() < 1e-12);
        assert!((m.rate_last_s() - 1.0).abs() < 1e-12);
        assert!((m.manipulability_mean() - 0.5).abs() < 1e-12);
        assert!((m.theta_hat_norm_max() - 5.0).abs() < 1e-12);
    }

    #[test]
    fn short_runs_use_their_last_half() {
        let mut w = TrackingWindow::new(100.0, 2.0);
        for k in 0..100 {
            let e = if k < 50 { 1.0 } else { 0.5 };
            w.push(&[0.0, e, 0.0, 0.0], 0.0);
        }
        let s = w.summary();
        assert!((s.window_s - 0.5).abs() < 1e-12);
        assert!((s.max_joint_rad - 0.5).abs() < 1e-12);
    }
}
