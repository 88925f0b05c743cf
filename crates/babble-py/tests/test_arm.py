"""babble.Arm from Python: the answers of `babble dynamics` and the data of `babble babble`
(same numbers as the CLI), shapes, errors naming the joint or link, and a simulator step."""
import json

import numpy as np
import pytest

import babble


@pytest.fixture
def gripper(urdf):
    return babble.Arm.from_urdf(urdf("gripper_arm"), ee="hand")


def test_an_arm_from_a_urdf_has_the_chain_to_its_end_effector(gripper, urdf):
    assert gripper.dof == 4 and gripper.ee_link == "hand"
    assert gripper.joint_names == ["joint1", "joint2", "joint3", "joint4"]
    lo, hi = gripper.limits
    assert lo[3] == -3.07 and hi[3] == -0.07
    six = babble.Arm.from_urdf(urdf("six_axis_tool"))
    assert (six.dof, six.ee_link) == (6, "ee_link")
    pend = babble.Arm.from_urdf(urdf("double_pendulum_free"))
    assert np.all(np.isinf(pend.limits[0]))
    assert babble.Arm.actoroid().dof == 7


def test_dynamics_equal_babble_dynamics(gripper, cli, urdf):
    rng = np.random.default_rng(1)
    states = [dict(q=list(rng.uniform(-1, -0.1, 4)), qd=list(rng.uniform(-2, 2, 4)), tau=list(rng.uniform(-5, 5, 4))) for _ in range(5)]
    out = cli("dynamics", "--urdf", urdf("gripper_arm"), "--ee", "hand", stdin="".join(json.dumps(s) + "\n" for s in states))
    assert out.returncode == 0, out.stderr
    for s, line in zip(states, out.stdout.splitlines()):
        want = json.loads(line)
        got = gripper.dynamics(s["q"], s["qd"], s["tau"])
        assert sorted(got) == sorted(want) == ["bias", "ee", "mass", "qdd"]
        assert got["mass"].shape == (4, 4) and got["ee"].shape == (3,)
        for k in want:
            assert np.array_equal(got[k], np.array(want[k])), k
        # M qdd + bias = tau (the equation of motion, eq. of babble_sim::dynamics).
        np.testing.assert_allclose(got["mass"] @ got["qdd"] + got["bias"], s["tau"], rtol=0, atol=1e-10)


def test_babble_equals_the_cli_npz_for_the_same_seed(gripper, cli, urdf, tmp_path):
    out = cli("babble", "--urdf", urdf("gripper_arm"), "--ee", "hand", "--count", "3", "--seed", "9", "--out", tmp_path)
    assert out.returncode == 0, out.stderr
    npz = np.load(tmp_path / "babbling.npz")
    d = gripper.babble(count=3, seed=9)
    assert d["data"].shape == (3, 30, 15)
    for k in ("data", "lengths", "channel_min", "channel_max"):
        assert np.array_equal(d[k], npz[k]), k
    assert list(d["channels"]) == list(npz["channels"])
    assert not np.array_equal(gripper.babble(count=3, seed=10)["data"], d["data"])
    active = gripper.babble(count=1, seed=9, mode="active")["data"]
    assert not np.array_equal(active[0], d["data"][0]), "active-only babbling differs after the switch"


def test_a_step_moves_the_arm_under_gravity_and_checks_its_state(gripper):
    q = [0.3, 0.5, -0.2, -1.0]
    s = gripper.step(q, [0.0] * 4, [0.0] * 4, duration=0.05)
    assert sorted(s) == ["ee", "q", "qd", "tau"]
    assert np.any(np.abs(s["qd"]) > 1e-3), "falls under gravity with no torque"
    held = gripper.step(q, [0.0] * 4, list(gripper.dynamics(q, [0.0] * 4, [0.0] * 4)["bias"]), duration=0.05)
    assert np.max(np.abs(held["qd"])) < np.max(np.abs(s["qd"])), "gravity torques hold it better than none"
    with pytest.raises(ValueError, match=r"q\[3\] = 0.1 is outside joint `joint4`'s limits \[-3.07, -0.07\]"):
        gripper.step([0, 0, 0, 0.1], [0] * 4, [0] * 4)
    with pytest.raises(ValueError, match="duration"):
        gripper.step(q, [0] * 4, [0] * 4, duration=0)


def test_bad_urdfs_and_states_raise_value_error_naming_the_problem(gripper, urdf, tmp_path):
    with pytest.raises(ValueError, match=r"2 leaves \(`leftfinger`, `rightfinger`\).*--ee LINK"):
        babble.Arm.from_urdf(urdf("gripper_arm"))
    with pytest.raises(ValueError, match="end-effector link `palm`: is not a link"):
        babble.Arm.from_urdf(urdf("gripper_arm"), ee="palm")
    text = open(urdf("double_pendulum_free")).read().replace('name="joint1" type="continuous"', 'name="joint1" type="floating"')
    (tmp_path / "floating.urdf").write_text(text)
    with pytest.raises(ValueError, match="`joint1`.*floating base"):
        babble.Arm.from_urdf(tmp_path / "floating.urdf")
    with pytest.raises(ValueError, match="missing.urdf"):
        babble.Arm.from_urdf(tmp_path / "missing.urdf")
    with pytest.raises(ValueError, match="expected 4 joint positions, got 3"):
        gripper.dynamics([0.1] * 3, [0] * 4, [0] * 4)
    with pytest.raises(ValueError, match="invalid parameter qd = NaN: must be finite"):
        gripper.dynamics([0.1] * 4, [0, np.nan, 0, 0], [0] * 4)
    with pytest.raises(ValueError, match="unknown babbling mode `lazy`"):
        gripper.babble(count=1, mode="lazy")
    with pytest.raises(ValueError, match="count"):
        gripper.babble(count=0)
