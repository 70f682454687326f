# The authors' published code where it differs from the paper's text (USNavalResearchLaboratory/
# RL-HAB, "RL-HAB"; the commit of each file is in docs/deviations.md). config/paper.yaml already
# takes the authors' code wherever the text is silent, so the two together are the authors' code:
#   snakemake -c4 results/tables/twr50.csv --configfile config/paper.yaml config/authors.yaml
# Over config/config.yaml alone (--configfile config/authors.yaml) it gives the demo with the
# authors' departures from the text. Every key names the authors' file it comes from and the part
# of the paper it departs from; docs/deviations.md measures each alone.

score:
  # (Sec. 4.1: each model's own filtered distribution)
  table_filter: forecast  # RL-HAB's heatmap and Table 4 scripts: every column filtered on the ERA5 score > 0

sim:
  # RL-HAB env/RLHAB_gym_DUAL.py: stay is exactly 0 m/s (Table 1: 0.00 +/- 1.25 m/s)
  stay_ms: {mean: 0.0, sd: 0.0}
  # RL-HAB env/rewards.py: 0.4 * 2 * exp(-(d - 50 km) / tau), i.e. c 0.8, base e (Eqs. 2-4: c 2^(...))
  c_cliff: 0.8
  cliff_base: 2.718281828459045  # RL-HAB env/rewards.py, np.exp (Eqs. 2-4: base 2)
  # RL-HAB env/config/env_config.py: rel_dist 150 km on each side of the station (Sec. 2.1: 150 x 150 km)
  arena_km: 300.0
  # RL-HAB env/config/env_config.py: alt_max 25 500 m (Table 2: 15-25 km)
  altitude_max_m: 25500.0

train:
  # RL-HAB env/train-DQN.py keeps the last model (Sec. 4.2: the best-performing one)
  select_best: false
  dqn:
    # RL-HAB env/train-DQN.py: 0.75 -> 0.1 over 25 % (Sec. 2.6: 25-50 % over about a third)
    exploration_initial_eps: 0.75
    exploration_fraction: 0.25  # RL-HAB env/train-DQN.py (Sec. 2.6: about a third)
