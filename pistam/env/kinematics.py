"""Kinematics on a scratch ``MjData`` that is never stepped: the arms' inverse kinematics (the arm actions of
``pistam.env.actions``)."""

from __future__ import annotations

import math

import mujoco
import numpy as np


class ArmKinematics:
    """One arm of ``model``: its four ``joints`` (ids) and grasp ``site`` (id), with the model's constants that
    ``reach`` needs (qpos and dof addresses, joint ranges, the base body) looked up once."""

    def __init__(self, model: mujoco.MjModel, joints: list[int], site: int) -> None:
        self.model = model
        self.joints = list(joints)
        self.site = site
        self.qpos_adr = np.array([model.jnt_qposadr[j] for j in self.joints])
        self.dof_adr = np.array([model.jnt_dofadr[j] for j in self.joints])
        self.lo, self.hi = model.jnt_range[self.joints, 0], model.jnt_range[self.joints, 1]
        self.base_body = model.body("base").id

    def reach(
        self,
        scratch: mujoco.MjData,
        q: np.ndarray,
        step_base: np.ndarray,
        *,
        iterations: int = 30,
        damping: float = 0.02,
        tolerance: float = 5e-4,
    ) -> np.ndarray:
        """Joint targets of the arm that move its grasp site by ``step_base`` (m, base frame).

        ``scratch`` holds the posture to start from (its ``qpos``, overwritten here) and ``q`` the arm's
        commanded angles. Damped least squares from ``q`` with the base pose of ``scratch``, until the grasp
        point is within ``tolerance`` of the target or stops getting closer; joint limits are respected by
        clipping, so an unreachable target moves the hand as far as it can.
        """
        m, s, site, adrs = self.model, scratch, self.site, self.qpos_adr
        s.qpos[adrs] = q
        mujoco.mj_kinematics(m, s)
        base_rot = s.xmat[self.base_body].reshape(3, 3)
        site_xpos = s.site_xpos
        target = site_xpos[site] + base_rot @ step_base
        jac = np.zeros((3, m.nv))
        damped = damping**2 * np.eye(3)
        previous = math.inf
        for _ in range(iterations):
            err = target - site_xpos[site]
            distance = math.sqrt(err.dot(err))
            if distance < tolerance or distance > previous - 1e-5:  # there, or stuck at a joint limit
                break
            previous = distance
            mujoco.mj_comPos(m, s)
            mujoco.mj_jacSite(m, s, jac, None, site)
            j = jac[:, self.dof_adr]
            dq = j.T @ np.linalg.solve(j @ j.T + damped, err)
            q = np.minimum(np.maximum(q + dq, self.lo), self.hi)  # np.clip's result, bit for bit
            s.qpos[adrs] = q
            mujoco.mj_kinematics(m, s)
        return q
