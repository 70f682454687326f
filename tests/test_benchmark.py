"""`hab bench`'s simulator table: the kernel and the VecEnv users train on, side by side."""

from __future__ import annotations

import numpy as np

from hab.sim import cubes
from hab.sim.benchmark import bench_sim, format_table


def test_sim_table_has_the_vec_env_beside_the_kernel(cfg) -> None:  # noqa: ANN001
    small = cfg.with_("sim.steps", 20, "sim.control_interval_steps", 5)
    df = bench_sim(cubes.shear(n_times=12), small, sizes=(1, 8), repeats=1, min_s=0.01, threads=1)
    per_obs = ["BatchSimulator.step + obs", "BatchSimulator.step + obs", "HabVecEnv step_async + step_wait",
               "gymnasium.make env.step"]
    assert list(df["what"]) == ["scalar reference (scipy RGI per step)", *per_obs, *per_obs]
    assert list(df["observation"]) == ["paper"] * 5 + ["history"] * 4
    vec = df[df["what"].str.startswith("HabVecEnv")].iloc[0]
    assert vec["n"] == 8 and vec["impl"] == "numba 1 thread" and vec["per_s"] > 0
    # the envs decide every control_interval_steps simulator steps; the core's rows every step
    envs = df["what"].str.startswith(("HabVecEnv", "gymnasium"))
    assert np.allclose(df.loc[envs, "decisions_per_s"] * 5, df.loc[envs, "per_s"], rtol=1e-12)
    assert (df.loc[~envs, "decisions_per_s"] == df.loc[~envs, "per_s"]).all()
    assert "HabVecEnv" in format_table(df) and "decisions_per_s" in format_table(df)


def test_rates_are_items_over_the_measured_time() -> None:
    """The benchmark's measurement against a job of known speed: 200 items per 20 ms sleep is
    10,000 items per wall-clock second (sleep is not CPU time, so the CPU rate is far higher)."""
    import time

    from hab.sim.benchmark import _best_rate

    def job() -> int:
        time.sleep(0.02)
        return 200

    rate = _best_rate(job, repeats=2, min_s=0.1)
    assert 6_000 < rate["per_s"] <= 10_000  # sleep never returns early; a busy machine only slows it
    assert rate["per_cpu_s"] > 5 * rate["per_s"]
