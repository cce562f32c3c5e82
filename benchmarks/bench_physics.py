"""Physics seconds per action: where MuJoCo's time goes in the handover world, and 2 ms × 50 against 4 ms × 25.

    python benchmarks/bench_physics.py [--actions 2000]

One action simulates 0.1 s. First the profile of one ``mj_step`` of the scene, from the same model with a
part of the pipeline switched off (``mjDSBL_CONTACT``: collision detection and contacts; ``mjDSBL_CONSTRAINT``:
every constraint, i.e. joint limits, the grip welds and contacts), then raw physics per action
(``mj_step × n_substeps`` from the same states) at the earlier (2 ms × 50) and the current physics
(4 ms × 25), side by side, and the scripted controller's trials under each (the world must behave alike).
The last line is the ratio of physics seconds per action, earlier / current.
"""

from __future__ import annotations

import argparse
import time

import mujoco
import numpy as np

from pistam.config import Config
from pistam.env import HandoverEnv
from pistam.env.scripted import scripted_action
from pistam.evaluate import evaluate

SETTINGS = {"earlier (2 ms × 50)": (0.002, 50), "current (4 ms × 25)": (0.004, 25)}


def _seconds_per_step(model: mujoco.MjModel, start: mujoco.MjData, steps: int, nstep: int = 1) -> float:
    data = mujoco.MjData(model)
    mujoco.mj_copyData(data, model, start)
    begin = time.perf_counter()
    for _ in range(steps):
        mujoco.mj_step(model, data, nstep=nstep)
    return (time.perf_counter() - begin) / steps


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--actions", type=int, default=2000)
    args = parser.parse_args()
    config = Config()
    seeds = [config.trial_seed + k for k in range(config.trials)]

    env = HandoverEnv()
    env.reset(seed=0)
    model, start = env.model, env.data
    whole = _seconds_per_step(model, start, 20 * args.actions)
    print(f"one mj_step of {model.opt.timestep * 1e3:g} ms: {whole * 1e6:.2f} µs")
    for name, flag in (
        ("contacts", mujoco.mjtDisableBit.mjDSBL_CONTACT),
        ("constraints", mujoco.mjtDisableBit.mjDSBL_CONSTRAINT),
    ):
        flags = model.opt.disableflags
        model.opt.disableflags = flags | int(flag)
        without = _seconds_per_step(model, start, 20 * args.actions)
        model.opt.disableflags = flags
        print(f"  {name}: {100 * (1 - without / whole):.0f} % of it ({without * 1e6:.2f} µs without)")
    env.close()

    per_action = {}
    for label, (timestep, substeps) in SETTINGS.items():
        env = config.replace(physics_timestep=timestep, physics_substeps=substeps).make_env()
        env.reset(seed=0)
        per_action[label] = _seconds_per_step(env.model, env.data, args.actions, nstep=substeps)
        trials = evaluate(env, scripted_action, seeds=seeds, steps=config.trial_steps)
        rewards = [t.mean_reward for t in trials]
        print(
            f"{label}: {per_action[label] * 1e3:.3f} ms of physics per action; scripted controller "
            f"{np.mean(rewards):.3f} reward, {sum(t.success for t in trials)}/{len(trials)} handovers, "
            f"steps {[t.steps_taken for t in trials]}"
        )
        env.close()
    earlier, current = per_action.values()
    print("physics seconds per action, earlier / current:")
    print(f"ratio: {earlier / current:.2f}")


if __name__ == "__main__":
    main()
