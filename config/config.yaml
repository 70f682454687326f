# hab pipeline configuration. Every key is documented in config/README.md and
# validated against config/schema.yaml when Snakemake starts (a typo is an error).

# Where the raw data come from: "offline" (a seeded observing-system simulation that
# needs no network, the default) or "real" (ERA5 from the CDS with cdsapi, soundings
# from the University of Wyoming with siphon).
source: offline

# Seed of every random draw in the pipeline (nature run, episodes, training, evaluation).
seed: 20230101

# Months to build, train and evaluate, as YYYY-MM.
months: ["2023-01", "2023-04", "2023-07", "2023-10"]

# The region of the master forecast (degrees; longitude in [-180, 180)), its name (a label of the
# region-transfer tables) and the offline source's climatology of it (southwest | equatorial).
region:
  lat_min: 30.0
  lat_max: 45.0
  lon_min: -125.0
  lon_max: -100.0
  name: southwest
  climate: southwest

era5:
  dataset: reanalysis-era5-pressure-levels
  pressure_levels_hpa: [20, 30, 50, 70, 100, 125, 150]
  grid_deg: 0.25
  retries: 5
  backoff_s: 30.0
  # ERA5 files you already hold, month -> path (either CDS layout): checked, never downloaded
  files: {}

soundings:
  hours_utc: [0, 12]
  request_delay_s: 2.0
  retries: 4
  backoff_s: 10.0
  refetch_missing: false
  # upper-air service of real soundings: uwyo | iastate | igra2 (docs/soundings-services.md)
  service: uwyo
  # IGRA2 ids where "USM000" + WMO number is not the id (ICAO id -> 11-character IGRA2 id)
  igra2_ids: {}

# Radiosonde sites of the region: ICAO id, WMO number, name, coordinates (deg) and
# station elevation (m above sea level).
stations:
  - {id: TUS, wmo: 72274, name: "Tucson, AZ", lat: 32.23, lon: -110.96, elevation_m: 751}
  - {id: FGZ, wmo: 72376, name: "Flagstaff, AZ", lat: 35.23, lon: -111.82, elevation_m: 2179}
  - {id: ABQ, wmo: 72365, name: "Albuquerque, NM", lat: 35.04, lon: -106.62, elevation_m: 1619}
  - {id: EPZ, wmo: 72364, name: "Santa Teresa, NM", lat: 31.87, lon: -106.70, elevation_m: 1252}
  - {id: NKX, wmo: 72293, name: "San Diego, CA", lat: 32.85, lon: -117.12, elevation_m: 128}
  - {id: VBG, wmo: 72393, name: "Vandenberg AFB, CA", lat: 34.75, lon: -120.57, elevation_m: 121}
  - {id: VEF, wmo: 72388, name: "Las Vegas, NV", lat: 36.05, lon: -115.18, elevation_m: 697}
  - {id: EDW, wmo: 72381, name: "Edwards AFB, CA", lat: 34.90, lon: -117.92, elevation_m: 724}
  - {id: REV, wmo: 72489, name: "Reno, NV", lat: 39.57, lon: -119.80, elevation_m: 1516}
  - {id: SLC, wmo: 72572, name: "Salt Lake City, UT", lat: 40.77, lon: -111.95, elevation_m: 1289}
  - {id: GJT, wmo: 72476, name: "Grand Junction, CO", lat: 39.12, lon: -108.53, elevation_m: 1475}
  - {id: DNR, wmo: 72469, name: "Denver, CO", lat: 39.77, lon: -104.87, elevation_m: 1611}
  - {id: AMA, wmo: 72363, name: "Amarillo, TX", lat: 35.23, lon: -101.70, elevation_m: 1095}
  - {id: MAF, wmo: 72265, name: "Midland, TX", lat: 31.95, lon: -102.18, elevation_m: 873}
  - {id: OAK, wmo: 72493, name: "Oakland, CA", lat: 37.73, lon: -122.22, elevation_m: 3}
  - {id: LKN, wmo: 72582, name: "Elko, NV", lat: 40.87, lon: -115.73, elevation_m: 1608}
  - {id: BOI, wmo: 72681, name: "Boise, ID", lat: 43.57, lon: -116.22, elevation_m: 874}
  - {id: MFR, wmo: 72597, name: "Medford, OR", lat: 42.37, lon: -122.87, elevation_m: 405}
  - {id: RIW, wmo: 72672, name: "Riverton, WY", lat: 43.06, lon: -108.48, elevation_m: 1688}
  - {id: LBF, wmo: 72562, name: "North Platte, NE", lat: 41.13, lon: -100.68, elevation_m: 849}

# The offline observing-system simulation (see docs/offline-source.md).
offline:
  missing_ascent_fraction: 0.04
  burst_height_mean_m: 28500.0
  burst_height_sd_m: 3000.0
  # RMS (m/s) of each wind component of the nature run's anomalies at 20 km (scaled by
  # height and season, see docs/offline-source.md).
  anomaly_scale_ms: 4.0
  era5_bias_ms: 0.5
  n_modes: 64                        # random streamfunction modes of the anomalies
  era5_error_ms: 3.5                 # RMS of ERA5's own large-scale analysis error (m/s), fitted to SLC 2023
  era5_vertical_cutoff_m: 6000.0     # ERA5 keeps little of the structure below this vertical wavelength (SLC 2023)
  era5_horizontal_cutoff_km: 500.0   # ... and below this horizontal wavelength
  sounding_noise_ms: 0.7             # radiosonde wind measurement noise per component (m/s)
  ascent_rate_ms: 5.0                # mean balloon ascent rate (m/s)
  # Share of ascents given one flaw of real archives (a repeated level, a step back, the descent,
  # a sentinel, a wind glitch, an early burst) that the level QC must undo (docs/soundings-qc.md).
  sounding_quirk_rate: 0.03
  # Sites that launch irregularly (the military ranges): their share of missing ascents.
  station_missing_fraction: {VBG: 0.35, EDW: 0.5}

winds:
  altitude_min_m: 15000.0
  altitude_max_m: 26250.0
  bin_m: 250.0
  grid_deg: 0.25
  smoothing_sigma_km: 60.0
  # sigma in grid cells instead (the authors: 12 cells of 0.25 deg, about 330 km); null: use km
  smoothing_sigma_cells: null
  timewarp_hours: 3.0
  # how the simulator reads both cubes between snapshots: linear in time, or `previous` (the
  # snapshot in effect, piecewise constant, as the authors' simulator)
  time_interpolation: linear

score:
  n_bins: 8
  min_speed_ms: 0.0
  samples: 10000
  window_hours: 20.0
  edge_km: 75.0
  # a window's score: null = every snapshot in it; a list = lookups at these hours after its
  # start, the snapshot in effect at each (the authors: [0, 6, 12, 18])
  lookup_hours: null
  # Table 4's means: `each` score over its own samples above 0, or all three over the samples
  # whose forecast score is above 0 (`forecast`, the authors' code)
  table_filter: each

sim:
  dt_s: 60.0
  steps: 1200
  arena_km: 150.0
  altitude_min_m: 15000.0
  altitude_max_m: 25000.0
  ascend_ms: {mean: 1.80, sd: 0.14}
  descend_ms: {mean: 2.80, sd: 0.30}
  stay_ms: {mean: 0.00, sd: 1.25}
  observe: forecast
  # the observation: `paper` (Table 2: altitude, distance, bearing, the forecast column) or
  # `history` (those, then for each of the last history_steps decisions its action one-hot and
  # the measured ground velocity, toward and across home, and altitude where it ended; see
  # docs/simulator.md). history is the default: it lifted the DQN above greedy in every month
  # (docs/training.md, "Control quality on Table 5's protocol"); config/paper.yaml keeps paper.
  observation: history
  history_steps: 4
  # the learned controller decides every control_interval_steps steps (of dt_s) and holds its
  # action in between; 1 = every minute, as the paper. 10 (a decision every 10 minutes) lifted
  # the demo DQN to greedy's level (docs/training.md, "Control quality on Table 5's protocol")
  control_interval_steps: 10
  reward: piecewise
  c_cliff: 0.4
  tau_km: 100.0
  # the cliff beyond radius_km is c_cliff * cliff_base ** (-(d - radius_km) / tau_km)
  cliff_base: 2.0
  # Reward radii (the paper's Eqs. 2-4): rho = radius_km, the inner 2.0 zone of the piecewise reward.
  radius_km: 50.0
  inner_radius_km: 25.0
  # the 20 h limit: `truncate` (Gymnasium's truncated; SB3 bootstraps the value past it) or
  # `terminate` (the authors' environment returns terminated, so no bootstrap)
  time_limit: truncate
  # numba threads of the vector envs' step kernel (hab.sim.make_vec_env); 1 = the serial kernel,
  # which leaves the other cores to the learner. 2 threads: see docs/simulator.md for the measured gain.
  threads: 1

train:
  # training seeds per month: one model each, all evaluated on the same episodes (the tables give
  # the mean over seeds with a 95 % interval)
  seeds: 3
  # dqn (stable-baselines3) or qrdqn (sb3-contrib's quantile-regression DQN)
  algorithm: dqn
  # Demo profile: 1.25 M decisions (learner steps) per month and seed, i.e. 12.5 M simulator steps
  # at sim.control_interval_steps 10, two gradient steps of 256 per vec step of 64 balloons; chosen
  # over 1 M on validation episodes (docs/training.md, "Design comparisons on validation episodes");
  # config/paper.yaml has the paper's scale. Step counts below are decisions.
  total_timesteps: 1250000
  n_envs: 64
  score_threshold: 0.0
  checkpoint_every_steps: 250000
  device: cpu
  # torch's CPU threads per training, and as many BLAS threads for the update kernel's products
  torch_threads: 1
  # the DQN gradient step: `kernel` (one numba kernel with BLAS products, hab.agents.update_kernel:
  # the same arithmetic to float rounding, about a third less time per step on CPU) or `torch` (SB3's
  # update on torch's kernels; always used on a GPU, for QR-DQN and for networks the kernel cannot run)
  update: kernel
  # learning curve: a row every curve_every_steps env steps over the last curve_window_episodes episodes
  curve_every_steps: 25000
  curve_window_episodes: 256
  # episode pool: candidates scored with the forecast score; those above score_threshold are trained on
  pool_candidates: 4096
  # curriculum: the threshold falls linearly to curriculum_final_threshold over curriculum_fraction
  # of training (null: no curriculum)
  curriculum_final_threshold: null
  curriculum_fraction: 0.5
  # best-model selection: at every checkpoint and at the end, score the greedy policy (mean TWR50)
  # on validation_episodes fixed validation episodes; dqn.zip is the best one (false: the last one)
  select_best: true
  validation_episodes: 128
  # The forecast planner (eval.forecast_planner, which sees what the DQN sees) as a teacher and as
  # an adviser (docs/training.md, "The forecast planner in training"): teacher_decisions of its
  # decisions written into the replay buffer before RL (0: none); planner_advice: the DQN observes
  # the action the planner recommends (training and flight; about 3-4 times the training time)
  teacher_decisions: 0
  planner_advice: false
  dqn:
    learning_rate: 0.0005             # 2.5e-4 with the history observation: 0.01-0.03 lower (docs/training.md)
    buffer_size: 500000
    learning_starts: 2500            # decisions (env steps of the learner)
    batch_size: 256
    tau: 1.0
    gamma: 0.95                      # ~20 decisions = 200 min at a 10-min interval (the paper profile: 0.995 at 1 min)
    train_freq: 1
    gradient_steps: 2                # two gradient steps per vec step of 64 decisions
    target_update_interval: 4000     # decisions (= 125 gradient steps at 64 envs)
    exploration_fraction: 0.33
    exploration_initial_eps: 0.5
    exploration_final_eps: 0.1
    net_arch: [128, 128]

tune:
  storage: "sqlite:///results/tuning/optuna.db"
  trials: 20
  timesteps_per_trial: 300000
  validation_episodes: 128
  reports_per_trial: 3
  startup_trials: 4

eval:
  # Episodes per month that count: a month's seeded evaluation stream is drawn until this many
  # have a forecast score above score_threshold (the paper's Table 5 protocol). With
  # all_episodes the others drawn on the way are flown too, for the all-episode columns.
  episodes: 512
  score_threshold: 0.0
  all_episodes: true
  # the DQN's evaluation actions: 0 = greedy; > 0 = epsilon-greedy (the authors evaluate with
  # SB3's deterministic=False, i.e. at the final exploration rate)
  dqn_epsilon: 0.0
  # dqn_ensemble: every training seed's model of the month as one controller (the mean of their
  # action values), beside the per-seed mean of dqn
  policies: [dqn, dqn_ensemble, stay, random, greedy, oracle, forecast_planner]
  # Other years' weather: each month's models and every baseline also fly the same calendar month
  # of these years (offline: the nature run's new weather of that month; real data: that year's),
  # Table 5's protocol and episode count (`snakemake -c2 other_years`: results/tables/other_years.csv)
  other_years: [2022, 2024]
  batch_size: 512
  # greedy: stay once within this many metres of the chosen level's altitude.
  greedy_tolerance_m: 150.0
  # The oracle planner (knows the synthetic winds): `candidates` target altitudes evenly spread
  # over sim.altitude_min_m..altitude_max_m, each flown `horizon_steps` ahead with mean vertical
  # speeds, replanned every `replan_steps`; it picks the highest horizon reward minus
  # terminal_weight_per_km * final distance (km). tolerance_m: hold band of its altitude controller.
  # plan_dt_s: time step of the look-ahead rollouts (a multiple of sim.dt_s; coarser = cheaper).
  # segments: targets per plan (1: one for the whole horizon; S: one per S-th of it, by beam search
  # keeping the `beam` best plans per balloon; the one-target plans compete too). docs/evaluation.md
  # has what each costs and how far from converged it is.
  oracle:
    candidates: 9
    horizon_steps: 120
    replan_steps: 30
    terminal_weight_per_km: 0.02
    tolerance_m: 150.0
    plan_dt_s: 300.0
    segments: 1
    beam: 4
  # The forecast planner (sees what the DQN sees): the oracle's search above, flown in the forecast
  # instead of the true winds, with the wind the balloon measured (now and at the decisions its
  # history observation holds) replacing the forecast at those altitudes: the measured-minus-forecast
  # wind is added to the forecast with weight exp(-|dz| / measured_decay_m) * exp(-dt / measured_decay_s)
  # (dz from the measured altitude, dt into the look-ahead; 0: no correction). Converged on validation
  # episodes (docs/evaluation.md, "The forecast planner").
  forecast_planner:
    candidates: 18
    horizon_steps: 120
    replan_steps: 15
    terminal_weight_per_km: 0.02
    tolerance_m: 150.0
    plan_dt_s: 150.0
    segments: 1
    beam: 4
    measured_decay_m: 1000.0
    measured_decay_s: 1.0e+9
    # It decides when the DQN does (every sim.control_interval_steps steps, the action held in
    # between, a search every ceil(replan_steps / control_interval_steps) decisions); true: at every
    # simulator step, as the oracle does (finer control than the DQN has)
    every_step: false
  # Figures: DQN trajectories drawn per month (highest TWR50), heatmap bins per axis and the
  # fewest episodes a heatmap bin needs to be shown.
  trajectories: 4
  heatmap_bins: 10
  heatmap_min_count: 5

# The paper's other findings (`snakemake -c2 paper_experiments`, README "The paper's other
# findings"): rewards, perfect forecasts, transfer across months, hyperparameter importance.
experiments:
  # training seeds of each variant: the first `seeds` of train.seeds (null: all of them); 1 keeps
  # the whole target within ~30 minutes on 2 cores
  seeds: 1
  # rewards trained beside the main pipeline's piecewise one (sim.reward)
  rewards: [google, euclidean]
  # forecast-score bins of the perfect-forecast table: (0, 0.2], ..., (0.8, 1.0]
  score_bins: [0.0, 0.2, 0.4, 0.6, 0.8, 1.0]
  # the importance study per month: random-search trials (no pruning) of tuning_timesteps env steps
  tuning_trials: 8
  tuning_timesteps: 100000

# Real data shipped with hab or dropped in by a user (docs/real-data.md): folders read by the
# real-data targets (`snakemake -c2 real_check`), never downloaded. Any UWyo TEXT:LIST month pages
# (plain or .gz, any station, any months and years) and any RadioWinds direction tables
# (STATION-YYYY-radiosonde.csv / STATION-YYYY-era5.csv) found there are used; no code change needed.
real:
  soundings_dir: resources/real/tucson
  radiowinds_dir: resources/real/radiowinds

# Station keeping on real winds (`snakemake -c2 real_winds --configfile config/config.yaml
# config/tucson.yaml`, docs/real-winds.md; read by no other target): the months' pages come from
# real.soundings_dir, the truth cube from them alone, and the observed forecast (no ERA5 there) is
# `synthetic` (the truth at the forecast levels: the paper's perfect forecast) or `persistence`
# (the previous 00Z/12Z ascent, 12 h old, at the forecast levels; the first 12 h of each month are
# no episode start). Each calendar month's models train on the other years of `months` and fly
# the months of test_years out of sample; a month needs ascents on min_ascent_days days or more.
real_winds:
  forecast: persistence
  test_years: [2019]
  min_ascent_days: 2

# Other regions, for the paper's region-transfer claim (results/tables/region_transfer.csv, not part
# of `all`): name -> overlay of the sections that differ (region, stations, offline, soundings, era5).
# Each region's whole pipeline runs under regions/<name>/ (a Snakemake module) with this config
# merged under the overlay; the home region's targets keep their paths.
regions:
  equatorial:
    # 5 S-10 N over the eastern Pacific and north-western South America (docs/offline-source.md)
    region: {lat_min: -5.0, lat_max: 10.0, lon_min: -92.0, lon_max: -67.0, climate: equatorial}
    # The region's radiosonde sites (coordinates and elevations as in NOAA's station lists); the
    # tropics launch far fewer sondes than the USA. Check their ids against IGRA2's station list
    # before `source: real` (soundings.igra2_ids maps ICAO ids that are not "USM000" + WMO).
    stations:
      - {id: SKBO, wmo: 80222, name: "Bogota El Dorado, CO", lat: 4.70, lon: -74.15, elevation_m: 2547}
      - {id: SEST, wmo: 84008, name: "San Cristobal, Galapagos, EC", lat: -0.92, lon: -89.62, elevation_m: 19}
      - {id: MROC, wmo: 78762, name: "Juan Santamaria, CR", lat: 9.99, lon: -84.21, elevation_m: 921}
      - {id: SKLT, wmo: 80398, name: "Leticia, CO", lat: -4.19, lon: -69.94, elevation_m: 84}
    soundings:
      igra2_ids: {SKBO: COM00080222, SEST: ECM00084008, MROC: CSM00078762, SKLT: COM00080398}
