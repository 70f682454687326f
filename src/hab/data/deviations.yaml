# The record of departures from the paper: one entry per element of docs/deviations.md.
#
# Each element says what the paper says (and where in the paper), what the authors' code does (and
# the file @ commit it was read in), hab's default (config/config.yaml) and why, and either the
# toggle that measures it or, under `not_toggled`, why there is none. A toggle is a config overlay
# that switches hab's default to the paper's or the authors' value; its `scope` says what of the
# default run it reuses (score: the cubes, only Tables 3-4 rebuilt; eval: the cubes and the
# trained models, the DQN re-evaluated; train: the cubes, the models retrained; winds: nothing
# from the soundings on). `metric` is the number its effect is read on (default dqn_twr50, the
# DQN's Table 5 mean TWR50 on the counted episodes; or a Tables 3-4 column), `cost` why it has not
# been run where that is its cost.
#
# Validated by deviations.schema.yaml beside it (hab.experiments.deviations.load_elements), and
# every overlay by the config schema (tests/test_deviations.py). `hab deviations` measures them.

elements:

- element: Decision interval
  paper: an action every 60 s step (Sec. 2.1 'a resolution of 1 minute'; Sec. 2.3 the 60-second time step)
  authors: an action every 60 s step (RL-HAB `env/config/env_config.py` @ cb03aa2b, dt 60)
  hab: 'a decision every 10 steps (`sim.control_interval_steps: 10`), held in between'
  why: at the demo budget of 1 M decisions one-minute decisions learned less (docs/training.md); config/paper.yaml
    decides every step
  toggle:
    name: control_interval_paper
    scope: train
    overlay: {sim: {control_interval_steps: 1}}
    note: a decision every 60 s step (the paper), not every 10 minutes

- element: Observation
  paper: 'Table 2: altitude, distance, bearing, the forecast''s wind column (24 entries at 7 levels)'
  authors: Table 2's entries in raw units (RL-HAB `env/RLHAB_gym_DUAL.py` @ cb03aa2b)
  hab: '`sim.observation: history`: Table 2 and, for the last 4 decisions, the action and the measured ground velocity
    and altitude'
  why: the measured velocity is what a balloon's GPS gives; it lifted the DQN above greedy in every month (docs/training.md);
    config/paper.yaml keeps Table 2
  toggle:
    name: observation_paper
    scope: train
    overlay: {sim: {observation: paper}}
    note: Table 2's observation, without the decision history

- element: Learning rate
  paper: best models between 1e-5 and 1e-4 (Sec. 2.6)
  authors: 3e-5 (RL-HAB `env/train-DQN.py` @ e601c923)
  hab: 5e-4
  why: 31 k gradient steps per demo model; 2.5e-4 was short of budget (docs/training.md); config/paper.yaml 3e-5
  toggle:
    name: lr_paper
    scope: train
    overlay: {train: {dqn: {learning_rate: 0.0001}}}
    note: learning rate 1e-4, the top of the paper's best range

- element: Training score threshold (demo)
  paper: '''only done on forecasts with decent wind diversity'' (Sec. 2.6), no number'
  authors: 0.01 (RL-HAB `env/config/env_config.py` @ cb03aa2b), a decay 0.8 -> 0.01 over training (`env/train-DQN.py`
    @ e601c923, `callbacks/ForecastScoreDecayCallback.py`)
  hab: '> 0 (`train.score_threshold: 0.0`: score-0 episodes rejected, as the authors'' 0.01)'
  why: a higher threshold leaves the low-score months few episodes (docs/training.md)
  toggle:
    name: threshold_authors
    scope: train
    overlay: {train: {score_threshold: 0.8, curriculum_final_threshold: 0.01, curriculum_fraction: 1.0}}
    note: training threshold falling 0.8 -> 0.01 over training

- element: Training and validation threshold of config/paper.yaml
  paper: no number (Sec. 2.6, as above)
  authors: a decay 0.8 -> 0.01 over training (`env/train-DQN.py` @ e601c923)
  hab: 'config/paper.yaml: `train.score_threshold: 0.8` falling to 0.01 over training (the authors'')'
  why: the text gives no number, so the profile takes the authors'; hab's validation episodes (best-checkpoint selection,
    where the authors have none) are drawn above the final 0.01, the episodes training ends on; a month whose pool
    holds no window above 0.8 starts on its `train.n_envs` best windows until the falling threshold passes below them
    (`hab.agents.pool.curriculum_ceiling`; the authors' reset would redraw until a window clears 0.8)
  not_toggled: a paper-scale setting (150 M steps per model); the demo's own threshold is the row above

- element: Reported DQN
  paper: one 'best-performing preliminary DQN model' (Sec. 4.2)
  authors: one model per month, the last checkpoint
  hab: 'the mean over 3 training seeds of each seed''s best-validating checkpoint (`train.seeds: 3`, `train.select_best`),
    with a t interval over the seeds'
  why: one seed cannot separate a setting from the seed's luck (docs/training.md has the seed spread)
  not_toggled: 'the seeds are the measurement''s noise, not a setting: every effect below is read against them'

- element: Best model
  paper: '''our best-performing preliminary DQN model'' (Sec. 4.2)'
  authors: the last model
  hab: 'best-validating checkpoint (`train.select_best: true`)'
  why: the demo policy oscillates late (docs/training.md)
  toggle:
    name: no_select_best
    scope: train
    overlay: {train: {select_best: false}}
    note: keep the last model

- element: Hyperparameters from Optuna
  paper: '''We used Optuna ... to train our initial models'' (Sec. 2.6)'
  authors: a study script (RL-HAB `env3d/optuna_tune_params.py` @ d0c3de4b); the released training uses fixed values
  hab: fixed values in config/config.yaml; `snakemake tuned` trains with a study's best, beside, not instead
  why: a study of the paper's size does not fit the demo; the reported models are the fixed-setting ones
  not_toggled: the tuned models are their own policy (`dqn_tuned` in results/tables/policies.csv)

- element: ERA5 times
  paper: synthetic winds at 00Z/12Z relabelled 3 h apart (Sec. 3); ERA5's times not stated
  authors: ERA5 cut to 00Z/12Z and relabelled 3 h apart with the synthetic cube (RL-HAB `env/forecast_processing/forecast.py`
    @ 2638d69a, `drop_era5_months`, `TIMEWARP`)
  hab: 'ERA5 fetched at 00Z/12Z only (`soundings.hours_utc`), relabelled with the soundings (`winds.timewarp_hours:
    3`)'
  why: ERA5 and the synthetic cube stay the same time apart, as the authors' code
  not_toggled: hab does what the authors' code does; hourly ERA5 would need a new download and a new warp

- element: Euclidean reward
  paper: '|Delta| inside rho (Eq. 4), a reward growing with the distance'
  authors: '2 at the target to 1 at rho, linear: 2 - d / rho (RL-HAB `env/rewards.py` @ 247d9e4c, `reward_euclidian`)'
  hab: '2 - d / rho inside rho (`sim.reward: euclidean`)'
  why: '|Delta| would reward leaving the station (docs/simulator.md)'
  not_toggled: hab's reading is the authors' code; not the main pipeline's reward (the rewards experiment trains
    it)

- element: Replay buffer and learning_starts
  paper: silent
  authors: 'buffer 500 000 (RL-HAB `env/train-DQN.py` @ e601c923); learning_starts not set: SB3''s default 100'
  hab: buffer 500 000, learning_starts 2 500 decisions
  why: the authors' buffer; learning_starts is hab's own choice (about 39 decisions of each of the 64 balloons before
    the first update)
  not_toggled: no source to measure against beyond the authors' buffer, which hab uses; learning_starts is 0.25
    % of the demo's decisions

- element: Network
  paper: silent ('Optuna')
  authors: '[75, 275, 500, 500, 425, 500, 125, 250] (RL-HAB `env/train-DQN.py` @ e601c923)'
  hab: '[128, 128]'
  why: the demo budget; config/paper.yaml the authors'
  toggle:
    name: net_authors
    scope: train
    overlay: {train: {dqn: {net_arch: [75, 275, 500, 500, 425, 500, 125, 250]}}}
    note: the authors' 8-layer network
    cost: its gradient steps take about 10x the default network's on CPU (docs/training.md, the paper profile's
      throughput), and the learner is about two thirds of a training, so one seed of the four months would take
      some 40 CPU-minutes more than the other training toggles (an estimate, not a run); a machine with a GPU or
      more cores

- element: gamma
  paper: silent
  authors: 0.95 (RL-HAB `env/train-DQN.py` @ e601c923)
  hab: '0.95'
  why: the authors' value
  not_toggled: hab's default is the authors' value

- element: Target update
  paper: silent
  authors: every 125 000 env steps (RL-HAB `env/train-DQN.py` @ e601c923)
  hab: every 4 000 decisions (125 gradient steps at 64 balloons and 2 per vec step)
  why: at 1 M demo decisions 125 000 gives 8 copies
  toggle:
    name: target_125k
    scope: train
    overlay: {train: {dqn: {target_update_interval: 125000}}}
    note: target network every 125 000 env steps

- element: Exploration
  paper: 25-50 % down to 10-20 % over about a third (Sec. 2.6)
  authors: 0.75 -> 0.1 over 25 % (RL-HAB `env/train-DQN.py` @ e601c923)
  hab: 0.5 -> 0.1 over 33 %
  why: inside the paper's range
  toggle:
    name: exploration_authors
    scope: train
    overlay: {train: {dqn: {exploration_initial_eps: 0.75, exploration_fraction: 0.25}}}
    note: epsilon 0.75 -> 0.1 over 25 %

- element: Forecast-score time sampling
  paper: FS 'averaged across multiple time steps' (Sec. 4.1)
  authors: 4 lookups at 0/6/12/18 h, opposing levels / (levels x 4) (RL-HAB `env/forecast_processing/ForecastClassifier.py`
    @ 199d6f93)
  hab: every (warped) snapshot of the window
  why: uses every forecast the balloon flies in
  toggle:
    name: fs_lookups
    scope: eval
    overlay: {score: {lookup_hours: [0, 6, 12, 18]}}
    note: forecast score from 4 lookups at 0/6/12/18 h; changes which episodes count

- element: Table 4's filter
  paper: '''the filtered distributions'' of each model (Sec. 4.1, Table 4)'
  authors: the ERA5 score > 0 filters all columns (evaluation/heatmap scripts)
  hab: each column over its own samples > 0
  why: the paper's text
  toggle:
    name: table4_filter
    scope: score
    overlay: {score: {table_filter: forecast}}
    note: Table 4 filtered on the ERA5 score
    metric: synthetic_mean

- element: Minimum wind speed in the score
  paper: none stated (Sec. 4.1, Eqs. 5-7)
  authors: none (RL-HAB `env/forecast_processing/ForecastClassifier.py` @ 199d6f93)
  hab: 0 m/s
  why: as the paper and the authors
  not_toggled: hab's 0 is the paper's and the authors'; RadioWinds' 4 kt belongs to another analysis

- element: Smoothing sigma
  paper: '''Gaussian smoothing'' (Sec. 3), no sigma'
  authors: 12 grid cells of 0.25 deg, about 330 km (SynthWinds `SynthWinds-TRISTAN.ipynb` @ 1361b3a5)
  hab: 60 km
  why: 330 km smooths most station-to-station structure away (docs/synthetic-winds.md)
  toggle:
    name: sigma_cells
    scope: winds
    overlay: {winds: {smoothing_sigma_cells: 12}}
    note: sigma 12 cells of 0.25 deg

- element: Time interpolation of the cubes
  paper: silent
  authors: a floored index, piecewise constant (RL-HAB `env/forecast_processing/forecast.py` @ 2638d69a)
  hab: linear in time
  why: winds do not jump every 3 warped hours
  toggle:
    name: time_previous
    scope: eval
    overlay: {winds: {time_interpolation: previous}}
    note: piecewise-constant time lookups of both cubes

- element: Stay action
  paper: 0.00 +/- 1.25 m/s (Table 1)
  authors: exactly 0 m/s (RL-HAB `env/RLHAB_gym_DUAL.py` @ cb03aa2b)
  hab: 0 +/- 1.25 m/s
  why: the paper's Table 1
  toggle:
    name: stay_noise_0
    scope: eval
    overlay: {sim: {stay_ms: {mean: 0.0, sd: 0.0}}}
    note: stay exactly 0 m/s

- element: Reward cliff
  paper: c_cliff 2^(-(d - rho)/tau) (Eqs. 2-4)
  authors: 0.4 * 2 * exp(-(d - 50 km)/tau), tau 100 km (RL-HAB `env/rewards.py` @ 247d9e4c, `env/RLHAB_gym_DUAL.py`
    @ cb03aa2b)
  hab: 0.4 * 2^(-(d - 50)/100 km)
  why: the paper's equations
  toggle:
    name: cliff_authors
    scope: train
    overlay: {sim: {c_cliff: 0.8, cliff_base: 2.718281828459045}}
    note: cliff 0.8 exp(-(d - 50) / 100 km)

- element: Time limit
  paper: 20 h episodes (Sec. 2.1), nothing on the end's target
  authors: '`terminated=True` at the limit (RL-HAB `env/balloon.py` @ 199d6f93)'
  hab: 'truncated: SB3 bootstraps'
  why: the limit is not a state of the world (Pardo et al. 2018)
  toggle:
    name: time_limit_terminate
    scope: train
    overlay: {sim: {time_limit: terminate}}
    note: no bootstrap at the 20 h limit

- element: Arena
  paper: 150 x 150 x 10 km (Sec. 2.1)
  authors: +/- 150 km around the station (RL-HAB `env/config/env_config.py` @ cb03aa2b, rel_dist)
  hab: 150 km
  why: the paper's text
  toggle:
    name: arena_300
    scope: eval
    overlay: {sim: {arena_km: 300.0}}
    note: a 300 km arena (+/- 150 km)

- element: Altitude range
  paper: 15-25 km (Table 2)
  authors: 15 000-25 500 m (RL-HAB `env/config/env_config.py` @ cb03aa2b)
  hab: 15 000-25 000 m
  why: the paper's Table 2
  toggle:
    name: ceiling_25500
    scope: eval
    overlay: {sim: {altitude_max_m: 25500.0}}
    note: altitude ceiling 25.5 km

- element: Evaluation episodes
  paper: 5 000 per month (Sec. 4.2)
  authors: 5 000 (evaluation scripts)
  hab: 512 counted (forecast score > 0) per month; config/paper.yaml 5 000
  why: the demo budget
  not_toggled: the count sets the interval's width, not what is estimated; config/paper.yaml flies 5 000

- element: Greedy vs epsilon-greedy evaluation
  paper: silent
  authors: '`deterministic=False`: epsilon-greedy at 0.1 (RL-HAB `evaluation/evaluate_twr_DUAL.py` @ 1af3eff4)'
  hab: greedy
  why: a policy's score should not include exploration noise
  toggle:
    name: eval_epsilon
    scope: eval
    overlay: {eval: {dqn_epsilon: 0.1}}
    note: epsilon-greedy evaluation at 0.1

- element: Observation scaling
  paper: Table 2 (ranges only)
  authors: raw units (m, m, rad)
  hab: each entry scaled to about [-1, 1]
  why: an MLP learns faster on scaled inputs
  not_toggled: 'no config key: raw inputs would need their own tuning to be a fair comparison'

- element: Synthetic empty bins
  paper: '''linear interpolation from the nearest filled bins'' (Sec. 3)'
  authors: rows without data dropped, no fill found
  hab: linear fill in height between measured bins
  why: the paper's text
  not_toggled: hab follows the paper's text; the authors' code has no fill to switch to
