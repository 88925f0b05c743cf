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

The reduced model and the random angles are tools/pinocchio_chain.py's (the pytest suite uses the
same): joints off the chain locked at 0 clamped into their limits, q uniform inside the joint
limits or in [-pi, pi] without a range (the CSV holds the angle), qd uniformly in
[-2, 2] rad/s and tau uniformly in [-20, 20] N m, from numpy's default_rng(seed).
"""
import argparse
import csv
import os

import numpy as np
import pinocchio as pin

from pinocchio_chain import draw_q, reduced_model

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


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
