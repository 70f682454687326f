"""CPU cost of one vec step's learner updates, for update shapes of the same or smaller budget:

    .venv/bin/python -m benchmarks.bench_updates [--reps 150]

On seeded random cubes of a month's size, a HabDQN of the demo profile (64 envs) fills its replay
buffer with 20 000 decisions, then `DQN.train(gradient_steps, batch_size)` is timed in CPU seconds
of this thread (one torch thread; robust to other load) for 2 x 256 (the demo's), 1 x 512 (the
same samples per decision) and 1 x 256, with the demo's network and with [64, 64].
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import torch

from hab.agents.learners import new_model
from hab.core.config import load_config
from hab.sim import cubes
from hab.sim.vec_env import make_vec_env

SHAPES = ((2, 256), (1, 512), (1, 256))


def main(argv: list[str] | None = None) -> None:
    """Entry point of `python -m benchmarks.bench_updates`."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--reps", type=int, default=150)
    args = ap.parse_args(argv)
    torch.set_num_threads(1)
    cfg = load_config()
    r = cfg.region
    winds = cubes.random(n_times=62, lat=(r.lat_min, r.lat_max), lon=(r.lon_min, r.lon_max))
    print("| network | gradient steps x batch | CPU ms per vec step |\n|---|---|---|")
    for arch in (list(cfg.train.dqn["net_arch"]), [64, 64]):
        dqn = {**cfg.train.dqn, "net_arch": arch, "learning_starts": 100}
        c = dataclasses.replace(cfg, train=dataclasses.replace(cfg.train, dqn=dqn))
        model = new_model(c, make_vec_env("2023-07", c.train.n_envs, config=c, seed=0, winds=winds), 0, None)
        model.learn(20_000)
        for steps, batch in SHAPES:
            model.train(gradient_steps=steps, batch_size=batch)
            t = time.thread_time()
            for _ in range(args.reps):
                model.train(gradient_steps=steps, batch_size=batch)
            print(f"| {arch} | {steps} x {batch} | {1e3 * (time.thread_time() - t) / args.reps:.2f} |", flush=True)


if __name__ == "__main__":
    main()
