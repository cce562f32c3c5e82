"""One iteration's searches in one process against a pool of workers, side by side: the same results, and
the wall-clock ratio (run it on a quiet machine).

    python benchmarks/bench_parallel.py [--searches 60] [--workers 2]

The last line is ``ratio: X`` (seconds with one worker / seconds with ``--workers``).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from pistam.config import Config
from pistam.datasets import config_dataset
from pistam.loop import SearchTask, fit_models, search_all


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--searches", type=int, default=60)
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    config = Config(record=False)
    policy, theta = fit_models(config_dataset(config), config, 0)
    env = config.make_env()
    env.reset(seed=1)
    starts = []
    for t, action in enumerate(np.random.default_rng(0).integers(27, size=args.searches), start=1):
        env.step(int(action))
        starts.append((t, env.get_state()))
    for algorithm in ("pistam", "baseline"):
        task = SearchTask(config, algorithm, theta, policy, 1, False)
        search_all(task, starts[:2], args.workers)  # start the pool and the workers' envs
        timings, results = {}, {}
        for workers in (1, args.workers):
            started = time.perf_counter()
            results[workers] = search_all(task, starts, workers)
            timings[workers] = time.perf_counter() - started
        same = all(
            np.array_equal(a.actions, b.actions) and np.array_equal(a.values, b.values)
            for a, b in zip(results[1], results[args.workers], strict=True)
        )
        print(
            f"{algorithm}: {args.searches} searches, 1 worker {timings[1]:.1f} s, {args.workers} workers "
            f"{timings[args.workers]:.1f} s, identical results: {same}"
        )
    print(f"ratio: {timings[1] / timings[args.workers]:.2f}")


if __name__ == "__main__":
    main()
