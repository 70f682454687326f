$schema: "https://json-schema.org/draft/2020-12/schema"
description: hab pipeline configuration (documented in config/README.md)
type: object
additionalProperties: false
required: [source, seed, months, region, era5, soundings, stations]

$defs:
  number: {type: number}
  positive: {type: number, exclusiveMinimum: 0}
  nonneg: {type: number, minimum: 0}
  normal:
    type: object
    additionalProperties: false
    required: [mean, sd]
    properties:
      mean: {type: number}
      sd: {type: number, minimum: 0}

properties:
  source:
    enum: [offline, real]
    description: offline = seeded observing-system simulation; real = CDS + UWyo
  seed: {type: integer, minimum: 0}
  months:
    type: array
    minItems: 1
    uniqueItems: true
    items: {type: string, pattern: "^[0-9]{4}-(0[1-9]|1[0-2])$"}

  region:
    type: object
    additionalProperties: false
    required: [lat_min, lat_max, lon_min, lon_max]
    properties:
      lat_min: {type: number, minimum: -90, maximum: 90}
      lat_max: {type: number, minimum: -90, maximum: 90}
      lon_min: {type: number, minimum: -180, maximum: 180}
      lon_max: {type: number, minimum: -180, maximum: 180}
      name: {type: string, pattern: "^[a-z][a-z0-9_]*$", description: "a label of the region-transfer tables"}
      climate: {enum: [southwest, equatorial], description: "the offline source's climatology (hab.sources.climates)"}

  era5:
    type: object
    additionalProperties: false
    properties:
      dataset: {type: string}
      pressure_levels_hpa:
        type: array
        minItems: 1
        uniqueItems: true
        items: {type: integer, minimum: 1, maximum: 1000}
      grid_deg: {$ref: "#/$defs/positive"}
      retries: {type: integer, minimum: 0}
      backoff_s: {$ref: "#/$defs/nonneg"}
      files:
        type: object
        description: ERA5 netCDF files already held (month YYYY-MM -> path); such a month is checked, not downloaded
        propertyNames: {pattern: "^[0-9]{4}-(0[1-9]|1[0-2])$"}
        additionalProperties: {type: string, minLength: 1}

  soundings:
    type: object
    additionalProperties: false
    properties:
      hours_utc:
        type: array
        minItems: 1
        uniqueItems: true
        items: {type: integer, minimum: 0, maximum: 23}
      request_delay_s: {$ref: "#/$defs/nonneg"}
      retries: {type: integer, minimum: 0}
      backoff_s: {$ref: "#/$defs/nonneg"}
      refetch_missing: {type: boolean}
      service:
        enum: [uwyo, iastate, igra2]
        description: the upper-air service of real soundings (University of Wyoming, Iowa State RAOB, NOAA IGRA2)
      igra2_ids:
        type: object
        description: IGRA2 station ids (ICAO id -> 11-character id) where USM000 + WMO number is not the id
        additionalProperties: {type: string, pattern: "^[A-Z0-9]{11}$"}

  stations:
    type: array
    minItems: 1
    items:
      type: object
      additionalProperties: false
      required: [id, wmo, name, lat, lon]
      properties:
        id: {type: string, pattern: "^[A-Z0-9]{3,4}$"}
        wmo: {type: integer, minimum: 1000, maximum: 99999}
        name: {type: string}
        lat: {type: number, minimum: -90, maximum: 90}
        lon: {type: number, minimum: -180, maximum: 180}
        elevation_m: {type: number}

  offline:
    type: object
    additionalProperties: false
    properties:
      missing_ascent_fraction: {type: number, minimum: 0, maximum: 1}
      burst_height_mean_m: {$ref: "#/$defs/positive"}
      burst_height_sd_m: {$ref: "#/$defs/nonneg"}
      anomaly_scale_ms: {$ref: "#/$defs/nonneg"}
      era5_bias_ms: {$ref: "#/$defs/nonneg"}
      n_modes: {type: integer, minimum: 1}
      era5_error_ms: {$ref: "#/$defs/nonneg"}
      era5_vertical_cutoff_m: {$ref: "#/$defs/nonneg"}
      era5_horizontal_cutoff_km: {$ref: "#/$defs/nonneg"}
      sounding_noise_ms: {$ref: "#/$defs/nonneg"}
      ascent_rate_ms: {$ref: "#/$defs/positive"}
      sounding_quirk_rate:
        type: number
        minimum: 0
        maximum: 1
        description: share of offline ascents given one flaw of real archives (docs/soundings-qc.md)
      station_missing_fraction:
        type: object
        description: per-station share of missing ascents (ICAO id -> fraction), overriding missing_ascent_fraction
        additionalProperties: {type: number, minimum: 0, maximum: 1}

  winds:
    type: object
    additionalProperties: false
    properties:
      altitude_min_m: {$ref: "#/$defs/nonneg"}
      altitude_max_m: {$ref: "#/$defs/positive"}
      bin_m: {$ref: "#/$defs/positive"}
      grid_deg: {$ref: "#/$defs/positive"}
      smoothing_sigma_km: {$ref: "#/$defs/nonneg"}
      smoothing_sigma_cells:
        type: [number, "null"]
        minimum: 0
        description: Gaussian sigma in grid cells (the authors' 12 cells of 0.25 deg); overrides smoothing_sigma_km
      timewarp_hours: {$ref: "#/$defs/positive"}
      time_interpolation:
        enum: [linear, previous]
        description: simulator lookups between snapshots, linear in time or the snapshot in effect (piecewise constant)

  score:
    type: object
    additionalProperties: false
    properties:
      n_bins: {type: integer, minimum: 2, multipleOf: 2}
      min_speed_ms: {$ref: "#/$defs/nonneg"}
      samples: {type: integer, minimum: 1}
      window_hours: {$ref: "#/$defs/positive"}
      edge_km: {$ref: "#/$defs/nonneg"}
      lookup_hours:
        type: [array, "null"]
        minItems: 1
        items: {type: number, minimum: 0}
        description: a window's (episode's or sample's) score from lookups at these hours after its start (the authors' 0, 6, 12, 18); null = every snapshot of the window
      table_filter:
        enum: [each, forecast]
        description: Table 4's means over samples with each column's own score > 0, or all columns filtered on the forecast's score > 0

  sim:
    type: object
    additionalProperties: false
    properties:
      dt_s: {$ref: "#/$defs/positive"}
      steps: {type: integer, minimum: 1}
      arena_km: {$ref: "#/$defs/positive"}
      altitude_min_m: {$ref: "#/$defs/nonneg"}
      altitude_max_m: {$ref: "#/$defs/positive"}
      ascend_ms: {$ref: "#/$defs/normal"}
      descend_ms: {$ref: "#/$defs/normal"}
      stay_ms: {$ref: "#/$defs/normal"}
      observe: {enum: [forecast, synthetic]}
      observation: {enum: [paper, history], description: "the paper's Table 2 entries, or those plus recent actions and ground velocity"}
      history_steps: {type: integer, minimum: 1, maximum: 64, description: "past actions in the history observation"}
      control_interval_steps: {type: integer, minimum: 1, description: "the learned controller decides every this many steps and holds its action in between"}
      reward: {enum: [piecewise, google, euclidean]}
      c_cliff: {$ref: "#/$defs/nonneg"}
      tau_km: {$ref: "#/$defs/positive"}
      cliff_base: {type: number, exclusiveMinimum: 1, description: "base b of the cliff term c_cliff * b ** (-(d - rho) / tau)"}
      radius_km: {$ref: "#/$defs/positive"}
      inner_radius_km: {$ref: "#/$defs/positive"}
      time_limit: {enum: [truncate, terminate], description: "the episode's end: truncated (bootstrapped) or terminated"}
      threads: {type: integer, minimum: 1, description: "numba threads of the vector envs' step kernel"}

  train:
    type: object
    additionalProperties: false
    properties:
      seeds: {type: integer, minimum: 1, description: "training seeds per month (one model each)"}
      algorithm: {enum: [dqn, qrdqn], description: "stable-baselines3 DQN or sb3-contrib QR-DQN"}
      total_timesteps: {type: integer, minimum: 1}
      n_envs: {type: integer, minimum: 1}
      score_threshold: {type: number, minimum: 0, maximum: 1}
      checkpoint_every_steps: {type: integer, minimum: 1}
      device: {type: string, pattern: "^(cpu|cuda|auto|cuda:[0-9]+)$", description: "cpu, cuda, auto or cuda:N"}
      torch_threads: {type: integer, minimum: 1, description: "CPU threads per training: torch's and the update kernel's BLAS"}
      update: {type: string, enum: [kernel, torch], description: "the DQN gradient step: kernel (numba) or torch"}
      curve_every_steps: {type: integer, minimum: 1}
      curve_window_episodes: {type: integer, minimum: 1}
      pool_candidates: {type: integer, minimum: 1}
      curriculum_final_threshold: {type: [number, "null"], minimum: 0, maximum: 1}
      curriculum_fraction: {type: number, exclusiveMinimum: 0, maximum: 1}
      select_best: {type: boolean}
      validation_episodes: {type: integer, minimum: 1}
      teacher_decisions: {type: integer, minimum: 0}
      planner_advice: {type: boolean}
      dqn:
        type: object
        additionalProperties: false
        properties:
          learning_rate: {$ref: "#/$defs/positive"}
          buffer_size: {type: integer, minimum: 1}
          learning_starts: {type: integer, minimum: 0}
          batch_size: {type: integer, minimum: 1}
          tau: {type: number, minimum: 0, maximum: 1}
          gamma: {type: number, minimum: 0, maximum: 1}
          train_freq: {type: integer, minimum: 1}
          gradient_steps: {type: integer}
          target_update_interval: {type: integer, minimum: 1}
          exploration_fraction: {type: number, minimum: 0, maximum: 1}
          exploration_initial_eps: {type: number, minimum: 0, maximum: 1}
          exploration_final_eps: {type: number, minimum: 0, maximum: 1}
          n_steps: {type: integer, minimum: 1, description: "n-step returns (1: one-step TD targets)"}
          net_arch: {type: array, items: {type: integer, minimum: 1}}
          n_quantiles: {type: integer, minimum: 2, description: "QR-DQN's quantiles (train.algorithm qrdqn only)"}

  tune:
    type: object
    additionalProperties: false
    properties:
      storage: {type: string}
      trials: {type: integer, minimum: 1}
      timesteps_per_trial: {type: integer, minimum: 1}
      validation_episodes: {type: integer, minimum: 1}
      reports_per_trial: {type: integer, minimum: 1}
      startup_trials: {type: integer, minimum: 0}

  eval:
    type: object
    additionalProperties: false
    properties:
      episodes: {type: integer, minimum: 1, description: "episodes that count (forecast score > score_threshold) per month"}
      score_threshold: {type: number, minimum: 0, maximum: 1}
      all_episodes: {type: boolean, description: "also fly the drawn episodes that do not count (the all-episode columns)"}
      dqn_epsilon: {type: number, minimum: 0, maximum: 1, description: "0: greedy DQN actions at evaluation"}
      policies:
        type: array
        minItems: 1
        uniqueItems: true
        items: {enum: [dqn, stay, random, greedy, oracle, dqn_tuned, dqn_ensemble, forecast_planner]}
      other_years:
        type: array
        uniqueItems: true
        items: {type: integer, minimum: 1940, maximum: 2100}
        description: "years whose same calendar month every month's models and baselines also fly (target other_years)"
      batch_size: {type: integer, minimum: 1}
      greedy_tolerance_m: {type: number, exclusiveMinimum: 0}
      oracle:
        type: object
        additionalProperties: false
        properties:
          candidates: {type: integer, minimum: 2}
          horizon_steps: {type: integer, minimum: 1}
          replan_steps: {type: integer, minimum: 1}
          terminal_weight_per_km: {type: number, minimum: 0}
          tolerance_m: {type: number, exclusiveMinimum: 0}
          plan_dt_s: {type: number, exclusiveMinimum: 0}
          segments: {type: integer, minimum: 1, maximum: 12, description: "altitude segments of a plan (S > 1: a target for each of S equal parts of the horizon, by beam search)"}
          beam: {type: integer, minimum: 1, description: "plans kept per balloon between segments of the beam search (>= candidates + 1 keeps every plan)"}
      forecast_planner:
        type: object
        additionalProperties: false
        properties:
          candidates: {type: integer, minimum: 2}
          horizon_steps: {type: integer, minimum: 1}
          replan_steps: {type: integer, minimum: 1}
          terminal_weight_per_km: {type: number, minimum: 0}
          tolerance_m: {type: number, exclusiveMinimum: 0}
          plan_dt_s: {type: number, exclusiveMinimum: 0}
          segments: {type: integer, minimum: 1, maximum: 12}
          beam: {type: integer, minimum: 1}
          measured_decay_m: {type: number, minimum: 0, description: "vertical e-folding (m) of the measured-minus-forecast wind added to the forecast (0: none)"}
          measured_decay_s: {type: number, minimum: 0, description: "e-folding (s) of that correction along the look-ahead (0: none)"}
          every_step: {type: boolean, description: "act at every simulator step (true) or, as the DQN does, at its decisions every sim.control_interval_steps (false)"}
      trajectories: {type: integer, minimum: 1}
      heatmap_bins: {type: integer, minimum: 2}
      heatmap_min_count: {type: integer, minimum: 1}

  experiments:
    type: object
    additionalProperties: false
    properties:
      seeds: {type: [integer, "null"], minimum: 1, description: "training seeds of each variant (at most train.seeds; null: train.seeds)"}
      rewards:
        type: array
        minItems: 1
        uniqueItems: true
        items: {enum: [google, euclidean]}
      score_bins:
        type: array
        minItems: 2
        items: {type: number, minimum: 0, maximum: 1}
      tuning_trials: {type: integer, minimum: 2}
      tuning_timesteps: {type: integer, minimum: 1}

  real:
    type: object
    additionalProperties: false
    properties:
      soundings_dir: {type: string, minLength: 1, description: "folder of UWyo TEXT:LIST month pages (plain or .gz) read by the real-data targets"}
      radiowinds_dir: {type: string, minLength: 1, description: "folder of RadioWinds direction tables STATION-YYYY-{radiosonde,era5}.csv"}

  real_winds:
    type: object
    additionalProperties: false
    properties:
      forecast: {enum: [synthetic, persistence], description: "the observed forecast without ERA5: the truth at the forecast levels, or the previous ascent (12 h old)"}
      test_years:
        type: array
        minItems: 1
        uniqueItems: true
        items: {type: integer, minimum: 1000, maximum: 9999}
      min_ascent_days: {type: integer, minimum: 2, description: "fewest days with a usable ascent a real-winds month needs"}

  regions:
    type: object
    description: "other regions, name -> overlay of the sections that differ; each has its own pipeline in regions/<name>/"
    propertyNames: {pattern: "^[a-z][a-z0-9_]*$"}
    additionalProperties:
      type: object
      additionalProperties: false
      required: [region, stations]
      properties:
        region: {type: object}
        stations: {type: array}
        offline: {type: object}
        soundings: {type: object}
        era5: {type: object}
