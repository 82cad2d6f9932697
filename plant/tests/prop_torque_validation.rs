//! Property test of the plant's torque validation: nothing non-finite or beyond the
//! limit ever passes, and everything finite within the limit passes unchanged.

use plant::fallback::{validate, Fault};
use proptest::prelude::*;

fn entry() -> impl Strategy<Value = f64> {
    prop_oneof![
        -200.0f64..200.0,
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(f64::NEG_INFINITY),
        Just(1e9),
        Just(-1e9),
        Just(100.0),
        any::<f64>(),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]
    #[test]
    fn only_finite_in_limit_torques_pass(t in prop::array::uniform4(entry()), lim in 1.0f64..150.0) {
        let limit = [lim, lim * 0.5, lim, 100.0];
        match validate(&t, &limit) {
            Ok(v) => {
                for i in 0..4 {
                    prop_assert!(t[i].is_finite() && t[i].abs() <= limit[i]);
                    prop_assert_eq!(v[i].to_bits(), t[i].to_bits());
                }
            }
            Err(Fault::NonFinite) => prop_assert!(t.iter().any(|x| !x.is_finite())),
            Err(Fault::OverLimit) => prop_assert!((0..4).any(|i| t[i].is_finite() && t[i].abs() > limit[i])),
            Err(Fault::Missing) => prop_assert!(false, "validate never reports Missing"),
        }
    }
}
