"""babble.Arm.from_urdf on the public robots of example-robot-data equals Pinocchio on random
states to 1e-9 (norm-wise relative error of M, bias, qdd and the end-effector position): UR5
(fixed base and tool frames), Panda to `panda_hand` with its fingers held at 0, Z1, and the
double pendulum (joints without a range) and its continuous twin. Both packages come from PyPI
into the test's virtual environment (`pin`, `example-robot-data`); nothing of theirs is in the
repository. Off-chain joints are locked at 0 clamped into their limits with Pinocchio's
buildReducedModel (babble's default held position)."""
import importlib.metadata
import pathlib
import sys

import numpy as np
import pinocchio as pin
import pytest

import babble

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[3] / "tools"))
from pinocchio_chain import draw_q as draw, reduced_model  # noqa: E402  (the golden script's own)

TOL = 1e-9


def robots_dir():
    dist = importlib.metadata.distribution("example-robot-data")
    path = pathlib.Path(dist.locate_file("cmeel.prefix/share/example-robot-data/robots"))
    assert path.is_dir(), f"example-robot-data {dist.version} has no robots/ at {path}"
    return path


ROBOTS = [
    ("ur_description/urdf/ur5_robot.urdf", None, "ee_link", 6),
    ("panda_description/urdf/panda.urdf", "panda_hand", "panda_hand", 7),
    ("z1_description/urdf/z1.urdf", None, "gripperMover", 7),
    ("double_pendulum_description/urdf/double_pendulum.urdf", None, "link2", 2),
    ("double_pendulum_description/urdf/double_pendulum_continuous.urdf", None, "link2", 2),
]


def rel(got, want):
    return np.max(np.abs(np.asarray(got) - want)) / np.max(np.abs(want))


@pytest.mark.parametrize("rel_path,ee,ee_frame,dof", ROBOTS, ids=[r[0].split("/")[-1] for r in ROBOTS])
def test_example_robot_data_arm_equals_pinocchio(rel_path, ee, ee_frame, dof):
    path = robots_dir() / rel_path
    arm = babble.Arm.from_urdf(path, ee=ee)
    assert (arm.dof, arm.ee_link) == (dof, ee_frame)
    model = reduced_model(path, ee_frame)
    assert model.nv == dof
    data = model.createData()
    fid = model.getFrameId(ee_frame)
    rng = np.random.default_rng(dof)
    worst = 0.0
    for _ in range(20):
        angles, q = draw(model, rng)
        qd, tau = rng.uniform(-2, 2, dof), rng.uniform(-20, 20, dof)
        got = arm.dynamics(angles, qd, tau)
        mass = pin.crba(model, data, q).copy()
        mass = np.triu(mass) + np.triu(mass, 1).T
        bias = pin.rnea(model, data, q, qd, np.zeros(dof))
        qdd = pin.aba(model, data, q, qd, tau)
        pin.framesForwardKinematics(model, data, q)
        ee_pos = data.oMf[fid].translation
        errs = [rel(got["mass"], mass), rel(got["bias"], bias), rel(got["qdd"], qdd), rel(got["ee"], ee_pos)]
        assert max(errs) < TOL, f"[M, bias, qdd, ee] relative errors {errs}"
        worst = max(worst, *errs)
    print(f"{rel_path}: worst relative error {worst:.1e}")
