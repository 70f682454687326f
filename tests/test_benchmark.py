"""`hab bench`'s simulator table: the kernel and the VecEnv users train on, side by side."""

from __future__ import annotations

import dataclasses

from hab.sim import cubes
from hab.sim.benchmark import bench_sim, format_table


def test_sim_table_has_the_vec_env_beside_the_kernel(cfg) -> None:  # noqa: ANN001
    small = dataclasses.replace(cfg, sim=dataclasses.replace(cfg.sim, steps=20))
    df = bench_sim(cubes.shear(n_times=12), small, sizes=(1, 8), repeats=1, min_s=0.01, threads=1)
    whats = list(df["what"])
    assert whats == ["scalar reference (scipy RGI per step)", "BatchSimulator.step + obs", "BatchSimulator.step + obs",
                     "HabVecEnv step_async + step_wait", "gymnasium.make env.step"]
    vec = df[df["what"].str.startswith("HabVecEnv")].iloc[0]
    assert vec["n"] == 8 and vec["impl"] == "numba 1 thread" and vec["per_s"] > 0
    assert "HabVecEnv" in format_table(df)
