"""``pistam`` command line: ``pistam demo``, ``pistam reproduce``."""

from __future__ import annotations

import argparse
import sys


def _demo(args: argparse.Namespace) -> int:
    import gymnasium as gym

    import pistam  # noqa: F401  (registers the environment)
    from pistam.env.scripted import scripted_action

    env = gym.make("pistam/Handover-v0").unwrapped
    obs, _ = env.reset(seed=args.seed)
    rewards = []
    while True:
        obs, reward, terminated, truncated, info = env.step(scripted_action(obs))
        rewards.append(reward)
        if terminated or truncated:
            break
    steps, total = len(rewards), sum(rewards)
    print(
        f"scripted handover, seed {args.seed}: {steps} steps, success={info['success']}, "
        f"mean reward {total / steps:.3f}"
    )
    return 0 if info["success"] else 1


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="pistam", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    demo = sub.add_parser("demo", help="run one scripted handover episode and print its outcome")
    demo.add_argument("--seed", type=int, default=0)
    demo.set_defaults(func=_demo)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    return int(args.func(args))


if __name__ == "__main__":
    sys.exit(main())
