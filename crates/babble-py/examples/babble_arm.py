#!/usr/bin/env python3
"""Babble an arm, train a body model on it, plot what the model predicts.

    python crates/babble-py/examples/babble_arm.py                  # UR5 of example-robot-data
    python crates/babble-py/examples/babble_arm.py --urdf my_arm.urdf --ee tool0 --out my_arm.png

The arm (default: the UR5 of the `example-robot-data` package, if installed) babbles `--count`
motions (PD control to random joint targets, then torque off: thesis §2.3.2); an MTRNN with the
Table 2.3 context layers learns them (Adam, `--iterations`); the figure shows, for the first
motion and its first three joints, the recorded angles and the network's closed-loop
generation from the same start (eq. 2.3), plus the learning curve. Written to `--out` (PNG,
matplotlib's Agg backend: no display needed).
"""
import argparse
import importlib.metadata
import pathlib
import time

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import babble  # noqa: E402


def default_urdf():
    """The UR5 of example-robot-data (pip install example-robot-data)."""
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        raise SystemExit("no --urdf given and example-robot-data is not installed: pip install example-robot-data")
    return pathlib.Path(dist.locate_file("cmeel.prefix/share/example-robot-data/robots/ur_description/urdf/ur5_robot.urdf"))


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--urdf", type=pathlib.Path, default=None, help="arm URDF (default: example-robot-data's UR5)")
    p.add_argument("--ee", default=None, help="end-effector link (default: ee_link, else the single leaf)")
    p.add_argument("--count", type=int, default=20, help="babbling motions (default 20)")
    p.add_argument("--iterations", type=int, default=2000, help="training iterations (default 2000)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", type=pathlib.Path, default=pathlib.Path("babble_arm.png"))
    a = p.parse_args()

    arm = babble.Arm.from_urdf(a.urdf or default_urdf(), ee=a.ee)
    t0 = time.perf_counter()
    d = arm.babble(count=a.count, seed=a.seed)
    print(f"{arm}: {a.count} motions {d['data'].shape} in {time.perf_counter() - t0:.1f} s")

    model = babble.Mtrnn.preset("ch2")
    t0 = time.perf_counter()
    log = model.fit(d["data"], lengths=d["lengths"], iterations=a.iterations, optimizer="adam", lr=1e-3,
                    seed=a.seed, channel_min=d["channel_min"], channel_max=d["channel_max"],
                    channel_names=list(d["channels"]))
    print(f"trained {log['iterations']} iterations in {time.perf_counter() - t0:.1f} s, MSE {log['mse']:.2e}")

    steps = int(d["lengths"][0])
    predicted = model.generate(steps, sequence=0)
    recorded = d["data"][0, :steps]
    t = np.arange(steps) * 0.1
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4))
    for j in range(min(3, arm.dof)):
        line, = ax.plot(t, recorded[:, j], label=f"{arm.joint_names[j]} recorded")
        ax.plot(t, predicted[:, j], "--", color=line.get_color(), label=f"{arm.joint_names[j]} MTRNN")
    ax.set(xlabel="time [s]", ylabel="joint angle [rad]", title=f"{arm.name}, motion 0: closed-loop generation")
    ax.legend(fontsize=7)
    bx.semilogy(log["curve"][:, 0], log["curve"][:, 1])
    bx.set(xlabel="iteration", ylabel="MSE per value (scaled)", title="learning curve")
    fig.tight_layout()
    fig.savefig(a.out, dpi=100)
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
