# The paper's text and, where it is silent, the authors' published code (USNavalResearchLaboratory/
# RL-HAB; files and commits in docs/deviations.md), merged over config/config.yaml:
#   snakemake -c2 results/tables/twr50.csv --configfile config/authors.yaml
# runs the paper's protocol exactly on the offline data at demo budgets; add config/paper.yaml
# after it (`--configfile config/authors.yaml config/paper.yaml` keeps paper.yaml's scale but its
# DQN settings; put authors.yaml last for the authors' DQN at full scale).

winds:
  # SynthWinds notebook: a 2-D Gaussian over lat/lon per level, sigma 12 grid cells of 0.25 deg
  smoothing_sigma_cells: 12
  # forecast.py: a floored time index, the snapshot in effect, for both cubes
  time_interpolation: previous

score:
  # ForecastClassifier: lookups at 0, 6, 12 and 18 h, opposing levels / (levels x 4); no minimum speed
  lookup_hours: [0, 6, 12, 18]
  min_speed_ms: 0.0
  # the heatmap and Table 4 scripts filter on the ERA5 score > 0
  table_filter: forecast

sim:
  # RLHAB_gym_DUAL.py: stay is exactly 0 m/s (the paper's Table 1 says 0 +/- 1.25)
  stay_ms: {mean: 0.0, sd: 0.0}
  # the cliff is 0.4 * 2 * exp(-(d - 50 km) / tau), tau 100 km in the newest code
  c_cliff: 0.8
  cliff_base: 2.718281828459045
  tau_km: 100.0
  # the forecast subset is +/- 150 km around the station (a 300 km arena), altitude 15-25.5 km
  arena_km: 300.0
  altitude_max_m: 25500.0
  # balloon.py returns terminated (not truncated) at the 20 h limit: no bootstrap
  time_limit: terminate
  # an action every 60 s step, as the paper and the authors' environment
  control_interval_steps: 1
  # the paper's Table 2 observation (the demo adds the decision history)
  observation: paper

train:
  # the released config rejects score-0 episodes at reset (threshold 0.01; hab's 0.0 with
  # "strictly above" rejects the same ones); the authors train one model per month
  score_threshold: 0.0
  seeds: 1
  n_envs: 100
  # the authors keep the last model, not a best-validating checkpoint
  select_best: false
  total_timesteps: 500000
  checkpoint_every_steps: 250000
  dqn:
    # env/train-DQN.py (released): the published hyperparameters
    learning_rate: 3.0e-5
    buffer_size: 500000
    learning_starts: 100
    batch_size: 512
    gamma: 0.95
    train_freq: 1
    gradient_steps: 1
    target_update_interval: 125000
    exploration_fraction: 0.25
    exploration_initial_eps: 0.75
    exploration_final_eps: 0.1
    net_arch: [75, 275, 500, 500, 425, 500, 125, 250]

eval:
  # evaluate_twr_DUAL.py: model.predict(deterministic=False), i.e. at the final exploration rate
  dqn_epsilon: 0.1
  # score-0 episodes are redrawn (threshold as in training)
  score_threshold: 0.0
