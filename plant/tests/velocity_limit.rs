//! The live plant enforces a URDF joint's velocity limit: a pendulum whose limit
//! (0.5 rad/s) is far below its free-fall speed falls at exactly that speed, and the
//! periods in which the limit acted are counted.

use std::path::Path;

use plant::physics::{ChainPhysics, Physics};
use shared::scenario::Scenario;

const LIMIT: f64 = 0.5;

fn pendulum() -> (ChainPhysics, Scenario) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/slow-pendulum.toml");
    let sc = Scenario::load(Some(&path)).unwrap_or_else(|e| panic!("{e}"));
    let model = sc.urdf.as_ref().expect("a URDF scenario").as_ref().clone();
    (ChainPhysics::new(model, &sc), sc)
}

/// Zero torque for `cycles` periods; (q, q̇) after each.
fn fall(phys: &mut ChainPhysics, sc: &Scenario, cycles: usize) -> Vec<(f64, f64)> {
    let dt = sc.run.dt();
    let substeps = sc.run.substeps.max(1) as usize;
    (0..cycles)
        .map(|_| {
            let ok = phys.check(&[0.0]);
            assert!(ok.is_ok(), "zero torque is within the effort limit");
            phys.advance(ok, &[0.0; 3], dt, substeps);
            (phys.q()[0], phys.qd()[0])
        })
        .collect()
}

#[test]
fn a_falling_joint_never_exceeds_its_velocity_limit() {
    let (mut phys, sc) = pendulum();
    let path = fall(&mut phys, &sc, 1000);
    let fastest = path.iter().map(|(_, v)| v.abs()).fold(0.0, f64::max);
    // Without the clamp the bob passes 0.5 rad/s after ≈ 25 ms and reaches ≈ 6 rad/s.
    assert!(fastest <= LIMIT * (1.0 + 1e-12), "|q̇| reached {fastest}");
    assert!(
        fastest >= LIMIT * (1.0 - 1e-12),
        "the limit is reached: {fastest}"
    );
    let lc = phys.limit_cycles();
    assert!(lc.velocity > 900, "{lc:?}");
    assert_eq!(lc.position, 0, "{lc:?}");
}

#[test]
fn at_the_limit_the_joint_moves_at_the_limit_speed() {
    let (mut phys, sc) = pendulum();
    let path = fall(&mut phys, &sc, 1000);
    // After 1 s the angle covered is at most LIMIT · t, and since the limit is reached
    // within ≈ 0.05 s it is within 0.05 · LIMIT of it (free fall: ≈ 1.6 rad).
    let (q, _) = path[999];
    let covered = q.abs();
    assert!(
        covered <= LIMIT * 1.0 + 1e-9,
        "covered {covered} rad in 1 s"
    );
    assert!(covered >= LIMIT * 0.95, "covered {covered} rad in 1 s");
    // Gravity at q = 0 (arm along +x, axis +y) turns it toward −z: q̇ > 0 about +y
    // moves +x toward −z.
    assert!(q > 0.0, "falls the gravity way: q = {q}");
}
