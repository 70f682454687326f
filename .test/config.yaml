# The tiny integration config: one month, four stations, a small region and tiny budgets.
# Merged over config/config.yaml:
#   snakemake -c2 results/tables/twr50.csv --configfile .test/config.yaml
# tests/test_workflow.py runs it end to end in a temporary directory.
months: ["2023-07"]
region: {lat_min: 30.5, lat_max: 36.5, lon_min: -113.0, lon_max: -105.0}
stations:
  - {id: TUS, wmo: 72274, name: "Tucson, AZ", lat: 32.23, lon: -110.96, elevation_m: 751}
  - {id: FGZ, wmo: 72376, name: "Flagstaff, AZ", lat: 35.23, lon: -111.82, elevation_m: 2179}
  - {id: ABQ, wmo: 72365, name: "Albuquerque, NM", lat: 35.04, lon: -106.62, elevation_m: 1619}
  - {id: EPZ, wmo: 72364, name: "Santa Teresa, NM", lat: 31.87, lon: -106.70, elevation_m: 1252}
score:
  samples: 500
train:
  seeds: 2
  total_timesteps: 12000
  n_envs: 16
  checkpoint_every_steps: 6000
  curve_every_steps: 2000
  curve_window_episodes: 32
  pool_candidates: 256
  dqn:
    buffer_size: 20000
    learning_starts: 2000
    batch_size: 64
    target_update_interval: 2000
    net_arch: [32, 32]
tune:
  trials: 2
  timesteps_per_trial: 4000
  validation_episodes: 16
eval:
  episodes: 32
  batch_size: 32
  trajectories: 2
  other_years: [2022]
experiments:
  seeds: 1
  tuning_trials: 3
  tuning_timesteps: 3000
# The other region of the region-transfer test, shrunk like the home one: two of its sites.
regions:
  equatorial:
    region: {lat_min: -5.0, lat_max: 5.0, lon_min: -78.0, lon_max: -68.0}
    stations:
      - {id: SKBO, wmo: 80222, name: "Bogota El Dorado, CO", lat: 4.70, lon: -74.15, elevation_m: 2547}
      - {id: SKLT, wmo: 80398, name: "Leticia, CO", lat: -4.19, lon: -69.94, elevation_m: 84}
