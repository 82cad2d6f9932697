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
        }
    }

    #[inline]
    pub fn push(&mut self, joint_err: &[f64; 4], task_err_norm: f64) {
        let joint_sq: f64 = joint_err.iter().map(|e| e * e).sum();
        let joint_max = joint_err.iter().fold(0.0f64, |m, e| m.max(e.abs()));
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
            jm = jm.max(s.joint_max);
            ts += s.task_sq;
        }
        Tracking {
            rms_joint_rad: (js / n as f64).sqrt(),
            max_joint_rad: jm,
            rms_task_m: (ts / n as f64).sqrt(),
            final_task_m: self.last_task,
            window_s: n as f64 / self.rate_hz,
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

#[cfg(test)]
mod tests {
    use super::*;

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
