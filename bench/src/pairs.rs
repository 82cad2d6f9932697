//! Headline ratios from interleaved pairs. One cell and one baseline, minutes apart,
//! give a ratio that moves with whatever else the machine did in between (seven runs of
//! `loop_vs_iceoryx2_p50` spread over 1.06–1.43). So the bench runs the ratios' inputs
//! as N short rounds, loop cells and baselines alternating within each round (and the
//! order reversed every other round, so a slow drift of the load does not favour one
//! side), computes every ratio per round, and reports the median of the rounds with
//! their min–max beside it. Pure: fed the measured cells and baselines.

use std::collections::BTreeSet;

use serde::{Deserialize, Serialize};

use super::matrix::CellResult;
use super::report::{compute_ratios, Baseline, Ratios};

/// Min and max of one paired figure over the pairs, and how many pairs had it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Spread {
    pub min: f64,
    pub max: f64,
    pub pairs: u32,
}

/// Median and spread of `values` (non-finite ones dropped); `None` if none is left.
/// An even count takes the mean of the two middle values.
pub fn median_spread(values: &[f64]) -> Option<(f64, Spread)> {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    let median = if n % 2 == 1 {
        v[n / 2]
    } else {
        (v[n / 2 - 1] + v[n / 2]) / 2.0
    };
    Some((
        median,
        Spread {
            min: v[0],
            max: v[n - 1],
            pairs: n as u32,
        },
    ))
}

/// The figures taken as the median of the pairs (every f64 of [`Ratios`]; the compute
/// tail is a property of each controller's own cell, not a ratio of two runs).
type Field = (&'static str, fn(&mut Ratios) -> &mut Option<f64>);
pub const PAIRED: &[Field] = &[
    ("loop_vs_iceoryx2_p50", |r| &mut r.loop_vs_iceoryx2_p50),
    ("loop_vs_uds_p50", |r| &mut r.loop_vs_uds_p50),
    ("loop_vs_uds_spin_p50", |r| &mut r.loop_vs_uds_spin_p50),
    ("loop_vs_floor_p50", |r| &mut r.loop_vs_floor_p50),
    ("wake_vs_nanosleep_p99", |r| &mut r.wake_vs_nanosleep_p99),
    ("wake_vs_nanosleep_p99_event", |r| {
        &mut r.wake_vs_nanosleep_p99_event
    }),
    ("loop_transport_vs_iceoryx2_p50", |r| {
        &mut r.loop_transport_vs_iceoryx2_p50
    }),
    ("hybrid_vs_spin_lockstep_p50", |r| {
        &mut r.hybrid_vs_spin_lockstep_p50
    }),
    ("hybrid_vs_uds_p50", |r| &mut r.hybrid_vs_uds_p50),
    ("hybrid_vs_spin_paced1k_p50", |r| {
        &mut r.hybrid_vs_spin_paced1k_p50
    }),
    ("wake_vs_nanosleep_p99_hybrid", |r| {
        &mut r.wake_vs_nanosleep_p99_hybrid
    }),
    ("paced1k_hybrid_cpu_plant_pct", |r| {
        &mut r.paced1k_hybrid_cpu_plant_pct
    }),
    ("paced1k_hybrid_cpu_controller_pct", |r| {
        &mut r.paced1k_hybrid_cpu_controller_pct
    }),
];

/// Combine per-pair ratios: each paired figure becomes the median of the pairs that
/// have it, with its spread under `<key>_spread`.
pub fn combine(per_pair: &[Ratios]) -> Ratios {
    let mut out = Ratios {
        pairs: per_pair.len() as u32,
        ..Ratios::default()
    };
    for (key, field) in PAIRED {
        let vals: Vec<f64> = per_pair
            .iter()
            .filter_map(|r| *field(&mut r.clone()))
            .collect();
        if let Some((m, s)) = median_spread(&vals) {
            *field(&mut out) = Some(m);
            out.spread.insert(format!("{key}_spread"), s);
        }
    }
    out
}

/// The run's ratios: the median over the pairs if the run has pairs (cells and
/// baselines tagged with a pair number); otherwise (an older run's JSON) from the one
/// reference cell and baseline of each kind. The compute tail is always over all cells.
pub fn paired_ratios(cells: &[CellResult], bl: &[Baseline], reference: &str) -> Ratios {
    let all = compute_ratios(cells, bl, reference);
    let rounds: BTreeSet<u32> = cells
        .iter()
        .filter_map(|c| c.pair)
        .chain(bl.iter().filter_map(|b| b.pair))
        .collect();
    if rounds.is_empty() {
        return all;
    }
    let per: Vec<Ratios> = rounds
        .iter()
        .map(|&k| {
            let c: Vec<CellResult> = cells
                .iter()
                .filter(|c| c.pair == Some(k))
                .cloned()
                .collect();
            let b: Vec<Baseline> = bl.iter().filter(|b| b.pair == Some(k)).cloned().collect();
            compute_ratios(&c, &b, reference)
        })
        .collect();
    let mut out = combine(&per);
    out.compute_p999_ns_max = all.compute_p999_ns_max;
    out.compute_p999_ns_max_4dof = all.compute_p999_ns_max_4dof;
    // A ratio the pairs do not cover (the floor is not in them) keeps its single value.
    for (_, field) in PAIRED {
        if field(&mut out).is_none() {
            *field(&mut out) = *field(&mut all.clone());
        }
    }
    out
}

/// "1.21 (1.15–1.30, 5 pairs)", or just the value when it has no spread.
pub fn fmt_with_spread(r: &Ratios, key: &str, value: Option<f64>) -> String {
    let v = super::report::fmt_ratio(value);
    match r.spread.get(&format!("{key}_spread")) {
        Some(s) if value.is_some() => format!(
            "{v} ({}–{}, {} pairs)",
            super::report::fmt_ratio(Some(s.min)),
            super::report::fmt_ratio(Some(s.max)),
            s.pairs
        ),
        _ => v,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::baselines::PeerResult;
    use shared::histogram::Summary;

    #[test]
    fn median_of_odd_and_even_counts_and_the_spread() {
        let (m, s) = median_spread(&[1.43, 1.06, 1.2, 1.1, 1.3]).unwrap();
        assert_eq!(m, 1.2);
        assert_eq!((s.min, s.max, s.pairs), (1.06, 1.43, 5));
        let (m, s) = median_spread(&[4.0, 1.0, 3.0, 2.0]).unwrap();
        assert_eq!(m, 2.5);
        assert_eq!((s.min, s.max, s.pairs), (1.0, 4.0, 4));
        // A pair that could not compute the ratio does not count.
        let (m, s) = median_spread(&[f64::NAN, 2.0, f64::INFINITY]).unwrap();
        assert_eq!((m, s.pairs), (2.0, 1));
        assert!(median_spread(&[]).is_none());
    }

    #[test]
    fn one_outlier_pair_moves_the_median_not_the_headline() {
        let per: Vec<Ratios> = [1.10, 1.12, 1.66, 1.09, 1.11]
            .iter()
            .map(|&x| Ratios {
                loop_vs_iceoryx2_p50: Some(x),
                ..Ratios::default()
            })
            .collect();
        let r = combine(&per);
        assert_eq!(r.loop_vs_iceoryx2_p50, Some(1.11));
        assert_eq!(r.pairs, 5);
        let s = r.spread["loop_vs_iceoryx2_p50_spread"];
        assert_eq!((s.min, s.max, s.pairs), (1.09, 1.66, 5));
        // A figure no pair had stays null, with no spread key.
        assert_eq!(r.loop_vs_uds_p50, None);
        assert!(!r.spread.contains_key("loop_vs_uds_p50_spread"));
        // The spread sits beside its key in the JSON.
        let j = serde_json::to_value(&r).unwrap();
        assert_eq!(j["loop_vs_iceoryx2_p50_spread"]["max"], 1.66);
        let back: Ratios = serde_json::from_value(j).unwrap();
        assert_eq!(back, r);
        assert_eq!(
            fmt_with_spread(&r, "loop_vs_iceoryx2_p50", r.loop_vs_iceoryx2_p50),
            "1.110 (1.090–1.660, 5 pairs)"
        );
    }

    fn sum(p50: u64, p99: u64) -> Summary {
        Summary {
            p50,
            p90: p50,
            p99,
            p999: p99,
            p9999: p99,
            max: p99,
            count: 1000,
        }
    }

    fn spin_cell(pair: Option<u32>, p50: u64) -> CellResult {
        CellResult {
            id: format!("spin-lockstep-fl-pd-mon0-rt{pair:?}"),
            wait: "spin".into(),
            mode: "lockstep".into(),
            scenario: "fl-pd".into(),
            rt: true,
            round_trip_ns: sum(p50, p50 * 2),
            compute_ns: sum(200, 400),
            pair,
            ..CellResult::default()
        }
    }

    fn iox(pair: Option<u32>, p50: u64) -> Baseline {
        Baseline {
            kind: "iceoryx2".into(),
            wait: "spin".into(),
            rt: true,
            result: PeerResult {
                iters: 1000,
                latency_ns: sum(p50, p50),
                ..PeerResult::default()
            },
            pair,
            ..Baseline::default()
        }
    }

    #[test]
    fn each_pair_is_its_own_cell_over_its_own_baseline() {
        // Pair 1 ran while the machine was slow for both sides: 4000 / 3200 = 1.25.
        // A ratio across pairs (pair 1's cell over pair 0's baseline) would be 2.5.
        let cells = vec![
            spin_cell(Some(0), 2000),
            spin_cell(Some(1), 4000),
            spin_cell(Some(2), 2100),
        ];
        let bl = vec![iox(Some(0), 1600), iox(Some(1), 3200), iox(Some(2), 1500)];
        let r = paired_ratios(&cells, &bl, "fl-pd");
        assert_eq!(r.loop_vs_iceoryx2_p50, Some(1.25));
        let s = r.spread["loop_vs_iceoryx2_p50_spread"];
        assert_eq!((s.min, s.max, s.pairs), (1.25, 1.4, 3));
        assert_eq!(r.pairs, 3);
        assert_eq!(r.compute_p999_ns_max, Some(400));
        // Without pair tags (an older JSON): the single reference cell and baseline.
        let r = paired_ratios(&[spin_cell(None, 2000)], &[iox(None, 1000)], "fl-pd");
        assert_eq!((r.loop_vs_iceoryx2_p50, r.pairs), (Some(2.0), 0));
        assert!(r.spread.is_empty());
    }
}
