"""The SB3 VecEnv: auto-reset semantics, Monitor-like episode infos, and a short DQN run."""

from __future__ import annotations

import numpy as np
import pytest

from hab.sim import cubes, make_vec_env

WINDS = cubes.shear(n_times=12)


@pytest.fixture(scope="module")
def small_cfg(cfg):  # noqa: ANN001, ANN201
    return cfg.with_("sim.steps", 30)


def test_auto_reset_and_episode_infos(small_cfg) -> None:  # noqa: ANN001
    env = make_vec_env("2023-07", 4, config=small_cfg, seed=3, winds=WINDS)
    obs = env.reset()
    assert obs.shape == (4, env.observation_space.shape[0]) and obs.dtype == np.float32
    targets = env.sim.target_lat.copy()
    for k in range(small_cfg.sim.steps):
        env.step_async(np.full(4, k % 3))
        obs, rew, dones, infos = env.step_wait()
        if k < small_cfg.sim.steps - 1:
            assert not dones.any() and all(i == {} for i in infos)
    assert dones.all()
    for i, info in enumerate(infos):
        assert info["TimeLimit.truncated"] is True
        assert info["episode"]["l"] == small_cfg.sim.steps
        assert info["episode"]["r"] == pytest.approx(float(env.last_info["total_reward"][i]))
        assert 0 <= info["twr25"] <= info["twr50"] <= info["twr75"] <= 1
        assert info["terminal_observation"].shape == obs[i].shape
        assert not np.array_equal(info["terminal_observation"], obs[i])
    assert not np.array_equal(env.sim.target_lat, targets)  # new episodes
    assert np.all(env.sim.steps == 0)
    np.testing.assert_array_equal(obs, env.sim.observe())


def test_seeded_reset_is_reproducible(small_cfg) -> None:  # noqa: ANN001
    a = make_vec_env("2023-07", 3, config=small_cfg, seed=1, winds=WINDS)
    b = make_vec_env("2023-07", 3, config=small_cfg, seed=1, winds=WINDS)
    np.testing.assert_array_equal(a.reset(), b.reset())
    a.seed(42)
    b.seed(42)
    np.testing.assert_array_equal(a.reset(), b.reset())


def test_dqn_trains_on_the_vec_env(small_cfg) -> None:  # noqa: ANN001
    from stable_baselines3 import DQN

    env = make_vec_env("2023-07", 8, config=small_cfg, seed=0, winds=WINDS)
    model = DQN("MlpPolicy", env, learning_starts=500, buffer_size=5000, batch_size=32, train_freq=4,
                policy_kwargs={"net_arch": [32, 32]}, seed=0, verbose=0)
    model.learn(total_timesteps=3000)
    assert model.num_timesteps >= 3000
    assert len(model.ep_info_buffer) > 0
    assert all(e["l"] == small_cfg.sim.steps for e in model.ep_info_buffer)
    action, _ = model.predict(env.reset(), deterministic=True)
    assert action.shape == (8,)


def test_threads_give_the_same_trajectories(small_cfg) -> None:  # noqa: ANN001
    serial = make_vec_env("2023-07", 64, config=small_cfg, seed=5, winds=WINDS, threads=1)
    threaded = make_vec_env("2023-07", 64, config=small_cfg, seed=5, winds=WINDS, threads=2)
    np.testing.assert_array_equal(serial.reset(), threaded.reset())
    actions = np.random.default_rng(0).integers(0, 3, (small_cfg.sim.steps + 5, 64))
    for a in actions:
        serial.step_async(a)
        threaded.step_async(a)
        (o1, r1, d1, _), (o2, r2, d2, _) = serial.step_wait(), threaded.step_wait()
        np.testing.assert_array_equal(o1, o2)
        np.testing.assert_array_equal(r1, r2)
        np.testing.assert_array_equal(d1, d2)
    with pytest.raises(ValueError, match="threads must be at least 1"):
        make_vec_env("2023-07", 4, config=small_cfg, winds=WINDS, threads=0)


def test_threads_default_to_the_config(small_cfg) -> None:  # noqa: ANN001
    from hab.sim import dynamics

    cfg = small_cfg.with_("sim.threads", 2)
    assert make_vec_env("2023-07", 4, config=cfg, winds=WINDS).sim._kernel is dynamics.step_kernel_parallel()
    assert make_vec_env("2023-07", 4, config=small_cfg, winds=WINDS).sim._kernel is dynamics.step_kernel


def test_rgb_array_frames_for_video(small_cfg) -> None:  # noqa: ANN001
    env = make_vec_env("2023-07", 6, config=small_cfg, seed=0, winds=WINDS, render_mode="rgb_array", render_envs=2)
    assert env.render_mode == "rgb_array" and make_vec_env("2023-07", 2, config=small_cfg, winds=WINDS).get_images() == []
    env.reset()
    for _ in range(small_cfg.sim.steps + 3):  # through an auto-reset
        env.step_async(np.full(6, 2))
        env.step_wait()
    frames = env.get_images()
    assert len(frames) == 2
    assert all(f.dtype == np.uint8 and f.ndim == 3 and f.shape[2] == 3 and f.std() > 10 for f in frames)
    assert len(env._tracks[0]) == 4  # the new episode's start and 3 steps
    tiled = env.render()  # what SB3's VecVideoRecorder records each step
    assert tiled.dtype == np.uint8 and tiled.ndim == 3 and tiled.shape[2] == 3
    with pytest.raises(ValueError, match="render_mode"):
        make_vec_env("2023-07", 2, config=small_cfg, winds=WINDS, render_mode="human")


def test_control_interval_holds_the_action_and_sums_rewards(small_cfg) -> None:  # noqa: ANN001
    from hab.agents.policies import DQNPolicy
    from hab.core.rng import generator
    from hab.sim import BatchSimulator

    k = 5
    cfg = small_cfg.with_("sim.control_interval_steps", k)
    env = make_vec_env("2023-07", 3, config=cfg, seed=4, winds=WINDS)
    env.reset()
    episodes = env.sim.episodes()
    ref = BatchSimulator(*WINDS, cfg.sim, 3, np.random.default_rng(0), deterministic=True)
    env.sim.deterministic = True  # compare the positions without noise
    ref.reset(episodes=episodes)
    for j in range(cfg.sim.steps // k):
        a = np.array([0, 1, 2]) if j % 2 else np.array([2, 2, 0])
        env.step_async(a)
        obs, rew, dones, infos = env.step_wait()
        total = np.zeros(3)
        for _ in range(k):
            o, r, d, _ = ref.step(a)
            total += r
        np.testing.assert_allclose(rew, total, rtol=1e-6)
        if not dones.any():
            np.testing.assert_array_equal(obs, o)
    assert dones.all() and infos[0]["episode"]["l"] == cfg.sim.steps  # 30 steps = 6 decisions of 5

    # the evaluation policy decides at the same steps and holds in between
    class Model:  # only what DQNPolicy reads before deciding
        observation_space = env.observation_space

    pol = DQNPolicy(Model(), interval_steps=k)
    decisions = []
    pol.decide = lambda obs: (decisions.append(obs[0, 0]), np.full(obs.shape[0], len(decisions) % 3))[1]
    sim = BatchSimulator(*WINDS, cfg.sim, 2, generator(0, "t"))
    obs = sim.reset()
    pol.reset(sim)
    acts = [pol.act(obs + i, sim)[0] for i in range(12)]
    assert len(decisions) == 3 and decisions == [obs[0, 0], obs[0, 0] + 5, obs[0, 0] + 10]
    assert acts == [1] * 5 + [2] * 5 + [0] * 2
