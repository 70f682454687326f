# The paper's text, and the authors' published code only where the text is silent
# (USNavalResearchLaboratory/RL-HAB, "RL-HAB"; the commit of each file is in docs/deviations.md).
# Merged over config/config.yaml:
#   snakemake -c4 results/tables/twr50.csv --configfile config/paper.yaml
# Every key names its source on its line or the line above: a section, table or equation of the
# paper ("Sec.", "Table", "Eq."), or, where the text gives no value, the authors' file. Keys not set
# here keep config/config.yaml's value, which is the paper's there: Table 1's vertical speeds,
# Table 2's 15-25 km, Eqs. 2-4's piecewise reward and cliff base 2, the 150 km arena and 20 h of
# 60 s steps (Sec. 2.1), 7 levels of 20-150 hPa (Sec. 2.4), soundings at 00Z/12Z warped 3 h apart
# (Sec. 3). config/authors.yaml, put after this file, switches to the authors' code where it
# differs from the text.

# Sec. 2.1: ERA5 Reanalysis as the forecast, synthetic winds from radiosondes as the truth
source: real

winds:
  # Sec. 3 "Gaussian smoothing" gives no sigma: RL-HAB's SynthWinds-TRISTAN.ipynb, 12 cells of 0.25 deg
  smoothing_sigma_cells: 12
  # silent on time between snapshots: RL-HAB env/forecast_processing/forecast.py, a floored index
  time_interpolation: previous

score:
  # Sec. 4.1 "averaged across multiple time steps": RL-HAB ForecastClassifier.py's lookups at 0/6/12/18 h
  lookup_hours: [0, 6, 12, 18]

sim:
  # Sec. 2.1 "a resolution of 1 minute", Sec. 2.3 the 60-second step: an action every step
  control_interval_steps: 1
  # Table 2: altitude, distance, bearing and the forecast's wind column
  observation: paper
  # silent on the 20 h end: RL-HAB env/balloon.py returns terminated (no bootstrap)
  time_limit: terminate

train:
  # Sec. 4.2: one "best-performing preliminary DQN model" is evaluated
  seeds: 1
  # Sec. 2.6 (Fig. 2): "trained for 150 million time steps"
  total_timesteps: 150000000
  # silent: RL-HAB env/train-DQN.py, n_procs = 100
  n_envs: 100
  # Sec. 2.6 "only done on forecasts with decent wind diversity" gives no number; so RL-HAB
  # env/train-DQN.py's ForecastScoreDecayCallback(initial 0.8, final 0.01) over all of training
  score_threshold: 0.8  # RL-HAB env/train-DQN.py (Sec. 2.6: no number); validation draws above the final 0.01
  # (offline, only July's forecasts clear 0.8 often: of the demo's 10 000 score samples at e230cfa,
  # 40 % in July, 0.4 % in January, 0.14 % in April, none in October (best 0.548); a month whose
  # training pool has none starts on its n_envs best windows until the falling threshold passes
  # below them: hab.agents.pool.curriculum_ceiling, where the authors' reset redraws until one clears it)
  curriculum_final_threshold: 0.01  # RL-HAB env/train-DQN.py (ForecastScoreDecayCallback final 0.01)
  curriculum_fraction: 1.0  # RL-HAB callbacks/ForecastScoreDecayCallback.py: linear over total_timesteps
  # Sec. 4.2 "best-performing ... model": the best-validating checkpoint
  select_best: true
  # silent: RL-HAB env/train-DQN.py draws a fresh window at each reset; this pool of scored windows stands in
  pool_candidates: 200000
  # silent: RL-HAB env/train-DQN.py, SAVE_FREQ = 5e6 / n_procs (every 5 M steps)
  checkpoint_every_steps: 5000000
  # silent: RL-HAB env/train-DQN.py, TWRCallback(moving_avg_length=1000)
  curve_window_episodes: 1000
  # silent: RL-HAB env/train-DQN.py, device "cuda" (auto: a GPU when present)
  device: auto
  dqn:
    # Sec. 2.6: best models between 1e-5 and 1e-4; inside it, RL-HAB env/train-DQN.py's 3e-5
    learning_rate: 3.0e-5
    buffer_size: 500000  # silent: RL-HAB env/train-DQN.py
    learning_starts: 100  # silent: RL-HAB env/train-DQN.py sets none, SB3 DQN's default
    batch_size: 512  # silent: RL-HAB env/train-DQN.py
    tau: 1.0  # silent: RL-HAB env/train-DQN.py sets none, SB3 DQN's default (hard copies)
    gamma: 0.95  # silent: RL-HAB env/train-DQN.py
    train_freq: 1  # silent: RL-HAB env/train-DQN.py
    gradient_steps: 1  # silent: RL-HAB env/train-DQN.py sets none, SB3 DQN's default
    target_update_interval: 125000  # silent: RL-HAB env/train-DQN.py
    exploration_fraction: 0.33  # Sec. 2.6: "linearly decayed for about a third of the overall training time"
    exploration_initial_eps: 0.5  # Sec. 2.6: random actions "approximately 25-50% of the time" at the start
    exploration_final_eps: 0.1  # Sec. 2.6: "10-20% of the rest of the time"; RL-HAB's 0.1 inside it
    # Sec. 2.6 names Optuna, no network: RL-HAB env/train-DQN.py's policy_kwargs
    net_arch: [75, 275, 500, 500, 425, 500, 125, 250]

tune:
  # Sec. 2.6 names Optuna, no study size: RL-HAB env3d/optuna_tune_params.py
  trials: 1000  # RL-HAB env3d/optuna_tune_params.py, n_trials=1000
  timesteps_per_trial: 1000000  # RL-HAB env3d/optuna_tune_params.py, total_timesteps 1e6
  validation_episodes: 10  # RL-HAB env3d/optuna_tune_params.py, the final evaluate_policy(n_eval_episodes=10)
  reports_per_trial: 4  # RL-HAB env3d/optuna_tune_params.py, a report every 10 000 calls of 24 envs
  startup_trials: 10  # RL-HAB env3d/optuna_tune_params.py, TPESampler() with Optuna's default

eval:
  # Sec. 4.2: "for 5,000 episodes each" month
  episodes: 5000
  # Sec. 4.2: "we filtered out the impossible winds" (Forecast Score > 0)
  score_threshold: 0.0
  # silent: RL-HAB evaluation/evaluate_twr_DUAL.py, deterministic=False at the final epsilon 0.1
  dqn_epsilon: 0.1
