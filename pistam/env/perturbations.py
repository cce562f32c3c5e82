"""Perturbations of the handover world: what a real NAO meets that the simulator does not.

A ``Perturbation`` is data: one field per factor, 0 = off, validated on construction. ``PerturbedEnv`` applies
one to a ``HandoverEnv`` as a Gymnasium wrapper; with every factor off it is the env itself, bit for bit.

| group | factor | what changes |
|---|---|---|
| sensing | ``position_noise`` (m) | Gaussian noise on the robot's own positions: head and hand positions |
| | ``angle_noise`` (rad) | on the angles: head joints, hand orientations, the ball's bearing, the base heading |
| | ``ball_noise`` (m) | on where the ball is: ball position and distance, grasp distances, base − ball |
| | ``image_noise`` (image units) | on (u, v) of each camera that sees the ball |
| | ``ball_lost`` (probability) | a camera misses the ball for a step: its (u, v, visible) read (2, 2, 0); when both |
| | | miss it the ball's estimates (position, polar, grasp distances, base − ball) keep their last values |
| | ``latency`` (steps) | the policy sees the observation of ``latency`` steps ago (the start repeated at first) |
| acting | ``mass`` (relative) | each robot body's mass and inertia × U(1 − m, 1 + m), drawn per trial |
| | ``stiffness`` (relative) | each robot actuator's kp × U(1 − s, 1 + s), per trial |
| | ``damping`` (relative) | each robot joint's damping and its actuator's kv × U(1 − d, 1 + d), per trial |
| | ``friction`` (rad) | dry friction on each robot hinge: a dead band U(0, f) rad (frictionloss = kp × band) |
| | ``action_repeat`` (probability) | the previous action is executed again instead of the new one |
| partner | ``ball_height`` (m) | the ball is held U(−h, h) higher, per trial (the grip's offset moves, not the hand) |
| | ``inattention`` (relative) | look-aways last 1 + x times longer (the look-back probability ÷ (1 + x)) |
| | ``drift`` (relative) | the hand's drift is 1 + x times stronger (``drift_scale`` × (1 + x)) |
| start | ``start_farther`` (m) | Δ's start distance + U(0, d) |
| | ``start_wider`` (m) | Δ's lateral offset pushed outwards by U(0, w) |
| | ``start_turned`` (rad) | Δ's heading offset pushed outwards by U(0, a) |

Seeding: ``reset(seed=s)`` seeds one generator per factor, ``SeedSequence([s, PERTURBATION_SALT, k])`` for the
k-th factor of ``FACTORS``, apart from the env's own generator (which the wrapper never draws from). A factor's
draws therefore depend only on the trial's seed and that factor: the same trial seed gives the same perturbed
trial, and a factor draws the same numbers alone or together with others. Per-trial draws come at reset,
per-step draws at every observation (and every action for ``action_repeat``). A ``reset()`` without a seed
continues the generators (a wrapper never seeded starts from ``SeedSequence([PERTURBATION_SALT, k])``).
The start factors replay Δ's own draw (Gymnasium's seeding of ``s``, then ``draw_start``) and pass the moved
start as reset options, so the env's random stream is the one of the unperturbed trial.

``LEVELS`` holds a realistic and a harsh level of every factor with its source (``docs/reality-gap.md``).
The env layer knows nothing of π-STAM; this module imports only from ``pistam.env``.
"""

from __future__ import annotations

import dataclasses
import math
from collections import deque
from dataclasses import dataclass
from typing import Any, NamedTuple

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium.utils import seeding

from pistam.env.features import FEATURE_GROUP_SLICES, FEATURE_INDEX, N_FEATURES, OUT_OF_VIEW
from pistam.env.handover import OBS_BOUND, HandoverEnv
from pistam.env.partner import AttentionProcess
from pistam.env.start import RESET_RANGES, START_DISTANCE, START_HEADING, START_LATERAL, draw_start

PERTURBATION_SALT = 0x9E47
"""Tells the perturbation's generators apart from every other stream seeded from a trial's seed."""

_PROBABILITIES = ("ball_lost", "action_repeat")
_SPREADS = ("mass", "stiffness", "damping")
_UPPER = {
    "position_noise": 0.1,
    "angle_noise": 0.5,
    "ball_noise": 0.2,
    "image_noise": 1.0,
    "friction": 0.5,
    "ball_height": 0.2,
    "inattention": 100.0,
    "drift": 100.0,
    "start_farther": RESET_RANGES["distance"][1] - START_DISTANCE[1],
    "start_wider": RESET_RANGES["lateral"][1] - START_LATERAL,
    "start_turned": float(RESET_RANGES["heading"][1] - START_HEADING),
}
MAX_LATENCY = 50
"""Longest observation latency (steps) accepted."""


@dataclass(frozen=True)
class Perturbation:
    """How the world departs from the simulator, one field per factor (0 = off); the module docstring says
    what each does."""

    position_noise: float = 0.0
    angle_noise: float = 0.0
    ball_noise: float = 0.0
    image_noise: float = 0.0
    ball_lost: float = 0.0
    latency: int = 0
    mass: float = 0.0
    stiffness: float = 0.0
    damping: float = 0.0
    friction: float = 0.0
    action_repeat: float = 0.0
    ball_height: float = 0.0
    inattention: float = 0.0
    drift: float = 0.0
    start_farther: float = 0.0
    start_wider: float = 0.0
    start_turned: float = 0.0

    def __post_init__(self) -> None:
        for name in FACTORS:
            value = getattr(self, name)
            if name == "latency":
                ok = isinstance(value, int | np.integer) and not isinstance(value, bool) and 0 <= value <= MAX_LATENCY
                if not ok:
                    raise ValueError(f"Perturbation.latency must be a whole number of steps in [0, {MAX_LATENCY}], "
                                     f"got {value!r}")  # fmt: skip
                continue
            if isinstance(value, bool) or not isinstance(value, int | float | np.floating | np.integer):
                raise ValueError(f"Perturbation.{name} must be a number, got {value!r}")
            if name in _PROBABILITIES:
                low, high, rule = 0.0, 1.0, "a probability in [0, 1]"
            elif name in _SPREADS:
                low, high, rule = 0.0, 0.95, "a relative spread in [0, 0.95]"
            else:
                low, high = 0.0, _UPPER[name]
                rule = f"in [0, {high:g}]"
            if not (math.isfinite(value) and low <= value <= high):
                raise ValueError(f"Perturbation.{name} must be {rule}, got {value!r}")

    @property
    def active(self) -> tuple[str, ...]:
        """The factors that are on (non-zero), in ``FACTORS`` order."""
        return tuple(name for name in FACTORS if getattr(self, name) != 0)

    @classmethod
    def at(cls, level: str, factors: tuple[str, ...] | None = None) -> Perturbation:
        """Every factor of ``factors`` (default: all) at ``LEVELS``' ``level`` ("realistic" or "harsh")."""
        if level not in LEVEL_NAMES:
            raise ValueError(f"level must be one of {LEVEL_NAMES}, got {level!r}")
        chosen = FACTORS if factors is None else tuple(factors)
        unknown = [f for f in chosen if f not in FACTORS]
        if unknown:
            raise ValueError(f"unknown perturbation factors {unknown}; known: {', '.join(FACTORS)}")
        return cls(**{f: getattr(LEVELS[f], level) for f in chosen})

    def to_dict(self) -> dict[str, float]:
        return dataclasses.asdict(self)


FACTORS: tuple[str, ...] = tuple(f.name for f in dataclasses.fields(Perturbation))
"""The factors, in the order of ``Perturbation``'s fields (the index k of each one's generator)."""
GROUPS: dict[str, tuple[str, ...]] = {
    "sensing": FACTORS[:6],
    "acting": FACTORS[6:11],
    "partner": FACTORS[11:14],
    "start": FACTORS[14:],
}


class Level(NamedTuple):
    """A factor's realistic and harsh level, its unit and where the realistic one comes from."""

    realistic: float
    harsh: float
    unit: str
    source: str


LEVEL_NAMES = ("realistic", "harsh")
LEVELS: dict[str, Level] = {
    "position_noise": Level(0.002, 0.01, "m", "12-bit joint encoders (0.1°, Aldebaran; Wirbel et al. 2014) over the "
                            "0.22 m arm chain, plus gear backlash"),
    "angle_noise": Level(0.01, 0.05, "rad", "ball bearing from a 2 px centroid error at 320×240 over 60.9° HFOV "
                         "(Aldebaran camera page); NAO's walk heading is imprecise (Wirbel et al. 2014)"),
    "ball_noise": Level(0.01, 0.04, "m", "depth from the ball's apparent size: 1 px of radius at 320×240 is 1 cm "
                        "at 0.3 m and 4 cm at the 0.55 m start (Aldebaran camera page)"),
    "image_noise": Level(0.0125, 0.05, "image units", "2 px of the 160 px half-width at 320×240 (harsh: 8 px)"),
    "ball_lost": Level(0.05, 0.3, "probability", "colour-blob detection under changing light (B-Human 2016)"),
    "latency": Level(1, 3, "steps", "one 30 fps frame (33 ms) + processing + a 20 ms ALMotion cycle ≈ one "
                     "0.1 s step (Aldebaran camera and ALMotion pages)"),
    "mass": Level(0.05, 0.2, "relative", "documented NAO masses differ by 3 % between V3.2 and V3.3 (Aldebaran "
                  "masses pages)"),
    "stiffness": Level(0.2, 0.5, "relative", "motor controllers lower the stiffness as the motors heat "
                       "(B-Human docs, heat adjustment)"),
    "damping": Level(0.2, 0.5, "relative", "as stiffness: the same motor controllers and heating"),
    "friction": Level(0.0017, 0.01, "rad", "a dead band of one encoder count (0.1°; harsh: about 0.6°)"),
    "action_repeat": Level(0.05, 0.2, "probability", "ALMotion falls behind its 20 ms cycle under load and skips "
                           "(Aldebaran ALMotion advanced page)"),
    "ball_height": Level(0.05, 0.15, "m", "givers adapt the handover location to the receiver and the distance "
                         "(Kato et al. 2019; Hansen et al. 2017)"),
    "inattention": Level(0.5, 2.0, "relative", "receivers' gaze shifts between face, hand and object "
                         "(Moon et al. 2014; Faibish et al. 2022)"),
    "drift": Level(1.0, 3.0, "relative", "a held-out hand is not still: the handover location varies from trial "
                   "to trial (Kato et al. 2019)"),
    "start_farther": Level(0.1, 0.3, "m", "NAO's walk API slips and its odometry is unreliable (Wirbel et al. "
                           "2014; Cervera et al. 2012)"),
    "start_wider": Level(0.05, 0.15, "m", "as start_farther"),
    "start_turned": Level(float(np.deg2rad(10.0)), float(np.deg2rad(30.0)), "rad", "as start_farther: the "
                          "orientation is often not precise (Wirbel et al. 2014)"),
}  # fmt: skip
"""A realistic and a harsh level of every factor, written down before anything was measured; the sources are
cited by name and address in ``docs/reality-gap.md``."""

_NOISE_GROUPS = {
    "position_noise": ("head_position", "lhand_position", "rhand_position"),
    "angle_noise": ("head_joints", "lhand_orientation", "rhand_orientation"),
    "ball_noise": ("ball_position", "grasp_distances"),
}
_EXTRA = {"angle_noise": ("ball_bearing", "base_yaw"), "ball_noise": ("ball_dist", "base_x", "base_y")}


def _indices(groups: tuple[str, ...], names: tuple[str, ...] = ()) -> np.ndarray:
    idx = [i for g in groups for i in range(*FEATURE_GROUP_SLICES[g].indices(N_FEATURES))]
    return np.array(sorted(idx + [FEATURE_INDEX[n] for n in names]), dtype=int)


NOISE_FEATURES: dict[str, np.ndarray] = {
    name: _indices(groups, _EXTRA.get(name, ())) for name, groups in _NOISE_GROUPS.items()
}
"""The state-vector entries each noise factor perturbs."""
CAMERA_FEATURES = tuple(np.array([FEATURE_INDEX[f"{c}_{k}"] for k in ("u", "v", "visible")]) for c in ("top", "bottom"))
"""(u, v, visible) of the top and the bottom camera."""
BALL_ESTIMATES = _indices(("ball_position", "ball_polar", "grasp_distances"), ("base_x", "base_y"))
"""The ball's estimates that keep their last values while both cameras miss it."""


def factor_rng(seed: int | None, factor: str) -> np.random.Generator:
    """The generator of ``factor`` for the trial of Δ seed ``seed`` (None: the unseeded one)."""
    k = FACTORS.index(factor)
    entropy = [PERTURBATION_SALT, k] if seed is None else [int(seed), PERTURBATION_SALT, k]
    return np.random.Generator(np.random.PCG64(np.random.SeedSequence(entropy)))


class PerturbedEnv(gym.Wrapper):
    """A ``HandoverEnv`` under a ``Perturbation`` (module docstring). The wrapper owns the env: it scales the
    env's model on every reset from the values it found at construction."""

    def __init__(self, env: HandoverEnv, perturbation: Perturbation) -> None:
        if not isinstance(env, HandoverEnv):
            raise ValueError(f"PerturbedEnv wraps a HandoverEnv, got {type(env).__name__}")
        if not isinstance(perturbation, Perturbation):
            raise ValueError(f"perturbation must be a Perturbation, got {perturbation!r}")
        super().__init__(env)
        self.perturbation = p = perturbation
        self._rngs = {name: factor_rng(None, name) for name in p.active}
        m = env.model
        robot = m.body("base").id
        self._bodies = np.flatnonzero((m.body_rootid == robot) & (np.arange(m.nbody) != 0))
        joints = np.flatnonzero(m.body_rootid[m.jnt_bodyid] == robot)
        self._actuators = np.array([a for a in range(m.nu) if m.actuator_trnid[a, 0] in joints], dtype=int)
        self._act_dofs = m.jnt_dofadr[m.actuator_trnid[self._actuators, 0]]
        hinge = m.jnt_type[m.actuator_trnid[self._actuators, 0]] == mujoco.mjtJoint.mjJNT_HINGE
        self._hinge = np.flatnonzero(hinge)
        self._grip = m.eq("human_grip").id
        self._ball_adr = int(m.joint("ball").qposadr[0])
        self._nominal = {
            "body_mass": m.body_mass.copy(),
            "body_inertia": m.body_inertia.copy(),
            "gain": m.actuator_gainprm[:, 0].copy(),
            "bias": m.actuator_biasprm[:, 1:3].copy(),
            "dof_damping": m.dof_damping.copy(),
            "dof_frictionloss": m.dof_frictionloss.copy(),
            "grip": m.eq_data[self._grip, :3 + 3].copy(),
        }  # fmt: skip
        if p.inattention:
            a = env.attention_process
            env.attention_process = AttentionProcess(a.p_look_away, a.p_look_back / (1.0 + p.inattention))
        if p.drift:
            env.drift_scale = env.drift_scale * (1.0 + p.drift)
        self._history: deque[np.ndarray] = deque(maxlen=p.latency + 1)
        self._estimate: np.ndarray | None = None
        self._previous_action: int | None = None
        self.world: dict[str, Any] = {}
        """What this trial's per-trial draws set (mass factors, ball height, start, …), for inspection."""

    # -- Gymnasium API -------------------------------------------------------------------------------------

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        p, env = self.perturbation, self.env
        if seed is not None:
            self._rngs = {name: factor_rng(seed, name) for name in p.active}
        self.world = {}
        self._scale_model()
        options = self._start_options(seed, options)
        obs, info = env.reset(seed=seed, options=options)
        if p.ball_height:
            obs = self._raise_ball()
        self._history.clear()
        self._estimate = None
        self._previous_action = None
        return self._observe(obs), info

    def step(self, action):
        p = self.perturbation
        if p.action_repeat:
            repeat = self._rngs["action_repeat"].random() < p.action_repeat
            if repeat and self._previous_action is not None:
                action = self._previous_action
        obs, reward, terminated, truncated, info = self.env.step(action)
        self._previous_action = int(action)
        info["executed_action"] = int(action)
        return self._observe(obs), reward, terminated, truncated, info

    # -- the world -----------------------------------------------------------------------------------------

    def _scale_model(self) -> None:
        """Set the model's masses, gains, damping and friction to nominal × this trial's draws."""
        p, m, nominal = self.perturbation, self.env.model, self._nominal
        if p.mass:
            factor = self._rngs["mass"].uniform(1 - p.mass, 1 + p.mass, size=len(self._bodies))
            m.body_mass[self._bodies] = nominal["body_mass"][self._bodies] * factor
            m.body_inertia[self._bodies] = nominal["body_inertia"][self._bodies] * factor[:, None]
            mujoco.mj_setConst(m, self.env.data)
            self.world["mass"] = factor
        acts = self._actuators
        if p.stiffness:
            factor = self._rngs["stiffness"].uniform(1 - p.stiffness, 1 + p.stiffness, size=len(acts))
            m.actuator_gainprm[acts, 0] = nominal["gain"][acts] * factor
            m.actuator_biasprm[acts, 1] = nominal["bias"][acts, 0] * factor
            self.world["stiffness"] = factor
        if p.damping:
            factor = self._rngs["damping"].uniform(1 - p.damping, 1 + p.damping, size=len(acts))
            m.actuator_biasprm[acts, 2] = nominal["bias"][acts, 1] * factor
            m.dof_damping[self._act_dofs] = nominal["dof_damping"][self._act_dofs] * factor
            self.world["damping"] = factor
        if p.friction:
            band = self._rngs["friction"].uniform(0.0, p.friction, size=len(self._hinge))
            hinge = self._hinge
            kp = m.actuator_gainprm[acts[hinge], 0]
            m.dof_frictionloss[self._act_dofs[hinge]] = nominal["dof_frictionloss"][self._act_dofs[hinge]] + kp * band
            self.world["friction"] = band
        if p.ball_height:
            height = float(self._rngs["ball_height"].uniform(-p.ball_height, p.ball_height))
            grip = nominal["grip"].copy()
            grip[5] += height  # relpose z: the ball's offset from the human's hand
            m.eq_data[self._grip, :6] = grip
            self.world["ball_height"] = height

    def _raise_ball(self) -> np.ndarray:
        """Move the ball at the start to where the moved grip holds it; the observation of that state."""
        env = self.env
        env.data.qpos[self._ball_adr + 2] += self.world["ball_height"]
        mujoco.mj_forward(env.model, env.data)
        return env.features()

    def _start_options(self, seed: int | None, options: dict[str, Any] | None) -> dict[str, Any] | None:
        """Δ's start for this reset, moved farther, wider and turned; None when no start factor is on."""
        p = self.perturbation
        if not (p.start_farther or p.start_wider or p.start_turned):
            return options
        if seed is not None:
            replay, _ = seeding.np_random(seed)
        else:
            replay = np.random.Generator(type(self.env.np_random.bit_generator)())
            replay.bit_generator.state = self.env.np_random.bit_generator.state
        given = dict(options or {})
        distance, lateral, heading, _ = draw_start(replay, given, self.env.attention_process.stationary)
        moved = {}
        if p.start_farther and "distance" not in given:
            moved["distance"] = distance + float(self._rngs["start_farther"].uniform(0.0, p.start_farther))
        if p.start_wider and "lateral" not in given:
            side = 1.0 if lateral >= 0 else -1.0
            moved["lateral"] = lateral + side * float(self._rngs["start_wider"].uniform(0.0, p.start_wider))
        if p.start_turned and "heading" not in given:
            side = 1.0 if heading >= 0 else -1.0
            moved["heading"] = heading + side * float(self._rngs["start_turned"].uniform(0.0, p.start_turned))
        for name, value in moved.items():
            low, high = RESET_RANGES[name]
            moved[name] = min(max(value, low), high)
        self.world["start"] = moved
        return {**given, **moved}

    # -- sensing -------------------------------------------------------------------------------------------

    def _observe(self, true_obs: np.ndarray) -> np.ndarray:
        """What the policy sees of ``true_obs``: misses, noise, then latency."""
        p, rngs = self.perturbation, self._rngs
        if not (p.ball_lost or p.latency or any(getattr(p, n) for n in (*NOISE_FEATURES, "image_noise"))):
            return true_obs
        obs = true_obs.copy()
        lost = (False, False)
        if p.ball_lost:
            draws = rngs["ball_lost"].random(2)
            lost = (bool(draws[0] < p.ball_lost), bool(draws[1] < p.ball_lost))
            for camera, missed in zip(CAMERA_FEATURES, lost, strict=True):
                if missed:
                    obs[camera] = (OUT_OF_VIEW, OUT_OF_VIEW, 0.0)
        for name, idx in NOISE_FEATURES.items():
            sigma = getattr(p, name)
            if sigma:
                obs[idx] += sigma * rngs[name].standard_normal(len(idx))
        if p.image_noise:
            noise = p.image_noise * rngs["image_noise"].standard_normal(4)
            for k, camera in enumerate(CAMERA_FEATURES):
                if obs[camera[2]] > 0.5:  # only a camera that sees the ball measures it
                    obs[camera[:2]] = np.clip(obs[camera[:2]] + noise[2 * k : 2 * k + 2], -OUT_OF_VIEW, OUT_OF_VIEW)
        if lost[0] and lost[1] and self._estimate is not None:
            obs[BALL_ESTIMATES] = self._estimate[BALL_ESTIMATES]
        np.clip(obs, -OBS_BOUND, OBS_BOUND, out=obs)
        self._estimate = obs
        if not p.latency:
            return obs
        if not self._history:
            self._history.extend([obs] * p.latency)
        self._history.append(obs)
        return self._history[0].copy()
