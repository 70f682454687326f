"""CPU cost of one vec step's learner updates, for update shapes of the same or smaller budget:

    .venv/bin/python -m benchmarks.bench_updates [--reps 150]

On seeded random cubes of a month's size, a HabDQN of the demo profile (64 envs) fills its replay
buffer with 20 000 decisions, then one vec step's updates are timed in CPU seconds of this thread
(one torch thread; robust to other load) for 2 x 256 (the demo's), 1 x 512 (the same samples per
decision) and 1 x 256, with the demo's network and with [64, 64], each with three updates of the
same mathematics: stable-baselines3's own as SB3 sets it up (`DQN.train`, SB3's replay buffer and
Adam), `train.update: torch` (SB3's `DQN.train` on hab's `FlatReplayBuffer` and fused Adam) and
`train.update: kernel` (the numba gradient step, hab.agents.update_kernel; the default).
"""

from __future__ import annotations

import argparse
import time

from stable_baselines3 import DQN
from stable_baselines3.common.buffers import ReplayBuffer

from hab.agents.learners import new_model
from hab.agents.update_kernel import learner_threads
from hab.core.config import load_config
from hab.sim import cubes
from hab.sim.vec_env import make_vec_env

SHAPES = ((2, 256), (1, 512), (1, 256))


def main(argv: list[str] | None = None) -> None:
    """Entry point of `python -m benchmarks.bench_updates`."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--reps", type=int, default=150)
    args = ap.parse_args(argv)
    cfg = load_config()
    r = cfg.region
    winds = cubes.random(n_times=62, lat=(r.lat_min, r.lat_max), lon=(r.lon_min, r.lon_max))
    print("| network | gradient steps x batch | update | CPU ms per vec step |\n|---|---|---|---|")
    sb3 = {"replay_buffer_class": ReplayBuffer, "policy_kwargs": {"optimizer_kwargs": {}}}
    with learner_threads(1):  # one torch thread, and one BLAS thread for the kernel's products
        for arch in (list(cfg.train.dqn["net_arch"]), [64, 64]):
            for update, extra in (("SB3", sb3), ("torch", {}), ("kernel", {})):
                dqn = {**cfg.train.dqn, "net_arch": arch, "learning_starts": 100, **extra}
                how = "torch" if update == "SB3" else update
                c = cfg.with_("train.dqn", dqn, "train.update", how)
                model = new_model(c, make_vec_env("2023-07", c.train.n_envs, config=c, seed=0, winds=winds), 0, None)
                model.learn(20_000)
                train = (lambda g, b, m=model: DQN.train(m, g, b)) if update == "SB3" else model.train
                for steps, batch in SHAPES:
                    train(steps, batch)
                    t = time.thread_time()
                    for _ in range(args.reps):
                        train(steps, batch)
                    ms = 1e3 * (time.thread_time() - t) / args.reps
                    print(f"| {arch} | {steps} x {batch} | {update} | {ms:.2f} |", flush=True)

if __name__ == "__main__":
    main()
