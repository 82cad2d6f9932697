#!/usr/bin/env python3
"""Pinocchio reference data for hilo's generic URDF algorithms (hilo-model's rbd).

Loads the committed URDFs models/panda.urdf and models/ur5.urdf with Pinocchio's own
URDF parser, reduces them to the chain hilo models (buildReducedModel, locking every
joint off the root-to-tip path at q = 0: the Panda's two finger joints), evaluates
them at seeded random states, and writes model/tests/data/reference_urdf.json, which
`model/tests/reference_urdf.rs` compares against the Rust algorithms (<= 1e-10).

Rerun (only when the fixtures or the conventions change):

    pip install pin example-robot-data && python3 scripts/gen_reference_urdf.py

cargo test needs neither Python nor Pinocchio: it reads the committed JSON.
"""

import json
import os
import sys

import numpy as np
import pinocchio as pin

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, ".."))
OUT = os.path.join(ROOT, "model", "tests", "data", "reference_urdf.json")
SEED = 20261215
N_STATES = 10
ROBOTS = [
    # (name, file, tip link)
    ("panda", "models/panda.urdf", "panda_hand_tcp"),
    ("ur5", "models/ur5.urdf", "tool0"),
]


def chain_model(path, tip):
    """Pinocchio model of the chain root -> tip: every joint not an ancestor of the
    tip's parent joint is locked at its neutral position (0 for these URDFs)."""
    full = pin.buildModelFromUrdf(path)
    fid = full.getFrameId(tip)
    keep = set()
    j = full.frames[fid].parentJoint
    while j != 0:
        keep.add(j)
        j = full.parents[j]
    lock = [j for j in range(1, full.njoints) if j not in keep]
    for j in lock:
        assert full.joints[j].nq == 1, "only 1-DOF joints are locked here"
    model = pin.buildReducedModel(full, lock, pin.neutral(full)) if lock else full
    assert model.nq == model.nv, "continuous joints (nq = 2) are not in these fixtures"
    return model, model.getFrameId(tip), [full.names[j] for j in lock]


def christoffel_cv(model, data, q, qd, v):
    """C(q, qd) v with C the Christoffel matrix, by polarising Pinocchio's
    velocity-product torque c(x) = nle(q, x) - g(q), a quadratic form in x."""
    cp = pin.nonLinearEffects(model, data, q, qd + v).copy()
    cm = pin.nonLinearEffects(model, data, q, qd - v).copy()
    return (cp - cm) / 4.0


def evaluate(model, fid, rng):
    data = model.createData()
    n = model.nv
    lo = np.maximum(model.lowerPositionLimit, -np.pi)
    hi = np.minimum(model.upperPositionLimit, np.pi)
    q = rng.uniform(lo, hi)
    qd = rng.uniform(-2.0, 2.0, n)
    qdd = rng.uniform(-2.0, 2.0, n)
    v = rng.uniform(-2.0, 2.0, n)
    a = rng.uniform(-2.0, 2.0, n)
    tau_test = rng.uniform(-10.0, 10.0, n)

    tau = pin.rnea(model, data, q, qd, qdd).copy()
    m = pin.crba(model, data, q).copy()
    m = np.triu(m) + np.triu(m, 1).T
    g = pin.computeGeneralizedGravity(model, data, q).copy()
    cqd = pin.nonLinearEffects(model, data, q, qd).copy() - g
    cv = christoffel_cv(model, data, q, qd, v)
    y_theta = m @ a + cv + g
    ddq = pin.aba(model, data, q, qd, tau_test).copy()

    pin.forwardKinematics(model, data, q, qd, np.zeros(n))
    pin.updateFramePlacements(model, data)
    tip = data.oMf[fid]
    jac = pin.computeFrameJacobian(model, data, q, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED).copy()
    pin.forwardKinematics(model, data, q, qd, np.zeros(n))
    acc = pin.getFrameClassicalAcceleration(model, data, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
    djdq = np.concatenate([acc.linear, acc.angular])

    y = pin.computeJointTorqueRegressor(model, data, q, qd, qdd).copy()
    kinetic = pin.computeKineticEnergy(model, data, q, qd)
    potential = pin.computePotentialEnergy(model, data, q)

    # Pinocchio's own consistency (catches a wrongly built reference).
    theta = np.concatenate([model.inertias[j].toDynamicParameters() for j in range(1, model.njoints)])
    assert np.allclose(y @ theta, tau, rtol=1e-10, atol=1e-10)
    assert np.allclose(m @ qdd + cqd + g, tau, rtol=1e-10, atol=1e-10)
    assert np.allclose(m @ ddq + cqd + g, tau_test, rtol=1e-8, atol=1e-8)
    assert np.allclose(christoffel_cv(model, data, q, qd, qd), cqd, rtol=1e-10, atol=1e-10)
    assert np.allclose(0.5 * qd @ m @ qd, kinetic, rtol=1e-10)
    return {
        "q": q.tolist(),
        "qd": qd.tolist(),
        "qdd": qdd.tolist(),
        "v": v.tolist(),
        "a": a.tolist(),
        "tau_test": tau_test.tolist(),
        "tau": tau.tolist(),
        "M": m.reshape(-1).tolist(),
        "cqd": cqd.tolist(),
        "g": g.tolist(),
        "cv": cv.tolist(),
        "y_theta": y_theta.tolist(),
        "ddq": ddq.tolist(),
        "x_tip": tip.translation.tolist(),
        "R_tip": tip.rotation.reshape(-1).tolist(),
        "J": jac.reshape(-1).tolist(),
        "djdq": djdq.tolist(),
        "Y": y.reshape(-1).tolist(),
        "kinetic": float(kinetic),
        "potential": float(potential),
    }


def main():
    rng = np.random.default_rng(SEED)
    robots = []
    for name, rel, tip in ROBOTS:
        model, fid, locked = chain_model(os.path.join(ROOT, rel), tip)
        theta = np.concatenate([model.inertias[j].toDynamicParameters() for j in range(1, model.njoints)])
        robots.append(
            {
                "robot": name,
                "file": rel,
                "tip": tip,
                "locked": locked,
                "joints": [model.names[j] for j in range(1, model.njoints)],
                "lower": model.lowerPositionLimit.tolist(),
                "upper": model.upperPositionLimit.tolist(),
                "velocity": model.velocityLimit.tolist(),
                "effort": model.effortLimit.tolist(),
                "theta": theta.tolist(),
                "states": [evaluate(model, fid, rng) for _ in range(N_STATES)],
            }
        )
    doc = {
        "generator": "scripts/gen_reference_urdf.py",
        "pinocchio_version": pin.__version__,
        "numpy_version": np.__version__,
        "seed": SEED,
        "robots": robots,
    }
    os.makedirs(os.path.dirname(OUT), exist_ok=True)
    with open(OUT, "w") as f:
        json.dump(doc, f, separators=(",", ":"))
        f.write("\n")
    print(f"wrote {os.path.relpath(OUT, ROOT)}: {len(robots)} robots x {N_STATES} states, "
          f"{os.path.getsize(OUT)} bytes, pinocchio {pin.__version__}", file=sys.stderr)


if __name__ == "__main__":
    main()
