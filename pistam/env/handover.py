"""``HandoverEnv``: a NAO-scale humanoid takes a red ball from a human (paper Sec. V), as a Gymnasium env.

One step applies one of the 27 actions (``pistam.env.actions``) as new position targets and simulates
``n_substeps`` physics steps of 2 ms (0.1 s by default). The human is not a statue: every step the hand
holding the ball drifts (a bounded Ornstein-Uhlenbeck walk) and an attention process — a two-state Markov
chain — decides whether the human looks at the robot (eye contact). The human lets go of the ball only while
looking at the robot and only when a robot hand has closed around it; that completes the handover.

``get_state()``/``set_state()`` save and restore the complete simulation (MuJoCo's full integration state,
the env's random generator, attention, drift and step counter), so that a restored state followed by the
same action gives bit-identical results: the search branches on this.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar

import gymnasium as gym
import mujoco
import numpy as np

from pistam.env.actions import ACTION_LABELS, ACTION_NAMES, ACTIONS, N_ACTIONS
from pistam.env.features import FEATURE_INDEX, FEATURE_NAMES, FEATURE_SCALE, N_FEATURES, FeatureReader

SCENE_XML = Path(__file__).parent / "assets" / "scene.xml"
BALL_HOME = np.array([0.0, 0.0, 0.56])
"""Nominal ball position (world, m): above the robot's cameras, held out by the kneeling human."""
HUMAN_HAND_HOME = np.array([0.035, 0.0, 0.54])
GRASP_RADIUS = 0.035
"""A closed hand holds the ball only if its grasp point is within this distance (m) of the ball's centre."""
START_DISTANCE = (0.45, 0.60)
"""Δ: the robot starts this far (m) in front of the ball (paper Sec. V-B)."""
START_LATERAL = 0.05
"""Δ: lateral offset (m) drawn in ±START_LATERAL."""
START_HEADING = np.deg2rad(10.0)
"""Δ: heading offset (rad) drawn in ±START_HEADING."""
RESET_RANGES = {"distance": (0.05, 1.5), "lateral": (-0.5, 0.5), "heading": (-np.pi, np.pi)}
"""Allowed values (m, m, rad) of the reset options that fix a start; outside them the world is not modelled."""
PHYSICS_BOUND = 1e6
"""|value| above which a snapshot's physics state is refused (positions are metres, velocities m/s)."""
ARM_HOME = {
    "l": (1.0, 0.35, -0.6, -1.2),
    "r": (1.0, -0.35, 0.6, 1.2),
}
"""Initial (shoulder pitch, shoulder roll, elbow yaw, elbow roll) of each arm, rad."""
ATTENTION_TURN = 1.2
"""Human head yaw (rad) while looking away."""
DRIFT_LIMIT = 0.03
"""The hand's drift stays within ±DRIFT_LIMIT (m) per axis."""
OBS_BOUND = 4.0
"""Every feature lies in ±OBS_BOUND: positions within the 1.5 m workspace, angles within ±π, image
coordinates within ±2, bits in {0, 1}."""


@dataclass(frozen=True)
class AttentionProcess:
    """Eye contact as a two-state Markov chain, one transition per env step."""

    p_look_away: float = 0.05
    """Probability per step that a human looking at the robot looks away."""
    p_look_back: float = 0.15
    """Probability per step that a human looking away looks back at the robot."""

    @property
    def stationary(self) -> float:
        """Long-run fraction of steps with eye contact."""
        return self.p_look_back / (self.p_look_away + self.p_look_back)


@dataclass(frozen=True)
class Presentation:
    """The human presents the ball: approach, present, wait (the phases of handover studies).

    While the human looks at the robot and the robot's base is within ``distance`` (m, horizontal) of the
    ball's home, the presentation level p rises by ``rate`` per step towards 1; otherwise it falls by
    ``rate`` towards 0. The hand holding the ball moves ``p · reach`` (m) from its home horizontally towards
    the robot's nearer hand — the point ``side`` (m) to that side of the base centre, the side the ball is
    on as the presentation starts (kept until it ends) — but never closer than ``gap`` (m) to that point.
    The ball stays at its height, above both cameras.
    ``reach = 0`` is a partner who holds the ball still (apart from the drift).
    """

    distance: float = 0.35
    reach: float = 0.10
    gap: float = 0.12
    side: float = 0.06
    rate: float = 0.25

    def __post_init__(self) -> None:
        for name in ("distance", "reach", "gap", "side", "rate"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and np.isfinite(value) and value >= 0):
                raise ValueError(f"Presentation.{name} must be a finite number >= 0, got {value!r}")
        if self.rate > 1:
            raise ValueError(f"Presentation.rate must be in [0, 1], got {self.rate!r}")


@dataclass(frozen=True)
class RewardWeights:
    """The terms of R(s) (paper Sec. V-A); see ``HandoverEnv``'s docstring for the formula."""

    distance: float = 0.7
    """Weight of the distance term exp(−d / distance_scale)."""
    centring: float = 0.3
    """Weight of the ball's centring in the better camera."""
    distance_scale: float = 0.25
    """Length scale (m) of the distance term."""
    early_factor: float = 0.5
    """R is multiplied by this while a hand is closed away from the ball."""

    def __post_init__(self) -> None:
        for name in ("distance", "centring", "distance_scale", "early_factor"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and np.isfinite(value) and value >= 0):
                raise ValueError(f"RewardWeights.{name} must be a finite number >= 0, got {value!r}")
        if self.distance + self.centring > 1 + 1e-12 or self.early_factor > 1 or self.distance_scale == 0:
            raise ValueError(
                "RewardWeights need distance + centring <= 1, early_factor <= 1 and distance_scale > 0 "
                f"so that R stays in [0, 1]; got {self}"
            )


def _option(options: dict, name: str, default: float, bounds: tuple[float, float]) -> float:
    """A numeric reset option (or ``default``), refused unless finite and within ``bounds``."""
    value = options.get(name, default)
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ValueError(f"reset option {name} must be a number, got {value!r}")
    if not bounds[0] <= float(value) <= bounds[1]:  # NaN fails this too
        raise ValueError(f"reset option {name} must be finite and in [{bounds[0]:g}, {bounds[1]:g}], got {value!r}")
    return float(value)


@dataclass(frozen=True)
class HandoverSnapshot:
    """Everything needed to continue a simulation exactly: see ``HandoverEnv.get_state``."""

    physics: np.ndarray
    rng_state: dict = field(repr=False)
    attention: bool
    drift: np.ndarray
    steps: int
    success: bool
    presented: float = 0.0
    present_side: float = 1.0


class HandoverEnv(gym.Env):
    """The handover task. Actions ``Discrete(27)``; observations the 36-feature state vector.

    Reward (paper Sec. V-A), with d the smaller distance of a grasp point to the ball, c_k the centring of
    the ball in camera k (c_k = visible_k · (1 − ‖(u_k, v_k)‖/√2)), and *early* = a hand is closed without
    the ball within ``GRASP_RADIUS`` of its grasp point; w = ``RewardWeights`` (defaults 0.7, 0.3, 0.25, 0.5):

        R(s) = 1                                                                     if the handover is complete,
        R(s) = (w.distance · exp(−d / w.distance_scale) + w.centring · max_k c_k) · (w.early_factor if early else 1)

    so R ∈ [0, 1]: it penalises the robot–target distance, head orientations where the ball is not centred
    in either camera, and closing a hand before the object is reached. Each term is in ``info`` after every
    step (``reward_distance``, ``reward_centring``, ``early_close``). An episode terminates on a completed
    handover and is truncated after ``max_steps`` steps.

    The human partner (``Presentation``) brings the ball towards the robot once it is near and looked at,
    as partners do in handover studies; ``Presentation(reach=0)`` holds it still.
    """

    metadata: ClassVar[dict] = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(
        self,
        *,
        render_mode: str | None = None,
        max_steps: int = 100,
        n_substeps: int = 50,
        attention: AttentionProcess | None = None,
        drift_scale: float = 0.003,
        presentation: Presentation | None = None,
        reward_weights: RewardWeights | None = None,
        render_size: tuple[int, int] = (240, 320),
    ) -> None:
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        if max_steps < 1 or n_substeps < 1:
            raise ValueError(f"max_steps and n_substeps must be >= 1, got {max_steps}, {n_substeps}")
        if presentation is not None and not isinstance(presentation, Presentation):
            raise ValueError(f"presentation must be a Presentation, got {presentation!r}")
        if reward_weights is not None and not isinstance(reward_weights, RewardWeights):
            raise ValueError(f"reward_weights must be a RewardWeights, got {reward_weights!r}")
        self.presentation = presentation or Presentation()
        self.reward_weights = reward_weights or RewardWeights()
        self.render_mode = render_mode
        self.max_steps = max_steps
        self.n_substeps = n_substeps
        self.attention_process = attention or AttentionProcess()
        self.drift_scale = drift_scale
        self.render_size = render_size

        self.model = mujoco.MjModel.from_xml_path(str(SCENE_XML))
        self.data = mujoco.MjData(self.model)
        self._scratch = mujoco.MjData(self.model)  # kinematics for IK and heat-maps, never stepped
        self._reader = FeatureReader(self.model)
        self._state_sig = mujoco.mjtState.mjSTATE_INTEGRATION
        self._state_size = mujoco.mj_stateSize(self.model, self._state_sig)
        self._renderer: mujoco.Renderer | None = None

        m = self.model
        self._act = {m.actuator(i).name: i for i in range(m.nu)}
        self._arm_joints = {
            s: [m.joint(f"{s}_{j}").id for j in ("shoulder_pitch", "shoulder_roll", "elbow_yaw", "elbow_roll")]
            for s in ("l", "r")
        }
        self._eq = {m.eq(i).name: i for i in range(m.neq)}
        self._human_hand_mocap = m.body("human_hand").mocapid[0]
        self._base_body = m.body("base").id

        self.action_space = gym.spaces.Discrete(N_ACTIONS)
        self.observation_space = gym.spaces.Box(-OBS_BOUND, OBS_BOUND, shape=(N_FEATURES,), dtype=np.float64)
        self.action_names: tuple[str, ...] = ACTION_NAMES
        self.action_labels: tuple[str, ...] = ACTION_LABELS
        self.feature_names: tuple[str, ...] = FEATURE_NAMES
        self.feature_scale: np.ndarray = FEATURE_SCALE.copy()

        self._attention = True
        self._drift = np.zeros(3)
        self._presented = 0.0
        self._present_side = 1.0
        self._steps = 0
        self._success = False

    # -- Gymnasium API -------------------------------------------------------------------------------------

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        """Start from Δ (paper Sec. V-B): 45–60 cm in front of the ball, small lateral and heading offsets.

        ``options`` may fix the start: ``distance`` (m in front of the ball), ``lateral`` (m), ``heading``
        (rad), ``attention`` (bool; default drawn from the attention process's stationary distribution).
        """
        super().reset(seed=seed)
        options = dict(options or {})
        unknown = set(options) - {"distance", "lateral", "heading", "attention"}
        if unknown:
            raise ValueError(f"unknown reset options {sorted(unknown)}; use distance, lateral, heading, attention")
        rng = self.np_random
        draws = (
            rng.uniform(*START_DISTANCE),
            rng.uniform(-START_LATERAL, START_LATERAL),
            rng.uniform(-START_HEADING, START_HEADING),
            rng.random(),
        )
        distance = _option(options, "distance", draws[0], RESET_RANGES["distance"])
        lateral = _option(options, "lateral", draws[1], RESET_RANGES["lateral"])
        heading = _option(options, "heading", draws[2], RESET_RANGES["heading"])
        attention = options.get("attention", draws[3] < self.attention_process.stationary)
        if not isinstance(attention, (bool, np.bool_)):
            raise ValueError(f"reset option attention must be True or False, got {attention!r}")
        attention = bool(attention)

        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        self._set_joint(d, "base_x", BALL_HOME[0] - distance)
        self._set_joint(d, "base_y", BALL_HOME[1] + lateral)
        self._set_joint(d, "base_yaw", heading)
        for side, angles in ARM_HOME.items():
            for jid, q in zip(self._arm_joints[side], angles, strict=True):
                d.qpos[m.jnt_qposadr[jid]] = q
        self._attention = attention
        self._drift = np.zeros(3)
        self._presented = 0.0
        self._present_side = 1.0
        self._steps = 0
        self._success = False
        self._set_joint(d, "human_head_yaw", 0.0 if attention else ATTENTION_TURN)
        d.mocap_pos[self._human_hand_mocap] = HUMAN_HAND_HOME
        ball_adr = m.joint("ball").qposadr[0]
        d.qpos[ball_adr : ball_adr + 3] = BALL_HOME
        d.qpos[ball_adr + 3 : ball_adr + 7] = (1.0, 0.0, 0.0, 0.0)
        for _name, adr in self._act.items():  # position targets = current joint positions
            d.ctrl[adr] = d.qpos[m.jnt_qposadr[m.actuator_trnid[adr, 0]]]
        d.eq_active[self._eq["human_grip"]] = 1
        d.eq_active[self._eq["l_grip"]] = 0
        d.eq_active[self._eq["r_grip"]] = 0
        mujoco.mj_forward(m, d)
        return self.features(), {"success": False, "attention": attention}

    def step(self, action):
        """Apply one action, advance the human and the physics; returns the Gymnasium 5-tuple."""
        if self._success:
            raise RuntimeError("the handover is complete; call reset() before step()")
        if isinstance(action, (bool, np.bool_)) or not self.action_space.contains(action):
            raise ValueError(f"action must be an int in [0, {N_ACTIONS}), got {action!r}")
        self._apply(int(action))
        self._advance_human()
        mujoco.mj_step(self.model, self.data, nstep=self.n_substeps)
        # mj_step leaves positions one substep behind qpos; recompute them (kinematics and camera poses, all
        # that the features read) so that the observation describes the state get_state saves, exactly as
        # set_state's mj_forward computes them. The next step is unchanged by it.
        mujoco.mj_kinematics(self.model, self.data)
        mujoco.mj_camlight(self.model, self.data)
        self._steps += 1
        closed = self.hands_closed()
        around = self._reader.grasp_distances(self.data) < GRASP_RADIUS
        gripping = [c and a for c, a in zip(closed, around, strict=True)]
        if self._attention and any(gripping):
            self._success = True
            side = "l_grip" if gripping[0] else "r_grip"
            self.data.eq_active[self._eq[side]] = 1
            self.data.eq_active[self._eq["human_grip"]] = 0
        obs = self.features()
        terms = self.reward_terms(obs)
        truncated = not self._success and self._steps >= self.max_steps
        info = {"success": self._success, "attention": self._attention, "presented": self._presented, **terms}
        return obs, terms["reward"], self._success, truncated, info

    def render(self):
        """The top camera's RGB image, (H, W, 3) uint8 (``render_mode="rgb_array"``)."""
        if self.render_mode != "rgb_array":
            return None
        return self.render_camera("camera_top")

    def render_camera(self, camera: str | int = "camera_top") -> np.ndarray:
        """An RGB image from any camera of the scene (``camera_top``, ``camera_bottom``, or -1 for free)."""
        if self._renderer is None:
            self._renderer = mujoco.Renderer(self.model, *self.render_size)
        self._renderer.update_scene(self.data, camera=camera)
        return self._renderer.render()

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    # -- state ---------------------------------------------------------------------------------------------

    def features(self) -> np.ndarray:
        """The current state vector (see ``pistam.env.features``)."""
        return self._reader.read(self.data, self.hands_closed(), self._attention)

    def reward(self, features: np.ndarray) -> float:
        """R(s) in [0, 1] (paper Sec. V-A); the formula is in the class docstring."""
        return self.reward_terms(features)["reward"]

    def reward_terms(self, features: np.ndarray) -> dict[str, float]:
        """R(s) and its terms: ``reward``, ``reward_distance`` (exp(−d/scale)), ``reward_centring`` (max_k c_k),
        ``early_close`` (1.0 while a hand is closed away from the ball)."""
        f, w = features, self.reward_weights
        dist = min(f[FEATURE_INDEX["lhand_ball_dist"]], f[FEATURE_INDEX["rhand_ball_dist"]])
        centring = max(
            f[FEATURE_INDEX[f"{c}_visible"]]
            * (1.0 - np.hypot(f[FEATURE_INDEX[f"{c}_u"]], f[FEATURE_INDEX[f"{c}_v"]]) / np.sqrt(2))
            for c in ("top", "bottom")
        )
        early = any(
            f[FEATURE_INDEX[f"{s}hand_closed"]] > 0.5 and f[FEATURE_INDEX[f"{s}hand_ball_dist"]] >= GRASP_RADIUS
            for s in ("l", "r")
        )
        near = float(np.exp(-dist / w.distance_scale))
        centring = max(float(centring), 0.0)
        value = (w.distance * near + w.centring * centring) * (w.early_factor if early else 1.0)
        value = 1.0 if self._success else float(np.clip(value, 0.0, 1.0))
        return {"reward": value, "reward_distance": near, "reward_centring": centring, "early_close": float(early)}

    def hands_closed(self) -> tuple[bool, bool]:
        """Commanded hand states (left, right): True when closed."""
        c = self.data.ctrl
        return bool(c[self._act["l_finger_upper"]] > 0.5), bool(c[self._act["r_finger_upper"]] > 0.5)

    @property
    def attention(self) -> bool:
        """The attention bit: True while the human looks at the robot."""
        return self._attention

    @property
    def success(self) -> bool:
        """True once the handover is complete."""
        return self._success

    @property
    def steps(self) -> int:
        return self._steps

    def get_state(self) -> HandoverSnapshot:
        """A complete snapshot: ``mj_getState`` (full integration state) plus the env's own random state."""
        physics = np.empty(self._state_size)
        mujoco.mj_getState(self.model, self.data, physics, self._state_sig)
        return HandoverSnapshot(
            physics=physics,
            rng_state=self.np_random.bit_generator.state,
            attention=self._attention,
            drift=self._drift.copy(),
            steps=self._steps,
            success=self._success,
            presented=self._presented,
            present_side=self._present_side,
        )

    def set_state(self, snapshot: HandoverSnapshot) -> None:
        """Restore a snapshot taken by ``get_state`` (of this model); a bad snapshot changes nothing."""
        self._check_snapshot(snapshot)
        mujoco.mj_setState(self.model, self.data, snapshot.physics, self._state_sig)
        self.np_random.bit_generator.state = snapshot.rng_state
        self._attention = snapshot.attention
        self._drift = snapshot.drift.copy()
        self._presented = float(snapshot.presented)
        self._present_side = float(snapshot.present_side)
        self._steps = snapshot.steps
        self._success = snapshot.success
        mujoco.mj_forward(self.model, self.data)

    def features_with_base_at(self, xy: np.ndarray) -> np.ndarray:
        """State vectors with the base moved to ``xy`` (m, (m, 2), relative to the ball), all else as now.

        Kinematics only (no physics): used to draw affordance heat-maps over base positions.
        """
        xy = np.atleast_2d(np.asarray(xy, dtype=float))
        if xy.ndim != 2 or xy.shape[1] != 2:
            raise ValueError(f"xy must have shape (m, 2), got {xy.shape}")
        s, m = self._scratch, self.model
        s.qpos[:] = self.data.qpos
        s.mocap_pos[:] = self.data.mocap_pos
        s.mocap_quat[:] = self.data.mocap_quat
        ball = self.data.xpos[m.body("ball").id]
        out = np.empty((len(xy), N_FEATURES))
        closed = self.hands_closed()
        for k, (x, y) in enumerate(xy):
            self._set_joint(s, "base_x", ball[0] + x)
            self._set_joint(s, "base_y", ball[1] + y)
            mujoco.mj_kinematics(m, s)
            mujoco.mj_camlight(m, s)  # camera poses are not part of mj_kinematics
            out[k] = self._reader.read(s, closed, self._attention)
        return out

    # -- internals -----------------------------------------------------------------------------------------

    def _check_snapshot(self, snapshot) -> None:
        """Raise ValueError naming the first bad part of ``snapshot``, before anything is restored."""

        def bad(part: str, why: str) -> ValueError:
            return ValueError(f"set_state: snapshot.{part} {why}; pass a HandoverSnapshot from get_state()")

        if not isinstance(snapshot, HandoverSnapshot):
            raise ValueError(f"set_state needs a HandoverSnapshot from get_state(), got {type(snapshot).__name__}")
        physics = np.asarray(snapshot.physics)
        if physics.shape != (self._state_size,) or not np.issubdtype(physics.dtype, np.floating):
            raise bad("physics", f"must be a float array of shape ({self._state_size},), got {physics.shape}")
        if not np.all(np.isfinite(physics)) or np.abs(physics).max(initial=0.0) > PHYSICS_BOUND:
            raise bad("physics", f"must be finite and within ±{PHYSICS_BOUND:g}")
        drift = np.asarray(snapshot.drift)
        if drift.shape != (3,) or not np.all(np.isfinite(drift)):
            raise bad("drift", f"must be 3 finite numbers, got shape {drift.shape}")
        for part in ("attention", "success"):
            if not isinstance(getattr(snapshot, part), (bool, np.bool_)):
                raise bad(part, f"must be True or False, got {getattr(snapshot, part)!r}")
        steps = snapshot.steps
        if isinstance(steps, (bool, np.bool_)) or not isinstance(steps, (int, np.integer)) or steps < 0:
            raise bad("steps", f"must be an int >= 0, got {steps!r}")
        presented = snapshot.presented
        if not isinstance(presented, (int, float, np.floating)) or not 0.0 <= presented <= 1.0:
            raise bad("presented", f"must be a number in [0, 1], got {presented!r}")
        if snapshot.present_side not in (-1.0, 1.0):
            raise bad("present_side", f"must be -1.0 or 1.0, got {snapshot.present_side!r}")
        probe = type(self.np_random.bit_generator)()
        try:
            probe.state = snapshot.rng_state
        except (TypeError, ValueError, KeyError) as error:
            raise bad("rng_state", f"is not a {type(probe).__name__} state ({error!r})") from None

    def _set_joint(self, data: mujoco.MjData, name: str, value: float) -> None:
        data.qpos[self.model.joint(name).qposadr[0]] = value

    def _apply(self, action: int) -> None:
        act, c = ACTIONS[action], self.data.ctrl
        if act.chain == "head":
            for k, name in enumerate(("head_yaw", "head_pitch")):
                self._set_ctrl(name, c[self._act[name]] + act.delta[k])
        elif act.chain == "body":
            yaw = c[self._act["base_yaw"]]
            fwd, left, turn = act.delta
            self._set_ctrl("base_x", c[self._act["base_x"]] + np.cos(yaw) * fwd - np.sin(yaw) * left)
            self._set_ctrl("base_y", c[self._act["base_y"]] + np.sin(yaw) * fwd + np.cos(yaw) * left)
            self._set_ctrl("base_yaw", yaw + turn)
        elif act.chain in ("left_arm", "right_arm"):
            self._reach(act.chain[0], np.asarray(act.delta))
        elif act.chain in ("left_hand", "right_hand"):
            for finger in ("upper", "lower"):
                self._set_ctrl(f"{act.chain[0]}_finger_{finger}", act.delta[0])

    def _set_ctrl(self, name: str, value: float) -> None:
        adr = self._act[name]
        lo, hi = self.model.actuator_ctrlrange[adr]
        self.data.ctrl[adr] = min(max(value, lo), hi)

    def _reach(
        self, side: str, step_base: np.ndarray, iterations: int = 30, damping: float = 0.02, tolerance: float = 5e-4
    ) -> None:
        """Move the arm's joint targets so its grasp point moves by ``step_base`` (m, base frame).

        Damped least squares on the four arm joints, from the commanded posture with the current base pose,
        until the grasp point is within ``tolerance`` of the target or stops getting closer; joint limits are
        respected by clipping, so an unreachable target moves the hand as far as it can.
        """
        m, s = self.model, self._scratch
        s.qpos[:] = self.data.qpos
        joints = self._arm_joints[side]
        adrs = [m.jnt_qposadr[j] for j in joints]
        dofs = [m.jnt_dofadr[j] for j in joints]
        names = [m.joint(j).name for j in joints]
        q = np.array([self.data.ctrl[self._act[n]] for n in names])
        lo, hi = m.jnt_range[joints, 0], m.jnt_range[joints, 1]
        site = m.site(f"{side}_grasp").id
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
        for n, value in zip(names, q, strict=True):
            self._set_ctrl(n, value)

    def _advance_human(self) -> None:
        """One step of the attention process, the presentation and the hand's drift (fixed draws per step)."""
        rng = self.np_random
        flip, noise = rng.random(), rng.standard_normal(3)
        p = self.attention_process.p_look_away if self._attention else self.attention_process.p_look_back
        if flip < p:
            self._attention = not self._attention
        self._drift = np.clip(0.9 * self._drift + self.drift_scale * noise, -DRIFT_LIMIT, DRIFT_LIMIT)
        pres = self.presentation
        base = self.data.xpos[self._base_body, :2]
        rot = self.data.xmat[self._base_body].reshape(3, 3)[:2, :2]
        if self._presented == 0.0:  # the side is chosen as a presentation starts and kept while it lasts
            self._present_side = 1.0 if (rot.T @ (BALL_HOME[:2] - base))[1] >= 0 else -1.0
        aim = base + rot @ np.array([0.0, self._present_side * pres.side])
        towards = aim - BALL_HOME[:2]
        distance = float(np.hypot(*(base - BALL_HOME[:2])))
        wanted = self._attention and distance < pres.distance
        self._presented = float(np.clip(self._presented + (pres.rate if wanted else -pres.rate), 0.0, 1.0))
        offset = np.zeros(3)
        gap = float(np.hypot(*towards))
        if gap > 1e-9:
            offset[:2] = towards / gap * min(self._presented * pres.reach, max(gap - pres.gap, 0.0))
        self.data.mocap_pos[self._human_hand_mocap] = HUMAN_HAND_HOME + offset + self._drift
        self.data.ctrl[self._act["human_head_yaw"]] = 0.0 if self._attention else ATTENTION_TURN
