"""Learning happens: on the smallest config found to learn, π-STAM's π_N beats standing still and π_0.

The config is ``Config.quick`` with three iterations and one roll-in of ten steps (searches of horizon 2), scored on
ten trials of 30 steps, with the GMM π (policy "gmm", π and θ on the mirror images): the default gradient boosting
needs more pairs than this config gathers (it keeps a leaf only over 20 of them, so on a few dozen it predicts its
class prior everywhere and π_N stays π_0), and a random D0 (prior "random"): from the default's scripted
demonstrations π_0 is fitted on the scripted controller's actions, and the question is whether the loop learns from
nothing. The roll-ins run in the nominal world (``rollin_world = "nominal"``): with the default's randomised worlds
the one roll-in of each iteration meets one drawn world, and on seed 0 π_3 scored 0.242 against standing still's
0.347. Margins, in mean reward per step over the same trials:
π_N ≥ stand-still + 0.08 and π_N ≥ π_0 + 0.15, on two training seeds.
"""

import pytest

from pistam.algorithm.loop import run
from pistam.config import Config
from pistam.evaluation.ladder import ladder

SMALLEST = dict(iterations=3, rollin_steps=10, rollins=1, horizon=2, trials=10, trial_steps=30, policy="gmm",
                mirror="both", prior="random", rollin_world="nominal")  # fmt: skip
MARGIN_OVER_STANDING = 0.08
MARGIN_OVER_PI_0 = 0.15


@pytest.fixture(scope="module")
def standing_still():
    config = Config.quick(**SMALLEST, record=False)
    return float(ladder(config, references=("stand_still",), workers=1)["reward_mean"].iloc[0])


@pytest.mark.parametrize("seed", [0, 1])
def test_pi_n_beats_standing_still_and_pi_0(seed, standing_still):
    config = Config.quick(**SMALLEST, seed=seed, algorithms=("pistam",), record=False)
    result = run(config, "pistam", progress=False, workers=1)
    rewards = result.iterations.set_index("iteration")["reward_mean"]
    pi_0, pi_n = rewards.loc[0], rewards.loc[config.iterations]
    assert pi_n >= standing_still + MARGIN_OVER_STANDING, (pi_n, standing_still)
    assert pi_n >= pi_0 + MARGIN_OVER_PI_0, (pi_n, pi_0)
