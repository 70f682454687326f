"""A hash of everything the learner and the evaluation see from the simulator, to show that a speed
change changed no result:

    PYTHONPATH=src .venv/bin/python benchmarks/stream_hash.py    # in any checkout, old ones included

For each observation (paper, history) and decision interval (10, and 7 with episodes of 95 steps so
that they end inside a decision): 8 balloons stepped one step at a time with observations, the
observed wind column and a branch (get_state / set_state), the SB3 VecEnv (observations, rewards,
dones, terminal observations) and the Gymnasium env, over 300 seeded random decisions on seeded
random cubes. Equal hashes: the same floats, bit for bit.
"""

from __future__ import annotations

import hashlib

import numpy as np

try:
    from hab.core.config import load_config
except ImportError:  # the checkouts before the one-package-per-layer layout
    from hab.config import load_config  # type: ignore[no-redef]
from hab.sim import cubes
from hab.sim.core import BatchSimulator
from hab.sim.vec_env import make_vec_env


def stream_hash(observation: str, interval: int, steps: int) -> str:
    """The hash (16 hex digits) of one mode's stream (see the module docstring)."""
    import gymnasium

    import hab.sim  # noqa: F401  (registers the env)

    base = load_config()
    r = base.region
    winds = cubes.random(n_times=62, lat=(r.lat_min, r.lat_max), lon=(r.lon_min, r.lon_max))
    cfg = base.with_("sim.observation", observation, "sim.control_interval_steps", interval, "sim.steps", steps)
    h = hashlib.sha256()
    sim = BatchSimulator(*winds, cfg.sim, 8, np.random.default_rng(1))
    h.update(sim.reset().tobytes())
    acts = np.random.default_rng(2).integers(0, 3, (300, 8))
    for a in acts:
        o, rw, d, _ = sim.step(a)
        h.update(o.tobytes())
        h.update(rw.tobytes())
        h.update(sim.column()[0].tobytes())
        if d.any():
            h.update(sim.reset(d).tobytes())
    state = sim.get_state()
    first = sim.step(acts[0])[0]
    sim.set_state(state)
    if not (sim.step(acts[0])[0] == first).all():
        raise AssertionError("a branch from get_state did not repeat the step")
    h.update(first.tobytes())
    env = make_vec_env("2023-07", 8, config=cfg, seed=3, winds=winds)
    h.update(env.reset().tobytes())
    for a in acts:
        env.step_async(a)
        o, rw, d, infos = env.step_wait()
        h.update(o.tobytes())
        h.update(rw.tobytes())
        h.update(d.tobytes())
        for i in np.flatnonzero(d):
            h.update(infos[i]["terminal_observation"].tobytes())
    genv = gymnasium.make("hab/StationKeeping-v0", month="2023-07", config=cfg, winds=winds)
    o, _ = genv.reset(seed=4)
    h.update(o.tobytes())
    for a in acts[:, 0]:
        o, rw, terminated, truncated, _ = genv.step(int(a))
        h.update(o.tobytes())
        h.update(np.float64(rw).tobytes())
        if terminated or truncated:
            o, _ = genv.reset()
            h.update(o.tobytes())
    return h.hexdigest()[:16]


if __name__ == "__main__":
    for obs in ("history", "paper"):
        for interval, steps in ((10, 1200), (7, 95)):
            print(f"{obs:8s} interval {interval:2d} steps {steps:5d}: {stream_hash(obs, interval, steps)}", flush=True)
