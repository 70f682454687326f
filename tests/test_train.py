"""DQN training: config -> DQN arguments, checkpoints, a killed run that resumes and finishes."""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import xarray as xr
from stable_baselines3 import DQN
from stable_baselines3.common.callbacks import BaseCallback
from test_callbacks import LayerVecEnv
from threadpoolctl import threadpool_info

from hab.agents.checkpoints import CheckpointStore, TrainingLocked, run_json_path, training_fingerprint
from hab.agents.learners import dqn_kwargs
from hab.agents.pool import EpisodePool, build_pool, lowest_threshold, threshold_at
from hab.agents.train import load_month, train, train_month
from hab.agents.tune import validation_objective
from hab.core.config import ConfigError

MONTH = "2023-07"
SPLIT_LON = -109.5  # west of it both layers blow east (score 0); east of it they oppose (score 1)


def write_toy_cubes(results: Path, month: str = MONTH, speed_ms: float = 8.0) -> None:
    """Synthetic and forecast cubes of `month` under `results/winds/` (docs/formats.md layout).

    East of SPLIT_LON the wind blows east below 20 km and west above (a balloon can come back);
    west of it, east at every height (it cannot).
    """
    from hab.winds.cube import write_cube

    time = pd.date_range("2023-07-01", periods=13, freq="3h").to_numpy().astype("datetime64[ns]")
    real = pd.date_range("2023-07-01", periods=13, freq="12h").to_numpy().astype("datetime64[ns]")
    lat = np.arange(33.0, 39.01, 0.25)
    lon = np.arange(-114.0, -104.99, 0.25)
    alt = np.arange(14000.0, 26001.0, 250.0)
    east = lon >= SPLIT_LON

    def field(heights: np.ndarray) -> np.ndarray:
        col = np.where(heights < 20000.0, speed_ms, -speed_ms)
        u = np.where(east[None, :], col[:, None], speed_ms)  # (height, lon)
        return np.broadcast_to(u[None, :, None, :], (time.size, heights.size, lat.size, lon.size)).astype(np.float32)

    coords = {"time": time, "latitude": ("latitude", lat, {"units": "degrees_north"}),
              "longitude": ("longitude", lon, {"units": "degrees_east"}), "real_time": ("time", real)}
    attrs = {"source": "offline", "stations_used": "{}", "filled_from_previous": "[]", "timewarp_hours": 3.0,
             "config_hash": "test"}
    dims = ("time", "altitude", "latitude", "longitude")
    u = field(alt)
    syn = xr.Dataset({"u": (dims, u, {"units": "m s-1"}), "v": (dims, np.zeros_like(u), {"units": "m s-1"})},
                     coords={**coords, "altitude": ("altitude", alt, {"units": "m"})}, attrs=attrs)
    level = np.array([150.0, 125.0, 100.0, 70.0, 50.0, 30.0, 20.0])
    level_alt = np.linspace(15500.0, 24500.0, level.size)
    fdims = ("time", "level", "latitude", "longitude")
    fu = field(level_alt)
    fa = np.broadcast_to(level_alt[None, :, None, None], fu.shape).astype(np.float32)
    fc = xr.Dataset({"u": (fdims, fu, {"units": "m s-1"}), "v": (fdims, np.zeros_like(fu), {"units": "m s-1"}),
                     "altitude": (fdims, fa, {"units": "m"})},
                    coords={**coords, "level": ("level", level, {"units": "hPa"})}, attrs=attrs)
    write_cube(syn, results / "winds" / "synthetic" / f"{month}.zarr")
    write_cube(fc, results / "winds" / "forecast" / f"{month}.zarr")


@pytest.fixture(scope="module")
def toy_results(tmp_path_factory) -> Path:
    results = tmp_path_factory.mktemp("results")
    write_toy_cubes(results)
    return results


def short_sim(cfg, steps: int = 60):
    """`cfg` with short episodes (steps of 60 s)."""
    return dataclasses.replace(cfg, sim=dataclasses.replace(cfg.sim, steps=steps))


def tiny(cfg, **train_overrides):
    """`cfg` with a tiny training budget for the toy env."""
    dqn = dict(learning_rate=1e-3, buffer_size=20_000, learning_starts=200, batch_size=32, train_freq=1,
               gradient_steps=1, target_update_interval=400, exploration_fraction=0.33,
               exploration_initial_eps=0.5, exploration_final_eps=0.1, gamma=0.95, net_arch=[32, 32])
    train_cfg = dataclasses.replace(cfg.train, total_timesteps=4000, n_envs=8, checkpoint_every_steps=1000,
                                    curve_every_steps=400, curve_window_episodes=16, validation_episodes=16,
                                    dqn=dqn)
    train_cfg = dataclasses.replace(train_cfg, **train_overrides)
    return dataclasses.replace(cfg, train=train_cfg)


class Kill(BaseCallback):
    """Raise (a simulated kill) once `after_steps` env steps are done."""

    def __init__(self, after_steps: int) -> None:
        super().__init__()
        self.after_steps = after_steps

    def _on_step(self) -> bool:
        if self.num_timesteps >= self.after_steps:
            raise KeyboardInterrupt("killed")
        return True


class Record(BaseCallback):
    """Record the step count and exploration rate when training (re)starts and at each step."""

    def __init__(self) -> None:
        super().__init__()
        self.start_steps: int | None = None
        self.eps: list[tuple[int, float]] = []

    def _on_training_start(self) -> None:
        self.start_steps = self.num_timesteps

    def _on_step(self) -> bool:
        self.eps.append((self.num_timesteps, self.model.exploration_rate))
        return True


def test_dqn_kwargs_moves_net_arch_and_rejects_unknown(cfg):
    kw = dqn_kwargs(cfg)
    assert kw["policy_kwargs"] == {"net_arch": list(cfg.train.dqn["net_arch"]), "optimizer_kwargs": {"fused": True}}
    assert "net_arch" not in kw and kw["learning_rate"] == cfg.train.dqn["learning_rate"]
    bad = dataclasses.replace(cfg, train=dataclasses.replace(cfg.train, dqn={"learning_rat": 1e-4}))
    with pytest.raises(ConfigError, match="learning_rat"):
        dqn_kwargs(bad)


def test_fingerprint_ignores_device_but_not_hyperparameters(cfg):
    base = training_fingerprint(cfg, "2023-07")
    assert training_fingerprint(dataclasses.replace(cfg, train=dataclasses.replace(cfg.train, device="cuda")),
                                "2023-07") == base
    assert training_fingerprint(cfg, "2023-04") != base
    other = dataclasses.replace(cfg, train=dataclasses.replace(cfg.train, total_timesteps=7))
    assert training_fingerprint(other, "2023-07") != base
    # the winds' time interpolation changes what the learner flies in: no resuming across it
    previous = dataclasses.replace(cfg, winds=dataclasses.replace(cfg.winds, time_interpolation="previous"))
    assert training_fingerprint(previous, "2023-07") != base
    # more seeds or another log interval: the same run, resumable
    for same in (dataclasses.replace(cfg.train, seeds=7), dataclasses.replace(cfg.train, curve_every_steps=999)):
        assert training_fingerprint(dataclasses.replace(cfg, train=same), "2023-07") == base


def validation_twr50(cfg, results: Path, model_path: Path) -> float:
    """The validation score train_month gives the model in `model_path`."""
    validate = validation_objective(cfg, MONTH, load_month(MONTH, results), cfg.train.validation_episodes,
                                    stream="validation")
    return validate(DQN.load(model_path))


def test_killed_run_resumes_keeps_the_best_and_finishes(cfg, toy_results, tmp_path):
    """train_month on a month's cubes: killed after a checkpoint, rerun, it resumes and finishes,
    and the written model is the best-validating one over the whole run (kill included)."""
    cfg = short_sim(tiny(cfg, n_envs=16, pool_candidates=300, total_timesteps=4000, checkpoint_every_steps=1000,
                         curve_every_steps=480), steps=30)
    assert cfg.train.select_best
    paths = dict(out_model=tmp_path / "models" / "dqn.zip", curve_csv=tmp_path / "training" / "curve.csv",
                 checkpoint_dir=tmp_path / "training" / "checkpoints")
    with pytest.raises(KeyboardInterrupt):
        train_month(cfg, MONTH, **paths, results_dir=toy_results, callbacks=[Kill(2500)], progress=False)
    assert not paths["out_model"].exists()
    ckpt = CheckpointStore(paths["checkpoint_dir"], training_fingerprint(cfg, MONTH)).latest()
    assert ckpt is not None and ckpt.steps == 2000
    assert not paths["curve_csv"].exists()  # the curve's final path appears only at the end ...
    before = pd.read_csv(paths["checkpoint_dir"] / CheckpointStore.PARTIAL_CURVE)  # ... its copy is here
    assert before["steps"].max() == 2400  # a row written after the checkpoint ...
    val_before = before.dropna(subset=["val_twr50"])
    assert val_before["steps"].tolist() == [1008, 2000]  # the checkpoints (1000 steps = 62.5 vec steps)
    assert ckpt.best is not None and ckpt.best.model.exists()
    assert ckpt.best.score == pytest.approx(val_before["val_twr50"].max(), abs=1e-6)
    assert ckpt.best.steps == int(val_before["steps"][val_before["val_twr50"].idxmax()])

    rec = Record()
    train_month(cfg, MONTH, **paths, results_dir=toy_results, callbacks=[rec], tb_dir=tmp_path / "tb",
                progress=False)
    assert rec.start_steps == 2000  # resumed, not restarted
    # exploration continues on the schedule of the whole run: 0.5 -> 0.1 over its first third
    assert all(eps == pytest.approx(0.1) for _, eps in rec.eps)
    curve = pd.read_csv(paths["curve_csv"])
    steps = curve["steps"].tolist()
    assert steps == sorted(set(steps))  # ... was dropped on resume: appended, not duplicated
    # rows every 480 steps and at each checkpoint, when some episode finished since the last row:
    # the first after the resume waits for its first finished episodes (2480), and the episodes
    # (30 vec steps, all balloons together) that 3008 took leave 3360 none
    assert steps == [480, 960, 1008, 1440, 1920, 2000, 2880, 3008, 3840, 4000]
    assert curve[["twr25", "twr50", "twr75"]].notna().all().all()
    val = curve.dropna(subset=["val_twr50"])
    assert val["steps"].tolist() == [1008, 2000, 3008, 4000]  # the checkpoints and the end
    assert val["val_twr50"].iloc[:2].tolist() == pytest.approx(val_before["val_twr50"].tolist())  # kept
    best_steps = int(val["steps"][val["val_twr50"].idxmax()])  # the earliest of equal scores
    model = DQN.load(paths["out_model"])
    assert model.num_timesteps == best_steps
    assert model.observation_space.shape == (24 + 6 * cfg.sim.history_steps,)  # Table 2, then the history
    assert validation_twr50(cfg, toy_results, paths["out_model"]) == pytest.approx(val["val_twr50"].max(), abs=1e-6)
    assert not paths["checkpoint_dir"].exists()  # cleared once the final model is written
    run = json.loads(run_json_path(paths["out_model"]).read_text())
    assert run["resumed"] is True and run["resumed_from"] == [2000] and run["steps"] == 4000
    assert [(h["start_steps"], h["end_steps"]) for h in run["segments"]] == [(0, 2000), (2000, 4000)]
    assert run["best"]["steps"] == best_steps and run["wall_s"] > 0
    assert list((tmp_path / "tb").iterdir())
    pool = pd.read_csv(tmp_path / "training" / "episode_pool.csv")
    assert len(pool) == 300 and "fs_forecast" in pool


def test_without_select_best_the_last_model_is_written(cfg, toy_results, tmp_path):
    cfg = short_sim(tiny(cfg, n_envs=16, pool_candidates=300, total_timesteps=2000, checkpoint_every_steps=1000,
                         curve_every_steps=480, select_best=False), steps=30)
    out = tmp_path / "dqn.zip"
    train_month(cfg, MONTH, out, tmp_path / "curve.csv", tmp_path / "ck", results_dir=toy_results, progress=False)
    assert DQN.load(out).num_timesteps == 2000
    curve = pd.read_csv(tmp_path / "curve.csv")
    assert curve["steps"].tolist() == [480, 960, 1440, 1920]  # no checkpoint rows (nothing finished since 1920)
    assert curve["val_twr50"].isna().all()


def test_curriculum_swaps_the_pool(cfg, toy_results, tmp_path):
    cfg = short_sim(tiny(cfg, n_envs=16, pool_candidates=300, total_timesteps=1600, curve_every_steps=400,
                         score_threshold=0.5, curriculum_final_threshold=0.0, curriculum_fraction=0.5), steps=30)

    class Pools(BaseCallback):
        def __init__(self) -> None:
            super().__init__()
            self.sizes: list[int] = []

        def _on_step(self) -> bool:
            self.sizes.append(len(self.training_env.sim.pool))
            return True

    seen = Pools()
    train_month(cfg, MONTH, tmp_path / "dqn.zip", tmp_path / "curve.csv", tmp_path / "ck", results_dir=toy_results,
                callbacks=[seen], progress=False)
    pool = pd.read_csv(tmp_path / "episode_pool.csv")
    assert seen.sizes[0] == int((pool["fs_forecast"] > 0.5).sum())
    assert seen.sizes[-1] == int((pool["fs_forecast"] > 0.0).sum())


def test_resume_keeps_exploration_schedule_mid_decay(cfg, tmp_path):
    cfg = tiny(cfg, total_timesteps=6000, checkpoint_every_steps=800)
    paths = dict(out_model=tmp_path / "dqn.zip", curve_csv=tmp_path / "curve.csv", checkpoint_dir=tmp_path / "ck")

    def make_env(seed: int) -> LayerVecEnv:
        return LayerVecEnv(n_envs=8, length=40, seed=seed)

    with pytest.raises(KeyboardInterrupt):
        train(cfg, make_env, **paths, run_key="toy", callbacks=[Kill(1000)], progress=False)
    rec = Record()
    train(cfg, make_env, **paths, run_key="toy", callbacks=[rec], progress=False)
    assert rec.start_steps == 800
    # linear from 0.5 at 0 to 0.1 at 0.33 * 6000 = 1980 steps; a callback sees the rate of the
    # previous vec step (8 env steps)
    for steps, eps in rec.eps[1:100]:
        assert eps == pytest.approx(max(0.5 - 0.4 * (steps - 8) / 1980, 0.1), abs=1e-6)


@pytest.mark.parametrize(("scores", "validated", "written", "best"), [
    # the last checkpoint is not the best: the model that ends the run (after SB3's last gradient
    # steps) is scored too, and the earliest of the equal best checkpoints is written
    ([0.2, 0.5, 0.5, 0.4, 0.45], [400, 800, 1200, 1600, 1600], 800, (800, 0.5)),
    # the model that ends the run scores best: it is the one written
    ([0.2, 0.5, 0.5, 0.4, 0.7], [400, 800, 1200, 1600, 1600], 1600, (1600, 0.7)),
    # the last checkpoint is the best: it is written, and the end is not scored again
    ([0.2, 0.5, 0.5, 0.6], [400, 800, 1200, 1600], 1600, (1600, 0.6)),
])
def test_the_best_model_is_the_earliest_of_equal_scores_over_the_checkpoints_and_the_end(
        cfg, tmp_path, scores, validated, written, best):
    """Scores at the four checkpoints (the last one at the run's last env step) and, where asked, at
    the end: the model written is the best, the earliest on ties; every score is in the curve (the
    end's in the last checkpoint's row, which it follows)."""
    cfg = tiny(cfg, total_timesteps=1600, checkpoint_every_steps=400)
    given = iter(scores)
    seen: list[int] = []

    def validate(model: DQN) -> float:
        seen.append(int(model.num_timesteps))
        return next(given)

    out = tmp_path / "dqn.zip"
    train(cfg, lambda seed: LayerVecEnv(n_envs=8, length=40, seed=seed), out, tmp_path / "curve.csv",
          tmp_path / "ck", run_key="toy", progress=False, validate=validate)
    assert seen == validated
    assert DQN.load(out).num_timesteps == written
    curve = pd.read_csv(tmp_path / "curve.csv").dropna(subset=["val_twr50"])
    assert curve["steps"].tolist() == [400, 800, 1200, 1600] and curve["val_twr50"].tolist() == [*scores[:3], scores[-1]]
    run = json.loads(run_json_path(out).read_text())
    assert run["best"] == {"steps": best[0], "val_twr50": best[1]} and run["steps"] == 1600


class BlasThreads(BaseCallback):
    """The BLAS libraries' thread counts seen during training."""

    def __init__(self) -> None:
        super().__init__()
        self.seen: set[int] = set()

    def _on_step(self) -> bool:
        self.seen |= {i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"}
        return True


def test_training_holds_blas_to_the_torch_threads_and_restores_them(cfg, tmp_path):
    """The update kernel's products run in OpenBLAS, which starts a thread per core: a training
    limits them to `train.torch_threads` and gives the old limits back at the end."""
    before = {i["filepath"]: i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"}
    assert before, "no BLAS library loaded"
    cfg = tiny(cfg, total_timesteps=600, checkpoint_every_steps=600, select_best=False, torch_threads=1)
    rec = BlasThreads()
    train(cfg, lambda seed: LayerVecEnv(n_envs=8, length=40, seed=seed), tmp_path / "dqn.zip",
          tmp_path / "curve.csv", tmp_path / "ck", run_key="toy", callbacks=[rec], progress=False)
    assert rec.seen == {1}
    assert {i["filepath"]: i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"} == before


def test_checkpoint_of_another_config_is_ignored(cfg, tmp_path):
    cfg = tiny(cfg, total_timesteps=1200, checkpoint_every_steps=400)
    paths = dict(out_model=tmp_path / "dqn.zip", curve_csv=tmp_path / "curve.csv", checkpoint_dir=tmp_path / "ck")

    def make_env(seed: int) -> LayerVecEnv:
        return LayerVecEnv(n_envs=8, length=40, seed=seed)

    with pytest.raises(KeyboardInterrupt):
        train(cfg, make_env, **paths, run_key="toy", callbacks=[Kill(900)], progress=False)
    changed = tiny(cfg, total_timesteps=1200, checkpoint_every_steps=400, n_envs=8,
                   curve_window_episodes=8)
    rec = Record()
    train(changed, make_env, **paths, run_key="toy", callbacks=[rec], progress=False)
    assert rec.start_steps == 0


def test_a_second_trainer_of_the_folder_stops_naming_the_holder_and_touches_nothing(cfg, tmp_path):
    cfg = tiny(cfg, total_timesteps=800, checkpoint_every_steps=400, select_best=False)
    ck = tmp_path / "ck"
    ck.mkdir()
    (ck / "model_400.zip").write_bytes(b"the holder's checkpoint")
    paths = dict(out_model=tmp_path / "dqn.zip", curve_csv=tmp_path / "curve.csv", checkpoint_dir=ck)
    holder = subprocess.Popen(
        [sys.executable, "-c", "import sys; from hab.agents.checkpoints import CheckpointStore; "
         f"CheckpointStore({str(ck)!r}, 'other').lock(); print('locked', flush=True); sys.stdin.read()"],
        stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "locked"

        def make_env(seed: int) -> LayerVecEnv:
            return LayerVecEnv(n_envs=8, length=40, seed=seed)

        with pytest.raises(TrainingLocked, match=rf"{ck} is in use by another training run \(pid {holder.pid},"):
            train(cfg, make_env, **paths, run_key="toy", progress=False)
        assert sorted(p.name for p in ck.iterdir()) == [".lock", "model_400.zip"]
        assert (ck / "model_400.zip").read_bytes() == b"the holder's checkpoint"
        assert not paths["out_model"].exists() and not paths["curve_csv"].exists()
    finally:
        holder.communicate("", timeout=60)  # the holder ends, its lock goes with it
    train(cfg, make_env, **paths, run_key="toy", progress=False)
    assert DQN.load(paths["out_model"]).num_timesteps == 800 and paths["curve_csv"].exists()
    run = json.loads(run_json_path(paths["out_model"]).read_text())
    assert run["resumed"] is False and run["resumed_from"] == [] and run["steps"] == 800
    assert not ck.exists()


@pytest.mark.slow
def test_toy_training_learns(cfg, tmp_path):
    """The training loop improves the policy: the last curve rows beat the first ones."""
    cfg = tiny(cfg, total_timesteps=6_000, checkpoint_every_steps=100_000, curve_every_steps=1000,
               curve_window_episodes=32)
    train(cfg, lambda seed: LayerVecEnv(n_envs=8, length=40, seed=seed), tmp_path / "dqn.zip",
          tmp_path / "curve.csv", tmp_path / "ck", run_key="toy", progress=False)
    curve = pd.read_csv(tmp_path / "curve.csv")
    assert curve["twr50"].iloc[-2:].mean() > curve["twr50"].iloc[:2].mean() + 0.1


def test_pool_respects_the_threshold(cfg, toy_results):
    cfg = short_sim(tiny(cfg, pool_candidates=400))
    data = load_month(MONTH, toy_results)
    pool = build_pool(cfg, MONTH, (data.synthetic, data.forecast), data.forecast_ds)
    assert len(pool) == 400
    frame = pool.to_frame()
    # the score is a property of where the target is: 1 east of the split, 0 west
    east = frame["target_lon"] >= SPLIT_LON + 0.125
    west = frame["target_lon"] < SPLIT_LON - 0.125
    assert (frame.loc[east, "fs_forecast"] == 1.0).all() and (frame.loc[west, "fs_forecast"] == 0.0).all()
    kept = pool.above(0.5)
    assert 0 < len(kept) < len(pool)
    assert np.all(kept.target_lon >= SPLIT_LON - 0.125)
    assert len(pool.above(0.0)) == int((pool.scores > 0).sum())
    with pytest.raises(ValueError, match="2023-07 train pool.*threshold 1.0"):
        pool.above(1.0)
    again = build_pool(cfg, MONTH, (data.synthetic, data.forecast), data.forecast_ds)
    np.testing.assert_array_equal(again.episodes.t0_s, pool.episodes.t0_s)  # seeded


def test_curriculum_threshold(cfg):
    plain = cfg.train
    assert threshold_at(plain, 0.0) == threshold_at(plain, 1.0) == plain.score_threshold
    cur = dataclasses.replace(plain, score_threshold=0.6, curriculum_final_threshold=0.2, curriculum_fraction=0.5)
    assert threshold_at(cur, 0.0) == 0.6
    assert threshold_at(cur, 0.25) == pytest.approx(0.4)
    assert threshold_at(cur, 0.5) == threshold_at(cur, 0.9) == pytest.approx(0.2)
    assert lowest_threshold(cur) == 0.2


def test_a_curriculum_chooses_its_models_on_the_episodes_it_ends_on(cfg):
    """The validation episodes of best-model selection are those above the curriculum's final
    threshold, not its (higher) starting one, so that they are the episodes training ends on."""
    from hab.agents.validation import validation_episodes
    from hab.sim.episodes import Episodes

    n = 6
    pool = EpisodePool(Episodes(np.full(n, 36.0), np.full(n, -109.0), np.arange(n) * 3600.0, np.full(n, 20000.0)),
                       np.array([0.0, 0.1, 0.3, 0.05, 0.4, 0.0]), name="toy")
    plain = dataclasses.replace(cfg, train=dataclasses.replace(cfg.train, score_threshold=0.2))
    np.testing.assert_array_equal(validation_episodes(plain, pool, 2).t0_s, [7200.0, 14400.0])
    cur = dataclasses.replace(cfg, train=dataclasses.replace(cfg.train, score_threshold=0.2,
                                                               curriculum_final_threshold=0.0))
    np.testing.assert_array_equal(validation_episodes(cur, pool, 4).t0_s, [3600.0, 7200.0, 10800.0, 14400.0])
    with pytest.raises(ValueError, match="toy: only 2 of 6 candidates score above 0.2, 3 validation"):
        validation_episodes(plain, pool, 3)


def test_pool_rejects_mismatched_scores(cfg, toy_results):
    data = load_month(MONTH, toy_results)
    pool = build_pool(short_sim(cfg), MONTH, (data.synthetic, data.forecast), data.forecast_ds, n=5)
    with pytest.raises(ValueError, match="3 scores for 5 episodes"):
        EpisodePool(pool.episodes, pool.scores[:3])


def test_qrdqn_trains_on_the_vec_env_and_loads_with_its_library(cfg, toy_results, tmp_path):
    import dataclasses

    from sb3_contrib import QRDQN

    from hab.agents.policies import DQNPolicy

    cfg = short_sim(tiny(cfg, n_envs=16, pool_candidates=300, total_timesteps=3000, checkpoint_every_steps=1500,
                         curve_every_steps=480, select_best=False), steps=30)
    cfg = dataclasses.replace(cfg, train=dataclasses.replace(cfg.train, algorithm="qrdqn"))
    out = tmp_path / "qrdqn.zip"
    train_month(cfg, MONTH, out, tmp_path / "curve.csv", tmp_path / "ck", results_dir=toy_results, progress=False)
    model = QRDQN.load(out)
    assert model.num_timesteps == 3008  # 188 vec steps of 16 balloons
    pol = DQNPolicy.load(out, algorithm="qrdqn")
    obs = np.random.default_rng(0).uniform(-1, 1, (5, model.observation_space.shape[0])).astype(np.float32)
    expected, _ = model.predict(obs, deterministic=True)
    np.testing.assert_array_equal(pol.act(obs, None), expected)


def test_two_seeds_give_two_different_models(cfg, toy_results, tmp_path):
    cfg = short_sim(tiny(cfg, n_envs=16, pool_candidates=300, total_timesteps=1000, checkpoint_every_steps=1000,
                         curve_every_steps=480, select_best=False), steps=30)
    outs = []
    for k in (0, 1):
        out = tmp_path / f"seed{k}" / "dqn.zip"
        train_month(cfg, MONTH, out, tmp_path / f"seed{k}" / "curve.csv", tmp_path / f"seed{k}" / "ck",
                    results_dir=toy_results, progress=False, seed_index=k)
        outs.append(DQN.load(out))
    w0 = [p.detach().numpy() for p in outs[0].q_net.parameters()]
    w1 = [p.detach().numpy() for p in outs[1].q_net.parameters()]
    assert any(not np.array_equal(a, b) for a, b in zip(w0, w1, strict=True))


@pytest.mark.slow
def test_dqn_on_the_real_env_beats_random_on_fixed_episodes(cfg, toy_results, tmp_path):
    """A short train_month (HabVecEnv, BatchSimulator, toy cubes: 20 m/s east below 20 km, west above)
    learns to keep the balloon near its target: on 32 fixed episodes of a pool of their own (apart
    from training's and validation's), flown with one simulator seed, its greedy policy's TWR50
    beats the random policy's by at least 0.3 (measured: 0.995 against 0.332 after 6000 decisions,
    about 40 s on 2 busy cores). The station is held only by switching layers on purpose."""
    from hab.agents.policies import DQNPolicy, RandomPolicy
    from hab.agents.rollout import run_batch
    from hab.core.rng import generator
    from hab.sim import BatchSimulator

    results = tmp_path / "results"
    write_toy_cubes(results, speed_ms=20.0)  # a wrong layer leaves the station within 45 min
    cfg = short_sim(tiny(cfg, n_envs=16, pool_candidates=300, total_timesteps=6_000, checkpoint_every_steps=100_000,
                         curve_every_steps=2000), steps=180)
    dqn = {**cfg.train.dqn, "gradient_steps": 8}  # 16 envs: half a gradient step per transition
    cfg = dataclasses.replace(cfg, sim=dataclasses.replace(cfg.sim, control_interval_steps=10),  # the default
                              train=dataclasses.replace(cfg.train, dqn=dqn))
    model = train_month(cfg, MONTH, tmp_path / "dqn.zip", tmp_path / "curve.csv", tmp_path / "ck",
                        results_dir=results, progress=False)
    data = load_month(MONTH, results)
    pool = build_pool(cfg, MONTH, (data.synthetic, data.forecast), data.forecast_ds, n=200, key="learning-test")
    episodes = pool.episodes.take(np.flatnonzero(pool.mask(cfg.train.score_threshold))[:32])
    assert len(episodes) == 32

    def twr50(policy) -> float:  # noqa: ANN001
        sim = BatchSimulator(data.synthetic, data.forecast, cfg.sim, 32, generator(cfg.seed, "learning-test", "sim"))
        metrics, _ = run_batch(policy, sim, episodes)
        return float(np.mean(metrics["twr50"]))

    learned = twr50(DQNPolicy.load(model))
    random = twr50(RandomPolicy(generator(cfg.seed, "learning-test", "random")))
    print(f"TWR50 on the fixed episodes: DQN {learned:.3f}, random {random:.3f}")
    assert learned > random + 0.3, (learned, random)
