# The paper's scale, merged over config/config.yaml:
#   snakemake -c4 results/tables/twr50.csv --configfile config/paper.yaml
# Real data (ERA5 from the CDS, UWyo soundings), 150 M training steps per month on 100 parallel
# balloons with a large MLP and one gradient step of batch 512 per vec step of 100 envs, the
# exploration schedule of the paper (0.5 -> 0.1 linearly over the first third of training),
# a learning rate inside the paper's best range (1e-5 .. 1e-4), device auto (GPU when present),
# and 5 000 evaluation episodes per month that count (forecast score > 0, the paper's Table 5
# protocol; the score-0 episodes drawn on the way are flown too, for the all-episode columns).
source: real

sim:
  # a decision every 60 s step, as the paper (the demo profile decides every 10 minutes)
  control_interval_steps: 1
  # the paper's Table 2 observation (the demo adds the decision history, docs/training.md)
  observation: paper

train:
  seeds: 3
  total_timesteps: 150000000
  n_envs: 100
  # "decent wind diversity": only forecast windows with at least this Forecast Score
  score_threshold: 0.5
  pool_candidates: 200000
  checkpoint_every_steps: 5000000
  curve_every_steps: 500000
  curve_window_episodes: 2000
  device: auto
  torch_threads: 4
  dqn:
    learning_rate: 5.0e-5
    buffer_size: 2000000
    learning_starts: 200000
    batch_size: 512
    tau: 1.0
    gamma: 0.995
    train_freq: 1
    gradient_steps: 1
    target_update_interval: 50000
    exploration_fraction: 0.33
    exploration_initial_eps: 0.5
    exploration_final_eps: 0.1
    net_arch: [512, 512, 256]

tune:
  trials: 60
  timesteps_per_trial: 10000000
  validation_episodes: 1000
  reports_per_trial: 5
  startup_trials: 10

eval:
  episodes: 5000
  score_threshold: 0.0
  all_episodes: true
