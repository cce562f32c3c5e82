"""Run configuration: one dataclass, a docstring under every field, validated on construction; its presets
("default" and "paper") and where the default departs from the paper (``deviations``)."""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NamedTuple

from pistam.config_checks import ALGORITHMS, numeric_errors, string_errors
from pistam.presets import SETTINGS, SILENT, study_page

PRESETS = ("default", "paper")
"""The named configurations (``Config.preset``): the default run and the paper-literal one."""
QUICK = dict(
    iterations=2,
    rollin_steps=3,
    rollins=1,
    rollin_lateral=None,
    rollins_wide=None,
    wide_steps=None,
    rollins_near=0,
    horizon=2,
    simulations_per_legal=1,
    d0_per_action=4,
    d0_walk=4,
    trials=2,
    trial_steps=15,
    policy_estimators=20,
)
"""The sizes ``--quick`` shrinks a preset to: a few seconds per algorithm (tests, smoke runs)."""


@dataclass(frozen=True)
class Config:
    """Settings of one π-STAM run (Algorithm 1) and of its all-legal baseline.

    ``Config()`` is the default run; ``Config.paper()`` sets every value the paper gives (N = 3, H = 4, ε = 0.3
    in every iteration, Eq. 2 alone, θ and π on all of D, one roll-in of π_{i-1}, random rollouts). The default
    departs from the paper where ``deviations()`` says, each with its study page: its ε schedule, for one, makes
    ε_1 = 1 (every action legal in iteration 1), then ε / i. Each field's docstring says what the field is, the
    paper's value and the study that measures it (``pistam.presets``).
    """

    seed: int = 0
    """Root seed: D0, Δ draws, roll-ins and every search's Generator derive from it (and iteration, t).
    Paper: silent."""
    iterations: int = 3
    """N, the number of policy-improvement iterations. Paper: 3."""
    rollin_steps: int = 30
    """T, roll-in steps per roll-in, with one UCT search at each (H new labels per step). Paper: silent (T).
    Study: docs/studies/rollins.md."""
    rollins: int = 16
    """Roll-ins per iteration, each from its own s_0 ~ Δ; the last ``rollins_wide`` of them are the short wide
    ones for θ. Paper: 1 (Algorithm 1 has one roll-in). Study: docs/studies/rollins.md."""
    horizon: int = 4
    """H, UCT levels per search and the look-ahead window. Paper: 4. Study: docs/studies/search-budget.md."""
    epsilon: float = 0.3
    """ε, the probability that an action under the affordance threshold is made legal anyway (Eq. 2); the
    schedule (``epsilon_schedule``) scales it per iteration. Paper: 0.3. Study: docs/studies/epsilon-schedule.md."""
    epsilon_schedule: str = "all-first"
    """How ε changes over the iterations i = 1…N (``pistam.algorithm.searches.epsilon_at``): "constant" (ε in
    every iteration), "decay" (ε_i = ε / i, the paper's suggested improvement), or "all-first" (ε_1 = 1 when D0
    is random pairs, ``prior`` "random", then ε / i: θ_0 of random labels knows nothing of the task, so
    iteration 1 searches as the baseline does). Paper: "constant". Study: docs/studies/epsilon-schedule.md."""
    epsilon_inactive: float | None = None
    """ε for the actions θ_{i-1} has no mixture for (f_a = 0), in every iteration (None: the iteration's ε, as
    for every other action). Paper: None. Study: docs/studies/epsilon-inactive.md."""
    afforded_top: int = 6
    """At least this many of the most afforded actions are legal by affordance: λ of Eq. 2 is lowered to the
    k-th largest f_a(s) wherever that is below ½ f_max (0: Eq. 2 alone). Paper: 0.
    Study: docs/studies/afforded-top.md."""
    exploration: float = 0.05
    """C of Eq. 1, on the scale of the reward differences between sibling actions. Paper: silent.
    Study: docs/studies/search-budget.md."""
    final_exploration: float | None = 0.0
    """C used when choosing a*_h after the simulations (None: the same C, Eq. 1 as written, which picks the
    action UCT would explore next; 0: the best value). Paper: None. Study: docs/studies/search-budget.md."""
    simulations_per_legal: int = 2
    """UCT simulations per level, per legal action of the level's root (the budget scales with |legal|).
    Paper: silent. Study: docs/studies/search-budget.md."""
    rollout: str = "null"
    """UCT's rollout policy after an expansion: "random" (uniformly random legal actions), "null" (stand still:
    a state's value is where its action leaves the robot) or "policy" (π_{i-1} greedily, the paper's
    "policy-guided UCT" future work). Paper: "random". Study: docs/studies/rollout.md."""
    label_tolerance: float = 0.0
    """Near-ties of the final choice a*_h: among the legal actions whose value is within this of the best, UCT
    takes the one π_{i-1} finds most probable (0: the best, the first of exact ties). Needs ``value`` "best" and
    ``final_exploration`` 0. Paper: 0.0 (no such rule). Study: docs/studies/search-budget.md."""
    rho: float = 0.5
    """ρ of the state comparison, in units of one action step per feature (``pistam.uct.similarity``).
    Paper: silent (ρ)."""
    d0_per_action: int = 10
    """D0 size per action: 27 × this many random state–action pairs from Δ. Paper: silent."""
    d0_walk: int = 12
    """D0 states are Δ starts followed by up to this many random actions, to cover more than Δ itself.
    Paper: silent."""
    prior: str = "demonstrations"
    """D0: "random" (labels uniform), "eye_contact" (only head rotations and null without eye contact) or
    "demonstrations" (scripted example episodes, which the paper allows as D0, Sec. IV: θ_0 then affords each
    action where the example takes it, the close at the ball among them). Paper: "random".
    Study: docs/studies/unseen_seeds.md."""
    backup: str = "mean"
    """What UCT backs up (the V of Eq. 1): "final" (the final reward of each simulation) or "mean" (the mean
    reward along the simulation after the edge, so the action that gains first comes first).
    Paper: "final". Study: docs/studies/search-budget.md."""
    value: str = "best"
    """The V of Eq. 1: "average" (the mean of an edge's back-ups, UCT as usual) or "best" (the best back-up
    through the edge: the simulator is deterministic given its snapshot, so the best window found is what the
    real steps get). Paper: "average". Study: docs/studies/search-budget.md."""
    policy: str = "hist_gradient_boosting"
    """The classifier π_i (Sec. IV: "a (generic) classifier"): "gmm" (GMM classification on the handover
    encoding, ``pistam.models.policy``), "gmm-raw" (the GMM on the raw features) or a scikit-learn classifier:
    "random_forest", "hist_gradient_boosting". Paper: "gmm-raw". Study: docs/studies/policy-classifier.md."""
    class_weight: str = "none"
    """How π weighs the labels: "none" (each pair counts once: GMM classification's prior n_c / n) or "balanced"
    (each action's pairs together weigh the same). Paper: "none". Study: docs/studies/policy-classifier.md."""
    policy_data: str = "delta"
    """What π_i is trained on: "all" of D, "searched" (only the UCT-labelled pairs once there are any) or
    "delta" (those of the roll-ins from Δ alone: the wide roll-ins feed θ only) or "delta_near" (those and the
    near roll-ins', ``rollins_near``). Paper: "all". Study: docs/studies/policy-data.md."""
    policy_prior: bool = True
    """Whether π_i also keeps a prior D0's pairs (``prior`` "eye_contact" or "demonstrations") once searches have
    labelled states, as θ does; a random D0 is dropped either way (``policy_data`` "all" keeps all of D).
    Paper: silent (its π sees all of D). Study: docs/studies/reality_gap_training.md."""
    theta_data: str = "searched"
    """What θ_i (Eq. 3) is fitted on: "all" of D, or "searched" (only the UCT-labelled pairs once there are
    any; a prior D0, ``prior`` "eye_contact" or "demonstrations", stays in θ's data either way).
    Paper: "all". Study: docs/studies/theta-data.md."""
    mirror: str = "theta"
    """Which models also learn from the mirror image of every pair of D (``pistam.env.mirror``): "none",
    "policy" (π_i), "theta" (θ_i) or "both". The world is left–right symmetric, so a mirrored pair is as true
    a label; D itself is unchanged. Paper: "none". Study: docs/studies/mirror.md."""
    affordance: str = "likelihood"
    """What f_a of Eq. 2 is: "likelihood" (p(s | a), each action's mixture on its own states, Eq. 3) or "joint"
    (p(s, a): the same mixtures weighted by each action's share of the labels).
    Paper: "likelihood". Study: docs/studies/afforded-top.md."""
    rollin_expert: float = 0.5
    """β of DAgger's roll-in mixture π̃ = β π* + (1 − β) π̂: the probability that a roll-in step takes the
    search's a*_1 at the previous state instead of π_{i-1}'s action (0: the roll-in follows π_{i-1} alone).
    Paper: 0.0 (Algorithm 1 writes π̃_{i-1} and gives no β). Study: docs/studies/rollin-expert.md."""
    rollin_lateral: float | None = 0.25
    """Half-width (m) of the lateral offset of the wide roll-ins' starts, drawn uniformly (None: no wide
    roll-ins, every start Δ's own); distance and heading stay Δ's, and the trials always start from Δ.
    Paper: None (Δ alone). Study: docs/studies/rollins-wide.md."""
    rollins_wide: int | None = 10
    """How many of each iteration's roll-ins (the last ones) start within ±``rollin_lateral``, None: all of
    them; ignored when ``rollin_lateral`` is None. Paper: 0. Study: docs/studies/rollins-wide.md."""
    wide_steps: int | None = 10
    """Steps of each wide roll-in (None: T, ``rollin_steps``); ignored when ``rollin_lateral`` is None.
    Paper: None. Study: docs/studies/rollins-wide.md."""
    rollins_near: int = 4
    """How many of the wide roll-ins (the last ones) start near the ball instead of beside Δ: at a distance in
    [``pistam.algorithm.rollin.NEAR_MIN``, ``near_distance``] (m), Δ's lateral offset and heading, head and
    arms at rest; ignored when ``rollin_lateral`` is None. Paper: 0. Study: docs/studies/rollins-near.md."""
    near_distance: float = 0.25
    """Farthest start distance (m) of the near roll-ins (``rollins_near``). Paper: silent.
    Study: docs/studies/rollins-near.md."""
    rollin_noise: str = "none"
    """Noise in the roll-ins, after DART (Laskey et al. 2017): "none", or "realistic": π̃_{i-1} sees every roll-in
    step through the realistic sensing factors of ``pistam.env.perturbations.LEVELS`` (noise, missed frames, one
    step of latency) and a step may repeat the previous action, so the roll-ins reach the states a learner with a
    real robot's sensors reaches; each search starts from the true state. Needs ``rollin_expert`` > 0.
    Paper: "none". Study: docs/studies/reality_gap_training.md."""
    rollin_world: str = "randomised"
    """The world of each roll-in episode and of every search along it: "nominal" (the simulator as it is),
    "randomised" (masses, actuators, friction, the partner and the start drawn at their realistic levels of
    ``pistam.env.perturbations.LEVELS``: domain randomisation, Tobin et al. 2017) or "partner" (the partner's
    factors alone: the ball's height, inattention, drift) or "ball_height" (the ball's height alone); a search keeps
    its roll-in's world throughout. Needs ``rollin_expert`` > 0. Paper: "nominal".
    Study: docs/studies/reality_gap_training.md."""
    rollin_world_share: float = 1.0
    """The share of the roll-ins that run in ``rollin_world`` (roll-in k does when ⌊(k + 1) s⌋ > ⌊k s⌋: every
    other one at 0.5), the rest in the nominal world. Paper: silent (no randomised worlds).
    Study: docs/studies/reality_gap_training.md."""
    rollin_world_scale: float = 1.0
    """The level of ``rollin_world``'s factors in the roll-ins, as a multiple of their realistic level (> 1: worlds
    drawn wider than the suite's realistic ones, at most 2, inside every harsh level). Paper: silent (no randomised
    worlds). Study: docs/studies/reality_gap_training.md."""
    augment_noise: int = 0
    """Copies of each of π's training pairs with the realistic Gaussian sensor noise of
    ``pistam.env.perturbations.LEVELS`` added to its features (``pistam.algorithm.augment``); θ is left as is.
    Paper: 0. Study: docs/studies/reality_gap_training.md."""
    augment_latency: int = 0
    """k > 0 also trains π on the pairs (s_h, a*_{h+k}) along each search's best path: the state k steps late
    and the action the true state needs (``pistam.algorithm.augment``). Paper: 0.
    Study: docs/studies/reality_gap_training.md."""
    latency_compensation: str = "odometry"
    """How a controller meets late observations in the reality-gap suite: "none" (it acts on what it sees) or
    "odometry" (it rolls a k-step-old observation forward with its last k commands, ``pistam.env.odometry``);
    the same as "none" without latency. Paper: "none". Study: docs/studies/latency-compensation.md."""
    sensor_filter: str = "all"
    """How a controller meets noisy sensors in the reality-gap suite: "none" (it acts on what it sees), "ball" (a
    Kalman filter over the ball's estimates whose process model is the robot's odometry and whose measurement
    variance is the sensors' noise level, ``pistam.env.estimator``) or "all" (over every noisy feature); the same
    as "none" without sensor noise. Paper: "none". Study: docs/studies/sensor-filter.md."""
    trials: int = 10
    """Evaluation trials of π_i after every iteration, from fixed seeds shared by both algorithms. Paper: 10."""
    trial_steps: int = 60
    """Steps per evaluation trial (a completed handover ends it early; the remaining steps count as reward 1).
    Paper: silent."""
    trial_seed: int = 10_000
    """Trial k starts from Δ with seed trial_seed + k, the same for π-STAM and the baseline. Paper: silent."""
    theta_encoding: str = "handover"
    """How θ sees the state: "raw" (one Gaussian mixture per action over the raw features) or "handover" (over
    ``pistam.models.encoding``'s continuous features, with a Bernoulli factor per bit, ``pistam.models.sta``).
    Paper: "raw". Study: docs/studies/policy-classifier.md."""
    k_max: int = 3
    """Largest number of Gaussian components per action (chosen by BIC) of θ. Paper: silent."""
    policy_k_max: int = 6
    """Largest number of Gaussian components per class (chosen by BIC) of the GMM policy. Paper: silent.
    Study: docs/studies/policy-classifier.md."""
    reg_covar: float = 1e-2
    """Covariance regularisation of θ's Gaussians (Eq. 3), in standardised feature units. Paper: silent."""
    theta_shrinkage: float = 2.0
    """κ, pseudo-samples of unit variance that pull each of θ's Gaussians towards the data's own spread,
    Σ ← (N Σ + κ I) / (N + κ) in standardised units (0: maximum likelihood, Eq. 3); θ_0 of a prior D0 stays
    Eq. 3's fit. Paper: 0.0. Study: docs/studies/theta-shrinkage.md."""
    policy_reg_covar: float = 1e-2
    """Covariance regularisation of the GMM policy's Gaussians, in standardised feature units. Paper: silent.
    Study: docs/studies/policy-classifier.md."""
    policy_estimators: int = 100
    """Trees of the scikit-learn policies: boosting iterations of "hist_gradient_boosting" (each grows one tree
    per class) or trees of "random_forest". Paper: silent. Study: docs/studies/policy-classifier.md."""
    policy_l2: float = 0.0
    """L2 regularisation of the "hist_gradient_boosting" policy's leaf values (its ``l2_regularization``). At 0 a
    leaf whose pairs all agree gets a value that grows without bound: on pairs that repeat (noisy copies,
    ``augment_noise``; mirror images) π's scores diverge and it forgets its own pairs. Paper: silent.
    Study: docs/studies/reality_gap_training.md."""
    max_steps: int = 100
    """The environment's episode step limit during roll-in and search. Paper: silent."""
    physics_timestep: float = 0.004
    """MuJoCo's step (s) in the handover world; an action lasts ``physics_timestep × physics_substeps``
    (``pistam.env.handover.PHYSICS``). Paper: silent. Study: docs/studies/physics.md."""
    physics_substeps: int = 25
    """MuJoCo steps per action (``HandoverEnv(n_substeps=...)``). Paper: silent. Study: docs/studies/physics.md."""
    present_reach: float = 0.10
    """How far (m) the human brings the ball towards a near robot while looking at it (``Presentation``; 0: a
    partner who holds the ball still). Paper: 0.0. Study: docs/studies/present-reach.md."""
    algorithms: tuple[str, ...] = ("pistam", "baseline")
    """Which algorithms the run executes: "pistam" (affordance-legal actions) and/or "baseline" (all legal).
    Paper: ("pistam", "baseline")."""
    record: bool = True
    """Write a Rerun recording per algorithm (``pistam.recording.observer``). Paper: silent."""
    extra: dict[str, Any] = field(default_factory=dict, compare=False, repr=False)
    """Free-form notes stored with the config (not used by the algorithm). Paper: silent."""

    def __post_init__(self) -> None:
        def need(ok: bool, name: str, rule: str) -> None:
            if not ok:
                raise ValueError(f"config field {name} must be {rule}, got {getattr(self, name)!r}")

        for name, rule in numeric_errors(self):
            need(False, name, rule)
        if self.rollin_lateral is not None and self.rollins_wide is not None:  # both ignored without wide starts
            ok = isinstance(self.rollins_wide, int) and not isinstance(self.rollins_wide, bool)
            need(
                ok and 0 <= self.rollins_wide <= self.rollins,
                "rollins_wide",
                f"None or an int in [0, rollins = {self.rollins}]",
            )
        if self.rollin_lateral is not None:
            wide = self.rollins if self.rollins_wide is None else self.rollins_wide
            need(self.rollins_near <= wide, "rollins_near", f"an int in [0, the wide roll-ins = {wide}]")
        if self.policy_data.startswith("delta") and self.rollin_lateral is not None:
            all_wide = self.rollins_wide is None or self.rollins_wide >= self.rollins
            need(not all_wide, "policy_data", '"searched" or "all" when every roll-in is wide (π would have no pairs)')
        if self.rollin_lateral is not None and self.wide_steps is not None:
            ok = isinstance(self.wide_steps, int) and not isinstance(self.wide_steps, bool)
            need(
                ok and 1 <= self.wide_steps <= self.rollin_steps,
                "wide_steps",
                f"None or an int in [1, rollin_steps = {self.rollin_steps}]",
            )
        need(self.reg_covar > 0.0, "reg_covar", "> 0")
        need(self.policy_reg_covar > 0.0, "policy_reg_covar", "> 0")
        need(self.rho > 0.0, "rho", "> 0")
        for name, rule in string_errors(self):
            need(False, name, rule)
        perturbed = self.rollin_noise != "none" or self.rollin_world != "nominal"
        need(
            not perturbed or self.rollin_expert > 0,
            "rollin_expert",
            "> 0 when the roll-ins are perturbed (rollin_noise, rollin_world): their searches run inside the roll-in",
        )
        need(self.augment_latency < self.horizon, "augment_latency", f"an int in [0, horizon − 1 = {self.horizon - 1}]")
        need(isinstance(self.record, bool), "record", "true or false")
        need(isinstance(self.policy_prior, bool), "policy_prior", "true or false")
        need(
            isinstance(self.algorithms, tuple)
            and len(self.algorithms) >= 1
            and all(isinstance(a, str) and a in ALGORITHMS for a in self.algorithms)
            and len(set(self.algorithms)) == len(self.algorithms),
            "algorithms",
            f"a non-empty tuple of distinct names from {ALGORITHMS}",
        )
        need(isinstance(self.extra, dict), "extra", "a dict (a JSON object)")

    @classmethod
    def quick(cls, **overrides: Any) -> Config:
        """The default configuration shrunk to ``QUICK``'s sizes (a few seconds per algorithm), then ``overrides``."""
        return cls.preset("default", quick=True, **overrides)

    @classmethod
    def default(cls) -> Config:
        """The default run: ``Config()``."""
        return cls()

    @classmethod
    def paper(cls) -> Config:
        """The paper-literal run: every field the paper gives a value for set to it (``pistam.presets.SETTINGS``);
        the fields it is silent on keep their defaults."""
        return cls(**{name: s.paper for name, s in SETTINGS.items() if s.paper is not SILENT})

    @classmethod
    def preset(cls, name: str, *, quick: bool = False, **overrides: Any) -> Config:
        """A named configuration (``PRESETS``: "default" or "paper"), shrunk to ``QUICK``'s sizes when ``quick``,
        then ``overrides`` (explicit settings win)."""
        if name not in PRESETS:
            raise ValueError(f"preset must be one of {PRESETS}, got {name!r}")
        base = cls.paper() if name == "paper" else cls.default()
        return base.replace(**{**(QUICK if quick else {}), **overrides})

    @property
    def world(self) -> tuple[int, float, float, int]:
        """The fields ``make_env`` builds the world from: (max_steps, present_reach, physics_timestep,
        physics_substeps). Configs equal in these make the same world (a cache key for envs)."""
        return (self.max_steps, self.present_reach, self.physics_timestep, self.physics_substeps)

    def make_env(self, **kwargs: Any):
        """The handover world this config describes (``world``: its step limit, the human's presentation, the
        physics of a step)."""
        from pistam.env import HandoverEnv, Presentation

        max_steps, reach, timestep, substeps = self.world
        settings = dict(
            max_steps=max_steps, presentation=Presentation(reach=reach), timestep=timestep, n_substeps=substeps
        )
        return HandoverEnv(**{**settings, **kwargs})

    def replace(self, **changes: Any) -> Config:
        return dataclasses.replace(self, **changes)

    def to_json(self) -> str:
        data = dataclasses.asdict(self)
        data["algorithms"] = list(self.algorithms)
        return json.dumps(data, indent=2, sort_keys=True)

    @classmethod
    def from_json(cls, text: str, *, source: str = "config JSON") -> Config:
        """A config from JSON text: an object of known fields (``source`` names it in errors)."""
        try:
            data = json.loads(text)
        except json.JSONDecodeError as error:
            raise ValueError(f"{source} is not valid JSON: {error}") from None
        if not isinstance(data, dict):
            raise ValueError(f"{source} must be a JSON object of config fields, got a {type(data).__name__}")
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = set(data) - known
        if unknown:
            raise ValueError(f"{source}: unknown config fields {sorted(unknown)}; known: {sorted(known)}")
        if "algorithms" in data:
            if not isinstance(data["algorithms"], list):
                raise ValueError(f"{source}: algorithms must be a list, got {data['algorithms']!r}")
            data["algorithms"] = tuple(data["algorithms"])
        try:
            return cls(**data)
        except ValueError as error:
            raise ValueError(f"{source}: {error}") from None

    @classmethod
    def load(cls, path: str | Path) -> Config:
        try:
            text = Path(path).read_text()
        except (OSError, UnicodeDecodeError) as error:
            raise ValueError(f"cannot read config file {path}: {error}") from None
        return cls.from_json(text, source=f"config file {path}")


class Deviation(NamedTuple):
    """One way the default run departs from the paper."""

    field: str
    paper: Any
    default: Any
    reason: str
    study: str
    """The study page that measures it (``docs/studies/<slug>.md``)."""


def deviations() -> list[Deviation]:
    """Every field where ``Config.paper()`` and ``Config()`` differ, in declaration order: the field, the paper's
    value, the default, why the default departs (a few words) and the study page that measures it."""
    paper, default = Config.paper(), Config()
    changed = [f.name for f in dataclasses.fields(Config) if getattr(paper, f.name) != getattr(default, f.name)]
    return [
        Deviation(
            name, getattr(paper, name), getattr(default, name), SETTINGS[name].why, study_page(SETTINGS[name].study)
        )
        for name in changed
    ]
