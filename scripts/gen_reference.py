#!/usr/bin/env python3
"""Independent Pinocchio reference for hilo's robot models.

Builds the planar 4-DOF arm (seed 001) and the Quanser 4-DOF arm (seed 000) as
rigid-body chains with Pinocchio -- from the physical conventions/chain tables in
docs/models.md ("Errata of the printed equations") and docs/design.md §3, never from a printed closed-form
equation -- evaluates them at seeded random states and writes
shared/tests/data/reference.json, which `shared/tests/reference_pinocchio.rs` compares
against the Rust closed-form models.

Rerun (only needed when the conventions or parameter sets change):

    pip install pin numpy && python3 scripts/gen_reference.py

The cargo tests do NOT need Python or Pinocchio: they read the committed JSON.
The output is deterministic for a given Pinocchio/numpy version (seeded RNG).
"""

import json
import os
import sys

import numpy as np
import pinocchio as pin

G = 9.81
N_STATES = 20
SEED = 20240531
OUT = os.path.join(
    os.path.dirname(os.path.abspath(__file__)), "..", "shared", "tests", "data", "reference.json"
)

# Seed 001, Tables 2.1-2.4: link length l (m), mass m (kg), moment of inertia I about
# the CoM (kg m^2). The tables give no CoM distance: lc = l / 2 (docs/design.md §3).
PLANAR_TABLES = {
    "table-2.1": {"l": [1.05, 0.96, 0.94, 0.92], "m": [3.0, 1.75, 1.02, 0.98], "I": [0.12, 0.07, 0.04, 0.03]},
    "table-2.2": {"l": [0.95, 1.1, 0.49, 0.88], "m": [1.1, 0.87, 0.56, 0.77], "I": [0.12, 0.17, 0.15, 0.19]},
    "table-2.3": {"l": [1.08, 0.98, 0.94, 0.92], "m": [3.12, 1.85, 1.02, 0.98], "I": [0.12, 0.07, 0.04, 0.03]},
    "table-2.4": {"l": [0.95, 1.1, 0.49, 0.88], "m": [1.1, 0.87, 0.56, 0.77], "I": [0.12, 0.17, 0.14, 0.19]},
}

# A planar set with lc != l/2 (varied per link), so that a model which silently uses
# l/2 somewhere fails. Short decimals, so Rust parses exactly the values used here.
PLANAR_CUSTOM_LC = {
    "l": [1.05, 0.96, 0.94, 0.92],
    "lc": [0.315, 0.6, 0.376, 0.644],  # 0.3 l1, 0.625 l2, 0.4 l3, 0.7 l4
    "m": [3.0, 1.75, 1.02, 0.98],
    "I": [0.12, 0.07, 0.04, 0.03],
}

# Plausible Quanser-like values (QArm geometry), all distinct so that no term hides.
QUANSER_REF = {
    "lambda1": 0.14, "lambda_c1": 0.07, "lambda2": 0.35, "lambda_c2": 0.15,
    "lambda3": 0.25, "lambda_c3": 0.10, "lambda_c4": 0.08,
    "m1": 1.2, "m2": 0.9, "m3": 0.6, "m4": 0.3, "m_L": 0.25,
    "I1A": 0.004, "I2A": 0.0011, "I2L": 0.0095, "I3A": 0.0007, "I3L": 0.0041,
    "I4A": 0.0003, "I4L": 0.0009,
}


def _inertia(mass, com, diag):
    return pin.Inertia(mass, np.array(com, dtype=float), np.diag(np.array(diag, dtype=float)))


def build_planar4(p):
    """4 revolute joints about +z; joint i+1 at (l_i, 0, 0) in link i; gravity -y."""
    model = pin.Model()
    parent = 0
    for i in range(4):
        origin = np.zeros(3) if i == 0 else np.array([p["l"][i - 1], 0.0, 0.0])
        jid = model.addJoint(parent, pin.JointModelRZ(), pin.SE3(np.eye(3), origin), f"joint{i + 1}")
        # Rotational inertia about the CoM: only the z entry matters for planar motion;
        # the same value on all three axes keeps it a valid inertia.
        model.appendBodyToJoint(jid, _inertia(p["m"][i], [p["lc"][i], 0.0, 0.0], [p["I"][i]] * 3), pin.SE3.Identity())
        parent = jid
    fid = model.addFrame(
        pin.Frame("tip", parent, pin.SE3(np.eye(3), np.array([p["l"][3], 0.0, 0.0])), pin.FrameType.OP_FRAME)
    )
    model.gravity.linear = np.array([0.0, -G, 0.0])
    return model, fid


def build_quanser4(p):
    """The physical chain of docs/models.md, "Errata" (seed 000), gravity -z."""
    model = pin.Model()
    eye = np.eye(3)
    # joint 1 (waist): about +z at the world origin
    j1 = model.addJoint(0, pin.JointModelRZ(), pin.SE3(eye, np.zeros(3)), "waist")
    model.appendBodyToJoint(
        j1, _inertia(p["m1"], [0.0, 0.0, p["lambda1"] - p["lambda_c1"]], [p["I1A"]] * 3), pin.SE3.Identity()
    )
    # joint 2 (shoulder): about +y at (0, 0, lambda1) in link 1
    j2 = model.addJoint(j1, pin.JointModelRY(), pin.SE3(eye, np.array([0.0, 0.0, p["lambda1"]])), "shoulder")
    model.appendBodyToJoint(
        j2,
        _inertia(p["m2"], [p["lambda2"] - p["lambda_c2"], 0.0, 0.0], [p["I2A"], p["I2L"], p["I2L"]]),
        pin.SE3.Identity(),
    )
    # joint 3 (elbow): about +y at (lambda2, 0, 0) in link 2
    j3 = model.addJoint(j2, pin.JointModelRY(), pin.SE3(eye, np.array([p["lambda2"], 0.0, 0.0])), "elbow")
    model.appendBodyToJoint(
        j3, _inertia(p["m3"], [0.0, 0.0, -p["lambda_c3"]], [p["I3L"], p["I3L"], p["I3A"]]), pin.SE3.Identity()
    )
    # joint 4 (wrist roll): about (0, 0, -1) at the origin of link 3
    j4 = model.addJoint(
        j3, pin.JointModelRevoluteUnaligned(np.array([0.0, 0.0, -1.0])), pin.SE3(eye, np.zeros(3)), "wrist"
    )
    model.appendBodyToJoint(
        j4,
        _inertia(p["m4"], [0.0, 0.0, -(p["lambda3"] - p["lambda_c4"])], [p["I4L"], p["I4L"], p["I4A"]]),
        pin.SE3.Identity(),
    )
    # payload: point mass m_L at (0, 0, -lambda3) in link 4, on the same joint
    model.appendBodyToJoint(j4, _inertia(p["m_L"], [0.0, 0.0, -p["lambda3"]], [0.0, 0.0, 0.0]), pin.SE3.Identity())
    fid = model.addFrame(
        pin.Frame("tip", j4, pin.SE3(eye, np.array([0.0, 0.0, -p["lambda3"]])), pin.FrameType.OP_FRAME)
    )
    model.gravity.linear = np.array([0.0, 0.0, -G])
    return model, fid


def mass_matrix(model, data, q):
    m = pin.crba(model, data, q).copy()
    # crba fills (at least) the upper triangle; symmetrise from it.
    return np.triu(m) + np.triu(m, 1).T


def evaluate(model, fid, q, qd, qdd, tau_test, task_rows):
    data = model.createData()
    tau = pin.rnea(model, data, q, qd, qdd).copy()
    mm = mass_matrix(model, data, q)
    g = pin.computeGeneralizedGravity(model, data, q).copy()
    cqd = pin.rnea(model, data, q, qd, np.zeros(4)).copy() - g
    pin.framesForwardKinematics(model, data, q)
    x = data.oMf[fid].translation.copy()
    jac = pin.computeFrameJacobian(model, data, q, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[:3, :].copy()
    qdd_fd = pin.aba(model, data, q, qd, tau_test).copy()
    # Internal consistency of Pinocchio itself (catches a broken build of the model).
    assert np.allclose(mm @ qdd + cqd + g, tau, rtol=1e-12, atol=1e-12)
    assert np.allclose(mm @ qdd_fd + cqd + g, tau_test, rtol=1e-9, atol=1e-9)
    return {
        "q": q.tolist(),
        "qd": qd.tolist(),
        "qdd": qdd.tolist(),
        "tau": tau.tolist(),
        "M": mm.reshape(-1).tolist(),  # row-major 4x4
        "cqd": cqd.tolist(),
        "g": g.tolist(),
        "x_ee": x[task_rows].tolist(),
        "J": jac[task_rows, :].reshape(-1).tolist(),  # row-major len(task_rows) x 4
        "tau_test": tau_test.tolist(),
        "qdd_fd": qdd_fd.tolist(),
    }


def states(rng, model, fid, task_rows, tau_scale):
    out = []
    for _ in range(N_STATES):
        q = rng.uniform(-np.pi, np.pi, 4)
        qd = rng.uniform(-2.0, 2.0, 4)
        qdd = rng.uniform(-2.0, 2.0, 4)
        tau_test = rng.uniform(-tau_scale, tau_scale, 4)
        out.append(evaluate(model, fid, q, qd, qdd, tau_test, task_rows))
    return out


def sanity_check_planar(model, fid, p):
    """Pinocchio-only checks on table-2.1: M symmetric positive definite, tip at the
    expected place for q = 0 and for a stretched-up arm, static gravity at q = 0."""
    data = model.createData()
    rng = np.random.default_rng(1)
    for _ in range(50):
        q = rng.uniform(-np.pi, np.pi, 4)
        raw = pin.crba(model, data, q).copy()
        mm = mass_matrix(model, data, q)
        assert np.allclose(np.triu(raw), np.triu(mm), rtol=0, atol=0)
        assert np.allclose(mm, mm.T, rtol=0, atol=0), "M not symmetric"
        eig = np.linalg.eigvalsh(mm)
        assert eig.min() > 1e-6, f"M not positive definite: eigenvalues {eig}"
        np.linalg.cholesky(mm)
    q0 = np.zeros(4)
    pin.framesForwardKinematics(model, data, q0)
    assert np.allclose(data.oMf[fid].translation, [sum(p["l"]), 0.0, 0.0], atol=1e-14)
    qup = np.array([np.pi / 2, 0.0, 0.0, 0.0])
    pin.framesForwardKinematics(model, data, qup)
    assert np.allclose(data.oMf[fid].translation, [0.0, sum(p["l"]), 0.0], atol=1e-14)
    # Stretched along +x under gravity -y: G_1 = g * sum_i m_i * (x of CoM_i).
    g = pin.computeGeneralizedGravity(model, data, q0)
    xs = [sum(p["l"][:i]) + p["lc"][i] for i in range(4)]
    assert np.isclose(g[0], G * sum(m * x for m, x in zip(p["m"], xs)), rtol=1e-13)
    # Stretched straight up: no gravity torque.
    assert np.allclose(pin.computeGeneralizedGravity(model, data, qup), 0.0, atol=1e-12)


def sanity_check_quanser(model, fid, p):
    data = model.createData()
    q0 = np.zeros(4)
    pin.framesForwardKinematics(model, data, q0)
    # q = 0: upper arm along +x, forearm straight down.
    assert np.allclose(data.oMf[fid].translation, [p["lambda2"], 0.0, p["lambda1"] - p["lambda3"]], atol=1e-14)
    # theta2 > 0 lowers the upper arm.
    pin.framesForwardKinematics(model, data, np.array([0.0, 0.3, 0.0, 0.0]))
    assert data.oMf[fid].translation[2] < p["lambda1"] - p["lambda3"]
    rng = np.random.default_rng(2)
    for _ in range(50):
        q = rng.uniform(-np.pi, np.pi, 4)
        mm = mass_matrix(model, data, q)
        assert np.linalg.eigvalsh(mm).min() > 0.0


def main():
    rng = np.random.default_rng(SEED)
    sets = []

    planar_sets = []
    for name, t in PLANAR_TABLES.items():
        p = {"l": t["l"], "lc": [li / 2.0 for li in t["l"]], "m": t["m"], "I": t["I"]}
        planar_sets.append((name, name, p))
    planar_sets.append(("custom-lc", None, PLANAR_CUSTOM_LC))

    for name, preset, p in planar_sets:
        model, fid = build_planar4(p)
        if name == "table-2.1":
            sanity_check_planar(model, fid, p)
        sets.append(
            {
                "robot": "planar4",
                "name": name,
                "preset": preset,
                "params": p,
                "states": states(rng, model, fid, [0, 1], 20.0),
            }
        )

    model, fid = build_quanser4(QUANSER_REF)
    sanity_check_quanser(model, fid, QUANSER_REF)
    sets.append(
        {
            "robot": "quanser4",
            "name": "quanser-ref",
            "preset": None,
            "params": QUANSER_REF,
            "states": states(rng, model, fid, [0, 1, 2], 2.0),
        }
    )

    doc = {
        "generator": "scripts/gen_reference.py",
        "pinocchio_version": pin.__version__,
        "numpy_version": np.__version__,
        "seed": SEED,
        "gravity": G,
        "sets": sets,
    }
    os.makedirs(os.path.dirname(OUT), exist_ok=True)
    with open(OUT, "w") as f:
        json.dump(doc, f, separators=(",", ":"))
        f.write("\n")
    n = sum(len(s["states"]) for s in sets)
    print(f"wrote {os.path.normpath(OUT)}: {len(sets)} sets, {n} states, "
          f"{os.path.getsize(OUT)} bytes, pinocchio {pin.__version__}", file=sys.stderr)


if __name__ == "__main__":
    main()
