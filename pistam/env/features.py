"""The state vector of the handover task (paper Sec. V-A): one named float per entry.

All poses are in the robot's base frame B (origin on the floor under the torso, x forward, y left, z up),
which is what the robot knows from its own kinematics, except the last three entries, which place the base
relative to the ball in the world frame (used by the 5 cm spatial heat-maps).

| features | meaning |
|---|---|
| ``head_x, head_y, head_z`` | top camera position in B (m) |
| ``head_yaw, head_pitch`` | head joint angles (rad; yaw left positive, pitch down positive, as on NAO) |
| ``{l,r}hand_{x,y,z}`` | grasp point of the hand in B (m) |
| ``{l,r}hand_{roll,pitch,yaw}`` | orientation of the hand in B (rad, ZYX Euler angles) |
| ``{l,r}hand_closed`` | hand state: 1 closed, 0 open |
| ``ball_x, ball_y, ball_z`` | ball position in B (m) |
| ``ball_dist, ball_bearing`` | horizontal distance (m) and bearing (rad) from the base to the ball |
| ``{l,r}hand_ball_dist`` | distance from each grasp point to the ball centre (m) |
| ``{top,bottom}_{u,v}`` | ball in each camera's image, normalised to [-1, 1] at the image border (u right, v up) |
| ``{top,bottom}_visible`` | 1 when the ball projects inside that image, else 0 |
| ``attention`` | the attention bit: 1 while the human looks at the robot |
| ``base_x, base_y, base_yaw`` | base position minus ball position in the world frame (m), base heading (rad) |

Out of view is represented, never NaN: a ball outside the image has its (u, v) clipped to [-2, 2] and
``visible = 0``; a ball behind the camera gets the sentinel (u, v) = (2, 2).
"""

from __future__ import annotations

import math
from itertools import accumulate

import mujoco
import numpy as np

from pistam.env.actions import BODY_STEP, HAND_STEP, HEAD_STEP
from pistam.env.scalar import clip

CAMERAS = ("camera_top", "camera_bottom")
HFOV = np.deg2rad(60.9)
"""Horizontal field of view of both NAO V4 cameras."""
VFOV = np.deg2rad(47.64)
"""Vertical field of view of both NAO V4 cameras."""
OUT_OF_VIEW = 2.0
"""Image coordinates are clipped to ±OUT_OF_VIEW; a ball behind the camera reads (OUT_OF_VIEW, OUT_OF_VIEW)."""
_TAN_HALF_FOV = (float(np.tan(HFOV / 2)), float(np.tan(VFOV / 2)))


FEATURE_GROUPS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("head_position", ("head_x", "head_y", "head_z")),
    ("head_joints", ("head_yaw", "head_pitch")),
    *(
        (f"{side}hand_{part}", tuple(f"{side}hand_{k}" for k in keys))
        for side in "lr"
        for part, keys in (("position", ("x", "y", "z")), ("orientation", ("roll", "pitch", "yaw")))
    ),
    ("hands_closed", ("lhand_closed", "rhand_closed")),
    ("ball_position", ("ball_x", "ball_y", "ball_z")),
    ("ball_polar", ("ball_dist", "ball_bearing")),
    ("grasp_distances", ("lhand_ball_dist", "rhand_ball_dist")),
    *((camera, (f"{camera}_u", f"{camera}_v", f"{camera}_visible")) for camera in ("top", "bottom")),
    ("attention", ("attention",)),
    ("base", ("base_x", "base_y", "base_yaw")),
)
"""The state vector's one definition: named groups of features in order (``FeatureReader.read`` lists the
groups in this order); ``FEATURE_NAMES`` is their concatenation."""
FEATURE_NAMES: tuple[str, ...] = tuple(name for _, names in FEATURE_GROUPS for name in names)
N_FEATURES = len(FEATURE_NAMES)
FEATURE_INDEX = {name: i for i, name in enumerate(FEATURE_NAMES)}
_ENDS = tuple(accumulate(len(names) for _, names in FEATURE_GROUPS))
FEATURE_GROUP_SLICES: dict[str, slice] = {
    group: slice(end - len(names), end) for (group, names), end in zip(FEATURE_GROUPS, _ENDS, strict=True)
}
"""Where each group of ``FEATURE_GROUPS`` lies in the state vector."""


def _scale(name: str) -> float:
    if name in ("head_yaw", "head_pitch", "base_yaw", "ball_bearing") or name.endswith(("roll", "pitch", "yaw")):
        return float(HEAD_STEP)
    if name.startswith(("lhand", "rhand")) and not name.endswith("closed"):
        return HAND_STEP
    if name.startswith(("head_", "ball_", "base_")):
        return BODY_STEP if name.startswith(("ball", "base")) else HAND_STEP
    if name.endswith(("_u", "_v")):
        return 0.1
    return 1.0  # binary features


FEATURE_SCALE = np.array([_scale(n) for n in FEATURE_NAMES])
"""Per-feature unit of the ρ comparison: about one action step of that feature (m, rad, image units, bits)."""


def _norm(vector: np.ndarray) -> float:
    """``np.linalg.norm`` of a 1-D float vector, the same float: the square root of its dot product."""
    return math.sqrt(vector.dot(vector))


def _euler_zyx(rot: np.ndarray) -> tuple[float, float, float]:
    """Roll, pitch, yaw of a rotation matrix (R = Rz(yaw) Ry(pitch) Rx(roll))."""
    (r00, _, _), (r10, _, _), (r20, r21, r22) = rot.tolist()
    pitch = float(np.arcsin(clip(-r20, -1.0, 1.0)))
    roll = float(np.arctan2(r21, r22))
    yaw = float(np.arctan2(r10, r00))
    return roll, pitch, yaw


def project(cam_pos: np.ndarray, cam_mat: np.ndarray, point: np.ndarray) -> tuple[float, float, float]:
    """Pinhole projection of a world ``point`` into a MuJoCo camera: (u, v, visible), u, v in [-2, 2]."""
    x, y, z = (cam_mat.reshape(3, 3).T @ (point - cam_pos)).tolist()
    depth = -z  # MuJoCo cameras look along their -z axis
    if depth <= 1e-6:
        return OUT_OF_VIEW, OUT_OF_VIEW, 0.0
    u = x / depth / _TAN_HALF_FOV[0]
    v = y / depth / _TAN_HALF_FOV[1]
    visible = float(abs(u) <= 1.0 and abs(v) <= 1.0)
    return clip(u, -OUT_OF_VIEW, OUT_OF_VIEW), clip(v, -OUT_OF_VIEW, OUT_OF_VIEW), visible


class FeatureReader:
    """Reads the state vector out of an ``MjData`` whose kinematics are current (after mj_kinematics)."""

    def __init__(self, model: mujoco.MjModel) -> None:
        self.base_body = model.body("base").id
        self.ball_body = model.body("ball").id
        self.grasp = (model.site("l_grasp").id, model.site("r_grasp").id)
        self.hands = (model.body("l_hand").id, model.body("r_hand").id)
        self.cameras = tuple(model.camera(c).id for c in CAMERAS)
        self.head_qpos = (model.joint("head_yaw").qposadr[0], model.joint("head_pitch").qposadr[0])
        self.yaw_qpos = model.joint("base_yaw").qposadr[0]
        self.base_qpos = (model.joint("base_x").qposadr[0], model.joint("base_y").qposadr[0])

    def grasp_distances(self, data: mujoco.MjData) -> np.ndarray:
        """Distance (m) of the left and right grasp points to the ball centre, shape (2,)."""
        ball, site_xpos = data.xpos[self.ball_body], data.site_xpos
        return np.array([_norm(site_xpos[s] - ball) for s in self.grasp])

    def read(self, data: mujoco.MjData, hands_closed: tuple[bool, bool], attention: bool) -> np.ndarray:
        """The state vector, shape (N_FEATURES,), float64."""
        xpos, xmat, site_xpos, qpos = data.xpos, data.xmat, data.site_xpos, data.qpos
        cam_xpos, cam_xmat = data.cam_xpos, data.cam_xmat
        base_pos = xpos[self.base_body]
        to_base = xmat[self.base_body].reshape(3, 3).T  # world to base frame
        ball = xpos[self.ball_body]
        left, right = self.grasp
        ball_b = (to_base @ (ball - base_pos)).tolist()
        base_x, base_y, _ = base_pos.tolist()
        ball_x, ball_y, _ = ball.tolist()
        return np.array(  # the groups of FEATURE_GROUPS, in order
            [
                *(to_base @ (cam_xpos[self.cameras[0]] - base_pos)).tolist(),
                qpos[self.head_qpos[0]],
                qpos[self.head_qpos[1]],
                *(to_base @ (site_xpos[left] - base_pos)).tolist(),
                *_euler_zyx(to_base @ xmat[self.hands[0]].reshape(3, 3)),
                *(to_base @ (site_xpos[right] - base_pos)).tolist(),
                *_euler_zyx(to_base @ xmat[self.hands[1]].reshape(3, 3)),
                float(hands_closed[0]),
                float(hands_closed[1]),
                *ball_b,
                np.hypot(ball_b[0], ball_b[1]),
                np.arctan2(ball_b[1], ball_b[0]),
                _norm(site_xpos[left] - ball),
                _norm(site_xpos[right] - ball),
                *project(cam_xpos[self.cameras[0]], cam_xmat[self.cameras[0]], ball),
                *project(cam_xpos[self.cameras[1]], cam_xmat[self.cameras[1]], ball),
                float(attention),
                base_x - ball_x,
                base_y - ball_y,
                qpos[self.yaw_qpos],
            ]
        )

    def read_with_base_at(
        self,
        model: mujoco.MjModel,
        scratch: mujoco.MjData,
        xy: np.ndarray,
        ball: np.ndarray,
        hands_closed: tuple[bool, bool],
        attention: bool,
    ) -> np.ndarray:
        """State vectors ``(m, N_FEATURES)`` with the base moved to each ``xy`` (m, (m, 2), relative to ``ball``,
        the ball's world position), all else as in ``scratch`` (its ``qpos`` is overwritten). Kinematics only."""
        out = np.empty((len(xy), N_FEATURES))
        for k, (x, y) in enumerate(xy):
            scratch.qpos[self.base_qpos[0]] = ball[0] + x
            scratch.qpos[self.base_qpos[1]] = ball[1] + y
            mujoco.mj_kinematics(model, scratch)
            mujoco.mj_camlight(model, scratch)  # camera poses are not part of mj_kinematics
            out[k] = self.read(scratch, hands_closed, attention)
        return out
