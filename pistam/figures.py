"""The result figures of the paper (Sec. V-B), drawn from the tables and runs of ``pistam.experiment.reproduce``.

One function per figure, each returning ``(fig, axes)`` with ``axes`` a dict name → ``Axes`` so that tests
can read the panels without pixels:

- ``figure_rewards``      Fig. rewards (a), simulation: normalised average reward per iteration;
- ``figure_expanded``     Fig. visited states: states expanded by UCT, by reason (a) and in total (b);
- ``figure_time``         Fig. time consumptions: seconds per iteration;
- ``figure_heatmaps``     Fig. heat-maps: spatial affordance of B-F, H-R, H-U over base positions;
- ``figure_social_rule``  Fig. social rule: affordance of all 27 actions without and with eye contact.

Figures are ``matplotlib.figure.Figure`` objects built without ``pyplot``, so nothing here touches the global
backend or figure registry: the module works headless and in notebooks alike. ``write_figures`` saves all
five as PNG under ``out_dir/figures/``, each atomically.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle

from pistam.artifacts import atomic_path
from pistam.config import Config
from pistam.datasets import config_dataset
from pistam.env import ACTION_LABELS, ACTION_NAMES, HandoverEnv, action_index
from pistam.env.handover import START_DISTANCE, START_LATERAL
from pistam.heatmaps import REFERENCE_START, affordance_heatmaps, paper_statements, reference_robot_states
from pistam.loop import fit_models
from pistam.sta import HeatMap, Theta, log_affordances

ALGORITHM_LABELS = {"pistam": "π-STAM", "baseline": "Baseline"}
"""Legend names of the algorithms, the same in every figure."""
ALGORITHM_COLOURS = {"pistam": "#1f77b4", "baseline": "#ff7f0e"}
"""One colour per algorithm, the same in every figure."""
REASON_COLOURS = {"affordance": "#1f4e79", "random": "#9ecae1"}
"""π-STAM's expanded states by reason (Eq. 2): legal by affordance (dark) or made legal at random by ε (light)."""
MAX_COLOUR = "#2ca02c"
"""The maximum-affordance bar of the social-rule figure (green, as in the paper)."""
OTHER_COLOUR = "#9aa5b1"
"""Every other bar of the social-rule figure."""
HEATMAP_ACTIONS = ("B-F", "H-R", "H-U")
"""The paper's heat-map actions: body forward, head right, head up."""
HEATMAP_DYNAMIC_RANGE = 500.0
"""Nats below each heat-map's maximum that are coloured; cells further below are drawn at the floor (blue).

θ's log-densities fall by thousands of nats within 30 cm of its data (narrow Gaussians in 36 features); at
50 nats only the 2–6 cells nearest the data are coloured, at 500 the shape of the afforded region shows."""
RELATIVE_DYNAMIC_RANGE = 50.0
"""Nats below the most afforded action of a cell that the relative heat-maps colour."""
HEATMAP_CMAP = "jet"
"""Red high, blue low, as in the paper's heat-maps."""
SOCIAL_RULE_FLOOR = 1000.0
"""Nats below the maximum at which the social-rule bars are cut (inactive actions, -inf, sit there too)."""
SOCIAL_RULE_BASE_XY = (-REFERENCE_START["distance"], 0.0)
"""Base position (m, relative to the ball) of the social-rule reference robot: the centre of Δ.

The eye-contact D0 holds Δ starts plus short random walks (base x ≈ −0.69 … −0.37 m at the default config), so
this is where θ0 encodes the rule; nearer the ball (e.g. x = −0.20, reach distance) θ0 only extrapolates.
"""
FIGURES = ("rewards", "expanded", "time", "heatmaps", "heatmaps_relative", "social_rule")
"""The figure names ``write_figures`` writes, one ``<name>.png`` each."""


def _algorithms(present: Iterable[str]) -> list[str]:
    """The algorithms in ``present``, π-STAM first, then the baseline, then any other in sorted order."""
    present = set(present)
    known = [a for a in ALGORITHM_LABELS if a in present]
    return known + sorted(present - set(known))


def _label(algorithm: str) -> str:
    return ALGORITHM_LABELS.get(algorithm, algorithm)


def _colour(algorithm: str) -> str | None:
    return ALGORITHM_COLOURS.get(algorithm)


def _need_columns(frame: pd.DataFrame, columns: Sequence[str], what: str) -> None:
    missing = [c for c in columns if c not in frame.columns]
    if missing:
        raise ValueError(f"{what} lacks columns {missing}; pass the {what} table of pistam.experiment.reproduce")


def _paper_name(action: str) -> str:
    """``"B-F"`` → ``"Body forward (B-F)"``."""
    i = action_index(action)
    return f"{ACTION_LABELS[i].replace('_', ' ').capitalize()} ({ACTION_NAMES[i]})"


# ----------------------------------------------------------------------------- Fig. rewards


def reward_statistics(trials: pd.DataFrame) -> pd.DataFrame:
    """Mean and std (over trials, ``ddof=0``) of ``mean_reward`` per (algorithm, iteration), sorted by iteration."""
    _need_columns(trials, ("algorithm", "iteration", "mean_reward"), "trials")
    grouped = trials.groupby(["algorithm", "iteration"])["mean_reward"]
    return pd.DataFrame({"mean": grouped.mean(), "std": grouped.std(ddof=0)}).sort_index()


REFERENCE_STYLES = {
    "scripted": ("scripted controller", "tab:green", "--"),
    "uct": ("UCT as the controller (all legal)", "tab:purple", "-."),
    "uct_theta": ("UCT as the controller (θ_N legal)", "tab:pink", "-."),
    "stand_still": ("stand still (B-N)", "tab:gray", ":"),
    "random": ("random actions", "black", ":"),
}
"""How ``figure_rewards`` draws each reference of the ladder: label, colour, line style."""


def figure_rewards(trials: pd.DataFrame, ladder: pd.DataFrame | None = None) -> tuple[Figure, dict[str, Axes]]:
    """Normalised average reward ± std over the evaluation trials per iteration (paper Fig. rewards, (a)).

    ``trials`` is the trials table (one row per algorithm, iteration, trial). A trial's ``mean_reward`` is
    its mean per-step R(s) ∈ [0, 1], so the average over trials is already normalised. One line per
    algorithm through iterations 0…N (iteration 0: π0 trained on D0) with a ±1 std band (population std
    over trials). Axes: ``{"rewards": ax}``; the line of each algorithm is labelled ``ALGORITHM_LABELS``.

    ``ladder`` (``pistam.ladder``), when given, adds each reference controller as a labelled horizontal line
    (``REFERENCE_STYLES``) with its handovers, so the policies are seen against doing nothing and solving it.
    """
    stats = reward_statistics(trials)
    fig = Figure(figsize=(8.5, 4.0), layout="constrained")
    ax = fig.add_subplot()
    iterations: set[int] = set()
    for algorithm in _algorithms(stats.index.get_level_values("algorithm")):
        s = stats.loc[algorithm]
        x = s.index.to_numpy()
        iterations.update(int(i) for i in x)
        colour = _colour(algorithm)
        ax.fill_between(
            x, s["mean"] - s["std"], s["mean"] + s["std"], color=colour, alpha=0.2, linewidth=0, label="_nolegend_"
        )
        ax.plot(x, s["mean"].to_numpy(), marker="o", color=colour, label=_label(algorithm))
    n_trials = trials.groupby(["algorithm", "iteration"]).size()
    if ladder is not None:
        for _, ref in ladder[ladder["controller"].isin(list(REFERENCE_STYLES))].iterrows():
            label, colour, style = REFERENCE_STYLES[ref["controller"]]
            ax.axhline(
                ref["reward_mean"],
                color=colour,
                linestyle=style,
                linewidth=1.2,
                label=f"{label}: {ref['reward_mean']:.2f}, {ref['handovers']}/{ref['trials']} handovers",
            )
    ax.set_xticks(sorted(iterations))
    ax.set_ylim(0.0, 1.0)
    ax.set_xlabel("Iteration (0: π₀ trained on D₀)")
    ax.set_ylabel("Normalised average reward")
    ax.set_title(f"Normalised average reward, {int(n_trials.max())} trials (simulation), ± std", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small")
    return fig, {"rewards": ax}


# ----------------------------------------------------------------------------- Fig. visited states


def expanded_statistics(searches: pd.DataFrame, *, per: str = "search") -> pd.DataFrame:
    """States expanded by UCT per (algorithm, iteration): mean over the searches or total per iteration.

    ``per="search"`` (the paper's "mean number of states expanded by UCT"): the mean over the T searches
    of the iteration; ``per="iteration"``: their sum. Columns ``expanded_affordance``, ``expanded_random``,
    ``expanded_all``, ``expanded`` (= the three together).
    """
    columns = ["expanded_affordance", "expanded_random", "expanded_all", "expanded"]
    _need_columns(searches, ["algorithm", "iteration", *columns], "searches")
    if per not in ("search", "iteration"):
        raise ValueError(f"per must be 'search' or 'iteration', got {per!r}")
    grouped = searches.groupby(["algorithm", "iteration"])[columns]
    return (grouped.mean() if per == "search" else grouped.sum()).sort_index()


def figure_expanded(searches: pd.DataFrame, *, per: str = "search") -> tuple[Figure, dict[str, Axes]]:
    """States expanded by UCT in π-STAM and the baseline (paper Fig. visited states, (a) and (b)).

    ``searches`` is the searches table (one row per UCT search). Top, ``"by_reason"`` (Fig. 4a): π-STAM's
    expanded states per iteration, stacked by why their action was legal (Eq. 2): by affordance, or at
    random with probability ε. Bottom, ``"total"`` (Fig. 4b): all expanded states, π-STAM beside the
    baseline (whose every action is legal, so its count is constant). Values per ``expanded_statistics``:
    by default the mean per UCT search, as in the paper. Bars are labelled ``"by affordance"``,
    ``"random (ε)"`` and ``ALGORITHM_LABELS``.
    """
    stats = expanded_statistics(searches, per=per)
    unit = "Mean states expanded\nper UCT search" if per == "search" else "States expanded\nper iteration (T searches)"
    fig = Figure(figsize=(6.0, 6.0), layout="constrained")
    top, bottom = fig.subplots(2, 1, sharex=True)
    algorithms = _algorithms(stats.index.get_level_values("algorithm"))
    iterations = sorted({int(i) for i in stats.index.get_level_values("iteration")})

    if "pistam" in algorithms:
        s = stats.loc["pistam"]
        x = s.index.to_numpy()
        affordance, random = s["expanded_affordance"].to_numpy(), s["expanded_random"].to_numpy()
        top.bar(x, affordance, width=0.6, color=REASON_COLOURS["affordance"], label="by affordance (Eq. 2)")
        top.bar(x, random, width=0.6, bottom=affordance, color=REASON_COLOURS["random"], label="random (ε)")
        top.set_ylim(0.0, 1.3 * max(float(np.max(affordance + random)), 1.0))
        top.legend(loc="upper center", ncols=2)
    else:
        top.text(0.5, 0.5, "no π-STAM run", ha="center", va="center", transform=top.transAxes)
    top.set_ylabel(unit)
    top.set_title("(a) π-STAM: states expanded by affordance and at random")

    width = 0.8 / max(len(algorithms), 1)
    for k, algorithm in enumerate(algorithms):
        s = stats.loc[algorithm]
        x = s.index.to_numpy() + (k - (len(algorithms) - 1) / 2) * width
        bars = bottom.bar(x, s["expanded"].to_numpy(), width=width, color=_colour(algorithm), label=_label(algorithm))
        bottom.bar_label(bars, fmt="%.0f", fontsize=8)
    bottom.set_ylabel(unit)
    bottom.set_xlabel("Iteration")
    bottom.set_xticks(iterations)
    bottom.set_title("(b) Total expanded states")
    bottom.set_ylim(0.0, 1.3 * max(float(stats["expanded"].max()), 1.0))
    bottom.legend(loc="upper center", ncols=len(algorithms))
    for ax in (top, bottom):
        ax.grid(axis="y", alpha=0.3)
    return fig, {"by_reason": top, "total": bottom}


# ----------------------------------------------------------------------------- Fig. time consumptions


def figure_time(iterations: pd.DataFrame, *, include_initial: bool = False) -> tuple[Figure, dict[str, Axes]]:
    """Seconds per iteration of π-STAM and the baseline (paper Fig. time consumptions).

    ``iterations`` is the iterations table. Bar height: ``iteration_seconds`` = roll-in + UCT searches +
    fitting π_i and θ_i (Eq. 3); evaluation is not counted. A hatched inset in each bar shows the part
    spent fitting (``fit_seconds``), so that the share the search saves is visible. Iteration 0 (only the
    fit on D0, the same for both) is left out unless ``include_initial``. The bars of each algorithm are
    labelled ``ALGORITHM_LABELS``; the first algorithm's insets carry the legend entry for fitting.
    """
    _need_columns(iterations, ("algorithm", "iteration", "iteration_seconds", "fit_seconds"), "iterations")
    frame = iterations if include_initial else iterations[iterations["iteration"] > 0]
    fig = Figure(figsize=(6.0, 3.6), layout="constrained")
    ax = fig.add_subplot()
    algorithms = _algorithms(frame["algorithm"])
    width = 0.8 / max(len(algorithms), 1)
    for k, algorithm in enumerate(algorithms):
        rows = frame[frame["algorithm"] == algorithm].sort_values("iteration")
        x = rows["iteration"].to_numpy() + (k - (len(algorithms) - 1) / 2) * width
        bars = ax.bar(
            x, rows["iteration_seconds"].to_numpy(), width=width, color=_colour(algorithm), label=_label(algorithm)
        )
        ax.bar_label(bars, fmt="%.1f s", fontsize=8)
        ax.bar(
            x,
            rows["fit_seconds"].to_numpy(),
            width=width,
            fill=False,
            hatch="//",
            edgecolor="0.25",
            linewidth=0,
            label=r"of which fitting $\pi_i$, $\theta_i$" if k == 0 else "_nolegend_",
        )
    ax.set_xticks(sorted(int(i) for i in frame["iteration"].unique()))
    ax.set_xlabel("Iteration")
    ax.set_ylabel("Time per iteration (s)")
    ax.set_title("Time per iteration: roll-in + UCT search + fit")
    ax.set_ylim(0.0, 1.35 * max(float(frame["iteration_seconds"].max()), 1e-3))
    ax.grid(axis="y", alpha=0.3)
    ax.legend(loc="upper center", ncols=len(algorithms) + 1, fontsize=9)
    return fig, {"time": ax}


# ----------------------------------------------------------------------------- Fig. heat-maps


def clipped_log_map(heatmap: HeatMap, dynamic_range: float = HEATMAP_DYNAMIC_RANGE) -> np.ndarray:
    """``(ny, nx)`` log f − max log f over the map, clipped to ``[−dynamic_range, 0]`` (NaN if all −inf)."""
    if not dynamic_range > 0:
        raise ValueError(f"dynamic_range must be > 0 nats, got {dynamic_range}")
    lv = heatmap.log_values
    top = np.max(lv)
    if not np.isfinite(top):
        return np.full(lv.shape, np.nan)
    return np.clip(lv - top, -dynamic_range, 0.0)


def relative_log_map(maps: Sequence[HeatMap], action: int, dynamic_range: float = RELATIVE_DYNAMIC_RANGE) -> np.ndarray:
    """``(ny, nx)`` log f_a − max_b log f_b per cell (0 where a is the most afforded action), clipped below.

    This is the quantity Eq. 2 thresholds: a cell is legal by affordance for ``a`` where it is > −log 2.
    """
    stack = np.stack([m.log_values for m in maps])
    best = np.max(stack, axis=0)
    with np.errstate(invalid="ignore"):
        rel = np.where(np.isfinite(best), stack[action] - best, -np.inf)
    return np.clip(rel, -dynamic_range, 0.0)


def figure_heatmaps(
    theta: Theta,
    actions: Sequence[str] = HEATMAP_ACTIONS,
    *,
    dynamic_range: float | None = None,
    attention: bool = True,
    env: HandoverEnv | None = None,
    relative: bool = False,
    statements: Sequence[Mapping] | None = None,
) -> tuple[Figure, dict[str, Axes]]:
    """Spatial affordance of ``actions`` over robot base positions (paper Fig. heat-maps: B-F, H-R, H-U).

    ``statements`` (``pistam.heatmaps.paper_statements``), when given, are printed under the maps: the
    fraction of cells where each of the paper's three statements holds.

    Maps from ``affordance_heatmaps(theta)``: 5 cm cells, base position relative to the ball (at (0, 0),
    marked ●), the rest of the state that of the reference robot (centre of Δ, facing the ball, ``attention``).
    Raw log-densities span thousands of nats over a map, so each map shows its log-affordance relative to
    its own maximum, ``log f_a − max log f_a``, clipped to ``[−dynamic_range, 0]`` (default 500 nats): red is
    the map's most afforded cells, blue everything ``dynamic_range`` nats or more below. The dashed box is
    Δ, the start distribution (45–60 cm in front of the ball, ±5 cm lateral). Axes: action name → Axes,
    each holding one image of the map's ``(ny, nx)`` grid.
    """
    if dynamic_range is None:
        dynamic_range = RELATIVE_DYNAMIC_RANGE if relative else HEATMAP_DYNAMIC_RANGE
    maps = affordance_heatmaps(theta, attention=attention, env=env)
    fig = Figure(figsize=(4.0 * len(actions) + 1.0, 4.0), layout="constrained")
    panels = np.atleast_1d(fig.subplots(1, len(actions), sharey=True))
    axes, image = {}, None
    for ax, action in zip(panels, actions, strict=True):
        heatmap = maps[action_index(action)]
        shown = (
            relative_log_map(maps, heatmap.action, dynamic_range)
            if relative
            else clipped_log_map(heatmap, dynamic_range)
        )
        image = ax.imshow(
            shown,
            origin="lower",
            extent=heatmap.extent,
            cmap=HEATMAP_CMAP,
            vmin=-dynamic_range,
            vmax=0.0,
            interpolation="nearest",
            aspect="equal",
        )
        near, far = START_DISTANCE
        ax.add_patch(
            Rectangle(
                (-far, -START_LATERAL),
                far - near,
                2 * START_LATERAL,
                fill=False,
                edgecolor="white",
                linestyle="--",
                linewidth=1.5,
                label="Δ (start)",
            )
        )
        ax.plot(0.0, 0.0, marker="o", markersize=9, color="white", markeredgecolor="black", linestyle="none")
        ax.annotate("ball", (0.0, 0.0), xytext=(0.0, 0.04), ha="center", color="white", fontsize=8)
        peak = np.max(heatmap.log_values)
        ax.set_title(f"{_paper_name(action)}\nmax log f = {peak:.0f} nats", fontsize=10)
        ax.set_xlabel("Base x relative to the ball (m)")
        axes[action] = ax
    panels[0].set_ylabel("Base y relative to the ball (m)")
    colourbar = fig.colorbar(image, ax=list(panels), shrink=0.85)
    if relative:
        colourbar.set_label(f"log f_a − max_b log f_b per cell (nats), clipped at −{dynamic_range:g}")
        colourbar.ax.axhline(-np.log(2.0), color="white", linewidth=2)
    else:
        colourbar.set_label(f"log f − max log f (nats), clipped at −{dynamic_range:g}")
    attention_word = "eye contact" if attention else "no eye contact"
    what = "relative to the most afforded action in each cell (white line: Eq. 2's ½)" if relative else "density"
    fig.suptitle(f"Spatial affordances over base positions, 5 cm cells: {what} ({attention_word}; dashed: Δ)")
    if statements:
        text = "   ".join(f"{r['statement'].replace('_', ' ')}: {r['holds']}/{r['cells']} cells" for r in statements)
        fig.supxlabel(f"Paper Sec. V-B statements (Eq. 2's λ): {text}", fontsize=8)
    return fig, axes


# ----------------------------------------------------------------------------- Fig. social rule


def eye_contact_theta(config: Config) -> Theta:
    """θ0 with the eye-contact social rule as prior (paper Sec. V-B, Fig. social rule).

    D0 from ``initial_dataset(prior="eye_contact")`` at ``config``'s D0 size, walk and seed (arm, hand and
    body actions only ever labelled while the human looks at the robot), fitted by ``fit_models`` (Eq. 3).
    """
    config = config.replace(prior="eye_contact")
    return fit_models(config_dataset(config), config, 0)[1]


def social_rule_log_affordances(
    theta: Theta, *, base_xy: Sequence[float] = SOCIAL_RULE_BASE_XY, env: HandoverEnv | None = None
) -> dict[bool, np.ndarray]:
    """``{attention: (A,) log f_a(s)}`` at the reference robot with its base at ``base_xy``, attention off/on."""
    xy = np.asarray(base_xy, dtype=np.float64).reshape(1, 2)
    return {att: log_affordances(theta, reference_robot_states(xy, attention=att, env=env))[0] for att in (False, True)}


def figure_social_rule(
    theta_eye_contact: Theta,
    *,
    base_xy: Sequence[float] = SOCIAL_RULE_BASE_XY,
    floor: float = SOCIAL_RULE_FLOOR,
    env: HandoverEnv | None = None,
) -> tuple[Figure, dict[str, Axes]]:
    """Affordance of all 27 actions without and with eye contact (paper Fig. social rule, (a) and (b)).

    ``theta_eye_contact`` is typically ``eye_contact_theta(config)``. The state is the heat-map reference
    robot with its base at ``base_xy`` (default: the centre of Δ, where the prior's D0 lies) and the
    attention bit off (``"no_eye_contact"``) or on (``"eye_contact"``). Each bar is ``log f_a(s) − max_a
    log f_a(s)`` in nats (0 for the best action), drawn up from ``−floor`` on a symmetric-log axis; actions
    further below, or inactive (f = 0), sit at the floor. The maximum is green, as in the paper, and named in
    the panel title; the dotted line is Eq. 2's threshold λ = ½ max f (bars above it are legal by affordance).
    """
    if not floor > 1.0:
        raise ValueError(f"floor must be > 1 nat, got {floor}")
    values = social_rule_log_affordances(theta_eye_contact, base_xy=base_xy, env=env)
    fig = Figure(figsize=(10.0, 6.0), layout="constrained")
    panels = fig.subplots(2, 1, sharex=True)
    axes = {}
    x = np.arange(len(theta_eye_contact.action_names))
    for ax, attention, key, letter in zip(panels, (False, True), ("no_eye_contact", "eye_contact"), "ab", strict=True):
        log_f = values[attention]
        if not np.isfinite(np.max(log_f)):
            raise ValueError("every action is inactive in theta (f = 0 everywhere); fit it on a non-empty D0")
        best = int(np.argmax(log_f))
        relative = np.maximum(log_f - log_f[best], -floor)
        colours = [MAX_COLOUR if a == best else OTHER_COLOUR for a in x]
        ax.bar(x, relative + floor, bottom=-floor, width=0.75, color=colours, label="log f_a − max log f")
        ax.axhline(-np.log(2.0), color="0.2", linestyle=":", linewidth=1.0, label="Eq. 2 threshold (½ max f)")
        ax.set_yscale("symlog", linthresh=1.0)
        ax.set_ylim(-floor, 1.0)
        ax.set_ylabel("log f_a − max log f (nats)")
        words = "Eye contact" if attention else "No eye contact"
        ax.set_title(f"({letter}) {words}: max affordance {theta_eye_contact.action_names[best]}")
        ax.grid(axis="y", alpha=0.3)
        axes[key] = ax
    fig.legend(*panels[0].get_legend_handles_labels(), loc="outside lower center", ncols=2, fontsize=8)
    panels[1].set_xticks(x, theta_eye_contact.action_names, rotation=90)
    panels[1].set_xlabel("Action")
    fig.suptitle(f"Eye-contact prior θ₀, robot base at ({base_xy[0]:.2f}, {base_xy[1]:.2f}) m from the ball")
    return fig, axes


# ----------------------------------------------------------------------------- writing


def save_figure(fig: Figure, path: str | Path, *, dpi: int = 150) -> Path:
    """Write ``fig`` as PNG to ``path`` atomically (temporary sibling, then ``os.replace``)."""
    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=dpi)
    return path


def write_figures(
    out_dir: str | Path,
    *,
    tables: Mapping[str, pd.DataFrame],
    runs: Mapping[str, object],
    config: Config,
    ladder: pd.DataFrame | None = None,
    statements: Sequence[Mapping] | None = None,
    dpi: int = 150,
) -> dict[str, Path]:
    """The five paper figures as ``out_dir/figures/<name>.png`` (names ``FIGURES``); returns name → path.

    The heat-maps come twice: the density f_a itself and relative to the most afforded action per cell.

    ``tables``: the trials, searches and iterations tables; ``runs``: algorithm → ``RunResult`` (the
    heat-maps use the θ after the last iteration of ``runs["pistam"]``, else of the first run given);
    ``config``: the run's configuration (the eye-contact θ0 of the social-rule figure is fitted from it).
    ``ladder`` adds the references to the rewards figure; ``statements`` (``paper_statements`` of that θ,
    computed here when not given) go under the relative heat-maps.
    """
    if not runs:
        raise ValueError("runs is empty; write_figures needs at least one RunResult for the heat-maps")
    folder = Path(out_dir) / "figures"
    theta = runs["pistam"].theta if "pistam" in runs else next(iter(runs.values())).theta
    env = config.make_env()
    try:
        figures = {
            "rewards": figure_rewards(tables["trials"], ladder),
            "expanded": figure_expanded(tables["searches"]),
            "time": figure_time(tables["iterations"]),
            "heatmaps": figure_heatmaps(theta, env=env),
            "heatmaps_relative": figure_heatmaps(
                theta,
                env=env,
                relative=True,
                statements=statements or paper_statements(affordance_heatmaps(theta, env=env), ACTION_NAMES),
            ),
            "social_rule": figure_social_rule(eye_contact_theta(config), env=env),
        }
    finally:
        env.close()
    return {name: save_figure(fig, folder / f"{name}.png", dpi=dpi) for name, (fig, _) in figures.items()}
