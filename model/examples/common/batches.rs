//! The timing method both rbd examples share with scripts/bench_pinocchio.cpp: 2000
//! warm-up calls, then the median of 51 batches of 2000 calls — a batch median discards
//! the batches a preemption hit, which a mean does not — and the inputs drawn by one
//! xorshift, uniform in (−s, s) like Eigen's `Random() * s`.

use std::time::Instant;

/// ns per call of `f(i)`, the median over the batches (`i` counts the calls).
pub fn median_ns(mut f: impl FnMut(usize)) -> f64 {
    const BATCHES: usize = 51;
    const CALLS: usize = 2000;
    for w in 0..2000 {
        f(w);
    }
    let mut per_call: Vec<f64> = (0..BATCHES)
        .map(|_| {
            let t0 = Instant::now();
            for i in 0..CALLS {
                f(i);
            }
            t0.elapsed().as_nanos() as f64 / CALLS as f64
        })
        .collect();
    per_call.sort_by(f64::total_cmp);
    per_call[BATCHES / 2]
}

/// The shared pseudo-random stream: call it with `s` for a value in (−s, s).
pub fn uniform() -> impl FnMut(f64) -> f64 {
    let mut x = 0x243f6a8885a308d3_u64;
    move |s: f64| {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        s * ((x >> 11) as f64 / (1u64 << 52) as f64 - 1.0)
    }
}
