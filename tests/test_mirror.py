"""The world's left–right symmetry (``pistam.env.mirror``) and ``Config.mirror``, which fits θ and π on D and
its mirror image."""

import numpy as np
import pandas as pd
import pytest

from pistam.config import Config
from pistam.env import ACTION_NAMES, FEATURE_NAMES, HandoverEnv, action_index
from pistam.env.features import OUT_OF_VIEW
from pistam.env.mirror import MIRROR_ACTION, mirror_actions, mirror_states
from pistam.env.scripted import scripted_action
from pistam.models.encoding import encode


def test_the_action_map_swaps_sides_and_keeps_the_symmetric_actions():
    pairs = {
        "H-L": "H-R", "B-L": "B-R", "B-RL": "B-RR", "LA-L": "RA-R", "LA-R": "RA-L", "LA-F": "RA-F",
        "LA-U": "RA-U", "LH-C": "RH-C", "LH-O": "RH-O",
    }  # fmt: skip
    for left, right in pairs.items():
        assert ACTION_NAMES[MIRROR_ACTION[action_index(left)]] == right
        assert ACTION_NAMES[MIRROR_ACTION[action_index(right)]] == left
    for same in ("H-U", "H-D", "B-F", "B-B", "B-N"):
        assert MIRROR_ACTION[action_index(same)] == action_index(same)
    np.testing.assert_array_equal(MIRROR_ACTION[MIRROR_ACTION], np.arange(len(ACTION_NAMES)))
    assert sorted(MIRROR_ACTION) == list(range(len(ACTION_NAMES)))


def test_the_state_map_is_an_involution_that_swaps_the_hands_and_flips_the_lateral_signs():
    x = np.random.default_rng(0).normal(size=(6, len(FEATURE_NAMES)))
    m = mirror_states(x)
    np.testing.assert_array_equal(mirror_states(m), x)
    f = {name: k for k, name in enumerate(FEATURE_NAMES)}
    np.testing.assert_array_equal(m[:, f["lhand_x"]], x[:, f["rhand_x"]])
    np.testing.assert_array_equal(m[:, f["rhand_y"]], -x[:, f["lhand_y"]])
    np.testing.assert_array_equal(m[:, f["lhand_closed"]], x[:, f["rhand_closed"]])
    np.testing.assert_array_equal(m[:, f["ball_bearing"]], -x[:, f["ball_bearing"]])
    for kept in ("ball_x", "ball_dist", "head_pitch", "top_v", "attention", "base_x"):
        np.testing.assert_array_equal(m[:, f[kept]], x[:, f[kept]])
    np.testing.assert_array_equal(mirror_states(x[0]), m[0])
    corner = x[0].copy()
    corner[[f["bottom_u"], f["bottom_v"]]] = OUT_OF_VIEW  # out of view at the upper-right corner: upper-left
    assert mirror_states(corner)[f["bottom_u"]] == -OUT_OF_VIEW
    with pytest.raises(ValueError, match="states must have shape"):
        mirror_states(x[:, :5])
    with pytest.raises(ValueError, match="actions must lie in"):
        mirror_actions([27])


def _same_but_the_sentinel(mirrored: np.ndarray, other: np.ndarray) -> None:
    """``mirrored`` = ``other`` to 1e-9, except a camera's u where it reads the ambiguous (±2, 2) of a ball
    behind the camera or out of view at the upper corner; the encoded states (what θ and the GMM see) agree
    everywhere."""
    differs = ~np.isclose(mirrored, other, rtol=0.0, atol=1e-9)
    for camera in ("top", "bottom"):
        u, v = FEATURE_NAMES.index(f"{camera}_u"), FEATURE_NAMES.index(f"{camera}_v")
        if other[v] == OUT_OF_VIEW and abs(other[u]) == OUT_OF_VIEW:
            differs[u] = False
    assert not differs.any(), [FEATURE_NAMES[k] for k in np.flatnonzero(differs)]
    np.testing.assert_allclose(encode(mirrored[None]), encode(other[None]), rtol=0.0, atol=1e-9)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_world_is_mirror_symmetric_step_for_step(seed):
    """From the mirrored start, the mirrored actions give exactly the mirrored states, rewards and endings
    (with the partner's drift off: its noise is symmetric, not mirrored draw by draw)."""
    rng = np.random.default_rng(seed)
    start = dict(distance=float(rng.uniform(0.15, 0.5)), lateral=float(rng.uniform(0.02, 0.1)),
                 heading=float(rng.uniform(0.05, 0.2)), attention=True)  # fmt: skip
    mirrored = {**start, "lateral": -start["lateral"], "heading": -start["heading"]}
    here, there = HandoverEnv(drift_scale=0.0), HandoverEnv(drift_scale=0.0)
    a, _ = here.reset(seed=seed, options=start)
    b, _ = there.reset(seed=seed, options=mirrored)
    _same_but_the_sentinel(mirror_states(a), b)
    moved = 0.0
    for action in rng.integers(len(ACTION_NAMES), size=40).tolist():
        a, ra, da, ta, _ = here.step(action)
        b, rb, db, tb, _ = there.step(int(MIRROR_ACTION[action]))
        _same_but_the_sentinel(mirror_states(a), b)
        assert (ra, da, ta) == pytest.approx((rb, db, tb), abs=1e-9) and da == db
        moved = max(moved, abs(a[FEATURE_NAMES.index("base_y")]))
        if da or ta:
            break
    assert moved > 0.0  # the walk left the symmetry plane, so the comparison is not of two identical states


def test_a_scripted_handover_on_one_side_is_mirrored_by_one_with_the_other_hand():
    here, there = HandoverEnv(drift_scale=0.0), HandoverEnv(drift_scale=0.0)
    start = dict(distance=0.5, lateral=0.05, heading=0.1, attention=True)
    a, _ = here.reset(seed=4, options=start)
    there.reset(seed=4, options={**start, "lateral": -0.05, "heading": -0.1})
    closes = set()
    for _ in range(60):
        action = scripted_action(a)
        a, _, done, _, info = here.step(action)
        b, _, done_b, _, _ = there.step(int(MIRROR_ACTION[action]))
        closes.add(ACTION_NAMES[action])
        _same_but_the_sentinel(mirror_states(a), b)
        if done:
            break
    assert done and done_b and info["success"]
    assert {"LH-C", "RH-C"} & closes  # it ended with a grasp, by one hand here and the other there


def _pairs(n_right_close: int) -> pd.DataFrame:
    rng = np.random.default_rng(5)
    x = rng.normal(size=(120, len(FEATURE_NAMES)))
    y = rng.integers(0, 4, size=120)  # head moves only …
    y[:n_right_close] = action_index("RH-C")  # … and a few right-hand closes, no left-hand one
    frame = pd.DataFrame(x, columns=FEATURE_NAMES).assign(action=y, source="uct")
    return frame


def test_config_mirror_fits_the_chosen_models_on_d_and_its_mirror_image():
    from pistam.algorithm.loop import fit_models

    frame = _pairs(12)
    plain_policy, plain_theta = fit_models(frame, Config(mirror="none"), 1)
    assert plain_theta.n_samples[action_index("LH-C")] == 0
    assert action_index("LH-C") not in plain_policy.classes_
    for mirror in ("theta", "policy", "both"):
        policy, theta = fit_models(frame, Config(mirror=mirror), 1)
        if mirror in ("theta", "both"):
            assert theta.n_samples[action_index("LH-C")] == theta.n_samples[action_index("RH-C")] == 12
            assert theta.n_samples[action_index("H-L")] == theta.n_samples[action_index("H-R")]
            assert theta.n_samples.sum() == 2 * len(frame)
        else:
            np.testing.assert_array_equal(theta.means, plain_theta.means)
        if mirror in ("policy", "both"):
            assert action_index("LH-C") in policy.classes_
            # a mirrored right-hand close state is predicted as a left-hand close
            close = frame.loc[frame["action"] == action_index("RH-C"), FEATURE_NAMES].to_numpy()
            assert (policy.predict(mirror_states(close)) == action_index("LH-C")).mean() > 0.5
        else:
            assert action_index("LH-C") not in policy.classes_
    with pytest.raises(ValueError, match="config field mirror must be one of"):
        Config(mirror="left")


def test_the_cli_mirror_flag_sets_config_mirror(capsys):
    from pistam.cli import build_parser
    from pistam.commands import config_from_args as _config

    parser = build_parser()
    assert _config(parser.parse_args(["reproduce", "--mirror", "policy"])).mirror == "policy"
    assert _config(parser.parse_args(["train", "--quick", "--mirror", "theta"])).mirror == "theta"
    assert _config(parser.parse_args(["reproduce"])).mirror == Config().mirror == "theta"
    assert _config(parser.parse_args(["reproduce", "--rollins-near", "0"])).rollins_near == 0
    assert _config(parser.parse_args(["reproduce"])).rollins_near == Config().rollins_near == 4
    with pytest.raises(SystemExit):
        parser.parse_args(["reproduce", "--mirror", "left"])
    assert "invalid choice: 'left'" in capsys.readouterr().err
