"""Training throughput (env steps/s) and where the time goes, for the demo and the paper's update ratio.

    .venv/bin/python benchmarks/bench_train.py --month 2023-07 [--results results] [--config FILE]
                     [--profiles demo,paper] [--steps 200000] [--threads 1] [--device cpu]
                     [--update kernel,torch]

Needs the month's cubes (results/winds/{synthetic,forecast}/MONTH.zarr). For each profile:

- end to end: `DQN.learn` on the month's HabVecEnv after the replay buffer holds
  `learning_starts` transitions, env steps per second of wall time and per CPU second of the
  process (all its threads: the one to compare on a machine shared with other work);
- per vec step (one `env.step` of all n_envs balloons), the components, timed alone:
  simulator (`env.step` with random actions), policy inference (`model.predict` on the obs
  batch), replay buffer (`replay_buffer.add`), gradient steps (`model.train`, scaled by the
  profile's gradient_steps / train_freq); "SB3 loop" is the rest of the end-to-end time.

Profiles: `demo` is the config as it is; `paper` is config/paper.yaml's simulator and learner: a
decision every 60 s step with the paper's observation, 100 envs, net_arch [512, 512, 256], batch 512,
one gradient step per vec step, and the hours its env steps/s project for the paper's 150 M steps
per month and seed.
Timings on a shared machine are noisy: compare ratios from one run.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

import numpy as np

from hab.agents.learners import dqn_kwargs, new_model
from hab.agents.train import load_month, month_env_factory
from hab.agents.update_kernel import learner_threads
from hab.core.config import DEFAULT_CONFIG, Config, load_config

PAPER_YAML = Path(__file__).resolve().parents[1] / "config" / "paper.yaml"
PAPER_STEPS = 150_000_000  # the paper's training steps per month (decisions of one 60 s step)


def profile_config(cfg: Config, name: str) -> Config:
    """The config of a benchmark profile (see the module docstring)."""
    if name == "demo":
        return cfg
    if name == "paper":
        # config/paper.yaml's simulator and learner (decision interval, observation, envs, network,
        # batch, update ratio, torch threads) over `cfg`; the pool stays `cfg`'s, since the offline
        # cubes hold few windows above the paper profile's training threshold
        paper = load_config(DEFAULT_CONFIG, PAPER_YAML)
        return cfg.with_("sim", paper.sim, "train", paper.train, "train.score_threshold", cfg.train.score_threshold,
                         "train.pool_candidates", cfg.train.pool_candidates, "train.device", cfg.train.device)
    raise ValueError(f"unknown profile {name!r} (demo, paper)")


def _per_call(fn: Any, repeat: int) -> float:
    fn()
    t = time.perf_counter()
    for _ in range(repeat):
        fn()
    return (time.perf_counter() - t) / repeat


def bench_profile(cfg: Config, month: str, data: Any, steps: int, device: str) -> dict[str, Any]:
    """End-to-end and component timings of one profile (seconds per vec step, env steps/s)."""
    from hab.agents.pool import build_pool

    cfg = cfg.with_("train.device", device)
    tc = cfg.train
    winds = (data.synthetic, data.forecast)
    pool = build_pool(cfg, month, winds, data.forecast_ds, n=min(tc.pool_candidates, 2048))
    env = month_env_factory(cfg, month, winds, pool.above(tc.score_threshold))(0)
    model = new_model(cfg, env, seed=0, tb_dir=None)
    n = env.num_envs
    kw = dqn_kwargs(cfg)
    warm = max(int(kw.get("learning_starts", 100)), kw.get("batch_size", 32)) + 20 * n
    model.learn(warm)  # fill the buffer past learning_starts, compile kernels
    t, cpu = time.perf_counter(), time.process_time()
    model.learn(steps, reset_num_timesteps=False)
    wall, cpu = time.perf_counter() - t, time.process_time() - cpu
    done_steps = model.num_timesteps - warm
    vec_steps = done_steps / n
    e2e = wall / vec_steps

    obs = env.reset()
    rng = np.random.default_rng(0)
    acts = rng.integers(0, 3, n)
    sim = _per_call(lambda: env.step(acts), 200)
    infer = _per_call(lambda: model.predict(obs, deterministic=True), 200)
    buf = model.replay_buffer
    rew, dones = np.zeros(n, np.float32), np.zeros(n, bool)
    infos = [{} for _ in range(n)]
    add = _per_call(lambda: buf.add(obs, obs, acts.reshape(n, 1), rew, dones, infos), 200)
    gs = int(kw.get("gradient_steps", 1))
    freq = int(kw.get("train_freq", 1))
    grad_one = _per_call(lambda: model.train(gradient_steps=10, batch_size=model.batch_size), 5) / 10
    grad = grad_one * gs / freq
    parts = {"simulator": sim, "policy inference": infer, "replay buffer": add, "gradient steps": grad}
    parts["SB3 loop and callbacks"] = max(e2e - sum(parts.values()), 0.0)
    env.close()
    return {
        "n_envs": n,
        "net_arch": kw["policy_kwargs"].get("net_arch"),
        "batch_size": model.batch_size,
        "train_freq": freq,
        "gradient_steps": gs,
        "env_steps_per_s": done_steps / wall,
        "env_steps_per_cpu_s": done_steps / cpu,
        "ms_per_vec_step": {k: 1e3 * v for k, v in parts.items()},
        "ms_per_gradient_step": 1e3 * grad_one,
        "wall_s": wall,
        "env_steps": int(done_steps),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--month", default="2023-07")
    ap.add_argument("--results", default="results")
    ap.add_argument("--config", action="append", default=None)
    ap.add_argument("--profiles", default="demo,paper")
    ap.add_argument("--steps", type=int, default=200_000, help="env steps timed end to end per profile")
    ap.add_argument("--threads", type=int, default=1,
                    help="torch threads, and as many BLAS threads for the update kernel (as in training)")
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--update", default=None, help="the gradient step for every profile: kernel,torch "
                    "(both, in turn, in one run) or one of them (default: each profile's train.update)")
    ap.add_argument("--json", metavar="FILE", help="also write the results as JSON")
    args = ap.parse_args()
    with learner_threads(args.threads):  # as a training's (hab.agents.train.train)
        cfg = load_config(DEFAULT_CONFIG, *(args.config or []))
        data = load_month(args.month, args.results)
        out = {}
        updates = args.update.split(",") if args.update else [None]
        for name in args.profiles.split(","):
            for update in updates:
                pcfg = profile_config(cfg, name)
                if update is not None:
                    pcfg = pcfg.with_("train.update", update)
                key = name if update is None else f"{name}:{update}"
                r = bench_profile(pcfg, args.month, data, args.steps, args.device)
                out[key] = r
                _print(key, r, pcfg.train.update, args)
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(out, fh, indent=1)


def _print(name: str, r: dict[str, Any], update: str, args: argparse.Namespace) -> None:
    """One profile's figures, as the benchmark prints them."""
    total = sum(r["ms_per_vec_step"].values())
    print(f"\n{name}: {r['n_envs']} envs, net {r['net_arch']}, batch {r['batch_size']}, "
          f"{r['gradient_steps']} gradient step(s) per {r['train_freq']} vec step(s), torch threads {args.threads}, "
          f"device {args.device}, gradient step: {update}")
    print(f"  end to end: {r['env_steps_per_s']:,.0f} env steps/s ({r['env_steps']:,} steps in {r['wall_s']:.1f} s); "
          f"{PAPER_STEPS / r['env_steps_per_s'] / 3600:,.1f} h for the paper's 150 M steps")
    print(f"  per CPU second of the process: {r['env_steps_per_cpu_s']:,.0f} env steps (robust to other load)")
    print(f"  one gradient step: {r['ms_per_gradient_step']:.2f} ms")
    for k, v in r["ms_per_vec_step"].items():
        print(f"  {k:24s} {v:8.3f} ms per vec step  {100 * v / total:5.1f} %")


if __name__ == "__main__":
    main()
