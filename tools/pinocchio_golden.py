#!/usr/bin/env python3
"""Golden reference data for babble-sim from Pinocchio (pip install pin numpy).

For N random states of the chain of a URDF from its root to the end-effector link `--ee`
(default: the shipped ACTOROID arm to `ee_link`) writes one CSV row
with q, qd, tau and Pinocchio's mass matrix M = crba(q) (row-major), bias = rnea(q, qd, 0),
qdd = aba(q, qd, tau), the origin of the end-effector frame in the root frame, and its 6x7
Jacobian (LOCAL_WORLD_ALIGNED: linear rows first, row-major). Gravity is Pinocchio's default,
(0, 0, -9.81). Rigid body only: the URDF's damping/friction are not used by these algorithms.

    python3 tools/pinocchio_golden.py                       # defaults below
    python3 tools/pinocchio_golden.py --n 60 --seed 20240611 \
        --urdf assets/actoroid_right_arm.urdf --out crates/babble-sim/tests/golden/actoroid_pinocchio.csv

Joints off that chain (fingers, a gripper) are locked with Pinocchio's buildReducedModel at 0
clamped into their limits (babble's default held position). q is drawn uniformly inside the
joint limits, or in [-pi, pi] for a continuous joint or one without a range (lower = upper = 0;
the CSV holds the angle, Pinocchio gets (cos, sin) for a continuous joint), qd uniformly in
[-2, 2] rad/s and tau uniformly in [-20, 20] N m, from numpy's default_rng(seed).
"""
import argparse
import csv
import os

import numpy as np
import pinocchio as pin

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def reduced_model(urdf, ee):
    """The model of the chain from the root to frame `ee`, other joints locked at 0 clamped."""
    full = pin.buildModelFromUrdf(urdf)
    chain = set(full.supports[full.frames[full.getFrameId(ee)].parentJoint])
    q_ref = pin.neutral(full)
    locked = []
    for jid in range(1, full.njoints):
        if jid in chain:
            continue
        j = full.joints[jid]
        if j.nq == 1:
            lo, hi = full.lowerPositionLimit[j.idx_q], full.upperPositionLimit[j.idx_q]
            q_ref[j.idx_q] = min(max(0.0, lo), hi)
        locked.append(jid)
    return pin.buildReducedModel(full, locked, q_ref) if locked else full


def draw_q(model, rng):
    """Random joint angles (one per dof) and Pinocchio's configuration vector for them."""
    angles, q = [], np.zeros(model.nq)
    for j in model.joints[1:]:
        lo, hi = model.lowerPositionLimit[j.idx_q], model.upperPositionLimit[j.idx_q]
        unbounded = j.nq == 2 or (lo == 0.0 and hi == 0.0) or not (np.isfinite(lo) and np.isfinite(hi))
        x = rng.uniform(-np.pi, np.pi) if unbounded else rng.uniform(lo, hi)
        angles.append(x)
        if j.nq == 2:
            q[j.idx_q : j.idx_q + 2] = (np.cos(x), np.sin(x))
        else:
            q[j.idx_q] = x
    return angles, q


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--urdf", default=os.path.join(ROOT, "assets", "actoroid_right_arm.urdf"))
    p.add_argument("--out", default=os.path.join(ROOT, "crates", "babble-sim", "tests", "golden", "actoroid_pinocchio.csv"))
    p.add_argument("--n", type=int, default=60)
    p.add_argument("--seed", type=int, default=20240611)
    p.add_argument("--ee", default="ee_link")
    a = p.parse_args()

    model = reduced_model(a.urdf, a.ee)
    data = model.createData()
    n = model.nv
    fid = model.getFrameId(a.ee)
    rng = np.random.default_rng(a.seed)

    header = [f"q{i}" for i in range(n)] + [f"qd{i}" for i in range(n)] + [f"tau{i}" for i in range(n)]
    header += [f"M{i}_{j}" for i in range(n) for j in range(n)] + [f"bias{i}" for i in range(n)]
    header += [f"qdd{i}" for i in range(n)] + ["ee_x", "ee_y", "ee_z"]
    header += [f"J{i}_{j}" for i in range(6) for j in range(n)]

    os.makedirs(os.path.dirname(a.out), exist_ok=True)
    with open(a.out, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(header)
        for _ in range(a.n):
            angles, q = draw_q(model, rng)
            qd = rng.uniform(-2.0, 2.0, n)
            tau = rng.uniform(-20.0, 20.0, n)
            M = pin.crba(model, data, q).copy()
            M = np.triu(M) + np.triu(M, 1).T  # crba fills the upper triangle only
            bias = pin.rnea(model, data, q, qd, np.zeros(n)).copy()
            qdd = pin.aba(model, data, q, qd, tau).copy()
            pin.framesForwardKinematics(model, data, q)
            ee = data.oMf[fid].translation.copy()
            pin.computeJointJacobians(model, data, q)
            J = pin.getFrameJacobian(model, data, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
            row = list(angles) + list(qd) + list(tau) + list(M.flatten()) + list(bias) + list(qdd) + list(ee) + list(J.flatten())
            w.writerow([repr(float(x)) for x in row])
    print(f"wrote {a.n} states of {model.name} ({n} dof) to {a.out}")


if __name__ == "__main__":
    main()
