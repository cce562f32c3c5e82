"""Behaviour of pistam.evaluation.heatmaps: grids over base positions, φ, the snapshot-built reference robot, the two
normalisations, and the paper's three heat-map statements (Sec. V-B) as cell fractions over the 5 cm grid."""

from pathlib import Path

import numpy as np
import pytest

from pistam.config import Config
from pistam.env import ACTION_NAMES, FEATURE_INDEX, HandoverEnv
from pistam.evaluation import heatmaps
from pistam.evaluation.heatmaps import (
    FAR_DISTANCE,
    HEATMAP_CELL,
    HEATMAP_EXTENT,
    REACH_DISTANCE,
    REFERENCE_START,
    HeatMap,
    grid_centres,
    paper_statements,
)
from pistam.models.sta import Theta, log_affordances


def _hand_theta(means, sigma, *, names=("base_x", "base_y")):
    """Hand-made theta: one isotropic Gaussian per action (K=1), in original units."""
    means = np.asarray(means, dtype=float)
    a, d = means.shape
    return Theta(
        weights=np.ones((a, 1)),
        means=means[:, None, :],
        precisions_cholesky=np.tile(np.eye(d) / sigma, (a, 1, 1, 1)),
        n_components=np.ones(a, dtype=np.int64),
        n_samples=np.full(a, 10),
        shift=np.zeros(d),
        scale=np.ones(d),
        action_names=tuple(f"a{i}" for i in range(a)),
        feature_names=names,
    )


def _map(log_values, action=0):
    log_values = np.asarray(log_values, dtype=float)
    ny, nx = log_values.shape
    x, y = np.arange(nx) * 0.05, np.arange(ny) * 0.05
    return HeatMap(np.exp(log_values), log_values, x, y, 0.05, (0.0, 0.05 * nx, 0.0, 0.05 * ny), action)


def _maps(rule):
    """27 heat-maps with log f = 0 everywhere, and per cell the actions ``rule(x, y)`` raised by 5 nats."""
    x, y = grid_centres(HEATMAP_EXTENT, HEATMAP_CELL)
    log_f = np.zeros((27, len(y), len(x)))
    for i, yy in enumerate(y):
        for j, xx in enumerate(x):
            for name in rule(xx, yy):
                log_f[ACTION_NAMES.index(name), i, j] = 5.0
    return [HeatMap(np.exp(v), v, x, y, HEATMAP_CELL, HEATMAP_EXTENT, a) for a, v in enumerate(log_f)]


def paper_rule(x, y):
    """What the paper's figure shows: forward when far, head right on the left, head up when close."""
    names = ["H-L"]
    if -x >= FAR_DISTANCE - 0.05:
        names.append("B-F")
    if y >= 0.05:
        names.append("H-R")
    if np.hypot(x, y) <= REACH_DISTANCE + 0.1:
        names.append("H-U")
    return names


def test_a_map_with_the_paper_s_semantics_satisfies_every_statement():
    rows = {r["statement"]: r for r in paper_statements(_maps(paper_rule), ACTION_NAMES)}
    assert set(rows) == {"body_forward_far", "body_forward_near", "head_right_left", "head_up_close"}
    for r in rows.values():
        assert r["cells"] > 5 and r["holds"] == r["cells"] and r["fraction"] == 1.0, r


def test_forward_everywhere_breaks_the_near_statement_only():
    rows = {r["statement"]: r for r in paper_statements(_maps(lambda x, y: [*paper_rule(x, y), "B-F"]), ACTION_NAMES)}
    assert rows["body_forward_near"]["fraction"] == 0.0
    assert rows["body_forward_far"]["fraction"] == 1.0 and rows["head_up_close"]["fraction"] == 1.0


@pytest.mark.parametrize("margin", [np.log(2.0) - 0.01, np.log(2.0) + 0.01])
def test_afforded_means_within_a_factor_two_of_the_best_action(margin):
    """Eq. 2: λ = ½ max f, so an action 0.68 nats below the best is afforded and 0.70 nats below is not."""

    def rule(x, y):
        return ["H-L"]

    maps = _maps(rule)
    maps[ACTION_NAMES.index("H-U")].log_values[:] = 5.0 - margin
    rows = {r["statement"]: r for r in paper_statements(maps, ACTION_NAMES)}
    assert rows["head_up_close"]["fraction"] == (1.0 if margin < np.log(2.0) else 0.0)


# ----------------------------------------------------------------------------- the world's own answer


@pytest.fixture(scope="module")
def world_env():
    env = HandoverEnv()
    yield env
    env.close()


def test_the_world_pays_for_head_up_close_in_front_and_head_right_on_the_left(world_env):
    close = heatmaps.world_gains(world_env, extent=(-0.25, -0.15, -0.05, 0.05), cell=0.05)
    a = {n: ACTION_NAMES.index(n) for n in ("H-U", "H-D", "B-F", "B-N", "H-R", "H-L")}
    assert close.valid.all() and close.gains.shape == (27, 2, 2)
    assert (close.gains[a["B-N"]] == 0.0).all()
    assert close.afforded[a["H-U"]].all() and not close.afforded[a["B-F"]].any()
    assert (close.gains[a["H-U"]] == close.gains.max(axis=0)).all() and (close.gains[a["H-D"]] < 1e-3).all()
    left = heatmaps.world_gains(world_env, extent=(-0.55, -0.50, 0.15, 0.20), cell=0.05)
    assert left.afforded[a["H-R"]].all() and not left.afforded[a["H-L"]].any()
    assert left.gains[a["H-R"]].item() == left.gains.max()


def test_the_world_affords_what_gains_at_least_half_the_best_gain():
    gains = np.zeros((5, 1, 2))
    gains[:, 0, 0] = [0.0, 1.0, 0.5, 0.49, -0.1]  # null, best, exactly half, just under half, a loss
    gains[:, 0, 1] = [0.0, -0.2, -0.1, 0.0, -0.3]  # nothing pays: nothing is afforded, not even the null action
    world = heatmaps.WorldGains(gains, np.array([[True, True]]), np.array([0.0, 0.05]), np.array([0.0]))
    assert world.afforded[:, 0, 0].tolist() == [False, True, True, False, False]
    assert not world.afforded[:, 0, 1].any()
    invalid = heatmaps.WorldGains(gains, np.array([[False, True]]), world.x, world.y)
    assert not invalid.afforded[:, 0, 0].any()


def test_a_config_s_world_gains_are_computed_once_per_world_and_read_only(monkeypatch):
    calls = []
    real = heatmaps.world_gains

    def counted(env, **kwargs):
        calls.append(env.model.opt.timestep)
        return real(env, extent=(-0.25, -0.20, 0.0, 0.05), cell=0.05)

    monkeypatch.setattr(heatmaps, "world_gains", counted)
    monkeypatch.setattr(heatmaps, "_WORLD_GAINS", {})
    config = Config()
    first = heatmaps.config_world_gains(config)
    assert heatmaps.config_world_gains(config.replace(seed=5, policy="random_forest")) is first
    other = heatmaps.config_world_gains(config.replace(physics_timestep=0.002, physics_substeps=50))
    assert other is not first and calls == [0.004, 0.002]
    with pytest.raises(ValueError, match="read-only"):
        first.gains[0, 0, 0] = 1.0


def test_the_world_cannot_start_next_to_the_ball(world_env):
    world = heatmaps.world_gains(world_env, extent=(-0.10, 0.00, 0.0, 0.05), cell=0.05)
    assert world.valid.tolist() == [[True, False]]
    assert np.isnan(world.gains[:, 0, 1]).all() and not world.afforded[:, 0, 1].any()
    assert np.isfinite(world.gains[:, 0, 0]).all()


def _world(maps, pattern, valid):
    """WorldGains on the maps' grid: gain 1 where ``pattern(action, x, y)``, else 0 (−1 for B-F)."""
    x, y = maps[0].x, maps[0].y
    gains = np.zeros((27, len(y), len(x)))
    for i, yy in enumerate(y):
        for j, xx in enumerate(x):
            for k, name in enumerate(ACTION_NAMES):
                gains[k, i, j] = 1.0 if pattern(name, xx, yy) else 0.0
    ok = valid(*np.meshgrid(x, y))
    gains[:, ~ok] = np.nan
    return heatmaps.WorldGains(gains, ok, x, y)


def test_statements_count_the_cells_where_the_world_makes_them_true():
    maps = _maps(paper_rule)
    world = _world(maps, lambda name, x, y: name in paper_rule(x, y), lambda gx, gy: gy > 0.2)
    rows = {r["statement"]: r for r in paper_statements(maps, ACTION_NAMES, world)}
    regions = heatmaps.statement_regions(*np.meshgrid(maps[0].x, maps[0].y))
    for name, r in rows.items():
        wanted = dict((s, w) for s, _, w in heatmaps.STATEMENTS)[name]
        expected = int((regions[name] & (np.meshgrid(maps[0].x, maps[0].y)[1] > 0.2)).sum()) if wanted else None
        if wanted:
            assert r["world_cells"] == expected
        assert r["holds_where_world"] == r["world_cells"], r
    assert rows["head_right_left"]["world_cells"] == 12 * 4  # y in {0.225 … 0.375}, x ≤ −0.15: 12 columns
    # θ that affords nothing but H-L holds the "true" statements nowhere, even where the world makes them true
    rows = {r["statement"]: r for r in paper_statements(_maps(lambda x, y: ["H-L"]), ACTION_NAMES, world)}
    assert rows["head_right_left"]["holds_where_world"] == 0 and rows["head_right_left"]["world_cells"] == 48
    assert rows["body_forward_near"]["holds_where_world"] == rows["body_forward_near"]["world_cells"]
    shifted = heatmaps.WorldGains(world.gains, world.valid, world.x + 0.05, world.y)
    with pytest.raises(ValueError, match="same grid"):
        paper_statements(maps, ACTION_NAMES, shifted)


# ----------------------------------------------------------------------------- grids and φ


def test_phi_properties():
    rng = np.random.default_rng(0)
    maps = rng.random((3, 4, 5)) * np.array([1.0, 10.0, 0.1])[:, None, None]
    combined = heatmaps.phi(maps)
    assert combined.shape == (4, 5)
    assert combined.max() == pytest.approx(1.0)
    np.testing.assert_allclose(combined, (maps / maps.max(axis=(1, 2), keepdims=True)).max(axis=0))
    np.testing.assert_allclose(heatmaps.phi(maps[:1]), maps[0] / maps[0].max())
    np.testing.assert_array_equal(heatmaps.phi(np.zeros((2, 3))), np.zeros(3))
    with pytest.raises(ValueError, match="non-negative"):
        heatmaps.phi(-maps)


@pytest.mark.parametrize(
    "maps, match",
    [
        (np.ones(3), r"maps must have shape \(A, \.\.\.\) with A >= 1 and a map per action, got \(3,\)"),
        (np.ones((0, 3)), r"got \(0, 3\)"),
        (np.array([[1.0, np.nan]]), "^maps must be finite and non-negative"),
        (np.array([[1.0, np.inf]]), "maps must be finite and non-negative"),
    ],
)
def test_phi_rejects_bad_maps(maps, match):
    with pytest.raises(ValueError, match=match):
        heatmaps.phi(maps)


def test_phi_normalises_each_map_by_its_own_peak():
    maps = np.array([[[1.0, 2.0], [0.0, 4.0]], [[3.0, 0.0], [0.0, 0.0]], [[0.0, 0.0], [0.0, 0.0]]])
    np.testing.assert_array_equal(heatmaps.phi(maps), [[1.0, 0.5], [0.0, 1.0]])


def test_heat_map_grid_and_peak():
    names = ("base_x", "base_y", "head_yaw")
    peak = (-0.325, 0.125)
    theta = _hand_theta([[*peak, 0.0], [0.0, 0.0, 0.0]], 0.08, names=names)
    heat = heatmaps.affordance_grids(theta, lambda xy: np.column_stack([xy, np.zeros(len(xy))]))[0]
    assert heat.cell == 0.05 and heat.action == 0
    assert heat.values.shape == (16, 17)  # (0.8 / 0.05, 0.85 / 0.05)
    np.testing.assert_allclose(np.diff(heat.x), 0.05)
    np.testing.assert_allclose(np.diff(heat.y), 0.05)
    assert heat.x[0] == pytest.approx(-0.725) and heat.y[-1] == pytest.approx(0.375)
    iy, ix = np.unravel_index(np.argmax(heat.values), heat.values.shape)
    assert (heat.x[ix], heat.y[iy]) == pytest.approx(peak)
    np.testing.assert_allclose(heat.values, np.exp(heat.log_values))


def test_heat_map_rejects_fractional_extent():
    theta = _hand_theta([[0.0, 0.0]], 0.1)
    with pytest.raises(ValueError, match="whole number"):
        heatmaps.affordance_grids(theta, lambda xy: xy, extent=(-0.75, 0.12, -0.4, 0.4))


def test_grid_centres_are_exact_and_the_extent_is_checked():
    x, y = grid_centres((0.0, 1.0, -1.0, 0.5), 0.25)
    np.testing.assert_allclose(x, [0.125, 0.375, 0.625, 0.875], rtol=1e-15)
    np.testing.assert_allclose(y, [-0.875, -0.625, -0.375, -0.125, 0.125, 0.375], rtol=1e-15)
    x, _ = grid_centres((0.0, 0.3 + 5e-7 * 0.1, 0.0, 0.1), 0.1)  # within 1e-6 of a whole number
    assert len(x) == 3
    with pytest.raises(ValueError, match=r"cell must be > 0 metres, got 0.0"):
        grid_centres((0, 1, 0, 1), 0.0)
    with pytest.raises(ValueError, match=r"extent along x \[1.0, 0.0\] must be increasing"):
        grid_centres((1.0, 0.0, 0.0, 1.0), 0.5)
    with pytest.raises(ValueError, match=r"extent along y \[0.0, 0.0\] must be increasing"):
        grid_centres((0.0, 1.0, 0.0, 0.0), 0.5)
    with pytest.raises(ValueError, match=r"along y \[0.0, 1.2\] must be increasing and a whole number of 0.5 m cells"):
        grid_centres((0.0, 1.0, 0.0, 1.2), 0.5)


def test_affordance_grids_put_row_i_at_y_i_and_column_j_at_x_j():
    names = ("base_x", "base_y")
    theta = _hand_theta([[0.1, -0.2], [-0.3, 0.2]], 0.2, names=names)
    extent = (-0.5, 0.25, -0.25, 0.5)
    grids = heatmaps.affordance_grids(theta, lambda xy: xy.copy(), extent=extent, cell=0.25)
    assert [g.action for g in grids] == [0, 1]
    for g in grids:
        assert g.extent == extent and all(type(v) is float for v in g.extent) and g.cell == 0.25
        assert g.values.shape == (3, 3)
        for i, yy in enumerate(g.y):
            for j, xx in enumerate(g.x):
                assert g.log_values[i, j] == pytest.approx(log_affordances(theta, [xx, yy])[g.action], rel=1e-12)
        np.testing.assert_array_equal(g.values, np.exp(g.log_values))
    with pytest.raises(ValueError, match=r"make_states must return shape \(272, 2\), got \(272, 3\)"):
        heatmaps.affordance_grids(theta, lambda xy: np.zeros((len(xy), 3)))


# ----------------------------------------------------------------------------- the reference robot


@pytest.mark.parametrize("attention", [False, True])
def test_reference_states_are_a_robot_reset_to_the_centre_of_delta_and_leave_the_env_alone(attention):
    xy = np.array([[-0.525, 0.0], [-0.3, 0.1], [0.05, -0.35]])
    reset = HandoverEnv()
    reset.reset(seed=0, options={**REFERENCE_START, "attention": attention})
    expected, ball = reset.features_with_base_at(xy), reset.data.xpos[reset.model.body("ball").id].copy()
    env = HandoverEnv()
    env.reset(seed=3)
    env.step(ACTION_NAMES.index("RH-C"))
    before, features = env.get_state(), env.features()
    for given in (env, None):
        states = heatmaps.reference_robot_states(xy, attention=attention, env=given)
        assert states.tobytes() == expected.tobytes()
        np.testing.assert_array_equal(heatmaps.reference_ball(given), ball)
    assert states[0, FEATURE_INDEX["attention"]] == float(attention)
    assert not states[:, FEATURE_INDEX["rhand_closed"]].any()  # the reference's open hand, not the env's
    after = env.get_state()
    assert np.array_equal(after.physics, before.physics) and after.rng_state == before.rng_state
    np.testing.assert_array_equal(env.features(), features)


def test_reference_snapshot_is_captured_once_and_handed_out_as_copies():
    one, two = heatmaps.reference_snapshot(), heatmaps.reference_snapshot(True)
    assert one is not two and one.physics is not two.physics
    np.testing.assert_array_equal(one.physics, two.physics)
    one.physics[:] = 0.0  # a caller's copy: the next one is whole
    assert heatmaps.reference_snapshot().physics.any()
    assert heatmaps.reference_snapshot(False).attention is False and two.attention is True


def test_affordance_heatmaps_evaluate_theta_at_the_reference_states():
    theta = _hand_theta(np.zeros((2, 36)) + np.arange(36) * 0.01, 0.5, names=tuple(HandoverEnv().feature_names))
    maps = heatmaps.affordance_heatmaps(theta, attention=False)
    x, y = grid_centres(HEATMAP_EXTENT, HEATMAP_CELL)
    gx, gy = np.meshgrid(x, y)
    states = heatmaps.reference_robot_states(np.column_stack([gx.ravel(), gy.ravel()]), attention=False)
    expected = log_affordances(theta, states).T.reshape(2, len(y), len(x))
    for a, m in enumerate(maps):
        np.testing.assert_array_equal(m.log_values, expected[a])


# ----------------------------------------------------------------------------- normalisations


def test_log_window_clips_to_the_nats_below_the_map_maximum():
    window = heatmaps.log_window(_map([[-3.0, -np.inf], [-10.0, -4.5]]), 5.0)
    assert (window.top, window.floor, window.nats, window.finite) == (-3.0, -8.0, 5.0, True)
    np.testing.assert_array_equal(window.values, [[-3.0, -8.0], [-8.0, -4.5]])
    np.testing.assert_array_equal(window.normalised, [[1.0, 0.0], [0.0, 0.7]])
    np.testing.assert_array_equal(window.relative, [[0.0, -5.0], [-5.0, -1.5]])
    with pytest.raises(ValueError, match=r"the window must be > 0 nats, got 0"):
        heatmaps.log_window(_map([[0.0]]), 0)


def test_log_window_of_an_inactive_action_sits_at_the_floor_and_shows_nothing():
    window = heatmaps.log_window(_map(np.full((2, 3), -np.inf)), 20.0)
    assert (window.top, window.floor, window.finite) == (0.0, -20.0, False)
    np.testing.assert_array_equal(window.values, np.full((2, 3), -20.0))
    np.testing.assert_array_equal(window.normalised, np.zeros((2, 3)))
    assert np.isnan(window.relative).all()


def test_relative_log_maps_and_afforded_cells_are_eq_2_cell_by_cell():
    maps = [_map([[0.0, -1.0, -np.inf]], 0), _map([[-0.5, -1.0 - np.log(2.0) + 1e-9, -np.inf]], 1)]
    relative = heatmaps.relative_log_maps(maps)
    np.testing.assert_array_equal(relative[0], [[0.0, 0.0, -np.inf]])
    np.testing.assert_allclose(relative[1][0, :2], [-0.5, -np.log(2.0) + 1e-9])
    assert relative[1][0, 2] == -np.inf
    np.testing.assert_array_equal(heatmaps.relative_log_maps(maps, 0.25)[1], [[-0.25, -0.25, -0.25]])
    afforded = heatmaps.afforded_cells(maps)  # a cell where every action is -inf affords none (as legal_actions)
    np.testing.assert_array_equal(afforded, [[[True, True, False]], [[True, True, False]]])
    maps[1].log_values[0, 1] = -1.0 - np.log(2.0) - 1e-9
    assert not heatmaps.afforded_cells(maps)[1, 0, 1]
    maps[1].log_values[0, 1] = -1.0 - np.log(2.0)  # f_a = λ exactly: Eq. 2 is strict ("higher than λ")
    assert not heatmaps.afforded_cells(maps)[1, 0, 1]


DEFAULT_THETA_3 = Path(__file__).parents[1] / "data" / "reference" / "theta_3.npz"
"""θ_3 of π-STAM in the default run (``make reproduce``, seed 0), copied from
``data/runs/reproduce/pistam/iteration_03/theta.npz``; copy it again when a default changes."""


def test_the_default_runs_theta_3_holds_the_papers_statements_over_the_5_cm_grid():
    from pistam.evaluation.heatmaps import affordance_heatmaps, config_world_gains

    theta = Theta.load(DEFAULT_THETA_3)
    world = config_world_gains(Config())
    rows = {r["statement"]: r for r in paper_statements(affordance_heatmaps(theta), ACTION_NAMES, world)}
    assert set(rows) == {"body_forward_far", "body_forward_near", "head_right_left", "head_up_close"}
    regions = heatmaps.statement_regions(*np.meshgrid(world.x, world.y))
    assert {name: rows[name]["cells"] for name in rows} == {name: int(mask.sum()) for name, mask in regions.items()}
    # body-forward below λ within reach wherever the world makes that true, and above it at ≥ 30 cm at most of
    # those cells (θ_3 of the default, D0 the demonstrations, at 18 of 18; with a random D0 and κ = 2 at 16; with
    # κ = 10 at 18, the GMM's and gradient boosting's)
    assert rows["body_forward_near"]["holds_where_world"] == rows["body_forward_near"]["world_cells"] == 18
    assert rows["body_forward_far"]["world_cells"] == 18 and rows["body_forward_far"]["holds_where_world"] >= 16
    # and beyond them at most of the far cells (the default: 36 of 36; in the nominal world 33; a random D0 with
    # κ = 2: 24; κ = 10: 30 with gradient boosting, 34 with the GMM)
    assert rows["body_forward_far"]["holds"] >= 0.65 * rows["body_forward_far"]["cells"]
    assert rows["body_forward_near"]["holds"] == rows["body_forward_near"]["cells"]
    # head-right on the left and head-up close: at most (not all) of the cells where the world makes them true (the
    # default: 45 of 50 and 8 of 8; in the nominal world 45 of 50 and 7 of 8; π without D0's pairs, policy_prior
    # False: 38 of 50 and 6 of 8, at the bound; a random D0 with κ = 2: 45 of 50 and 8 of 8)
    assert rows["head_right_left"]["holds_where_world"] >= 0.75 * rows["head_right_left"]["world_cells"]
    assert rows["head_up_close"]["holds_where_world"] >= 0.75 * rows["head_up_close"]["world_cells"]
