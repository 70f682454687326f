"""One episode flown by a baseline policy and drawn as the paper's Figure 1 view (`hab simulate`).

It sits above the simulator because it picks a policy of `hab.agents.policies` by name; the
drawing itself is `hab.sim.render`'s.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from hab.agents import policies
from hab.core.config import Config
from hab.sim.render import draw_episode, figure_rgb, new_figure, save_frames
from hab.winds.lookup import ForecastWinds, SyntheticWinds


def make_policy(name: str, cfg: Config, rng: np.random.Generator) -> object:
    """A batched policy of `hab.agents.policies` by name: random, stay or greedy."""
    if name == "random":
        return policies.RandomPolicy(rng)
    if name == "stay":
        return policies.StayPolicy()
    if name == "greedy":
        return policies.GreedyPolicy(cfg.sim.altitude_min_m, cfg.sim.altitude_max_m, cfg.eval.greedy_tolerance_m)
    raise ValueError(f"unknown policy {name!r}: choose random, stay or greedy")


def simulate_to_file(
    winds: tuple[SyntheticWinds, ForecastWinds],
    cfg: Config,
    policy: str,
    seed: int,
    out: str | Path,
    frames: int = 40,
    title: str = "",
) -> dict[str, float]:
    """Fly one episode with `policy` and draw it to `out` (.png: the final view; .gif: `frames` views).

    Returns the episode's summary: twr25/50/75, total_reward, final_distance_km.
    """
    from hab.core.rng import generator
    from hab.sim.core import BatchSimulator

    suffix = Path(out).suffix.lower()
    if suffix not in (".png", ".gif"):
        raise ValueError(f"{out}: the output must end in .png or .gif")
    sim = BatchSimulator(*winds, cfg.sim, 1, generator(seed, "simulate"))
    pol = make_policy(policy, cfg, generator(seed, "simulate", "policy"))
    obs = sim.reset()
    pol.reset(sim)
    rows = [(sim.t[0], sim.lat[0], sim.lon[0], sim.alt[0])]
    fig = new_figure()
    snap_every = max(1, cfg.sim.steps // max(frames, 1))
    images: list[NDArray[np.uint8]] = []
    title = title or f"{policy} policy, seed {seed}"
    info: dict[str, NDArray] = {}
    for k in range(cfg.sim.steps):
        obs, _, done, info = sim.step(pol.act(obs, sim))
        rows.append((sim.t[0], sim.lat[0], sim.lon[0], sim.alt[0]))
        last = bool(done[0]) or k == cfg.sim.steps - 1
        if (suffix == ".gif" and (k + 1) % snap_every == 0) or last:
            draw_episode(fig, np.array(rows), (float(sim.target_lat[0]), float(sim.target_lon[0])),
                         sim.synthetic, sim.forecast, cfg.sim, title)
            images.append(figure_rgb(fig))
        if done[0]:
            break
    save_frames(images, out)
    return {k: float(info[k][0]) for k in ("twr25", "twr50", "twr75", "total_reward", "distance_km")}
