"""Pinocchio's view of a URDF chain, shared by the golden-file script (tools/pinocchio_golden.py)
and the pytest suite (crates/babble-py/tests/test_urdf_pinocchio.py), so both compare babble with
the same reduced model and the same random states.

Joints off the chain from the root to frame `ee` (fingers, a gripper) are locked with Pinocchio's
buildReducedModel at 0 clamped into their limits (babble's default held position). A random
state draws each angle uniformly inside the joint's limits, or in [-pi, pi] for a continuous
joint or one without a range (lower = upper = 0); Pinocchio gets (cos, sin) for a continuous
joint.
"""
import numpy as np
import pinocchio as pin


def reduced_model(urdf, ee):
    """The model of the chain from the root to frame `ee`, other joints locked at 0 clamped."""
    full = pin.buildModelFromUrdf(str(urdf))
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
    """Random joint angles (one per dof, an array) and Pinocchio's configuration vector for them."""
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
    return np.array(angles), q
