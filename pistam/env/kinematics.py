"""Kinematics on a scratch ``MjData`` that is never stepped: the arms' inverse kinematics (the arm actions of
``pistam.env.actions``)."""

from __future__ import annotations

import mujoco
import numpy as np


def reach_targets(
    model: mujoco.MjModel,
    scratch: mujoco.MjData,
    joints: list[int],
    q: np.ndarray,
    site: int,
    step_base: np.ndarray,
    *,
    iterations: int = 30,
    damping: float = 0.02,
    tolerance: float = 5e-4,
) -> np.ndarray:
    """Joint targets of one arm that move its grasp ``site`` by ``step_base`` (m, base frame).

    ``scratch`` holds the posture to start from (its ``qpos``, overwritten here), ``joints`` are the arm's four
    joint ids and ``q`` their commanded angles. Damped least squares from ``q`` with the base pose of
    ``scratch``, until the grasp point is within ``tolerance`` of the target or stops getting closer; joint
    limits are respected by clipping, so an unreachable target moves the hand as far as it can.
    """
    m, s = model, scratch
    adrs = [m.jnt_qposadr[j] for j in joints]
    dofs = [m.jnt_dofadr[j] for j in joints]
    lo, hi = m.jnt_range[joints, 0], m.jnt_range[joints, 1]
    s.qpos[adrs] = q
    mujoco.mj_kinematics(m, s)
    base_rot = s.xmat[m.body("base").id].reshape(3, 3)
    target = s.site_xpos[site] + base_rot @ step_base
    jac = np.zeros((3, m.nv))
    damped = damping**2 * np.eye(3)
    previous = np.inf
    for _ in range(iterations):
        err = target - s.site_xpos[site]
        distance = float(np.sqrt(err @ err))
        if distance < tolerance or distance > previous - 1e-5:  # there, or stuck at a joint limit
            break
        previous = distance
        mujoco.mj_comPos(m, s)
        mujoco.mj_jacSite(m, s, jac, None, site)
        j = jac[:, dofs]
        dq = j.T @ np.linalg.solve(j @ j.T + damped, err)
        q = np.clip(q + dq, lo, hi)
        s.qpos[adrs] = q
        mujoco.mj_kinematics(m, s)
    return q
